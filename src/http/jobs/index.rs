//! The replica's index of jobs in memory: lookup, idempotency keys and the bounded retention
//! of finished jobs. The memory store is this index alone; the Redis store keeps the jobs this
//! replica runs or has read in one.
//!
//! Finished jobs are kept for `keep_for`, at most `keep_jobs` of them and at most `keep_bytes`
//! of event history in all, the oldest finished evicted first.
use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use crate::planner::FailureCode;

use super::{Job, JobStatus, Outcome};

/// Result of looking an idempotency key up.
pub enum Idempotent {
    /// No job with this key.
    New,
    /// Same key, same body: this job.
    Existing(Arc<Job>),
    /// Same key, another body.
    Mismatch,
}

struct StoreInner {
    jobs: HashMap<String, Arc<Job>>,
    /// Finished jobs, oldest first: (finished at, id, history bytes).
    finished: VecDeque<(Instant, String, usize)>,
    finished_bytes: usize,
    idempotency: HashMap<String, String>,
}

/// How many finished jobs the store keeps.
#[derive(Clone, Copy, Debug)]
pub struct StoreLimits {
    /// At most this many finished jobs.
    pub keep_jobs: usize,
    /// Each for at most this long after it finished.
    pub keep_for: Duration,
    /// At most this many bytes of event history over all finished jobs.
    pub keep_bytes: usize,
}

/// In-memory, bounded job store.
pub struct JobIndex {
    inner: Mutex<StoreInner>,
    limits: StoreLimits,
}

impl JobIndex {
    /// An empty store that keeps finished jobs within `limits`.
    pub fn new(limits: StoreLimits) -> Self {
        Self {
            inner: Mutex::new(StoreInner {
                jobs: HashMap::new(),
                finished: VecDeque::new(),
                finished_bytes: 0,
                idempotency: HashMap::new(),
            }),
            limits,
        }
    }

    fn lock(&self) -> MutexGuard<'_, StoreInner> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The job with this id, if the store holds it.
    pub fn get(&self, id: &str) -> Option<Arc<Job>> {
        self.lock().jobs.get(id).cloned()
    }

    /// The job an (owner-scoped) idempotency key names, if the store holds it.
    pub fn idempotent(&self, key: &str) -> Option<Arc<Job>> {
        let inner = self.lock();
        inner
            .idempotency
            .get(key)
            .and_then(|id| inner.jobs.get(id))
            .cloned()
    }

    /// Number of jobs held, active and finished.
    pub fn len(&self) -> usize {
        self.lock().jobs.len()
    }

    /// Whether the store holds no job.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A page of `owner`'s jobs, newest first: those created before `before` (a
    /// [`Job::seq`]), with this status if given, at most `limit`; and whether more follow.
    pub fn list(
        &self,
        owner: &Option<Arc<str>>,
        status: Option<JobStatus>,
        before: Option<u64>,
        limit: usize,
    ) -> (Vec<Arc<Job>>, bool) {
        let mut jobs: Vec<Arc<Job>> = self
            .lock()
            .jobs
            .values()
            .filter(|j| &j.owner == owner && before.is_none_or(|b| j.seq < b))
            .cloned()
            .collect();
        // Status outside the store's lock (each job has its own).
        jobs.retain(|j| status.is_none_or(|s| j.status() == s));
        jobs.sort_unstable_by_key(|j| std::cmp::Reverse(j.seq));
        let more = jobs.len() > limit;
        jobs.truncate(limit);
        (jobs, more)
    }

    /// Every job not yet finished.
    pub fn active(&self) -> Vec<Arc<Job>> {
        self.lock()
            .jobs
            .values()
            .filter(|j| !j.status().is_final())
            .cloned()
            .collect()
    }

    /// Atomically: look the idempotency key up and, if new, call `create` and store its job.
    pub(crate) fn insert_with<E>(
        &self,
        key: Option<&str>,
        fingerprint: u64,
        create: impl FnOnce() -> Result<Arc<Job>, E>,
    ) -> Result<(Arc<Job>, bool), IdempotencyOr<E>> {
        let mut inner = self.lock();
        Self::evict_locked(&mut inner, &self.limits);
        if let Some(k) = key {
            if let Some(id) = inner.idempotency.get(k) {
                if let Some(job) = inner.jobs.get(id) {
                    return if job.fingerprint == fingerprint {
                        Ok((job.clone(), false))
                    } else {
                        Err(IdempotencyOr::Mismatch)
                    };
                }
            }
        }
        let job = create().map_err(IdempotencyOr::Other)?;
        if let Some(k) = key {
            inner.idempotency.insert(k.to_string(), job.id.clone());
        }
        inner.jobs.insert(job.id.clone(), job.clone());
        Ok((job, true))
    }

    /// Finish a job with its outcome and make it evictable, atomically with respect to other
    /// store operations (a client that sees the final status also sees the eviction it caused).
    /// `None` if the job had already finished, else its final status and failure code.
    pub(crate) fn finish_job(
        &self,
        job: &Job,
        o: Outcome,
        on_final: impl FnOnce(JobStatus, Option<FailureCode>),
    ) -> Option<(JobStatus, Option<FailureCode>)> {
        let mut inner = self.lock();
        let ended = job.finish(o, on_final)?;
        if inner.jobs.contains_key(&job.id) {
            let bytes = job.lock().history_bytes;
            inner.finished_bytes += bytes;
            inner
                .finished
                .push_back((Instant::now(), job.id.clone(), bytes));
        }
        Self::evict_locked(&mut inner, &self.limits);
        Some(ended)
    }

    /// Store `job` unless one with its id is there; returns the stored one.
    pub(crate) fn insert(&self, job: Arc<Job>) -> Arc<Job> {
        let mut inner = self.lock();
        inner.jobs.entry(job.id.clone()).or_insert(job).clone()
    }

    /// Forget the job `id` if `job` is the one stored under it.
    pub(crate) fn remove(&self, job: &Arc<Job>) {
        let mut inner = self.lock();
        if inner.jobs.get(&job.id).is_some_and(|j| Arc::ptr_eq(j, job)) {
            inner.jobs.remove(&job.id);
        }
    }

    /// Forget every job that is neither final nor a `/v1/solve` one (a shared store's copies
    /// of jobs that other replicas run, at shutdown).
    pub(crate) fn forget_shared_active(&self) {
        self.lock()
            .jobs
            .retain(|_, j| j.sync || j.status().is_final());
    }

    /// Make a stored job that has just become final evictable (a shared store's copy).
    pub(crate) fn note_finished(&self, job: &Arc<Job>) {
        let mut inner = self.lock();
        if inner.jobs.get(&job.id).is_some_and(|j| Arc::ptr_eq(j, job)) {
            let bytes = job.lock().history_bytes;
            inner.finished_bytes += bytes;
            inner
                .finished
                .push_back((Instant::now(), job.id.clone(), bytes));
        }
        Self::evict_locked(&mut inner, &self.limits);
    }

    /// Evict finished jobs past their time or count.
    pub fn evict(&self) {
        let mut inner = self.lock();
        Self::evict_locked(&mut inner, &self.limits);
    }

    fn evict_locked(inner: &mut StoreInner, l: &StoreLimits) {
        while let Some((at, _, _)) = inner.finished.front() {
            if inner.finished.len() <= l.keep_jobs
                && at.elapsed() < l.keep_for
                && inner.finished_bytes <= l.keep_bytes
            {
                break;
            }
            let (_, id, bytes) = inner.finished.pop_front().expect("non-empty");
            inner.finished_bytes -= bytes;
            if let Some(job) = inner.jobs.remove(&id) {
                if let Some(k) = &job.idempotency_key {
                    if inner.idempotency.get(k) == Some(&id) {
                        inner.idempotency.remove(k);
                    }
                }
            }
        }
    }
}

/// Error of `JobIndex::insert_with`.
pub enum IdempotencyOr<E> {
    /// The idempotency key belongs to a job with another body.
    Mismatch,
    /// `create` failed with this error.
    Other(E),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::http::jobs::CancelCause;
    use crate::scenario::Scenario;

    #[test]
    fn eviction_by_count() {
        let store = JobIndex::new(StoreLimits {
            keep_jobs: 2,
            keep_for: Duration::from_secs(3600),
            keep_bytes: usize::MAX,
        });
        let sc = Scenario::from_json(r#"{"start":[0,0],"goal":[1,1],"speed":1}"#).unwrap();
        let mut ids = vec![];
        for _ in 0..4 {
            let (job, _) = store
                .insert_with::<()>(None, 0, || {
                    Ok(Job::new(
                        sc.clone(),
                        Duration::from_secs(1),
                        0,
                        None,
                        false,
                        None,
                    ))
                })
                .ok()
                .unwrap();
            let o = job.cancelled_outcome(CancelCause::Client, true);
            assert!(store.finish_job(&job, o, |_, _| {}).is_some());
            ids.push(job.id.clone());
        }
        assert!(store.get(&ids[0]).is_none() && store.get(&ids[1]).is_none());
        assert!(store.get(&ids[2]).is_some() && store.get(&ids[3]).is_some());
    }
}
