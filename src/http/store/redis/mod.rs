//! The Redis store: one queue, the jobs and their events shared by every replica pointed at
//! the same Redis, each replica keeping its own pool of worker threads.
//!
//! * The queue is a stream with one consumer group; a replica with a free worker reads an
//!   entry, claims the job (a fencing token per run) and keeps a lease on the entry
//!   (renewed every third of `--lease-timeout`). An entry idle for longer (its replica died)
//!   is reclaimed by another replica and the job runs again, up to `--max-attempts` runs.
//!   A replica with a free worker reads the queue's next entry in the submit script itself,
//!   so a job submitted there starts without a trip through the feeder.
//! * A job's events go to a per-job stream whose entry ids are the SSE ids, so any replica
//!   serves `GET`, SSE (with exact `Last-Event-ID` resumption) and the exports from a copy it
//!   rebuilds from the stream and keeps in step (`follow.rs`).
//! * Every change is one Lua script ([`scripts`]): the first final status wins, a cancel
//!   answered 202 is honoured, a superseded run cannot write.
//! * Redis down: submissions and reads answer 503, `/readyz` is not ready; the connection
//!   manager reconnects with backoff. Running jobs finish when it returns (or are rerun).
//! * Redis slow (a reply later than the 2 s response timeout): the command may still run, so
//!   every script is idempotent and sent again until Redis answers; a run is given up only
//!   when another run holds the job. A submission is answered once its outcome is known.
//! * The queue limit is the cluster's: `workers + queue` summed over the live replicas
//!   (heartbeats every third of the lease).
mod core;
mod follow;
mod hooks;
mod run;
pub mod scripts;
pub mod target;

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use futures_util::future::{BoxFuture, FutureExt};
use target::{Conn, Purpose, Target};

use self::core::{
    ambiguous, capacity_arg, events_key, hooks_key, idem_key, job_key, now_ms, open_target,
    owner_key, refused_credentials, status_of, Running, Submission, Taker, CLOCK_MARGIN,
    WAIT_TIMEOUT,
};
pub use self::core::{
    submit_window, RedisSettings, RedisStore, CAPACITIES, GROUP, PREFIX, QUEUE, REPLICAS,
};
use tokio::sync::Notify;

use super::{JobIndex, JobStore, ListQuery, NewJob, StoreError};
use crate::http::jobs::{CancelCause, Job};
use crate::http::webhooks::{Pending, Webhooks};
use crate::http::workers::pool::{CancelResult, Pool, SubmitError};

impl RedisStore {
    /// Connect (in the background: Redis may be down now) and start taking jobs.
    pub async fn start(
        settings: RedisSettings,
        pool: Pool,
        index: Arc<JobIndex>,
        webhooks: Arc<Webhooks>,
    ) -> Result<Arc<Self>, StoreError> {
        let target = open_target(&settings)?;
        if let Some(why) = refused_credentials(&target).await {
            return Err(StoreError(why));
        }
        let sentinel = matches!(target, Target::Sentinel(_));
        let store = Arc::new_cyclic(|me| Self {
            settings,
            target,
            conn: Mutex::new(None),
            generation: AtomicU64::new(0),
            master: Mutex::new(None),
            scripts: scripts::Scripts::default(),
            pool: pool.clone(),
            index,
            running: Mutex::new(HashMap::new()),
            followers: Mutex::new(HashMap::new()),
            free: Notify::new(),
            taking: AtomicUsize::new(0),
            closed: AtomicBool::new(false),
            rt: tokio::runtime::Handle::current(),
            me: me.clone(),
            webhooks,
        });
        let weak = Arc::downgrade(&store);
        pool.attach(
            store.clone(),
            Arc::new(move || {
                if let Some(s) = weak.upgrade() {
                    s.free.notify_one();
                }
            }),
        );
        // The first connection is awaited briefly so that a healthy start is ready at once.
        let _ = tokio::time::timeout(Duration::from_secs(2), store.connect()).await;
        tokio::spawn(run::connector(store.clone()));
        tokio::spawn(run::feeder(store.clone()));
        tokio::spawn(run::leases(store.clone()));
        tokio::spawn(follow::notifications(store.clone()));
        tokio::spawn(hooks::sweeper(store.clone()));
        if sentinel {
            tokio::spawn(run::sentinel_watch(store.clone()));
        }
        Ok(store)
    }

    /// Connect if not connected (and create the queue's group).
    async fn connect(&self) -> Result<Conn, StoreError> {
        if let Some(c) = self.conn.lock().unwrap_or_else(|e| e.into_inner()).clone() {
            return Ok(c);
        }
        self.reconnect().await
    }

    /// A new connection (and the queue's group), in place of the current one.
    async fn reconnect(&self) -> Result<Conn, StoreError> {
        let master = self.target.master_addr().await;
        let mut c = self
            .target
            .connect(Purpose::Commands)
            .await
            .map_err(|e| StoreError(e.to_string()))?;
        run::ensure_group(&mut c).await?;
        *self.conn.lock().unwrap_or_else(|e| e.into_inner()) = Some(c.clone());
        let moved = {
            let mut m = self.master.lock().unwrap_or_else(|e| e.into_inner());
            let moved = m.is_some() && *m != master;
            *m = master.clone();
            moved
        };
        if moved {
            self.generation.fetch_add(1, Ordering::SeqCst);
            tracing::warn!(master = %master.unwrap_or_default(), "the Sentinels name a new master: connected to it");
        }
        tracing::info!(replica = %self.settings.replica, "connected to the Redis store");
        Ok(c)
    }

    fn myself(&self) -> Option<Arc<Self>> {
        self.me.upgrade()
    }

    /// The connection, or 503.
    fn conn(&self) -> Result<Conn, StoreError> {
        self.conn
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
            .ok_or_else(|| StoreError("not connected to Redis".into()))
    }

    fn running(&self, id: &str) -> Option<Arc<Running>> {
        self.running
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(id)
            .cloned()
    }

    async fn submit_inner(
        &self,
        n: NewJob,
        hook: Option<Pending>,
    ) -> Result<(Arc<Job>, bool), SubmitError> {
        if self.closed.load(Ordering::SeqCst) {
            return Err(SubmitError::ShuttingDown);
        }
        let mut c = self.conn().map_err(|e| SubmitError::Unavailable(e.0))?;
        let sub = Submission::of(n, hook.map(|h| h.url().clone()));
        // A free worker here takes the job in the same script (no trip through the feeder).
        let taker = self.reserve_taker();
        let r = self.submit_resolved(&mut c, &sub, &taker).await;
        // Only an accepted job can use the reserved worker (see `start_taken`).
        if !matches!(r.as_deref().map(<[String]>::first), Ok(Some(v)) if v == "new") {
            self.release_worker(taker.here);
        }
        self.submitted(sub.job, &r?, taker).await
    }

    /// Run the submit script until its outcome is known. A reply lost to a timeout leaves
    /// it unknown (Redis may run the script later): the same submission is sent again (the
    /// script is idempotent) until Redis answers or the script's "not after" time (plus the
    /// clock margin) has passed, after which Redis refuses it: so a 503 means not stored.
    async fn submit_resolved(
        &self,
        c: &mut Conn,
        sub: &Submission,
        taker: &Taker,
    ) -> Result<Vec<String>, SubmitError> {
        let window = self.settings.submit_window;
        let not_after = now_ms() + window.as_millis() as u64;
        let give_up = tokio::time::Instant::now() + window + CLOCK_MARGIN;
        let mut backoff = Duration::from_millis(50);
        let mut tries = 0u32;
        loop {
            tries += 1;
            match self.invoke_submit(c, sub, taker, not_after).await {
                Ok(r) if r.first().map(String::as_str) == Some("expired") => {
                    return Err(SubmitError::Unavailable(
                        "Redis answered too late; the job was not stored".into(),
                    ))
                }
                Ok(r)
                    if r.first().map(String::as_str) == Some("new")
                        && !self.replicated(c).await =>
                {
                    return Err(SubmitError::Unavailable(format!(
                        "job {} is stored on the Redis master but not confirmed on {} replica(s) within {WAIT_TIMEOUT:?}: it may still run (a retry with the same Idempotency-Key finds it)",
                        sub.job.id, self.settings.wait_replicas
                    )));
                }
                Ok(r) => {
                    if tries > 1 {
                        tracing::info!(job_id = %sub.job.id, tries, verdict = %r.first().map_or("", |v| v), "submission resolved after a lost reply");
                    }
                    return Ok(r);
                }
                Err(e) if !ambiguous(&e) => return Err(SubmitError::Unavailable(e.to_string())),
                Err(e) if tokio::time::Instant::now() >= give_up => {
                    tracing::warn!(job_id = %sub.job.id, error = %e, "Redis did not answer a submission in time; it was not stored");
                    return Err(SubmitError::Unavailable(format!(
                        "Redis did not answer within {window:?} ({e}); the job was not stored"
                    )));
                }
                Err(e) => {
                    tracing::debug!(job_id = %sub.job.id, error = %e, "submission outcome unknown; asking again");
                    tokio::time::sleep(backoff).await;
                    backoff = (backoff * 2).min(Duration::from_millis(500));
                }
            }
        }
    }

    /// Whether `--redis-wait-replicas` replicas hold every write of `c` so far (`WAIT`;
    /// true at once when none is asked for).
    async fn replicated(&self, c: &mut Conn) -> bool {
        let n = self.settings.wait_replicas;
        if n == 0 {
            return true;
        }
        let acked: redis::RedisResult<u32> = redis::cmd("WAIT")
            .arg(n)
            .arg(WAIT_TIMEOUT.as_millis() as u64)
            .query_async(c)
            .await;
        match acked {
            Ok(a) if a >= n => true,
            Ok(a) => {
                tracing::warn!(
                    acked = a,
                    wanted = n,
                    "a submission is not on enough Redis replicas"
                );
                false
            }
            Err(e) => {
                tracing::warn!(error = %e, "WAIT for the Redis replicas failed");
                false
            }
        }
    }

    /// A worker of this replica for the job being submitted, with its run's fencing token,
    /// if one is free.
    fn reserve_taker(&self) -> Taker {
        let here = self.reserve_worker();
        let token = if here {
            run::new_token(self)
        } else {
            String::new()
        };
        Taker { here, token }
    }

    /// The submit script: records the job, or answers an existing one or a refusal.
    async fn invoke_submit(
        &self,
        c: &mut Conn,
        sub: &Submission,
        taker: &Taker,
        not_after: u64,
    ) -> redis::RedisResult<Vec<String>> {
        let job = &sub.job;
        let consumer = if taker.here {
            self.settings.replica.as_str()
        } else {
            ""
        };
        self.scripts
            .submit
            .key(job_key(&job.id))
            .key(events_key(&job.id))
            .key(QUEUE)
            .key(sub.idem.clone().unwrap_or_else(|| idem_key(None)))
            .key(owner_key(&job.owner))
            .key(format!("{PREFIX}active"))
            .key(format!("{PREFIX}seq"))
            .key(hooks_key())
            .key(CAPACITIES)
            .arg(&job.id)
            .arg(&sub.meta)
            .arg(&sub.queued)
            .arg(capacity_arg(self.settings.capacity))
            .arg(if sub.idem.is_some() { "1" } else { "0" })
            .arg(if sub.callback { "1" } else { "0" })
            .arg(self.webhooks.config.max_pending)
            .arg(consumer)
            .arg(&taker.token)
            .arg(not_after)
            .arg(&self.settings.replica)
            .invoke_async(c)
            .await
    }

    /// The answer of a submission from the script's reply (`new`, `existing`, `hooks_full`
    /// or a full queue).
    async fn submitted(
        &self,
        job: Arc<Job>,
        r: &[String],
        taker: Taker,
    ) -> Result<(Arc<Job>, bool), SubmitError> {
        let metrics = &self.settings.metrics;
        match r.first().map(String::as_str) {
            Some("new") => {
                metrics.job_accepted();
                // Kept here as it is (queued, in step): reads on this replica need no load.
                let job = self.keep_copy(job);
                let taken = r.get(2..).unwrap_or_default();
                self.start_taken(taken, job.clone(), taker.token, taker.here)
                    .await;
                Ok((job, true))
            }
            Some("existing") => {
                let id = r.get(1).cloned().unwrap_or_default();
                self.existing(&id, job.fingerprint).await
            }
            Some("hooks_full") => Err(SubmitError::WebhooksBusy),
            _ => {
                metrics.job_rejected("queue_full");
                let active: usize = r.get(1).and_then(|a| a.parse().ok()).unwrap_or(0);
                let workers = self.pool.workers().max(1);
                // The cluster's workers are not known here: the queue ahead per worker is
                // over-estimated, never under.
                Err(SubmitError::QueueFull(
                    self.pool.retry_after(active.saturating_sub(workers)),
                ))
            }
        }
    }

    /// The job an `Idempotency-Key` already names, if the body is the same.
    async fn existing(&self, id: &str, fingerprint: u64) -> Result<(Arc<Job>, bool), SubmitError> {
        match self.get_inner(id).await {
            Ok(Some(j)) if j.fingerprint == fingerprint => Ok((j, false)),
            Ok(Some(_)) => Err(SubmitError::IdempotencyMismatch),
            Ok(None) => Err(SubmitError::Unavailable(
                "the job of this Idempotency-Key was just evicted; retry".into(),
            )),
            Err(e) => Err(SubmitError::Unavailable(e.0)),
        }
    }

    /// Workers free for the feeder: the pool's, less those submissions are taking.
    fn free_workers(&self) -> usize {
        self.pool
            .free_workers()
            .saturating_sub(self.taking.load(Ordering::SeqCst))
    }

    /// Reserve a free worker for a job being submitted (false: none is free).
    fn reserve_worker(&self) -> bool {
        let taking = self.taking.fetch_add(1, Ordering::SeqCst);
        if self.pool.free_workers() > taking && !self.closed.load(Ordering::SeqCst) {
            return true;
        }
        self.taking.fetch_sub(1, Ordering::SeqCst);
        false
    }

    fn release_worker(&self, reserved: bool) {
        if reserved {
            self.taking.fetch_sub(1, Ordering::SeqCst);
            self.free.notify_one();
        }
    }

    /// After a submission: start the run its script claimed here (`run`, entry), or claim
    /// the older job it read from the queue (`other`, entry, id); then free the reservation.
    async fn start_taken(&self, taken: &[String], job: Arc<Job>, token: String, reserved: bool) {
        let Some(me) = self.myself() else {
            return self.release_worker(reserved);
        };
        match taken {
            [v, entry] if v == "run" => {
                let claimed = run::Claimed {
                    token,
                    entry: entry.clone(),
                    attempts: 1,
                    cancel: String::new(),
                };
                run::start(&me, job, claimed).await;
                self.release_worker(reserved);
            }
            [v, entry, id] if v == "other" => {
                let (entry, id) = (entry.clone(), id.clone());
                tokio::spawn(async move {
                    run::take(&me, &entry, &id, run::Mode::Fresh).await;
                    me.release_worker(reserved);
                });
            }
            _ => self.release_worker(reserved),
        }
    }

    async fn list_inner(&self, q: ListQuery<'_>) -> Result<(Vec<Arc<Job>>, bool), StoreError> {
        let mut c = self.conn()?;
        let key = owner_key(q.owner);
        let mut max = q.before.map_or("+inf".to_string(), |b| format!("({b}"));
        let mut out = Vec::new();
        // Pages of ids, newest first, until `limit + 1` jobs pass the status filter.
        for _ in 0..20 {
            let ids: Vec<(String, u64)> = redis::cmd("ZREVRANGEBYSCORE")
                .arg(&key)
                .arg(&max)
                .arg("-inf")
                .arg("WITHSCORES")
                .arg("LIMIT")
                .arg(0)
                .arg(100)
                .query_async(&mut c)
                .await
                .map_err(|e| StoreError(e.to_string()))?;
            let Some((_, last)) = ids.last() else { break };
            max = format!("({last}");
            for (id, _) in &ids {
                match self.get_inner(id).await? {
                    Some(j) if q.status.is_none_or(|s| j.status() == s) => out.push(j),
                    Some(_) => {}
                    None => {
                        let _: Result<(), _> = redis::cmd("ZREM")
                            .arg(&key)
                            .arg(id)
                            .query_async(&mut c)
                            .await;
                    }
                }
                if out.len() > q.limit {
                    out.truncate(q.limit);
                    return Ok((out, true));
                }
            }
        }
        Ok((out, false))
    }

    async fn cancel_inner(
        &self,
        job: &Arc<Job>,
        cause: CancelCause,
    ) -> Result<CancelResult, StoreError> {
        let mut c = self.conn()?;
        for _ in 0..3 {
            let r: Vec<String> = self
                .scripts
                .cancel
                .key(job_key(&job.id))
                .arg(cause.as_str())
                .arg(&job.id)
                .invoke_async(&mut c)
                .await
                .map_err(|e| StoreError(e.to_string()))?;
            match r.first().map(String::as_str) {
                Some("queued") => {
                    let o = job.cancelled_outcome(cause, true);
                    let holder = run::new_holder();
                    match run::write_final(self, job, o, "", "queued", &[], &holder).await? {
                        run::Written::Done => return Ok(CancelResult::Cancelled),
                        run::Written::Final(s) => return Ok(CancelResult::AlreadyFinished(s)),
                        run::Written::Moved => continue,
                        run::Written::Superseded(_) => continue,
                        run::Written::Gap(_) => {
                            // This copy is behind the stream: catch up, then ask again.
                            follow::catch_up(self, job).await;
                            continue;
                        }
                    }
                }
                Some("requested") => {
                    if let Some(r) = self.running(&job.id) {
                        r.job.raise_stored_cancel(cause.as_str());
                    }
                    return Ok(CancelResult::Requested);
                }
                Some("final") => {
                    return Ok(CancelResult::AlreadyFinished(status_of(
                        r.get(1).map(String::as_str).unwrap_or(""),
                    )))
                }
                _ => return Ok(CancelResult::AlreadyFinished(job.status())),
            }
        }
        Ok(CancelResult::Requested)
    }

    async fn close_inner(&self) -> usize {
        self.closed.store(true, Ordering::SeqCst);
        // This replica's capacity leaves the cluster's now.
        run::heartbeat(self, false).await;
        self.free.notify_waiters();
        let queued = self.pool.take_shared_queued();
        let n = queued.len();
        for job in queued {
            run::hand_back(self, &job).await;
        }
        let local = self.pool.close();
        self.index.forget_shared_active();
        n + local
    }
}

impl JobStore for RedisStore {
    fn kind(&self) -> &'static str {
        "redis"
    }
    fn submit(
        &self,
        n: NewJob,
        hook: Option<Pending>,
    ) -> BoxFuture<'_, Result<(Arc<Job>, bool), SubmitError>> {
        self.submit_inner(n, hook).boxed()
    }
    fn get<'a>(&'a self, id: &'a str) -> BoxFuture<'a, Result<Option<Arc<Job>>, StoreError>> {
        self.get_inner(id).boxed()
    }
    fn idempotent<'a>(
        &'a self,
        key: &'a str,
    ) -> BoxFuture<'a, Result<Option<Arc<Job>>, StoreError>> {
        async move {
            let mut c = self.conn()?;
            let id: Option<String> = redis::cmd("GET")
                .arg(idem_key(Some(key)))
                .query_async(&mut c)
                .await
                .map_err(|e| StoreError(e.to_string()))?;
            match id {
                Some(id) => self.get_inner(&id).await,
                None => Ok(None),
            }
        }
        .boxed()
    }
    fn list<'a>(&'a self, q: ListQuery<'a>) -> BoxFuture<'a, Result<super::Page, StoreError>> {
        self.list_inner(q).boxed()
    }
    fn cancel<'a>(
        &'a self,
        job: &'a Arc<Job>,
        cause: CancelCause,
    ) -> BoxFuture<'a, Result<CancelResult, StoreError>> {
        self.cancel_inner(job, cause).boxed()
    }
    fn ready(&self) -> BoxFuture<'_, Result<(), StoreError>> {
        async move {
            let mut c = self.conn()?;
            let cmd = redis::cmd("PING");
            let ping = cmd.query_async::<String>(&mut c);
            match tokio::time::timeout(Duration::from_millis(500), ping).await {
                Ok(Ok(_)) => Ok(()),
                Ok(Err(e)) => Err(StoreError(e.to_string())),
                Err(_) => Err(StoreError("Redis did not answer PING within 0.5 s".into())),
            }
        }
        .boxed()
    }
    fn local(&self) -> &Arc<JobIndex> {
        &self.index
    }
    fn close(&self) -> BoxFuture<'_, usize> {
        self.close_inner().boxed()
    }
    fn shutdown_cause(&self) -> CancelCause {
        CancelCause::HandOver
    }
    fn shared_queue(&self) -> BoxFuture<'_, Option<super::SharedQueue>> {
        async move {
            let mut c = self.conn().ok()?;
            let mut inv = self.scripts.depth.key(QUEUE);
            inv.key(CAPACITIES);
            let r = inv.invoke_async::<Vec<String>>(&mut c);
            let r = tokio::time::timeout(Duration::from_millis(500), r)
                .await
                .ok()?
                .ok()?;
            let n = |i: usize| r.get(i).and_then(|v| v.parse::<usize>().ok()).unwrap_or(0);
            Some(super::SharedQueue {
                depth: n(0),
                workers: n(1),
                capacity: n(2),
            })
        }
        .boxed()
    }
}
