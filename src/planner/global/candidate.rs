//! A candidate of `global`: one local minimum with where it came from, and what every
//! candidate source shares (its flight time, its certification, the obstacles it comes near
//! that were left out of the penalty, an outcome from a seeded solve).
use crate::bvp::{Solution, Statistics};
use crate::continuation::{self, Parameters, Totals};
use crate::model::clearance::PathPolynomials;
use crate::model::Model;
use crate::planner::{CandidateInfo, CandidateSource};

/// A pruned obstacle whose certified `min g` on a solution falls below this is put back into
/// the penalty and the solve repeated (never only checked).
const G_READD: f64 = 1.5;
/// One local minimum found by `global`.
pub struct Candidate {
    pub outcome: continuation::Outcome,
    /// Where it comes from (its `sides`: homotopy signature of the seed in the planar case,
    /// empty otherwise).
    pub info: CandidateInfo,
}

pub(super) fn info(source: CandidateSource, index: usize, sides: Vec<i8>) -> CandidateInfo {
    CandidateInfo {
        source,
        index,
        sides,
    }
}

/// The obstacles absent from `params` (left out of the penalty) that `sol` comes near:
/// certified `min g < G_READD`.
pub(super) fn approached(model: &Model, sol: &Solution, params: &Parameters) -> Vec<usize> {
    if params.sigma.iter().all(Option::is_some) {
        return Vec::new();
    }
    let path = PathPolynomials::new(sol, model.d);
    (0..model.obstacles.len())
        .filter(|&i| {
            params.sigma[i].is_none() && {
                // A floor at or above G_READD puts the certified bound there too (skipped).
                let q = &model.obstacles[i];
                let far = q.clearance_floor(&path) >= G_READD;
                !far && {
                    // NaN (a non-finite path) counts as near.
                    let g = q.certified_clearance(&path).lower;
                    g.is_nan() || g < G_READD
                }
            }
        })
        .collect()
}

/// Whether the outcome has a solution certified clear of every obstacle of `model`.
pub(super) fn certified(model: &Model, o: &continuation::Outcome) -> bool {
    o.solution
        .as_ref()
        .is_some_and(|s| continuation::certified_clearance(model, s) >= 0.0)
}

pub(super) fn tf_of(o: &continuation::Outcome) -> f64 {
    o.solution.as_ref().map_or(f64::INFINITY, Model::tf)
}

pub(super) fn outcome(
    model: &Model,
    sol: Solution,
    parameters: Parameters,
    last: Statistics,
    totals: Totals,
) -> continuation::Outcome {
    continuation::Outcome {
        failure: None,
        solution: Some(sol),
        parameters,
        n_steps: vec![0; model.obstacles.len()],
        last,
        totals,
    }
}
