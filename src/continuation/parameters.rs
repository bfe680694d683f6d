//! The parameters of one problem of the continuation (`σ_i`, `k_i` per obstacle), the BVP
//! they define, and the straight line between two of them.
use crate::model::ocp::{PenaltyTerm, UavProblem};
use crate::model::Model;

/// Parameters of one problem of the continuation: per obstacle its shrink `σ_i ∈ [0, 1]`
/// (`None`: absent) and weight `k_i`.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameters {
    /// Shrink `σ_i` per obstacle (`None`: not yet present).
    pub sigma: Vec<Option<f64>>,
    /// Penalty weight `k_i` per obstacle.
    pub k: Vec<f64>,
}

impl Parameters {
    /// The BVP for these parameters.
    pub fn problem(&self, model: &Model) -> UavProblem {
        let terms = model
            .obstacles
            .iter()
            .zip(&self.sigma)
            .zip(&self.k)
            .filter_map(|((q, s), &k)| {
                s.map(|sigma| PenaltyTerm {
                    quadric: q.clone(),
                    sigma,
                    k,
                })
            })
            .collect();
        UavProblem {
            d: model.d,
            x0: model.x0,
            xf: model.xf,
            v: 1.0,
            terms,
            wind: model.wind.clone(),
        }
    }

    /// Linear interpolation `(1 − t) a + t b`. An obstacle absent from `a` but present in `b`
    /// fades in: `σ = t σ_b` and `k = t k_b` (a weak point singularity first). Obstacles absent
    /// from `b` are absent.
    pub(super) fn lerp(a: &Self, b: &Self, t: f64) -> Self {
        let mut sigma = Vec::with_capacity(a.sigma.len());
        let mut k = Vec::with_capacity(a.k.len());
        for i in 0..a.sigma.len() {
            let (s, ki) = match (a.sigma[i], b.sigma[i]) {
                (_, None) => (None, b.k[i]),
                (None, Some(y)) => (Some(t * y), t * b.k[i]),
                (Some(x), Some(y)) => {
                    (Some((1.0 - t) * x + t * y), (1.0 - t) * a.k[i] + t * b.k[i])
                }
            };
            sigma.push(s);
            k.push(ki);
        }
        Self { sigma, k }
    }

    /// The parameters as a point of `R^{2p}` (absent obstacles at σ = 0, k = 0).
    pub(super) fn coordinates(&self) -> Vec<f64> {
        self.sigma
            .iter()
            .zip(&self.k)
            .flat_map(|(s, &k)| match s {
                Some(s) => [*s, k],
                None => [0.0, 0.0],
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lerp_fades_new_obstacles_in() {
        let a = Parameters {
            sigma: vec![Some(0.5), None, None],
            k: vec![0.01, 0.01, 0.01],
        };
        let b = Parameters {
            sigma: vec![Some(1.0), Some(0.0), None],
            k: vec![0.02, 0.01, 0.01],
        };
        let m = Parameters::lerp(&a, &b, 0.5);
        assert_eq!(m.sigma, vec![Some(0.75), Some(0.0), None]);
        assert!((m.k[0] - 0.015).abs() < 1e-15 && (m.k[1] - 0.005).abs() < 1e-15);
    }
}
