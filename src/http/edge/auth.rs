//! Access control: API keys (sent as `Authorization: Bearer TOKEN`,
//! [`crate::http::config::keys`]), and protected mode (no keys configured: only loopback peers
//! are served, as Redis does it).
//! `/healthz` and `/readyz` are open to everyone (probes); everything else needs a key when
//! keys are configured (401 with `WWW-Authenticate: Bearer`).
use std::net::SocketAddr;
use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{header, HeaderValue};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::serve::ConnInfo;
use crate::http::config::keys::{find_key, Caller};
use crate::http::error::ApiError;
use crate::http::state::AppState;

fn is_open_route(path: &str) -> bool {
    matches!(path, "/healthz" | "/readyz")
}

/// The middleware: authenticate (keys) or refuse remote peers (protected mode).
pub async fn authenticate(State(st): State<AppState>, mut req: Request, next: Next) -> Response {
    if is_open_route(req.uri().path()) {
        return next.run(req).await;
    }
    let keys = &st.config.api_keys;
    if keys.is_empty() {
        let peer: Option<SocketAddr> = req.extensions().get::<Arc<ConnInfo>>().and_then(|c| c.peer);
        let remote = peer.is_some_and(|p| !p.ip().to_canonical().is_loopback());
        if st.config.protected_mode && remote {
            return ApiError::ProtectedMode.into_response();
        }
        return next.run(req).await;
    }
    let token = req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| {
            let (scheme, t) = v.trim().split_once(' ')?;
            scheme.eq_ignore_ascii_case("bearer").then(|| t.trim())
        });
    let Some(key) = token.and_then(|t| find_key(keys, t.as_bytes())) else {
        let mut resp = ApiError::Unauthorized(token.is_some()).into_response();
        resp.headers_mut().insert(
            header::WWW_AUTHENTICATE,
            HeaderValue::from_static("Bearer realm=\"uavplan\""),
        );
        return resp;
    };
    tracing::Span::current().record("key", &*key.name);
    let caller = Caller(Some(key.name.clone()));
    req.extensions_mut().insert(caller.clone());
    let mut resp = next.run(req).await;
    // For the outer middleware's per-key request count.
    resp.extensions_mut().insert(caller);
    resp
}
