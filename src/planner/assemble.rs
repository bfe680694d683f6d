//! A continuation outcome turned into a [`PlanResult`]: the certified clearances, the
//! feasibility verdict, the sampled trajectory with its controls, the statistics.
use crate::bvp::{Solution, Statistics};
use crate::continuation::{self, FailureKind};
use crate::model::clearance::PathPolynomials;
use crate::model::Model;
use crate::scenario::Scenario;

use super::global::Candidate;
use super::{
    Alternative, Failure, FailureCode, ObstacleReport, PlanResult, PlanStats, PlanStatus, Strategy,
    TrajectoryPoint,
};

/// Number of points of the dense resampling that measures the path length.
pub const DENSE_CHECK_POINTS: usize = 4000;

fn polyline_length(t: &[TrajectoryPoint]) -> f64 {
    t.windows(2)
        .map(|w| {
            w[0].position
                .iter()
                .zip(&w[1].position)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        })
        .sum()
}

/// The result when strategy `global` found no feasible candidate (`k_i = initial_k`).
pub(super) fn no_candidate(
    scenario: &Scenario,
    strategy: Strategy,
    model: &Model,
    initial_k: f64,
) -> PlanResult {
    let mut r = assemble(
        scenario,
        strategy,
        model,
        &continuation::Outcome {
            failure: None,
            solution: None,
            parameters: continuation::Parameters {
                sigma: vec![None; model.obstacles.len()],
                k: vec![initial_k; model.obstacles.len()],
            },
            n_steps: vec![0; model.obstacles.len()],
            last: Default::default(),
            totals: Default::default(),
        },
    );
    if let Some(f) = r.failure.as_mut() {
        f.reason = "strategy global: no seed (geometric homotopy candidates or paper strategies) converged to a feasible trajectory".into();
        f.continuation_step = None;
    }
    r
}

/// Dense resampling of a solution: `(s, world position, yaw, pitch)` at `m` uniform points.
fn dense_positions(model: &Model, sol: &Solution, m: usize) -> Vec<[f64; 3]> {
    let d = model.d;
    let mut hint = 0;
    (0..m)
        .map(|j| {
            let mut p = [0.0; 3];
            sol.eval_first_from(j as f64 / (m - 1) as f64, d, &mut hint, &mut p);
            p
        })
        .collect()
}

/// Yaw and pitch from the costates: `(cos θ, sin θ) ∝ −(λ1, λ2)`, `sin γ = −λ3/|λ|`.
fn controls(d: usize, lam: &[f64]) -> (f64, Option<f64>) {
    let yaw = (-lam[1]).atan2(-lam[0]);
    let pitch = (d == 3).then(|| (-lam[2]).atan2(lam[0].hypot(lam[1])));
    (yaw, pitch)
}

/// The result of a continuation outcome: failed with its failure, or with its solution's
/// certified clearances, flight time and length, succeeded when it is feasible.
pub(super) fn assemble(
    scenario: &Scenario,
    strategy: Strategy,
    model: &Model,
    outcome: &continuation::Outcome,
) -> PlanResult {
    let mut result = unsolved(scenario, strategy, model.d, outcome);
    if let Some(f) = &outcome.failure {
        result.failure = Some(failure_of(f));
        return result;
    }
    let Some(sol) = &outcome.solution else {
        result.failure = Some(Failure {
            code: FailureCode::BvpFailed,
            reason: "no BVP of the continuation converged".into(),
            continuation_step: Some(0),
            obstacle: None,
            leg: None,
        });
        return result;
    };
    let tf = Model::tf(sol);
    let worst = certify(model, sol, &mut result.obstacles);
    result.flight_time = Some(model.frame.time_to_world(tf));
    result.path_length = Some(dense_length(model, sol));
    result.left_wind_grid = model.wind.as_ref().filter(|w| !w.is_uniform()).map(|w| {
        dense_positions(model, sol, DENSE_CHECK_POINTS)
            .iter()
            .any(|p| w.outside(p))
    });
    if tf <= 0.0 {
        result.failure = Some(Failure {
            code: FailureCode::MirrorSolution,
            reason: format!("the BVP converged to the mirror solution (tf = {tf} ≤ 0)"),
            continuation_step: None,
            obstacle: None,
            leg: None,
        });
        return result;
    }
    if let Some((i, c)) = worst {
        result.failure = Some(Failure {
            code: FailureCode::Infeasible,
            reason: format!(
                "the converged path enters obstacle {i} (certified min g ≥ {c:.3e} is below 0 on the continuous path)"
            ),
            continuation_step: None,
            obstacle: Some(i),
            leg: None,
        });
        return result;
    }
    result.trajectory = trajectory_of(model, sol, scenario.sample_count(), scenario.wind.is_some());
    result.status = PlanStatus::Succeeded;
    result
}

/// A failed result with the outcome's `N_i`, `k_i` and statistics, and no route yet.
fn unsolved(
    scenario: &Scenario,
    strategy: Strategy,
    d: usize,
    outcome: &continuation::Outcome,
) -> PlanResult {
    PlanResult {
        strategy,
        dimension: d,
        obstacles: outcome
            .n_steps
            .iter()
            .zip(&outcome.parameters.k)
            .map(|(&n, &k)| ObstacleReport {
                n,
                k,
                clearance: None,
            })
            .collect(),
        stats: stats_of(outcome),
        ..PlanResult::unsolved(scenario)
    }
}

/// The statistics of an outcome (the wall time is set by the planner at the end).
fn stats_of(outcome: &continuation::Outcome) -> PlanStats {
    PlanStats {
        mesh_points: outcome.last.mesh_points,
        ode_evals: outcome.last.ode_evals,
        bc_evals: outcome.last.bc_evals,
        newton_iterations: outcome.totals.work.newton_iterations,
        bvp_solves: outcome.totals.bvp_solves,
        wall_time_ms: 0.0,
        // Only the counters the JSON carries, so that a result equals its JSON round trip.
        totals: Statistics {
            mesh_points: 0,
            correction_iterations: 0,
            wall_time_s: 0.0,
            ..outcome.totals.work.clone()
        },
    }
}

/// Certified clearance of the continuous dense output against the obstacles as given, into
/// `reports`; the worst obstacle whose clearance is negative (or NaN), if any.
fn certify(model: &Model, sol: &Solution, reports: &mut [ObstacleReport]) -> Option<(usize, f64)> {
    let path = PathPolynomials::new(sol, model.d);
    let mut worst: Option<(usize, f64)> = None;
    for (i, q) in model.original.iter().enumerate() {
        let c = q.certified_clearance(&path).lower;
        reports[i].clearance = Some(c);
        if (c.is_nan() || c < 0.0) && worst.is_none_or(|(_, w)| c < w) {
            worst = Some((i, c));
        }
    }
    worst
}

/// Path length (scenario units) of a solution, on its dense resampling.
fn dense_length(model: &Model, sol: &Solution) -> f64 {
    let d = model.d;
    let dense = dense_positions(model, sol, DENSE_CHECK_POINTS.max(20 * sol.mesh.len()));
    dense
        .windows(2)
        .map(|w| {
            let (a, b) = (
                model.frame.to_world_point(&w[0]),
                model.frame.to_world_point(&w[1]),
            );
            (0..d)
                .map(|i| (a[i] - b[i]) * (a[i] - b[i]))
                .sum::<f64>()
                .sqrt()
        })
        .sum()
}

/// The other local minima of `global` as a result's alternatives (`m` samples each).
pub(super) fn alternatives_of(
    model: &Model,
    candidates: &[Candidate],
    m: usize,
    windy: bool,
) -> Vec<Alternative> {
    candidates
        .iter()
        .filter_map(|c| {
            let sol = c.outcome.solution.as_ref()?;
            let tf = Model::tf(sol);
            let trajectory = trajectory_of(model, sol, m, windy);
            Some(Alternative {
                flight_time: model.frame.time_to_world(tf),
                path_length: polyline_length(&trajectory),
                sides: c.info.sides.clone(),
                trajectory,
            })
        })
        .collect()
}

/// `m` samples uniform in time of a solution, in scenario units, with the controls (and,
/// `windy`, the heading, course, ground speed and wind).
pub(super) fn trajectory_of(
    model: &Model,
    sol: &Solution,
    m: usize,
    windy: bool,
) -> Vec<TrajectoryPoint> {
    let l = model.layout();
    let tf = Model::tf(sol);
    let (mut y, mut hint) = (vec![0.0; sol.n], 0);
    (0..m)
        .map(|j| {
            let s = j as f64 / (m - 1) as f64;
            sol.eval_first_from(s, sol.n, &mut hint, &mut y);
            let (yaw, pitch) = controls(l.dim, l.costate(&y));
            let mut p = TrajectoryPoint {
                t: model.frame.time_to_world(s * tf),
                position: model.frame.to_world(l.pos(&y)),
                yaw,
                pitch,
                heading: None,
                course: None,
                ground_speed: None,
                wind: None,
                local_position: None,
            };
            if windy {
                add_wind(model, &y, &mut p);
            }
            p
        })
        .collect()
}

/// A sample's heading (= yaw), course, ground speed and wind (scenario units).
fn add_wind(model: &Model, y: &[f64], p: &mut TrajectoryPoint) {
    let l = model.layout();
    let (d, v) = (l.dim, model.frame.speed);
    let w = model
        .wind
        .as_ref()
        .map_or([0.0; 3], |w| w.velocity(l.pos(y)));
    let lam = l.costate(y);
    let ln = lam.iter().map(|a| a * a).sum::<f64>().sqrt();
    let ground: Vec<f64> = (0..d).map(|a| v * (-lam[a] / ln + w[a])).collect();
    p.heading = Some(p.yaw);
    p.course = Some(ground[1].atan2(ground[0]));
    p.ground_speed = Some(ground.iter().map(|g| g * g).sum::<f64>().sqrt());
    p.wind = Some((0..d).map(|a| v * w[a]).collect());
}

fn failure_of(f: &continuation::Failure) -> Failure {
    let at = match f.obstacle {
        Some(i) => format!("continuation step {} of obstacle {i}", f.step),
        None => format!("continuation step {}", f.step),
    };
    let (code, reason) = match &f.kind {
        FailureKind::Bvp(status) => (
            FailureCode::BvpFailed,
            format!(
                "the BVP did not converge at {at} ({})",
                serde_json::to_value(status)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_owned))
                    .unwrap_or_default()
            ),
        ),
        FailureKind::StepLimit => (
            FailureCode::StepLimit,
            format!("N exceeded solver.max_steps at {at}"),
        ),
        FailureKind::Cancelled => (FailureCode::Cancelled, format!("cancelled at {at}")),
    };
    Failure {
        code,
        reason,
        continuation_step: Some(f.step),
        obstacle: f.obstacle,
        leg: None,
    }
}
