//! CPU-heavy request work (parsing and validating a scenario, geofence fitting and WGS84
//! conversion included; rendering an export) off the async runtime: on tokio's blocking
//! threads, at most [`cpu_slots`] at a time, so that a flood of large requests queues for a
//! slot instead of stalling every other request (`/healthz` included).
use std::sync::Arc;

use tokio::sync::Semaphore;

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

/// `f` on a blocking thread once one of `slots` is free (`AppState::cpu_work`); a panic in it is
/// [`BlockingError::Failed`].
pub async fn run<T: Send + 'static>(
    slots: &Arc<Semaphore>,
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<T, BlockingError> {
    let permit = slots
        .clone()
        .acquire_owned()
        .await
        .map_err(|_| BlockingError::ShuttingDown)?;
    tokio::task::spawn_blocking(move || {
        let _permit = permit;
        f()
    })
    .await
    .map_err(|e| BlockingError::Failed(e.to_string()))
}

/// Why request work did not run to its end.
#[derive(Debug, thiserror::Error)]
pub enum BlockingError {
    /// The slots are closed: the service is shutting down.
    #[error("shutting down")]
    ShuttingDown,
    /// The work panicked.
    #[error("request work failed: {0}")]
    Failed(String),
}
