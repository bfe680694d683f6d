//! Scheduling class of the service's async (HTTP) threads (Linux).
//!
//! When every core runs a solver, each wake-up of the async thread (a request arrives, a job
//! ends, a progress event is due) preempts a solver; in a VM such a switch costs tens of µs of
//! the solver's time and caches. `SCHED_BATCH` keeps the thread's fair share of CPU but its
//! wake-ups do not preempt: it runs when a solver blocks or at the next scheduler tick, and
//! handles whatever has arrived in one go. That only pays while jobs wait in the queue: with
//! idle solvers, a delayed async thread delays their next job. Hence the default, `adaptive`:
//! batch while there are more jobs than solvers, normal otherwise. Measured on the 2-core
//! machine (ex1): solver-thread involuntary context switches per solve 2.4 → 0.55 (sync,
//! concurrency 4) and 24 → 1.6 (async, concurrency 16); at concurrency 2 batch would cost
//! ~10 % of throughput, adaptive keeps normal there.
use std::cell::Cell;

/// `--http-sched`: the scheduling class of the async threads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum HttpSched {
    /// `SCHED_BATCH` while more jobs than solver threads are accepted (queue non-empty),
    /// `SCHED_OTHER` otherwise; re-decided at each submission (default).
    #[default]
    Adaptive,
    /// Always `SCHED_BATCH`.
    Batch,
    /// Always `SCHED_OTHER`: wake-ups preempt solvers at once.
    Normal,
}

/// A thread's scheduling policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Policy {
    /// `SCHED_OTHER`.
    Normal,
    /// `SCHED_BATCH`.
    Batch,
}

thread_local! {
    /// The policy this module last set on the thread (`None`: never set, inherited).
    static CURRENT: Cell<Option<Policy>> = const { Cell::new(None) };
}

/// The policy an async thread starts with under `setting`.
pub fn initial(setting: HttpSched) -> Policy {
    match setting {
        HttpSched::Batch => Policy::Batch,
        HttpSched::Adaptive | HttpSched::Normal => Policy::Normal,
    }
}

/// Under `adaptive`, called on the async thread after each submission: batch iff
/// `saturated()` (more accepted jobs than solver threads; asked only under `adaptive`). A
/// system call only on a change.
pub fn adapt(setting: HttpSched, saturated: impl FnOnce() -> bool) {
    if setting == HttpSched::Adaptive {
        let want = if saturated() {
            Policy::Batch
        } else {
            Policy::Normal
        };
        if CURRENT.get() != Some(want) {
            // Best effort: a failure leaves the class as it was, which is only slower.
            let _ = apply_to_current_thread(want);
        }
    }
}

/// Put the calling thread in `policy` (threads inherit their creator's policy: the solver
/// threads, started from an async thread, set `Normal` themselves). A no-op off Linux.
pub fn apply_to_current_thread(policy: Policy) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        let p = match policy {
            Policy::Normal => libc::SCHED_OTHER,
            Policy::Batch => libc::SCHED_BATCH,
        };
        let param = libc::sched_param { sched_priority: 0 };
        // SAFETY: `sched_setscheduler` reads `param` (a valid, initialized struct) and changes
        // the policy of the calling thread (pid 0); it has no other memory effects.
        let rc = unsafe { libc::sched_setscheduler(0, p, &param) };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    CURRENT.set(Some(policy));
    Ok(())
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    fn policy() -> i32 {
        // SAFETY: plain query of the calling thread's policy.
        unsafe { libc::sched_getscheduler(0) }
    }

    #[test]
    fn policies_apply_to_the_calling_thread_and_are_inherited() {
        std::thread::spawn(|| {
            apply_to_current_thread(Policy::Batch).expect("SCHED_BATCH needs no privilege");
            assert_eq!(policy(), libc::SCHED_BATCH);
            std::thread::spawn(|| {
                assert_eq!(policy(), libc::SCHED_BATCH, "inherited");
                apply_to_current_thread(Policy::Normal).unwrap();
                assert_eq!(policy(), libc::SCHED_OTHER);
            })
            .join()
            .unwrap();
        })
        .join()
        .unwrap();
        assert_eq!(policy(), libc::SCHED_OTHER, "other threads untouched");
    }

    #[test]
    fn adaptive_follows_saturation_and_fixed_settings_do_not() {
        std::thread::spawn(|| {
            adapt(HttpSched::Adaptive, || true);
            assert_eq!(policy(), libc::SCHED_BATCH);
            adapt(HttpSched::Adaptive, || true);
            assert_eq!(policy(), libc::SCHED_BATCH);
            adapt(HttpSched::Adaptive, || false);
            assert_eq!(policy(), libc::SCHED_OTHER);
            adapt(HttpSched::Normal, || true);
            adapt(HttpSched::Batch, || false);
            assert_eq!(
                policy(),
                libc::SCHED_OTHER,
                "fixed settings are set once, at start"
            );
        })
        .join()
        .unwrap();
        assert_eq!(initial(HttpSched::Batch), Policy::Batch);
        assert_eq!(initial(HttpSched::Adaptive), Policy::Normal);
    }
}
