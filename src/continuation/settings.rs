//! Settings of the continuation (the paper's section 3.3 parameters and the retries beyond it).
//! Each field's meaning, default and valid range are defined once in [`crate::setting`]; the
//! request's validation checks them, and the continuation takes them as valid.
use crate::setting;

/// How the obstacles grow: the paper's two strategies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Growth {
    /// The paper's first strategy: all obstacles grow together.
    Simultaneous,
    /// The paper's second strategy: one obstacle at a time, largest first.
    Sequential,
}

/// Settings of a continuation run. Defaults are the paper's values. Each field's meaning,
/// default and range: the [`crate::setting`] constant of its name.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Initial penalty weight `k_i` ([`setting::INITIAL_K`]).
    pub initial_k: f64,
    /// Added to `k_i` whenever `N_i` reaches a multiple of `n_multiple`
    /// ([`setting::K_INCREMENT`]).
    pub k_increment: f64,
    /// Initial number of continuation steps `N_i` ([`setting::INITIAL_STEPS`]).
    pub initial_steps: u32,
    /// `N_i` multiple that triggers a `k_i` increase and a re-solve ([`setting::N_MULTIPLE`]).
    pub n_multiple: u32,
    /// Threshold on `min_j g_i^(n+1)` over the discrete trajectory
    /// ([`setting::CLEARANCE_THRESHOLD`]).
    pub clearance_threshold: f64,
    /// Largest `N_i` before the continuation gives up ([`setting::MAX_STEPS`]).
    pub max_steps: u32,
    /// Beyond the paper: retries of a failed BVP through intermediate problems
    /// ([`setting::MAX_BISECTIONS`]; `0` is the paper's behaviour).
    pub max_bisections: u32,
    /// Points of the uniform mesh of the initial straight-line guess
    /// ([`setting::INITIAL_MESH_POINTS`]).
    pub initial_mesh_points: usize,
    /// Floor of k-refinement ([`super::refine_k`], [`setting::K_FLOOR`]).
    pub k_floor: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            initial_k: setting::INITIAL_K.value(),
            k_increment: setting::K_INCREMENT.value(),
            initial_steps: setting::INITIAL_STEPS.value() as u32,
            n_multiple: setting::N_MULTIPLE.value() as u32,
            clearance_threshold: setting::CLEARANCE_THRESHOLD.value(),
            max_steps: setting::MAX_STEPS.value() as u32,
            max_bisections: setting::MAX_BISECTIONS.value() as u32,
            initial_mesh_points: setting::INITIAL_MESH_POINTS.value() as usize,
            k_floor: setting::K_FLOOR.value(),
        }
    }
}
