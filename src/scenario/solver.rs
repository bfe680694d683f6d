//! The request's `solver` object (`SolverSettings`, `Strategy`): each field's meaning, default
//! and valid range, and its validation.
use serde::{Deserialize, Serialize};

use super::error::ScenarioError;
use super::whole;
use crate::setting::{self, SettingDef};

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
/// are the paper's values (except the strategy: `global`). The meaning, default and range of
/// each numeric field are defined once, in [`crate::setting`] (the constant of its name). The
/// planner splits it once into the settings of each layer (`planner::Settings`,
/// `continuation::Settings`, `bvp::Settings`); `time_limit_s` is the service's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSettings {
    /// `simultaneous`, `sequential` or `global` (default).
    pub strategy: Strategy,
    /// BVP tolerance.
    pub tolerance: f64,
    /// Initial penalty weight `k_i`.
    pub initial_k: f64,
    /// Increment of `k_i` whenever `N_i` reaches a multiple of `n_multiple`.
    pub k_increment: f64,
    /// Initial number of continuation steps `N_i`.
    #[serde(deserialize_with = "whole::whole")]
    pub initial_steps: u32,
    /// `N_i` multiple that triggers a `k_i` increase and a re-solve.
    #[serde(deserialize_with = "whole::whole")]
    pub n_multiple: u32,
    /// Threshold on `min_j g_i^(n+1)` over the discrete trajectory.
    pub clearance_threshold: f64,
    /// Largest `N_i` before the continuation gives up.
    #[serde(deserialize_with = "whole::whole")]
    pub max_steps: u32,
    /// Largest BVP mesh.
    #[serde(deserialize_with = "whole::whole")]
    pub max_mesh_points: usize,
    /// Newton iterations per BVP.
    #[serde(deserialize_with = "whole::whole")]
    pub max_newton_iterations: usize,
    /// Normalised distance below which an obstacle centre counts as "on the initial straight
    /// line" and is moved orthogonally (then enlarged to contain the original); 0 disables the remedy.
    pub center_offset: f64,
    /// Beyond the paper: when a BVP of the continuation fails, retry it through intermediate
    /// problems (halving the change of every σ_i and k_i from the last solved problem) up to this
    /// many times before reporting the failure. `0` is the paper's behaviour.
    #[serde(deserialize_with = "whole::whole")]
    pub max_bisections: u32,
    /// Points of the uniform mesh of the initial straight-line guess.
    #[serde(deserialize_with = "whole::whole")]
    pub initial_mesh_points: usize,
    /// After convergence, decrease `k_i` toward `k_floor` while the dense clearance stays ≥ 0.
    /// Default: on for `global`, off otherwise (`null` = strategy default).
    pub k_refinement: Option<bool>,
    /// Floor for k-refinement.
    pub k_floor: f64,
    /// Number of homotopy classes to try / report for `global`.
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
            tolerance: setting::TOLERANCE.value(),
            initial_k: setting::INITIAL_K.value(),
            k_increment: setting::K_INCREMENT.value(),
            initial_steps: setting::INITIAL_STEPS.value() as u32,
            n_multiple: setting::N_MULTIPLE.value() as u32,
            clearance_threshold: setting::CLEARANCE_THRESHOLD.value(),
            max_steps: setting::MAX_STEPS.value() as u32,
            max_mesh_points: setting::MAX_MESH_POINTS.value() as usize,
            max_newton_iterations: setting::MAX_NEWTON_ITERATIONS.value() as usize,
            center_offset: setting::CENTER_OFFSET.value(),
            max_bisections: setting::MAX_BISECTIONS.value() as u32,
            initial_mesh_points: setting::INITIAL_MESH_POINTS.value() as usize,
            k_refinement: None,
            k_floor: setting::K_FLOOR.value(),
            candidates: setting::CANDIDATES.value() as usize,
            alternatives: false,
            time_limit_s: None,
        }
    }
}

impl SolverSettings {
    /// Check every field against its range in [`crate::setting`], the one place the ranges are
    /// defined; the error names the field (`solver.…`). The layers take the values as valid.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        use crate::setting::*;
        let n = |v: usize| v as u64;
        real(&TOLERANCE, self.tolerance, None)?;
        real(&INITIAL_K, self.initial_k, None)?;
        real(&K_INCREMENT, self.k_increment, None)?;
        whole(&MAX_STEPS, self.max_steps.into(), None)?;
        whole(
            &INITIAL_STEPS,
            self.initial_steps.into(),
            Some(self.max_steps.into()),
        )?;
        whole(&N_MULTIPLE, self.n_multiple.into(), None)?;
        real(&CLEARANCE_THRESHOLD, self.clearance_threshold, None)?;
        whole(&MAX_MESH_POINTS, n(self.max_mesh_points), None)?;
        whole(&MAX_NEWTON_ITERATIONS, n(self.max_newton_iterations), None)?;
        real(&CENTER_OFFSET, self.center_offset, None)?;
        whole(&MAX_BISECTIONS, self.max_bisections.into(), None)?;
        whole(&INITIAL_MESH_POINTS, n(self.initial_mesh_points), None)?;
        real(&K_FLOOR, self.k_floor, Some(self.initial_k))?;
        whole(&CANDIDATES, n(self.candidates), None)?;
        if let Some(t) = self.time_limit_s {
            real(&TIME_LIMIT_S, t, None)?;
        }
        Ok(())
    }
}

/// `v` against the real-valued `def` (`bound`: the value of its `at_most` setting).
fn real(def: &SettingDef, v: f64, bound: Option<f64>) -> Result<(), ScenarioError> {
    debug_assert!(!def.range.integer && def.range.at_most.is_some() == bound.is_some());
    if def.contains(v, bound) {
        return Ok(());
    }
    let r = &def.range;
    let (l, hi) = (if r.min_open { "(" } else { "[" }, bound.unwrap_or(r.max));
    Err(ScenarioError::new(
        format!("solver.{}", def.name),
        format!("must be in {l}{}, {hi}], got {v}", r.min),
    ))
}

/// `v` against the whole-number `def` (`bound`: the value of its `at_most` setting).
fn whole(def: &SettingDef, v: u64, bound: Option<u64>) -> Result<(), ScenarioError> {
    let r = &def.range;
    debug_assert!(r.integer && !r.min_open && r.at_most.is_some() == bound.is_some());
    let (lo, hi) = (
        r.min as u64,
        bound.unwrap_or(r.max as u64).min(r.max as u64),
    );
    if (lo..=hi).contains(&v) {
        return Ok(());
    }
    Err(ScenarioError::new(
        format!("solver.{}", def.name),
        format!("must be an integer in [{lo}, {hi}], got {v}"),
    ))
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
