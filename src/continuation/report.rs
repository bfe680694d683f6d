//! What the continuation tells its observer after every BVP solve.
use crate::bvp::{Solution, Statistics, Status};

use super::parameters::Parameters;
use super::settings::Growth;

/// What the continuation tells its observer after every BVP solve.
#[derive(Debug)]
pub struct StepReport<'a> {
    /// How the obstacles grow; `None` for a solve outside a continuation run ([`super::refine_k`],
    /// [`super::solve_from_guess`]).
    pub growth: Option<Growth>,
    /// Obstacle being grown (sequential), input index.
    pub obstacle: Option<usize>,
    /// Continuation step `n`.
    pub step: u32,
    /// Current `N_i`.
    pub n_steps: &'a [u32],
    /// Parameters of the problem just solved.
    pub parameters: &'a Parameters,
    /// BVP solves so far (this one included).
    pub bvp_solves: usize,
    /// How this BVP solve ended.
    pub status: Status,
    /// Statistics of this BVP solve.
    pub stats: &'a Statistics,
    /// `min_i min_j (q_i(x_j) − σ_i)` over the present obstacles at the mesh points.
    pub min_clearance: f64,
    /// The solution of this solve (the last iterate if it did not converge).
    pub solution: &'a Solution,
    /// Seconds since the continuation started.
    pub elapsed_s: f64,
}
