//! The delivery service of one server: its client, its bounds (concurrent and pending
//! deliveries), and the check of a request's `callback_url`.
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use serde_json::value::RawValue;
use tokio::sync::{watch, Semaphore};

use super::allow;
use super::args::WebhookConfig;
use crate::http::jobs::webhook::{DeliveryRecord, Held};
use crate::http::telemetry::Metrics;

/// Why a request's `callback_url` is refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CallbackError {
    /// Not a string, not allowed, or webhooks are off here (422 naming
    /// [`FIELD`](super::FIELD)).
    #[error("{0}")]
    Invalid(String),
    /// This many webhooks are pending already (`--webhook-max-pending`; 429).
    #[error("{0} webhooks are pending (--webhook-max-pending); retry later")]
    Busy(usize),
}

/// The delivery service of one server.
pub struct Webhooks {
    /// The settings.
    pub config: WebhookConfig,
    pub(super) client: reqwest::Client,
    pub(super) permits: Arc<Semaphore>,
    pub(super) pending: Arc<AtomicUsize>,
    pub(super) abandon: watch::Sender<bool>,
    pub(super) metrics: Arc<Metrics>,
    /// Jobs live in a shared store (`--store redis://…`): it bounds and delivers the webhooks.
    pub(super) shared_store: bool,
}

/// A checked URL and (with the memory store) a reserved pending slot, handed to the job
/// store with the job (`JobStore::submit`), which starts its delivery.
pub struct Pending {
    pub(super) url: reqwest::Url,
    pub(super) slot: Option<Slot>,
}

/// One of the `--webhook-max-pending` slots, given back when dropped.
pub(super) struct Slot(Arc<AtomicUsize>);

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
    pub fn prepare(&self, raw: Option<Box<RawValue>>) -> Result<Option<Pending>, CallbackError> {
        let Some(raw) = raw else { return Ok(None) };
        let invalid = CallbackError::Invalid;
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
    pub fn busy(&self) -> CallbackError {
        self.metrics.webhook_delivery("refused");
        CallbackError::Busy(self.config.max_pending)
    }

    pub(super) fn slot(&self) -> Slot {
        self.pending.fetch_add(1, Ordering::SeqCst);
        Slot(self.pending.clone())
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
    /// The checked URL.
    pub fn url(&self) -> &reqwest::Url {
        &self.url
    }
}

/// Who holds a delivery ([`Webhooks::deliver`]).
pub enum Hold {
    /// This process alone (the memory store): the checked URL and its pending slot.
    Local(Pending),
    /// This replica, in a shared store's [`Ledger`](crate::http::jobs::webhook::Ledger), from
    /// the record saved so far (`None`: no attempt yet).
    Ledger(Held, Option<DeliveryRecord>),
}
