//! What the solver needs of a problem: the two-point BVP with separated boundary conditions.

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
    /// [`Problem::in_domain`] at `(s, y)`, and when it holds, [`Problem::rhs`] there into `f`
    /// (`f` unspecified otherwise). A problem whose domain test computes what `rhs` needs
    /// (the UAV model's `q_i(x) − σ_i`) overrides this to compute it once; the results must
    /// be those of the two calls.
    fn rhs_in_domain(&self, s: f64, y: &[f64], f: &mut [f64]) -> bool {
        if !self.in_domain(s, y) {
            return false;
        }
        self.rhs(s, y, f);
        true
    }
}
