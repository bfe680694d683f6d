//! Handing the memory a large job freed back to the OS at once, so that what the process
//! holds after it is what the store keeps (`--keep-bytes`) and not the allocator's cache of
//! the job's transient result copies (the solver's struct, its serialization, an evicted job).
//!
//! The allocator is the binary's choice, so the binary says how ([`set`]: `uavplan` calls
//! mimalloc's `mi_collect(true)`); without it (the tests' in-process servers), nothing is done.
use std::sync::{Mutex, OnceLock};

/// A job that keeps at least this many bytes (events, its result among them) is large: the
/// worker that ran it releases the freed memory afterwards. Small jobs never pay for it (the
/// allocator's purge delay keeps their pages warm: see `src/main.rs`).
pub const LARGE_JOB_BYTES: usize = 1 << 20;

static RELEASE: OnceLock<fn()> = OnceLock::new();

/// One release at a time: mimalloc purges its arenas on one thread at a time and a second
/// thread asking meanwhile skips the purge (the memory it freed would stay resident).
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Set, once for the process, what releases the memory freed on the calling thread (and any
/// the allocator can purge); `false` if it was already set.
pub fn set(release: fn()) -> bool {
    RELEASE.set(release).is_ok()
}

/// Called by a worker after a job that keeps `kept_bytes`: release the freed memory if the
/// job was large and a release is set.
pub(crate) fn after_job(kept_bytes: usize) {
    if kept_bytes >= LARGE_JOB_BYTES {
        if let Some(release) = RELEASE.get() {
            let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
            release();
        }
    }
}
