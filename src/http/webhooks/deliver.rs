//! One webhook's delivery: wait for the job's final event, then POST its data, signed, until a
//! 2xx (delivered), a 410 Gone or the last attempt (failed). Full-jitter exponential backoff
//! between attempts; the same `webhook-id` on every attempt (at-least-once: a receiver
//! dedupes on it); a fresh `webhook-timestamp` and signature on each. A delivery held in a
//! shared store saves its record before and after each attempt, and stops if another replica
//! has taken it over.
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use axum::body::Bytes;
use reqwest::Url;
use tokio::sync::watch;

use tracing::Instrument;

use super::hub::{Hold, Slot, Webhooks};
use crate::http::jobs::webhook::{DeliveryState, Held, WebhookStatus};
use crate::http::jobs::Job;
use crate::http::trace::SpanIds;

impl Webhooks {
    /// Deliver the webhook of `job`, the one way every store starts a delivery (its part is
    /// in [`crate::http::store::JobStore::submit`]'s contract). The delivery waits for the
    /// job's final event. [`Hold::Local`]: the job's checked `callback_url`, delivered from
    /// this process alone. [`Hold::Ledger`]: the delivery a shared store holds for this
    /// replica, from the job's `webhook` field and the record saved so far. Ignored without
    /// a signing secret, without a webhook, or when this process delivers it already.
    pub fn deliver(self: &Arc<Self>, job: Arc<Job>, hold: Hold) {
        let (slot, held) = match hold {
            Hold::Local(pending) => {
                let status = Arc::new(WebhookStatus::new(pending.url, &job.id));
                if job.webhook.set(status).is_err() {
                    return; // the job has a delivery already
                }
                (pending.slot.unwrap_or_else(|| self.slot()), None)
            }
            Hold::Ledger(held, record) => (self.slot(), Some((held, record))),
        };
        let Some(status) = job.webhook.get().cloned() else {
            return;
        };
        if self.config.key.is_none() || status.local.swap(true, Ordering::SeqCst) {
            return; // cannot sign here, or already delivering here
        }
        if let Some((_, Some(r))) = &held {
            status.update(|s| *s = r.clone());
        }
        tokio::spawn(run(Task {
            hooks: self.clone(),
            job,
            status,
            _slot: slot,
            held: held.map(|(h, _)| h),
        }));
    }
}

/// How one attempt ended.
enum Attempt {
    /// 2xx.
    Delivered(u16),
    /// 410 Gone: the receiver wants no more.
    Gone,
    /// Another status (retried).
    Status(u16),
    /// No response (connect, timeout, …; retried).
    Error(String),
}

/// One delivery (one per job with a `callback_url`).
pub(super) struct Task {
    pub hooks: Arc<Webhooks>,
    pub job: Arc<Job>,
    pub status: Arc<WebhookStatus>,
    /// Its pending slot, given back when the task ends.
    pub _slot: Slot,
    /// Where the record is saved besides this process (shared store).
    pub held: Option<Held>,
}

impl Task {
    /// Save the record (see [`super::Ledger::save`]); `false`: stop, another replica has it.
    async fn save(&self, hold: Option<Duration>) -> bool {
        let Some(h) = &self.held else { return true };
        let record = self.status.record();
        let ok = h
            .ledger
            .save(&self.job.id, &h.holder, &record, hold.map(|d| d + h.lease))
            .await;
        if !ok {
            self.status
                .local
                .store(false, std::sync::atomic::Ordering::SeqCst);
            tracing::debug!(job_id = %self.job.id, "webhook delivery taken over by another replica");
        }
        ok
    }

    /// Shutdown: with a shared store, let another replica take the delivery over at once.
    async fn abandoned(&self) {
        if let Some(h) = &self.held {
            self.status
                .local
                .store(false, std::sync::atomic::Ordering::SeqCst);
            self.status.update(|r| {
                if r.state == DeliveryState::Delivering {
                    r.state = DeliveryState::Pending;
                }
            });
            // Held until now: the next sweep of any replica takes it.
            let record = self.status.record();
            let now = Some(Duration::ZERO);
            h.ledger.save(&self.job.id, &h.holder, &record, now).await;
        }
        self.hooks.metrics.webhook_delivery("abandoned");
        tracing::debug!(job_id = %self.job.id, "webhook delivery abandoned at shutdown");
    }
}

/// The delivery task: wait for the job's end, then attempt until it ends.
pub(super) async fn run(t: Task) {
    let mut abandon = t.hooks.abandon.subscribe();
    let mut fin = t.job.subscribe_final();
    let ended = unless_abandoned(&mut abandon, async {
        let _ = fin.wait_for(|f| *f).await;
    })
    .await;
    if ended.is_none() {
        return t.abandoned().await;
    }
    let Some(body) = final_body(&t.job) else {
        return;
    };
    let id = t.status.record().webhook_id;
    let max_attempts = t.hooks.config.max_attempts;
    let first = t.status.record().attempts + 1;
    if first > max_attempts {
        return t.failed_after_takeover().await;
    }
    let (span, ids) = crate::http::trace::webhook_span(&t.job.id, &t.job.origin);
    let attempts = async {
        for attempt in first..=max_attempts {
            match t.attempt(&mut abandon, attempt, (&id, &ids), &body).await {
                Next::Retry(wait) => {
                    if unless_abandoned(&mut abandon, tokio::time::sleep(wait))
                        .await
                        .is_none()
                    {
                        return t.abandoned().await;
                    }
                }
                Next::Stop => return,
                Next::Abandoned => return t.abandoned().await,
            }
        }
    };
    attempts.instrument(span).await
}

/// `f`'s output, or `None` when the shutdown abandons the deliveries first.
async fn unless_abandoned<F: std::future::Future>(
    abandon: &mut watch::Receiver<bool>,
    f: F,
) -> Option<F::Output> {
    tokio::select! {
        v = f => Some(v),
        _ = abandon.wait_for(|a| *a) => None,
    }
}

/// What follows an attempt.
enum Next {
    /// Another attempt after this wait.
    Retry(Duration),
    /// The delivery ended, or another replica has it.
    Stop,
    /// The shutdown abandoned it.
    Abandoned,
}

/// The record of an attempt's outcome: the delivery's new state, the status or error seen,
/// and the metric's outcome once it has ended.
struct Verdict {
    state: DeliveryState,
    code: Option<u16>,
    error: Option<String>,
    metric: &'static str,
}

impl Verdict {
    /// A 2xx or 410 ends the delivery; another answer is retried unless it was the `last`.
    fn of(outcome: Attempt, last: bool) -> Self {
        let (state, code, error, metric) = match outcome {
            Attempt::Delivered(s) => (DeliveryState::Delivered, Some(s), None, "delivered"),
            Attempt::Gone => (DeliveryState::Failed, Some(410), None, "gone"),
            Attempt::Status(s) if last => (DeliveryState::Failed, Some(s), None, "failed"),
            Attempt::Error(e) if last => (DeliveryState::Failed, None, Some(e), "failed"),
            Attempt::Status(s) => (DeliveryState::Pending, Some(s), None, ""),
            Attempt::Error(e) => (DeliveryState::Pending, None, Some(e), ""),
        };
        Self {
            state,
            code,
            error,
            metric,
        }
    }
}

impl Task {
    /// Taken over after the last attempt: it ends failed.
    async fn failed_after_takeover(&self) {
        self.status.update(|r| r.state = DeliveryState::Failed);
        if self.save(None).await {
            self.hooks.metrics.webhook_delivery("failed");
        }
    }

    /// Attempt `attempt`: take a permit, save the record as delivering, POST, save the
    /// outcome.
    async fn attempt(
        &self,
        abandon: &mut watch::Receiver<bool>,
        attempt: u32,
        (id, ids): (&str, &SpanIds),
        body: &Bytes,
    ) -> Next {
        let (hooks, cfg) = (&self.hooks, &self.hooks.config);
        let Some(permit) = unless_abandoned(abandon, hooks.permits.clone().acquire_owned()).await
        else {
            return Next::Abandoned;
        };
        self.status.update(|r| {
            r.state = DeliveryState::Delivering;
            r.attempts = attempt;
        });
        if !self.save(Some(cfg.timeout)).await {
            return Next::Stop;
        }
        let Some(outcome) =
            unless_abandoned(abandon, post(hooks, self.status.url(), (id, ids), body)).await
        else {
            return Next::Abandoned;
        };
        drop(permit);
        let v = Verdict::of(outcome, attempt == cfg.max_attempts);
        let ended = v.state != DeliveryState::Pending;
        let wait = backoff(cfg.base_delay, cfg.max_delay, attempt);
        // Counted before the record is final: a reader that sees it final sees the count.
        if ended {
            hooks.metrics.webhook_delivery(v.metric);
        }
        self.status.update(|r| {
            r.state = v.state;
            r.last_status = v.code;
            r.last_error = v.error.clone();
        });
        let job_id = &self.job.id;
        if !self.save((!ended).then_some(wait)).await {
            return Next::Stop;
        }
        let (status, error) = (v.code, v.error.as_deref());
        if ended {
            tracing::info!(%job_id, attempts = attempt, status, error, outcome = v.metric, "webhook delivery ended");
            return Next::Stop;
        }
        tracing::debug!(%job_id, attempt, status, error, "webhook attempt failed; retrying");
        Next::Retry(wait)
    }
}

/// The final event's JSON data (shared with the job's history, not copied).
fn final_body(job: &Job) -> Option<Bytes> {
    let st = job.lock();
    let ev = st.events.last().filter(|e| e.is_final())?;
    Some(ev.wire.slice_ref(ev.data().as_bytes()))
}

/// One signed POST, within the attempt time limit, with the delivery span's `traceparent`
/// (and the request's `tracestate`).
async fn post(hooks: &Webhooks, url: &Url, (id, ids): (&str, &SpanIds), body: &Bytes) -> Attempt {
    let Some(key) = &hooks.config.key else {
        return Attempt::Error("no signing secret".into());
    };
    let ts = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or_default()
        .as_secs();
    let r = hooks
        .client
        .post(url.clone())
        .timeout(hooks.config.timeout)
        .header("content-type", "application/json")
        .header("webhook-id", id)
        .header("webhook-timestamp", ts.to_string())
        .header("webhook-signature", key.sign(id, ts, body))
        .header("traceparent", ids.traceparent());
    let r = match &ids.tracestate {
        Some(state) => r.header("tracestate", state),
        None => r,
    };
    let r = r.body(body.clone()).send().await;
    match r {
        Ok(resp) => match resp.status().as_u16() {
            s @ 200..=299 => Attempt::Delivered(s),
            410 => Attempt::Gone,
            s => Attempt::Status(s),
        },
        Err(e) if e.is_timeout() => Attempt::Error(format!(
            "no response within {} s",
            hooks.config.timeout.as_secs_f64()
        )),
        Err(e) => Attempt::Error(chain(&e)),
    }
}

/// An error and its sources, `a: b: c`.
fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cur = c.source();
    }
    s
}

/// Full jitter: a uniform random wait in [0, min(cap, base · 2^(attempt-1))].
pub fn backoff(base: Duration, cap: Duration, attempt: u32) -> Duration {
    let ceiling = base
        .saturating_mul(1u32 << attempt.saturating_sub(1).min(30))
        .min(cap);
    let r = uuid::Uuid::new_v4().as_u128() as u64;
    ceiling.mul_f64(r as f64 / u64::MAX as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_stays_under_the_exponential_ceiling_and_the_cap() {
        let (b, c) = (Duration::from_secs(1), Duration::from_secs(60));
        for attempt in 1..=40 {
            let ceiling = Duration::from_secs((1u64 << (attempt - 1).min(30)).min(60));
            for _ in 0..20 {
                assert!(backoff(b, c, attempt) <= ceiling);
            }
        }
        assert_eq!(backoff(Duration::ZERO, c, 3), Duration::ZERO);
    }
}
