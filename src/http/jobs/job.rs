//! A job's state machine: its state behind a lock, its event history and the watches that
//! wake the async side.
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant, SystemTime};

use bytes::Bytes;
use serde_json::json;
use tokio::sync::watch;

use super::event::JobEvent;
use super::event::{MAX_EVENTS_PER_JOB, MAX_HISTORY_BYTES_PER_JOB};
use super::status::{CancelCause, JobStatus};
use super::timestamp::rfc3339;
use crate::planner::{Failure, PlanResult, Progress};
use crate::scenario::{Scenario, ScenarioError};

/// The next job's [`Job::seq`].
static NEXT_SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// Mutable part of a job.
#[derive(Debug)]
pub struct JobState {
    /// Where the job is in its life.
    pub status: JobStatus,
    /// The kept events, in id order (id `i + 1` at index `i`).
    pub events: Vec<Arc<JobEvent>>,
    /// Bytes of event data in `events`.
    pub history_bytes: usize,
    pub(super) next_event_id: u64,
    /// Progress reports of the planner so far, kept or not.
    pub progress_count: usize,
    /// Progress reports counted but not kept as events (history full, or a `/v1/solve` job).
    pub progress_dropped: usize,
    /// JSON text of the last progress report (kept even when the history is full; `None`
    /// for a `/v1/solve` job, whose progress is only counted).
    pub last_progress: Option<String>,
    /// Where the job's result, once it has ended with one, sits inside the final event's data:
    /// the result is kept only as those bytes (serialized once, by the worker, and counted in
    /// `history_bytes`); [`JobState::result_bytes`] gives them, [`JobState::result`] parses them.
    pub(super) result_span: Option<std::ops::Range<usize>>,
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
    /// The run's number, counted by a shared store (1: the first; more: run again after its
    /// replica stopped), sent in the `started` event.
    pub attempt: u32,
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
            result_span: None,
            failure: None,
            rejected: None,
            cancel_cause: None,
            started_at: None,
            finished_at: None,
            worker: None,
            attempt: 1,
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

    /// Whether the job has ended with a result.
    pub fn has_result(&self) -> bool {
        self.result_span.is_some()
    }

    /// The result parsed back from its bytes (the same values: floats round-trip exactly).
    /// `None` without a result; `Some(Err)` only if the kept bytes do not parse.
    pub fn result(&self) -> Option<Result<PlanResult, serde_json::Error>> {
        self.result_bytes().map(|b| serde_json::from_slice(&b))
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
    pub(super) cancel: AtomicBool,
    /// Open SSE streams of this job (capped by `--sse-max-per-job`).
    pub(crate) subscribers: std::sync::atomic::AtomicUsize,
    pub(super) state: Mutex<JobState>,
    pub(super) events_tx: watch::Sender<u64>,
    /// Becomes `true` with the final event (waiters for the result need not wake per progress).
    pub(super) final_tx: watch::Sender<bool>,
    /// The completion webhook's delivery state, if the job has a `callback_url`.
    pub webhook: std::sync::OnceLock<Arc<super::webhook::WebhookStatus>>,
    /// The request that created the job here (its request id and trace); `None` for a copy
    /// of a job created elsewhere.
    pub origin: Option<crate::http::trace::RequestTrace>,
    /// The span of its queue wait, ended when it starts or ends ([`Job::end_queue_wait`]).
    pub(super) queue_span: Mutex<Option<tracing::Span>>,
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
        let id = uuid::Uuid::new_v4().simple().to_string();
        let origin = crate::http::trace::current();
        let queue_span = Mutex::new(crate::http::trace::queue_span(&origin, &id));
        let job = Arc::new(Self {
            id,
            origin,
            queue_span,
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

    /// End the span of the job's queue wait (it has started, or ended queued).
    pub(super) fn end_queue_wait(&self) {
        let span = self
            .queue_span
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take();
        drop(span);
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

    pub(super) fn push(&self, st: &mut JobState, kind: &'static str, data: String) {
        let id = st.next_event_id;
        st.next_event_id += 1;
        let ev = JobEvent::new(id, kind, &data);
        st.history_bytes += ev.wire.len();
        st.events.push(Arc::new(ev));
        self.events_tx.send_replace(id);
        if st.status != JobStatus::Queued {
            self.end_queue_wait();
        }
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
        let data = json!({
            "id": self.id, "status": "running", "started_at": rfc3339(now), "worker": worker,
            "attempt": st.attempt,
        });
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
}
