//! The progress report of a plan, sent after every BVP solve.
use serde::{Deserialize, Serialize};

use crate::continuation::{Growth, StepReport};
use crate::model::Model;

use super::Strategy;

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
    /// With `waypoints`: the leg being solved (then `bvp_solve` counts the mission's solves,
    /// and `flight_time`, `path` and `elapsed_ms` are the leg's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leg: Option<usize>,
}

/// The progress of a solve of the plan with `strategy` (a solve of a continuation run reports
/// that run's strategy).
pub(super) fn progress_of(model: &Model, strategy: Strategy, r: &StepReport) -> Progress {
    let d = model.d;
    let sol = r.solution;
    let (mut x, mut hint) = ([0.0; 3], 0);
    let path = (0..64)
        .map(|j| {
            sol.eval_first_from(j as f64 / 63.0, d, &mut hint, &mut x);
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
        leg: None,
    }
}
