//! The webhook flags of `uavplan serve` and their check.
use std::path::PathBuf;
use std::time::Duration;

use super::ConfigError;
use crate::http::webhooks::{Allowed, SigningKey, WebhookConfig};

/// The webhook flags of `uavplan serve` (flattened into [`super::ServeArgs`]), validated to
/// a [`WebhookConfig`].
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
