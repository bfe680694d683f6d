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
mod guess;
pub mod mesh;
pub mod newton;
mod problem;
mod settings;
mod solution;

pub use guess::Guess;
pub use newton::Workspace;
pub use problem::Problem;
pub use settings::{Settings, SettingsError};
pub use solution::{Outcome, Solution, Statistics, Status};

/// Solve the BVP from an initial guess.
///
/// `settings` must be valid ([`Settings::validate`]; asserted in debug builds only: the
/// planner's come from a validated request). `Err` only for a guess that does not fit the
/// problem (checked before iterating); every other ending is an [`Outcome`] with its
/// [`Status`]. `cancel` is polled inside Newton (once per iteration).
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
