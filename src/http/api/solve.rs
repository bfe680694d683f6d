//! `POST /v1/solve`: synchronous planning for curl users. The job runs on the worker pool like
//! any other (and is visible at `/v1/plans/{id}`, header `X-Job-Id`); the response is the
//! serialized [`crate::planner::PlanResult`], the same object as the CLI's `--json` output,
//! sent as the worker serialized it (once, for the job's final event). The job's progress is
//! counted, not kept as events (see `Job::push_progress`).
//!
//! Status: 200 with the result when the plan ran (`status` `succeeded` or `failed`, including
//! `timeout`, and a running job cancelled at shutdown; `X-Plan-Status` is the job's status, and
//! a route found before a stop is the result's `best_so_far`, never a success); 422 / 413 / 415 / 400 / 429 as `POST /v1/plans`; 503 when the server shuts
//! down first; 500 when the solver crashed. If the client disconnects, the job is cancelled.
use std::sync::Arc;
use std::time::Duration;

use axum::extract::State;
use axum::http::header::CONTENT_TYPE;
use axum::http::{HeaderName, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};

use crate::http::api::plans::{submit_job, time_limit, ScenarioRequest};
use crate::http::error::ApiError;
use crate::http::jobs::{CancelCause, Job, JobStatus};
use crate::http::store::NewJob;
use crate::http::workers::pool::Pool;
use crate::http::AppState;

/// Cancels the job if the handler's future is dropped (client gone) before it ends.
struct CancelOnDrop {
    pool: Pool,
    job: Arc<Job>,
    armed: bool,
}

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        if self.armed && !self.job.status().is_final() {
            self.pool.cancel(&self.job, CancelCause::ClientGone);
        }
    }
}

async fn wait_final(job: &Job) {
    let mut rx = job.subscribe_final();
    let _ = rx.wait_for(|done| *done).await;
}

/// `POST /v1/solve`.
pub async fn solve(
    State(st): State<AppState>,
    caller: crate::http::config::keys::Caller,
    ScenarioRequest { scenario, callback }: ScenarioRequest,
) -> Result<Response, ApiError> {
    if callback.is_some() {
        // The answer is this response: there is nothing to call back.
        return Err(ApiError::InvalidScenario(
            crate::scenario::ScenarioError::new(
                "callback_url",
                "a callback_url is for POST /v1/plans; /v1/solve answers with the result",
            ),
        ));
    }
    let cfg = &st.config;
    let limit = time_limit(
        &scenario,
        cfg.job_timeout.min(cfg.solve_timeout),
        cfg.max_job_timeout.min(cfg.solve_timeout),
    );
    let n = NewJob {
        scenario,
        time_limit: limit,
        fingerprint: 0,
        idempotency_key: None,
        owner: caller.0.clone(),
    };
    let (job, _) = submit_job(&st, n, None, true).await?;
    let mut guard = CancelOnDrop {
        pool: st.pool.clone(),
        job: job.clone(),
        armed: true,
    };
    // The queue wait counts too: the whole request is bounded by the time limit plus slack.
    let bound = limit + cfg.shutdown_grace + Duration::from_secs(5);
    if tokio::time::timeout(bound, wait_final(&job)).await.is_err() {
        st.pool.cancel(&job, CancelCause::Timeout);
        let _ = tokio::time::timeout(Duration::from_secs(2), wait_final(&job)).await;
    }
    guard.armed = false;
    let s = job.lock();
    let result = match (s.status, s.result_bytes(), &s.rejected) {
        (_, _, Some(e)) => Err(ApiError::InvalidScenario(e.clone())),
        // Any job that ran to a result, also one cancelled at shutdown (`failed` result,
        // code `cancelled`, `best_so_far` if a route was found; X-Plan-Status `cancelled`).
        (_, Some(bytes), _) => Ok((
            StatusCode::OK,
            [
                (CONTENT_TYPE, HeaderValue::from_static("application/json")),
                // The result's `status`, for clients and proxies that route or count on
                // it without parsing a body that holds the whole trajectory.
                (
                    HeaderName::from_static("x-plan-status"),
                    HeaderValue::from_static(s.status.as_str()),
                ),
            ],
            bytes,
        )
            .into_response()),
        (JobStatus::Cancelled, _, _) if s.cancel_cause == Some(CancelCause::Timeout) => {
            Err(ApiError::QueueTimeout(Duration::from_secs(5)))
        }
        (JobStatus::Cancelled, _, _) => Err(ApiError::ShuttingDown),
        (status, _, _) => Err(ApiError::Internal(format!(
            "job {} ended {} without a result: {}",
            job.id,
            status.as_str(),
            s.failure.as_ref().map(|f| f.reason.as_str()).unwrap_or("")
        ))),
    };
    drop(s);
    let mut resp = result?;
    if let Ok(v) = HeaderValue::from_str(&job.id) {
        resp.headers_mut().insert("x-job-id", v);
    }
    Ok(resp)
}
