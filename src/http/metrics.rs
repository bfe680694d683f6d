//! `GET /metrics`: Prometheus text (jobs by outcome, queue depth, workers busy, solve duration
//! histogram, HTTP requests by route and status).
use std::sync::atomic::Ordering;

use axum::extract::State;
use axum::http::header;
use axum::response::{IntoResponse, Response};

use super::telemetry::Gauges;
use super::AppState;

/// `GET /metrics`.
pub async fn metrics(State(st): State<AppState>) -> Response {
    st.store.local().evict();
    let g = Gauges {
        queue_depth: st.pool.queued(),
        queue_capacity: st.pool.queue_capacity(),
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
