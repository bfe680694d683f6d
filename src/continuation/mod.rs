//! The paper's continuation (section 3.3): obstacles grown from points to full size.
//!
//! Problem `n` of obstacle `i` uses `g_i^(n) = q_i − n/N_i` (axes scaled by `sqrt(n/N_i)`),
//! penalty `k_i / g_i^(n)`. After each solve, the dynamic rule checks the discrete trajectory
//! (the solution at the mesh points) against the next problem:
//!
//! ```text
//! while n < N_i and min_j g_i^(n+1)(x_j^(n)) < threshold:
//!     N_i += 1
//!     if N_i is a multiple of n_multiple: k_i += k_increment; solve problem n again
//! ```
//!
//! * [`Growth::Simultaneous`] (the paper's first): all obstacles grow together, `n = 0..max N_i`.
//! * [`Growth::Sequential`] (the paper's second): one obstacle at a time, largest first (a
//!   selection sort on the largest semi-axis, which swaps the largest into place, as the paper's
//!   reported `N` imply); the obstacles already grown are kept at full size, the later ones absent.
//!
//! Beyond the paper, a failed BVP is retried through intermediate problems (bisection of the
//! change of every `σ_i`, `k_i` since the last solved problem, [`Settings::max_bisections`]);
//! while a step can still be bisected, its failed solves skip the BVP's mesh halvings. After
//! convergence `k` can be lowered toward a floor ([`refine_k`]).
//!
//! Files: `context.rs` what every solve shares, `parameters.rs` one problem's `σ_i`, `k_i`,
//! `runner.rs` the solves one after another (with the bisection retries), `predict.rs` the
//! secant predictor of each guess, `rule.rs` the dynamic `N_i` / `k_i` rule, `growth.rs` the two
//! strategies, `refine.rs` the k-refinement, `from_guess.rs` a solve from an arbitrary guess,
//! `report.rs` what the observer is told, `outcome.rs` how a run ends; this file runs one.
mod context;
mod from_guess;
mod growth;
mod outcome;
mod parameters;
mod predict;
mod refine;
mod report;
mod rule;
mod runner;
pub mod settings;

pub use context::Context;
pub use from_guess::solve_from_guess;
pub use growth::sequential_order;
use growth::{sequential, simultaneous};
pub use outcome::{Failure, FailureKind, Outcome, Totals};
pub use parameters::Parameters;
pub use refine::{certified_clearance, refine_k};
pub use report::StepReport;
use runner::{solution_from_guess, Runner};
pub use settings::{Growth, Settings};

/// Run the paper's continuation on `cx.model`, its obstacles growing as `growth` says.
pub fn run(cx: &mut Context, growth: Growth) -> Outcome {
    let (model, settings) = (cx.model, cx.settings);
    let p = model.obstacles.len();
    let guess = model.straight_line_guess(settings.initial_mesh_points);
    let start_params = Parameters {
        sigma: vec![None; p],
        k: vec![settings.initial_k; p],
    };
    let current = solution_from_guess(&start_params.problem(model), guess);
    let mut runner = Runner::new(cx.reborrow(), Some(growth), current, start_params, false);
    let result = match growth {
        Growth::Simultaneous => simultaneous(&mut runner),
        Growth::Sequential => sequential(&mut runner),
    };
    Outcome {
        failure: result.err(),
        solution: runner.solved_any.then(|| runner.current.clone()),
        parameters: runner.current_params.clone(),
        n_steps: runner.n_steps.clone(),
        last: runner.last.clone(),
        totals: runner.totals.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvp;
    use crate::model::obstacle::Quadric;
    use crate::model::Model;
    use std::sync::atomic::AtomicBool;

    /// A 2D model from (0, 0) to (10, 10) at unit speed among circles/ellipses `(x, y, a, b)`
    /// (shared by the continuation's unit tests).
    pub(super) fn model(obstacles: &[(f64, f64, f64, f64)]) -> Model {
        let quadrics: Vec<Quadric> = obstacles
            .iter()
            .map(|&(x, y, a, b)| Quadric::new(2, [x, y, 0.0], [a, b, f64::INFINITY], 0.0, false))
            .collect();
        Model::new(&[0.0, 0.0], &[10.0, 10.0], 1.0, &quadrics, 0.05)
    }

    /// `run` with simultaneous growth, the default BVP settings and no observer.
    fn run_on(m: &Model, settings: &Settings, cancel: &AtomicBool) -> Outcome {
        let cx = &mut Context {
            model: m,
            settings,
            bvp: &bvp::Settings::default(),
            cancel,
            observer: &mut |_| {},
        };
        run(cx, Growth::Simultaneous)
    }

    #[test]
    fn the_dynamic_rule_grows_n_until_the_next_problem_clears_the_threshold() {
        // One circle near the line: after problem 0 the path passes close to where the circle
        // will be at step 1, so N must grow until min g^(1) ≥ 0.02 on the mesh.
        let m = model(&[(5.0, 4.2, 1.5, 1.5)]);
        let out = run_on(&m, &Settings::default(), &AtomicBool::new(false));
        assert!(out.failure.is_none(), "{:?}", out.failure);
        let n = out.n_steps[0];
        assert!(n > 1, "N = {n}");
        let sol = out.solution.unwrap();
        // The final path clears the full-size circle at every mesh point.
        for j in 0..sol.mesh.len() {
            assert!(m.obstacles[0].g(&sol.at_mesh(j)[..2]) > 0.0);
        }
    }

    #[test]
    fn cancellation_is_reported_as_such() {
        let m = model(&[(5.0, 4.2, 1.5, 1.5)]);
        let cancel = AtomicBool::new(true);
        let out = run_on(&m, &Settings::default(), &cancel);
        assert_eq!(out.failure.unwrap().kind, FailureKind::Cancelled);
    }

    #[test]
    fn the_step_limit_is_a_failure_naming_the_obstacle() {
        let m = model(&[(5.0, 4.2, 1.5, 1.5)]);
        let s = Settings {
            max_steps: 1,
            ..Settings::default()
        };
        let out = run_on(&m, &s, &AtomicBool::new(false));
        let f = out.failure.unwrap();
        assert_eq!((f.kind, f.obstacle), (FailureKind::StepLimit, Some(0)));
    }
}
