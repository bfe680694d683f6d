//! Scheduling class of the service's light threads (Linux).
//!
//! On a machine whose cores all run solver threads, every wake-up of the async thread (a
//! request arrives, a job ends) preempts a solver; in a VM each such switch costs tens of µs
//! of the solver's time and caches. `SCHED_BATCH` keeps the thread's fair share of CPU but
//! makes its wake-ups not preempt: it runs when a solver blocks or at the next scheduler tick,
//! handling whatever has arrived in one go. Measured on the 2-core machine, ex1 at
//! concurrency 4: solver-thread involuntary context switches 2.2 → 0.7 per solve.

/// The scheduling class of the async (HTTP) threads, `--http-sched`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum HttpSched {
    /// `SCHED_BATCH` (default): wake-ups wait for a solver to block or for the scheduler tick
    /// (≤ 4 ms at 250 Hz) when every core is solving. Throughput first.
    #[default]
    Batch,
    /// `SCHED_OTHER`: wake-ups preempt solvers at once. Lowest HTTP latency under full load.
    Normal,
}

/// Put the calling thread in `class` (threads inherit their creator's class: the solver
/// threads, started from the async thread, set `Normal` themselves). A no-op off Linux.
pub fn apply_to_current_thread(class: HttpSched) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        let policy = match class {
            HttpSched::Normal => libc::SCHED_OTHER,
            HttpSched::Batch => libc::SCHED_BATCH,
        };
        let param = libc::sched_param { sched_priority: 0 };
        // SAFETY: `sched_setscheduler` reads `param` (a valid, initialized struct) and changes
        // the policy of the calling thread (pid 0); it has no other memory effects.
        let rc = unsafe { libc::sched_setscheduler(0, policy, &param) };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = class;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(target_os = "linux")]
    fn batch_is_applied_to_the_calling_thread_only() {
        std::thread::spawn(|| {
            apply_to_current_thread(HttpSched::Batch).expect("SCHED_BATCH needs no privilege");
            // SAFETY: plain query of the calling thread's policy.
            assert_eq!(unsafe { libc::sched_getscheduler(0) }, libc::SCHED_BATCH);
        })
        .join()
        .unwrap();
        // SAFETY: as above.
        assert_eq!(unsafe { libc::sched_getscheduler(0) }, libc::SCHED_OTHER);
        // A thread started from a batch thread inherits the class until it sets `Normal`.
        std::thread::spawn(|| {
            apply_to_current_thread(HttpSched::Batch).unwrap();
            std::thread::spawn(|| {
                // SAFETY: as above.
                assert_eq!(unsafe { libc::sched_getscheduler(0) }, libc::SCHED_BATCH);
                apply_to_current_thread(HttpSched::Normal).unwrap();
                // SAFETY: as above.
                assert_eq!(unsafe { libc::sched_getscheduler(0) }, libc::SCHED_OTHER);
            })
            .join()
            .unwrap();
        })
        .join()
        .unwrap();
    }
}
