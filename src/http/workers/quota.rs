//! Per-key share of the job queue (`--key-queue-share`): with API keys configured, one key
//! holds at most [`KeyShare::limit`] jobs queued or running on this replica (`POST /v1/plans`
//! and `POST /v1/solve` together); beyond it 429 `key_queue_full`. The two job routes answer
//! with the IETF RateLimit draft's fields (draft-ietf-httpapi-ratelimit-headers-12), so a
//! client can pace itself before it is refused:
//!
//! * `RateLimit-Policy: "queue";q=LIMIT;qu="concurrent-requests"`;
//! * `RateLimit: "queue";a=AVAILABLE` (and `;w=SECONDS` when none is left: the estimated wait
//!   for a slot, equal to `Retry-After` on a 429). The draft-11 names `r` and `t` are sent
//!   too, with the same values (each revision ignores the other's parameters).
//!
//! The pool starts the queued job of the key with the fewest jobs running (see
//! [`crate::http::workers::pool`]), so another key's job waits for at most one solve to end, whatever one
//! key has queued.
use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard, Weak};
use std::time::Duration;

use axum::http::{HeaderName, HeaderValue};

use crate::http::jobs::Job;

/// The policy's name in the RateLimit fields.
pub const POLICY: &str = "queue";

/// The `RateLimit-Policy` field.
pub static RATELIMIT_POLICY: HeaderName = HeaderName::from_static("ratelimit-policy");
/// The `RateLimit` field.
pub static RATELIMIT: HeaderName = HeaderName::from_static("ratelimit");

/// A key's jobs on this replica: accepted ones (weak: a finished, evicted job is freed) and
/// submissions under way.
#[derive(Default)]
struct Held {
    jobs: Vec<Weak<Job>>,
    reserved: usize,
}

impl Held {
    /// Forget the jobs that have ended (or were dropped); how many are still held.
    fn prune(&mut self) -> usize {
        self.jobs
            .retain(|w| w.upgrade().is_some_and(|j| !j.status().is_final()));
        self.jobs.len() + self.reserved
    }
}

/// The per-key counts and their limit.
pub struct KeyShare {
    limit: usize,
    held: Mutex<HashMap<Arc<str>, Held>>,
}

/// A slot taken for a submission; given back on drop unless [`Reservation::accept`]ed.
pub struct Reservation {
    share: Arc<KeyShare>,
    key: Arc<str>,
}

impl KeyShare {
    /// `share` of `capacity` (workers + queue) per key, at least one job.
    pub fn new(share: f64, capacity: usize) -> Self {
        Self {
            limit: ((share * capacity as f64).floor() as usize).max(1),
            held: Mutex::new(HashMap::new()),
        }
    }

    /// Most jobs one key may hold queued or running on this replica.
    pub fn limit(&self) -> usize {
        self.limit
    }

    fn lock(&self) -> MutexGuard<'_, HashMap<Arc<str>, Held>> {
        self.held.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Take a slot for a submission of `key`; `None` when the key holds its limit.
    pub fn reserve(self: &Arc<Self>, key: &Arc<str>) -> Option<Reservation> {
        let mut m = self.lock();
        let h = m.entry(key.clone()).or_default();
        if h.prune() >= self.limit {
            return None;
        }
        h.reserved += 1;
        Some(Reservation {
            share: self.clone(),
            key: key.clone(),
        })
    }

    /// Slots `key` has left now.
    pub fn available(&self, key: &Arc<str>) -> usize {
        let mut m = self.lock();
        let held = m.get_mut(key).map_or(0, Held::prune);
        if held == 0 {
            m.remove(key);
        }
        self.limit.saturating_sub(held)
    }

    /// The RateLimit fields for `key`; `wait`: the estimated wait for a slot when none is left.
    pub fn fields(&self, key: &Arc<str>, wait: Duration) -> [(HeaderName, HeaderValue); 2] {
        let policy = format!(r#""{POLICY}";q={};qu="concurrent-requests""#, self.limit);
        let a = self.available(key);
        let limit = if a == 0 {
            let w = wait.as_secs_f64().ceil().max(1.0) as u64;
            format!(r#""{POLICY}";a=0;w={w};r=0;t={w}"#)
        } else {
            format!(r#""{POLICY}";a={a};r={a}"#)
        };
        [
            (RATELIMIT_POLICY.clone(), value(policy)),
            (RATELIMIT.clone(), value(limit)),
        ]
    }
}

fn value(s: String) -> HeaderValue {
    HeaderValue::try_from(s).expect("the RateLimit fields are ASCII")
}

impl Reservation {
    /// The submission ended with `job` (`new`: accepted now, not an idempotent replay):
    /// the slot becomes the job's until it ends.
    pub fn accept(self, job: &Arc<Job>, new: bool) {
        let mut m = self.share.lock();
        if let Some(h) = m.get_mut(&self.key) {
            if new {
                h.jobs.push(Arc::downgrade(job));
            }
        }
        // `drop` gives the reservation back.
    }
}

impl Drop for Reservation {
    fn drop(&mut self) {
        let mut m = self.share.lock();
        if let Some(h) = m.get_mut(&self.key) {
            h.reserved = h.reserved.saturating_sub(1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::http::jobs::CancelCause;
    use crate::scenario::Scenario;

    fn job() -> Arc<Job> {
        let sc = Scenario::from_json(r#"{"start":[0,0],"goal":[1,1],"speed":1}"#).unwrap();
        Job::new(sc, Duration::from_secs(1), 0, None, false, None)
    }

    #[test]
    fn a_key_holds_at_most_its_share_until_its_jobs_end() {
        let share = Arc::new(KeyShare::new(0.3, 10));
        assert_eq!(share.limit(), 3);
        let (a, b): (Arc<str>, Arc<str>) = ("a".into(), "b".into());
        let jobs: Vec<_> = (0..3).map(|_| job()).collect();
        for j in &jobs {
            share.reserve(&a).expect("under the limit").accept(j, true);
        }
        assert!(share.reserve(&a).is_none());
        assert_eq!(share.available(&a), 0);
        // Another key is not affected; a reservation given back frees its slot.
        assert_eq!(share.available(&b), 3);
        drop(share.reserve(&b));
        assert_eq!(share.available(&b), 3);
        // An idempotent replay takes no slot.
        share.reserve(&b).unwrap().accept(&jobs[0], false);
        assert_eq!(share.available(&b), 3);
        // A job that ends gives its slot back.
        let o = jobs[1].cancelled_outcome(CancelCause::Client, true);
        jobs[1].finish(o, |_, _| {});
        assert_eq!(share.available(&a), 1);
        let [(_, policy), (_, rl)] = share.fields(&a, Duration::from_millis(1500));
        assert_eq!(policy, r#""queue";q=3;qu="concurrent-requests""#);
        assert_eq!(rl, r#""queue";a=1;r=1"#);
        share.reserve(&a).unwrap().accept(&job(), true);
        // (That job was dropped at once: freed, so its slot is free again.)
        assert_eq!(share.available(&a), 1);
        let kept = job();
        share.reserve(&a).unwrap().accept(&kept, true);
        let [_, (_, rl)] = share.fields(&a, Duration::from_millis(1500));
        assert_eq!(rl, r#""queue";a=0;w=2;r=0;t=2"#);
        assert_eq!(KeyShare::new(0.01, 10).limit(), 1);
    }
}
