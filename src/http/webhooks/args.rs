//! The validated webhook settings (from the flags, `crate::http::config::WebhookArgs`) and
//! the request field's name.
use std::time::Duration;

use super::allow::Allowed;
use super::sign::SigningKey;

/// The name of the request field (and of the 422s' `field`).
pub const FIELD: &str = "callback_url";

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
