//! The planner's own settings, and the one place where the request's `solver` object is split
//! into the settings of each layer.
use crate::bvp;
use crate::continuation;
use crate::scenario::{ScenarioError, SolverSettings, Strategy};

/// Settings of the planner: which search runs and what it reports. Each field: meaning,
/// default, valid range.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The search: a paper strategy or `global`. Default [`Strategy::Global`].
    pub strategy: Strategy,
    /// Homotopy classes (or roadmap routes) tried by `global`. Default `4`; valid `[1, 32]`.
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
            candidates: 4,
            alternatives: false,
            k_refinement: true,
        }
    }
}

/// A planner setting outside its valid range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("planner setting `{field}` is invalid: {reason}")]
pub struct SettingsError {
    /// The setting's name.
    pub field: &'static str,
    /// Why its value is refused.
    pub reason: String,
}

impl Settings {
    /// Check every field against its documented range; the error names the first violation.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if !(1..=32).contains(&self.candidates) {
            return Err(SettingsError {
                field: "candidates",
                reason: format!("{} is outside [1, 32]", self.candidates),
            });
        }
        Ok(())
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
    /// Split a validated request; `Err` (naming the request field) only if a layer refuses
    /// what the request's validation accepted, which the ranges rule out.
    pub fn of(s: &SolverSettings) -> Result<Self, ScenarioError> {
        let layers = Self {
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
        };
        let named =
            |field: &str, reason: String| ScenarioError::new(format!("solver.{field}"), reason);
        layers
            .planner
            .validate()
            .map_err(|e| named(e.field, e.reason))?;
        layers
            .continuation
            .validate()
            .map_err(|e| named(e.field, e.reason))?;
        layers.bvp.validate().map_err(|e| match e {
            bvp::SettingsError::Setting { field, reason } => named(field, reason),
            e => ScenarioError::new("solver", e.to_string()),
        })?;
        Ok(layers)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The request's defaults (its JSON) are written apart from the layers' own; they must
    /// not drift.
    #[test]
    fn the_request_defaults_are_the_layers_defaults() {
        let l = Layers::of(&SolverSettings::default()).unwrap();
        assert_eq!(l.planner, Settings::default());
        assert_eq!(l.continuation, continuation::Settings::default());
        assert_eq!(l.bvp, bvp::Settings::default());
    }
}
