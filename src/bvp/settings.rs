//! The solver's [`Settings`] (meaning, default, valid range of each), their validation, and
//! that of a [`Guess`] against a [`Problem`].

use super::guess::Guess;
use super::problem::Problem;
use crate::setting;

/// Solver settings. Each field: meaning, default, valid range.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// Requested accuracy: the estimated error of every component at every mesh point
    /// satisfies `|err| ≤ tolerance · (1 + |y|)`. Default and range: [`setting::TOLERANCE`].
    pub tolerance: f64,
    /// Largest mesh (number of points) the solver may use. Default and range:
    /// [`setting::MAX_MESH_POINTS`].
    pub max_mesh_points: usize,
    /// Newton iterations allowed per nonlinear solve. Default and range:
    /// [`setting::MAX_NEWTON_ITERATIONS`].
    pub max_newton_iterations: usize,
    /// Mesh adaptations allowed per call. Default `30`; valid `≥ 1`.
    pub max_mesh_changes: usize,
    /// After a Newton failure (before any mesh was accepted) every interval is halved and
    /// Newton restarted from the guess, at most this many times per call (as in TWPBVP,
    /// which halves a limited number of times). A failure that halving does not cure is
    /// usually a property of the continuous problem (no solution near the guess), so a
    /// small limit makes it come back fast; the mesh of a failed call is at most
    /// `2^max_newton_halvings` times the initial one. Default `2`; valid `≥ 0`.
    pub max_newton_halvings: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            tolerance: setting::TOLERANCE.value(),
            max_mesh_points: setting::MAX_MESH_POINTS.value() as usize,
            max_newton_iterations: setting::MAX_NEWTON_ITERATIONS.value() as usize,
            max_mesh_changes: 30,
            max_newton_halvings: 2,
        }
    }
}

/// Invalid settings or guess, reported before any iteration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingsError {
    /// A setting outside its valid range.
    #[error("setting `{field}` is invalid: {reason}")]
    Setting {
        /// The setting's name.
        field: &'static str,
        /// Why its value is refused.
        reason: String,
    },
    /// The initial guess does not fit the problem.
    #[error("initial guess is invalid: {0}")]
    Guess(String),
}

impl Settings {
    /// Check every field against its range (the request's fields: [`crate::setting`]); the
    /// error names the first violation. For a caller of [`super::solve`] that builds its own
    /// settings: `solve` takes them as valid (the planner's come from a validated request)
    /// and only asserts it in debug builds.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let bad =
            |field: &'static str, reason: String| Err(SettingsError::Setting { field, reason });
        let n = |v: usize| v as f64;
        for (def, v) in [
            (setting::TOLERANCE, self.tolerance),
            (setting::MAX_MESH_POINTS, n(self.max_mesh_points)),
            (
                setting::MAX_NEWTON_ITERATIONS,
                n(self.max_newton_iterations),
            ),
        ] {
            if !def.contains(v, None) {
                return bad(def.name, format!("{v} is outside {}", def.range));
            }
        }
        if self.max_mesh_changes < 1 {
            return bad("max_mesh_changes", "must be at least 1".into());
        }
        Ok(())
    }
}

/// Check that `guess` fits `problem` and `settings`.
pub(crate) fn validate_guess<P: Problem + ?Sized>(
    problem: &P,
    guess: &Guess,
    settings: &Settings,
) -> Result<(), SettingsError> {
    let n = problem.dimension();
    let na = problem.left_bc_count();
    let err = |s: String| Err(SettingsError::Guess(s));
    if n == 0 {
        return err("the problem has dimension 0".into());
    }
    if na > n {
        return err(format!("left_bc_count {na} exceeds the dimension {n}"));
    }
    let pts = guess.mesh.len();
    if pts < 2 {
        return err(format!(
            "the mesh has {pts} point(s); at least 2 are needed"
        ));
    }
    if pts > settings.max_mesh_points {
        return err(format!(
            "the mesh has {pts} points, more than max_mesh_points = {}",
            settings.max_mesh_points
        ));
    }
    if let Some(j) = guess.mesh.iter().position(|v| !v.is_finite()) {
        return err(format!("mesh point {j} is not finite"));
    }
    if let Some(j) = guess.mesh.windows(2).position(|w| w[1] <= w[0]) {
        return err(format!(
            "the mesh is not strictly increasing at point {}",
            j + 1
        ));
    }
    if guess.values.len() != pts * n {
        return err(format!(
            "values has length {}, expected {} (mesh points) × {} (dimension)",
            guess.values.len(),
            pts,
            n
        ));
    }
    if let Some(k) = guess.values.iter().position(|v| !v.is_finite()) {
        return err(format!(
            "value {} of mesh point {} is not finite",
            k % n,
            k / n
        ));
    }
    Ok(())
}
