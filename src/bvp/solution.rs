//! What a solve returns: its status, the solution with its dense output, the work counts.

use super::mesh;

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

/// Work counters and timings of one call to [`super::solve`].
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
    /// Largest estimated error (relative measure of [`super::Settings::tolerance`]).
    pub max_error_estimate: f64,
    /// Values at the interval midpoints, point-major (`m × n`), optionally followed by the
    /// derivatives there (`m × n` more), used by [`Solution::eval`]; empty when not available
    /// (then `eval` is cubic Hermite). Solutions from [`super::solve`] carry both (`2 m n`).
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

    /// [`Solution::eval_first`] with the interval searched from `*hint` (see
    /// [`mesh::interpolate_first_from`]): the same values, cheaper for sorted `s`.
    pub fn eval_first_from(&self, s: f64, k: usize, hint: &mut usize, out: &mut [f64]) {
        mesh::interpolate_first_from(self.dense(), k.min(self.n), s, hint, out);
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

/// Result of [`super::solve`]: a status, the last iterate (meaningful when converged), statistics.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// How the solve ended.
    pub status: Status,
    /// The last iterate with its dense output: the solution when `status` is `Converged`.
    pub solution: Solution,
    /// Work counts of the solve.
    pub stats: Statistics,
}
