//! The planner's own settings, and the one place where the request's `solver` object is split
//! into the settings of each layer.
use crate::bvp;
use crate::continuation;
use crate::scenario::{SolverSettings, Strategy};
use crate::setting;

/// Settings of the planner: which search runs and what it reports.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The search: a paper strategy or `global`. Default [`Strategy::Global`].
    pub strategy: Strategy,
    /// Homotopy classes (or roadmap routes) tried by `global` ([`setting::CANDIDATES`]).
    pub candidates: usize,
    /// Whether a `global` result lists its other local minima. Default `false`.
    pub alternatives: bool,
    /// Whether a converged solution is k-refined ([`continuation::refine_k`]). Default `true`
    /// (the request's default: on for `global`, off for the paper's strategies).
    pub k_refinement: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            strategy: Strategy::Global,
            candidates: setting::CANDIDATES.value() as usize,
            alternatives: false,
            k_refinement: true,
        }
    }
}

/// The request's `solver` object split by layer (`time_limit_s` stays with the service).
#[derive(Clone, Debug)]
pub(crate) struct Layers {
    pub planner: Settings,
    pub continuation: continuation::Settings,
    pub bvp: bvp::Settings,
    /// The model's remedy for an obstacle centred on the straight line.
    pub center_offset: f64,
}

impl Layers {
    /// Split a request validated against [`crate::setting`]: the layers take the values as
    /// valid and check nothing again.
    pub fn of(s: &SolverSettings) -> Self {
        debug_assert_eq!(s.validate(), Ok(()));
        Self {
            planner: Settings {
                strategy: s.strategy,
                candidates: s.candidates,
                alternatives: s.alternatives,
                k_refinement: s.k_refinement.unwrap_or(s.strategy == Strategy::Global),
            },
            continuation: continuation::Settings {
                initial_k: s.initial_k,
                k_increment: s.k_increment,
                initial_steps: s.initial_steps,
                n_multiple: s.n_multiple,
                clearance_threshold: s.clearance_threshold,
                max_steps: s.max_steps,
                max_bisections: s.max_bisections,
                initial_mesh_points: s.initial_mesh_points,
                k_floor: s.k_floor,
            },
            bvp: bvp::Settings {
                tolerance: s.tolerance,
                max_mesh_points: s.max_mesh_points,
                max_newton_iterations: s.max_newton_iterations,
                ..bvp::Settings::default()
            },
            center_offset: s.center_offset,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The request's defaults (its JSON) are written apart from the layers' own; they must
    /// not drift.
    #[test]
    fn the_request_defaults_are_the_layers_defaults() {
        let l = Layers::of(&SolverSettings::default());
        assert_eq!(l.planner, Settings::default());
        assert_eq!(l.continuation, continuation::Settings::default());
        assert_eq!(l.bvp, bvp::Settings::default());
    }
}
