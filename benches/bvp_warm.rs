//! Timing of warm-started solves on a 5-dimensional nonlinear problem (the UAV use case:
//! 20–60 solves in a row, each from the previous solution); 7-dimensional with `three_d`.
//! That every solve converges is a test (`warm_started_sequences_converge` in
//! `tests/bvp_solve.rs`); this measures how long they take.
//!
//! `cargo bench --bench bvp_warm`
#[path = "../tests/bvp_helpers/mod.rs"]
mod bvp_helpers;

use std::time::Instant;

use bvp_helpers::{settings, Steer, CASES, STEPS};
use uavplan::bvp::{solve, Guess, Problem, Status};

fn main() {
    for (three_d, tol) in CASES {
        let mut p = Steer::new(three_d);
        let n = p.dimension();
        let settings = settings(tol);
        let t0 = Instant::now();
        let cold = solve(&p, p.cold_guess(), &settings, None).unwrap();
        let cold_us = t0.elapsed().as_secs_f64() * 1e6;
        assert_eq!(cold.status, Status::Converged);
        let steps = STEPS;
        let mut best = f64::INFINITY;
        let mut points = Vec::new();
        let mut sum = uavplan::bvp::Statistics::default();
        for _rep in 0..5 {
            let mut prev = cold.solution.clone();
            let mut total = 0.0;
            points.clear();
            sum = Default::default();
            for k in 0..steps {
                p.step(k);
                let t = Instant::now();
                let out = solve(&p, Guess::from_solution(&prev), &settings, None).unwrap();
                total += t.elapsed().as_secs_f64();
                assert_eq!(out.status, Status::Converged);
                points.push(out.stats.mesh_points);
                sum.newton_iterations += out.stats.newton_iterations;
                sum.ode_evals += out.stats.ode_evals;
                sum.jacobian_evals += out.stats.jacobian_evals;
                sum.factorizations += out.stats.factorizations;
                sum.mesh_changes += out.stats.mesh_changes;
                sum.correction_iterations += out.stats.correction_iterations;
                prev = out.solution;
            }
            best = best.min(total);
        }
        let per = |v: usize| v as f64 / steps as f64;
        println!(
            "n={n} tol {tol:e}: cold {cold_us:.0} µs ({} pts); warm {:.1} µs/solve (best of 5 \
             sequences of {steps}: {:.2} ms), mesh {}..{} pts; per solve: {:.1} Newton it, \
             {:.1} factorizations, {:.1} corrections, {:.2} mesh changes, {:.0} f-evals, \
             {:.0} J-evals",
            cold.stats.mesh_points,
            best / steps as f64 * 1e6,
            best * 1e3,
            points.iter().min().unwrap(),
            points.iter().max().unwrap(),
            per(sum.newton_iterations),
            per(sum.factorizations),
            per(sum.correction_iterations),
            per(sum.mesh_changes),
            per(sum.ode_evals),
            per(sum.jacobian_evals),
        );
    }
}
