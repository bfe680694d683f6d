//! A job's webhook delivery: its record and state (the job's `webhook` field), and where a
//! shared store keeps it. Plain data; the deliveries themselves are `crate::http::webhooks`.
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use futures_util::future::BoxFuture;
use serde::{Deserialize, Serialize};
use serde_json::Value;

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
    /// The destination, parsed once: from the checked `callback_url`, or from the record a
    /// shared store keeps (a job rebuilt there).
    url: reqwest::Url,
    pub(crate) record: Mutex<DeliveryRecord>,
    /// A delivery task of this process writes it (else a shared store's copy refreshes it).
    pub(crate) local: AtomicBool,
}

impl WebhookStatus {
    /// A pending delivery to the checked `url` of the job `job_id`.
    pub fn new(url: reqwest::Url, job_id: &str) -> Self {
        let record = DeliveryRecord::pending(url.to_string(), job_id);
        Self::with(url, record)
    }
    /// The state a shared store's `record` says; `None` when its URL does not parse (the
    /// store only keeps checked URLs).
    pub fn restore(record: DeliveryRecord) -> Option<Self> {
        let url = reqwest::Url::parse(&record.url).ok()?;
        Some(Self::with(url, record))
    }
    fn with(url: reqwest::Url, record: DeliveryRecord) -> Self {
        Self {
            url,
            record: Mutex::new(record),
            local: AtomicBool::new(false),
        }
    }
    /// The destination.
    pub fn url(&self) -> &reqwest::Url {
        &self.url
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
