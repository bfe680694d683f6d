//! Settings of the continuation (the paper's section 3.3 parameters and the retries beyond it).
//! Each field: meaning, default, valid range; [`Settings::validate`] checks the ranges.

/// How the obstacles grow: the paper's two strategies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Growth {
    /// The paper's first strategy: all obstacles grow together.
    Simultaneous,
    /// The paper's second strategy: one obstacle at a time, largest first.
    Sequential,
}

/// Settings of a continuation run. Defaults are the paper's values.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Initial penalty weight `k_i`. Default `0.01` (paper); valid `(0, 1]`.
    pub initial_k: f64,
    /// Increment of `k_i` whenever `N_i` reaches a multiple of `n_multiple`. Default `0.0045`;
    /// valid `[0, 1]`.
    pub k_increment: f64,
    /// Initial number of continuation steps `N_i`. Default `1`; valid `[1, max_steps]`.
    pub initial_steps: u32,
    /// `N_i` multiple that triggers a `k_i` increase and a re-solve. Default `10`; valid `≥ 1`.
    pub n_multiple: u32,
    /// Threshold on `min_j g_i^(n+1)` over the discrete trajectory. Default `0.02`; valid `(0, 1]`.
    pub clearance_threshold: f64,
    /// Largest `N_i` before the continuation gives up. Default `200`; valid `≥ 1`.
    pub max_steps: u32,
    /// Beyond the paper: retries of a failed BVP through intermediate problems (halving the
    /// change of every σ_i and k_i since the last solved problem). `0` is the paper's
    /// behaviour. Default `6`; valid any.
    pub max_bisections: u32,
    /// Points of the uniform mesh of the initial straight-line guess. Default `21`; valid `≥ 3`.
    pub initial_mesh_points: usize,
    /// Floor of k-refinement ([`super::refine_k`]). Default `1e-5`; valid `(0, initial_k]`.
    pub k_floor: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            initial_k: 0.01,
            k_increment: 0.0045,
            initial_steps: 1,
            n_multiple: 10,
            clearance_threshold: 0.02,
            max_steps: 200,
            max_bisections: 6,
            initial_mesh_points: 21,
            k_floor: 1e-5,
        }
    }
}

/// A continuation setting outside its valid range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("continuation setting `{field}` is invalid: {reason}")]
pub struct SettingsError {
    /// The setting's name.
    pub field: &'static str,
    /// Why its value is refused.
    pub reason: String,
}

impl Settings {
    /// Check every field against its documented range; the error names the first violation.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let bad = |field: &'static str, reason: String| Err(SettingsError { field, reason });
        if !(self.initial_k > 0.0 && self.initial_k <= 1.0) {
            return bad("initial_k", format!("{} is outside (0, 1]", self.initial_k));
        }
        if !(0.0..=1.0).contains(&self.k_increment) {
            return bad(
                "k_increment",
                format!("{} is outside [0, 1]", self.k_increment),
            );
        }
        if self.max_steps < 1 {
            return bad("max_steps", "must be at least 1".into());
        }
        if !(1..=self.max_steps).contains(&self.initial_steps) {
            return bad(
                "initial_steps",
                format!("{} is outside [1, max_steps]", self.initial_steps),
            );
        }
        if self.n_multiple < 1 {
            return bad("n_multiple", "must be at least 1".into());
        }
        if !(self.clearance_threshold > 0.0 && self.clearance_threshold <= 1.0) {
            return bad(
                "clearance_threshold",
                format!("{} is outside (0, 1]", self.clearance_threshold),
            );
        }
        if self.initial_mesh_points < 3 {
            return bad(
                "initial_mesh_points",
                format!("{} is below the minimum 3", self.initial_mesh_points),
            );
        }
        if !(self.k_floor > 0.0 && self.k_floor <= self.initial_k) {
            return bad(
                "k_floor",
                format!("{} is outside (0, initial_k]", self.k_floor),
            );
        }
        Ok(())
    }
}
