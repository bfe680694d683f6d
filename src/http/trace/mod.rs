//! Tracing: the request's place in its W3C trace ([`context`]) and the spans of what it
//! causes (the job's queue wait and run, the store's round trips, the webhook). The request's
//! own span, its `X-Request-Id` and access-log line are made at the edge
//! ([`crate::http::edge::observe`]).
//!
//! * A request with a valid `traceparent` continues that trace (its `tracestate` is passed
//!   on); any other starts a new one. The trace id is in the request's span, in the access
//!   line, in the spans of its job (queue wait, run, continuation steps as events) and in the
//!   `traceparent` of the job's webhook POST; each round trip to the job store has a span
//!   ([`store_span`]) in the trace of the request, job or webhook that makes it.
//! * `X-Request-Id`: see [`crate::http::edge::observe`].
//! * With the `otlp` cargo feature and `--otlp-endpoint`, the spans are exported (`otel.rs`);
//!   the ids written in logs and headers are then the exported spans' ids.
pub mod context;
#[cfg(feature = "otlp")]
pub mod otel;
pub mod subscriber;

use std::sync::Arc;

use tracing::field::Empty;
use tracing::Span;

pub use context::SpanIds;

/// The request a job (or a log line) comes from: its request id and its span's ids.
#[derive(Clone, Debug)]
pub struct RequestTrace {
    /// The request's `X-Request-Id` (the caller's, or generated).
    pub request_id: Arc<str>,
    /// The request span's place in its trace.
    pub ids: SpanIds,
}

tokio::task_local! {
    /// The request being handled by this task (read when a job is created).
    static CURRENT: RequestTrace;
}

/// The request this task is handling, if any (a job created now belongs to it).
pub fn current() -> Option<RequestTrace> {
    CURRENT.try_with(Clone::clone).ok()
}

/// The ids `span` has in its trace, as a child of `parent` (none: a new trace). With OTLP
/// export on, `parent` becomes the exported span's parent and its ids are the span's own.
pub fn link(span: &Span, parent: Option<&SpanIds>) -> SpanIds {
    #[cfg(feature = "otlp")]
    if let Some(ids) = otel::link(span, parent) {
        return ids;
    }
    #[cfg(not(feature = "otlp"))]
    let _ = span;
    match parent {
        Some(p) => p.child(),
        None => SpanIds::new_trace(),
    }
}

/// `fut` as the handling of the request `trace` (what [`current`] returns inside it).
pub async fn in_request<F: std::future::Future>(trace: RequestTrace, fut: F) -> F::Output {
    CURRENT.scope(trace, fut).await
}

/// The span of a queued job's wait, from its creation (in the request's span) until a worker
/// takes it; `None` outside a request (a job taken from a shared store).
pub fn queue_span(origin: &Option<RequestTrace>, job_id: &str) -> Option<Span> {
    let o = origin.as_ref()?;
    let span = tracing::info_span!(parent: None, "queue", job_id, trace_id = %o.ids.trace_hex());
    link(&span, Some(&o.ids));
    Some(span)
}

/// The span of a job's run on `worker`, a child of its request's span when it has one.
pub fn job_span(origin: &Option<RequestTrace>, job_id: &str, worker: usize) -> Span {
    let rid = origin.as_ref().map(|o| o.request_id.clone());
    let span = tracing::info_span!(
        parent: None,
        "job",
        job_id,
        worker,
        request_id = rid.as_deref().unwrap_or("-"),
        trace_id = Empty,
    );
    let ids = link(&span, origin.as_ref().map(|o| &o.ids));
    span.record("trace_id", ids.trace_hex());
    span
}

/// The span of one round trip to the job store, `store.OP` (`op`: the Redis script's name or
/// command, or the memory store's method), a child of the current span (the request's, the
/// job's or the webhook's); `error` is recorded when the round trip fails.
pub fn store_span(store: &'static str, op: &str) -> Span {
    tracing::info_span!(
        "store",
        otel.name = %format_args!("store.{op}"),
        otel.kind = "client",
        store,
        op,
        error = Empty,
    )
}

/// A continuation step, an event of the job's span (`debug`, target `uavplan::steps`; the
/// OTLP export takes these events whatever `RUST_LOG` says).
pub fn step(p: &crate::planner::Progress) {
    tracing::debug!(
        target: "uavplan::steps",
        step = p.step,
        bvp_solve = p.bvp_solve,
        converged = p.converged,
        flight_time = p.flight_time,
        min_clearance = p.min_clearance,
        "continuation step"
    );
}

/// The span of a job's webhook delivery (every attempt), a child of the job's request span
/// when it has one; its ids go in the POST's `traceparent`.
pub fn webhook_span(job_id: &str, origin: &Option<RequestTrace>) -> (Span, SpanIds) {
    let span = tracing::info_span!(
        parent: None,
        "webhook",
        otel.kind = "client",
        job_id,
        trace_id = Empty,
    );
    let ids = link(&span, origin.as_ref().map(|o| &o.ids));
    span.record("trace_id", ids.trace_hex());
    (span, ids)
}
