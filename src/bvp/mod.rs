//! A general two-point boundary value problem solver of the TWPBVPC / TWPBVPLC family.
//!
//! Solves `y'(s) = f(s, y)`, `s ∈ [a, b]`, with separated boundary conditions
//! `g_a(y(a)) = 0` (`n_a` equations) and `g_b(y(b)) = 0` (`n - n_a` equations).
//!
//! This module knows nothing about UAVs: the problem is described by the [`Problem`] trait.
//!
//! INTERFACE CONTRACT (shared with `model` and `continuation`; keep these names):
//! * [`Problem`], [`Settings`], [`Guess`], [`Solution`], [`Status`], [`Statistics`],
//!   [`Outcome`], [`SettingsError`], [`solve`].
//!
//! # Method
//!
//! * Base scheme: 3-stage Lobatto IIIA collocation (order 4) in its mono-implicit
//!   Hermite–Simpson (MIRK4) form, unknowns only at the mesh points ([`collocation`]).
//! * Newton matrix: almost block diagonal, factorised by a staircase LU with row partial
//!   pivoting in `O(m n³)` ([`abd`]); damped Newton with the natural level function and
//!   Jacobian reuse ([`newton`]).
//! * Deferred corrections: with `η⁴` the MIRK4 solution, `η⁶` solves `φ(η⁶) = −ψ⁶(η⁴)`,
//!   `ψ⁶ = φ⁶ − φ` the MIRK6 correction, by simplified Newton on the already-factorised MIRK4
//!   matrix; then one more simplified-Newton step on the same factorisation gives
//!   `η⁸ − η⁶ = −J⁻¹ φ⁸(η⁶)`, `φ⁸` an order-8 mono-implicit formula (5-point Lobatto
//!   quadrature, 6 stages, [`collocation::defect8`]). The solve is accepted when
//!   `|η⁸ − η⁶| / (1 + |η⁶|) ≤ tolerance` at every mesh point, and `η⁶` is returned.
//! * Mesh selection ([`mesh`], driven by `driver`): equidistribution of the per-interval
//!   local truncation errors of the order-6 solution `‖φ⁸_i(η⁶)‖ ∝ h⁷` against a global target,
//!   refining and coarsening in one pass (a global regrid once the solution is resolved, local
//!   splitting/merging before); an accepted but needlessly fine mesh is coarsened (at most
//!   2 intervals into 1) and re-solved, keeping the finer solution if that fails; the solution
//!   is moved to a new mesh with the dense output (or, when `η⁴` and `η⁶` disagree in the
//!   leading digits, the caller's guess is used instead).
//! * Dense output: quintic Hermite per interval through values and derivatives at the mesh
//!   points and at the midpoints (the order-6 midpoint stage of `φ⁸` and `f` there), `O(h⁶)`.
//!
//! Not implemented (yet): TWPBVPLC's conditioning estimate.
//!
//! The submodules are public for testing their kernels; only the items listed in the
//! contract above are stable.

use std::sync::atomic::AtomicBool;

/// `small_dim!(n, |n| { body })`: `body` with `n` bound to a literal for `2 ≤ n ≤ 8` (the body,
/// and the `#[inline(always)]` kernels it calls, are then compiled once per size: loops
/// unrolled, bounds checks hoisted) or to the run-time value otherwise. Same arithmetic, so
/// the same bits. `return` in `body` returns from the enclosing function.
macro_rules! small_dim {
    ($dim:expr, |$n:ident| $body:expr) => {
        small_dim!(@arms $dim, $n, $body; 2 3 4 5 6 7 8)
    };
    (@arms $dim:expr, $n:ident, $body:expr; $($lit:literal)*) => {
        match $dim {
            $($lit => {
                let $n = $lit;
                $body
            })*
            $n => $body,
        }
    };
}

pub mod abd;
pub mod collocation;
mod driver;
pub mod mesh;
pub mod newton;
pub use newton::Workspace;
mod settings;

/// A two-point BVP with separated boundary conditions.
///
/// Dense Jacobians are row-major `rows × n` slices.
pub trait Problem {
    /// Number of unknowns `n`.
    fn dimension(&self) -> usize;
    /// Number of boundary conditions imposed at the left end `a` (the rest, `n - n_a`, at `b`).
    fn left_bc_count(&self) -> usize;
    /// Right-hand side `f(s, y)` written into `f` (length `n`).
    fn rhs(&self, s: f64, y: &[f64], f: &mut [f64]);
    /// Jacobian `∂f/∂y` at `(s, y)`, row-major `n × n`.
    fn jacobian(&self, s: f64, y: &[f64], jac: &mut [f64]);
    /// Left residuals `g_a(y(a))`, length `n_a`.
    fn left_bc(&self, ya: &[f64], r: &mut [f64]);
    /// `∂g_a/∂y(a)`, row-major `n_a × n`.
    fn left_bc_jacobian(&self, ya: &[f64], jac: &mut [f64]);
    /// Right residuals `g_b(y(b))`, length `n - n_a`.
    fn right_bc(&self, yb: &[f64], r: &mut [f64]);
    /// `∂g_b/∂y(b)`, row-major `(n - n_a) × n`.
    fn right_bc_jacobian(&self, yb: &[f64], jac: &mut [f64]);
    /// Whether `y` at `s` is inside the domain where `f` is meaningful (default: everywhere).
    ///
    /// Damped Newton never accepts a step that takes an in-domain iterate out of the domain
    /// (it shortens the step instead). Used by the UAV model to stay on the outside of the
    /// penalty's singular surfaces.
    fn in_domain(&self, _s: f64, _y: &[f64]) -> bool {
        true
    }
}

/// Solver settings. Each field: meaning, default, valid range.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// Requested accuracy: the estimated error of every component at every mesh point
    /// satisfies `|err| ≤ tolerance · (1 + |y|)`. Default `1e-6`; valid `(1e-12, 1e-1]`.
    pub tolerance: f64,
    /// Largest mesh (number of points) the solver may use. Default `10_000`; valid `≥ 10`.
    pub max_mesh_points: usize,
    /// Newton iterations allowed per nonlinear solve. Default `40`; valid `≥ 1`.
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
            tolerance: 1e-6,
            max_mesh_points: 10_000,
            max_newton_iterations: 40,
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

/// An initial guess: a strictly increasing mesh `s_0 = a < … < s_m = b` and values there.
#[derive(Clone, Debug)]
pub struct Guess {
    /// Mesh points (length `m + 1 ≥ 2`).
    pub mesh: Vec<f64>,
    /// Values, point-major: `values[j * n + i]` is component `i` at `mesh[j]`.
    pub values: Vec<f64>,
}

impl Guess {
    /// Guess from a function evaluated on a given mesh.
    pub fn from_fn(n: usize, mesh: Vec<f64>, mut f: impl FnMut(f64, &mut [f64])) -> Self {
        let mut values = vec![0.0; mesh.len() * n];
        for (j, &s) in mesh.iter().enumerate() {
            f(s, &mut values[j * n..(j + 1) * n]);
        }
        Self { mesh, values }
    }

    /// Guess from a previous solution (its own mesh and values).
    pub fn from_solution(sol: &Solution) -> Self {
        Self {
            mesh: sol.mesh.clone(),
            values: sol.values.clone(),
        }
    }
}

/// How a solve ended. Non-convergence is an outcome, not an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Converged to the requested tolerance.
    Converged,
    /// The error estimate could not be met within `max_mesh_points` (or `max_mesh_changes`).
    MeshLimit,
    /// The Newton matrix was numerically singular.
    SingularJacobian,
    /// Damped Newton did not converge in `max_newton_iterations`, or the step became too small.
    NewtonFailure,
    /// The cancellation flag was raised.
    Cancelled,
}

/// Work counters and timings of one call to [`solve`].
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Statistics {
    /// Points of the final mesh.
    pub mesh_points: usize,
    /// Evaluations of `f`, counted per point.
    pub ode_evals: usize,
    /// Evaluations of `∂f/∂y`, counted per point.
    pub jacobian_evals: usize,
    /// Evaluations of the boundary conditions (a left+right pair counts once).
    pub bc_evals: usize,
    /// Newton iterations, over all meshes.
    pub newton_iterations: usize,
    /// Factorisations of the almost-block-diagonal Newton matrix.
    pub factorizations: usize,
    /// Mesh changes (refinements and coarsenings).
    pub mesh_changes: usize,
    /// Simplified-Newton iterations of the deferred correction (each one back-substitution
    /// on an existing factorisation), over all meshes.
    pub correction_iterations: usize,
    /// Wall time of the call, in seconds.
    pub wall_time_s: f64,
}

impl std::ops::AddAssign<&Statistics> for Statistics {
    /// Sum every counter and the wall time (`mesh_points` too: then the final meshes' points
    /// together), as a sequence of solves totals its work.
    fn add_assign(&mut self, s: &Statistics) {
        self.mesh_points += s.mesh_points;
        self.ode_evals += s.ode_evals;
        self.jacobian_evals += s.jacobian_evals;
        self.bc_evals += s.bc_evals;
        self.newton_iterations += s.newton_iterations;
        self.factorizations += s.factorizations;
        self.mesh_changes += s.mesh_changes;
        self.correction_iterations += s.correction_iterations;
        self.wall_time_s += s.wall_time_s;
    }
}

/// The computed solution, with dense output.
#[derive(Clone, Debug)]
pub struct Solution {
    /// Dimension `n`.
    pub n: usize,
    /// Final mesh.
    pub mesh: Vec<f64>,
    /// Values at the mesh, point-major (`values[j * n + i]`).
    pub values: Vec<f64>,
    /// Derivatives `f(s_j, y_j)` at the mesh, point-major.
    pub derivatives: Vec<f64>,
    /// Largest estimated error (relative measure of [`Settings::tolerance`]).
    pub max_error_estimate: f64,
    /// Values at the interval midpoints, point-major (`m × n`), optionally followed by the
    /// derivatives there (`m × n` more), used by [`Solution::eval`]; empty when not available
    /// (then `eval` is cubic Hermite). Solutions from [`solve`] carry both (`2 m n`).
    pub midpoint_values: Vec<f64>,
}

impl Solution {
    /// Value at mesh point `j`.
    pub fn at_mesh(&self, j: usize) -> &[f64] {
        &self.values[j * self.n..(j + 1) * self.n]
    }

    /// Dense output: the continuous solution at `s` (clamped to `[a, b]`), written to `out`.
    ///
    /// Quintic Hermite per interval through the values and derivatives at the mesh and at
    /// the midpoints ([`Solution::midpoint_values`] of length `2 m n`, `O(h⁶)`); quartic
    /// (`O(h⁵)`) with midpoint values only; cubic Hermite (`O(h⁴)`) without.
    pub fn eval(&self, s: f64, out: &mut [f64]) {
        self.eval_first(s, self.n, out);
    }

    /// [`Solution::eval`] of the first `k ≤ n` components (into `out[..k]`).
    pub fn eval_first(&self, s: f64, k: usize, out: &mut [f64]) {
        mesh::interpolate_first(self.dense(), k.min(self.n), s, out);
    }

    /// The dense-output data of this solution.
    pub fn dense(&self) -> mesh::Dense<'_> {
        mesh::Dense {
            mesh: &self.mesh,
            values: &self.values,
            derivs: &self.derivatives,
            mids: &self.midpoint_values,
            n: self.n,
        }
    }
}

impl Solution {
    /// Monomial coefficients in `t ∈ [0, 1]` of the dense output of the first `k` components on
    /// mesh interval `j` (`s = mesh[j] + t (mesh[j+1] − mesh[j])`), into `out[..k]`.
    pub fn interval_coefficients(&self, j: usize, k: usize, out: &mut [[f64; 6]]) {
        mesh::interval_coefficients(self.dense(), k.min(self.n), j, out);
    }
}

/// Result of [`solve`]: a status, the last iterate (meaningful when converged), statistics.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// How the solve ended.
    pub status: Status,
    /// The last iterate with its dense output: the solution when `status` is `Converged`.
    pub solution: Solution,
    /// Work counts of the solve.
    pub stats: Statistics,
}

/// Solve the BVP from an initial guess.
///
/// `Err` only for invalid settings or guess (checked before iterating); every other ending is
/// an [`Outcome`] with its [`Status`]. `cancel` is polled inside Newton (once per iteration).
pub fn solve<P: Problem + ?Sized>(
    problem: &P,
    guess: Guess,
    settings: &Settings,
    cancel: Option<&AtomicBool>,
) -> Result<Outcome, SettingsError> {
    driver::solve(problem, guess, settings, cancel, &mut Workspace::default())
}

/// [`solve`] with the caller's scratch arrays: a sequence of solves (a continuation) reuses
/// one [`Workspace`] instead of allocating and zeroing its arrays per solve. The outcome does
/// not depend on what the workspace held before (every entry is written before it is read).
pub fn solve_in<P: Problem + ?Sized>(
    problem: &P,
    guess: Guess,
    settings: &Settings,
    cancel: Option<&AtomicBool>,
    workspace: &mut Workspace,
) -> Result<Outcome, SettingsError> {
    driver::solve(problem, guess, settings, cancel, workspace)
}
