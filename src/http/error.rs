//! The one error type of the API: every error response is an RFC 9457 problem document
//! (`application/problem+json`): `type` ([`PROBLEM_TYPE_BASE`] + code), `title`, `status`,
//! `detail`, and the extension members `code`, `field`?, `retry_after_s`? and, deprecated, the
//! legacy `error` object `{"code", "message", "field"?, "retry_after_s"?}` for older clients.
use std::time::Duration;

use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde_json::json;

use crate::scenario::ScenarioError;

/// The media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// The base of each problem's `type` URI: the error's code is appended.
pub const PROBLEM_TYPE_BASE: &str = "urn:uavplan:problem:";

/// An error response of the API: its status, machine-readable code, message and, for some,
/// the offending field.
#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    /// 400: the body is not JSON (syntax) or not UTF-8.
    #[error("malformed JSON: {0}")]
    MalformedJson(String),
    /// 400: a header or query parameter is invalid.
    #[error("{message}")]
    BadRequest {
        /// The header or query parameter, reported as the error's `field`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// 401: API keys are configured and the request has no valid one (`true`: one was sent).
    #[error("{}", if *.0 { "the API key is not valid" } else { "an API key is required: send `Authorization: Bearer <token>`" })]
    Unauthorized(bool),
    /// 403: protected mode (no API keys configured) and the peer is not on loopback.
    #[error("protected mode: no API keys are configured, so only loopback clients are served. Configure keys with --api-keys-file PATH (env UAVPLAN_API_KEYS_FILE; one `NAME TOKEN` per line, sent as `Authorization: Bearer TOKEN`), or, on a trusted network only, turn protection off with --protected-mode off (env UAVPLAN_PROTECTED_MODE=off)")]
    ProtectedMode,
    /// 404: no such job.
    #[error("no job with id {0} (unknown, or evicted from the job store)")]
    JobNotFound(String),
    /// 404: no such route.
    #[error("no route for {0}")]
    RouteNotFound(String),
    /// 409: the job already ended.
    #[error("job {id} already ended ({status})")]
    JobFinished {
        /// The job's id.
        id: String,
        /// The job's final status.
        status: &'static str,
    },
    /// 409: the job is still queued or running (an export needs its final state).
    #[error("job {id} is {status}: its exports exist once it has finished")]
    JobNotFinished {
        /// The job's id.
        id: String,
        /// The job's current status (`queued` or `running`).
        status: &'static str,
    },
    /// 409: the job ended without a trajectory to export (failed or cancelled).
    #[error("job {id} ended {status}: only a succeeded job has a trajectory to export")]
    NoTrajectory {
        /// The job's id.
        id: String,
        /// The job's final status: `failed` or `cancelled` (`succeeded` only with an empty
        /// trajectory).
        status: &'static str,
    },
    /// 408: the request body did not arrive within the body read timeout.
    #[error("the request body did not arrive within {} s", .0.as_secs_f64())]
    BodyTimeout(Duration),
    /// 406: the `Accept` header excludes JSON (the value sent).
    #[error("this resource is served as application/json (errors as application/problem+json), which the Accept header {0:?} excludes")]
    NotAcceptable(String),
    /// 413: body over the limit.
    #[error("the request body exceeds the limit of {0} bytes")]
    PayloadTooLarge(usize),
    /// 415: not `application/json`.
    #[error("expected a JSON body (Content-Type: application/json), got {0}")]
    UnsupportedMediaType(String),
    /// 422: the scenario is invalid (field path and reason).
    #[error("invalid scenario: {0}")]
    InvalidScenario(ScenarioError),
    /// 422: a query parameter is out of range (field: the parameter).
    #[error("{message}")]
    InvalidParameter {
        /// The query parameter, reported as the error's `field`.
        field: String,
        /// Why its value is refused.
        message: String,
    },
    /// 422: the export cannot be produced from this scenario (e.g. `.plan` without `origin`).
    #[error("{0}")]
    ExportUnavailable(crate::render::export::ExportError),
    /// 422: an idempotency key reused with another body.
    #[error("the Idempotency-Key was already used with a different request body")]
    IdempotencyMismatch,
    /// 429: workers and queue are full.
    #[error("the job queue is full; retry later")]
    QueueFull(Duration),
    /// 429: the caller's API key holds its share of jobs (`--key-queue-share`): the limit and
    /// the estimated wait for a slot.
    #[error("this API key holds its share of {0} jobs queued or running (--key-queue-share); retry when one has ended")]
    KeyQueueFull(usize, Duration),
    /// 429 (this job) or 503 (the server): too many open event streams.
    #[error("{}", if *per_job { "too many event streams are open for this job; retry later" } else { "too many event streams are open on this server; retry later" })]
    TooManyStreams {
        /// `true`: this job's limit (429); `false`: the server's (503).
        per_job: bool,
    },
    /// 503: the server is shutting down.
    #[error("the server is shutting down and accepts no new jobs")]
    ShuttingDown,
    /// 503: the shared job store (Redis) cannot be reached.
    #[error("the job store is unavailable ({0}); retry later")]
    StoreUnavailable(String),
    /// 503: a `/v1/solve` job waited in the queue past its time limit.
    #[error("the job waited in the queue past its time limit; retry later")]
    QueueTimeout(Duration),
    /// 503: the server is handling as many requests as it may at once (`--max-in-flight`).
    #[error(
        "the server is handling its limit of {0} requests at once (--max-in-flight); retry later"
    )]
    Overloaded(usize),
    /// 501: an HTTP/1 `Transfer-Encoding` other than `chunked` (the value sent).
    #[error("Transfer-Encoding {0:?} is not supported: send the body with Content-Length or Transfer-Encoding: chunked alone")]
    UnsupportedTransferEncoding(String),
    /// 500.
    #[error("internal error: {0}")]
    Internal(String),
    /// Any other status (generic errors produced by middleware).
    #[error("{message}")]
    Other {
        /// The response's status.
        status: StatusCode,
        /// The machine-readable code.
        code: &'static str,
        /// The human-readable message.
        message: String,
    },
}

impl ApiError {
    /// The HTTP status of the response.
    pub fn status(&self) -> StatusCode {
        match self {
            Self::MalformedJson(_) | Self::BadRequest { .. } => StatusCode::BAD_REQUEST,
            Self::Unauthorized(_) => StatusCode::UNAUTHORIZED,
            Self::ProtectedMode => StatusCode::FORBIDDEN,
            Self::JobNotFound(_) | Self::RouteNotFound(_) => StatusCode::NOT_FOUND,
            Self::JobFinished { .. } | Self::JobNotFinished { .. } | Self::NoTrajectory { .. } => {
                StatusCode::CONFLICT
            }
            Self::BodyTimeout(_) => StatusCode::REQUEST_TIMEOUT,
            Self::NotAcceptable(_) => StatusCode::NOT_ACCEPTABLE,
            Self::PayloadTooLarge(_) => StatusCode::PAYLOAD_TOO_LARGE,
            Self::UnsupportedMediaType(_) => StatusCode::UNSUPPORTED_MEDIA_TYPE,
            Self::InvalidScenario(_)
            | Self::IdempotencyMismatch
            | Self::InvalidParameter { .. }
            | Self::ExportUnavailable(_) => StatusCode::UNPROCESSABLE_ENTITY,
            Self::QueueFull(_)
            | Self::KeyQueueFull(..)
            | Self::TooManyStreams { per_job: true } => StatusCode::TOO_MANY_REQUESTS,
            Self::TooManyStreams { per_job: false } => StatusCode::SERVICE_UNAVAILABLE,
            Self::ShuttingDown
            | Self::QueueTimeout(_)
            | Self::StoreUnavailable(_)
            | Self::Overloaded(_) => StatusCode::SERVICE_UNAVAILABLE,
            Self::UnsupportedTransferEncoding(_) => StatusCode::NOT_IMPLEMENTED,
            Self::Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
            Self::Other { status, .. } => *status,
        }
    }

    /// Machine-readable code.
    pub fn code(&self) -> &'static str {
        match self {
            Self::MalformedJson(_) => "malformed_json",
            Self::BadRequest { .. } => "bad_request",
            Self::Unauthorized(_) => "unauthorized",
            Self::ProtectedMode => "protected_mode",
            Self::JobNotFound(_) => "job_not_found",
            Self::RouteNotFound(_) => "route_not_found",
            Self::JobFinished { .. } => "job_finished",
            Self::JobNotFinished { .. } => "job_not_finished",
            Self::NoTrajectory { .. } => "no_trajectory",
            Self::InvalidParameter { .. } => "invalid_parameter",
            Self::ExportUnavailable(_) => "export_unavailable",
            Self::BodyTimeout(_) => "request_timeout",
            Self::NotAcceptable(_) => "not_acceptable",
            Self::PayloadTooLarge(_) => "payload_too_large",
            Self::UnsupportedMediaType(_) => "unsupported_media_type",
            Self::InvalidScenario(_) => "invalid_scenario",
            Self::IdempotencyMismatch => "idempotency_key_reused",
            Self::QueueFull(_) => "queue_full",
            Self::KeyQueueFull(..) => "key_queue_full",
            Self::TooManyStreams { .. } => "too_many_streams",
            Self::ShuttingDown => "shutting_down",
            Self::StoreUnavailable(_) => "store_unavailable",
            Self::QueueTimeout(_) => "queue_timeout",
            Self::Overloaded(_) => "overloaded",
            Self::UnsupportedTransferEncoding(_) => "unsupported_transfer_encoding",
            Self::Internal(_) => "internal",
            Self::Other { code, .. } => code,
        }
    }

    /// The problem's `title`: short, constant per code.
    fn title(&self) -> &'static str {
        match self {
            Self::MalformedJson(_) => "Malformed JSON",
            Self::BadRequest { .. } => "Bad request",
            Self::Unauthorized(_) => "Unauthorized",
            Self::ProtectedMode => "Protected mode",
            Self::JobNotFound(_) => "Job not found",
            Self::RouteNotFound(_) => "Route not found",
            Self::JobFinished { .. } => "Job already finished",
            Self::JobNotFinished { .. } => "Job not finished",
            Self::NoTrajectory { .. } => "No trajectory",
            Self::InvalidParameter { .. } => "Invalid parameter",
            Self::ExportUnavailable(_) => "Export unavailable",
            Self::BodyTimeout(_) => "Request timeout",
            Self::NotAcceptable(_) => "Not acceptable",
            Self::PayloadTooLarge(_) => "Payload too large",
            Self::UnsupportedMediaType(_) => "Unsupported media type",
            Self::InvalidScenario(_) => "Invalid scenario",
            Self::IdempotencyMismatch => "Idempotency key reused",
            Self::QueueFull(_) => "Queue full",
            Self::KeyQueueFull(..) => "Key's queue share full",
            Self::TooManyStreams { .. } => "Too many streams",
            Self::ShuttingDown => "Shutting down",
            Self::StoreUnavailable(_) => "Store unavailable",
            Self::QueueTimeout(_) => "Queue timeout",
            Self::Overloaded(_) => "Overloaded",
            Self::UnsupportedTransferEncoding(_) => "Unsupported transfer encoding",
            Self::Internal(_) => "Internal error",
            Self::Other { status, .. } => status.canonical_reason().unwrap_or("Error"),
        }
    }

    fn field(&self) -> Option<String> {
        match self {
            Self::InvalidScenario(e) => Some(e.field.clone()),
            Self::BadRequest { field, .. } | Self::InvalidParameter { field, .. } => {
                Some(field.clone())
            }
            Self::ExportUnavailable(e) => Some(e.field.clone()),
            Self::IdempotencyMismatch => Some("Idempotency-Key".into()),
            Self::UnsupportedTransferEncoding(_) => Some("Transfer-Encoding".into()),
            Self::NotAcceptable(_) => Some("Accept".into()),
            Self::MalformedJson(_)
            | Self::Unauthorized(_)
            | Self::ProtectedMode
            | Self::JobNotFound(_)
            | Self::RouteNotFound(_)
            | Self::JobFinished { .. }
            | Self::JobNotFinished { .. }
            | Self::NoTrajectory { .. }
            | Self::BodyTimeout(_)
            | Self::PayloadTooLarge(_)
            | Self::UnsupportedMediaType(_)
            | Self::QueueFull(_)
            | Self::KeyQueueFull(..)
            | Self::TooManyStreams { .. }
            | Self::ShuttingDown
            | Self::StoreUnavailable(_)
            | Self::QueueTimeout(_)
            | Self::Overloaded(_)
            | Self::Internal(_)
            | Self::Other { .. } => None,
        }
    }

    fn message(&self) -> String {
        match self {
            Self::InvalidScenario(e) => e.message.clone(),
            Self::ExportUnavailable(e) => e.message.clone(),
            other => other.to_string(),
        }
    }

    /// A generic error for a bare status produced outside the handlers.
    pub fn from_status(status: StatusCode) -> Self {
        let (code, message) = match status {
            StatusCode::PAYLOAD_TOO_LARGE => ("payload_too_large", "the request body is too large"),
            StatusCode::METHOD_NOT_ALLOWED => (
                "method_not_allowed",
                "this method is not allowed on this route",
            ),
            StatusCode::REQUEST_TIMEOUT => (
                "request_timeout",
                "the request took longer than the server's request time limit",
            ),
            StatusCode::NOT_FOUND => ("route_not_found", "no such route"),
            StatusCode::UNSUPPORTED_MEDIA_TYPE => (
                "unsupported_media_type",
                "expected a JSON body (Content-Type: application/json)",
            ),
            StatusCode::INTERNAL_SERVER_ERROR => ("internal", "internal server error"),
            s if s.is_client_error() => ("bad_request", "bad request"),
            _ => ("internal", "server error"),
        };
        Self::Other {
            status,
            code,
            message: message.into(),
        }
    }
}

impl From<crate::http::webhooks::CallbackError> for ApiError {
    fn from(e: crate::http::webhooks::CallbackError) -> Self {
        use crate::http::webhooks::{CallbackError, FIELD};
        match e {
            CallbackError::Invalid(message) => ApiError::InvalidParameter {
                field: FIELD.into(),
                message,
            },
            CallbackError::Busy(_) => ApiError::Other {
                status: StatusCode::TOO_MANY_REQUESTS,
                code: "webhooks_busy",
                message: e.to_string(),
            },
        }
    }
}

impl From<crate::http::workers::blocking::BlockingError> for ApiError {
    fn from(e: crate::http::workers::blocking::BlockingError) -> Self {
        use crate::http::workers::blocking::BlockingError;
        match e {
            BlockingError::ShuttingDown => ApiError::ShuttingDown,
            BlockingError::Failed(_) => ApiError::Internal(e.to_string()),
        }
    }
}

impl From<crate::http::store::StoreError> for ApiError {
    fn from(e: crate::http::store::StoreError) -> Self {
        Self::StoreUnavailable(e.0)
    }
}

impl From<ScenarioError> for ApiError {
    fn from(e: ScenarioError) -> Self {
        Self::InvalidScenario(e)
    }
}

/// Seconds for a Retry-After header.
fn retry_secs(d: Duration) -> u64 {
    d.as_secs_f64().ceil().max(1.0) as u64
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status = self.status();
        let (code, message) = (self.code(), self.message());
        let retry = match &self {
            Self::QueueFull(d) | Self::QueueTimeout(d) | Self::KeyQueueFull(_, d) => {
                Some(retry_secs(*d))
            }
            Self::ShuttingDown | Self::TooManyStreams { .. } => Some(5),
            Self::StoreUnavailable(_) => Some(2),
            Self::Overloaded(_) => Some(1),
            Self::MalformedJson(_)
            | Self::BadRequest { .. }
            | Self::Unauthorized(_)
            | Self::ProtectedMode
            | Self::JobNotFound(_)
            | Self::RouteNotFound(_)
            | Self::JobFinished { .. }
            | Self::JobNotFinished { .. }
            | Self::NoTrajectory { .. }
            | Self::BodyTimeout(_)
            | Self::NotAcceptable(_)
            | Self::PayloadTooLarge(_)
            | Self::UnsupportedMediaType(_)
            | Self::InvalidScenario(_)
            | Self::InvalidParameter { .. }
            | Self::ExportUnavailable(_)
            | Self::IdempotencyMismatch
            | Self::UnsupportedTransferEncoding(_)
            | Self::Internal(_)
            | Self::Other { .. } => None,
        };
        // The legacy shape, kept as an extension member (deprecated) for older clients.
        let mut legacy = json!({"code": code, "message": message});
        let mut problem = json!({
            "type": format!("{PROBLEM_TYPE_BASE}{code}"),
            "title": self.title(),
            "status": status.as_u16(),
            "detail": message,
            "code": code,
        });
        if let Some(f) = self.field() {
            legacy["field"] = json!(f);
            problem["field"] = json!(f);
        }
        if let Some(r) = retry {
            legacy["retry_after_s"] = json!(r);
            problem["retry_after_s"] = json!(r);
        }
        if matches!(self, Self::KeyQueueFull(..)) {
            // The RateLimit draft's `quota-exceeded` member: the policies exceeded.
            problem["violated-policies"] = json!([crate::http::workers::quota::POLICY]);
        }
        problem["error"] = legacy;
        let mut resp = (
            status,
            [(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON))],
            problem.to_string(),
        )
            .into_response();
        if let Some(r) = retry {
            resp.headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(r));
        }
        resp
    }
}
