//! The job store seam: the handlers and the shutdown talk to a [`JobStore`] and do not know
//! which one. [`MemoryStore`] (the default) keeps the jobs in this process;
//! [`redis::RedisStore`] shares the queue, the jobs and their events between replicas.
mod contract;
pub mod memory;
pub mod redis;

pub use crate::http::jobs::index::{IdempotencyOr, Idempotent, JobIndex, StoreLimits};
pub use crate::http::jobs::NewJob;
pub use contract::{JobStore, ListQuery, Page, SharedQueue, StoreError};
pub use memory::MemoryStore;
