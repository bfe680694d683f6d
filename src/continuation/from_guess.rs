//! One problem solved from an arbitrary guess (e.g. a geometric path), with the continuation's
//! safety net.
use crate::bvp::{Guess, Solution, Statistics, Status};

use super::context::Context;
use super::outcome::Totals;
use super::parameters::Parameters;
use super::runner::{solution_from_guess, Runner};

/// Solve the problem with `parameters` from an arbitrary guess (e.g. a geometric path), then,
/// if it converged, apply the same bisection safety net as the continuation from there on.
/// Returns the converged solution with the statistics of its last solve and the totals.
pub fn solve_from_guess(
    cx: &mut Context,
    guess: Guess,
    parameters: &Parameters,
) -> Option<(Solution, Statistics, Totals)> {
    let current = solution_from_guess(&parameters.problem(cx.model), guess);
    let mut runner = Runner::new(cx.reborrow(), None, current, parameters.clone(), false);
    if runner.solve_once(parameters, 0, None, runner.cx.bvp) == Status::Converged {
        Some((runner.current, runner.last, runner.totals))
    } else {
        None
    }
}
