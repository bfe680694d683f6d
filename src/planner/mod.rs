//! Scenario in, [`PlanResult`] out: the library's public entry point.
//!
//! INTERFACE CONTRACT (used by `http`, `render`, the CLI; keep these names):
//! [`SolverSettings`], [`Strategy`], [`PlanResult`], [`PlanStatus`], [`TrajectoryPoint`],
//! [`ObstacleReport`], [`PlanStats`], [`Failure`], [`FailureCode`], [`Progress`], [`plan`].
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::bvp::{Solution, Statistics};
use crate::continuation::{self, Context, FailureKind, Growth, StepReport};
use crate::geofence::FittedGeofence;
use crate::model::clearance::{Clearance, PathPolynomials};
use crate::model::Model;

mod global;
mod settings;
mod views;

use crate::scenario::{Scenario, ScenarioError};
use settings::Layers;

pub use crate::scenario::{SolverSettings, Strategy};
pub use settings::{Settings, SettingsError};

/// Outcome of a plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlanStatus {
    /// A feasible trajectory was found.
    Succeeded,
    /// No feasible trajectory; see `failure`.
    Failed,
}

/// One trajectory sample (uniform in time).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// Time since start, in the scenario's time unit.
    pub t: f64,
    /// Position, in the scenario's length unit.
    pub position: Vec<f64>,
    /// Yaw θ (rad, in [-π, π]) from the costates: `(cos θ, sin θ) = −(λ1, λ2)/|(λ1, λ2)|`.
    pub yaw: f64,
    /// Pitch γ (rad, 3D only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch: Option<f64>,
    /// With `"frame": "wgs84"` (then `position` is `[lon, lat(, alt)]`): the position in the
    /// local east-north-up frame at the origin, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub local_position: Option<Vec<f64>>,
}

impl TrajectoryPoint {
    /// The position in the planning (local) frame, whatever the request's frame.
    pub fn local(&self) -> &[f64] {
        self.local_position.as_deref().unwrap_or(&self.position)
    }
}

/// Per-obstacle report, in input order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObstacleReport {
    /// Final number of continuation steps `N_i`.
    #[serde(rename = "N")]
    pub n: u32,
    /// Final penalty weight `k_i`; `0` when the obstacle was left out of the penalty (strategy
    /// `global`: no candidate route comes near it; its clearance is still certified).
    pub k: f64,
    /// Certified lower bound of `min g_i` over the continuous trajectory (the dense output), within
    /// 1e-6 · max(1, |g|) of the true minimum; < 0 means the path may enter the obstacle (never a
    /// success). `null` when no solution was computed.
    pub clearance: Option<f64>,
}

/// The JSON of [`PlanStats::totals`] (schema `WorkTotals`): the counters of [`Statistics`]
/// that a plan reports summed over its BVP solves.
mod work_totals {
    use super::Statistics;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    struct Wire {
        ode_evals: usize,
        jacobian_evals: usize,
        bc_evals: usize,
        newton_iterations: usize,
        factorizations: usize,
        mesh_changes: usize,
    }

    pub fn serialize<S: Serializer>(s: &Statistics, ser: S) -> Result<S::Ok, S::Error> {
        Wire {
            ode_evals: s.ode_evals,
            jacobian_evals: s.jacobian_evals,
            bc_evals: s.bc_evals,
            newton_iterations: s.newton_iterations,
            factorizations: s.factorizations,
            mesh_changes: s.mesh_changes,
        }
        .serialize(ser)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(de: D) -> Result<Statistics, D::Error> {
        let w = Wire::deserialize(de)?;
        Ok(Statistics {
            ode_evals: w.ode_evals,
            jacobian_evals: w.jacobian_evals,
            bc_evals: w.bc_evals,
            newton_iterations: w.newton_iterations,
            factorizations: w.factorizations,
            mesh_changes: w.mesh_changes,
            ..Statistics::default()
        })
    }
}

/// Solver statistics: mesh and evaluations of the last BVP (as the paper's Table 2), totals alongside.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanStats {
    /// Points of the final mesh of the last BVP.
    pub mesh_points: usize,
    /// ODE evaluations (per point) of the last BVP.
    pub ode_evals: usize,
    /// BC evaluations of the last BVP.
    pub bc_evals: usize,
    /// Newton iterations over the whole continuation.
    pub newton_iterations: usize,
    /// BVP solves over the whole continuation.
    pub bvp_solves: usize,
    /// Wall time of the whole plan, milliseconds (the solver's own measurement).
    pub wall_time_ms: f64,
    /// Totals over the whole continuation (in the JSON: the evaluation, iteration,
    /// factorisation and mesh-change counts).
    #[serde(with = "work_totals")]
    pub totals: Statistics,
}

/// Machine-readable failure kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureCode {
    /// A BVP of the continuation did not converge.
    BvpFailed,
    /// The continuation needed more than `max_steps` steps for an obstacle.
    StepLimit,
    /// The converged path enters an obstacle on the dense check.
    Infeasible,
    /// The solver converged to the mirror solution (tf ≤ 0).
    MirrorSolution,
    /// Cancelled by the caller.
    Cancelled,
    /// Stopped by a time limit.
    Timeout,
    /// A bug: a panic inside the solver.
    Internal,
    /// The service lost the job's worker (its replica died) more often than it may retry.
    WorkerLost,
}

/// Why and where a plan failed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// What kind of failure.
    pub code: FailureCode,
    /// Human-readable reason.
    pub reason: String,
    /// Continuation step `n` at which it failed, if any.
    pub continuation_step: Option<u32>,
    /// Obstacle (input index) concerned, if any.
    pub obstacle: Option<usize>,
}

/// The result of a plan (the CLI's `--json` output and the API's result).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanResult {
    /// The scenario's `name`, echoed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Whether a feasible trajectory was found.
    pub status: PlanStatus,
    /// Minimum flight time found (scenario time unit); present when a BVP converged.
    pub flight_time: Option<f64>,
    /// Length of the path (scenario length unit).
    pub path_length: Option<f64>,
    /// The strategy used.
    pub strategy: Strategy,
    /// Space dimension, 2 or 3.
    pub dimension: usize,
    /// `samples` points uniform in time (empty on failure).
    pub trajectory: Vec<TrajectoryPoint>,
    /// Per obstacle, in input order: `N_i`, `k_i`, clearance.
    pub obstacles: Vec<ObstacleReport>,
    /// Solver statistics.
    pub stats: PlanStats,
    /// Why and where it failed (status `failed` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<Failure>,
    /// Shortest obstacle-free path length / speed (2D and cylinder-only 3D).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower_bound: Option<f64>,
    /// `max(0, flight_time / lower_bound − 1)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimality_gap: Option<f64>,
    /// How each geofence of the request was fitted (its obstacle index, shape, inflation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geofences: Option<Vec<FittedGeofence>>,
    /// Other local minima found by `global` (one per homotopy class), on request.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alternatives: Option<Vec<Alternative>>,
    /// On a result stopped before its search completed (cancel, time limit, shutdown): the
    /// best feasible route found until then. The result itself is `failed`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub best_so_far: Option<Box<BestSoFar>>,
    /// The request's `metadata`, echoed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metadata: Option<serde_json::Map<String, serde_json::Value>>,
    /// Which candidate the result is (with strategy `global`, the one that won); present when
    /// a solution was assembled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub candidate: Option<CandidateInfo>,
}

/// The best feasible route of a search that was stopped early: certified clear of every
/// obstacle, but not the search's answer (a completed search may find a faster one).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BestSoFar {
    /// Its flight time (scenario units).
    pub flight_time: f64,
    /// Its path length (scenario units).
    pub path_length: f64,
    /// Its samples, as a result's trajectory.
    pub trajectory: Vec<TrajectoryPoint>,
    /// Per obstacle, as a result's (certified clearances).
    pub obstacles: Vec<ObstacleReport>,
}

impl PlanResult {
    /// Turn a succeeded result into a failed one with this failure, its route kept as
    /// [`PlanResult::best_so_far`] (the top-level route fields are cleared: no success to read).
    pub fn stop_short(&mut self, failure: Failure) {
        if self.status == PlanStatus::Succeeded {
            self.best_so_far = Some(Box::new(BestSoFar {
                flight_time: self.flight_time.take().unwrap_or(f64::NAN),
                path_length: self.path_length.take().unwrap_or(f64::NAN),
                trajectory: std::mem::take(&mut self.trajectory),
                obstacles: self.obstacles.clone(),
            }));
            self.alternatives = None;
            self.optimality_gap = None;
        }
        self.status = PlanStatus::Failed;
        self.failure = Some(failure);
    }
}

/// Where a result's trajectory comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CandidateSource {
    /// `global`, planar case: seeded by the shortest path of a homotopy class.
    Homotopy,
    /// `global`, 3D with ellipsoids: seeded by a route of the 3D roadmap.
    Roadmap,
    /// The paper's second strategy (run by `global` as a fallback, or asked for).
    Sequential,
    /// The paper's first strategy (run by `global` as a fallback, or asked for).
    Simultaneous,
}

/// Which candidate a result is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CandidateInfo {
    /// Where the seed came from.
    pub source: CandidateSource,
    /// Rank of the seed among those of its source: homotopy class (0 = the class of the
    /// exact shortest path, then by increasing geometric length), roadmap route (0 = the
    /// shortest route); 0 for the paper's strategies.
    pub index: usize,
    /// Homotopy signature of the seed (source `homotopy`; empty otherwise): per obstacle +1
    /// passes it on the left, −1 on the right, 0 not between start and goal.
    pub sides: Vec<i8>,
}

/// A local minimum in another homotopy class.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Alternative {
    /// Flight time (scenario time unit).
    pub flight_time: f64,
    /// Path length (scenario length unit).
    pub path_length: f64,
    /// Per obstacle: +1 passes it on the left, −1 on the right (seen from start to goal).
    pub sides: Vec<i8>,
    /// The trajectory, as in [`PlanResult::trajectory`].
    pub trajectory: Vec<TrajectoryPoint>,
}

/// Reported after every BVP solve of the continuation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Strategy of the continuation.
    pub strategy: Strategy,
    /// Index (input order) of the obstacle being grown (sequential), `None` for simultaneous.
    pub obstacle: Option<usize>,
    /// Continuation step `n`.
    pub step: u32,
    /// Current `N_i` per obstacle.
    #[serde(rename = "N")]
    pub n: Vec<u32>,
    /// Current `k_i` per obstacle.
    pub k: Vec<f64>,
    /// Current size factor of each obstacle, `sqrt(n_i / N_i)` in [0, 1] (1 = full size).
    pub scale: Vec<f64>,
    /// BVP solves so far.
    pub bvp_solve: usize,
    /// Whether this BVP converged.
    pub converged: bool,
    /// Points of this solve's final mesh.
    pub mesh_points: usize,
    /// Newton iterations of this solve.
    pub newton_iterations: usize,
    /// `min_i min_j g_i` of the current (partially grown) obstacles on the mesh of this solve.
    pub min_clearance: f64,
    /// Flight time of this solve (scenario units).
    pub flight_time: f64,
    /// Milliseconds since this continuation run started (`StepReport::elapsed_s`).
    pub elapsed_ms: f64,
    /// A coarse picture of the current path (≤ 64 points, scenario units).
    pub path: Vec<Vec<f64>>,
}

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

/// The continuous trajectory behind a result: the dense output of the BVP solution whose
/// samples the result lists (what its certified clearances are about).
#[derive(Clone, Debug)]
pub struct ContinuousPath {
    model: Model,
    solution: Solution,
}

impl ContinuousPath {
    /// Flight time, scenario units.
    pub fn flight_time(&self) -> f64 {
        let sol = &self.solution;
        self.model.frame.time_to_world(Model::tf(sol))
    }

    /// Certified bracket of `min g` of each obstacle as given (input order) over this path.
    pub fn clearances(&self) -> Vec<Clearance> {
        let path = PathPolynomials::new(&self.solution, self.model.d);
        self.model
            .original
            .iter()
            .map(|q| q.certified_clearance(&path))
            .collect()
    }

    /// Position (scenario units) at the fraction `s ∈ [0, 1]` of the flight time.
    pub fn position(&self, s: f64) -> [f64; 3] {
        let mut x = [0.0; 3];
        self.solution.eval_first(s, self.model.d, &mut x);
        self.model.frame.to_world_point(&x)
    }
}

/// [`plan`], also returning the continuous trajectory when a BVP solution was assembled into
/// the result (succeeded, or failed on its clearance or sign of `tf`).
pub fn plan_continuous(
    scenario: &Scenario,
    progress: &mut dyn FnMut(&Progress),
    cancel: &AtomicBool,
) -> Result<(PlanResult, Option<ContinuousPath>), ScenarioError> {
    plan_inner(scenario, progress, cancel, true)
}

fn plan_inner(
    scenario: &Scenario,
    progress: &mut dyn FnMut(&Progress),
    cancel: &AtomicBool,
    want_path: bool,
) -> Result<(PlanResult, Option<ContinuousPath>), ScenarioError> {
    let (expanded, geofences) = scenario.expanded()?;
    let wgs84_origin = (scenario.frame == crate::wgs84::InputFrame::Wgs84)
        .then_some(expanded.origin)
        .flatten();
    let scenario = expanded.as_ref();
    scenario.validate()?;
    let started = Instant::now();
    let layers = Layers::of(&scenario.solver)?;
    let settings = &layers.planner;
    let strategy = settings.strategy;
    let model = Model::new(
        &scenario.start,
        &scenario.goal,
        scenario.speed,
        &scenario.obstacles,
        layers.center_offset,
    );
    let mut observer = |r: &StepReport| progress(&progress_of(&model, strategy, r));
    let cx = &mut Context {
        model: &model,
        settings: &layers.continuation,
        bvp: &layers.bvp,
        cancel,
        observer: &mut observer,
    };
    let mut alternatives = Vec::new();
    let growth = match strategy {
        Strategy::Simultaneous => Growth::Simultaneous,
        _ => Growth::Sequential,
    };
    let source = match growth {
        Growth::Simultaneous => CandidateSource::Simultaneous,
        Growth::Sequential => CandidateSource::Sequential,
    };
    let mut candidate = Some(CandidateInfo {
        source,
        index: 0,
        sides: Vec::new(),
    });
    let shortest;
    let outcome = if strategy == Strategy::Global {
        let (mut candidates, totals, bound) = global::run(settings, cx);
        shortest = bound;
        if candidates.is_empty() {
            candidate = None;
            None
        } else {
            let won = candidates.remove(0);
            candidate = Some(won.info);
            let mut best = won.outcome;
            best.totals = totals;
            alternatives = candidates;
            Some(best)
        }
    } else {
        shortest = global::shortest_length(&model);
        let o = continuation::run(cx, growth);
        Some(if o.failure.is_none() && settings.k_refinement {
            global::refine_outcome(settings, cx, o)
        } else {
            o
        })
    };
    let mut result = match &outcome {
        Some(o) => assemble(scenario, strategy, &model, o),
        None => no_candidate(scenario, strategy, &model, layers.continuation.initial_k),
    };
    if result.flight_time.is_some() {
        result.candidate = candidate;
    }
    if settings.alternatives && result.status == PlanStatus::Succeeded {
        result.alternatives = Some(
            alternatives
                .iter()
                .filter_map(|c| {
                    let sol = c.outcome.solution.as_ref()?;
                    let tf = Model::tf(sol);
                    let trajectory = trajectory_of(&model, sol, scenario.sample_count());
                    Some(Alternative {
                        flight_time: model.frame.time_to_world(tf),
                        path_length: polyline_length(&trajectory),
                        sides: c.info.sides.clone(),
                        trajectory,
                    })
                })
                .collect(),
        );
    }
    // Whatever stopped first, a failure after the cancel flag was raised is a cancellation;
    // a feasible route found before it is the best so far, not a success (the search stopped).
    if cancel.load(std::sync::atomic::Ordering::Relaxed) {
        if result.status == PlanStatus::Succeeded {
            result.stop_short(Failure {
                code: FailureCode::Cancelled,
                reason: "cancelled before the search completed; the best feasible route found so far is in best_so_far".into(),
                continuation_step: None,
                obstacle: None,
            });
        } else if let Some(f) = result.failure.as_mut() {
            if f.code != FailureCode::Cancelled {
                f.reason = format!("cancelled ({})", f.reason);
                f.code = FailureCode::Cancelled;
            }
        }
    }
    if let Some(len) = shortest {
        let bound = model.frame.time_to_world(len);
        result.lower_bound = Some(bound);
        result.optimality_gap = result
            .flight_time
            .filter(|_| result.status == PlanStatus::Succeeded)
            // The bound is exact to rounding: a flight time a hair below it is a gap of zero.
            .map(|t| (t / bound - 1.0).max(0.0));
    }
    if !geofences.is_empty() {
        result.geofences = Some(geofences);
    }
    result.metadata = scenario.metadata.clone();
    if let Some(origin) = &wgs84_origin {
        crate::wgs84::to_wgs84(origin, &mut result);
    }
    result.stats.wall_time_ms = started.elapsed().as_secs_f64() * 1e3;
    let path = outcome
        .and_then(|o| o.solution)
        .filter(|_| want_path && result.flight_time.is_some())
        .map(|solution| ContinuousPath { model, solution });
    Ok((result, path))
}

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
fn no_candidate(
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

/// Number of points of the dense resampling that measures the path length.
pub const DENSE_CHECK_POINTS: usize = 4000;

/// The progress of a solve of the plan with `strategy` (a solve of a continuation run reports
/// that run's strategy).
fn progress_of(model: &Model, strategy: Strategy, r: &StepReport) -> Progress {
    let d = model.d;
    let sol = r.solution;
    let mut x = [0.0; 3];
    let path = (0..64)
        .map(|j| {
            sol.eval_first(j as f64 / 63.0, d, &mut x);
            model.frame.to_world(&x[..d])
        })
        .collect();
    Progress {
        strategy: match r.growth {
            Some(Growth::Simultaneous) => Strategy::Simultaneous,
            Some(Growth::Sequential) => Strategy::Sequential,
            None => strategy,
        },
        obstacle: r.obstacle,
        step: r.step,
        n: r.n_steps.to_vec(),
        k: r.parameters.k.clone(),
        scale: r
            .parameters
            .sigma
            .iter()
            .map(|s| s.map_or(0.0, |s| s.max(0.0).sqrt()))
            .collect(),
        bvp_solve: r.bvp_solves,
        converged: r.status == crate::bvp::Status::Converged,
        mesh_points: r.stats.mesh_points,
        newton_iterations: r.stats.newton_iterations,
        min_clearance: r.min_clearance,
        flight_time: model.frame.time_to_world(Model::tf(sol)),
        elapsed_ms: r.elapsed_s * 1e3,
        path,
    }
}

/// Dense resampling of a solution: `(s, world position, yaw, pitch)` at `m` uniform points.
fn dense_positions(model: &Model, sol: &Solution, m: usize) -> Vec<[f64; 3]> {
    let d = model.d;
    (0..m)
        .map(|j| {
            let mut p = [0.0; 3];
            sol.eval_first(j as f64 / (m - 1) as f64, d, &mut p);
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

fn assemble(
    scenario: &Scenario,
    strategy: Strategy,
    model: &Model,
    outcome: &continuation::Outcome,
) -> PlanResult {
    let d = model.d;
    let mut result = PlanResult {
        name: scenario.name.clone(),
        status: PlanStatus::Failed,
        flight_time: None,
        path_length: None,
        strategy,
        dimension: d,
        trajectory: Vec::new(),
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
        stats: PlanStats {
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
        },
        failure: None,
        lower_bound: None,
        optimality_gap: None,
        geofences: None,
        alternatives: None,
        best_so_far: None,
        metadata: None,
        candidate: None,
    };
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
        });
        return result;
    };
    let tf = Model::tf(sol);
    // Certified clearance of the continuous dense output against the obstacles as given.
    let path = PathPolynomials::new(sol, d);
    let mut worst: Option<(usize, f64)> = None;
    for (i, q) in model.original.iter().enumerate() {
        let c = q.certified_clearance(&path).lower;
        result.obstacles[i].clearance = Some(c);
        if (c.is_nan() || c < 0.0) && worst.is_none_or(|(_, w)| c < w) {
            worst = Some((i, c));
        }
    }
    let dense = dense_positions(model, sol, DENSE_CHECK_POINTS.max(20 * sol.mesh.len()));
    let length: f64 = dense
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
        .sum();
    result.flight_time = Some(model.frame.time_to_world(tf));
    result.path_length = Some(length);
    if tf <= 0.0 {
        result.failure = Some(Failure {
            code: FailureCode::MirrorSolution,
            reason: format!("the BVP converged to the mirror solution (tf = {tf} ≤ 0)"),
            continuation_step: None,
            obstacle: None,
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
        });
        return result;
    }
    result.trajectory = trajectory_of(model, sol, scenario.sample_count());
    result.status = PlanStatus::Succeeded;
    result
}

/// `m` samples uniform in time of a solution, in scenario units, with the controls.
fn trajectory_of(model: &Model, sol: &Solution, m: usize) -> Vec<TrajectoryPoint> {
    let l = model.layout();
    let tf = Model::tf(sol);
    let mut y = vec![0.0; sol.n];
    (0..m)
        .map(|j| {
            let s = j as f64 / (m - 1) as f64;
            sol.eval(s, &mut y);
            let (yaw, pitch) = controls(l.dim, l.costate(&y));
            TrajectoryPoint {
                t: model.frame.time_to_world(s * tf),
                position: model.frame.to_world(l.pos(&y)),
                yaw,
                pitch,
                local_position: None,
            }
        })
        .collect()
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
    }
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
