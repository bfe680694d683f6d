//! CPU-heavy request work (parsing and validating a scenario, geofence fitting and WGS84
//! conversion included; rendering an export) off the async runtime: on tokio's blocking
//! threads, at most [`cpu_slots`] at a time, so that a flood of large requests queues for a
//! slot instead of stalling every other request (`/healthz` included).
use std::sync::Arc;

use tokio::sync::Semaphore;

use super::error::ApiError;
use super::AppState;

/// The slots of request work at once: the cores less one (at least one), so that a core is
/// left to the async threads and the solver's workers compete for the rest.
pub fn cpu_slots() -> usize {
    std::thread::available_parallelism()
        .map_or(1, |n| n.get().saturating_sub(1))
        .max(1)
}

/// The semaphore of [`cpu_slots`] permits, shared by the handlers (`AppState::cpu_work`).
pub fn slots() -> Arc<Semaphore> {
    Arc::new(Semaphore::new(cpu_slots()))
}

/// `f` on a blocking thread once a slot is free; a panic in it is a 500.
pub async fn run<T: Send + 'static>(
    st: &AppState,
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<T, ApiError> {
    let permit = st
        .cpu_work
        .clone()
        .acquire_owned()
        .await
        .map_err(|_| ApiError::ShuttingDown)?;
    tokio::task::spawn_blocking(move || {
        let _permit = permit;
        f()
    })
    .await
    .map_err(|e| ApiError::Internal(format!("request work failed: {e}")))
}
