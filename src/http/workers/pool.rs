//! The worker pool: N dedicated OS threads fed by a bounded FIFO queue, one solve per thread at
//! a time, a watchdog thread enforcing the per-job time limits. Plain std; no axum, no tokio
//! runtime needed.
use std::collections::{HashMap, VecDeque};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use crate::planner::{PlanResult, Progress};
use crate::scenario::{Scenario, ScenarioError};

use crate::http::jobs::index::{IdempotencyOr, JobIndex};
use crate::http::jobs::NewJob;
use crate::http::jobs::{CancelCause, Job, JobStatus, Outcome};
use crate::http::telemetry::Metrics;
use crate::http::workers::sched::Policy;

/// The planning function: [`crate::planner::plan`] in production, anything with its signature
/// in tests.
pub type PlanFn = Arc<
    dyn Fn(&Scenario, &mut dyn FnMut(&Progress), &AtomicBool) -> Result<PlanResult, ScenarioError>
        + Send
        + Sync,
>;

/// The production planner.
pub fn default_planner() -> PlanFn {
    Arc::new(crate::planner::plan)
}

/// Ends jobs: the local index, or a shared store that writes the final status first.
pub trait Finisher: Send + Sync {
    /// End `job` with `o` (see `Job::finish`); `None` if it had already ended.
    fn finish(
        &self,
        job: &Job,
        o: Outcome,
        on_final: &mut dyn FnMut(JobStatus, Option<crate::planner::FailureCode>),
    ) -> Option<(JobStatus, Option<crate::planner::FailureCode>)>;
}

impl Finisher for JobIndex {
    fn finish(
        &self,
        job: &Job,
        o: Outcome,
        on_final: &mut dyn FnMut(JobStatus, Option<crate::planner::FailureCode>),
    ) -> Option<(JobStatus, Option<crate::planner::FailureCode>)> {
        self.finish_job(job, o, on_final)
    }
}

/// Why a job was not accepted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SubmitError {
    /// Workers and queue are full; retry after this long.
    QueueFull(Duration),
    /// The pool is shutting down.
    ShuttingDown,
    /// The idempotency key was used with another body.
    IdempotencyMismatch,
    /// The shared store cannot be reached.
    Unavailable(String),
    /// `--webhook-max-pending` webhooks are pending over all replicas.
    WebhooksBusy,
}

/// What a cancellation did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CancelResult {
    /// The job was queued and is now cancelled.
    Cancelled,
    /// The job is running; its cancel flag is raised and it will end shortly.
    Requested,
    /// The job had already ended with this status.
    AlreadyFinished(JobStatus),
}

struct Queue {
    deque: VecDeque<Arc<Job>>,
    running: usize,
    /// Per owner (API key; one entry per key of the keys file, and `None`), for the fair
    /// pick of [`Queue::take_next`].
    owners: HashMap<Option<Arc<str>>, OwnerRuns>,
    /// Jobs started so far.
    starts: u64,
    closed: bool,
    stopped: bool,
}

impl Queue {
    /// The next job to start: the oldest job of the owner with the fewest jobs running, and
    /// among those of the owner whose last job started longest ago (FIFO when every job has
    /// the same owner), so one key's backlog delays another key's job by at most one solve.
    fn take_next(&mut self) -> Option<Arc<Job>> {
        let mut best: Option<(usize, (usize, u64))> = None;
        let mut seen: Vec<&Option<Arc<str>>> = vec![];
        for (i, j) in self.deque.iter().enumerate() {
            // Only an owner's oldest job can be its pick.
            if seen.contains(&&j.owner) {
                continue;
            }
            seen.push(&j.owner);
            let o = self.owners.get(&j.owner).copied().unwrap_or_default();
            let rank = (o.running, o.last_start);
            if best.is_none_or(|(_, b)| rank < b) {
                best = Some((i, rank));
            }
        }
        self.deque.remove(best?.0)
    }

    /// Count a job of `owner` starting or ending.
    fn count_owner(&mut self, owner: &Option<Arc<str>>, start: bool) {
        let o = self.owners.entry(owner.clone()).or_default();
        if start {
            self.starts += 1;
            o.running += 1;
            o.last_start = self.starts;
        } else {
            o.running = o.running.saturating_sub(1);
        }
    }
}

/// An owner's (API key's) jobs on the workers, for the fair pick.
#[derive(Clone, Copy, Debug, Default)]
struct OwnerRuns {
    running: usize,
    /// When its last job started (a count of starts; 0: never).
    last_start: u64,
}

/// A worker's running job and its deadline.
type Slot = Option<(Instant, Arc<Job>)>;

/// What the watchdog watches.
struct Slots {
    running: Vec<Slot>,
    /// When the sleeping watchdog looks next (`None` while it is awake). A job starting with a
    /// later deadline does not wake it: under load that would be one needless context switch,
    /// preempting a solver, per job.
    watchdog_wakes_at: Option<Instant>,
}

struct Shared {
    queue: Mutex<Queue>,
    queue_cv: Condvar,
    /// Running job and its deadline, per worker.
    slots: Mutex<Slots>,
    slots_cv: Condvar,
    planner: PlanFn,
    store: Arc<JobIndex>,
    finisher: std::sync::RwLock<Arc<dyn Finisher>>,
    /// Called when a worker becomes free (the shared store's feeder waits on it).
    on_free: std::sync::RwLock<Option<Arc<dyn Fn() + Send + Sync>>>,
    metrics: Arc<Metrics>,
    workers: usize,
    queue_capacity: usize,
    /// Workers inside the planner (a scheduling hint; see [`Pool::saturated`]).
    solving: AtomicUsize,
    /// How long a worker that finds the queue empty after a job polls before sleeping.
    idle_spin: Duration,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// The worker pool.
#[derive(Clone)]
pub struct Pool {
    shared: Arc<Shared>,
}

impl Pool {
    /// Start `workers` solver threads and the watchdog. `idle_spin`: how long a worker that
    /// finds the queue empty after a job polls for the next one before it sleeps.
    pub fn start(
        workers: usize,
        queue_capacity: usize,
        idle_spin: Duration,
        planner: PlanFn,
        store: Arc<JobIndex>,
        metrics: Arc<Metrics>,
    ) -> Self {
        let finisher: Arc<dyn Finisher> = store.clone();
        let shared = Arc::new(Shared {
            queue: Mutex::new(Queue {
                deque: VecDeque::new(),
                running: 0,
                owners: HashMap::new(),
                starts: 0,
                closed: false,
                stopped: false,
            }),
            queue_cv: Condvar::new(),
            slots: Mutex::new(Slots {
                running: vec![None; workers],
                watchdog_wakes_at: None,
            }),
            slots_cv: Condvar::new(),
            planner,
            store,
            finisher: std::sync::RwLock::new(finisher),
            on_free: std::sync::RwLock::new(None),
            metrics,
            workers,
            queue_capacity,
            solving: AtomicUsize::new(0),
            idle_spin,
        });
        // One solver per core: when there are no more workers than cores, pin worker i to
        // core i, so a worker waking for its next job finds its caches where it left them.
        let cores = core_affinity::get_core_ids().unwrap_or_default();
        let pin = workers <= cores.len();
        for i in 0..workers {
            let s = shared.clone();
            let core = if pin { cores.get(i).copied() } else { None };
            std::thread::Builder::new()
                .name(format!("uavplan-worker-{i}"))
                .spawn(move || {
                    if let Some(c) = core {
                        core_affinity::set_for_current(c);
                    }
                    // Solvers are normal threads whatever class the thread that started the
                    // pool has (the async thread may be SCHED_BATCH; see `crate::http::workers::sched`).
                    if let Err(e) =
                        crate::http::workers::sched::apply_to_current_thread(Policy::Normal)
                    {
                        tracing::warn!(error = %e, "cannot set a solver thread's scheduling class");
                    }
                    worker(s, i)
                })
                .expect("spawn a worker thread");
        }
        let s = shared.clone();
        std::thread::Builder::new()
            .name("uavplan-watchdog".into())
            .spawn(move || watchdog(s))
            .expect("spawn the watchdog thread");
        Self { shared }
    }

    /// Number of solver threads.
    pub fn workers(&self) -> usize {
        self.shared.workers
    }
    /// Most jobs that may wait for a worker; a submission beyond it gets
    /// [`SubmitError::QueueFull`].
    pub fn queue_capacity(&self) -> usize {
        self.shared.queue_capacity
    }
    /// Jobs waiting for a worker.
    pub fn queued(&self) -> usize {
        lock(&self.shared.queue).deque.len()
    }
    /// More accepted jobs than workers free to solve them: a queued job will wait for a
    /// solve to end. (Counts workers inside `plan`, not `running`, which also covers the
    /// finishing of a job: a worker that has just answered is free for the next job.)
    pub fn saturated(&self) -> bool {
        let q = lock(&self.shared.queue);
        q.deque.len() + self.shared.solving.load(Ordering::Relaxed) > self.shared.workers
    }
    /// Workers running a job.
    pub fn busy(&self) -> usize {
        lock(&self.shared.queue).running
    }
    /// Whether the pool was closed (shutdown begun) and refuses new jobs.
    pub fn is_closed(&self) -> bool {
        lock(&self.shared.queue).closed
    }

    /// Accept a job (or return the existing job of the same idempotency key and fingerprint)
    /// into this pool's own queue. Returns the job and whether it is new.
    pub fn submit(&self, n: NewJob, sync: bool) -> Result<(Arc<Job>, bool), SubmitError> {
        let s = &self.shared;
        let r = s
            .store
            .insert_with(n.idempotency_key.as_deref(), n.fingerprint, || {
                let mut q = lock(&s.queue);
                if q.closed {
                    return Err(SubmitError::ShuttingDown);
                }
                if q.deque.len() + q.running >= s.workers + s.queue_capacity {
                    return Err(SubmitError::QueueFull(self.retry_after(q.deque.len())));
                }
                let job = Job::new(
                    n.scenario.clone(),
                    n.time_limit,
                    n.fingerprint,
                    n.idempotency_key.clone(),
                    sync,
                    n.owner.clone(),
                );
                q.deque.push_back(job.clone());
                s.queue_cv.notify_one();
                Ok(job)
            });
        match r {
            Ok((job, new)) => {
                if new {
                    s.metrics.job_accepted();
                }
                Ok((job, new))
            }
            Err(IdempotencyOr::Mismatch) => Err(SubmitError::IdempotencyMismatch),
            Err(IdempotencyOr::Other(e)) => {
                s.metrics.job_rejected(match e {
                    SubmitError::ShuttingDown => "shutting_down",
                    SubmitError::QueueFull(_)
                    | SubmitError::IdempotencyMismatch
                    | SubmitError::Unavailable(_)
                    | SubmitError::WebhooksBusy => "queue_full",
                });
                Err(e)
            }
        }
    }

    /// A Retry-After estimate: the time for the jobs ahead to drain (1 s to 60 s).
    pub(crate) fn retry_after(&self, queued: usize) -> Duration {
        let mean = self
            .shared
            .metrics
            .mean_solve()
            .unwrap_or(Duration::from_secs(1));
        let est = mean.as_secs_f64() * (queued + 1) as f64 / self.shared.workers as f64;
        Duration::from_secs(est.ceil().clamp(1.0, 60.0) as u64)
    }

    /// Use `f` to end jobs from now on (a shared store), and call `on_free` whenever a worker
    /// becomes free.
    pub fn attach(&self, f: Arc<dyn Finisher>, on_free: Arc<dyn Fn() + Send + Sync>) {
        *self
            .shared
            .finisher
            .write()
            .unwrap_or_else(|e| e.into_inner()) = f;
        *self
            .shared
            .on_free
            .write()
            .unwrap_or_else(|e| e.into_inner()) = Some(on_free);
    }

    /// Workers neither running a job nor with one waiting for them.
    pub fn free_workers(&self) -> usize {
        let q = lock(&self.shared.queue);
        self.shared
            .workers
            .saturating_sub(q.deque.len() + q.running)
    }

    /// Hand a job taken from a shared queue to the next free worker (false once closed).
    pub fn enqueue(&self, job: Arc<Job>) -> bool {
        let mut q = lock(&self.shared.queue);
        if q.closed {
            return false;
        }
        q.deque.push_back(job);
        self.shared.queue_cv.notify_one();
        true
    }

    /// Take every job still waiting for a worker that came from a shared queue (shutdown:
    /// they go back to it).
    pub fn take_shared_queued(&self) -> Vec<Arc<Job>> {
        let mut q = lock(&self.shared.queue);
        let (shared, local): (VecDeque<_>, VecDeque<_>) = q.deque.drain(..).partition(|j| !j.sync);
        q.deque = local;
        shared.into()
    }

    /// Cancel a queued or running job.
    pub fn cancel(&self, job: &Arc<Job>, cause: CancelCause) -> CancelResult {
        let s = &self.shared;
        let removed = {
            let mut q = lock(&s.queue);
            match q.deque.iter().position(|j| Arc::ptr_eq(j, job)) {
                Some(pos) => q.deque.remove(pos),
                None => None,
            }
        };
        if let Some(job) = removed {
            finish(s, &job, job.cancelled_outcome(cause, true), false);
            return CancelResult::Cancelled;
        }
        if job.raise_cancel(cause) {
            tracing::info!(job_id = %job.id, ?cause, "cancel requested");
            CancelResult::Requested
        } else {
            CancelResult::AlreadyFinished(job.status())
        }
    }

    /// Shutdown, step 1: refuse new jobs, cancel every queued job. Returns how many were cancelled.
    pub fn close(&self) -> usize {
        let s = &self.shared;
        let drained: Vec<_> = {
            let mut q = lock(&s.queue);
            q.closed = true;
            q.deque.drain(..).collect()
        };
        for job in &drained {
            finish(
                s,
                job,
                job.cancelled_outcome(CancelCause::Shutdown, true),
                false,
            );
        }
        drained.len()
    }

    /// Shutdown, step 2: raise the cancel flag of every running job; `shared_cause` for a
    /// job of a shared queue, [`CancelCause::Shutdown`] for a `/v1/solve` one.
    pub fn cancel_running(&self, shared_cause: CancelCause) -> usize {
        let slots = lock(&self.shared.slots);
        slots
            .running
            .iter()
            .flatten()
            .filter(|(_, j)| {
                j.raise_cancel(if j.sync {
                    CancelCause::Shutdown
                } else {
                    shared_cause
                })
            })
            .count()
    }

    /// Shutdown, step 3: end every job still not final as cancelled (a solve that ignores its
    /// cancel flag), and stop the threads once idle.
    pub fn stop(&self) {
        let s = &self.shared;
        for job in s.store.active() {
            finish(
                s,
                &job,
                job.cancelled_outcome(CancelCause::Shutdown, false),
                true,
            );
        }
        lock(&s.queue).stopped = true;
        s.queue_cv.notify_all();
        let _g = lock(&s.slots);
        s.slots_cv.notify_all();
    }
}

/// Count a job's end (and its solve, if it `ran` on a worker) and log it: one line per job.
pub(crate) fn record_finished(
    m: &Metrics,
    job: &Job,
    ran: bool,
    status: JobStatus,
    code: Option<crate::planner::FailureCode>,
) {
    let status = status.as_str();
    if ran {
        m.solve_finished(job.scenario.solver.strategy.as_str(), status);
    }
    let code = code
        .and_then(|c| serde_json::to_value(c).ok())
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    m.job_finished(status, &code);
    tracing::info!(job_id = %job.id, status, code, "job finished");
}

fn finish(s: &Shared, job: &Job, o: Outcome, ran: bool) {
    // The status and code as settled by the job (a raised cancel flag has the last word),
    // counted before any reader can see the final state.
    let mut record = |status: JobStatus, code: Option<crate::planner::FailureCode>| {
        record_finished(&s.metrics, job, ran, status, code);
    };
    let f = s.finisher.read().unwrap_or_else(|e| e.into_inner()).clone();
    f.finish(job, o, &mut record);
}

/// The next job this worker runs, marked running (`None`: the pool stopped). With the queue
/// empty right after a job it polls for `idle_spin` once, then sleeps.
fn next_job(s: &Shared, index: usize, spun: &mut bool) -> Option<Arc<Job>> {
    let spin = s.idle_spin;
    let mut q = lock(&s.queue);
    loop {
        if q.stopped {
            return None;
        }
        if let Some(job) = q.take_next() {
            if job.mark_running(index) {
                s.metrics.observe_queue_wait(job.created.elapsed());
                q.running += 1;
                q.count_owner(&job.owner, true);
                s.solving.fetch_add(1, Ordering::Relaxed);
                return Some(job);
            }
            continue;
        }
        // Queue empty right after a job: poll (yielding the core to anything runnable)
        // for `idle_spin` before sleeping. When the next job follows closely, as in a
        // closed loop with as many clients as workers, this saves the wake-up of a
        // sleeping thread, which in a VM means waking a halted vCPU.
        if !*spun && spin > Duration::ZERO {
            *spun = true;
            let t0 = Instant::now();
            while q.deque.is_empty() && !q.stopped && t0.elapsed() < spin {
                drop(q);
                std::thread::yield_now();
                q = lock(&s.queue);
            }
            continue;
        }
        q = s.queue_cv.wait(q).unwrap_or_else(|e| e.into_inner());
    }
}

fn worker(s: Arc<Shared>, index: usize) {
    // Whether this worker has already polled since its last job (it polls once, then sleeps).
    let mut spun = false;
    loop {
        let Some(job) = next_job(&s, index, &mut spun) else {
            return;
        };
        spun = false;
        let span = crate::http::trace::job_span(&job.origin, &job.id, index);
        let _enter = span.enter();
        // One INFO line per job ("job finished"); the start is DEBUG (a log line is a write
        // system call on the solver thread).
        tracing::debug!(time_limit_s = job.time_limit.as_secs_f64(), "job started");
        {
            let deadline = Instant::now() + job.time_limit;
            let mut slots = lock(&s.slots);
            slots.running[index] = Some((deadline, job.clone()));
            if slots.watchdog_wakes_at.is_some_and(|w| deadline < w) {
                s.slots_cv.notify_all();
            }
        }
        let t0 = Instant::now();
        let res = catch_unwind(AssertUnwindSafe(|| {
            let mut progress = |p: &Progress| {
                crate::http::trace::step(p);
                job.push_progress(p);
            };
            (s.planner)(&job.scenario, &mut progress, job.cancel_flag())
        }));
        let elapsed = t0.elapsed();
        s.solving.fetch_sub(1, Ordering::Relaxed);
        lock(&s.slots).running[index] = None;
        if res.is_err() {
            tracing::error!("the solver panicked; the job fails, the worker goes on");
        }
        let outcome = job.outcome_of(res);
        s.metrics.observe_solve(elapsed);
        finish(&s, &job, outcome, true);
        // The job's transient copies (and any job the store evicted for it) are freed now.
        let kept = job.lock().history_bytes;
        let owner = job.owner.clone();
        drop(job);
        crate::http::workers::release::after_job(kept);
        drop(_enter);
        let mut q = lock(&s.queue);
        q.running -= 1;
        q.count_owner(&owner, false);
        s.queue_cv.notify_all();
        drop(q);
        if let Some(f) = s.on_free.read().unwrap_or_else(|e| e.into_inner()).as_ref() {
            f();
        }
    }
}

fn watchdog(s: Arc<Shared>) {
    let mut slots = lock(&s.slots);
    loop {
        if lock(&s.queue).stopped {
            return;
        }
        let now = Instant::now();
        let mut next = now + Duration::from_secs(1);
        slots.watchdog_wakes_at = None;
        for (deadline, job) in slots.running.iter().flatten() {
            if *deadline <= now {
                if job.cancel_cause().is_none() && job.raise_cancel(CancelCause::Timeout) {
                    tracing::warn!(job_id = %job.id, "job over its time limit: cancelling");
                }
            } else {
                next = next.min(*deadline);
            }
        }
        let wait = next
            .saturating_duration_since(Instant::now())
            .max(Duration::from_millis(1));
        slots.watchdog_wakes_at = Some(Instant::now() + wait);
        slots = s
            .slots_cv
            .wait_timeout(slots, wait)
            .unwrap_or_else(|e| e.into_inner())
            .0;
    }
}
