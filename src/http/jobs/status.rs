//! The vocabulary of a job's life: its status and why its cancel flag was raised.
use serde::Serialize;

/// Status of a job.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JobStatus {
    /// Accepted and waiting for a worker.
    Queued,
    /// Being solved by a worker.
    Running,
    /// Ended with a plan (`result`).
    Succeeded,
    /// Ended without a plan: the planner failed, the time limit expired, or it crashed.
    Failed,
    /// Ended by a cancellation (client, `/v1/solve` client gone, or shutdown).
    Cancelled,
}

impl JobStatus {
    /// The status's name in the API (`"queued"`, `"running"`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Queued => "queued",
            Self::Running => "running",
            Self::Succeeded => "succeeded",
            Self::Failed => "failed",
            Self::Cancelled => "cancelled",
        }
    }
    /// Whether the status is an end state (`succeeded`, `failed` or `cancelled`).
    pub fn is_final(self) -> bool {
        matches!(self, Self::Succeeded | Self::Failed | Self::Cancelled)
    }
}

/// Why a job's cancel flag was raised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CancelCause {
    /// `DELETE /v1/plans/{id}`.
    Client,
    /// The client of a synchronous `/v1/solve` disconnected.
    ClientGone,
    /// The job's time limit expired (ends as `failed` / `timeout`).
    Timeout,
    /// The server is shutting down.
    Shutdown,
    /// The server is shutting down and the job goes back to the shared queue (Redis store):
    /// it does not end here.
    HandOver,
    /// Another replica took the job over (this replica's lease on it lapsed): it does not
    /// end here.
    LeaseLost,
}

impl CancelCause {
    /// The failure reason a job cancelled for this cause gets (`queued`: before it ran).
    pub(crate) fn reason(self, queued: bool) -> &'static str {
        match (self, queued) {
            (Self::Client, _) => "cancelled by the client (DELETE)",
            (Self::ClientGone, _) => "cancelled: the client of /v1/solve disconnected",
            (Self::Timeout, true) => "timeout: the job waited in the queue past its time limit",
            (Self::Timeout, false) => "timeout",
            (Self::Shutdown, true) => "cancelled: the server shut down before the job started",
            (Self::Shutdown, false) => {
                "cancelled: the server shut down and the job did not finish within the grace period"
            }
            (Self::HandOver, _) => "handed over: the replica shut down; the job is queued again",
            (Self::LeaseLost, _) => "lease lost: another replica runs the job",
        }
    }
}
