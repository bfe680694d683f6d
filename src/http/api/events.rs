//! `GET /v1/plans/{id}/events`: the job's events as server-sent events. A late client gets the
//! history first; `Last-Event-ID: n` resumes after event `n`. The stream ends after the final
//! event (`succeeded`, `failed` or `cancelled`).
//!
//! Memory: every event is sent as the bytes the job made once ([`JobEvent::wire`]); a
//! subscriber holds references, never a copy. Streams are capped per job
//! (`--sse-max-per-job`, then 429) and in all (`--sse-max-streams`, then 503); a subscriber
//! that stops reading is dropped by the connection's write timeout (`--write-timeout`) and
//! resumes with `Last-Event-ID`. The first event carries `retry:` (the reconnection delay).
use std::collections::VecDeque;
use std::convert::Infallible;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use axum::body::{Body, Bytes};
use axum::extract::{Path, State};
use axum::http::{header, HeaderMap, HeaderValue};
use axum::response::{IntoResponse, Response};
use futures_util::stream;
use tokio::sync::watch;

use crate::http::error::ApiError;
use crate::http::jobs::{Job, JobEvent};
use crate::http::telemetry::Metrics;
use crate::http::AppState;

/// The reconnection delay sent in the `retry:` field, milliseconds.
pub const SSE_RETRY_MS: u64 = 2000;

/// Holds one stream's places in the per-job and overall counts.
struct StreamGuard {
    metrics: Arc<Metrics>,
    job: Arc<Job>,
}

impl Drop for StreamGuard {
    fn drop(&mut self) {
        self.metrics.sse_streams.fetch_sub(1, Ordering::Relaxed);
        self.job.subscribers.fetch_sub(1, Ordering::Relaxed);
    }
}

struct Cursor {
    job: Arc<Job>,
    last: u64,
    rx: watch::Receiver<u64>,
    pending: VecDeque<Arc<JobEvent>>,
    done: bool,
    retry_sent: bool,
    keepalive: Duration,
    _guard: StreamGuard,
}

/// `Last-Event-ID`: absent is 0 (the whole history); otherwise an event id as the spec states
/// it, an integer from 0 to 2^64 − 1 in decimal digits (no sign, not empty: an EventSource
/// never sends an empty one).
fn parse_last_event_id(headers: &HeaderMap) -> Result<u64, ApiError> {
    match headers.get("last-event-id") {
        None => Ok(0),
        Some(v) => v
            .to_str()
            .ok()
            .map(str::trim)
            .filter(|s| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()))
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| ApiError::BadRequest {
                field: "Last-Event-ID".into(),
                message: "must be an event id (a non-negative integer)".into(),
            }),
    }
}

/// Take a place in a counter capped at `cap` (false: full).
fn take_place(counter: &std::sync::atomic::AtomicU64, cap: usize) -> bool {
    if counter.fetch_add(1, Ordering::AcqRel) as usize >= cap {
        counter.fetch_sub(1, Ordering::AcqRel);
        return false;
    }
    true
}

/// `GET /v1/plans/{id}/events`.
pub async fn stream(
    State(st): State<AppState>,
    caller: crate::http::config::keys::Caller,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let job = crate::http::api::plans::find(&st, &id, &caller).await?;
    let last = parse_last_event_id(&headers)?;
    if !take_place(&st.metrics.sse_streams, st.config.sse_max_streams) {
        return Err(ApiError::TooManyStreams { per_job: false });
    }
    if job.subscribers.fetch_add(1, Ordering::AcqRel) >= st.config.sse_max_per_job {
        job.subscribers.fetch_sub(1, Ordering::AcqRel);
        st.metrics.sse_streams.fetch_sub(1, Ordering::Relaxed);
        return Err(ApiError::TooManyStreams { per_job: true });
    }
    let cursor = Cursor {
        rx: job.subscribe(),
        _guard: StreamGuard {
            metrics: st.metrics.clone(),
            job: job.clone(),
        },
        job,
        last,
        pending: VecDeque::new(),
        done: false,
        retry_sent: false,
        keepalive: st.config.sse_keepalive,
    };
    let s = stream::unfold(cursor, |mut c| async move {
        loop {
            if let Some(ev) = c.pending.pop_front() {
                c.last = ev.id;
                c.done = ev.is_final();
                if !c.retry_sent {
                    // The reconnection delay, in the same block as the first event; the event
                    // itself follows as the next chunk (shared bytes, no copy).
                    c.retry_sent = true;
                    c.pending.push_front(ev);
                    let retry = Bytes::from(format!("retry: {SSE_RETRY_MS}\n"));
                    return Some((Ok::<_, Infallible>(retry), c));
                }
                return Some((Ok(ev.wire.clone()), c));
            }
            if c.done {
                return None;
            }
            let (evs, is_final) = c.job.events_after(c.last);
            if evs.is_empty() {
                if is_final {
                    return None;
                }
                match tokio::time::timeout(c.keepalive, c.rx.changed()).await {
                    Ok(Ok(())) => continue,
                    Ok(Err(_)) => return None,
                    // A comment keeps proxies and the client from timing the stream out.
                    Err(_) => return Some((Ok(Bytes::from_static(b":\n\n")), c)),
                }
            }
            c.pending.extend(evs);
        }
    });
    let mut resp = Body::from_stream(s).into_response();
    let h = resp.headers_mut();
    h.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/event-stream"),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    Ok(resp)
}
