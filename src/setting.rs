//! Every numeric setting of the request's `solver` object, defined once: its name, meaning,
//! default and valid range ([`SettingDef`]).
//!
//! The request's validation (`scenario/solver.rs`) checks each value against its range, once, at
//! the boundary; the layers' defaults (`bvp::Settings`, `continuation::Settings`,
//! `planner::Settings`) are these defaults, and the layers take the values already valid. The
//! request schema (`api/openapi.yaml`) and the README's settings table are tested against
//! [`SOLVER`] (`tests/settings.rs`). This module imports nothing else from the crate, so that
//! every layer may read it.

/// A setting's valid range: `[min, max]`, or `(min, max]` when `min_open`, of whole numbers
/// when `integer`. `at_most` names another setting whose value is a further upper bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Lower bound.
    pub min: f64,
    /// Whether the lower bound itself is excluded.
    pub min_open: bool,
    /// Upper bound (included).
    pub max: f64,
    /// Another setting whose value bounds this one from above too (e.g. `k_floor ≤ initial_k`).
    pub at_most: Option<&'static str>,
    /// Whether only whole numbers are valid.
    pub integer: bool,
}

/// One setting: its name in the request's `solver` object, meaning, default and range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettingDef {
    /// The field's name (`solver.<name>`).
    pub name: &'static str,
    /// What it means.
    pub meaning: &'static str,
    /// The default; `None`: set elsewhere (the service's default time limit).
    pub default: Option<f64>,
    /// Valid values.
    pub range: Range,
}

impl std::fmt::Display for Range {
    /// `[min, max]` or `(min, max]`, the upper bound naming [`Range::at_most`]'s setting too.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let l = if self.min_open { "(" } else { "[" };
        match self.at_most {
            Some(other) => write!(f, "{l}{}, min({}, {other})]", self.min, self.max),
            None => write!(f, "{l}{}, {}]", self.min, self.max),
        }
    }
}

impl SettingDef {
    /// The default (for a setting that has one; a compile-time error in a `const` otherwise).
    pub const fn value(&self) -> f64 {
        match self.default {
            Some(v) => v,
            None => panic!("this setting has no default here"),
        }
    }

    /// Whether `v` is in range, with `bound` the value of [`Range::at_most`]'s setting.
    pub fn contains(&self, v: f64, bound: Option<f64>) -> bool {
        let r = &self.range;
        let hi = bound.map_or(r.max, |b| b.min(r.max));
        v.is_finite()
            && (!r.integer || v.fract() == 0.0)
            && if r.min_open { v > r.min } else { v >= r.min }
            && v <= hi
    }
}

const fn real(min: f64, min_open: bool, max: f64) -> Range {
    Range {
        min,
        min_open,
        max,
        at_most: None,
        integer: false,
    }
}

const fn whole(min: f64, max: f64) -> Range {
    Range {
        min,
        min_open: false,
        max,
        at_most: None,
        integer: true,
    }
}

/// `solver.tolerance`.
pub const TOLERANCE: SettingDef = SettingDef {
    name: "tolerance",
    meaning: "BVP tolerance: the estimated error of every component at every mesh point \
              satisfies |err| ≤ tolerance · (1 + |y|)",
    default: Some(1e-6),
    range: real(1e-10, false, 1e-2),
};
/// `solver.initial_k`.
pub const INITIAL_K: SettingDef = SettingDef {
    name: "initial_k",
    meaning: "initial penalty weight k_i (the paper's 0.01)",
    default: Some(0.01),
    range: real(0.0, true, 1.0),
};
/// `solver.k_increment`.
pub const K_INCREMENT: SettingDef = SettingDef {
    name: "k_increment",
    meaning:
        "added to k_i whenever N_i reaches a multiple of n_multiple (then step n is re-solved)",
    default: Some(0.0045),
    range: real(0.0, false, 1.0),
};
/// `solver.initial_steps`.
pub const INITIAL_STEPS: SettingDef = SettingDef {
    name: "initial_steps",
    meaning: "initial number of continuation steps N_i",
    default: Some(1.0),
    range: Range {
        at_most: Some("max_steps"),
        ..whole(1.0, 10_000.0)
    },
};
/// `solver.n_multiple`.
pub const N_MULTIPLE: SettingDef = SettingDef {
    name: "n_multiple",
    meaning: "N_i multiple that triggers a k_i increase and a re-solve",
    default: Some(10.0),
    range: whole(1.0, 10_000.0),
};
/// `solver.clearance_threshold`.
pub const CLEARANCE_THRESHOLD: SettingDef = SettingDef {
    name: "clearance_threshold",
    meaning: "N_i += 1 while min_j g_i^(n+1) over the discrete trajectory is below it",
    default: Some(0.02),
    range: real(0.0, true, 1.0),
};
/// `solver.max_steps`.
pub const MAX_STEPS: SettingDef = SettingDef {
    name: "max_steps",
    meaning: "largest N_i before the continuation gives up (step_limit)",
    default: Some(200.0),
    range: whole(1.0, 10_000.0),
};
/// `solver.max_mesh_points`.
pub const MAX_MESH_POINTS: SettingDef = SettingDef {
    name: "max_mesh_points",
    meaning: "largest BVP mesh (number of points)",
    default: Some(10_000.0),
    range: whole(10.0, 1_000_000.0),
};
/// `solver.max_newton_iterations`.
pub const MAX_NEWTON_ITERATIONS: SettingDef = SettingDef {
    name: "max_newton_iterations",
    meaning: "Newton iterations allowed per nonlinear solve of a BVP",
    default: Some(40.0),
    range: whole(1.0, 1000.0),
};
/// `solver.center_offset`.
pub const CENTER_OFFSET: SettingDef = SettingDef {
    name: "center_offset",
    meaning: "normalised distance below which an obstacle centre counts as on the initial \
              straight line and is moved orthogonally, then enlarged to contain the original \
              (the paper's remedy; 0 disables it)",
    default: Some(0.05),
    range: real(0.0, false, 1.0),
};
/// `solver.max_bisections`.
pub const MAX_BISECTIONS: SettingDef = SettingDef {
    name: "max_bisections",
    meaning: "beyond the paper: retries of a failed BVP through intermediate problems (halving \
              the change of every σ_i and k_i since the last solved problem); 0 is the paper's \
              behaviour",
    default: Some(6.0),
    range: whole(0.0, 20.0),
};
/// `solver.initial_mesh_points`.
pub const INITIAL_MESH_POINTS: SettingDef = SettingDef {
    name: "initial_mesh_points",
    meaning: "points of the uniform mesh of the initial straight-line guess",
    default: Some(21.0),
    range: whole(3.0, 10_000.0),
};
/// `solver.k_floor`.
pub const K_FLOOR: SettingDef = SettingDef {
    name: "k_floor",
    meaning: "floor of k-refinement (after convergence, k_i is lowered toward it while the \
              dense clearance stays ≥ 0)",
    default: Some(1e-5),
    range: Range {
        at_most: Some("initial_k"),
        ..real(0.0, true, 1.0)
    },
};
/// `solver.candidates`.
pub const CANDIDATES: SettingDef = SettingDef {
    name: "candidates",
    meaning: "homotopy classes (or 3D roadmap routes) tried and reported by global",
    default: Some(4.0),
    range: whole(1.0, 32.0),
};
/// `solver.time_limit_s`.
pub const TIME_LIMIT_S: SettingDef = SettingDef {
    name: "time_limit_s",
    meaning: "per-job time limit requested from the service, seconds (the service caps it)",
    default: None,
    range: real(0.0, true, 86_400.0),
};

/// Every numeric setting of the request's `solver` object, in the request's order (the others:
/// `strategy`, `k_refinement`, `alternatives`, are not numbers).
pub const SOLVER: [SettingDef; 15] = [
    TOLERANCE,
    INITIAL_K,
    K_INCREMENT,
    INITIAL_STEPS,
    N_MULTIPLE,
    CLEARANCE_THRESHOLD,
    MAX_STEPS,
    MAX_MESH_POINTS,
    MAX_NEWTON_ITERATIONS,
    CENTER_OFFSET,
    MAX_BISECTIONS,
    INITIAL_MESH_POINTS,
    K_FLOOR,
    CANDIDATES,
    TIME_LIMIT_S,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_default_is_in_its_range_and_each_bound_names_a_setting() {
        for d in SOLVER {
            if let Some(v) = d.default {
                assert!(d.contains(v, None), "{}", d.name);
            }
            if let Some(other) = d.range.at_most {
                assert!(SOLVER.iter().any(|o| o.name == other), "{}", d.name);
            }
        }
        assert!(K_FLOOR.contains(1e-3, Some(0.01)) && !K_FLOOR.contains(0.02, Some(0.01)));
        assert!(!MAX_STEPS.contains(2.5, None) && !TOLERANCE.contains(f64::NAN, None));
    }
}
