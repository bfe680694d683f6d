//! Request tracing: the request's span in its W3C trace ([`context`]), the bounded
//! `X-Request-Id`, and one access-log line per request.
//!
//! * A request with a valid `traceparent` continues that trace (its `tracestate` is passed
//!   on); any other starts a new one. The trace id is in the request's span, in the access
//!   line, in the spans of its job (queue wait, run, continuation steps as events) and in the
//!   `traceparent` of the job's webhook POST; each round trip to the job store has a span
//!   ([`store_span`]) in the trace of the request, job or webhook that makes it.
//! * `X-Request-Id`: a caller's id of 1 to [`MAX_REQUEST_ID`] visible ASCII characters is kept
//!   (and echoed); a longer or otherwise invalid one is replaced by a new UUID.
//! * With the `otlp` cargo feature and `--otlp-endpoint`, the spans are exported (`otel.rs`);
//!   the ids written in logs and headers are then the exported spans' ids.
pub mod context;
#[cfg(feature = "otlp")]
pub mod otel;
pub mod subscriber;

use std::sync::Arc;
use std::time::Instant;

use axum::extract::{MatchedPath, Request};
use axum::http::{HeaderName, HeaderValue};
use axum::middleware::Next;
use axum::response::Response;
use tracing::field::Empty;
use tracing::{Instrument, Span};

pub use context::SpanIds;

/// The longest `X-Request-Id` kept from a request (characters, visible ASCII).
pub const MAX_REQUEST_ID: usize = 128;

/// The `X-Request-Id` field.
pub static X_REQUEST_ID: HeaderName = HeaderName::from_static("x-request-id");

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

/// Whether a caller's `X-Request-Id` is kept: 1 to [`MAX_REQUEST_ID`] visible ASCII
/// characters.
pub fn valid_request_id(v: &HeaderValue) -> bool {
    let b = v.as_bytes();
    !b.is_empty() && b.len() <= MAX_REQUEST_ID && b.iter().all(|c| (0x21..=0x7e).contains(c))
}

/// The request id: the caller's if valid, else a new UUID (set on the request).
fn request_id(req: &mut Request) -> Arc<str> {
    if let Some(v) = req
        .headers()
        .get(&X_REQUEST_ID)
        .filter(|v| valid_request_id(v))
    {
        return Arc::from(v.to_str().unwrap_or_default());
    }
    let id = uuid::Uuid::new_v4().to_string();
    let v = HeaderValue::from_str(&id).expect("a UUID is ASCII");
    req.headers_mut().insert(X_REQUEST_ID.clone(), v);
    Arc::from(id)
}

/// The middleware (outermost): the request's id and span, then its access-log line, at
/// `info` on the target `uavplan::access`: method, route, status, `latency_s` (to the
/// response head), request id, trace id, key (the API key's NAME, `-` without one).
pub async fn observe(mut req: Request, next: Next) -> Response {
    let t0 = Instant::now();
    let rid = request_id(&mut req);
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or("unmatched", |m| m.as_str())
        .to_string();
    let method = req.method().clone();
    let h = req.headers();
    let field = |n: &str| h.get(n).and_then(|v| v.to_str().ok());
    let parent = context::parse(field("traceparent"), field("tracestate"));
    let name = format!("{method} {route}");
    // `key`: the API key's NAME, recorded once authenticated (never the token).
    let span = tracing::info_span!(
        "request",
        otel.name = %name,
        otel.kind = "server",
        method = %method,
        uri = %req.uri(),
        request_id = %rid,
        trace_id = Empty,
        key = Empty,
        http.response.status_code = Empty,
    );
    let ids = link(&span, parent.as_ref());
    span.record("trace_id", ids.trace_hex());
    let trace = RequestTrace {
        request_id: rid.clone(),
        ids,
    };
    req.extensions_mut().insert(trace.clone());
    let trace_id = trace.ids.trace_hex();
    let mut resp = CURRENT
        .scope(trace, next.run(req).instrument(span.clone()))
        .await;
    let status = resp.status().as_u16();
    span.record("http.response.status_code", status);
    let key = resp
        .extensions()
        .get::<super::auth::Caller>()
        .and_then(|c| c.0.clone());
    if !resp.headers().contains_key(&X_REQUEST_ID) {
        if let Ok(v) = HeaderValue::from_str(&rid) {
            resp.headers_mut().insert(X_REQUEST_ID.clone(), v);
        }
    }
    tracing::info!(
        target: "uavplan::access",
        method = %method,
        route,
        status,
        latency_s = t0.elapsed().as_secs_f64(),
        request_id = %rid,
        trace_id,
        key = key.as_deref().unwrap_or("-"),
        "request"
    );
    resp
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
pub fn webhook_span(job: &crate::http::jobs::Job) -> (Span, SpanIds) {
    let span = tracing::info_span!(
        parent: None,
        "webhook",
        otel.kind = "client",
        job_id = %job.id,
        trace_id = Empty,
    );
    let ids = link(&span, job.origin.as_ref().map(|o| &o.ids));
    span.record("trace_id", ids.trace_hex());
    (span, ids)
}
