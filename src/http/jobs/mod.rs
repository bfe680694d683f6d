//! A job: its state machine (`job.rs`), status vocabulary (`status.rs`), event log
//! (`event.rs`), outcome policy (`outcome.rs`), wire JSON (`view.rs`) and timestamps
//! (`timestamp.rs`). Plain std + a `tokio::sync::watch` per job to wake the async side (SSE
//! streams, `/v1/solve`); no axum.
//!
//! A job's life: `queued` → `running` → `succeeded` | `failed` | `cancelled` (or `queued` →
//! `cancelled`). Every transition and every progress report appends an event with the next
//! id (1, 2, …) to the job's history, so an SSE client can resume from any id.
//!
//! Each job's history is bounded by [`MAX_EVENTS_PER_JOB`] events and
//! [`MAX_HISTORY_BYTES_PER_JOB`] bytes (progress beyond either is counted, not kept).
mod event;
pub mod index;
mod job;
mod new;
mod outcome;
mod replica;
mod status;
mod timestamp;
mod view;
pub mod webhook;
pub use event::{JobEvent, MAX_EVENTS_PER_JOB, MAX_HISTORY_BYTES_PER_JOB};
pub use job::{Job, JobState};
pub use new::NewJob;
pub use outcome::Outcome;
pub use replica::JobMeta;
pub use status::{CancelCause, JobStatus};
pub use timestamp::rfc3339;
pub use view::links;
