//! Completion webhooks: a job submitted with a `callback_url` is POSTed, once it has ended,
//! to that URL, signed as the Standard Webhooks specification describes.
//!
//! * [`split_callback`] takes `callback_url` out of the request body before the scenario is
//!   parsed (the library knows nothing of webhooks);
//! * [`Webhooks::prepare`] refuses (422) a URL that is not allowed, or any URL when no secret
//!   is configured, and bounds the pending deliveries;
//! * [`deliver`] runs one delivery per job on the async runtime (never on a solver thread):
//!   the body is the job's final event data, retried with backoff, same `webhook-id`;
//! * [`WebhookStatus`] is the delivery's state, shown as the job's `webhook` field;
//! * with a shared store, the replica that ends the job delivers it ([`Webhooks::deliver_held`])
//!   and saves each change of the record in a [`Ledger`] under a lease: should it die, another
//!   replica takes the delivery over where it was, with the same `webhook-id`.
pub mod allow;
pub mod deliver;
pub mod sign;

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use futures_util::future::BoxFuture;
use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;
use serde_json::Value;
use tokio::sync::{watch, Semaphore};

use super::config::ConfigError;
use super::error::ApiError;
use super::jobs::Job;
use super::telemetry::Metrics;
pub use allow::Allowed;
pub use sign::SigningKey;

/// The name of the request field (and of the 422s' `field`).
pub const FIELD: &str = "callback_url";

/// The webhook flags of `uavplan serve` (flattened into [`super::ServeArgs`]).
#[derive(Clone, Debug, clap::Args)]
pub struct WebhookArgs {
    /// File holding the webhook signing secret: `whsec_` then the base64 of 24 to 64 random
    /// bytes. Without it, a `callback_url` is refused (422).
    #[arg(long, env = "UAVPLAN_WEBHOOK_SECRET_FILE")]
    pub webhook_secret_file: Option<PathBuf>,
    /// A host a `callback_url` may point at, `HOST[:PORT]` (no port: any), repeatable; env
    /// comma-separated. Default none: every `callback_url` is refused (422).
    #[arg(long, env = "UAVPLAN_WEBHOOK_ALLOW", value_delimiter = ',')]
    pub webhook_allow: Vec<String>,
    /// Most delivery attempts of one webhook (then it is `failed`). Valid 1–100.
    #[arg(long, env = "UAVPLAN_WEBHOOK_MAX_ATTEMPTS", default_value_t = 8)]
    pub webhook_max_attempts: u32,
    /// Backoff base, seconds: attempt n+1 waits a random time in [0, min(cap, base·2^(n-1))].
    #[arg(long, env = "UAVPLAN_WEBHOOK_BASE_DELAY", default_value_t = 1.0)]
    pub webhook_base_delay: f64,
    /// Backoff cap, seconds.
    #[arg(long, env = "UAVPLAN_WEBHOOK_MAX_DELAY", default_value_t = 60.0)]
    pub webhook_max_delay: f64,
    /// Time limit of one delivery attempt (connect to response head), seconds.
    #[arg(long, env = "UAVPLAN_WEBHOOK_TIMEOUT", default_value_t = 10.0)]
    pub webhook_timeout: f64,
    /// Most delivery attempts in flight at once. Valid 1–10000.
    #[arg(long, env = "UAVPLAN_WEBHOOK_CONCURRENCY", default_value_t = 16)]
    pub webhook_concurrency: usize,
    /// Most webhooks pending (job not ended, or not yet delivered); a job with a
    /// `callback_url` beyond it gets 429. Valid 1–1000000.
    #[arg(long, env = "UAVPLAN_WEBHOOK_MAX_PENDING", default_value_t = 1024)]
    pub webhook_max_pending: usize,
}

impl Default for WebhookArgs {
    fn default() -> Self {
        Self {
            webhook_secret_file: None,
            webhook_allow: vec![],
            webhook_max_attempts: 8,
            webhook_base_delay: 1.0,
            webhook_max_delay: 60.0,
            webhook_timeout: 10.0,
            webhook_concurrency: 16,
            webhook_max_pending: 1024,
        }
    }
}

/// Validated webhook settings.
#[derive(Clone, Debug)]
pub struct WebhookConfig {
    /// The signing key (`--webhook-secret-file`); `None`: webhooks are refused.
    pub key: Option<SigningKey>,
    /// Allowed destinations (`--webhook-allow`); empty: webhooks are refused.
    pub allow: Vec<Allowed>,
    /// Most attempts per webhook (`--webhook-max-attempts`, default 8).
    pub max_attempts: u32,
    /// Backoff base (`--webhook-base-delay`, default 1 s).
    pub base_delay: Duration,
    /// Backoff cap (`--webhook-max-delay`, default 60 s).
    pub max_delay: Duration,
    /// Time limit of one attempt (`--webhook-timeout`, default 10 s).
    pub timeout: Duration,
    /// Attempts in flight at once (`--webhook-concurrency`, default 16).
    pub concurrency: usize,
    /// Pending webhooks at most (`--webhook-max-pending`, default 1024).
    pub max_pending: usize,
}

impl WebhookArgs {
    /// Check the webhook flags; the error names the flag.
    pub fn validate(&self) -> Result<WebhookConfig, ConfigError> {
        let err = |flag, message| ConfigError { flag, message };
        let secs = |flag: &'static str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(Duration::from_secs_f64(v))
            } else {
                Err(err(
                    flag,
                    format!("must be a number of seconds in [{lo}, {hi}], got {v}"),
                ))
            }
        };
        let count = |flag: &'static str, v: usize, hi: usize| {
            if (1..=hi).contains(&v) {
                Ok(v)
            } else {
                Err(err(
                    flag,
                    format!("must be an integer in [1, {hi}], got {v}"),
                ))
            }
        };
        let key = match &self.webhook_secret_file {
            None => None,
            Some(p) => Some(SigningKey::load(p).map_err(|m| err("webhook-secret-file", m))?),
        };
        let allow = self
            .webhook_allow
            .iter()
            .filter(|e| !e.trim().is_empty())
            .map(|e| Allowed::parse(e).map_err(|m| err("webhook-allow", m)))
            .collect::<Result<_, _>>()?;
        let base_delay = secs("webhook-base-delay", self.webhook_base_delay, 0.0, 3600.0)?;
        let max_delay = secs("webhook-max-delay", self.webhook_max_delay, 0.0, 86_400.0)?;
        Ok(WebhookConfig {
            key,
            allow,
            max_attempts: count(
                "webhook-max-attempts",
                self.webhook_max_attempts as usize,
                100,
            )? as u32,
            base_delay,
            max_delay,
            timeout: secs("webhook-timeout", self.webhook_timeout, 0.01, 600.0)?,
            concurrency: count("webhook-concurrency", self.webhook_concurrency, 10_000)?,
            max_pending: count("webhook-max-pending", self.webhook_max_pending, 1_000_000)?,
        })
    }
}

/// Where a delivery is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DeliveryState {
    /// Waiting for the job to end, or for the next attempt.
    Pending,
    /// An attempt is in flight.
    Delivering,
    /// A 2xx answered (ends it).
    Delivered,
    /// Attempts exhausted, or 410 Gone (ends it).
    Failed,
}

/// A delivery's record, the job's `webhook` field: plain data, so that a persistent store
/// can keep it as it is.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DeliveryRecord {
    /// The destination.
    pub url: String,
    /// The `webhook-id` header, the same on every attempt.
    pub webhook_id: String,
    /// Where the delivery is.
    pub state: DeliveryState,
    /// Attempts made so far.
    pub attempts: u32,
    /// HTTP status of the last attempt, if it got one.
    pub last_status: Option<u16>,
    /// Why the last attempt failed, if it did without a status (connect, timeout, …).
    pub last_error: Option<String>,
}

impl DeliveryRecord {
    /// A pending delivery to `url` of the job `job_id` (its `webhook-id` is `msg_{job_id}`).
    pub fn pending(url: String, job_id: &str) -> Self {
        Self {
            url,
            webhook_id: format!("msg_{job_id}"),
            state: DeliveryState::Pending,
            attempts: 0,
            last_status: None,
            last_error: None,
        }
    }
}

/// A job's delivery state behind a lock: the delivery task writes it, the job's view reads it.
#[derive(Debug)]
pub struct WebhookStatus {
    record: Mutex<DeliveryRecord>,
    /// A delivery task of this process writes it (else a shared store's copy refreshes it).
    local: AtomicBool,
}

impl WebhookStatus {
    /// A pending delivery to `url` of the job `job_id`.
    pub fn new(url: String, job_id: &str) -> Self {
        Self::of(DeliveryRecord::pending(url, job_id))
    }
    /// The state `record` says.
    pub fn of(record: DeliveryRecord) -> Self {
        Self {
            record: Mutex::new(record),
            local: AtomicBool::new(false),
        }
    }
    /// Whether a delivery task of this process writes it.
    pub fn is_local(&self) -> bool {
        self.local.load(Ordering::SeqCst)
    }
    /// Take the record as a shared store has it (unless delivered from here).
    pub fn refresh(&self, record: DeliveryRecord) {
        if !self.is_local() {
            self.update(|r| *r = record);
        }
    }
    /// A copy of the record.
    pub fn record(&self) -> DeliveryRecord {
        self.record
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
    /// Change the record.
    pub fn update(&self, f: impl FnOnce(&mut DeliveryRecord)) {
        f(&mut self.record.lock().unwrap_or_else(|e| e.into_inner()));
    }
    /// The JSON of the job's `webhook` field.
    pub fn view(&self) -> Value {
        serde_json::to_value(self.record()).unwrap_or(Value::Null)
    }
    /// Whether the delivery has ended (delivered or failed).
    pub fn is_final(&self) -> bool {
        matches!(
            self.record().state,
            DeliveryState::Delivered | DeliveryState::Failed
        )
    }
}

/// Where a shared store keeps the deliveries' records, each held by one replica at a time.
pub trait Ledger: Send + Sync {
    /// Save `record` if `holder` still holds the delivery. `hold`: how long the holder keeps
    /// it should it fall silent (then another replica may take it over); `None`: it ended.
    /// `false`: another replica holds it now, or the job is gone; stop.
    fn save<'a>(
        &'a self,
        job_id: &'a str,
        holder: &'a str,
        record: &'a DeliveryRecord,
        hold: Option<Duration>,
    ) -> BoxFuture<'a, bool>;
}

/// A delivery held in a [`Ledger`] (shared store).
#[derive(Clone)]
pub struct Held {
    /// The shared store.
    pub ledger: Arc<dyn Ledger>,
    /// This delivery's holder token (as the ledger knows it).
    pub holder: String,
    /// The store's lease: how long past its next step a silent holder keeps the delivery.
    pub lease: Duration,
}

/// The delivery service of one server.
pub struct Webhooks {
    /// The settings.
    pub config: WebhookConfig,
    client: reqwest::Client,
    permits: Arc<Semaphore>,
    pending: Arc<AtomicUsize>,
    abandon: watch::Sender<bool>,
    metrics: Arc<Metrics>,
    /// Jobs live in a shared store (`--store redis://…`): it bounds and delivers the webhooks.
    shared_store: bool,
}

/// A checked URL and (with the memory store) a reserved pending slot; [`Pending::start`]
/// turns it into a delivery.
pub struct Pending {
    url: reqwest::Url,
    slot: Option<Slot>,
}

/// One of the `--webhook-max-pending` slots, given back when dropped.
struct Slot(Arc<AtomicUsize>);

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

impl Webhooks {
    /// The service for these settings; `shared_store`: jobs live in Redis, shared by replicas.
    pub fn new(config: WebhookConfig, shared_store: bool, metrics: Arc<Metrics>) -> Arc<Self> {
        let client = reqwest::Client::builder()
            // No redirects (a 3xx is a failed attempt): a redirect could lead anywhere.
            .redirect(reqwest::redirect::Policy::none())
            // Straight to the allowed host, never through an environment proxy.
            .no_proxy()
            .connect_timeout(config.timeout)
            .user_agent(concat!(
                "uavplan/",
                env!("CARGO_PKG_VERSION"),
                " (webhooks)"
            ))
            .build()
            .expect("the webhook HTTP client builds");
        Arc::new(Self {
            permits: Arc::new(Semaphore::new(config.concurrency)),
            config,
            client,
            pending: Arc::new(AtomicUsize::new(0)),
            abandon: watch::channel(false).0,
            metrics,
            shared_store,
        })
    }

    /// Webhooks pending in this process (memory store: job not ended, or not yet delivered or
    /// failed; shared store: deliveries in progress here).
    pub fn pending(&self) -> usize {
        self.pending.load(Ordering::SeqCst)
    }

    /// Check a request's `callback_url` (422 naming it) and reserve a pending slot (429 when
    /// `--webhook-max-pending` are pending). `None` without a `callback_url`.
    pub fn prepare(&self, raw: Option<Box<RawValue>>) -> Result<Option<Pending>, ApiError> {
        let Some(raw) = raw else { return Ok(None) };
        let invalid = |message: String| ApiError::InvalidParameter {
            field: FIELD.into(),
            message,
        };
        let url: Option<String> = serde_json::from_str(raw.get())
            .map_err(|_| invalid("must be a string (an http URL) or null".into()))?;
        let Some(url) = url else { return Ok(None) };
        if self.config.key.is_none() {
            return Err(invalid(
                "webhooks are off on this server: it has no signing secret (--webhook-secret-file)"
                    .into(),
            ));
        }
        let url = allow::check(&url, &self.config.allow).map_err(invalid)?;
        if self.shared_store {
            // The shared store bounds the pending webhooks of all replicas at submission.
            return Ok(Some(Pending { url, slot: None }));
        }
        let slot = self.slot();
        if self.pending() > self.config.max_pending {
            return Err(self.busy());
        }
        Ok(Some(Pending {
            url,
            slot: Some(slot),
        }))
    }

    /// The 429 when `--webhook-max-pending` webhooks are pending (counted as refused).
    pub fn busy(&self) -> ApiError {
        self.metrics.webhook_delivery("refused");
        ApiError::Other {
            status: axum::http::StatusCode::TOO_MANY_REQUESTS,
            code: "webhooks_busy",
            message: format!(
                "{} webhooks are pending (--webhook-max-pending); retry later",
                self.config.max_pending
            ),
        }
    }

    fn slot(&self) -> Slot {
        self.pending.fetch_add(1, Ordering::SeqCst);
        Slot(self.pending.clone())
    }

    /// Deliver the webhook of `job` (ended) held in a shared store, continuing from its
    /// record (`None`: no attempt yet). Ignored without a signing secret or a webhook.
    pub fn deliver_held(
        self: &Arc<Self>,
        job: Arc<Job>,
        held: Held,
        record: Option<DeliveryRecord>,
    ) {
        let Some(status) = job.webhook.get().cloned() else {
            return;
        };
        if self.config.key.is_none() || status.local.swap(true, Ordering::SeqCst) {
            return; // cannot sign here, or already delivering here
        }
        if let Some(r) = record {
            status.update(|s| *s = r);
        }
        let Ok(url) = reqwest::Url::parse(&status.record().url) else {
            return;
        };
        tokio::spawn(deliver::run(deliver::Task {
            hooks: self.clone(),
            job,
            status,
            url,
            _slot: self.slot(),
            held: Some(held),
        }));
    }

    /// Graceful shutdown: wait for pending deliveries until `deadline`, then abandon the rest
    /// (logged). The in-memory store loses them; a shared store's are taken over by another
    /// replica.
    pub async fn drain(&self, deadline: tokio::time::Instant) {
        while self.pending() > 0 && tokio::time::Instant::now() < deadline {
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        let left = self.pending();
        self.abandon.send_replace(true);
        if left > 0 {
            tracing::warn!(
                webhooks = left,
                "shutdown: abandoning webhook deliveries still pending"
            );
        }
    }
}

impl Pending {
    /// Attach the delivery to the job (its `webhook` field) and spawn the delivery task.
    /// With a shared store the job carries its webhook already and the store delivers it.
    pub fn start(self, hooks: &Arc<Webhooks>, job: &Arc<Job>) {
        let Some(slot) = self.slot else { return };
        let status = Arc::new(WebhookStatus::new(self.url.to_string(), &job.id));
        status.local.store(true, Ordering::SeqCst);
        if job.webhook.set(status.clone()).is_err() {
            return; // the job has a delivery already
        }
        tokio::spawn(deliver::run(deliver::Task {
            hooks: hooks.clone(),
            job: job.clone(),
            status,
            url: self.url,
            _slot: slot,
            held: None,
        }));
    }

    /// The checked URL.
    pub fn url(&self) -> &str {
        self.url.as_str()
    }
}

/// Mix the callback URL into a scenario's idempotency fingerprint (the same key with another
/// URL is another request).
pub fn fingerprint(scenario_fp: u64, pending: Option<&Pending>) -> u64 {
    use std::hash::{Hash, Hasher};
    let Some(p) = pending else {
        return scenario_fp;
    };
    let mut h = std::hash::DefaultHasher::new();
    (scenario_fp, p.url.as_str()).hash(&mut h);
    h.finish()
}

/// Take a top-level `callback_url` out of a JSON object body: the body without it (member
/// order and every other byte as sent) and its raw value. A body without the text
/// `"callback_url"`, or that is not a JSON object, is passed through untouched (the scenario
/// parser then reports what is wrong with it).
pub fn split_callback(
    body: Result<Bytes, BytesRejection>,
) -> (Result<Bytes, BytesRejection>, Option<Box<RawValue>>) {
    let Ok(bytes) = &body else {
        return (body, None);
    };
    if !bytes.windows(FIELD.len()).any(|w| w == FIELD.as_bytes()) {
        return (body, None);
    }
    let Ok(text) = std::str::from_utf8(bytes) else {
        return (body, None);
    };
    let Ok(Members(members)) = serde_json::from_str::<Members>(text) else {
        return (body, None);
    };
    let mut callback = None;
    let mut out = String::with_capacity(text.len());
    out.push('{');
    for (k, v) in members {
        if k == FIELD {
            callback = Some(v.to_owned());
            continue;
        }
        if out.len() > 1 {
            out.push(',');
        }
        out.push_str(&serde_json::to_string(&k).unwrap_or_default());
        out.push(':');
        out.push_str(v.get());
    }
    out.push('}');
    match callback {
        Some(c) => (Ok(Bytes::from(out)), Some(c)),
        None => (body, None),
    }
}

/// A JSON object's members in order, values unparsed.
struct Members<'a>(Vec<(String, &'a RawValue)>);

impl<'de> Deserialize<'de> for Members<'de> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Members<'de>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut m: A,
            ) -> Result<Self::Value, A::Error> {
                let mut v = Vec::new();
                while let Some(e) = m.next_entry::<String, &'de RawValue>()? {
                    v.push(e);
                }
                Ok(Members(v))
            }
        }
        d.deserialize_map(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        hooks: WebhookArgs,
    }

    #[test]
    fn only_a_memory_store_counts_pending_callbacks_here() {
        let mut c = WebhookArgs::default().validate().unwrap();
        c.key = Some(SigningKey::parse("whsec_MfKQ9r8GKYqrTwjUPD8ILPZIo2LaLaSw").unwrap());
        c.allow = vec![Allowed::parse("127.0.0.1").unwrap()];
        let url = || Some(RawValue::from_string(r#""http://127.0.0.1:9/h""#.into()).unwrap());
        let m = Arc::new(Metrics::default());
        let shared = Webhooks::new(c.clone(), true, m.clone());
        let p = shared.prepare(url()).unwrap().unwrap();
        assert_eq!((p.url(), shared.pending()), ("http://127.0.0.1:9/h", 0));
        let memory = Webhooks::new(c, false, m);
        let p = memory.prepare(url()).unwrap().unwrap();
        assert_eq!(memory.pending(), 1);
        drop(p);
        assert_eq!(memory.pending(), 0);
    }

    #[test]
    fn flag_defaults_are_the_documented_ones() {
        let c = Cli::try_parse_from(["uavplan"]).unwrap().hooks;
        let d = WebhookArgs::default();
        assert_eq!(format!("{c:?}"), format!("{d:?}"));
        let v = d.validate().unwrap();
        assert!(v.key.is_none() && v.allow.is_empty());
        assert_eq!(
            (v.max_attempts, v.concurrency, v.max_pending),
            (8, 16, 1024)
        );
        assert_eq!(
            (v.base_delay, v.max_delay, v.timeout),
            (
                Duration::from_secs(1),
                Duration::from_secs(60),
                Duration::from_secs(10)
            )
        );
        let c = Cli::try_parse_from(["uavplan", "--webhook-allow", "a.example,b.example:8080"])
            .unwrap()
            .hooks
            .validate()
            .unwrap();
        assert_eq!(c.allow.len(), 2);
        assert_eq!(c.allow[1].port, Some(8080));
        let e = Cli::try_parse_from(["uavplan", "--webhook-max-attempts", "0"])
            .unwrap()
            .hooks
            .validate()
            .unwrap_err();
        assert_eq!(e.flag, "webhook-max-attempts");
    }

    fn split(s: &str) -> (String, Option<String>) {
        let (b, c) = split_callback(Ok(Bytes::from(s.to_string())));
        (
            String::from_utf8(b.ok().unwrap().to_vec()).unwrap(),
            c.map(|c| c.get().to_string()),
        )
    }

    #[test]
    fn takes_the_member_out_and_keeps_the_rest_as_sent() {
        let (b, c) = split(r#"{"start":[0, 1e-3],"callback_url":"http://h/x","goal":[1,1]}"#);
        assert_eq!(b, r#"{"start":[0, 1e-3],"goal":[1,1]}"#);
        assert_eq!(c.as_deref(), Some(r#""http://h/x""#));
        // Only at the top level; anything else passes through.
        let nested = r#"{"metadata":{"callback_url":"x"}}"#;
        assert_eq!(split(nested), (nested.to_string(), None));
        assert_eq!(split("[1,2]"), ("[1,2]".to_string(), None));
        assert_eq!(split(r#"{"callback_url":"#).1, None);
        let (b, c) = split(r#"{"callback_url":5}"#);
        assert_eq!((b.as_str(), c.as_deref()), ("{}", Some("5")));
    }
}
