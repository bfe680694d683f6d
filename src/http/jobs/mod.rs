//! A job: its state machine, event history and outcome policy. Plain std + a
//! `tokio::sync::watch` per job to wake the async side (SSE streams, `/v1/solve`); no axum.
//!
//! A job's life: `queued` → `running` → `succeeded` | `failed` | `cancelled` (or `queued` →
//! `cancelled`). Every transition and every progress report appends an event with the next
//! id (1, 2, …) to the job's history, so an SSE client can resume from any id.
//!
//! Each job's history is bounded by [`MAX_EVENTS_PER_JOB`] events and
//! [`MAX_HISTORY_BYTES_PER_JOB`] bytes (progress beyond either is counted, not kept).
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use bytes::Bytes;
use serde::Serialize;
use serde_json::{json, Value};
use tokio::sync::watch;

use crate::planner::{Failure, FailureCode, PlanResult, PlanStatus, Progress};
use crate::scenario::{Scenario, ScenarioError};

mod replica;
pub use replica::JobMeta;

/// The next job's [`Job::seq`].
static NEXT_SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// Most events kept per job; progress reports beyond it are counted but not kept.
pub const MAX_EVENTS_PER_JOB: usize = 10_000;
/// Most bytes of event data kept per job; progress reports beyond it are counted but not kept.
pub const MAX_HISTORY_BYTES_PER_JOB: usize = 16 << 20;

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

/// One server-sent event of a job: `queued`, `started`, `progress`, `succeeded`, `failed`,
/// `cancelled`. Kept as its bytes on the wire (`id: …\nevent: …\ndata: <JSON>\n\n`), made
/// once and shared by every subscriber (a stalled one pins a reference, not a copy).
#[derive(Clone, Debug)]
pub struct JobEvent {
    /// The event's id within its job (1, 2, …), sent as the SSE `id:`.
    pub id: u64,
    /// The event's type, sent as the SSE `event:` (`queued`, `started`, `progress`, …).
    pub kind: &'static str,
    /// The whole event as sent on the wire, blank line included.
    pub wire: Bytes,
    /// Where the JSON data sits in `wire`.
    data: std::ops::Range<usize>,
}

impl JobEvent {
    fn new(id: u64, kind: &'static str, data: &str) -> Self {
        // serde_json's compact output has no raw newline, so the data is one `data:` line.
        debug_assert!(!data.contains('\n'));
        let mut w = Vec::with_capacity(data.len() + kind.len() + 40);
        w.extend_from_slice(format!("id: {id}\nevent: {kind}\ndata: ").as_bytes());
        let start = w.len();
        w.extend_from_slice(data.as_bytes());
        let end = w.len();
        w.extend_from_slice(b"\n\n");
        Self {
            id,
            kind,
            wire: Bytes::from(w),
            data: start..end,
        }
    }
    /// The event's JSON data.
    pub fn data(&self) -> &str {
        std::str::from_utf8(&self.wire[self.data.clone()]).unwrap_or("")
    }
    /// Whether this is the job's final event (`succeeded`, `failed` or `cancelled`).
    pub fn is_final(&self) -> bool {
        matches!(self.kind, "succeeded" | "failed" | "cancelled")
    }
}

/// Mutable part of a job.
#[derive(Debug)]
pub struct JobState {
    /// Where the job is in its life.
    pub status: JobStatus,
    /// The kept events, in id order (id `i + 1` at index `i`).
    pub events: Vec<Arc<JobEvent>>,
    /// Bytes of event data in `events`.
    pub history_bytes: usize,
    next_event_id: u64,
    /// Progress reports of the planner so far, kept or not.
    pub progress_count: usize,
    /// Progress reports counted but not kept as events (history full, or a `/v1/solve` job).
    pub progress_dropped: usize,
    /// JSON text of the last progress report (kept even when the history is full; `None`
    /// for a `/v1/solve` job, whose progress is only counted).
    pub last_progress: Option<String>,
    /// The planner's result, once the job has ended with one.
    pub result: Option<PlanResult>,
    /// Where the serialized `result` sits inside the final event's data (the result is
    /// serialized once, by the worker; `/v1/solve` answers with that slice).
    result_span: Option<std::ops::Range<usize>>,
    /// Why the job failed or was cancelled, once it has.
    pub failure: Option<Failure>,
    /// The planner's `Err` (an invalid scenario that `validate` let through).
    pub rejected: Option<ScenarioError>,
    /// Why the cancel flag was raised, if it was (the first cause).
    pub cancel_cause: Option<CancelCause>,
    /// Wall-clock time a worker started the job.
    pub started_at: Option<SystemTime>,
    /// Wall-clock time the job ended.
    pub finished_at: Option<SystemTime>,
    /// Index of the worker thread that ran the job.
    pub worker: Option<usize>,
    /// Time the job spent queued, from creation to the start of its solve.
    pub queue_wait: Option<Duration>,
    /// Time from the start of the solve to the job's end.
    pub solve_time: Option<Duration>,
}

impl Default for JobState {
    fn default() -> Self {
        Self {
            status: JobStatus::Queued,
            events: Vec::new(),
            history_bytes: 0,
            next_event_id: 1,
            progress_count: 0,
            progress_dropped: 0,
            last_progress: None,
            result: None,
            result_span: None,
            failure: None,
            rejected: None,
            cancel_cause: None,
            started_at: None,
            finished_at: None,
            worker: None,
            queue_wait: None,
            solve_time: None,
        }
    }
}

impl JobState {
    /// The serialized `result` (the bytes `serde_json::to_string(&result)` gives), once the
    /// job has ended with one: a slice of the final event (always the last), shared, not
    /// copied. The body of `/v1/solve`.
    pub fn result_bytes(&self) -> Option<Bytes> {
        let span = self.result_span.clone()?;
        let event = self.events.last()?;
        let (start, end) = (event.data.start + span.start, event.data.start + span.end);
        (end <= event.data.end).then(|| event.wire.slice(start..end))
    }
}

/// A planning job.
#[derive(Debug)]
pub struct Job {
    /// The job's id: a random UUID, 32 hex digits without hyphens.
    pub id: String,
    /// The scenario to plan.
    pub scenario: Scenario,
    /// Effective time limit (request's `solver.time_limit_s` capped, or the server default).
    pub time_limit: Duration,
    /// Wall-clock time the job was created (the API's `created_at`).
    pub created_at: SystemTime,
    /// Monotonic time the job was created (measures its queue wait).
    pub created: Instant,
    /// Hash of the canonical scenario (idempotency).
    pub fingerprint: u64,
    /// The request's `Idempotency-Key` header, if it had one.
    pub idempotency_key: Option<String>,
    /// `true` for a synchronous `/v1/solve` job.
    pub sync: bool,
    /// The API key (its NAME) that created the job; only it sees the job (`None`: no keys).
    pub owner: Option<Arc<str>>,
    /// Creation order, increasing over the process (the listing's order and cursor).
    pub seq: u64,
    cancel: AtomicBool,
    /// Open SSE streams of this job (capped by `--sse-max-per-job`).
    pub(crate) subscribers: std::sync::atomic::AtomicUsize,
    state: Mutex<JobState>,
    events_tx: watch::Sender<u64>,
    /// Becomes `true` with the final event (waiters for the result need not wake per progress).
    final_tx: watch::Sender<bool>,
    /// The completion webhook's delivery state, if the job has a `callback_url`.
    pub webhook: std::sync::OnceLock<Arc<super::webhooks::WebhookStatus>>,
}

/// How a job ended (computed by the worker or by a cancellation).
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The final status.
    pub status: JobStatus,
    /// The planner's result, if it returned one.
    pub result: Option<PlanResult>,
    /// Why the job did not succeed, if it did not.
    pub failure: Option<Failure>,
    /// The planner's `Err`, if it rejected the scenario.
    pub rejected: Option<ScenarioError>,
}

/// A job's settled, serialized final state (see [`Job::prepare_final`]).
pub(crate) struct Final {
    /// The id its final event gets.
    pub event_id: u64,
    /// The cancel cause it was settled against, if any.
    pub settled_by: Option<CancelCause>,
    /// The settled outcome.
    pub outcome: Outcome,
    finished_at: SystemTime,
    /// The final event's JSON data.
    pub data: String,
    result_span: Option<std::ops::Range<usize>>,
}

impl Job {
    /// A new queued job, with its `queued` event, and the next [`Job::seq`].
    pub fn new(
        scenario: Scenario,
        time_limit: Duration,
        fingerprint: u64,
        idempotency_key: Option<String>,
        sync: bool,
        owner: Option<Arc<str>>,
    ) -> Arc<Self> {
        let job = Arc::new(Self {
            id: uuid::Uuid::new_v4().simple().to_string(),
            scenario,
            time_limit,
            created_at: SystemTime::now(),
            created: Instant::now(),
            fingerprint,
            idempotency_key,
            sync,
            owner,
            seq: NEXT_SEQ.fetch_add(1, Ordering::Relaxed),
            cancel: AtomicBool::new(false),
            subscribers: Default::default(),
            state: Mutex::new(JobState::default()),
            events_tx: watch::channel(0).0,
            final_tx: watch::channel(false).0,
            webhook: Default::default(),
        });
        let data = json!({
            "id": job.id, "status": "queued", "created_at": rfc3339(job.created_at),
            "time_limit_s": job.time_limit.as_secs_f64(),
        });
        let mut st = job.lock();
        job.push(&mut st, "queued", data.to_string());
        drop(st);
        job
    }

    /// The mutable state (short critical sections only).
    pub fn lock(&self) -> MutexGuard<'_, JobState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The flag handed to the planner.
    pub fn cancel_flag(&self) -> &AtomicBool {
        &self.cancel
    }

    /// The job's current status.
    pub fn status(&self) -> JobStatus {
        self.lock().status
    }

    /// A receiver woken whenever an event is appended (its value: the last event id).
    pub fn subscribe(&self) -> watch::Receiver<u64> {
        self.events_tx.subscribe()
    }

    /// A receiver that becomes `true` once the job's final event is appended.
    pub fn subscribe_final(&self) -> watch::Receiver<bool> {
        self.final_tx.subscribe()
    }

    fn push(&self, st: &mut JobState, kind: &'static str, data: String) {
        let id = st.next_event_id;
        st.next_event_id += 1;
        let ev = JobEvent::new(id, kind, &data);
        st.history_bytes += ev.wire.len();
        st.events.push(Arc::new(ev));
        self.events_tx.send_replace(id);
        if st.status.is_final() {
            self.final_tx.send_replace(true);
        }
    }

    /// Events with id > `after`, and whether the job's final event is among all events.
    pub fn events_after(&self, after: u64) -> (Vec<Arc<JobEvent>>, bool) {
        let st = self.lock();
        // Ids are 1, 2, … in push order (events[i].id == i + 1).
        let from = usize::try_from(after)
            .unwrap_or(usize::MAX)
            .min(st.events.len());
        debug_assert!(st.events.get(from).is_none_or(|e| e.id == after + 1));
        (st.events[from..].to_vec(), st.status.is_final())
    }

    /// Queued → running (false if the job is no longer queued).
    pub(crate) fn mark_running(&self, worker: usize) -> bool {
        let mut st = self.lock();
        if st.status != JobStatus::Queued {
            return false;
        }
        let now = SystemTime::now();
        st.status = JobStatus::Running;
        st.started_at = Some(now);
        st.worker = Some(worker);
        st.queue_wait = Some(self.created.elapsed());
        let data = json!({"id": self.id, "status": "running", "started_at": rfc3339(now), "worker": worker});
        self.push(&mut st, "started", data.to_string());
        true
    }

    /// Record a progress report of the planner.
    pub(crate) fn push_progress(&self, p: &Progress) {
        if self.sync {
            // A `/v1/solve` job cannot be followed live (its id comes with its result), so its
            // steps are counted, not serialized and kept: that would be ~5 % of a solve's CPU
            // spent on events nobody can read in time. `POST /v1/plans` to follow progress.
            let mut st = self.lock();
            if !st.status.is_final() {
                st.progress_count += 1;
                st.progress_dropped += 1;
            }
            return;
        }
        let data = serde_json::to_string(p).unwrap_or_else(|_| "{}".into());
        let mut st = self.lock();
        if st.status.is_final() {
            return;
        }
        st.progress_count += 1;
        // Keep room for the final event.
        if st.events.len() + 1 < MAX_EVENTS_PER_JOB
            && st.history_bytes + data.len() < MAX_HISTORY_BYTES_PER_JOB
        {
            st.last_progress = Some(data.clone());
            self.push(&mut st, "progress", data);
        } else {
            st.last_progress = Some(data);
            st.progress_dropped += 1;
        }
    }

    /// Raise the cancel flag with a cause (the first cause wins). Returns false if the job is final.
    pub(crate) fn raise_cancel(&self, cause: CancelCause) -> bool {
        let mut st = self.lock();
        if st.status.is_final() {
            return false;
        }
        st.cancel_cause.get_or_insert(cause);
        self.cancel.store(true, Ordering::SeqCst);
        true
    }

    /// Why the cancel flag was raised, if it was.
    pub fn cancel_cause(&self) -> Option<CancelCause> {
        self.lock().cancel_cause
    }

    /// The outcome of a job cancelled without a solve result (queued, or forced at shutdown).
    pub(crate) fn cancelled_outcome(&self, cause: CancelCause, queued: bool) -> Outcome {
        Outcome {
            status: JobStatus::Cancelled,
            result: None,
            failure: Some(Failure {
                code: FailureCode::Cancelled,
                reason: cause.reason(queued).to_string(),
                continuation_step: None,
                obstacle: None,
            }),
            rejected: None,
        }
    }

    /// Turn what the planner returned into the job's outcome, before the cancel cause is
    /// applied (that happens in [`Job::finish`], under the lock that `raise_cancel` takes).
    pub(crate) fn outcome_of(
        &self,
        res: std::thread::Result<Result<PlanResult, ScenarioError>>,
    ) -> Outcome {
        let failed = |code, reason: String, result| Outcome {
            status: JobStatus::Failed,
            result,
            failure: Some(Failure {
                code,
                reason,
                continuation_step: None,
                obstacle: None,
            }),
            rejected: None,
        };
        match res {
            Err(panic) => {
                let msg = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into());
                failed(
                    FailureCode::Internal,
                    format!("internal error: the solver panicked: {msg}"),
                    None,
                )
            }
            Ok(Err(e)) => {
                let mut o = failed(
                    FailureCode::Internal,
                    format!("internal error: the planner rejected the scenario: {e}"),
                    None,
                );
                o.rejected = Some(e);
                o
            }
            Ok(Ok(r)) if r.status == PlanStatus::Succeeded => Outcome {
                status: JobStatus::Succeeded,
                result: Some(r),
                failure: None,
                rejected: None,
            },
            Ok(Ok(mut r)) => {
                let failure = r.failure.clone().unwrap_or(Failure {
                    code: FailureCode::Internal,
                    reason: "the planner failed without a reason".into(),
                    continuation_step: None,
                    obstacle: None,
                });
                r.failure = Some(failure.clone());
                Outcome {
                    status: JobStatus::Failed,
                    result: Some(r),
                    failure: Some(failure),
                    rejected: None,
                }
            }
        }
    }

    /// The final word on an outcome once the cancel flag was raised: a cancel (DELETE, a
    /// `/v1/solve` client gone, shutdown) ends `cancelled`, an expired time limit `failed` /
    /// `timeout`, whatever the planner returned; a succeeded result becomes a failed one with
    /// its route as `best_so_far`. A crash stays a crash; a cancellation outcome stays as is.
    fn settle(&self, o: Outcome, cause: Option<CancelCause>) -> Outcome {
        let Some(cause) = cause else { return o };
        let crashed = o
            .failure
            .as_ref()
            .is_some_and(|f| f.code == FailureCode::Internal);
        if o.status == JobStatus::Cancelled || crashed {
            return o;
        }
        let mut result = o.result;
        let prev = result
            .as_ref()
            .and_then(|r| r.failure.as_ref())
            .or(o.failure.as_ref());
        let (step, obstacle) = prev
            .map(|f| (f.continuation_step, f.obstacle))
            .unwrap_or((None, None));
        let (status, code, reason) = match cause {
            CancelCause::Timeout => (
                JobStatus::Failed,
                FailureCode::Timeout,
                format!(
                    "timeout: the job exceeded its time limit of {} s",
                    self.time_limit.as_secs_f64()
                ),
            ),
            c => (
                JobStatus::Cancelled,
                FailureCode::Cancelled,
                c.reason(false).to_string(),
            ),
        };
        let has_best = result
            .as_ref()
            .is_some_and(|r| r.status == PlanStatus::Succeeded || r.best_so_far.is_some());
        let failure = Failure {
            code,
            reason: if has_best {
                format!("{reason}; the best feasible route found until then is in best_so_far")
            } else {
                reason
            },
            continuation_step: step,
            obstacle,
        };
        if let Some(r) = result.as_mut() {
            r.stop_short(failure.clone());
        }
        Outcome {
            status,
            result,
            failure: Some(failure),
            rejected: o.rejected,
        }
    }

    /// End the job (no-op, returning `None`, if it already ended): settle the outcome against
    /// the cancel cause (see [`Job::settle`]) and append the final event, under one lock, so
    /// a cancel raised before (answered 202) is seen and one after finds the job final.
    /// `on_final` runs before the final state is visible, so a reader that sees the final
    /// status also sees what `on_final` recorded (the metrics). Returns the final status and
    /// failure code.
    pub(crate) fn finish(
        &self,
        o: Outcome,
        on_final: impl FnOnce(JobStatus, Option<FailureCode>),
    ) -> Option<(JobStatus, Option<FailureCode>)> {
        let mut st = self.lock();
        let f = self.prepare_locked(&st, o)?;
        Some(self.commit_locked(&mut st, f, on_final))
    }

    /// The job's final state, settled against the cancel cause raised so far and serialized,
    /// not yet applied (`None` if the job already ended). A shared store writes it first.
    pub(crate) fn prepare_final(&self, o: Outcome) -> Option<Final> {
        let st = self.lock();
        self.prepare_locked(&st, o)
    }

    /// Apply a [`Job::prepare_final`] as it is (no new settling); `None` if already final.
    pub(crate) fn commit_final(
        &self,
        f: Final,
        on_final: impl FnOnce(JobStatus, Option<FailureCode>),
    ) -> Option<(JobStatus, Option<FailureCode>)> {
        let mut st = self.lock();
        if st.status.is_final() {
            return None;
        }
        Some(self.commit_locked(&mut st, f, on_final))
    }

    fn prepare_locked(&self, st: &JobState, o: Outcome) -> Option<Final> {
        if st.status.is_final() {
            return None;
        }
        let o = self.settle(o, st.cancel_cause);
        let finished_at = SystemTime::now();
        // The final event is `{"id","status","finished_at"[,"failure"][,"metadata"]
        // [,"progress_dropped"][,"result"]}`, written directly (no `Value` tree: the result
        // holds the whole trajectory) and with the result serialized exactly once.
        #[derive(Serialize)]
        struct FinalEvent<'a> {
            id: &'a str,
            status: &'static str,
            finished_at: String,
            #[serde(skip_serializing_if = "Option::is_none")]
            failure: Option<&'a Failure>,
            #[serde(skip_serializing_if = "Option::is_none")]
            metadata: Option<&'a serde_json::Map<String, Value>>,
            #[serde(skip_serializing_if = "Option::is_none")]
            progress_dropped: Option<usize>,
        }
        let head = FinalEvent {
            id: &self.id,
            status: o.status.as_str(),
            finished_at: rfc3339(finished_at),
            failure: o
                .failure
                .as_ref()
                .filter(|_| o.status != JobStatus::Succeeded),
            progress_dropped: (st.progress_dropped > 0).then_some(st.progress_dropped),
            metadata: self.scenario.metadata.as_ref(),
        };
        let mut data = serde_json::to_string(&head).expect("the final event serializes");
        let mut result_span = None;
        if let Some(r) = &o.result {
            let r = serde_json::to_string(r).expect("a PlanResult always serializes");
            data.pop(); // the closing brace
            data.push_str(",\"result\":");
            result_span = Some(data.len()..data.len() + r.len());
            data.push_str(&r);
            data.push('}');
        }
        Some(Final {
            event_id: st.next_event_id,
            settled_by: st.cancel_cause,
            outcome: o,
            finished_at,
            data,
            result_span,
        })
    }

    fn commit_locked(
        &self,
        st: &mut JobState,
        f: Final,
        on_final: impl FnOnce(JobStatus, Option<FailureCode>),
    ) -> (JobStatus, Option<FailureCode>) {
        let o = f.outcome;
        let ended = (o.status, o.failure.as_ref().map(|f| f.code));
        on_final(ended.0, ended.1);
        st.status = o.status;
        st.finished_at = Some(f.finished_at);
        if let Some(s) = st.started_at {
            st.solve_time = f.finished_at.duration_since(s).ok();
        }
        st.result_span = f.result_span;
        st.result = o.result;
        st.failure = o.failure;
        st.rejected = o.rejected;
        self.push(st, o.status.as_str(), f.data);
        ended
    }

    /// The job's line in `GET /v1/plans`.
    pub fn summary(&self) -> Value {
        let st = self.lock();
        let mut v = json!({
            "id": self.id,
            "status": st.status.as_str(),
            "created_at": rfc3339(self.created_at),
            "finished_at": st.finished_at.map(rfc3339),
            "links": links(&self.id, st.status, self.scenario.origin.is_some()),
        });
        if let Some(name) = &self.scenario.name {
            v["name"] = json!(name);
        }
        if let Some(m) = &self.scenario.metadata {
            v["metadata"] = json!(m);
        }
        v
    }

    /// The JSON of `GET /v1/plans/{id}`.
    pub fn view(&self) -> Value {
        let st = self.lock();
        let mut v = json!({
            "id": self.id,
            "status": st.status.as_str(),
            "created_at": rfc3339(self.created_at),
            "started_at": st.started_at.map(rfc3339),
            "finished_at": st.finished_at.map(rfc3339),
            "time_limit_s": self.time_limit.as_secs_f64(),
            "progress": {
                "bvp_solves": st.progress_count,
                "last": st.last_progress.as_deref().and_then(|t| serde_json::from_str::<Value>(t).ok()),
            },
            "links": links(&self.id, st.status, self.scenario.origin.is_some()),
        });
        if let Some(name) = &self.scenario.name {
            v["name"] = json!(name);
        }
        if let Some(m) = &self.scenario.metadata {
            v["metadata"] = json!(m);
        }
        if st.status == JobStatus::Succeeded {
            v["result"] = json!(st.result);
        }
        if let Some(f) = &st.failure {
            v["failure"] = json!(f);
        }
        // A stopped search's route: beside the failure, never as `result`.
        if let Some(b) = st.result.as_ref().and_then(|r| r.best_so_far.as_ref()) {
            v["best_so_far"] = json!(b);
        }
        if let Some(w) = self.webhook.get() {
            v["webhook"] = w.view();
        }
        v
    }
}

/// The `links` object of a job: itself, its events, and the downloads that exist for it now
/// (see [`super::exports`]): the plot once it has finished; the trajectory exports once it
/// has succeeded; the mission only with the scenario's `origin`.
pub fn links(id: &str, status: JobStatus, has_origin: bool) -> Value {
    let base = format!("/v1/plans/{id}");
    let mut v = json!({
        "self": base,
        "events": format!("{base}/events"),
    });
    if status.is_final() {
        v["plot"] = json!(format!("{base}/plot.svg"));
    }
    if status == JobStatus::Succeeded {
        v["trajectory_csv"] = json!(format!("{base}/trajectory.csv"));
        v["trajectory_geojson"] = json!(format!("{base}/trajectory.geojson"));
        if has_origin {
            v["mission_plan"] = json!(format!("{base}/mission.plan"));
        }
    }
    v
}

/// A second-precision UTC RFC 3339 timestamp (with milliseconds).
pub fn rfc3339(t: SystemTime) -> String {
    let d = t.duration_since(UNIX_EPOCH).unwrap_or_default();
    let secs = d.as_secs() as i64;
    let (days, sod) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{:03}Z",
        sod / 3600,
        sod / 60 % 60,
        sod % 60,
        d.subsec_millis()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rfc3339_known_dates() {
        assert_eq!(rfc3339(UNIX_EPOCH), "1970-01-01T00:00:00.000Z");
        let t = UNIX_EPOCH + Duration::from_millis(1_709_251_199_123);
        assert_eq!(rfc3339(t), "2024-02-29T23:59:59.123Z");
    }
}
