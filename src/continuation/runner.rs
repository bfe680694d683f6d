//! The runner of a continuation: the current solution, the counters and the observer, one BVP
//! solve after another, a failed one retried through intermediate problems.
use std::time::Instant;

use crate::bvp::{self, Guess, Problem, Solution, Statistics, Status};
use crate::model::ocp::UavProblem;
use crate::model::Model;

use super::context::Context;
use super::outcome::{Failure, FailureKind, Totals};
use super::parameters::Parameters;
use super::report::StepReport;
use super::settings::Growth;

/// Runs a continuation: owns the current solution, the counters and the observer.
pub(super) struct Runner<'a> {
    pub(super) cx: Context<'a>,
    pub(super) growth: Option<Growth>,
    pub(super) started: Instant,
    pub(super) totals: Totals,
    pub(super) last: Statistics,
    /// Current solution and the parameters it solves.
    pub(super) current: Solution,
    pub(super) current_params: Parameters,
    /// Whether any BVP has converged yet.
    pub(super) solved_any: bool,
    /// The converged solution before `current`, with its parameters (for the secant predictor).
    pub(super) previous: Option<(Solution, Parameters)>,
    pub(super) n_steps: Vec<u32>,
    /// The BVP solver's scratch arrays, shared by all the solves of this continuation.
    pub(super) workspace: bvp::Workspace,
}

impl<'a> Runner<'a> {
    /// A runner whose current solution is `current` (solving `params` when `solved`).
    pub(super) fn new(
        cx: Context<'a>,
        growth: Option<Growth>,
        current: Solution,
        params: Parameters,
        solved: bool,
    ) -> Self {
        let n_steps = vec![cx.settings.initial_steps; cx.model.obstacles.len()];
        Self {
            cx,
            growth,
            started: Instant::now(),
            totals: Totals::default(),
            last: Statistics::default(),
            current,
            current_params: params,
            solved_any: solved,
            previous: None,
            n_steps,
            workspace: bvp::Workspace::default(),
        }
    }

    /// Solve the problem with `target` parameters from the current solution; on failure, retry
    /// through intermediate problems. On success the current solution is replaced.
    pub(super) fn solve(
        &mut self,
        target: &Parameters,
        step: u32,
        obstacle: Option<usize>,
    ) -> Result<(), Failure> {
        let fail = |kind| Failure {
            kind,
            step,
            obstacle,
        };
        let mut budget = self.cx.settings.max_bisections;
        // While a failed step can still be bisected, a failed solve gives up without refining
        // its mesh (a smaller step is the cheaper cure); the first solve and the last try get
        // the BVP settings as given.
        let full = self.cx.bvp;
        let quick = bvp::Settings {
            max_newton_halvings: 0,
            ..full.clone()
        };
        // Stack of targets still to reach; the last one is tried first.
        let mut pending = vec![target.clone()];
        while let Some(p) = pending.last().cloned() {
            if self.cx.cancelled() {
                return Err(fail(FailureKind::Cancelled));
            }
            let bvp = if budget > 0 && self.solved_any {
                &quick
            } else {
                full
            };
            let status = self.solve_once(&p, step, obstacle, bvp);
            match status {
                Status::Converged => {
                    pending.pop();
                }
                Status::Cancelled => return Err(fail(FailureKind::Cancelled)),
                other @ (Status::MeshLimit | Status::SingularJacobian | Status::NewtonFailure) => {
                    if budget == 0 {
                        return Err(fail(FailureKind::Bvp(other)));
                    }
                    budget -= 1;
                    self.totals.bisections += 1;
                    let mid = Parameters::lerp(&self.current_params, &p, 0.5);
                    pending.push(mid);
                }
            }
        }
        Ok(())
    }

    /// One BVP solve from the current solution; reports to the observer.
    pub(super) fn solve_once(
        &mut self,
        params: &Parameters,
        step: u32,
        obstacle: Option<usize>,
        bvp: &bvp::Settings,
    ) -> Status {
        let problem = params.problem(self.cx.model);
        let guess = self.predict(params, &problem);
        let outcome = match bvp::solve_in(
            &problem,
            guess,
            bvp,
            Some(self.cx.cancel),
            &mut self.workspace,
        ) {
            Ok(o) => o,
            // Settings were validated and the guess comes from a previous solution: an error
            // here means a non-finite iterate; report it as a Newton failure.
            Err(_) => return Status::NewtonFailure,
        };
        self.totals.add(&outcome.stats);
        self.last = outcome.stats.clone();
        let sol = &outcome.solution;
        let l = self.cx.model.layout();
        let min_clearance = (0..sol.mesh.len())
            .map(|j| problem.min_margin(l.pos(sol.at_mesh(j))))
            .fold(f64::INFINITY, f64::min);
        let mut status = outcome.status;
        // The mirror solution (x, −λ, −tf) solves the same equations: never accept tf ≤ 0.
        if status == Status::Converged && Model::tf(sol) <= 0.0 {
            status = Status::NewtonFailure;
        }
        (self.cx.observer)(&StepReport {
            growth: self.growth,
            obstacle,
            step,
            n_steps: &self.n_steps,
            parameters: params,
            bvp_solves: self.totals.bvp_solves,
            status,
            stats: &outcome.stats,
            min_clearance,
            solution: sol,
            elapsed_s: self.started.elapsed().as_secs_f64(),
        });
        if status == Status::Converged {
            let old = std::mem::replace(&mut self.current, outcome.solution);
            let old_params = std::mem::replace(&mut self.current_params, params.clone());
            self.previous = self.solved_any.then_some((old, old_params));
            self.solved_any = true;
        }
        status
    }
}

/// A "solution" holding a guess (derivatives from the problem's right-hand side), so that
/// every solve starts from `Runner::current`.
pub(super) fn solution_from_guess(problem: &UavProblem, g: Guess) -> Solution {
    let n = problem.dimension();
    let mut derivatives = vec![0.0; g.mesh.len() * n];
    for (j, &s) in g.mesh.iter().enumerate() {
        problem.rhs(
            s,
            &g.values[j * n..(j + 1) * n],
            &mut derivatives[j * n..(j + 1) * n],
        );
    }
    Solution {
        n,
        mesh: g.mesh,
        values: g.values,
        derivatives,
        max_error_estimate: f64::INFINITY,
        midpoint_values: Vec::new(),
    }
}
