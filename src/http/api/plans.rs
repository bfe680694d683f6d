//! `POST /v1/plans`, `GET /v1/plans/{id}`, `DELETE /v1/plans/{id}`, and the request-body
//! checks shared with `/v1/solve`.
use std::hash::{Hash, Hasher};
use std::sync::Arc;
use std::time::Duration;

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{FromRequest, Path, Query, Request, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::json;

use crate::http::config::keys::Caller;
use crate::http::error::ApiError;
use crate::http::jobs::{links, CancelCause, Job, JobStatus};
use crate::http::store::{ListQuery, NewJob};
use crate::http::webhooks::Pending;
use crate::http::workers::pool::{CancelResult, SubmitError};
use crate::http::AppState;
use crate::scenario::{Scenario, ScenarioError};

/// Largest accepted Idempotency-Key, bytes.
pub const MAX_IDEMPOTENCY_KEY: usize = 255;

/// Check content type, size, JSON syntax, schema and validity, in that order
/// (415, 413, 400, 422, 422). Returns the scenario. CPU-heavy for a large scenario (geofence
/// fitting): called off the runtime ([`crate::http::workers::blocking::run`]).
pub(crate) fn parse_scenario(
    body_limit: usize,
    headers: &HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Scenario, ApiError> {
    let ct = headers
        .get(header::CONTENT_TYPE)
        .map(|v| v.to_str().unwrap_or("(not text)").to_string());
    match &ct {
        None => return Err(ApiError::UnsupportedMediaType("no Content-Type".into())),
        Some(ct) if !is_json_type(ct) => return Err(ApiError::UnsupportedMediaType(ct.clone())),
        _ => {}
    }
    let body = body.map_err(|e| {
        if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
            ApiError::PayloadTooLarge(body_limit)
        } else {
            ApiError::MalformedJson(format!("cannot read the body: {e}"))
        }
    })?;
    let text = std::str::from_utf8(&body)
        .map_err(|e| ApiError::MalformedJson(format!("the body is not UTF-8: {e}")))?;
    // One typed pass on the happy path (a scenario that parses is valid JSON and an object);
    // on failure, tell a syntax error (400) from a schema error (422).
    let scenario = match Scenario::from_json(text) {
        Ok(s) => s,
        Err(e) => {
            // Syntax only (numbers are not range-checked here, so 1e999 gets the typed
            // parse's error, with a field path).
            serde_json::from_str::<serde::de::IgnoredAny>(text)
                .map_err(|e| ApiError::MalformedJson(e.to_string()))?;
            if !text.trim_start().starts_with('{') {
                return Err(ApiError::InvalidScenario(ScenarioError::new(
                    "",
                    "the scenario must be a JSON object",
                )));
            }
            return Err(name_field(e).into());
        }
    };
    scenario.validate()?;
    Ok(scenario)
}

/// The preamble of the routes that take a scenario: refused (503) once shutting down, the
/// body read within `--body-read-timeout`, `callback_url` taken out, the scenario parsed and
/// validated (400 / 413 / 415 / 422 naming the field).
pub struct ScenarioRequest {
    /// The validated scenario.
    pub scenario: Scenario,
    /// The request's `callback_url`, raw, if it had one.
    pub callback: Option<Box<serde_json::value::RawValue>>,
}

impl axum::extract::FromRequest<AppState> for ScenarioRequest {
    type Rejection = ApiError;

    async fn from_request(req: Request, st: &AppState) -> Result<Self, ApiError> {
        if st.shutdown.is_triggered() {
            return Err(ApiError::ShuttingDown);
        }
        let headers = req.headers().clone();
        let body = read_body(st, req).await?;
        let (body, callback) = crate::http::webhooks::split_callback(body);
        let limit = st.config.body_limit;
        let scenario = crate::http::workers::blocking::run(&st.cpu_work, move || {
            parse_scenario(limit, &headers, body)
        })
        .await??;
        Ok(Self { scenario, callback })
    }
}

/// Hash of the canonical scenario (its re-serialization: key order and spacing of the request
/// do not matter), compared when an `Idempotency-Key` is reused.
pub(crate) fn fingerprint(scenario: &Scenario) -> u64 {
    let canonical = serde_json::to_string(scenario).unwrap_or_default();
    let mut h = std::hash::DefaultHasher::new();
    canonical.hash(&mut h);
    h.finish()
}

/// Submit a job to the pool (the errors as API errors); then, on this async thread,
/// `--http-sched adaptive` makes it SCHED_BATCH while jobs wait in the queue (see
/// [`crate::http::workers::sched`]). Returns the job and whether it is new.
pub(crate) async fn submit_job(
    st: &AppState,
    mut n: NewJob,
    hook: Option<Pending>,
    sync: bool,
) -> Result<(Arc<Job>, bool), ApiError> {
    // Idempotency keys are per API key: one client's key never meets another's.
    if let (Some(name), Some(k)) = (&n.owner, &n.idempotency_key) {
        n.idempotency_key = Some(format!("{name}\u{0}{k}"));
    }
    // The key's share of the jobs (`--key-queue-share`), a slot held until its job ends.
    // A repeated submission (same Idempotency-Key) takes no slot: it gets its job.
    let slot = match (&st.key_share, &n.owner) {
        (Some(share), Some(key)) => match share.reserve(key) {
            Some(slot) => Some(slot),
            None => {
                if let Some(job) = replay(st, &n, sync).await? {
                    return Ok((job, false));
                }
                st.metrics.job_rejected("key_queue_full");
                let wait = crate::http::edge::ratelimit::slot_wait(st);
                return Err(ApiError::KeyQueueFull(share.limit(), wait));
            }
        },
        _ => None,
    };
    // `/v1/solve` stays on this replica whatever the store; plans go to the store's queue.
    // The store owns a job's webhook (`JobStore::submit`); `/v1/solve` takes none.
    let r = if sync {
        debug_assert!(hook.is_none(), "/v1/solve refuses a callback_url");
        st.pool.submit(n, true)
    } else {
        st.store.submit(n, hook).await
    };
    let r = r.map_err(|e| submit_error(st, e))?;
    if let Some(s) = slot {
        s.accept(&r.0, r.1);
    }
    crate::http::workers::sched::adapt(st.config.http_sched, || st.pool.saturated());
    Ok(r)
}

/// The job of an earlier submission with the same owner-scoped `Idempotency-Key` and body
/// (another body: 422 as ever); `None` if `n` repeats none. `/v1/solve`'s jobs are this
/// replica's, the plans the store's.
async fn replay(st: &AppState, n: &NewJob, sync: bool) -> Result<Option<Arc<Job>>, ApiError> {
    let Some(key) = &n.idempotency_key else {
        return Ok(None);
    };
    let job = if sync {
        st.store.local().idempotent(key)
    } else {
        let found = st.store.idempotent(key).await;
        found.map_err(|e| ApiError::StoreUnavailable(e.0))?
    };
    match job {
        Some(j) if j.fingerprint == n.fingerprint => Ok(Some(j)),
        Some(_) => Err(ApiError::IdempotencyMismatch),
        None => Ok(None),
    }
}

/// `application/json`, `application/…+json`, with or without parameters.
fn is_json_type(ct: &str) -> bool {
    let essence = ct
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"))
}

/// serde reports `missing field` / `unknown field` errors at the parent's path: name the field.
fn name_field(mut e: ScenarioError) -> ScenarioError {
    for prefix in ["missing field `", "unknown field `", "unknown variant `"] {
        if let Some(rest) = e.message.strip_prefix(prefix) {
            if prefix == "unknown variant `" {
                // e.g. obstacles[0] + unknown variant `box` → obstacles[0].type
                if !e.field.ends_with(".type") && !e.field.ends_with("strategy") {
                    e.field = join(&e.field, "type");
                }
                return e;
            }
            if let Some(name) = rest.split('`').next() {
                let last = e.field.rsplit('.').next().unwrap_or("");
                if last != name {
                    e.field = join(&e.field, name);
                }
            }
            return e;
        }
    }
    e
}

fn join(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

/// The job's time limit: the request's `solver.time_limit_s`, or `default`, capped at `max`.
pub(crate) fn time_limit(s: &Scenario, default: Duration, max: Duration) -> Duration {
    s.solver
        .time_limit_s
        .map(Duration::from_secs_f64)
        .unwrap_or(default)
        .min(max)
}

fn idempotency_key(headers: &HeaderMap) -> Result<Option<String>, ApiError> {
    let Some(v) = headers.get("idempotency-key") else {
        return Ok(None);
    };
    let bad = |m: &str| ApiError::BadRequest {
        field: "Idempotency-Key".into(),
        message: m.into(),
    };
    let s = v.to_str().map_err(|_| bad("must be visible ASCII"))?.trim();
    // The spec's pattern: visible ASCII and spaces (no tab), trimmed, 1 to 255 of them.
    if s.is_empty()
        || s.len() > MAX_IDEMPOTENCY_KEY
        || s.bytes().any(|b| !(b' '..=b'~').contains(&b))
    {
        return Err(bad("must be 1 to 255 visible ASCII characters"));
    }
    Ok(Some(s.to_string()))
}

pub(crate) fn submit_error(st: &AppState, e: SubmitError) -> ApiError {
    match e {
        SubmitError::QueueFull(d) => ApiError::QueueFull(d),
        SubmitError::ShuttingDown => ApiError::ShuttingDown,
        SubmitError::IdempotencyMismatch => ApiError::IdempotencyMismatch,
        SubmitError::Unavailable(m) => ApiError::StoreUnavailable(m),
        SubmitError::WebhooksBusy => st.webhooks.busy().into(),
    }
}

/// Read the whole request body within `--body-read-timeout` (else 408): a body that never
/// comes must not hold a connection (and its handler) open.
pub(crate) async fn read_body(
    st: &AppState,
    req: Request,
) -> Result<Result<Bytes, BytesRejection>, ApiError> {
    tokio::time::timeout(st.config.body_read_timeout, Bytes::from_request(req, st))
        .await
        .map_err(|_| ApiError::BodyTimeout(st.config.body_read_timeout))
}

/// `POST /v1/plans`: accept a scenario, 202 with `{id, status, links}` and `Location`.
pub async fn create(
    State(st): State<AppState>,
    caller: Caller,
    headers: HeaderMap,
    ScenarioRequest { scenario, callback }: ScenarioRequest,
) -> Result<Response, ApiError> {
    let hook = st.webhooks.prepare(callback)?;
    let key = idempotency_key(&headers)?;
    // Only an idempotency key needs the fingerprint.
    let fp = key.as_ref().map_or(0, |_| {
        crate::http::webhooks::fingerprint(fingerprint(&scenario), hook.as_ref())
    });
    let limit = time_limit(&scenario, st.config.job_timeout, st.config.max_job_timeout);
    let n = NewJob {
        scenario,
        time_limit: limit,
        fingerprint: fp,
        idempotency_key: key,
        owner: caller.0.clone(),
    };
    let (job, new) = submit_job(&st, n, hook, false).await?;
    if new {
        tracing::debug!(job_id = %job.id, time_limit_s = limit.as_secs_f64(), "job accepted");
    }
    let mut resp = (
        StatusCode::ACCEPTED,
        Json({
            let status = job.status();
            json!({"id": job.id, "status": status.as_str(),
                   "links": links(&job.id, status, job.scenario.origin.is_some())})
        }),
    )
        .into_response();
    let h = resp.headers_mut();
    if let Ok(v) = HeaderValue::from_str(&format!("/v1/plans/{}", job.id)) {
        h.insert(header::LOCATION, v);
    }
    if !new {
        h.insert("idempotent-replayed", HeaderValue::from_static("true"));
    }
    Ok(resp)
}

/// The job `id` if this caller may see it: another key's job is a 404, as an unknown one.
pub(crate) async fn find(st: &AppState, id: &str, caller: &Caller) -> Result<Arc<Job>, ApiError> {
    st.store
        .get(id)
        .await
        .map_err(ApiError::from)?
        .filter(|j| j.owner == caller.0)
        .ok_or_else(|| ApiError::JobNotFound(id.to_string()))
}

/// Most jobs per page of `GET /v1/plans` (and the default page size, 20).
pub const MAX_PAGE: usize = 100;

/// `GET /v1/plans?status=&limit=&cursor=`: the caller's jobs, newest first, a page at a time;
/// `next_cursor` (opaque) gives the next page, `null` on the last.
pub async fn list(
    State(st): State<AppState>,
    caller: Caller,
    Query(q): Query<std::collections::HashMap<String, String>>,
) -> Result<Json<serde_json::Value>, ApiError> {
    let bad = |field: &str, message: String| ApiError::InvalidParameter {
        field: field.into(),
        message,
    };
    let status = match q.get("status").map(String::as_str) {
        None => None,
        Some(s) => Some(match s {
            "queued" => JobStatus::Queued,
            "running" => JobStatus::Running,
            "succeeded" => JobStatus::Succeeded,
            "failed" => JobStatus::Failed,
            "cancelled" => JobStatus::Cancelled,
            other => {
                return Err(bad(
                    "status",
                    format!(
                    "must be one of queued, running, succeeded, failed, cancelled, got {other:?}"
                ),
                ))
            }
        }),
    };
    let limit = match q.get("limit") {
        None => 20,
        Some(l) => l
            .parse::<usize>()
            .ok()
            .filter(|n| (1..=MAX_PAGE).contains(n))
            .ok_or_else(|| {
                bad(
                    "limit",
                    format!("must be an integer from 1 to {MAX_PAGE}, got {l:?}"),
                )
            })?,
    };
    let before = match q.get("cursor") {
        None => None,
        // A cursor is a job's sequence number as `next_cursor` wrote it: 1 to 19 digits
        // (the spec's pattern), so no sign, no 20-digit overflow.
        Some(c) => Some(
            (1..=19)
                .contains(&c.len())
                .then_some(c)
                .filter(|c| c.bytes().all(|b| b.is_ascii_digit()))
                .and_then(|c| c.parse::<u64>().ok())
                .ok_or_else(|| bad("cursor", "must be a next_cursor of an earlier page".into()))?,
        ),
    };
    let q = ListQuery {
        owner: &caller.0,
        status,
        before,
        limit,
    };
    let (jobs, more) = st.store.list(q).await?;
    let next = more
        .then(|| jobs.last().map(|j| j.seq.to_string()))
        .flatten();
    Ok(Json(json!({
        "items": jobs.iter().map(|j| j.summary()).collect::<Vec<_>>(),
        "next_cursor": next,
    })))
}

/// Results above this many bytes are rendered into a view off the async runtime.
const INLINE_VIEW_BYTES: usize = 64 * 1024;

/// `GET /v1/plans/{id}`.
pub async fn get_one(
    State(st): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let job = find(&st, &id, &caller).await?;
    let large = job
        .lock()
        .result_bytes()
        .is_some_and(|b| b.len() > INLINE_VIEW_BYTES);
    let render = move || {
        let view = job.view();
        // Final: finished, and its webhook (if any) delivered or failed.
        let finished = job.status().is_final()
            && view["finished_at"].is_string()
            && job.webhook.get().is_none_or(|w| w.is_final());
        (finished, serde_json::to_vec(&view).unwrap_or_default())
    };
    // A large result is parsed and written on a blocking thread, not the runtime's.
    let (finished, body) = if large {
        crate::http::workers::blocking::run(&st.cpu_work, render).await?
    } else {
        render()
    };
    let mut resp = ([(header::CONTENT_TYPE, "application/json")], body.clone()).into_response();
    let h = resp.headers_mut();
    if finished {
        // Final: the view no longer changes (until evicted).
        h.insert(header::ETAG, crate::http::edge::cache::etag(&body));
        h.insert(
            header::CACHE_CONTROL,
            HeaderValue::from_static(crate::http::edge::cache::CACHE_FINISHED),
        );
    } else {
        h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    }
    Ok(resp)
}

/// `DELETE /v1/plans/{id}`: cancel a queued (200, now `cancelled`) or running job (202, ends
/// `cancelled` within one Newton iteration). 409 if it already succeeded or failed.
pub async fn cancel(
    State(st): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let job = find(&st, &id, &caller).await?;
    let status = match st.store.cancel(&job, CancelCause::Client).await? {
        CancelResult::Cancelled | CancelResult::AlreadyFinished(JobStatus::Cancelled) => {
            StatusCode::OK
        }
        CancelResult::Requested => StatusCode::ACCEPTED,
        CancelResult::AlreadyFinished(s) => {
            return Err(ApiError::JobFinished {
                id,
                status: s.as_str(),
            })
        }
    };
    Ok((status, Json(job.view())).into_response())
}
