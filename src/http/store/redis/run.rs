//! Running shared jobs on this replica: the feeder that takes queue entries while a worker is
//! free, the publisher of a run's events, the leases, and the final write (the pool's
//! [`Finisher`]).
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use super::target::{Conn, Purpose};
use redis::streams::{
    StreamAutoClaimOptions, StreamAutoClaimReply, StreamReadOptions, StreamReadReply,
};
use redis::AsyncCommands;

use super::core::{
    ambiguous, capacity_arg, events_key, job_key, now_ms, RedisStore, Running, CAPACITIES,
    FINISHED, GROUP, PREFIX, QUEUE, REPLICAS,
};
use super::follow;
use crate::http::jobs::{CancelCause, Job, JobEvent, JobStatus, Outcome};
use crate::http::store::StoreError;
use crate::http::workers::pool::Finisher;
use crate::planner::{Failure, FailureCode};

/// Create the queue's stream and consumer group if missing.
pub(super) async fn ensure_group(c: &mut Conn) -> Result<(), StoreError> {
    let r: redis::RedisResult<()> = c.xgroup_create_mkstream(QUEUE, GROUP, "0").await;
    match r {
        Err(e) if e.code() != Some("BUSYGROUP") => Err(StoreError(e.to_string())),
        _ => Ok(()),
    }
}

/// Follow the Sentinels' master: every second, ask them which server it is, and when it moved
/// (a failover), connect to the new one (the old one is a replica or gone: its writes fail).
pub(super) async fn sentinel_watch(s: Arc<RedisStore>) {
    while !s.closed.load(Ordering::SeqCst) {
        tokio::time::sleep(Duration::from_secs(1)).await;
        let Some(now) = s.target.master_addr().await else {
            continue;
        };
        let known = s.master.lock().unwrap_or_else(|e| e.into_inner()).clone();
        if known.as_deref() != Some(now.as_str()) {
            if let Err(e) = s.reconnect().await {
                tracing::warn!(error = %e.0, "cannot connect to the Sentinels' new master yet");
            }
        }
    }
}

/// Keep (re)connecting while there is no connection manager (Redis down at start).
pub(super) async fn connector(s: Arc<RedisStore>) {
    let mut backoff = Duration::from_millis(200);
    loop {
        if s.conn().is_ok() {
            return;
        }
        if let Err(e) = s.connect().await {
            tracing::warn!(error = %e.0, "Redis store: cannot connect; retrying");
        }
        tokio::time::sleep(backoff).await;
        backoff = (backoff * 2).min(Duration::from_secs(5));
    }
}

/// Take queue entries while a worker is free: entries whose lease lapsed first, then new ones.
pub(super) async fn feeder(s: Arc<RedisStore>) {
    // A connection of its own: a blocking read would stall every other command on a shared one.
    let mut conn: Option<Conn> = None;
    let mut generation = s.generation.load(Ordering::SeqCst);
    let mut last_reclaim = tokio::time::Instant::now();
    while !s.closed.load(Ordering::SeqCst) {
        if s.generation.load(Ordering::SeqCst) != generation {
            // The store moved to another server (a Sentinel failover): read from there.
            generation = s.generation.load(Ordering::SeqCst);
            conn = None;
        }
        let free = s.free_workers();
        if free == 0 {
            let _ = tokio::time::timeout(Duration::from_millis(200), s.free.notified()).await;
            continue;
        }
        let c = match &mut conn {
            Some(c) => c,
            None => match s.target.connect(Purpose::Feeder).await {
                Ok(c) => conn.insert(c),
                Err(_) => {
                    tokio::time::sleep(Duration::from_millis(500)).await;
                    continue;
                }
            },
        };
        let reclaim =
            last_reclaim.elapsed() >= (s.settings.lease / 4).max(Duration::from_millis(250));
        let entries = if reclaim {
            last_reclaim = tokio::time::Instant::now();
            reclaimed(&s, c, free).await
        } else {
            fresh(&s, c, free).await
        };
        match entries {
            Ok(es) => {
                for (entry, id) in es {
                    // A submission may have taken a worker while the read was blocked.
                    if !reclaim && s.free_workers() == 0 {
                        release(&s, &entry, &id).await;
                    } else if reclaim {
                        take(&s, &entry, &id, Mode::Lapsed).await;
                    } else {
                        take(&s, &entry, &id, Mode::Fresh).await;
                    }
                }
            }
            Err(e) => {
                tracing::debug!(error = %e, "Redis store: cannot read the queue");
                if e.code() == Some("NOGROUP") {
                    let _ = ensure_group(c).await;
                }
                tokio::time::sleep(Duration::from_millis(200)).await;
            }
        }
    }
}

type Entries = redis::RedisResult<Vec<(String, String)>>;

async fn fresh(s: &RedisStore, c: &mut Conn, n: usize) -> Entries {
    let opts = StreamReadOptions::default()
        .group(GROUP, &s.settings.replica)
        .count(n)
        .block(400);
    let r: Option<StreamReadReply> = c.xread_options(&[QUEUE], &[">"], &opts).await?;
    Ok(r.into_iter()
        .flat_map(|r| r.keys)
        .flat_map(|k| k.ids)
        .filter_map(|e| Some((e.id.clone(), e.get::<String>("id")?)))
        .collect())
}

async fn reclaimed(s: &RedisStore, c: &mut Conn, n: usize) -> Entries {
    let idle = s.settings.lease.as_millis() as u64;
    let opts = StreamAutoClaimOptions::default().count(n);
    let r: StreamAutoClaimReply = c
        .xautoclaim_options(QUEUE, GROUP, &s.settings.replica, idle, "0-0", opts)
        .await?;
    if !r.claimed.is_empty() {
        tracing::warn!(
            entries = r.claimed.len(),
            "Redis store: reclaiming jobs whose lease lapsed"
        );
    }
    Ok(r.claimed
        .into_iter()
        .filter_map(|e| Some((e.id.clone(), e.get::<String>("id")?)))
        .collect())
}

/// Put a fresh entry back at the queue's end (no worker is free here now).
async fn release(s: &RedisStore, entry: &str, id: &str) {
    let Ok(mut c) = s.conn() else { return };
    let r: redis::RedisResult<Vec<String>> = s
        .scripts
        .release
        .key(job_key(id))
        .key(QUEUE)
        .arg(entry)
        .arg(id)
        .invoke_async(&mut c)
        .await;
    if let Err(e) = r {
        // The entry stays pending here; its lease lapses and another replica reclaims it.
        tracing::debug!(error = %e, "Redis store: cannot put an entry back");
    }
}

/// A fresh run token of this replica.
pub(super) fn new_token(s: &RedisStore) -> String {
    format!("{}:{}", s.settings.replica, uuid::Uuid::new_v4().simple())
}

/// A run of a job this replica has claimed in Redis.
pub(super) struct Claimed {
    pub token: String,
    pub entry: String,
    /// The run's number (1 for the first).
    pub attempts: u32,
    /// The cancel recorded for the job ('' none).
    pub cancel: String,
}

/// Which queue entries a claim may take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Mode {
    /// A fresh entry: only a job no run holds.
    Fresh,
    /// An entry whose lease lapsed: its run (if any) is taken over.
    Lapsed,
}

/// Longest a claim or a catch-up is retried while Redis does not answer.
fn resolve_within(s: &RedisStore) -> Duration {
    s.settings.lease / 2
}

/// Claim one entry's job and hand it to a worker (or fail it `worker_lost` after too many runs).
pub(super) async fn take(s: &Arc<RedisStore>, entry: &str, id: &str, mode: Mode) {
    let token = new_token(s);
    let Some(r) = claim(s, entry, id, &token, mode).await else {
        return;
    };
    let (attempts, cancel, last, previous): (u32, String, u64, String) = match r.as_slice() {
        [v, a, c, l, p] if v == "run" => (
            a.parse().unwrap_or(1),
            c.clone(),
            l.parse().unwrap_or(0),
            p.clone(),
        ),
        _ => return,
    };
    if attempts > 1 {
        let replica = previous.split(':').next().unwrap_or("");
        tracing::warn!(
            job_id = %id, attempt = attempts, previous_replica = %replica,
            "running the job again: its last run ended without a final status (its replica \
             stopped, or could not reach Redis, for longer than the lease)"
        );
    }
    let Some(job) = run_copy(s, id, last).await else {
        // The claim stands: its lease lapses and the job runs again (attempt + 1).
        tracing::warn!(job_id = %id, "cannot load a claimed job; its lease will lapse");
        return;
    };
    let entry = entry.to_string();
    start(
        s,
        job,
        Claimed {
            token,
            entry,
            attempts,
            cancel,
        },
    )
    .await;
}

/// The claim script's reply, retried with the same token (it is idempotent) while its
/// outcome is unknown; `None` if Redis refused or never answered.
async fn claim(
    s: &RedisStore,
    entry: &str,
    id: &str,
    token: &str,
    mode: Mode,
) -> Option<Vec<String>> {
    let mut c = s.conn().ok()?;
    let give_up = tokio::time::Instant::now() + resolve_within(s);
    let mut backoff = Duration::from_millis(50);
    loop {
        let r: redis::RedisResult<Vec<String>> = s
            .scripts
            .claim
            .key(job_key(id))
            .key(QUEUE)
            .key(events_key(id))
            .arg(token)
            .arg(entry)
            .arg(match mode {
                Mode::Fresh => "fresh",
                Mode::Lapsed => "lapsed",
            })
            .invoke_async(&mut c)
            .await;
        match r {
            Ok(v) => return Some(v),
            Err(e) if ambiguous(&e) && tokio::time::Instant::now() < give_up => {
                tracing::debug!(job_id = %id, error = %e, "claim outcome unknown; asking again");
                tokio::time::sleep(backoff).await;
                backoff = (backoff * 2).min(Duration::from_millis(500));
            }
            Err(e) => {
                tracing::warn!(job_id = %id, error = %e, "cannot claim a job; its entry stays pending");
                return None;
            }
        }
    }
}

/// Start a claimed run on this replica's copy: its publisher, then a worker.
pub(super) async fn start(s: &Arc<RedisStore>, job: Arc<Job>, claimed: Claimed) {
    if job.status().is_final() {
        return;
    }
    job.requeue_local(claimed.attempts);
    if !claimed.cancel.is_empty() {
        job.raise_stored_cancel(&claimed.cancel);
    }
    let run = Arc::new(Running {
        job: job.clone(),
        token: claimed.token,
        entry: claimed.entry,
        published: tokio::sync::Mutex::new(job.next_event_id() - 1),
    });
    s.running
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(job.id.clone(), run.clone());
    if claimed.attempts > s.settings.max_attempts {
        let o = worker_lost(claimed.attempts - 1);
        let _ = write_final(s, &job, o, &run.token, "", &[], &new_holder()).await;
        forget(s, &run);
        return;
    }
    tokio::spawn(publisher(s.clone(), run.clone()));
    if !s.pool.enqueue(job) {
        hand_back(s, &run.job).await;
    }
}

/// The copy a run works on: this replica's if it has one (SSE streams here follow that object),
/// else one loaded from Redis; caught up to the `last` event (retried while Redis does not
/// answer: a run on a copy behind the stream would write over the last run's events).
async fn run_copy(s: &RedisStore, id: &str, last: u64) -> Option<Arc<Job>> {
    let give_up = tokio::time::Instant::now() + resolve_within(s);
    let mut backoff = Duration::from_millis(50);
    loop {
        let job = match s.index.get(id) {
            Some(job) => Some(job),
            None => follow::load(s, id)
                .await
                .ok()
                .flatten()
                .map(|j| s.index.insert(j)),
        };
        if let Some(job) = job {
            if job.next_event_id() <= last {
                follow::catch_up(s, &job).await;
            }
            if job.next_event_id() > last {
                return Some(job);
            }
        }
        if tokio::time::Instant::now() >= give_up {
            return None;
        }
        tokio::time::sleep(backoff).await;
        backoff = (backoff * 2).min(Duration::from_millis(500));
    }
}

fn worker_lost(runs: u32) -> Outcome {
    Outcome {
        status: JobStatus::Failed,
        result: None,
        failure: Some(Failure {
            code: FailureCode::WorkerLost,
            reason: format!("worker lost: the replicas running the job stopped {runs} times"),
            continuation_step: None,
            obstacle: None,
            leg: None,
        }),
        rejected: None,
    }
}

/// Write a run's events (all but the final one) to Redis in batches, at most one per
/// [`PUBLISH_EVERY`] after the first (the final write flushes the rest): a short solve costs
/// Redis one or two writes of its progress, not one per BVP solve.
async fn publisher(s: Arc<RedisStore>, run: Arc<Running>) {
    let mut rx = run.job.subscribe();
    loop {
        if run.job.status().is_final() || s.running(&run.job.id).is_none() {
            return;
        }
        publish(&s, &run).await;
        let _ = tokio::time::timeout(Duration::from_secs(1), rx.changed()).await;
        tokio::time::sleep(PUBLISH_EVERY).await;
    }
}

/// Longest a progress event waits before it is written to Redis.
const PUBLISH_EVERY: Duration = Duration::from_millis(25);

/// Write the run's events not yet written (a Redis error leaves them for the next call).
async fn publish(s: &RedisStore, run: &Running) {
    let mut published = run.published.lock().await;
    let events = unpublished(run, *published);
    let Some(last) = events.last().map(|e| e.id) else {
        return;
    };
    let Ok(mut c) = s.conn() else { return };
    let mut inv = s.scripts.append.key(job_key(&run.job.id));
    inv.key(events_key(&run.job.id))
        .arg(&run.token)
        .arg(&run.job.id);
    for e in &events {
        inv.arg(e.id).arg(e.kind).arg(e.data());
    }
    // A lost reply is no verdict: the next call sends the same events again and the script
    // skips those it already has.
    match inv.invoke_async::<Vec<String>>(&mut c).await.as_deref() {
        Ok([v]) if v == "ok" => *published = last,
        Ok([v, n]) if v == "gap" => {
            // Redis has fewer events than this run thought: send again from its last one.
            *published = n.parse().unwrap_or(0).min(*published);
        }
        Ok([v, holder]) if v == "superseded" => lost(run, holder),
        Ok(v) => {
            // Ended elsewhere (its lease had lapsed, and another run wrote the final status).
            tracing::warn!(job_id = %run.job.id, reply = ?v, "the job ended on another replica; stopping this run");
            run.job.raise_cancel(CancelCause::LeaseLost);
        }
        Err(e) => tracing::debug!(error = %e, "Redis store: cannot write events yet"),
    }
}

/// The run's lease is lost: another run (`holder`, its token) has taken the job.
fn lost(run: &Running, holder: &str) {
    if run.job.status().is_final() {
        return;
    }
    let replica = holder.split(':').next().unwrap_or("");
    tracing::warn!(job_id = %run.job.id, holder_replica = %replica, "lease lost: another run holds the job; stopping this one");
    run.job.raise_cancel(CancelCause::LeaseLost);
}

/// The run's events after `published`, but the final one.
fn unpublished(run: &Running, published: u64) -> Vec<Arc<JobEvent>> {
    let (events, _) = run.job.events_after(published);
    events.into_iter().filter(|e| !e.is_final()).collect()
}

/// Every third of the lease: this replica's heartbeat, the lease of every job running here,
/// the retention of finished jobs. A renewal Redis did not answer is tried again soon (a
/// stall must not eat the lease); a lease is lost only when another run holds the job.
pub(super) async fn leases(s: Arc<RedisStore>) {
    let period = s.settings.lease / 3;
    let mut next = tokio::time::Instant::now();
    loop {
        tokio::time::sleep_until(next).await;
        let runs: Vec<_> = s
            .running
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .values()
            .cloned()
            .collect();
        let renewed = futures_util::future::join_all(runs.iter().map(|r| renew(&s, r))).await;
        let beat = heartbeat(&s, true).await;
        retain(&s).await;
        let all = beat && renewed.iter().all(|ok| *ok);
        next = tokio::time::Instant::now()
            + if all {
                period
            } else {
                period.min(Duration::from_millis(250))
            };
    }
}

/// Renew one run's lease; whether Redis answered.
async fn renew(s: &RedisStore, run: &Arc<Running>) -> bool {
    let Ok(mut c) = s.conn() else { return false };
    let r: redis::RedisResult<Vec<String>> = s
        .scripts
        .renew
        .key(job_key(&run.job.id))
        .key(QUEUE)
        .arg(&run.token)
        .arg(&run.entry)
        .arg(&s.settings.replica)
        .invoke_async(&mut c)
        .await;
    match r.as_deref() {
        // Still this replica's run (not one that ended here meanwhile)?
        Ok([v, holder]) if v == "lost" && still_running(s, run) => lost(run, holder),
        Ok(_) => {}
        Err(e) => {
            tracing::debug!(job_id = %run.job.id, error = %e, "cannot renew a lease yet");
            return false;
        }
    }
    true
}

fn still_running(s: &RedisStore, run: &Arc<Running>) -> bool {
    s.running(&run.job.id).is_some_and(|r| Arc::ptr_eq(&r, run)) && !run.job.status().is_final()
}

/// This replica's heartbeat (`live`: for one more lease; `false`: it leaves the cluster's
/// capacity); whether Redis answered.
pub(super) async fn heartbeat(s: &RedisStore, live: bool) -> bool {
    let Ok(mut c) = s.conn() else { return false };
    let lease = if live {
        s.settings.lease.as_millis() as u64
    } else {
        0
    };
    let r: redis::RedisResult<Vec<String>> = s
        .scripts
        .heartbeat
        .key(REPLICAS)
        .key(CAPACITIES)
        .arg(&s.settings.replica)
        .arg(capacity_arg(s.settings.capacity))
        .arg(lease)
        .invoke_async(&mut c)
        .await;
    r.is_ok()
}

/// Forget the finished jobs past retention (older than `--keep-secs`, or beyond
/// `--keep-jobs`), with their keys and their sorted-set entries: in batches of 100, at most
/// [`RETAIN_BATCHES`] per call. The keys have no TTL: a key that expired on its own would
/// leave its entries in the sorted sets until the next sweep.
pub(super) async fn retain(s: &RedisStore) {
    for _ in 0..RETAIN_BATCHES {
        match retain_once(s).await {
            Ok(n) if n == RETAIN_BATCH => {}
            Ok(_) => return,
            Err(e) => {
                tracing::debug!(error = %e, "retention sweep failed");
                return;
            }
        }
    }
}

/// Jobs forgotten per [`super::scripts::RETAIN`] call of the sweep.
const RETAIN_BATCH: usize = 100;
/// Most [`RETAIN_BATCH`]es per sweep (a backlog after a burst goes in a few sweeps).
const RETAIN_BATCHES: usize = 20;

/// One batch of the sweep; how many jobs it forgot.
async fn retain_once(s: &RedisStore) -> redis::RedisResult<usize> {
    let Ok(mut c) = s.conn() else { return Ok(0) };
    let before = now_ms().saturating_sub(s.settings.keep_for.as_millis() as u64);
    let mut old: Vec<String> = redis::cmd("ZRANGEBYSCORE")
        .arg(FINISHED)
        .arg("-inf")
        .arg(before)
        .arg("LIMIT")
        .arg(0)
        .arg(RETAIN_BATCH)
        .query_async(&mut c)
        .await?;
    let count: usize = redis::cmd("ZCARD")
        .arg(FINISHED)
        .query_async(&mut c)
        .await?;
    let over = count.saturating_sub(s.settings.keep_jobs).min(RETAIN_BATCH);
    if over > old.len() {
        old = redis::cmd("ZRANGE")
            .arg(FINISHED)
            .arg(0)
            .arg(over - 1)
            .query_async(&mut c)
            .await?;
    }
    forget_finished(s, &mut c, &old).await?;
    Ok(old.len())
}

/// Forget the jobs of these `finished` members (see [`super::scripts::RETAIN`]).
async fn forget_finished(
    s: &RedisStore,
    c: &mut Conn,
    members: &[String],
) -> redis::RedisResult<()> {
    if members.is_empty() {
        return Ok(());
    }
    let mut inv = s.scripts.retain.key(FINISHED);
    inv.key(super::core::hooks_key());
    for m in members {
        let Some((id, oidx, idem)) = finished_member(m) else {
            continue;
        };
        inv.key(job_key(id))
            .key(events_key(id))
            .key(oidx)
            .key(idem)
            .arg(m)
            .arg(id);
    }
    let _: Vec<String> = inv.invoke_async(c).await?;
    Ok(())
}

/// A `finished` member's job id, owner index key and idempotency key (see [`super::scripts`]).
fn finished_member(m: &str) -> Option<(&str, &str, &str)> {
    let (id, rest) = m.split_once('|')?;
    let (len, keys) = rest.split_once('|')?;
    let len: usize = len.parse().ok()?;
    let (oidx, idem) = (keys.get(..len)?, keys.get(len..)?);
    Some((id, oidx, idem))
}

/// What a final write did.
pub(super) enum Written {
    /// This outcome is the job's final status.
    Done,
    /// The job had already ended with this status.
    Final(JobStatus),
    /// A queued job's cancel found it taken by a worker meanwhile.
    Moved,
    /// Redis holds fewer of the run's events than it thought: the last id Redis has.
    Gap(u64),
    /// Another run holds the job now (its token).
    Superseded(String),
}

/// A final write's holder: kept with the final status (a retry recognises its own write)
/// and the webhook delivery's holder.
pub(super) fn new_holder() -> String {
    uuid::Uuid::new_v4().simple().to_string()
}

/// Settle `o` and write it as the job's final status unless another won; on success the local
/// copy ends with it too. `token`: the run's ('' for a queued job's cancel); `expect`: the
/// status the job must still have ('' any); `before`: the run's events not yet written, written
/// in the same script; `holder`: the write's (the same for each retry of one final write).
pub(super) async fn write_final(
    s: &RedisStore,
    job: &Arc<Job>,
    o: Outcome,
    token: &str,
    expect: &str,
    before: &[Arc<JobEvent>],
    holder: &str,
) -> Result<Written, StoreError> {
    let mut c = s.conn()?;
    loop {
        let Some(f) = job.prepare_final(o.clone()) else {
            return Ok(Written::Final(job.status()));
        };
        let mut inv = s.scripts.finish.key(job_key(&job.id));
        inv.key(events_key(&job.id))
            .key(QUEUE)
            .key(format!("{PREFIX}active"))
            .key(FINISHED)
            .key(super::core::hooks_key())
            .key(super::core::idem_key(job.idempotency_key.as_deref()))
            .key(super::core::owner_key(&job.owner))
            .arg(token)
            .arg(&job.id)
            .arg(f.event_id)
            .arg(f.outcome.status.as_str())
            .arg(&f.data)
            .arg(if f.settled_by.is_some() { "1" } else { "0" })
            .arg(expect)
            .arg(s.settings.keep_for.as_millis() as u64)
            .arg(now_ms())
            .arg(s.settings.keep_jobs)
            .arg(now_ms() + s.hook_hold().as_millis() as u64)
            .arg(holder);
        for e in before {
            inv.arg(e.id).arg(e.kind).arg(e.data());
        }
        let r: Vec<String> = inv
            .invoke_async(&mut c)
            .await
            .map_err(|e| StoreError(e.to_string()))?;
        match r.first().map(String::as_str) {
            Some("ok") => {
                // Before the job is final here: once it shows, retention has run.
                if let Err(e) = forget_finished(s, &mut c, &r[1..]).await {
                    tracing::debug!(error = %e, "retention after a final write failed");
                }
                let metrics = &s.settings.metrics;
                let ran = !token.is_empty();
                job.commit_final(f, |status, code| {
                    crate::http::workers::pool::record_finished(metrics, job, ran, status, code);
                });
                s.index.note_finished(job);
                s.deliver_webhook(job.clone(), holder.to_string(), None);
                return Ok(Written::Done);
            }
            Some("cancel") => {
                job.raise_stored_cancel(r.get(1).map(String::as_str).unwrap_or("client"));
            }
            Some("moved") => return Ok(Written::Moved),
            Some("gap") => {
                let n = r.get(1).and_then(|n| n.parse().ok()).unwrap_or(0);
                return Ok(Written::Gap(n));
            }
            Some("superseded") => {
                return Ok(Written::Superseded(r.get(1).cloned().unwrap_or_default()))
            }
            Some("final") => {
                return Ok(Written::Final(super::core::status_of(
                    r.get(1).map(String::as_str).unwrap_or(""),
                )))
            }
            _ => return Ok(Written::Final(job.status())),
        }
    }
}

/// Give a job this replica holds back to the queue (shutdown).
pub(super) async fn hand_back(s: &RedisStore, job: &Arc<Job>) {
    let Some(run) = s.running(&job.id) else {
        return;
    };
    let data = serde_json::json!({
        "id": job.id, "status": "queued", "handed_over": true,
        "reason": CancelCause::HandOver.reason(false),
    })
    .to_string();
    if let Ok(mut c) = s.conn() {
        let mut p = run.published.lock().await;
        let r: redis::RedisResult<Vec<String>> = s
            .scripts
            .hand_back
            .key(job_key(&job.id))
            .key(QUEUE)
            .key(events_key(&job.id))
            .arg(&run.token)
            .arg(&job.id)
            .arg(data)
            .invoke_async(&mut c)
            .await;
        *p = u64::MAX;
        match r {
            Ok(_) => tracing::info!(job_id = %job.id, "handed back to the shared queue"),
            Err(e) => {
                tracing::warn!(job_id = %job.id, error = %e, "cannot hand back; its lease will lapse")
            }
        }
    }
    forget(s, &run);
}

fn forget(s: &RedisStore, run: &Arc<Running>) {
    let mut r = s.running.lock().unwrap_or_else(|e| e.into_inner());
    if r.get(&run.job.id).is_some_and(|x| Arc::ptr_eq(x, run)) {
        r.remove(&run.job.id);
    }
    drop(r);
    if !run.job.status().is_final() {
        s.index.remove(&run.job);
    }
}

impl Finisher for RedisStore {
    fn finish(
        &self,
        job: &Job,
        o: Outcome,
        on_final: &mut dyn FnMut(JobStatus, Option<FailureCode>),
    ) -> Option<(JobStatus, Option<FailureCode>)> {
        let run = self.running(&job.id).filter(|_| !job.sync);
        let Some(run) = run else {
            return self.index.finish_job(job, o, on_final);
        };
        // On a worker thread: the write runs on the runtime, the worker waits for it (not
        // forever: a runtime that is shutting down never runs it). In the job's span.
        let me = self.myself()?;
        let (tx, rx) = std::sync::mpsc::channel();
        let write = async move {
            finish_run(&me, &run, o).await;
            let _ = tx.send(());
        };
        self.rt.spawn(tracing::Instrument::in_current_span(write));
        let _ = rx.recv_timeout(self.settings.lease + Duration::from_secs(5));
        None
    }
}

/// End a run: hand it back (shutdown), drop it (lease lost), or flush its events and write
/// its final status, retrying while Redis is unreachable for up to a lease.
async fn finish_run(s: &RedisStore, run: &Arc<Running>, o: Outcome) {
    let job = &run.job;
    match job.cancel_cause() {
        Some(CancelCause::HandOver) => return hand_back(s, job).await,
        Some(CancelCause::LeaseLost) => return forget(s, run),
        Some(
            CancelCause::Client
            | CancelCause::ClientGone
            | CancelCause::Timeout
            | CancelCause::Shutdown,
        )
        | None => {}
    }
    let give_up = tokio::time::Instant::now() + s.settings.lease;
    let mut backoff = Duration::from_millis(50);
    // One holder for every try: a try whose reply was lost is recognised by the next.
    let holder = new_holder();
    loop {
        // The events not yet written go in the final script (one round trip).
        let mut published = run.published.lock().await;
        let before = unpublished(run, *published);
        match write_final(s, job, o.clone(), &run.token, "", &before, &holder).await {
            Ok(Written::Done) => {
                *published = before.last().map_or(*published, |e| e.id);
                break;
            }
            Ok(Written::Gap(n)) => {
                // Send again from Redis's last event (at most once per event missing).
                if n >= *published {
                    tracing::warn!(job_id = %job.id, "final write: Redis holds events this run did not send; giving up the run");
                    break;
                }
                *published = n;
            }
            Ok(Written::Superseded(holder)) => {
                let replica = holder.split(':').next().unwrap_or("").to_string();
                tracing::warn!(job_id = %job.id, holder_replica = %replica, "final status not written: another run holds the job");
                break;
            }
            Ok(Written::Final(_) | Written::Moved) => break,
            Err(e) if tokio::time::Instant::now() < give_up => {
                drop(published);
                tracing::warn!(job_id = %job.id, error = %e.0, "cannot write the final status yet");
                tokio::time::sleep(backoff).await;
                backoff = (backoff * 2).min(Duration::from_secs(2));
            }
            Err(e) => {
                tracing::error!(job_id = %job.id, error = %e.0, "final status not written; the job will run again elsewhere");
                break;
            }
        }
    }
    forget(s, run);
}
