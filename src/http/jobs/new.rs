//! A job to accept: the validated request, before a store holds it.
use std::sync::Arc;
use std::time::Duration;

use crate::scenario::Scenario;

/// A job to accept: the validated request.
#[derive(Clone, Debug)]
pub struct NewJob {
    /// The scenario to plan.
    pub scenario: Scenario,
    /// Its effective time limit.
    pub time_limit: Duration,
    /// Hash of the canonical scenario (idempotency).
    pub fingerprint: u64,
    /// The owner-scoped `Idempotency-Key`, if any.
    pub idempotency_key: Option<String>,
    /// The API key name that submits it.
    pub owner: Option<Arc<str>>,
}
