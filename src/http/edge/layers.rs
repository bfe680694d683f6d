//! The middleware every route gets, outermost first: the request's trace and access log, the
//! framing checks, panics as 500s, CORS, compression, the count of answers by route and the
//! problem document of every error, API keys, content negotiation and the body limit.
use axum::extract::{MatchedPath, Request, State};
use axum::http::{header, HeaderName, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::Router;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::compression::CompressionLayer;
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::limit::RequestBodyLimitLayer;

use super::cache::none_match;
use super::framing::reject_ambiguous_framing;
use crate::http::config::keys::Caller;
use crate::http::error::{ApiError, PROBLEM_JSON};
use crate::http::state::AppState;

/// `router` with the middleware of every answer, and its state.
pub fn with_middleware(state: AppState, router: Router<AppState>) -> Router {
    let cfg = state.config.clone();
    // CORS only for the configured origins (off by default: the viewer is same-origin).
    let cors = (!cfg.cors_allow_origins.is_empty()).then(|| {
        CorsLayer::new()
            .allow_origin(AllowOrigin::list(cfg.cors_allow_origins.clone()))
            .allow_methods([Method::GET, Method::POST, Method::DELETE])
            .allow_headers([
                header::CONTENT_TYPE,
                header::AUTHORIZATION,
                HeaderName::from_static("idempotency-key"),
                HeaderName::from_static("last-event-id"),
            ])
            .expose_headers([
                header::LOCATION,
                header::RETRY_AFTER,
                super::observe::X_REQUEST_ID.clone(),
                HeaderName::from_static("x-job-id"),
                header::CONTENT_DISPOSITION,
                HeaderName::from_static("x-plan-status"),
                HeaderName::from_static("idempotent-replayed"),
                header::ETAG,
            ])
    });
    router
        .layer(axum::extract::DefaultBodyLimit::disable())
        .layer(RequestBodyLimitLayer::new(cfg.body_limit))
        .layer(axum::middleware::from_fn(super::accept::negotiate))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            super::auth::authenticate,
        ))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            finish_response,
        ))
        // gzip / br when the client asks; not for SSE (it would buffer the stream), images or
        // tiny bodies (the default predicate). Fastest level: one async thread compresses.
        .layer(
            CompressionLayer::new()
                .gzip(true)
                .br(true)
                .quality(tower_http::CompressionLevel::Fastest),
        )
        .layer(tower::util::option_layer(cors))
        .layer(CatchPanicLayer::custom(
            |_: Box<dyn std::any::Any + Send>| {
                ApiError::Internal("a request handler panicked".into()).into_response()
            },
        ))
        .layer(axum::middleware::from_fn(reject_ambiguous_framing))
        // Outermost: every answer gets its request id, span and access-log line.
        .layer(axum::middleware::from_fn(super::observe::observe))
        .with_state(state)
}

/// Count the request by route and status, and turn any non-JSON error response (from axum or
/// a middleware: 404, 405, 408, 413, …) into the API's problem document.
async fn finish_response(State(st): State<AppState>, req: Request, next: Next) -> Response {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map(|m| m.as_str().to_string())
        .unwrap_or_else(|| "unmatched".into());
    let method = req.method().to_string();
    let if_none_match = req
        .headers()
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    let t0 = std::time::Instant::now();
    let mut resp = next.run(req).await;
    // A GET whose ETag the client already has: 304, no body.
    if let (Some(inm), Some(tag)) = (&if_none_match, resp.headers().get(header::ETAG)) {
        if method == "GET"
            && resp.status() == StatusCode::OK
            && tag.to_str().is_ok_and(|t| none_match(inm, t))
        {
            let mut not_modified = StatusCode::NOT_MODIFIED.into_response();
            for h in [header::ETAG, header::CACHE_CONTROL] {
                if let Some(v) = resp.headers().get(&h) {
                    not_modified.headers_mut().insert(h, v.clone());
                }
            }
            resp = not_modified;
        }
    }
    let status = resp.status();
    let is_json = resp
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("application/json") || v.starts_with(PROBLEM_JSON));
    if (status.is_client_error() || status.is_server_error()) && !is_json {
        let mut new = ApiError::from_status(status).into_response();
        for h in [header::ALLOW, header::RETRY_AFTER] {
            if let Some(v) = resp.headers().get(&h) {
                new.headers_mut().insert(h, v.clone());
            }
        }
        resp = new;
    }
    st.metrics
        .http_request(&route, &method, resp.status().as_u16(), t0.elapsed());
    if let Some(Caller(Some(key))) = resp.extensions().get::<Caller>() {
        st.metrics.key_request(key);
    }
    resp
}
