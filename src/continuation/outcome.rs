//! How a continuation ends: its failure (kind, step, obstacle), its work totals, its outcome.
use crate::bvp::{Solution, Statistics, Status};

use super::parameters::Parameters;

/// Why the continuation stopped without a solution.
#[derive(Clone, Debug, PartialEq)]
pub enum FailureKind {
    /// A BVP did not converge (after the bisection retries).
    Bvp(Status),
    /// `N_i` exceeded `max_steps`.
    StepLimit,
    /// The cancellation flag was raised.
    Cancelled,
}

/// Where and why the continuation failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// Why it failed.
    pub kind: FailureKind,
    /// Step `n` at which it failed.
    pub step: u32,
    /// Obstacle concerned (sequential: the one being grown; step limit: the one whose `N_i` ran out).
    pub obstacle: Option<usize>,
}

/// Work totals over a continuation: the BVP solves' [`Statistics`] summed, with the number
/// of solves and of retries.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Totals {
    /// BVP solves.
    pub bvp_solves: usize,
    /// Retries through intermediate problems (beyond the paper).
    pub bisections: usize,
    /// The statistics of every BVP solve, summed.
    pub work: Statistics,
}

impl Totals {
    /// Count one BVP solve.
    pub fn add(&mut self, s: &Statistics) {
        self.bvp_solves += 1;
        self.work += s;
    }
}

impl std::ops::AddAssign<&Totals> for Totals {
    /// Add another run's totals.
    fn add_assign(&mut self, t: &Totals) {
        self.bvp_solves += t.bvp_solves;
        self.bisections += t.bisections;
        self.work += &t.work;
    }
}

/// The result of a continuation run.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// `None` when every problem was solved.
    pub failure: Option<Failure>,
    /// The last converged solution (of the final problem when `failure` is `None`).
    pub solution: Option<Solution>,
    /// Parameters of `solution`'s problem.
    pub parameters: Parameters,
    /// Final `N_i`.
    pub n_steps: Vec<u32>,
    /// Statistics of the last BVP solve.
    pub last: Statistics,
    /// Work totals of the run.
    pub totals: Totals,
}
