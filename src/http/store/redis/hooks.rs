//! Webhooks of shared jobs: the replica whose final write wins holds the delivery (the
//! `hooks` zset's score is the end of its lease) and saves each change of its record; a
//! sweeper on every replica takes over a delivery whose holder fell silent.
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use futures_util::future::{BoxFuture, FutureExt};

use super::core::{hooks_key, job_key, now_ms, RedisStore};
use crate::http::jobs::Job;
use crate::http::webhooks::{DeliveryRecord, DeliveryState, Held, Hold, Ledger};

/// How often each replica looks for deliveries to take over.
const SWEEP: Duration = Duration::from_millis(500);

impl RedisStore {
    /// How long a holder keeps a delivery without a word (the store's lease).
    pub(super) fn hook_hold(&self) -> Duration {
        self.settings.lease
    }

    /// Deliver the webhook of `job` (just ended here, or taken over) as `holder`.
    pub(super) fn deliver_webhook(
        &self,
        job: Arc<Job>,
        holder: String,
        record: Option<DeliveryRecord>,
    ) {
        let Some(me) = self.myself() else { return };
        let held = Held {
            ledger: me,
            holder,
            lease: self.hook_hold(),
        };
        self.webhooks.deliver(job, Hold::Ledger(held, record));
    }
}

impl Ledger for RedisStore {
    fn save<'a>(
        &'a self,
        job_id: &'a str,
        holder: &'a str,
        record: &'a DeliveryRecord,
        hold: Option<Duration>,
    ) -> BoxFuture<'a, bool> {
        async move {
            let Ok(mut c) = self.conn() else {
                return true; // Redis away: go on; the record is saved at the next step
            };
            let ended = matches!(
                record.state,
                DeliveryState::Delivered | DeliveryState::Failed
            );
            let until = now_ms() + hold.unwrap_or_default().as_millis() as u64;
            let r: Result<Vec<String>, _> = self
                .scripts
                .hook_save
                .key(hooks_key())
                .key(job_key(job_id))
                .arg(job_id)
                .arg(holder)
                .arg(serde_json::to_string(record).unwrap_or_default())
                .arg(if ended { "1" } else { "0" })
                .arg(until)
                .invoke_async(&mut c)
                .await;
            match r {
                Ok(v) => v.first().map(String::as_str) == Some("ok"),
                Err(_) => true,
            }
        }
        .boxed()
    }
}

/// Every [`SWEEP`], take over the deliveries whose lease has ended (their replica died or
/// shut down) while this replica can sign them.
pub(super) async fn sweeper(s: Arc<RedisStore>) {
    let mut tick = tokio::time::interval(SWEEP);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tick.tick().await;
        if s.closed.load(Ordering::SeqCst) {
            return;
        }
        if s.webhooks.config.key.is_none() {
            continue;
        }
        if let Err(e) = sweep(&s).await {
            tracing::debug!(error = %e, "webhook sweep failed");
        }
    }
}

async fn sweep(s: &RedisStore) -> Result<(), redis::RedisError> {
    let Ok(mut c) = s.conn() else { return Ok(()) };
    let now = now_ms();
    let due: Vec<String> = redis::cmd("ZRANGEBYSCORE")
        .arg(hooks_key())
        .arg("-inf")
        .arg(now)
        .arg("LIMIT")
        .arg(0)
        .arg(16)
        .query_async(&mut c)
        .await?;
    for id in due {
        let holder = uuid::Uuid::new_v4().simple().to_string();
        let r: Vec<String> = s
            .scripts
            .hook_claim
            .key(hooks_key())
            .key(job_key(&id))
            .arg(&id)
            .arg(now)
            .arg(now + s.hook_hold().as_millis() as u64)
            .arg(&holder)
            .invoke_async(&mut c)
            .await?;
        if r.first().map(String::as_str) != Some("ok") {
            continue;
        }
        let record = r.get(1).and_then(|r| serde_json::from_str(r).ok());
        // A copy not yet final catches up first; the delivery waits for its final event.
        if let Ok(Some(job)) = s.get_inner(&id).await {
            if !job.status().is_final() {
                super::follow::catch_up(s, &job).await;
            }
            tracing::info!(job_id = %id, "taking over a webhook delivery");
            s.deliver_webhook(job, holder, record);
        }
    }
    Ok(())
}
