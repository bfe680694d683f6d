//! The outcome policy: what the planner returned, settled against the cancel cause, becomes
//! the job's final state and final event.
use std::time::SystemTime;

use serde::Serialize;
use serde_json::Value;

use super::{rfc3339, CancelCause, Job, JobState, JobStatus};
use crate::planner::{Failure, FailureCode, PlanResult, PlanStatus};
use crate::scenario::ScenarioError;

/// How a job ended (computed by the worker or by a cancellation).
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The final status.
    pub status: JobStatus,
    /// The planner's result, if it returned one.
    pub result: Option<PlanResult>,
    /// Why the job did not succeed, if it did not.
    pub failure: Option<Failure>,
    /// The planner's `Err`, if it rejected the scenario.
    pub rejected: Option<ScenarioError>,
}

/// A job's settled, serialized final state (see [`Job::prepare_final`]).
pub(crate) struct Final {
    /// The id its final event gets.
    pub event_id: u64,
    /// The cancel cause it was settled against, if any.
    pub settled_by: Option<CancelCause>,
    /// The settled outcome.
    pub outcome: Outcome,
    finished_at: SystemTime,
    /// The final event's JSON data.
    pub data: String,
    result_span: Option<std::ops::Range<usize>>,
}

impl Job {
    /// The outcome of a job cancelled without a solve result (queued, or forced at shutdown).
    pub(crate) fn cancelled_outcome(&self, cause: CancelCause, queued: bool) -> Outcome {
        Outcome {
            status: JobStatus::Cancelled,
            result: None,
            failure: Some(Failure {
                code: FailureCode::Cancelled,
                reason: cause.reason(queued).to_string(),
                continuation_step: None,
                obstacle: None,
                leg: None,
            }),
            rejected: None,
        }
    }

    /// Turn what the planner returned into the job's outcome, before the cancel cause is
    /// applied (that happens in [`Job::finish`], under the lock that `raise_cancel` takes).
    pub(crate) fn outcome_of(
        &self,
        res: std::thread::Result<Result<PlanResult, ScenarioError>>,
    ) -> Outcome {
        let failed = |code, reason: String, result| Outcome {
            status: JobStatus::Failed,
            result,
            failure: Some(Failure {
                code,
                reason,
                continuation_step: None,
                obstacle: None,
                leg: None,
            }),
            rejected: None,
        };
        match res {
            Err(panic) => {
                let msg = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into());
                failed(
                    FailureCode::Internal,
                    format!("internal error: the solver panicked: {msg}"),
                    None,
                )
            }
            Ok(Err(e)) => {
                let mut o = failed(
                    FailureCode::Internal,
                    format!("internal error: the planner rejected the scenario: {e}"),
                    None,
                );
                o.rejected = Some(e);
                o
            }
            Ok(Ok(r)) if r.status == PlanStatus::Succeeded => Outcome {
                status: JobStatus::Succeeded,
                result: Some(r),
                failure: None,
                rejected: None,
            },
            Ok(Ok(mut r)) => {
                let failure = r.failure.clone().unwrap_or(Failure {
                    code: FailureCode::Internal,
                    reason: "the planner failed without a reason".into(),
                    continuation_step: None,
                    obstacle: None,
                    leg: None,
                });
                r.failure = Some(failure.clone());
                Outcome {
                    status: JobStatus::Failed,
                    result: Some(r),
                    failure: Some(failure),
                    rejected: None,
                }
            }
        }
    }

    /// The final word on an outcome once the cancel flag was raised: a cancel (DELETE, a
    /// `/v1/solve` client gone, shutdown) ends `cancelled`, an expired time limit `failed` /
    /// `timeout`, whatever the planner returned; a succeeded result becomes a failed one with
    /// its route as `best_so_far`. A crash stays a crash; a cancellation outcome stays as is.
    fn settle(&self, o: Outcome, cause: Option<CancelCause>) -> Outcome {
        let Some(cause) = cause else { return o };
        let crashed = o
            .failure
            .as_ref()
            .is_some_and(|f| f.code == FailureCode::Internal);
        if o.status == JobStatus::Cancelled || crashed {
            return o;
        }
        let mut result = o.result;
        let prev = result
            .as_ref()
            .and_then(|r| r.failure.as_ref())
            .or(o.failure.as_ref());
        let (step, obstacle, leg) = prev
            .map(|f| (f.continuation_step, f.obstacle, f.leg))
            .unwrap_or((None, None, None));
        let (status, code, reason) = match cause {
            CancelCause::Timeout => (
                JobStatus::Failed,
                FailureCode::Timeout,
                format!(
                    "timeout: the job exceeded its time limit of {} s",
                    self.time_limit.as_secs_f64()
                ),
            ),
            c => (
                JobStatus::Cancelled,
                FailureCode::Cancelled,
                c.reason(false).to_string(),
            ),
        };
        let has_best = result
            .as_ref()
            .is_some_and(|r| r.status == PlanStatus::Succeeded || r.best_so_far.is_some());
        let failure = Failure {
            code,
            reason: if has_best {
                format!("{reason}; the best feasible route found until then is in best_so_far")
            } else {
                reason
            },
            continuation_step: step,
            obstacle,
            leg,
        };
        if let Some(r) = result.as_mut() {
            r.stop_short(failure.clone());
        }
        Outcome {
            status,
            result,
            failure: Some(failure),
            rejected: o.rejected,
        }
    }

    /// End the job (no-op, returning `None`, if it already ended): settle the outcome against
    /// the cancel cause (see [`Job::settle`]) and append the final event, under one lock, so
    /// a cancel raised before (answered 202) is seen and one after finds the job final.
    /// `on_final` runs before the final state is visible, so a reader that sees the final
    /// status also sees what `on_final` recorded (the metrics). Returns the final status and
    /// failure code.
    pub(crate) fn finish(
        &self,
        o: Outcome,
        on_final: impl FnOnce(JobStatus, Option<FailureCode>),
    ) -> Option<(JobStatus, Option<FailureCode>)> {
        let mut st = self.lock();
        let f = self.prepare_locked(&st, o)?;
        Some(self.commit_locked(&mut st, f, on_final))
    }

    /// The job's final state, settled against the cancel cause raised so far and serialized,
    /// not yet applied (`None` if the job already ended). A shared store writes it first.
    pub(crate) fn prepare_final(&self, o: Outcome) -> Option<Final> {
        let st = self.lock();
        self.prepare_locked(&st, o)
    }

    /// Apply a [`Job::prepare_final`] as it is (no new settling); `None` if already final.
    pub(crate) fn commit_final(
        &self,
        f: Final,
        on_final: impl FnOnce(JobStatus, Option<FailureCode>),
    ) -> Option<(JobStatus, Option<FailureCode>)> {
        let mut st = self.lock();
        if st.status.is_final() {
            return None;
        }
        Some(self.commit_locked(&mut st, f, on_final))
    }

    fn prepare_locked(&self, st: &JobState, o: Outcome) -> Option<Final> {
        if st.status.is_final() {
            return None;
        }
        let o = self.settle(o, st.cancel_cause);
        let finished_at = SystemTime::now();
        // The final event is `{"id","status","finished_at"[,"failure"][,"metadata"]
        // [,"progress_dropped"][,"result"]}`, written directly (no `Value` tree: the result
        // holds the whole trajectory) and with the result serialized exactly once.
        #[derive(Serialize)]
        struct FinalEvent<'a> {
            id: &'a str,
            status: &'static str,
            finished_at: String,
            #[serde(skip_serializing_if = "Option::is_none")]
            failure: Option<&'a Failure>,
            #[serde(skip_serializing_if = "Option::is_none")]
            metadata: Option<&'a serde_json::Map<String, Value>>,
            #[serde(skip_serializing_if = "Option::is_none")]
            progress_dropped: Option<usize>,
        }
        let head = FinalEvent {
            id: &self.id,
            status: o.status.as_str(),
            finished_at: rfc3339(finished_at),
            failure: o
                .failure
                .as_ref()
                .filter(|_| o.status != JobStatus::Succeeded),
            progress_dropped: (st.progress_dropped > 0).then_some(st.progress_dropped),
            metadata: self.scenario.metadata.as_ref(),
        };
        let mut data = serde_json::to_string(&head).expect("the final event serializes");
        let mut result_span = None;
        if let Some(r) = &o.result {
            let r = serde_json::to_string(r).expect("a PlanResult always serializes");
            data.pop(); // the closing brace
            data.push_str(",\"result\":");
            result_span = Some(data.len()..data.len() + r.len());
            data.push_str(&r);
            data.push('}');
        }
        Some(Final {
            event_id: st.next_event_id,
            settled_by: st.cancel_cause,
            outcome: o,
            finished_at,
            data,
            result_span,
        })
    }

    fn commit_locked(
        &self,
        st: &mut JobState,
        f: Final,
        on_final: impl FnOnce(JobStatus, Option<FailureCode>),
    ) -> (JobStatus, Option<FailureCode>) {
        let o = f.outcome;
        let ended = (o.status, o.failure.as_ref().map(|f| f.code));
        on_final(ended.0, ended.1);
        st.status = o.status;
        st.finished_at = Some(f.finished_at);
        if let Some(s) = st.started_at {
            st.solve_time = f.finished_at.duration_since(s).ok();
        }
        st.result_span = f.result_span;
        st.failure = o.failure;
        st.rejected = o.rejected;
        self.push(st, o.status.as_str(), f.data);
        ended
    }
}
