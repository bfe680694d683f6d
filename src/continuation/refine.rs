//! k-refinement (beyond the paper) and the certified clearance it keeps `≥ 0`.
use crate::bvp::{Solution, Statistics, Status};
use crate::model::clearance::PathPolynomials;
use crate::model::Model;

use super::context::Context;
use super::outcome::Totals;
use super::parameters::Parameters;
use super::runner::Runner;

/// Certified lower bound of `min_i min g_i` of the obstacles as given over the continuous
/// dense output of `sol` (see [`crate::model::clearance`]).
///
/// The obstacles go in order of their [`Quadric::clearance_floor`](crate::model::obstacle::Quadric),
/// and one whose floor is above the least value found so far is skipped: its own value is
/// at least its floor, so it cannot lower the minimum (the same minimum, found sooner).
pub fn certified_clearance(model: &Model, sol: &Solution) -> f64 {
    let path = PathPolynomials::new(sol, model.d);
    let mut order: Vec<(f64, usize)> = model
        .original
        .iter()
        .enumerate()
        .map(|(i, q)| (q.clearance_floor(&path), i))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut least = f64::INFINITY;
    for (floor, i) in order {
        if floor > least {
            continue;
        }
        least = least.min(model.original[i].certified_clearance(&path).lower);
    }
    least
}

/// k-refinement (beyond the paper): from a converged solution of the full-size problem, lower
/// every `k_i` toward [`super::Settings::k_floor`] (dividing by 4 each time, by less when a step
/// fails) while the BVP converges and the dense clearance against the obstacles as given stays
/// `≥ 0`, so that the flight time approaches the true minimum. Returns the best solution found
/// (possibly the input), its parameters, the work totals and the statistics of the last solve.
pub fn refine_k(
    cx: &mut Context,
    solution: Solution,
    parameters: Parameters,
) -> (Solution, Parameters, Totals, Statistics) {
    let (model, floor) = (cx.model, cx.settings.k_floor);
    let mut runner = Runner::new(cx.reborrow(), None, solution, parameters, true);
    let mut factor: f64 = 0.25;
    while factor < 0.99 && !runner.cx.cancelled() {
        let current = runner.current_params.clone();
        if current.k.iter().all(|&k| k <= floor * (1.0 + 1e-12)) {
            break;
        }
        let target = Parameters {
            sigma: current.sigma.clone(),
            k: current.k.iter().map(|&k| (k * factor).max(floor)).collect(),
        };
        let before = (runner.current.clone(), current);
        let ok = runner.solve_once(&target, 0, None, runner.cx.bvp) == Status::Converged
            && certified_clearance(model, &runner.current) >= 0.0;
        if !ok {
            // Back to the last feasible solution and take a gentler step.
            runner.current = before.0;
            runner.current_params = before.1;
            factor = factor.sqrt();
        }
    }
    (
        runner.current,
        runner.current_params,
        runner.totals,
        runner.last,
    )
}
