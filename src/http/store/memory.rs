//! The embedded store: jobs in this process's memory, the pool's own queue. Its calls that
//! a shared store makes as round trips (submit, get, list, cancel) have their spans too
//! ([`crate::http::trace::store_span`]), so a trace shows the store's part either way.
use std::sync::Arc;

use futures_util::future::{ready, BoxFuture, FutureExt};

use super::{JobIndex, JobStore, ListQuery, NewJob, StoreError};
use crate::http::jobs::{CancelCause, Job};
use crate::http::webhooks::{Hold, Pending, Webhooks};
use crate::http::workers::pool::{CancelResult, Pool, SubmitError};

/// Jobs in memory; lost with the process (use the Redis store to share and keep them).
pub struct MemoryStore {
    pool: Pool,
    index: Arc<JobIndex>,
    webhooks: Arc<Webhooks>,
}

impl MemoryStore {
    /// The store of `pool`'s jobs, held in `index`, delivering their webhooks by `webhooks`.
    pub fn new(pool: Pool, index: Arc<JobIndex>, webhooks: Arc<Webhooks>) -> Self {
        Self {
            pool,
            index,
            webhooks,
        }
    }
}

/// `f` in the span `store.OP` of the memory store, its error recorded (e.g. `QueueFull(2s)`).
fn traced<T, E: std::fmt::Debug>(op: &str, f: impl FnOnce() -> Result<T, E>) -> Result<T, E> {
    let span = crate::http::trace::store_span("memory", op);
    let r = span.in_scope(f);
    if let Err(e) = &r {
        span.record("error", tracing::field::debug(e));
    }
    r
}

impl JobStore for MemoryStore {
    fn kind(&self) -> &'static str {
        "memory"
    }
    fn submit(
        &self,
        n: NewJob,
        hook: Option<Pending>,
    ) -> BoxFuture<'_, Result<(Arc<Job>, bool), SubmitError>> {
        let r = traced("submit", || self.pool.submit(n, false));
        if let (Ok((job, true)), Some(hook)) = (&r, hook) {
            self.webhooks.deliver(job.clone(), Hold::Local(hook));
        }
        ready(r).boxed()
    }
    fn get<'a>(&'a self, id: &'a str) -> BoxFuture<'a, Result<Option<Arc<Job>>, StoreError>> {
        ready(traced("get", || Ok(self.index.get(id)))).boxed()
    }
    fn list<'a>(&'a self, q: ListQuery<'a>) -> BoxFuture<'a, Result<super::Page, StoreError>> {
        let page = || Ok(self.index.list(q.owner, q.status, q.before, q.limit));
        ready(traced("list", page)).boxed()
    }
    fn cancel<'a>(
        &'a self,
        job: &'a Arc<Job>,
        cause: CancelCause,
    ) -> BoxFuture<'a, Result<CancelResult, StoreError>> {
        ready(traced("cancel", || Ok(self.pool.cancel(job, cause)))).boxed()
    }
    fn ready(&self) -> BoxFuture<'_, Result<(), StoreError>> {
        ready(Ok(())).boxed()
    }
    fn local(&self) -> &Arc<JobIndex> {
        &self.index
    }
    fn close(&self) -> BoxFuture<'_, usize> {
        ready(self.pool.close()).boxed()
    }
    fn shutdown_cause(&self) -> CancelCause {
        CancelCause::Shutdown
    }
}
