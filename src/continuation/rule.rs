//! The paper's dynamic rule: after each solve, `N_i` grows while the discrete trajectory comes
//! too close to the next problem's obstacle, and `k_i` grows with every `n_multiple`-th step.
use super::outcome::{Failure, FailureKind};
use super::parameters::Parameters;
use super::runner::Runner;

/// `σ_j` of obstacle `j` at step `n` given the current `N`: the strategy's growth rule.
pub(super) type SigmaRule = dyn Fn(&[u32], usize, u32) -> Option<f64>;

impl Runner<'_> {
    /// `min g_i^(n+1)` over the discrete trajectory of the current solution: the exact minimum
    /// over each chord between consecutive mesh points that is longer than the obstacle's
    /// smallest semi-axis (such a chord can pass over it between its ends), the values at the
    /// mesh points elsewhere (the paper's check, where the mesh resolves the obstacle).
    pub(super) fn check(&self, i: usize, n: u32) -> f64 {
        let sigma_next = (f64::from(n + 1) / f64::from(self.n_steps[i])).min(1.0);
        let (q, l, sol) = (
            &self.cx.model.obstacles[i],
            self.cx.model.layout(),
            &self.current,
        );
        let radius2 = q.smallest_axis().powi(2);
        (0..sol.mesh.len() - 1)
            .map(|j| {
                let (a, b) = (l.pos(sol.at_mesh(j)), l.pos(sol.at_mesh(j + 1)));
                let chord2: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
                if chord2 > radius2 {
                    q.chord_min(a, b).0
                } else {
                    q.q(a).min(q.q(b))
                }
            })
            .fold(f64::INFINITY, f64::min)
            - sigma_next
    }

    /// The dynamic N_i / k_i rule for obstacle `i` after problem `n` was solved; `params` is
    /// updated in place and problem `n` re-solved whenever `k_i` changes.
    pub(super) fn adapt(
        &mut self,
        i: usize,
        n: u32,
        params: &mut Parameters,
        sigma_of: &SigmaRule,
        obstacle: Option<usize>,
    ) -> Result<(), Failure> {
        let settings = self.cx.settings;
        while n < self.n_steps[i] && self.check(i, n) < settings.clearance_threshold {
            self.n_steps[i] += 1;
            if self.n_steps[i] > settings.max_steps {
                return Err(Failure {
                    kind: FailureKind::StepLimit,
                    step: n,
                    obstacle: Some(i),
                });
            }
            if self.n_steps[i].is_multiple_of(settings.n_multiple) {
                params.k[i] += settings.k_increment;
                for (j, s) in params.sigma.iter_mut().enumerate() {
                    if s.is_some() {
                        *s = sigma_of(&self.n_steps, j, n);
                    }
                }
                self.solve(&params.clone(), n, obstacle)?;
            }
        }
        Ok(())
    }
}
