//! Downloads of a finished job: `GET /v1/plans/{id}/plot.svg`, `…/trajectory.csv`,
//! `…/trajectory.geojson` and `…/mission.plan` (QGroundControl), rendered by
//! [`crate::render`] from the job's scenario and result.
//!
//! * 404: no such job. 409 `job_not_finished`: still queued or running.
//! * The plot draws whatever exists (a failed or cancelled job: the scenario, the partial
//!   trajectory if any, and the failure); the other exports need a trajectory, so a job that did
//!   not succeed is a 409 `no_trajectory`.
//! * `mission.plan`: `?waypoints=N` (default [`DEFAULT_WAYPOINTS`], 2 to [`MAX_WAYPOINTS`], else
//!   422 `invalid_parameter` on `waypoints`); a scenario without `origin` is a 422
//!   `export_unavailable` on `origin` (checked before the job's state: it will never work).
use std::collections::HashMap;
use std::sync::Arc;

use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};
use bytes::Bytes;

use crate::http::config::keys::Caller;
use crate::http::error::ApiError;
use crate::http::jobs::{Job, JobStatus};
use crate::http::workers::blocking::run;
use crate::http::AppState;
use crate::planner::{Failure, PlanResult};
use crate::render;
use crate::scenario::Scenario;

/// Waypoints of a `.plan` when `?waypoints` is not given.
pub const DEFAULT_WAYPOINTS: usize = 20;
/// Most waypoints a `.plan` may ask for.
pub const MAX_WAYPOINTS: usize = 10_000;

async fn job(st: &AppState, id: &str, caller: &Caller) -> Result<Arc<Job>, ApiError> {
    crate::http::api::plans::find(st, id, caller).await
}

/// The scenario as the renderers draw it: geofences as their fitted obstacles (an accepted
/// job's geofences fitted once already, so this cannot fail; if it did, they are left out).
fn drawn(scenario: &crate::scenario::Scenario) -> crate::scenario::Scenario {
    scenario
        .expanded()
        .map(|(s, _)| s.into_owned())
        .unwrap_or_else(|_| scenario.clone())
}

/// A finished job as its exports need it: the result is kept as its bytes and parsed only
/// in the render's blocking task (see [`Ended::result`]).
struct Ended {
    id: String,
    status: JobStatus,
    result: Option<Bytes>,
    failure: Option<Failure>,
}

/// The final status, failure and result bytes of a job (409 while it is queued or running).
fn finished(job: &Job) -> Result<Ended, ApiError> {
    let s = job.lock();
    if !s.status.is_final() {
        return Err(ApiError::JobNotFinished {
            id: job.id.clone(),
            status: s.status.as_str(),
        });
    }
    Ok(Ended {
        id: job.id.clone(),
        status: s.status,
        result: s.result_bytes(),
        failure: s.failure.clone(),
    })
}

/// [`finished`], and a 409 unless the job succeeded.
fn succeeded(job: &Job) -> Result<Ended, ApiError> {
    let e = finished(job)?;
    if e.status == JobStatus::Succeeded && e.result.is_some() {
        Ok(e)
    } else {
        Err(e.no_trajectory())
    }
}

impl Ended {
    fn no_trajectory(&self) -> ApiError {
        ApiError::NoTrajectory {
            id: self.id.clone(),
            status: self.status.as_str(),
        }
    }

    /// The result parsed back from its bytes (CPU work: call it in a blocking task).
    fn result(&self) -> Result<Option<PlanResult>, ApiError> {
        self.result
            .as_ref()
            .map(|b| serde_json::from_slice::<PlanResult>(b))
            .transpose()
            .map_err(|e| ApiError::Internal(format!("job {}: kept result: {e}", self.id)))
    }

    /// What the plot draws: the result, or when the job ended without any (a queued job
    /// cancelled, a solver panic) the scenario and the failure.
    fn drawable(self, scenario: &Scenario) -> Result<PlanResult, ApiError> {
        Ok(self.result()?.unwrap_or_else(|| PlanResult {
            failure: self.failure,
            ..PlanResult::unsolved(scenario)
        }))
    }

    /// The trajectory's result of a job [`succeeded`] returned (409 if it is empty).
    fn trajectory(self) -> Result<PlanResult, ApiError> {
        match self.result()? {
            Some(r) if !r.trajectory.is_empty() => Ok(r),
            _ => Err(self.no_trajectory()),
        }
    }
}

/// `<scenario name or "plan">-<first 8 characters of the id>.<ext>`, safe in a header.
pub fn filename(job: &Job, ext: &str) -> String {
    let name: String = job
        .scenario
        .name
        .as_deref()
        .unwrap_or("plan")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '-'
            }
        })
        .take(64)
        .collect();
    let name = name.trim_matches(|c| c == '-' || c == '.');
    let name = if name.is_empty() { "plan" } else { name };
    let short: String = job.id.chars().take(8).collect();
    format!("{name}-{short}.{ext}")
}

fn file_response(
    job: &Job,
    body: String,
    content_type: &'static str,
    ext: &str,
    inline: bool,
) -> Response {
    let disposition = format!(
        "{}; filename=\"{}\"",
        if inline { "inline" } else { "attachment" },
        filename(job, ext)
    );
    // A finished job's exports do not change: cacheable, revalidated by ETag (304).
    let etag = crate::http::edge::cache::etag(body.as_bytes());
    let mut resp = ([(header::CONTENT_TYPE, content_type)], body).into_response();
    let h = resp.headers_mut();
    if let Ok(v) = HeaderValue::from_str(&disposition) {
        h.insert(header::CONTENT_DISPOSITION, v);
    }
    h.insert(header::ETAG, etag);
    h.insert(
        header::CACHE_CONTROL,
        HeaderValue::from_static(crate::http::edge::cache::CACHE_FINISHED),
    );
    resp
}

/// `GET /v1/plans/{id}/plot.svg`.
pub async fn plot_svg(
    State(st): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let job = job(&st, &id, &caller).await?;
    let ended = finished(&job)?;
    let j = job.clone();
    let svg = run(&st.cpu_work, move || {
        let drawable = ended.drawable(&j.scenario)?;
        Ok::<_, ApiError>(render::svg::plot(&drawn(&j.scenario), &drawable))
    })
    .await??;
    Ok(file_response(&job, svg, "image/svg+xml", "svg", true))
}

/// `GET /v1/plans/{id}/trajectory.csv`.
pub async fn trajectory_csv(
    State(st): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let job = job(&st, &id, &caller).await?;
    let ended = succeeded(&job)?;
    let csv = run(&st.cpu_work, move || {
        Ok::<_, ApiError>(render::export::csv(&ended.trajectory()?))
    })
    .await??;
    Ok(file_response(
        &job,
        csv,
        "text/csv; charset=utf-8",
        "csv",
        false,
    ))
}

/// `GET /v1/plans/{id}/trajectory.geojson` (local frame, flagged, without an `origin`).
pub async fn trajectory_geojson(
    State(st): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let job = job(&st, &id, &caller).await?;
    let ended = succeeded(&job)?;
    let j = job.clone();
    let body = run(&st.cpu_work, move || {
        let r = ended.trajectory()?;
        serde_json::to_string(&render::export::geojson(&drawn(&j.scenario), &r))
            .map_err(|e| ApiError::Internal(e.to_string()))
    })
    .await??;
    Ok(file_response(
        &job,
        body,
        "application/geo+json",
        "geojson",
        false,
    ))
}

/// Parse `?waypoints=N`.
pub fn waypoints(q: &HashMap<String, String>) -> Result<usize, ApiError> {
    let Some(raw) = q.get("waypoints") else {
        return Ok(DEFAULT_WAYPOINTS);
    };
    let bad = || ApiError::InvalidParameter {
        field: "waypoints".into(),
        message: format!("must be an integer from 2 to {MAX_WAYPOINTS}, got {raw:?}"),
    };
    let n: usize = raw.trim().parse().map_err(|_| bad())?;
    if !(2..=MAX_WAYPOINTS).contains(&n) {
        return Err(bad());
    }
    Ok(n)
}

/// `GET /v1/plans/{id}/mission.plan?waypoints=N`.
pub async fn mission_plan(
    State(st): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
    query: Result<Query<HashMap<String, String>>, axum::extract::rejection::QueryRejection>,
) -> Result<Response, ApiError> {
    let job = job(&st, &id, &caller).await?;
    let q = query
        .map(|Query(q)| q)
        .map_err(|e| ApiError::InvalidParameter {
            field: "waypoints".into(),
            message: format!("cannot read the query string: {e}"),
        })?;
    let n = waypoints(&q)?;
    if job.scenario.origin.is_none() {
        return Err(ApiError::ExportUnavailable(render::export::ExportError::new(
            "origin",
            "a QGroundControl mission is in WGS84 coordinates: the scenario needs an origin {lat, lon, alt} to geo-reference its local east-north-up metres",
        )));
    }
    let ended = succeeded(&job)?;
    let j = job.clone();
    let plan = run(&st.cpu_work, move || {
        let r = ended.trajectory()?;
        render::export::qgc_plan(&drawn(&j.scenario), &r, n).map_err(|mut e| {
            if e.field == "waypoint_count" {
                e.field = "waypoints".into();
            }
            ApiError::ExportUnavailable(e)
        })
    })
    .await??;
    let body = run(&st.cpu_work, move || serde_json::to_string_pretty(&plan))
        .await?
        .map_err(|e| ApiError::Internal(e.to_string()))?;
    Ok(file_response(&job, body, "application/json", "plan", false))
}
