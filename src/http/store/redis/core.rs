//! The store's state and what every part of it shares: the key names, the settings, the
//! connection's target, the jobs running here.
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize};
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use tokio::sync::Notify;

use super::scripts;
use super::target::{Conn, Spec, Target};
use crate::http::jobs::{Job, JobMeta, JobStatus, NewJob};
use crate::http::store::{JobIndex, StoreError};
use crate::http::telemetry::Metrics;
use crate::http::webhooks::{self, Webhooks};
use crate::http::workers::pool::Pool;

/// Prefix of every key: the hash tag `{uavplan}` puts the whole store in one slot (one node
/// of a Redis Cluster), so that every script's keys are in the same slot.
pub const PREFIX: &str = "{uavplan}:";
/// The queue's stream.
pub const QUEUE: &str = "{uavplan}:queue";
/// The queue's consumer group.
pub const GROUP: &str = "workers";
/// The live replicas, by the end of their heartbeat's lease.
pub const REPLICAS: &str = "{uavplan}:replicas";
/// Each live replica's `workers:queue`.
pub const CAPACITIES: &str = "{uavplan}:capacities";

pub(super) fn job_key(id: &str) -> String {
    format!("{PREFIX}job:{id}")
}
pub(super) fn events_key(id: &str) -> String {
    format!("{PREFIX}events:{id}")
}
pub(super) fn owner_key(owner: &Option<Arc<str>>) -> String {
    match owner {
        None => format!("{PREFIX}owner:-"),
        Some(o) => format!("{PREFIX}owner:k:{o}"),
    }
}
pub(super) fn hooks_key() -> String {
    format!("{PREFIX}hooks")
}
/// The finished jobs, by the time they ended.
pub(super) const FINISHED: &str = "{uavplan}:finished";
/// The key of an `Idempotency-Key` record; `None`: a key no job sets.
pub(super) fn idem_key(key: Option<&str>) -> String {
    format!("{PREFIX}idem:{}", key.unwrap_or("-"))
}
/// A job being submitted, with what the submit script is given of it.
pub(super) struct Submission {
    pub(super) job: Arc<Job>,
    /// The data of its `queued` event.
    pub(super) queued: String,
    /// Its [`JobMeta`] as JSON.
    pub(super) meta: String,
    /// The key of its `Idempotency-Key` record, if it has one.
    pub(super) idem: Option<String>,
    /// Whether it has a `callback_url` (it counts against the pending webhooks).
    pub(super) callback: bool,
}

impl Submission {
    /// The submission of `n`, whose webhook goes to the checked `callback`.
    pub(super) fn of(n: NewJob, callback: Option<reqwest::Url>) -> Self {
        let job = Job::new(
            n.scenario,
            n.time_limit,
            n.fingerprint,
            n.idempotency_key,
            false,
            n.owner,
        );
        let has_callback = callback.is_some();
        if let Some(url) = callback {
            let _ = job
                .webhook
                .set(Arc::new(webhooks::WebhookStatus::new(url, &job.id)));
        }
        let queued = job.events_after(0).0[0].data().to_string();
        let meta = serde_json::to_string(&JobMeta::of(&job)).expect("a job's meta serializes");
        let idem = job.idempotency_key.as_deref().map(|k| idem_key(Some(k)));
        Self {
            job,
            queued,
            meta,
            idem,
            callback: has_callback,
        }
    }
}

/// Whether a worker of this replica is reserved for a submission, and its run's token
/// (empty when none is).
pub(super) struct Taker {
    pub(super) here: bool,
    pub(super) token: String,
}

pub(super) fn now_ms() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or_default()
        .as_millis() as u64
}

/// The Redis store's settings (`AppState::connect` reads them from the service's settings).
#[derive(Clone)]
pub struct RedisSettings {
    /// `redis://HOST:PORT[/DB]`.
    pub url: String,
    /// This replica's consumer name (unique per process).
    pub replica: String,
    /// A lease's length.
    pub lease: Duration,
    /// Runs of a job before it fails `worker_lost`.
    pub max_attempts: u32,
    /// This replica's `--workers` and `--queue`: the live replicas' sums limit the active
    /// (queued + running) jobs of the cluster.
    pub capacity: (usize, usize),
    /// How long a submission whose reply Redis owes is retried before it is given up as not
    /// stored.
    pub submit_window: Duration,
    /// How long a finished job is kept.
    pub keep_for: Duration,
    /// Most finished jobs kept.
    pub keep_jobs: usize,
    /// The service's metrics.
    pub metrics: Arc<Metrics>,
    /// Replicas that must hold a submission before it is answered 202 (`WAIT`; 0: none).
    pub wait_replicas: u32,
    /// The certificate authority TLS connections to Redis trust (`None`: the system's).
    pub ca_file: Option<std::path::PathBuf>,
}

/// Why Redis refuses this replica's credentials (a wrong password or user, or none where one
/// is required), if it does: no retry mends that, so the start fails. `None` as well when
/// Redis cannot be reached now (the replica starts and keeps reconnecting).
pub(super) async fn refused_credentials(target: &Target) -> Option<String> {
    // One plain connection, no retries (a connection manager retries a refusal for longer).
    let probe = async {
        let mut c = target
            .server()
            .await?
            .get_multiplexed_async_connection()
            .await?;
        redis::cmd("PING").query_async::<String>(&mut c).await
    };
    let e = tokio::time::timeout(Duration::from_secs(2), probe)
        .await
        .ok()?
        .err()?;
    let refused = e.kind() == redis::ErrorKind::AuthenticationFailed
        || matches!(e.code(), Some("NOAUTH" | "WRONGPASS"));
    refused.then(|| {
        format!("Redis refused this replica's credentials ({e}): check the user and password in --store")
    })
}

/// The clients `--store` names, trusting `--redis-ca-file` for TLS if given.
pub(super) fn open_target(settings: &RedisSettings) -> Result<Target, StoreError> {
    let spec = Spec::parse(&settings.url).map_err(StoreError)?;
    let ca = match &settings.ca_file {
        Some(p) => Some(std::fs::read(p).map_err(|e| {
            StoreError(format!("cannot read --redis-ca-file {}: {e}", p.display()))
        })?),
        None => None,
    };
    Target::open(&spec, ca.as_deref()).map_err(|e| StoreError(e.to_string()))
}

/// How long a submission is retried while Redis does not answer: up to 15 s, and within the
/// request's time limit (less the clock margin and a last round trip), at least 0.5 s.
pub fn submit_window(request_timeout: Duration) -> Duration {
    request_timeout
        .saturating_sub(CLOCK_MARGIN + Duration::from_secs(2))
        .clamp(Duration::from_millis(500), Duration::from_secs(15))
}

/// How long a submission waits for `--redis-wait-replicas` replicas to hold it.
pub(super) const WAIT_TIMEOUT: Duration = Duration::from_secs(2);

/// How far the replicas' clocks may be from Redis's: a submission not answered by its "not
/// after" time plus this is given up (Redis refuses it after that time).
pub(super) const CLOCK_MARGIN: Duration = Duration::from_secs(2);

/// Whether a command that failed with `e` may still have run in Redis (a timeout, a
/// connection lost after sending): its outcome must be resolved before any decision.
pub(super) fn ambiguous(e: &redis::RedisError) -> bool {
    e.is_io_error() && !e.is_connection_refusal()
}

/// This replica's `workers:queue` as the scripts read it.
pub(super) fn capacity_arg(c: (usize, usize)) -> String {
    format!("{}:{}", c.0, c.1)
}

/// A job this replica runs: its run's token, queue entry and what of its events is written.
pub(crate) struct Running {
    pub job: Arc<Job>,
    pub token: String,
    pub entry: String,
    /// Id of the last event written to Redis.
    pub published: tokio::sync::Mutex<u64>,
}

/// The shared store (see the module's documentation).
pub struct RedisStore {
    pub(super) settings: RedisSettings,
    pub(super) target: Target,
    pub(super) conn: Mutex<Option<Conn>>,
    /// Bumped when the connection moves to another server (a Sentinel's new master): the
    /// feeder and the notifications reconnect.
    pub(super) generation: AtomicU64,
    /// The server connected to (Sentinel only).
    pub(super) master: Mutex<Option<String>>,
    pub(super) scripts: scripts::Scripts,
    pub(super) pool: Pool,
    pub(super) index: Arc<JobIndex>,
    pub(super) running: Mutex<HashMap<String, Arc<Running>>>,
    /// Copies of jobs run elsewhere, woken by the `notify` channel.
    pub(super) followers: Mutex<HashMap<String, Arc<Notify>>>,
    /// A worker became free.
    pub(super) free: Notify,
    /// Workers reserved by submissions that take their job here.
    pub(super) taking: AtomicUsize,
    pub(super) closed: AtomicBool,
    pub(super) rt: tokio::runtime::Handle,
    pub(super) me: std::sync::Weak<RedisStore>,
    /// The webhook deliveries (this store holds their records and hands them over).
    pub(super) webhooks: Arc<Webhooks>,
}

pub(super) fn status_of(s: &str) -> JobStatus {
    match s {
        "succeeded" => JobStatus::Succeeded,
        "failed" => JobStatus::Failed,
        "cancelled" => JobStatus::Cancelled,
        "running" => JobStatus::Running,
        _ => JobStatus::Queued,
    }
}
