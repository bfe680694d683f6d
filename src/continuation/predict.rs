//! The secant predictor: the initial guess of the next solve, extrapolated from the last two
//! converged solutions when the parameters move on in (nearly) the same direction.
use crate::bvp::{Guess, Problem};
use crate::model::ocp::UavProblem;

use super::parameters::Parameters;
use super::runner::Runner;

impl Runner<'_> {
    /// The initial guess for `params`: the current solution, extrapolated along the secant
    /// through the previous one when the parameters move on in (nearly) the same direction
    /// (`y = y_n + θ (y_n − y_{n−1})` on the current mesh, `θ` the ratio of the parameter
    /// steps), and only if the extrapolated path stays in the new problem's domain.
    pub(super) fn predict(&self, params: &Parameters, problem: &UavProblem) -> Guess {
        let plain = match self.cx.model.resolving_mesh(&self.current, &params.sigma) {
            Some(mesh) => {
                let (cur, mut hint) = (&self.current, 0);
                Guess::from_fn(cur.n, mesh, |s, y| {
                    cur.eval_first_from(s, cur.n, &mut hint, y)
                })
            }
            None => Guess::from_solution(&self.current),
        };
        let Some((prev, prev_params)) = &self.previous else {
            return plain;
        };
        let (p0, p1, p2) = (
            prev_params.coordinates(),
            self.current_params.coordinates(),
            params.coordinates(),
        );
        let d1: Vec<f64> = p1.iter().zip(&p0).map(|(a, b)| a - b).collect();
        let d2: Vec<f64> = p2.iter().zip(&p1).map(|(a, b)| a - b).collect();
        let dot: f64 = d1.iter().zip(&d2).map(|(a, b)| a * b).sum();
        let (n1, n2) = (
            d1.iter().map(|v| v * v).sum::<f64>().sqrt(),
            d2.iter().map(|v| v * v).sum::<f64>().sqrt(),
        );
        if n1 == 0.0 || n2 == 0.0 || dot < 0.95 * n1 * n2 {
            return plain;
        }
        let theta = (n2 / n1).min(2.0);
        let n = self.current.n;
        let mut values = plain.values.clone();
        let (mut old, mut hint) = (vec![0.0; n], 0);
        for (j, &s) in plain.mesh.iter().enumerate() {
            prev.eval_first_from(s, n, &mut hint, &mut old);
            let y = &mut values[j * n..(j + 1) * n];
            for (v, o) in y.iter_mut().zip(&old) {
                *v += theta * (*v - o);
            }
            if !problem.in_domain(s, y) {
                return plain;
            }
        }
        Guess {
            mesh: plain.mesh,
            values,
        }
    }
}
