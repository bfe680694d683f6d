//! The request's `solver` object (`SolverSettings`, `Strategy`): each field's meaning, default
//! and valid range, and its validation.
use serde::{Deserialize, Serialize};

use super::error::ScenarioError;
use super::whole;

/// The request's `solver.strategy`: which search the planner runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// The paper's first strategy: all obstacles grow together.
    Simultaneous,
    /// The paper's second strategy: one obstacle at a time, largest first.
    Sequential,
    /// Seeded from exact geometric shortest paths (beyond the paper), never worse than the
    /// paper's strategies (the default).
    #[default]
    Global,
}

impl Strategy {
    /// Every strategy, in the order the docs list them.
    pub const ALL: [Strategy; 3] = [Self::Simultaneous, Self::Sequential, Self::Global];

    /// The strategy's name in the JSON (`"simultaneous"`, `"sequential"`, `"global"`): the
    /// names serde derives from the variants (`rename_all = "lowercase"`), tested to agree.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Simultaneous => "simultaneous",
            Self::Sequential => "sequential",
            Self::Global => "global",
        }
    }
}

/// The `solver` object of a scenario, as the request gives it. Every field optional; defaults
/// are the paper's values (except the strategy: `global`). The planner splits it once into
/// the settings of each layer (`planner::Settings`, `continuation::Settings`,
/// `bvp::Settings`); `time_limit_s` is the service's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSettings {
    /// `simultaneous`, `sequential` or `global` (default).
    pub strategy: Strategy,
    /// BVP tolerance. Default `1e-6`; valid `[1e-10, 1e-2]`.
    pub tolerance: f64,
    /// Initial penalty weight `k_i`. Default `0.01` (paper); valid `(0, 1]`.
    pub initial_k: f64,
    /// Increment of `k_i` whenever `N_i` reaches a multiple of `n_multiple`. Default `0.0045`; valid `[0, 1]`.
    pub k_increment: f64,
    /// Initial number of continuation steps `N_i`. Default `1`; valid `[1, max_steps]`.
    #[serde(deserialize_with = "whole::whole")]
    pub initial_steps: u32,
    /// `N_i` multiple that triggers a `k_i` increase and a re-solve. Default `10`; valid `≥ 1`.
    #[serde(deserialize_with = "whole::whole")]
    pub n_multiple: u32,
    /// Threshold on `min_j g_i^(n+1)` over the discrete trajectory. Default `0.02`; valid `(0, 1)`.
    pub clearance_threshold: f64,
    /// Largest `N_i` before the continuation gives up. Default `200`; valid `[1, 10000]`.
    #[serde(deserialize_with = "whole::whole")]
    pub max_steps: u32,
    /// Largest BVP mesh. Default `10000`; valid `[10, 1000000]`.
    #[serde(deserialize_with = "whole::whole")]
    pub max_mesh_points: usize,
    /// Newton iterations per BVP. Default `40`; valid `[1, 1000]`.
    #[serde(deserialize_with = "whole::whole")]
    pub max_newton_iterations: usize,
    /// Normalised distance below which an obstacle centre counts as "on the initial straight
    /// line" and is moved orthogonally (then enlarged to contain the original). Default `0.05`;
    /// valid `[0, 1]` (0 disables the remedy).
    pub center_offset: f64,
    /// Beyond the paper: when a BVP of the continuation fails, retry it through intermediate
    /// problems (halving the change of every σ_i and k_i from the last solved problem) up to this
    /// many times before reporting the failure. `0` is the paper's behaviour. Default `6`; valid `[0, 20]`.
    #[serde(deserialize_with = "whole::whole")]
    pub max_bisections: u32,
    /// Points of the uniform mesh of the initial straight-line guess. Default `21`; valid `[3, 10000]`.
    #[serde(deserialize_with = "whole::whole")]
    pub initial_mesh_points: usize,
    /// After convergence, decrease `k_i` toward `k_floor` while the dense clearance stays ≥ 0.
    /// Default: on for `global`, off otherwise (`null` = strategy default).
    pub k_refinement: Option<bool>,
    /// Floor for k-refinement. Default `1e-5`; valid `(0, initial_k]`.
    pub k_floor: f64,
    /// Number of homotopy classes to try / report for `global`. Default `4`; valid `[1, 32]`.
    #[serde(deserialize_with = "whole::whole")]
    pub candidates: usize,
    /// Include the alternatives (one per homotopy class) in a `global` result. Default `false`.
    pub alternatives: bool,
    /// Per-job time limit requested from the service, seconds (the service caps it). Default: service default.
    pub time_limit_s: Option<f64>,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            strategy: Strategy::Global,
            tolerance: 1e-6,
            initial_k: 0.01,
            k_increment: 0.0045,
            initial_steps: 1,
            n_multiple: 10,
            clearance_threshold: 0.02,
            max_steps: 200,
            max_mesh_points: 10_000,
            max_newton_iterations: 40,
            center_offset: 0.05,
            max_bisections: 6,
            initial_mesh_points: 21,
            k_refinement: None,
            k_floor: 1e-5,
            candidates: 4,
            alternatives: false,
            time_limit_s: None,
        }
    }
}

impl SolverSettings {
    /// Check every field against its documented range; the error names the field (`solver.…`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        fn range(name: &str, v: f64, lo: f64, hi: f64, lo_open: bool) -> Result<(), ScenarioError> {
            let ok = v.is_finite() && if lo_open { v > lo } else { v >= lo } && v <= hi;
            if ok {
                Ok(())
            } else {
                let l = if lo_open { "(" } else { "[" };
                Err(ScenarioError::new(
                    format!("solver.{name}"),
                    format!("must be in {l}{lo}, {hi}], got {v}"),
                ))
            }
        }
        fn irange(name: &str, v: u64, lo: u64, hi: u64) -> Result<(), ScenarioError> {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(ScenarioError::new(
                    format!("solver.{name}"),
                    format!("must be an integer in [{lo}, {hi}], got {v}"),
                ))
            }
        }
        range("tolerance", self.tolerance, 1e-10, 1e-2, false)?;
        range("initial_k", self.initial_k, 0.0, 1.0, true)?;
        range("k_increment", self.k_increment, 0.0, 1.0, false)?;
        irange("max_steps", self.max_steps as u64, 1, 10_000)?;
        irange(
            "initial_steps",
            self.initial_steps as u64,
            1,
            self.max_steps as u64,
        )?;
        irange("n_multiple", self.n_multiple as u64, 1, 10_000)?;
        range(
            "clearance_threshold",
            self.clearance_threshold,
            0.0,
            1.0,
            true,
        )?;
        irange(
            "max_mesh_points",
            self.max_mesh_points as u64,
            10,
            1_000_000,
        )?;
        irange(
            "max_newton_iterations",
            self.max_newton_iterations as u64,
            1,
            1000,
        )?;
        range("center_offset", self.center_offset, 0.0, 1.0, false)?;
        irange("max_bisections", self.max_bisections as u64, 0, 20)?;
        irange(
            "initial_mesh_points",
            self.initial_mesh_points as u64,
            3,
            10_000,
        )?;
        range("k_floor", self.k_floor, 0.0, self.initial_k, true)?;
        irange("candidates", self.candidates as u64, 1, 32)?;
        if let Some(t) = self.time_limit_s {
            range("time_limit_s", t, 0.0, 86_400.0, true)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names come from the variants (serde) and from [`Strategy::as_str`]: they agree, and
    /// [`Strategy::ALL`] holds every variant (the match fails to compile on a new one).
    #[test]
    fn each_strategy_has_one_name() {
        for (i, s) in Strategy::ALL.into_iter().enumerate() {
            let position = match s {
                Strategy::Simultaneous => 0,
                Strategy::Sequential => 1,
                Strategy::Global => 2,
            };
            assert_eq!(position, i);
            assert_eq!(serde_json::to_value(s).unwrap(), s.as_str());
            let back: Strategy = serde_json::from_value(s.as_str().into()).unwrap();
            assert_eq!(back, s);
        }
    }
}
