//! Copies of shared jobs: rebuilt from Redis on first read, then kept in step by a follower
//! woken by the `notify` channel (and every second, should a notification be lost).
use std::collections::HashMap;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use futures_util::StreamExt;
use redis::streams::StreamRangeReply;
use tokio::sync::Notify;

use super::core::{events_key, job_key, RedisStore};
use crate::http::jobs::{Job, JobMeta};
use crate::http::store::StoreError;

/// Apply the events of `reply` to `job`; whether it is now final.
fn apply(job: &Job, reply: &StreamRangeReply) -> bool {
    let mut done = false;
    for e in &reply.ids {
        let seq = e.id.rsplit('-').next().and_then(|s| s.parse::<u64>().ok());
        let (Some(seq), Some(kind), Some(data)) =
            (seq, e.get::<String>("kind"), e.get::<String>("data"))
        else {
            continue;
        };
        done = job.apply_event(seq, &kind, &data);
    }
    done
}

/// The job as stored in Redis, with every event written so far (`None`: no such job); one
/// round trip.
pub(super) async fn load(s: &RedisStore, id: &str) -> Result<Option<Arc<Job>>, StoreError> {
    let mut c = s.conn()?;
    let (h, reply): (HashMap<String, String>, StreamRangeReply) = redis::pipe()
        .cmd("HGETALL")
        .arg(job_key(id))
        .cmd("XRANGE")
        .arg(events_key(id))
        .arg("-")
        .arg("+")
        .query_async(&mut c)
        .await
        .map_err(|e| StoreError(e.to_string()))?;
    let (Some(meta), Some(seq)) = (h.get("meta"), h.get("seq")) else {
        return Ok(None);
    };
    let Ok(meta) = serde_json::from_str::<JobMeta>(meta) else {
        return Err(StoreError(format!("job {id}: unreadable meta")));
    };
    let hook = h.get("hook").and_then(|r| serde_json::from_str(r).ok());
    let job = Job::restore(meta, seq.parse().unwrap_or(0), hook);
    apply(&job, &reply);
    Ok(Some(job))
}

/// What [`catch_up`] found.
pub(super) enum Caught {
    /// New events, applied; whether the job is now final.
    Applied(bool),
    /// No new event.
    Nothing,
}

/// Apply to `job` the events written since its last one (`None`: Redis did not answer).
pub(super) async fn catch_up(s: &RedisStore, job: &Job) -> Option<Caught> {
    let mut c = s.conn().ok()?;
    let reply: StreamRangeReply = redis::cmd("XRANGE")
        .arg(events_key(&job.id))
        .arg(format!("0-{}", job.next_event_id()))
        .arg("+")
        .query_async(&mut c)
        .await
        .ok()?;
    Some(if reply.ids.is_empty() {
        Caught::Nothing
    } else {
        Caught::Applied(apply(job, &reply))
    })
}

impl RedisStore {
    /// The job: this replica's copy, or one rebuilt from Redis and followed from now on.
    pub(super) async fn get_inner(
        self: &RedisStore,
        id: &str,
    ) -> Result<Option<Arc<Job>>, StoreError> {
        if let Some(j) = self.index.get(id) {
            refresh_webhook(self, &j).await;
            return Ok(Some(j));
        }
        let Some(job) = load(self, id).await? else {
            return Ok(None);
        };
        Ok(Some(self.keep_copy(job)))
    }

    /// Put a copy in the index (unless one is there: that one is returned) and follow it
    /// until it is final.
    pub(super) fn keep_copy(&self, job: Arc<Job>) -> Arc<Job> {
        let stored = self.index.insert(job.clone());
        if Arc::ptr_eq(&stored, &job) {
            if job.status().is_final() {
                self.index.note_finished(&job);
            } else if let Some(me) = self.myself() {
                tokio::spawn(follow(me, job));
            }
        }
        stored
    }
}

/// Read the webhook record of a copy again, unless its delivery is final or runs here.
async fn refresh_webhook(s: &RedisStore, job: &Job) {
    let Some(w) = job.webhook.get().filter(|w| !w.is_final() && !w.is_local()) else {
        return;
    };
    let Ok(mut c) = s.conn() else { return };
    let r: Result<Option<String>, _> = redis::cmd("HGET")
        .arg(job_key(&job.id))
        .arg("hook")
        .query_async(&mut c)
        .await;
    if let Some(r) = r.ok().flatten().and_then(|r| serde_json::from_str(&r).ok()) {
        w.refresh(r);
    }
}

/// Keep `job` (a copy in the index) in step with Redis until it is final, replaced or gone.
async fn follow(s: Arc<RedisStore>, job: Arc<Job>) {
    let wake = Arc::new(Notify::new());
    s.followers
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(job.id.clone(), wake.clone());
    loop {
        let _ = tokio::time::timeout(Duration::from_secs(1), wake.notified()).await;
        let still = s.index.get(&job.id).is_some_and(|j| Arc::ptr_eq(&j, &job));
        // Run here (now or since): the run keeps this object in step itself.
        if !still || s.running(&job.id).is_some() || job.status().is_final() {
            break;
        }
        match catch_up(&s, &job).await {
            Some(Caught::Applied(true)) => {
                s.index.note_finished(&job);
                break;
            }
            Some(Caught::Nothing) if gone(&s, &job.id).await => {
                s.index.remove(&job);
                break;
            }
            Some(Caught::Applied(false) | Caught::Nothing) | None => {}
        }
    }
    let mut f = s.followers.lock().unwrap_or_else(|e| e.into_inner());
    if f.get(&job.id).is_some_and(|w| Arc::ptr_eq(w, &wake)) {
        f.remove(&job.id);
    }
}

/// Whether the job's hash is gone from Redis (evicted); `false` if Redis does not answer.
async fn gone(s: &RedisStore, id: &str) -> bool {
    let Ok(mut c) = s.conn() else { return false };
    let exists: Result<bool, _> = redis::cmd("EXISTS")
        .arg(job_key(id))
        .query_async(&mut c)
        .await;
    exists == Ok(false)
}

/// Listen to the `notify` channel: wake followers on new events, raise the cancel flag of a
/// job running here when a cancel is asked on any replica. Reconnects on its own.
pub(super) async fn notifications(s: Arc<RedisStore>) {
    let mut backoff = Duration::from_millis(100);
    loop {
        let generation = s.generation.load(Ordering::SeqCst);
        let ps = match s.target.server().await {
            Ok(client) => client.get_async_pubsub().await,
            Err(e) => Err(e),
        };
        match ps {
            Ok(mut ps) => {
                if ps.subscribe("uavplan:notify").await.is_ok() {
                    backoff = Duration::from_millis(100);
                    let mut msgs = ps.on_message();
                    // Until the connection ends, or the store moved to another server.
                    while s.generation.load(Ordering::SeqCst) == generation {
                        let m =
                            match tokio::time::timeout(Duration::from_secs(1), msgs.next()).await {
                                Ok(Some(m)) => m,
                                Ok(None) => break,
                                Err(_) => continue,
                            };
                        let Ok(p) = m.get_payload::<String>() else {
                            continue;
                        };
                        dispatch(&s, &p);
                    }
                }
            }
            Err(e) => tracing::debug!(error = %e, "Redis notifications: cannot connect"),
        }
        tokio::time::sleep(backoff).await;
        backoff = (backoff * 2).min(Duration::from_secs(2));
    }
}

fn dispatch(s: &RedisStore, payload: &str) {
    let mut parts = payload.split(' ');
    match (parts.next(), parts.next(), parts.next()) {
        (Some("e"), Some(id), _) => {
            let f = s.followers.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(w) = f.get(id) {
                w.notify_one();
            }
        }
        (Some("c"), Some(id), Some(cause)) => {
            if let Some(r) = s.running(id) {
                r.job.raise_stored_cancel(cause);
            }
        }
        _ => {}
    }
}
