//! A job as another replica sees it (Redis store): rebuilt from its stored description and
//! its event stream, then kept in step by applying each new event, so that views, SSE
//! resumption and exports work on any replica exactly as on the one running it.
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};
use serde_json::Value;
use tokio::sync::watch;

use super::timestamp::parse_rfc3339;
use super::webhook::{DeliveryRecord, WebhookStatus};
use super::{CancelCause, Job, JobState, JobStatus};
use crate::http::trace;
use crate::planner::{Failure, PlanResult};
use crate::scenario::Scenario;

/// What a shared store keeps of a job besides its events.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct JobMeta {
    /// The job's id.
    pub id: String,
    /// The scenario to plan.
    pub scenario: Scenario,
    /// The effective time limit, seconds.
    pub time_limit_s: f64,
    /// Creation time, milliseconds since the Unix epoch.
    pub created_at_ms: u64,
    /// Hash of the canonical scenario (idempotency).
    pub fingerprint: u64,
    /// The (owner-scoped) idempotency key.
    pub idempotency_key: Option<String>,
    /// The API key name that owns the job.
    pub owner: Option<String>,
    /// The completion webhook's URL, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub callback_url: Option<String>,
    /// The creating request's span, as a `traceparent` (its trace continues on the replica
    /// that runs the job).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traceparent: Option<String>,
    /// The creating request's `tracestate`, if it had one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracestate: Option<String>,
    /// The creating request's `X-Request-Id`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub request_id: Option<String>,
}

impl JobMeta {
    /// The description of `job`.
    pub fn of(job: &Job) -> Self {
        let ms = job
            .created_at
            .duration_since(UNIX_EPOCH)
            .unwrap_or_default()
            .as_millis() as u64;
        Self {
            id: job.id.clone(),
            scenario: job.scenario.clone(),
            time_limit_s: job.time_limit.as_secs_f64(),
            created_at_ms: ms,
            fingerprint: job.fingerprint,
            idempotency_key: job.idempotency_key.clone(),
            owner: job.owner.as_deref().map(str::to_string),
            callback_url: job.webhook.get().map(|w| w.record().url),
            traceparent: job.origin.as_ref().map(|o| o.ids.traceparent()),
            tracestate: job.origin.as_ref().and_then(|o| o.ids.tracestate.clone()),
            request_id: job.origin.as_ref().map(|o| o.request_id.to_string()),
        }
    }
}

impl Job {
    /// A job rebuilt from its description, with no event yet (apply them with
    /// [`Job::apply_event`]); `seq` is its creation order in the shared store.
    /// `hook`: the webhook delivery's record as stored, if any attempt was made.
    pub fn restore(meta: JobMeta, seq: u64, hook: Option<DeliveryRecord>) -> Arc<Self> {
        let created_at = UNIX_EPOCH + Duration::from_millis(meta.created_at_ms);
        let age = SystemTime::now()
            .duration_since(created_at)
            .unwrap_or_default();
        let webhook = std::sync::OnceLock::new();
        if let Some(url) = meta.callback_url {
            let record = hook.unwrap_or_else(|| DeliveryRecord::pending(url, &meta.id));
            match WebhookStatus::restore(record) {
                Some(status) => {
                    let _ = webhook.set(Arc::new(status));
                }
                None => {
                    tracing::warn!(job_id = %meta.id, "a stored callback_url does not parse: no webhook")
                }
            }
        }
        let origin = trace::context::parse(meta.traceparent.as_deref(), meta.tracestate.as_deref())
            .map(|ids| trace::RequestTrace {
                request_id: Arc::from(meta.request_id.as_deref().unwrap_or("-")),
                ids,
            });
        Arc::new(Self {
            origin,
            queue_span: Mutex::new(None),
            id: meta.id,
            scenario: meta.scenario,
            time_limit: Duration::from_secs_f64(meta.time_limit_s.max(0.0)),
            created_at,
            created: Instant::now().checked_sub(age).unwrap_or_else(Instant::now),
            fingerprint: meta.fingerprint,
            idempotency_key: meta.idempotency_key,
            sync: false,
            owner: meta.owner.map(Arc::from),
            seq,
            cancel: AtomicBool::new(false),
            subscribers: Default::default(),
            state: Mutex::new(JobState::default()),
            events_tx: watch::channel(0).0,
            final_tx: watch::channel(false).0,
            webhook,
        })
    }

    /// The id the next event gets.
    pub fn next_event_id(&self) -> u64 {
        self.lock().next_event_id
    }

    /// Apply an event written by the replica running the job: its state changes as it did
    /// there. Events already applied are skipped; returns whether the job is now final.
    pub fn apply_event(&self, id: u64, kind: &str, data: &str) -> bool {
        let mut st = self.lock();
        if id < st.next_event_id || st.status.is_final() {
            return st.status.is_final();
        }
        st.next_event_id = id;
        let v: Value = serde_json::from_str(data).unwrap_or(Value::Null);
        let kind: &'static str = match kind {
            "queued" => {
                st.status = JobStatus::Queued;
                "queued"
            }
            "started" => {
                st.status = JobStatus::Running;
                st.started_at = v["started_at"].as_str().and_then(parse_rfc3339);
                st.worker = v["worker"].as_u64().map(|w| w as usize);
                st.attempt = v["attempt"].as_u64().map_or(1, |a| a as u32);
                "started"
            }
            "progress" => {
                st.progress_count += 1;
                st.history_bytes += data.len();
                st.last_progress = Some(data.to_string());
                "progress"
            }
            final_kind => {
                let Some(status) = final_status(final_kind) else {
                    return false;
                };
                self.apply_final(&mut st, status, &v, data);
                status.as_str()
            }
        };
        self.push(&mut st, kind, data.to_string());
        st.status.is_final()
    }

    fn apply_final(&self, st: &mut JobState, status: JobStatus, v: &Value, data: &str) {
        st.status = status;
        st.finished_at = v["finished_at"].as_str().and_then(parse_rfc3339);
        if let (Some(s), Some(f)) = (st.started_at, st.finished_at) {
            st.solve_time = f.duration_since(s).ok();
        }
        st.progress_dropped = v["progress_dropped"].as_u64().unwrap_or(0) as usize;
        st.failure = serde_json::from_value::<Failure>(v["failure"].clone()).ok();
        // The result is kept as its bytes (see `JobState::result_span`), if it is one.
        let result = v
            .get("result")
            .filter(|r| PlanResult::deserialize(*r).is_ok());
        if st.failure.is_none() {
            st.failure = result
                .and_then(|r| r.get("failure"))
                .and_then(|f| Failure::deserialize(f).ok());
        }
        // The result is the final event's last member (see `Job::prepare_final`).
        st.result_span = data
            .find(",\"result\":")
            .filter(|_| result.is_some())
            .map(|i| i + 10..data.len() - 1);
    }

    /// Running → queued, without an event: a job taken over from a lost replica, about to
    /// run again here (its `started` event follows, with the run's number).
    /// `attempt`: the number of the run about to start.
    pub(crate) fn requeue_local(&self, attempt: u32) {
        let mut st = self.lock();
        if st.status == JobStatus::Running {
            st.status = JobStatus::Queued;
        }
        st.attempt = attempt;
    }

    /// Raise the cancel flag as a cancel recorded in the shared store asks.
    pub(crate) fn raise_stored_cancel(&self, cause: &str) -> bool {
        let cause = match cause {
            "timeout" => CancelCause::Timeout,
            "shutdown" => CancelCause::Shutdown,
            _ => CancelCause::Client,
        };
        self.raise_cancel(cause)
    }
}

impl CancelCause {
    /// The cause's name in a shared store.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Client => "client",
            Self::ClientGone => "client_gone",
            Self::Timeout => "timeout",
            Self::Shutdown => "shutdown",
            Self::HandOver => "hand_over",
            Self::LeaseLost => "lease_lost",
        }
    }
}

fn final_status(kind: &str) -> Option<JobStatus> {
    match kind {
        "succeeded" => Some(JobStatus::Succeeded),
        "failed" => Some(JobStatus::Failed),
        "cancelled" => Some(JobStatus::Cancelled),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A job rebuilt from its description and events shows what the job it copies shows.
    #[test]
    fn a_copy_rebuilt_from_the_events_has_the_same_view() {
        let sc = Scenario::from_json(
            r#"{"start":[0,0],"goal":[10,0],"speed":1,"obstacles":[{"type":"ellipse","center":[5,0.5],"semi_axes":[1,1]}]}"#,
        )
        .unwrap();
        let job = Job::new(
            sc.clone(),
            Duration::from_secs(5),
            7,
            Some("k".into()),
            false,
            None,
        );
        assert!(job.mark_running(0));
        let mut on = |p: &crate::planner::Progress| job.push_progress(p);
        let r = crate::planner::plan(&sc, &mut on, &AtomicBool::new(false)).unwrap();
        assert_eq!(r.status, crate::planner::PlanStatus::Succeeded);
        let o = job.outcome_of(Ok(Ok(r)));
        job.finish(o, |_, _| {});
        let copy = Job::restore(JobMeta::of(&job), job.seq, None);
        let (events, _) = job.events_after(0);
        assert!(events.len() > 3, "queued, started, progress…, succeeded");
        for e in &events {
            copy.apply_event(e.id, e.kind, e.data());
        }
        let (a, b) = (copy.view(), job.view());
        for (k, v) in b.as_object().unwrap() {
            assert!(a[k] == *v, "{k} differs");
        }
        assert_eq!(a, b);
        assert_eq!(copy.lock().result_bytes(), job.lock().result_bytes());
        // Applying again changes nothing.
        assert!(copy.apply_event(1, "queued", "{}"));
        assert_eq!(copy.events_after(0).0.len(), events.len());
    }
}
