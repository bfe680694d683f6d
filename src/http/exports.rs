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

use super::auth::Caller;
use super::blocking::run;
use super::error::ApiError;
use super::jobs::{Job, JobStatus};
use super::AppState;
use crate::planner::PlanResult;
use crate::render;

/// Waypoints of a `.plan` when `?waypoints` is not given.
pub const DEFAULT_WAYPOINTS: usize = 20;
/// Most waypoints a `.plan` may ask for.
pub const MAX_WAYPOINTS: usize = 10_000;

async fn job(st: &AppState, id: &str, caller: &Caller) -> Result<Arc<Job>, ApiError> {
    super::plans::find(st, id, caller).await
}

/// The scenario as the renderers draw it: geofences as their fitted obstacles (an accepted
/// job's geofences fitted once already, so this cannot fail; if it did, they are left out).
fn drawn(scenario: &crate::scenario::Scenario) -> crate::scenario::Scenario {
    scenario
        .expanded()
        .map(|(s, _)| s.into_owned())
        .unwrap_or_else(|_| scenario.clone())
}

/// The final status and result of a job (409 while it is queued or running).
fn finished(job: &Job) -> Result<(JobStatus, Option<PlanResult>, PlanResult), ApiError> {
    let s = job.lock();
    if !s.status.is_final() {
        return Err(ApiError::JobNotFinished {
            id: job.id.clone(),
            status: s.status.as_str(),
        });
    }
    let result = s.result.clone();
    // What the plot draws when the job ended without any result (a queued job cancelled, a
    // solver panic): the scenario and the failure.
    let drawable = result.clone().unwrap_or_else(|| PlanResult {
        failure: s.failure.clone(),
        ..PlanResult::unsolved(&job.scenario)
    });
    Ok((s.status, result, drawable))
}

/// The result of a succeeded job (409 otherwise).
fn succeeded(job: &Job) -> Result<PlanResult, ApiError> {
    let (status, result, _) = finished(job)?;
    match result {
        Some(r) if status == JobStatus::Succeeded && !r.trajectory.is_empty() => Ok(r),
        _ => Err(ApiError::NoTrajectory {
            id: job.id.clone(),
            status: status.as_str(),
        }),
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
    let etag = super::etag(body.as_bytes());
    let mut resp = ([(header::CONTENT_TYPE, content_type)], body).into_response();
    let h = resp.headers_mut();
    if let Ok(v) = HeaderValue::from_str(&disposition) {
        h.insert(header::CONTENT_DISPOSITION, v);
    }
    h.insert(header::ETAG, etag);
    h.insert(
        header::CACHE_CONTROL,
        HeaderValue::from_static(super::CACHE_FINISHED),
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
    let (_, _, drawable) = finished(&job)?;
    let j = job.clone();
    let svg = run(&st, move || {
        render::svg::plot(&drawn(&j.scenario), &drawable)
    })
    .await?;
    Ok(file_response(&job, svg, "image/svg+xml", "svg", true))
}

/// `GET /v1/plans/{id}/trajectory.csv`.
pub async fn trajectory_csv(
    State(st): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let job = job(&st, &id, &caller).await?;
    let r = succeeded(&job)?;
    let csv = run(&st, move || render::export::csv(&r)).await?;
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
    let r = succeeded(&job)?;
    let j = job.clone();
    let body = run(&st, move || {
        serde_json::to_string(&render::export::geojson(&drawn(&j.scenario), &r))
    })
    .await?
    .map_err(|e| ApiError::Internal(e.to_string()))?;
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
    let r = succeeded(&job)?;
    let j = job.clone();
    let plan = run(&st, move || {
        render::export::qgc_plan(&drawn(&j.scenario), &r, n)
    })
    .await?
    .map_err(|mut e| {
        if e.field == "waypoint_count" {
            e.field = "waypoints".into();
        }
        ApiError::ExportUnavailable(e)
    })?;
    let body = run(&st, move || serde_json::to_string_pretty(&plan))
        .await?
        .map_err(|e| ApiError::Internal(e.to_string()))?;
    Ok(file_response(&job, body, "application/json", "plan", false))
}
