//! Scenario in, [`PlanResult`] out: the library's public entry point.
//!
//! INTERFACE CONTRACT (used by `http`, `render`, the CLI; keep these names):
//! [`SolverSettings`], [`Strategy`], [`PlanResult`], [`PlanStatus`], [`TrajectoryPoint`],
//! [`ObstacleReport`], [`PlanStats`], [`Failure`], [`FailureCode`], [`Progress`], [`plan`].
//!
//! This file is the entry points and the plan-level fields of the result (geofences, metadata,
//! WGS84, wall time); one start–goal solve by strategy is `solve.rs`, a mission's legs
//! `mission.rs`, the result types `result.rs`, the progress report `progress.rs`, the turning
//! of an outcome into a result `assemble.rs`.
use std::sync::atomic::AtomicBool;
use std::time::Instant;

mod assemble;
mod global;
mod mission;
mod progress;
mod result;
mod settings;
mod solve;
mod views;
mod wgs84;

use crate::scenario::{Scenario, ScenarioError};
use settings::Layers;
use solve::solve;

pub use crate::scenario::{SolverSettings, Strategy};
pub use assemble::DENSE_CHECK_POINTS;
pub use progress::Progress;
pub use result::{
    Alternative, BestSoFar, CandidateInfo, CandidateSource, ContinuousPath, Failure, FailureCode,
    Leg, LowerBoundKind, ObstacleReport, PlanResult, PlanStats, PlanStatus, TrajectoryPoint,
};
pub use settings::Settings;

/// Plan a scenario. `Err` only for an invalid scenario (checked before solving); a solver
/// failure is a [`PlanResult`] with status `failed`. `progress` is called after every BVP solve;
/// `cancel` is polled between solves and inside Newton.
pub fn plan(
    scenario: &Scenario,
    progress: &mut dyn FnMut(&Progress),
    cancel: &AtomicBool,
) -> Result<PlanResult, ScenarioError> {
    plan_inner(scenario, progress, cancel, false).map(|(r, _)| r)
}

/// [`plan`], also returning the continuous trajectory when a BVP solution was assembled into
/// the result (succeeded, or failed on its clearance or sign of `tf`).
/// A mission (`waypoints`) has no single continuous trajectory: `None` (see [`plan_legs`]).
pub fn plan_continuous(
    scenario: &Scenario,
    progress: &mut dyn FnMut(&Progress),
    cancel: &AtomicBool,
) -> Result<(PlanResult, Option<ContinuousPath>), ScenarioError> {
    let (result, mut paths) = plan_inner(scenario, progress, cancel, true)?;
    let one = if scenario.waypoints.is_empty() {
        paths.pop()
    } else {
        None
    };
    Ok((result, one))
}

/// [`plan`], also returning the continuous trajectory of each leg (one leg without
/// `waypoints`): of every leg when the mission succeeded, else as [`plan_continuous`].
pub fn plan_legs(
    scenario: &Scenario,
    progress: &mut dyn FnMut(&Progress),
    cancel: &AtomicBool,
) -> Result<(PlanResult, Vec<ContinuousPath>), ScenarioError> {
    plan_inner(scenario, progress, cancel, true)
}

fn plan_inner(
    scenario: &Scenario,
    progress: &mut dyn FnMut(&Progress),
    cancel: &AtomicBool,
    want_path: bool,
) -> Result<(PlanResult, Vec<ContinuousPath>), ScenarioError> {
    let as_given = scenario;
    let (expanded, geofences) = scenario.expanded()?;
    let wgs84_origin = (scenario.frame == crate::scenario::InputFrame::Wgs84)
        .then_some(expanded.origin)
        .flatten();
    let scenario = expanded.as_ref();
    scenario.validate_fitted(&geofences)?;
    let started = Instant::now();
    let layers = Layers::of(&scenario.solver);
    let (mut result, mut paths) = if scenario.waypoints.is_empty() {
        let (r, path) = solve(scenario, &layers, progress, cancel);
        (r, path.into_iter().collect())
    } else {
        mission::plan(scenario, &as_given.stops(), &layers, progress, cancel)
    };
    if !want_path {
        paths.clear();
    }
    if !geofences.is_empty() {
        result.geofences = Some(geofences);
    }
    result.metadata = scenario.metadata.clone();
    if let Some(origin) = &wgs84_origin {
        wgs84::to_wgs84(origin, &mut result);
    }
    result.stats.wall_time_ms = started.elapsed().as_secs_f64() * 1e3;
    Ok((result, paths))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_request_metadata_is_echoed_in_the_result() {
        let text = r#"{"start":[0,0],"goal":[10,0],"speed":1,"metadata":{"vehicle":"uav-7"}}"#;
        let sc = Scenario::from_json(text).unwrap();
        let r = plan(&sc, &mut |_| {}, &AtomicBool::new(false)).unwrap();
        assert_eq!(r.status, PlanStatus::Succeeded);
        assert_eq!(r.metadata.as_ref().unwrap()["vehicle"], "uav-7");
    }
}
