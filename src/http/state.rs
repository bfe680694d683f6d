//! The state the handlers share ([`AppState`]: settings, pool, store, metrics, webhooks) and
//! the shutdown trigger.
use std::sync::Arc;

use tokio::sync::watch;

use crate::http::store::redis::RedisSettings;
use crate::http::{store, webhooks, Config, JobStore, Metrics, PlanFn, Pool, ServeError};

/// Triggers and observes a graceful shutdown.
#[derive(Clone)]
pub struct ShutdownHandle {
    tx: Arc<watch::Sender<bool>>,
}

impl Default for ShutdownHandle {
    fn default() -> Self {
        Self {
            tx: Arc::new(watch::channel(false).0),
        }
    }
}

impl ShutdownHandle {
    /// Begin the graceful shutdown (idempotent).
    pub fn trigger(&self) {
        self.tx.send_replace(true);
    }
    /// Whether [`ShutdownHandle::trigger`] was called.
    pub fn is_triggered(&self) -> bool {
        *self.tx.borrow()
    }
    /// Resolves once [`ShutdownHandle::trigger`] was called.
    pub async fn triggered(&self) {
        let mut rx = self.tx.subscribe();
        let _ = rx.wait_for(|v| *v).await;
    }
}

/// Shared state of the handlers.
#[derive(Clone)]
pub struct AppState {
    /// The validated settings of the service.
    pub config: Arc<Config>,
    /// The worker pool that runs the jobs.
    pub pool: Pool,
    /// Where the jobs live: in memory (default) or shared on Redis.
    pub store: Arc<dyn JobStore>,
    /// The counters, gauges and histograms served at `/metrics`.
    pub metrics: Arc<Metrics>,
    /// The handle that triggers and observes the graceful shutdown.
    pub shutdown: ShutdownHandle,
    /// The completion-webhook deliveries.
    pub webhooks: Arc<webhooks::Webhooks>,
    /// The permits of the requests in flight (`--max-in-flight`), shared by the limited routes.
    pub in_flight: Arc<tokio::sync::Semaphore>,
    /// The slots of CPU-heavy request work off the runtime ([`crate::http::workers::blocking`]).
    pub cpu_work: Arc<tokio::sync::Semaphore>,
    /// Each API key's share of the jobs (`--key-queue-share`); `None` without keys.
    pub key_share: Option<Arc<crate::http::workers::quota::KeyShare>>,
}

impl AppState {
    /// Start the worker pool with this planner, on the embedded store.
    pub fn new(config: Config, planner: PlanFn) -> Self {
        let (pool, index, metrics) = Self::pool(&config, planner);
        let webhooks = webhooks::Webhooks::new(config.webhooks.clone(), false, metrics.clone());
        let store = Arc::new(store::MemoryStore::new(
            pool.clone(),
            index,
            webhooks.clone(),
        ));
        Self::with_store(config, pool, store, metrics, webhooks)
    }

    /// Start the worker pool with this planner, on the store `config.store` names.
    pub async fn connect(config: Config, planner: PlanFn) -> Result<Self, ServeError> {
        let Some(url) = config.redis_url.clone() else {
            return Ok(Self::new(config, planner));
        };
        let (pool, index, metrics) = Self::pool(&config, planner);
        let settings = redis_settings(&config, url, metrics.clone());
        let webhooks = webhooks::Webhooks::new(config.webhooks.clone(), true, metrics.clone());
        let store =
            store::redis::RedisStore::start(settings, pool.clone(), index, webhooks.clone())
                .await
                .map_err(|e| ServeError::Store(e.to_string()))?;
        Ok(Self::with_store(config, pool, store, metrics, webhooks))
    }

    fn pool(config: &Config, planner: PlanFn) -> (Pool, Arc<store::JobIndex>, Arc<Metrics>) {
        let index = Arc::new(store::JobIndex::new(store::StoreLimits {
            keep_jobs: config.keep_jobs,
            keep_for: config.keep_for,
            keep_bytes: config.keep_bytes,
        }));
        let metrics = Arc::new(Metrics::default());
        let pool = Pool::start(
            config.workers,
            config.queue,
            config.worker_spin,
            planner,
            index.clone(),
            metrics.clone(),
        );
        (pool, index, metrics)
    }

    fn with_store(
        config: Config,
        pool: Pool,
        store: Arc<dyn JobStore>,
        metrics: Arc<Metrics>,
        webhooks: Arc<webhooks::Webhooks>,
    ) -> Self {
        let key_share = (!config.api_keys.is_empty()).then(|| {
            let capacity = config.workers + config.queue;
            Arc::new(crate::http::workers::quota::KeyShare::new(
                config.key_queue_share,
                capacity,
            ))
        });
        Self {
            key_share,
            in_flight: Arc::new(tokio::sync::Semaphore::new(config.max_in_flight)),
            cpu_work: crate::http::workers::blocking::slots(),
            config: Arc::new(config),
            pool,
            store,
            metrics,
            shutdown: ShutdownHandle::default(),
            webhooks,
        }
    }
}

/// The Redis store's settings that `config` gives, for the store at `url`.
fn redis_settings(config: &Config, url: String, metrics: Arc<Metrics>) -> RedisSettings {
    RedisSettings {
        url,
        replica: format!(
            "{}-{}",
            std::process::id(),
            &uuid::Uuid::new_v4().simple().to_string()[..8]
        ),
        lease: config.lease_timeout,
        max_attempts: config.max_attempts,
        capacity: (config.workers, config.queue),
        submit_window: store::redis::submit_window(config.request_timeout),
        keep_for: config.keep_for,
        keep_jobs: config.keep_jobs,
        metrics,
        wait_replicas: config.redis_wait_replicas,
        ca_file: config.redis_ca_file.clone(),
    }
}
