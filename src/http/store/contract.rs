//! The contract of a job store: what the handlers and the shutdown ask of it.
use std::sync::Arc;

use futures_util::future::BoxFuture;

use crate::http::jobs::index::JobIndex;
use crate::http::jobs::{CancelCause, Job, JobStatus, NewJob};
use crate::http::webhooks::Pending;
use crate::http::workers::pool::{CancelResult, SubmitError};

/// A page request of `GET /v1/plans`.
#[derive(Clone, Copy, Debug)]
pub struct ListQuery<'a> {
    /// Whose jobs.
    pub owner: &'a Option<Arc<str>>,
    /// Only with this status.
    pub status: Option<JobStatus>,
    /// Only created before this cursor (a [`Job::seq`]).
    pub before: Option<u64>,
    /// At most this many.
    pub limit: usize,
}

/// A page of jobs and whether more follow.
pub type Page = (Vec<Arc<Job>>, bool);

/// The store cannot answer now (Redis unreachable): 503, retry later.
#[derive(Clone, Debug, thiserror::Error)]
#[error("the job store is unavailable: {0}")]
pub struct StoreError(pub String);

/// The queue of a shared store, over every replica (`/readyz`, `/metrics`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SharedQueue {
    /// Jobs waiting for a worker of any replica.
    pub depth: usize,
    /// Workers of the live replicas.
    pub workers: usize,
    /// Sum of the live replicas' `--queue`.
    pub capacity: usize,
}

/// Where accepted jobs live. Every method is cheap for the memory store; for a shared one it
/// is a round trip, hence futures.
pub trait JobStore: Send + Sync + 'static {
    /// `memory` or `redis`.
    fn kind(&self) -> &'static str;
    /// Accept a job for the queue (or return the job of the same idempotency key and body);
    /// the job and whether it is new.
    ///
    /// `hook`: the request's checked `callback_url` (`Webhooks::prepare`). The store owns the
    /// completion webhook of a new job and starts it through [`Webhooks::deliver`], the one
    /// delivery path:
    /// * a store of this process only (memory) delivers it from here at once
    ///   ([`Hold::Local`], with the pending slot `prepare` reserved); the delivery waits for
    ///   the job's end;
    /// * a shared store keeps the URL with the job; the replica whose final write wins holds
    ///   the delivery in the store's [`Ledger`] ([`Hold::Ledger`]: fenced by a holder token,
    ///   each change saved under a lease) and bounds the pending webhooks of all replicas at
    ///   submission ([`SubmitError::WebhooksBusy`]); when a holder falls silent, another
    ///   replica takes the delivery over where its record stands, with the same `webhook-id`.
    ///
    /// [`Webhooks::deliver`]: crate::http::webhooks::Webhooks::deliver
    /// [`Hold::Local`]: crate::http::webhooks::Hold::Local
    /// [`Hold::Ledger`]: crate::http::webhooks::Hold::Ledger
    /// [`Ledger`]: crate::http::webhooks::Ledger
    ///
    /// A replayed submission (not new) drops `hook`: its job has its own.
    fn submit(
        &self,
        new: NewJob,
        hook: Option<Pending>,
    ) -> BoxFuture<'_, Result<(Arc<Job>, bool), SubmitError>>;
    /// The job with this id, if the store holds it.
    fn get<'a>(&'a self, id: &'a str) -> BoxFuture<'a, Result<Option<Arc<Job>>, StoreError>>;
    /// The job an owner-scoped `Idempotency-Key` names, if the store holds one (the job of a
    /// repeated submission, which needs no new slot of its key's share).
    fn idempotent<'a>(
        &'a self,
        key: &'a str,
    ) -> BoxFuture<'a, Result<Option<Arc<Job>>, StoreError>> {
        Box::pin(async move { Ok(self.local().idempotent(key)) })
    }
    /// A page of jobs, newest first, and whether more follow.
    fn list<'a>(&'a self, q: ListQuery<'a>) -> BoxFuture<'a, Result<Page, StoreError>>;
    /// Cancel a queued or running job.
    fn cancel<'a>(
        &'a self,
        job: &'a Arc<Job>,
        cause: CancelCause,
    ) -> BoxFuture<'a, Result<CancelResult, StoreError>>;
    /// Whether the store can take and serve jobs now (`/readyz`).
    fn ready(&self) -> BoxFuture<'_, Result<(), StoreError>>;
    /// The jobs this replica holds in memory (metrics, eviction).
    fn local(&self) -> &Arc<JobIndex>;
    /// Shutdown, step 1: take no more jobs; end or hand back the queued ones. Returns how many.
    fn close(&self) -> BoxFuture<'_, usize>;
    /// The cancel cause of a job still running when the shutdown grace is over:
    /// [`CancelCause::Shutdown`] (it ends here) or [`CancelCause::HandOver`] (back to the
    /// shared queue).
    fn shutdown_cause(&self) -> CancelCause;
    /// The shared queue over every replica (`None`: the store keeps no shared queue, or it
    /// cannot be read now; the pool's own figures apply).
    fn shared_queue(&self) -> BoxFuture<'_, Option<SharedQueue>> {
        Box::pin(async { None })
    }
}
