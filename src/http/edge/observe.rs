//! The request's own span (continuing the caller's W3C trace, [`crate::http::trace`]), the
//! bounded `X-Request-Id`, and one access-log line per request. A caller's id of 1 to
//! [`MAX_REQUEST_ID`] visible ASCII characters is kept (and echoed); a longer or otherwise
//! invalid one is replaced by a new UUID.
use std::sync::Arc;
use std::time::Instant;

use axum::extract::{MatchedPath, Request};
use axum::http::{HeaderName, HeaderValue};
use axum::middleware::Next;
use axum::response::Response;
use tracing::field::Empty;
use tracing::Instrument;

use crate::http::config::keys::Caller;
use crate::http::trace::{context, in_request, link, RequestTrace};

/// The longest `X-Request-Id` kept from a request (characters, visible ASCII).
pub const MAX_REQUEST_ID: usize = 128;

/// The `X-Request-Id` field.
pub static X_REQUEST_ID: HeaderName = HeaderName::from_static("x-request-id");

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
    let mut resp = in_request(trace, next.run(req).instrument(span.clone())).await;
    let status = resp.status().as_u16();
    span.record("http.response.status_code", status);
    let key = resp.extensions().get::<Caller>().and_then(|c| c.0.clone());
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
