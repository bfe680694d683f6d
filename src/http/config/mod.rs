//! Settings of `uavplan serve`: command-line flags, their environment variables, documented
//! defaults, and validation.
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

mod error;
pub mod keys;
mod webhooks;

pub use crate::http::trace::subscriber::LogFormat;
pub use crate::http::workers::sched::HttpSched;
pub use error::{ConfigError, ServeError};
pub use webhooks::WebhookArgs;

/// A switch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum OnOff {
    /// Enabled (default).
    #[default]
    On,
    /// Disabled.
    Off,
}

/// `uavplan serve`: the HTTP planning service. Every flag has an environment variable.
#[derive(Clone, Debug, clap::Args)]
pub struct ServeArgs {
    /// Address to listen on.
    #[arg(long, env = "UAVPLAN_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// A second address serving only `/healthz`, `/readyz` and `/metrics` (for probes and
    /// scraping), with its own connection cap, so they stay reachable while `--addr` is at
    /// `--max-connections`. Default: none (they are served on `--addr` only).
    #[arg(long, env = "UAVPLAN_ADMIN_ADDR")]
    pub admin_addr: Option<SocketAddr>,
    /// Solver threads (one solve per thread at a time). Default: available cores.
    #[arg(long, env = "UAVPLAN_WORKERS")]
    pub workers: Option<usize>,
    /// Jobs waiting for a worker beyond those running; more get 429.
    #[arg(long, env = "UAVPLAN_QUEUE", default_value_t = 64)]
    pub queue: usize,
    /// Default per-job time limit, seconds (a request may ask for up to --max-job-timeout).
    /// Default: 60, or --max-job-timeout if smaller.
    #[arg(long, env = "UAVPLAN_JOB_TIMEOUT")]
    pub job_timeout: Option<f64>,
    /// Largest per-job time limit a request may ask for (`solver.time_limit_s`), seconds.
    #[arg(long, env = "UAVPLAN_MAX_JOB_TIMEOUT", default_value_t = 600.0)]
    pub max_job_timeout: f64,
    /// Largest time limit of a synchronous `POST /v1/solve`, seconds.
    #[arg(long, env = "UAVPLAN_SOLVE_TIMEOUT", default_value_t = 60.0)]
    pub solve_timeout: f64,
    /// Largest request body, bytes.
    #[arg(long, env = "UAVPLAN_BODY_LIMIT", default_value_t = 1 << 20)]
    pub body_limit: usize,
    /// Finished jobs kept in memory (oldest evicted first).
    #[arg(long, env = "UAVPLAN_KEEP_JOBS", default_value_t = 1000)]
    pub keep_jobs: usize,
    /// Bytes of event history kept over all finished jobs (oldest finished evicted first).
    #[arg(long, env = "UAVPLAN_KEEP_BYTES", default_value_t = 256 << 20)]
    pub keep_bytes: usize,
    /// How long a finished job is kept, seconds.
    #[arg(long, env = "UAVPLAN_KEEP_SECS", default_value_t = 3600.0)]
    pub keep_secs: f64,
    /// On SIGTERM / Ctrl-C: how long running jobs may go on before they are cancelled, seconds.
    #[arg(long, env = "UAVPLAN_SHUTDOWN_GRACE", default_value_t = 10.0)]
    pub shutdown_grace: f64,
    /// Time limit of a non-streaming request (everything but SSE and /v1/solve), seconds.
    #[arg(long, env = "UAVPLAN_REQUEST_TIMEOUT", default_value_t = 30.0)]
    pub request_timeout: f64,
    /// Seconds a client has to send a complete request head (HTTP/1.1); a slower header, or
    /// no request within idle + this long on an open connection, closes it. Valid 0.01–3600.
    #[arg(long, env = "UAVPLAN_HEADER_READ_TIMEOUT", default_value_t = 10.0)]
    pub header_read_timeout: f64,
    /// Seconds a client has to send a whole request body (`POST /v1/plans`, `/v1/solve`);
    /// else 408. Valid 0.01–3600.
    #[arg(long, env = "UAVPLAN_BODY_READ_TIMEOUT", default_value_t = 15.0)]
    pub body_read_timeout: f64,
    /// Seconds a keep-alive connection may stay open with no request in flight and no byte
    /// either way (HTTP/1.1 and HTTP/2); then it is closed (HTTP/2: GOAWAY and a PING), and
    /// dropped 1 s later if it has not closed by itself. HTTP/2, a request in flight or not:
    /// nothing from the client for idle + header timeout brings a PING, unanswered for this
    /// long it closes the connection. Valid 0.01–3600.
    #[arg(long, env = "UAVPLAN_IDLE_TIMEOUT", default_value_t = 5.0)]
    pub idle_timeout: f64,
    /// Most open client connections; beyond it a new one gets a 503 and is closed. Keep it
    /// below the descriptor limit (`ulimit -n`) minus the job's own needs (and 64 refused
    /// connections lingering, 32 of `--admin-addr`). Valid 1–1000000.
    #[arg(long, env = "UAVPLAN_MAX_CONNECTIONS", default_value_t = 512)]
    pub max_connections: usize,
    /// Seconds a connection may make no progress writing to a client that does not read
    /// (a stalled SSE subscriber, a slow download); then it is dropped. Valid 0.01–3600.
    #[arg(long, env = "UAVPLAN_WRITE_TIMEOUT", default_value_t = 20.0)]
    pub write_timeout: f64,
    /// Most requests of the `/v1` routes handled at once, event streams excepted; beyond it a
    /// request gets 503 `overloaded` at once. Valid 1–1000000.
    #[arg(long, env = "UAVPLAN_MAX_IN_FLIGHT", default_value_t = 1024)]
    pub max_in_flight: usize,
    /// Most open event streams of one job; more get 429. Valid 1–100000.
    #[arg(long, env = "UAVPLAN_SSE_MAX_PER_JOB", default_value_t = 16)]
    pub sse_max_per_job: usize,
    /// Most open event streams in all; more get 503. Valid 1–1000000.
    #[arg(long, env = "UAVPLAN_SSE_MAX_STREAMS", default_value_t = 256)]
    pub sse_max_streams: usize,
    /// File of API keys, one `NAME TOKEN` per line (`#` comments); clients send
    /// `Authorization: Bearer TOKEN`. Without it, protected mode applies.
    #[arg(long, env = "UAVPLAN_API_KEYS_FILE")]
    pub api_keys_file: Option<PathBuf>,
    /// With API keys: the fraction of this replica's jobs (workers + --queue) one key may hold
    /// queued or running at once (plans and /v1/solve together), at least one job; more get
    /// 429 `key_queue_full`. 1 lets one key fill the queue. Valid (0, 1].
    #[arg(long, env = "UAVPLAN_KEY_QUEUE_SHARE", default_value_t = 0.5)]
    pub key_queue_share: f64,
    /// Protected mode (`on`, `off`): with no API keys configured, only loopback clients are
    /// served (others get 403). Turn it off only on a trusted network.
    #[arg(long, env = "UAVPLAN_PROTECTED_MODE", value_enum, default_value_t = OnOff::On)]
    pub protected_mode: OnOff,
    /// Origins allowed to call the API from a browser (CORS), comma-separated, e.g.
    /// `https://ops.example.com`; default none: CORS off (the viewer is same-origin).
    #[arg(long, env = "UAVPLAN_CORS_ALLOW_ORIGINS", value_delimiter = ',')]
    pub cors_allow_origins: Vec<String>,
    /// Seconds between SSE keep-alive comments.
    #[arg(long, env = "UAVPLAN_SSE_KEEPALIVE", default_value_t = 15.0)]
    pub sse_keepalive: f64,
    /// Folder of static files served at `/` (the web UI), if it exists.
    #[arg(long, env = "UAVPLAN_WEB_DIR", default_value = "web")]
    pub web_dir: PathBuf,
    /// Log format; filter with RUST_LOG (default `info`).
    #[arg(long, env = "UAVPLAN_LOG_FORMAT", value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
    /// Export the spans as OTLP/HTTP JSON to `URL/v1/traces` (an OpenTelemetry collector's
    /// base URL, e.g. `http://127.0.0.1:4318`). Needs a build with the cargo feature `otlp`.
    #[arg(long, env = "UAVPLAN_OTLP_ENDPOINT")]
    pub otlp_endpoint: Option<String>,
    /// Threads of the async (HTTP) runtime. Default 1: the HTTP work is ~0.1 ms per solve, and
    /// on a small machine a second async thread only preempts the solver threads (measured on
    /// 2 cores: +6 % solves/s with 1). Valid 1–256.
    #[arg(long, env = "UAVPLAN_HTTP_THREADS", default_value_t = 1)]
    pub http_threads: usize,
    /// Scheduling class of the async threads (Linux): `adaptive` (default) is SCHED_BATCH
    /// while jobs wait in the queue (their wake-ups then wait for a solver to block or for the
    /// scheduler tick instead of preempting it) and normal otherwise; `batch`; `normal`.
    #[arg(long, env = "UAVPLAN_HTTP_SCHED", value_enum, default_value_t = HttpSched::Adaptive)]
    pub http_sched: HttpSched,
    /// Microseconds a solver thread that finds the queue empty after a job keeps polling
    /// (yielding the core) before it sleeps: when the next job follows closely it saves a
    /// thread wake-up (in a VM, a halted vCPU's). Measured on 2 cores, closed loop at
    /// concurrency 2: +8–13 % solves/s with 300. 0 sleeps at once. Valid 0–100000.
    #[arg(long, env = "UAVPLAN_WORKER_SPIN_US", default_value_t = 300)]
    pub worker_spin_us: u64,
    /// Completion webhooks (`--webhook-*`).
    #[command(flatten)]
    pub webhooks: WebhookArgs,
    /// Where jobs live: `memory` (this process only) or a Redis (a queue, jobs and events
    /// shared by every replica pointed at it): `redis://[USER:PASSWORD@]HOST[:PORT][/DB]`,
    /// `rediss://…` (TLS), `redis+cluster://HOST:PORT[,HOST:PORT…]` (a Cluster's seed
    /// nodes; `rediss+cluster://` over TLS) or
    /// `redis+sentinel://[USER:PASSWORD@]HOST[:PORT][,…]/MASTER[/DB]` (the Sentinels, port
    /// 26379 by default; the credentials are the master's).
    #[arg(long, env = "UAVPLAN_STORE", default_value = "memory")]
    pub store: String,
    /// Redis store: seconds a replica's lease on a running job lasts unless renewed (every
    /// third of it); a job whose lease lapses goes back to the queue. Valid 1–3600.
    #[arg(long, env = "UAVPLAN_LEASE_TIMEOUT", default_value_t = 30.0)]
    pub lease_timeout: f64,
    /// Redis store: runs of a job (its first and those after lost replicas) before it fails
    /// with code `worker_lost`. Valid 1–100.
    #[arg(long, env = "UAVPLAN_MAX_ATTEMPTS", default_value_t = 3)]
    pub max_attempts: u32,
    /// Redis store: replicas of the Redis master that must hold a submission before it is
    /// answered 202 (`WAIT`, up to 2 s; short of them: 503, the job may still run). With 1 or
    /// more a failover loses no accepted job. 0 (default): no wait. Valid 0–16.
    #[arg(long, env = "UAVPLAN_REDIS_WAIT_REPLICAS", default_value_t = 0)]
    pub redis_wait_replicas: u32,
    /// Redis store: a PEM file of the certificate authority that `rediss://` connections
    /// trust (default: the system's roots).
    #[arg(long, env = "UAVPLAN_REDIS_CA_FILE")]
    pub redis_ca_file: Option<PathBuf>,
}

impl Default for ServeArgs {
    fn default() -> Self {
        Self {
            addr: SocketAddr::from(([127, 0, 0, 1], 8080)),
            admin_addr: None,
            workers: None,
            queue: 64,
            job_timeout: None,
            max_job_timeout: 600.0,
            solve_timeout: 60.0,
            body_limit: 1 << 20,
            keep_jobs: 1000,
            keep_bytes: 256 << 20,
            keep_secs: 3600.0,
            shutdown_grace: 10.0,
            request_timeout: 30.0,
            header_read_timeout: 10.0,
            body_read_timeout: 15.0,
            idle_timeout: 5.0,
            max_connections: 512,
            write_timeout: 20.0,
            max_in_flight: 1024,
            sse_max_per_job: 16,
            sse_max_streams: 256,
            api_keys_file: None,
            key_queue_share: 0.5,
            protected_mode: OnOff::On,
            cors_allow_origins: vec![],
            sse_keepalive: 15.0,
            web_dir: PathBuf::from("web"),
            log_format: LogFormat::Text,
            otlp_endpoint: None,
            http_threads: 1,
            http_sched: HttpSched::Adaptive,
            worker_spin_us: 300,
            webhooks: Default::default(),
            store: "memory".into(),
            lease_timeout: 30.0,
            max_attempts: 3,
            redis_wait_replicas: 0,
            redis_ca_file: None,
        }
    }
}

/// Validated settings.
#[derive(Clone, Debug)]
pub struct Config {
    /// Address the server listens on (`--addr`, default `127.0.0.1:8080`).
    pub addr: SocketAddr,
    /// Address of the listener of the probes and `/metrics` alone (`--admin-addr`, default
    /// none), capped at [`ADMIN_MAX_CONNECTIONS`] connections.
    pub admin_addr: Option<SocketAddr>,
    /// Solver threads, one solve each at a time (`--workers`, default: available cores).
    pub workers: usize,
    /// Jobs that may wait for a worker beyond those running; more get 429 (`--queue`, default 64).
    pub queue: usize,
    /// Time limit of a job whose request sets none (`--job-timeout`, default 60 s or
    /// `max_job_timeout` if smaller).
    pub job_timeout: Duration,
    /// Largest time limit a request may ask for (`--max-job-timeout`, default 600 s).
    pub max_job_timeout: Duration,
    /// Largest time limit of a synchronous `POST /v1/solve` (`--solve-timeout`, default 60 s).
    pub solve_timeout: Duration,
    /// Largest request body, in bytes (`--body-limit`, default 1 MiB).
    pub body_limit: usize,
    /// Finished jobs kept in memory, oldest evicted first (`--keep-jobs`, default 1000).
    pub keep_jobs: usize,
    /// How long a finished job is kept (`--keep-secs`, default 3600 s).
    pub keep_for: Duration,
    /// Bytes of event history kept over all finished jobs (`--keep-bytes`, default 256 MiB).
    pub keep_bytes: usize,
    /// How long running jobs may go on after SIGTERM / Ctrl-C before they are cancelled
    /// (`--shutdown-grace`, default 10 s).
    pub shutdown_grace: Duration,
    /// Time limit of a non-streaming request, all but SSE and `/v1/solve`
    /// (`--request-timeout`, default 30 s).
    pub request_timeout: Duration,
    /// Time a client has to send a complete request head (`--header-read-timeout`, default
    /// 10 s).
    pub header_read_timeout: Duration,
    /// Time a client has to send a whole request body, else 408 (`--body-read-timeout`,
    /// default 15 s).
    pub body_read_timeout: Duration,
    /// Time a keep-alive connection may stay open with no request in flight and no traffic
    /// (`--idle-timeout`, default 5 s).
    pub idle_timeout: Duration,
    /// Most open client connections; beyond it a new one gets 503 (`--max-connections`,
    /// default 512).
    pub max_connections: usize,
    /// Time a connection may make no progress writing to a client before it is dropped
    /// (`--write-timeout`, default 20 s).
    pub write_timeout: Duration,
    /// Most requests of the `/v1` routes, event streams excepted, handled at once; beyond it
    /// 503 (`--max-in-flight`, default 1024).
    pub max_in_flight: usize,
    /// Most open event streams of one job; more get 429 (`--sse-max-per-job`, default 16).
    pub sse_max_per_job: usize,
    /// Most open event streams in all; more get 503 (`--sse-max-streams`, default 256).
    pub sse_max_streams: usize,
    /// Empty: no keys (protected mode decides).
    pub api_keys: Vec<crate::http::config::keys::ApiKey>,
    /// With API keys, the fraction of workers + queue one key may hold (`--key-queue-share`,
    /// default 0.5, in (0, 1]).
    pub key_queue_share: f64,
    /// Whether, with no API keys, only loopback clients are served (`--protected-mode`,
    /// default on).
    pub protected_mode: bool,
    /// Origins allowed to call the API from a browser (`--cors-allow-origins`; empty, the
    /// default, turns CORS off).
    pub cors_allow_origins: Vec<axum::http::HeaderValue>,
    /// Interval between SSE keep-alive comments (`--sse-keepalive`, default 15 s).
    pub sse_keepalive: Duration,
    /// Folder of static files served at `/` (`--web-dir`, default `web`); `None` when it is
    /// not a directory.
    pub web_dir: Option<PathBuf>,
    /// Format of the logs (`--log-format`, default text).
    pub log_format: LogFormat,
    /// Where the spans are exported (`--otlp-endpoint`, the base URL), if anywhere.
    pub otlp_endpoint: Option<String>,
    /// Threads of the async (HTTP) runtime (`--http-threads`, default 1).
    pub http_threads: usize,
    /// Scheduling class of the async threads (`--http-sched`, default adaptive).
    pub http_sched: HttpSched,
    /// How long a solver thread that finds the queue empty polls before it sleeps
    /// (`--worker-spin-us`, default 300 µs).
    pub worker_spin: Duration,
    /// Completion webhooks (`--webhook-*`; off until a secret and allowed hosts are set).
    pub webhooks: crate::http::webhooks::WebhookConfig,
    /// The Redis store's URL (`--store redis://…`); `None`: the memory store.
    pub redis_url: Option<String>,
    /// Redis store: a lease's length (`--lease-timeout`, default 30 s).
    pub lease_timeout: Duration,
    /// Redis store: runs of a job before it fails `worker_lost` (`--max-attempts`, default 3).
    pub max_attempts: u32,
    /// Redis store: replicas that must hold a submission before its 202
    /// (`--redis-wait-replicas`, default 0).
    pub redis_wait_replicas: u32,
    /// Redis store: the certificate authority trusted over TLS (`--redis-ca-file`).
    pub redis_ca_file: Option<PathBuf>,
}

/// Most open connections of the `--admin-addr` listener (beyond it: the canned 503).
pub const ADMIN_MAX_CONNECTIONS: usize = 32;

impl Config {
    /// The job store for the logs: `memory`, or the Redis URL without its user and password.
    pub fn store_label(&self) -> String {
        match &self.redis_url {
            None => "memory".into(),
            Some(url) => redact_userinfo(url),
        }
    }
}

/// `scheme://user:password@host…` without `user:password@`.
fn redact_userinfo(url: &str) -> String {
    let (scheme, rest) = url.split_once("://").unwrap_or(("", url));
    let authority_end = rest.find('/').unwrap_or(rest.len());
    let host = match rest[..authority_end].rfind('@') {
        Some(at) => &rest[at + 1..],
        None => rest,
    };
    format!("{scheme}://{host}")
}

fn secs(flag: &'static str, v: f64, lo: f64, hi: f64) -> Result<Duration, ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(Duration::from_secs_f64(v))
    } else {
        Err(ConfigError {
            flag,
            message: format!("must be a number of seconds in [{lo}, {hi}], got {v}"),
        })
    }
}

fn count(flag: &'static str, v: usize, lo: usize, hi: usize) -> Result<usize, ConfigError> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(ConfigError {
            flag,
            message: format!("must be an integer in [{lo}, {hi}], got {v}"),
        })
    }
}

fn fraction(flag: &'static str, v: f64) -> Result<f64, ConfigError> {
    if v.is_finite() && v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err(ConfigError {
            flag,
            message: format!("must be a fraction in (0, 1], got {v}"),
        })
    }
}

/// `--otlp-endpoint`: an `http://` or `https://` URL, in a build with the `otlp` feature.
fn otlp_endpoint(v: &Option<String>) -> Result<Option<String>, ConfigError> {
    let Some(url) = v.as_deref().map(str::trim).filter(|u| !u.is_empty()) else {
        return Ok(None);
    };
    let err = |message: &str| ConfigError {
        flag: "otlp-endpoint",
        message: message.to_string(),
    };
    if !cfg!(feature = "otlp") {
        return Err(err("this build has no OTLP export (cargo feature `otlp`)"));
    }
    match reqwest::Url::parse(url) {
        Ok(u) if matches!(u.scheme(), "http" | "https") && u.host().is_some() => {
            Ok(Some(url.to_string()))
        }
        _ => Err(err("must be an http:// or https:// URL")),
    }
}

/// Cores available to this process (at least 1).
pub fn available_cores() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

impl ServeArgs {
    /// Check every setting; the error names the flag.
    pub fn validate(&self) -> Result<Config, ConfigError> {
        let workers = count(
            "workers",
            self.workers.unwrap_or_else(available_cores),
            1,
            1024,
        )?;
        let (max_job_timeout, job_timeout) = self.job_timeouts()?;
        Ok(Config {
            addr: self.addr,
            admin_addr: self.admin_addr,
            workers,
            queue: count("queue", self.queue, 1, 1_000_000)?,
            job_timeout,
            max_job_timeout,
            solve_timeout: secs("solve-timeout", self.solve_timeout, 0.001, 86_400.0)?,
            body_limit: count("body-limit", self.body_limit, 256, 1 << 30)?,
            keep_jobs: count("keep-jobs", self.keep_jobs, 0, 10_000_000)?,
            keep_for: secs("keep-secs", self.keep_secs, 0.0, 30.0 * 86_400.0)?,
            keep_bytes: self.keep_bytes,
            shutdown_grace: secs("shutdown-grace", self.shutdown_grace, 0.0, 3600.0)?,
            request_timeout: secs("request-timeout", self.request_timeout, 0.001, 3600.0)?,
            header_read_timeout: secs(
                "header-read-timeout",
                self.header_read_timeout,
                0.01,
                3600.0,
            )?,
            body_read_timeout: secs("body-read-timeout", self.body_read_timeout, 0.01, 3600.0)?,
            idle_timeout: secs("idle-timeout", self.idle_timeout, 0.01, 3600.0)?,
            max_connections: count("max-connections", self.max_connections, 1, 1_000_000)?,
            write_timeout: secs("write-timeout", self.write_timeout, 0.01, 3600.0)?,
            max_in_flight: count("max-in-flight", self.max_in_flight, 1, 1_000_000)?,
            sse_max_per_job: count("sse-max-per-job", self.sse_max_per_job, 1, 100_000)?,
            sse_max_streams: count("sse-max-streams", self.sse_max_streams, 1, 1_000_000)?,
            api_keys: self.api_keys()?,
            key_queue_share: fraction("key-queue-share", self.key_queue_share)?,
            protected_mode: self.protected_mode == OnOff::On,
            cors_allow_origins: self.cors_origins()?,
            sse_keepalive: secs("sse-keepalive", self.sse_keepalive, 0.01, 3600.0)?,
            web_dir: self.web_dir.is_dir().then(|| self.web_dir.clone()),
            log_format: self.log_format,
            otlp_endpoint: otlp_endpoint(&self.otlp_endpoint)?,
            http_threads: count("http-threads", self.http_threads, 1, 256)?,
            http_sched: self.http_sched,
            worker_spin: Duration::from_micros(count(
                "worker-spin-us",
                self.worker_spin_us as usize,
                0,
                100_000,
            )? as u64),
            webhooks: self.webhooks.validate()?,
            redis_url: self.redis_url()?,
            lease_timeout: secs("lease-timeout", self.lease_timeout, 1.0, 3600.0)?,
            max_attempts: count("max-attempts", self.max_attempts as usize, 1, 100)? as u32,
            redis_wait_replicas: count(
                "redis-wait-replicas",
                self.redis_wait_replicas as usize,
                0,
                16,
            )? as u32,
            redis_ca_file: self.redis_ca_file.clone(),
        })
    }

    /// The largest per-job time limit and the default one (60 s, or the largest if smaller),
    /// which must not exceed it.
    fn job_timeouts(&self) -> Result<(Duration, Duration), ConfigError> {
        let max_job_timeout = secs("max-job-timeout", self.max_job_timeout, 0.001, 86_400.0)?;
        let job_timeout = match self.job_timeout {
            None => Duration::from_secs(60).min(max_job_timeout),
            Some(t) => secs("job-timeout", t, 0.001, 86_400.0)?,
        };
        if job_timeout > max_job_timeout {
            return Err(ConfigError {
                flag: "job-timeout",
                message: format!(
                    "must not exceed --max-job-timeout ({} s), got {} s",
                    self.max_job_timeout,
                    job_timeout.as_secs_f64()
                ),
            });
        }
        Ok((max_job_timeout, job_timeout))
    }

    /// The keys of `--api-keys-file` (none without it).
    fn api_keys(&self) -> Result<Vec<crate::http::config::keys::ApiKey>, ConfigError> {
        match &self.api_keys_file {
            None => Ok(vec![]),
            Some(p) => crate::http::config::keys::load_keys(p).map_err(|e| ConfigError {
                flag: "api-keys-file",
                message: e.to_string(),
            }),
        }
    }

    /// `--cors-allow-origins` as header values; each must be `http(s)://host[:port]`.
    fn cors_origins(&self) -> Result<Vec<axum::http::HeaderValue>, ConfigError> {
        self.cors_allow_origins
            .iter()
            .map(|o| o.trim())
            .filter(|o| !o.is_empty())
            .map(|o| {
                axum::http::HeaderValue::from_str(o)
                    .ok()
                    .filter(|_| o.starts_with("http://") || o.starts_with("https://"))
                    .ok_or_else(|| ConfigError {
                        flag: "cors-allow-origins",
                        message: format!("not an origin (scheme://host[:port]): {o}"),
                    })
            })
            .collect()
    }

    /// `--store`: `None` for memory, else the Redis URL.
    fn redis_url(&self) -> Result<Option<String>, ConfigError> {
        match self.store.trim() {
            "memory" => Ok(None),
            u => match crate::http::store::redis::target::Spec::parse(u) {
                Ok(_) => Ok(Some(u.into())),
                Err(why) => Err(ConfigError {
                    flag: "store",
                    message: format!(
                        "must be {}: {why}",
                        crate::http::store::redis::target::FORMS
                    ),
                }),
            },
        }
    }
}

impl Default for Config {
    fn default() -> Self {
        ServeArgs::default()
            .validate()
            .expect("the defaults are valid")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        serve: ServeArgs,
    }

    #[test]
    fn defaults_are_valid_and_documented() {
        let c = Cli::try_parse_from(["uavplan"])
            .unwrap()
            .serve
            .validate()
            .unwrap();
        assert_eq!(c.addr.to_string(), "127.0.0.1:8080");
        assert_eq!(c.workers, available_cores());
        assert_eq!(c.queue, 64);
        assert_eq!(c.job_timeout, Duration::from_secs(60));
        assert_eq!(c.max_job_timeout, Duration::from_secs(600));
        assert_eq!(c.keep_jobs, 1000);
        assert_eq!(c.keep_for, Duration::from_secs(3600));
        assert_eq!(c.body_limit, 1 << 20);
        assert_eq!(c.header_read_timeout, Duration::from_secs(10));
        assert_eq!(c.body_read_timeout, Duration::from_secs(15));
        assert_eq!(c.idle_timeout, Duration::from_secs(5));
        assert_eq!(c.max_connections, 512);
        assert_eq!(c.write_timeout, Duration::from_secs(20));
        assert_eq!(c.max_in_flight, 1024);
        let e = Cli::try_parse_from(["uavplan", "--max-in-flight", "0"])
            .unwrap()
            .serve
            .validate()
            .unwrap_err();
        assert_eq!(e.flag, "max-in-flight");
        assert_eq!((c.sse_max_per_job, c.sse_max_streams), (16, 256));
        assert_eq!((c.http_threads, c.http_sched), (1, HttpSched::Adaptive));
        let d = Config::default();
        assert_eq!((d.queue, d.keep_jobs), (c.queue, c.keep_jobs));
        assert_eq!(d.http_sched, c.http_sched);
        let n = Cli::try_parse_from(["uavplan", "--http-sched", "normal"]).unwrap();
        assert_eq!(n.serve.http_sched, HttpSched::Normal);
        assert!(Cli::try_parse_from(["uavplan", "--http-sched", "fifo"]).is_err());
        assert_eq!(c.worker_spin, Duration::from_micros(300));
        let e = Cli::try_parse_from(["uavplan", "--worker-spin-us", "200000"])
            .unwrap()
            .serve
            .validate()
            .unwrap_err();
        assert_eq!(e.flag, "worker-spin-us");
    }

    #[test]
    fn flags_parse_and_bad_values_name_the_flag() {
        let c = Cli::try_parse_from([
            "uavplan",
            "--addr",
            "0.0.0.0:9000",
            "--workers",
            "3",
            "--queue",
            "5",
            "--job-timeout",
            "2.5",
            "--log-format",
            "json",
        ])
        .unwrap()
        .serve
        .validate()
        .unwrap();
        assert_eq!(c.addr.port(), 9000);
        assert_eq!((c.workers, c.queue), (3, 5));
        assert_eq!(c.job_timeout, Duration::from_millis(2500));
        assert_eq!(c.log_format, LogFormat::Json);
        let e = Cli::try_parse_from(["uavplan", "--workers", "0"])
            .unwrap()
            .serve
            .validate()
            .unwrap_err();
        assert_eq!(e.flag, "workers");
        let e = Cli::try_parse_from(["uavplan", "--job-timeout", "900"])
            .unwrap()
            .serve
            .validate()
            .unwrap_err();
        assert_eq!(e.flag, "job-timeout");
        // A smaller maximum lowers the default.
        let c = Cli::try_parse_from(["uavplan", "--max-job-timeout", "5"])
            .unwrap()
            .serve
            .validate()
            .unwrap();
        assert_eq!(c.job_timeout, Duration::from_secs(5));
        assert!(Cli::try_parse_from(["uavplan", "--addr", "nope"]).is_err());
    }

    #[test]
    fn the_store_label_has_no_password() {
        let label = |store: &str| {
            ServeArgs {
                store: store.into(),
                ..ServeArgs::default()
            }
            .validate()
            .unwrap()
            .store_label()
        };
        assert_eq!(label("memory"), "memory");
        assert_eq!(label("redis://10.0.0.5:6379/2"), "redis://10.0.0.5:6379/2");
        assert_eq!(
            label("redis://app:s3cr%40t@10.0.0.5:6379/2"),
            "redis://10.0.0.5:6379/2"
        );
        assert_eq!(label("rediss://:hunter2@cache"), "rediss://cache");
        assert!(!label("redis://u:p@a@h/0").contains('p'));
    }
}
