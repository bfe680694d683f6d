//! `GET /healthz` (the process is up), `GET /readyz` (it accepts jobs), `GET /openapi.yaml`.
use axum::extract::State;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::json;

use crate::http::AppState;

/// The API contract, served as is.
pub const OPENAPI_YAML: &str = include_str!("../../../api/openapi.yaml");

/// `GET /healthz`: 200 while the process runs.
pub async fn healthz() -> Json<serde_json::Value> {
    Json(json!({"status": "ok", "version": env!("CARGO_PKG_VERSION")}))
}

/// `GET /readyz`: 200 while jobs are accepted, 503 once shutting down or while the job
/// store cannot be reached.
pub async fn readyz(State(st): State<AppState>) -> Response {
    let mut body = json!({
        "workers": st.pool.workers(),
        "workers_busy": st.pool.busy(),
        "queue_depth": st.pool.queued(),
        "queue_capacity": st.pool.queue_capacity(),
        "store": st.store.kind(),
    });
    // A shared store's queue is the cluster's: its depth and limit over every replica.
    if let Some(q) = st.store.shared_queue().await {
        body["queue_depth"] = json!(q.depth);
        body["queue_capacity"] = json!(q.capacity);
        body["cluster_workers"] = json!(q.workers);
    }
    if st.shutdown.is_triggered() || st.pool.is_closed() {
        let mut resp = crate::http::ApiError::ShuttingDown.into_response();
        *resp.status_mut() = StatusCode::SERVICE_UNAVAILABLE;
        resp
    } else if let Err(e) = st.store.ready().await {
        crate::http::ApiError::from(e).into_response()
    } else {
        let mut b = body;
        b["status"] = json!("ready");
        Json(b).into_response()
    }
}

/// `GET /openapi.yaml`.
pub async fn openapi() -> Response {
    ([(header::CONTENT_TYPE, "application/yaml")], OPENAPI_YAML).into_response()
}
