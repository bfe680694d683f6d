//! `GET /metrics`: Prometheus text (jobs by outcome, queue depth, workers busy, solve duration
//! histogram, HTTP requests by route and status).
use std::sync::atomic::Ordering;

use axum::extract::State;
use axum::http::header;
use axum::response::{IntoResponse, Response};

use crate::http::telemetry::Gauges;
use crate::http::AppState;

/// `GET /metrics`.
pub async fn metrics(State(st): State<AppState>) -> Response {
    st.store.local().evict();
    // A shared store's queue is the cluster's (depth and limit over every replica).
    let shared = st.store.shared_queue().await;
    let g = Gauges {
        queue_depth: shared.map_or_else(|| st.pool.queued(), |q| q.depth),
        queue_capacity: shared.map_or_else(|| st.pool.queue_capacity(), |q| q.capacity),
        workers: st.pool.workers(),
        workers_busy: st.pool.busy(),
        jobs_stored: st.store.local().len(),
        sse_streams: st.metrics.sse_streams.load(Ordering::Relaxed) as usize,
        http_in_flight: st.config.max_in_flight - st.in_flight.available_permits(),
    };
    (
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        st.metrics.render(g),
    )
        .into_response()
}
