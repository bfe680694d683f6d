//! The worker pool: a fixed set of OS threads that run the jobs, their scheduling and the
//! memory given back after each job; the slots of CPU-heavy request work, and each API
//! key's share of the jobs.
pub mod blocking;
pub mod pool;
pub mod quota;
pub mod release;
pub mod sched;
