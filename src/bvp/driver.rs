//! The adaptive loop: Newton on a mesh → deferred correction → accept / re-mesh.
//!
//! Per mesh, with `E = max |η⁸ − η⁶| / (1 + |η⁶|)` (global estimate for the returned `η⁶`),
//! `d_i` the scaled local truncation errors of the order-6 solution `‖φ⁸_i(η⁶)‖ ∝ h⁷` and
//! `S = Σ d_i`, the target for the order-6 equidistribution of [`super::mesh`] is
//! `T = 0.4 tol · min(S / E, 3)`: `S` predicts the global error of a well-conditioned
//! problem, and the observed ratio `S / E` corrects for amplification (`E > S`, aim lower)
//! or damping (`E < S`, aim higher, at most 3×).
//!
//! * `E ≤ tol`: accepted. If the equidistributing regrid (merging at most 2 intervals into
//!   one) has at most 80 % of the points, the solution is moved to it and re-solved; if that
//!   re-solve is not accepted, the previous accepted solution is returned.
//! * `E > tol`: refine and coarsen in the same pass: by a global equidistributing regrid
//!   ([`super::mesh::regrid`]) when `E ≤ 10 tol` and no interval needs more than `MAX_SPLIT`
//!   pieces (close to acceptance, e.g. warm starts: keeps the mesh from drifting upwards),
//!   else by local splitting/merging ([`super::mesh::select`]). When `|η⁶ − η⁴| > 0.1` the
//!   discrete solution is meaningless and the new mesh starts from the caller's guess.
//! * Newton failure on a mesh: halve every interval and start again from the guess (as the
//!   TWPBVP codes do), at most [`Settings::max_newton_halvings`] times per call and while mesh
//!   changes and points remain.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use super::collocation::{defect6, defect8, eval_f_mesh, residual, Defect8Out};
use super::guess::Guess;
use super::mesh::{
    interpolate_first_from, piece_counts_order, regrid, regrid_clamped, select, Dense, MAX_SPLIT,
};
use super::newton::{newton, norms, NewtonEnd, Stop, Workspace};
use super::problem::Problem;
use super::settings::validate_guess;
use super::settings::{Settings, SettingsError};
use super::solution::{Outcome, Solution, Statistics, Status};

/// Newton stops when the weighted max-norm correction is below this fraction of `tol`.
const NEWTON_TOL_FACTOR: f64 = 0.1;
/// The deferred-correction iteration stops below this fraction of `tol`.
const DC_TOL_FACTOR: f64 = 0.01;
/// Equidistribution target as a fraction of `tol` (before the `S / E` correction).
const TARGET_FACTOR: f64 = 0.4;
/// Largest upward correction `S / E` of the target.
const MAX_SUM_RATIO: f64 = 3.0;
/// A failed mesh is regridded globally only when its estimate is within this factor of
/// `tol` (close to acceptance, typically a warm start); farther away the local estimates are
/// pre-asymptotic and local splitting/merging is more robust.
const REGRID_BELOW: f64 = 10.0;
/// An accepted mesh is coarsened and re-solved when the equidistributing regrid has at most
/// this fraction of its points.
const COARSEN_BELOW: f64 = 0.8;
/// Coarsening after acceptance merges at most about `1 / COARSEN_LO` intervals into one
/// (the `h⁷` scaling of the local estimates is not trusted over larger factors).
const COARSEN_LO: f64 = 0.5;
/// Above this order-4 estimate `|η⁶ − η⁴|` a refined mesh restarts from the caller's guess.
const UNRESOLVED: f64 = 0.1;
/// Most simplified-Newton iterations of the deferred correction.
const MAX_DC_ITERATIONS: usize = 4;

fn solution_at<P: Problem + ?Sized>(
    p: &P,
    mesh: &[f64],
    y: &[f64],
    ws: &mut Workspace,
    err: f64,
    stats: &mut Statistics,
) -> Solution {
    let n = p.dimension();
    let m = mesh.len() - 1;
    eval_f_mesh(p, mesh, y, &mut ws.bufs, stats);
    Solution {
        n,
        mesh: mesh.to_vec(),
        values: y.to_vec(),
        derivatives: ws.bufs.f[..(m + 1) * n].to_vec(),
        max_error_estimate: err,
        midpoint_values: Vec::new(),
    }
}

pub(super) fn solve<P: Problem + ?Sized>(
    p: &P,
    guess: Guess,
    settings: &Settings,
    cancel: Option<&AtomicBool>,
    ws: &mut Workspace,
) -> Result<Outcome, SettingsError> {
    let start = Instant::now();
    // The settings are valid (a precondition: the planner's come from a validated request).
    debug_assert_eq!(settings.validate(), Ok(()));
    validate_guess(p, &guess, settings)?;
    let mut run = Adaptive::new(p, guess, settings, cancel, ws);
    let (status, solution) = loop {
        if let Next::Done(status, solution) = run.step() {
            break (status, solution);
        }
    };
    let mut stats = run.stats;
    stats.mesh_points = solution.mesh.len();
    stats.wall_time_s = start.elapsed().as_secs_f64();
    Ok(Outcome {
        status,
        solution,
        stats,
    })
}

/// What one mesh of the adaptive loop decided: solve on the next mesh, or end with this.
enum Next {
    Mesh,
    Done(Status, Solution),
}

/// The state of the adaptive loop between meshes.
struct Adaptive<'a, P: Problem + ?Sized> {
    p: &'a P,
    settings: &'a Settings,
    cancel: Option<&'a AtomicBool>,
    ws: &'a mut Workspace,
    n: usize,
    na: usize,
    tol: f64,
    stats: Statistics,
    grid: Vec<f64>,
    y: Vec<f64>,
    /// The caller's guess, for restarts from meshes whose solution is meaningless.
    grid0: Vec<f64>,
    y0: Vec<f64>,
    /// The last accepted solution while a coarsened mesh is tried.
    accepted: Option<Solution>,
    new_grid: Vec<f64>,
    halvings: usize,
}

impl<'a, P: Problem + ?Sized> Adaptive<'a, P> {
    fn new(
        p: &'a P,
        guess: Guess,
        settings: &'a Settings,
        cancel: Option<&'a AtomicBool>,
        ws: &'a mut Workspace,
    ) -> Self {
        let Guess {
            mesh: grid,
            values: y,
        } = guess;
        let (grid0, y0) = (grid.clone(), y.clone());
        let new_grid = Vec::with_capacity(grid.len());
        Self {
            p,
            settings,
            cancel,
            ws,
            n: p.dimension(),
            na: p.left_bc_count(),
            tol: settings.tolerance,
            stats: Statistics::default(),
            grid,
            y,
            grid0,
            y0,
            accepted: None,
            new_grid,
            halvings: 0,
        }
    }

    /// Newton on the current mesh, then the step its end calls for.
    fn step(&mut self) -> Next {
        let m = self.grid.len() - 1;
        self.ws.resize(self.n, self.na, m);
        let y_start = if self.accepted.is_none() {
            Some(self.y.clone())
        } else {
            None
        };
        let end = newton(
            self.p,
            &self.grid,
            &mut self.y,
            self.ws,
            Stop {
                max_iter: self.settings.max_newton_iterations,
                tol: NEWTON_TOL_FACTOR * self.tol,
                cancel: self.cancel,
            },
            &mut self.stats,
        );
        match end {
            NewtonEnd::Converged => self.corrected(m),
            NewtonEnd::Cancelled => Next::Done(Status::Cancelled, self.current(f64::INFINITY)),
            NewtonEnd::Singular | NewtonEnd::Failure => self.newton_failed(end, m, y_start),
        }
    }

    /// The current iterate as a solution with error estimate `err`.
    fn current(&mut self, err: f64) -> Solution {
        solution_at(self.p, &self.grid, &self.y, self.ws, err, &mut self.stats)
    }

    /// `new_grid` becomes the mesh.
    fn swap_grids(&mut self) {
        std::mem::swap(&mut self.grid, &mut self.new_grid);
        self.stats.mesh_changes += 1;
    }

    /// After Newton failed on a mesh of `m` intervals (started from `y_start`): the accepted
    /// solution if any, else every interval halved and Newton restarted, while allowed.
    fn newton_failed(&mut self, end: NewtonEnd, m: usize, y_start: Option<Vec<f64>>) -> Next {
        if let Some(acc) = self.accepted.take() {
            return Next::Done(Status::Converged, acc);
        }
        let status = if end == NewtonEnd::Singular {
            Status::SingularJacobian
        } else {
            Status::NewtonFailure
        };
        let can_retry = end == NewtonEnd::Failure
            && self.halvings < self.settings.max_newton_halvings
            && self.stats.mesh_changes < self.settings.max_mesh_changes
            && 2 * m < self.settings.max_mesh_points;
        if !can_retry {
            return Next::Done(status, self.current(f64::INFINITY));
        }
        // Halve every interval; restart from the (linearly interpolated) guess.
        let y0 = y_start.expect("kept while nothing is accepted");
        halve_all(&self.grid, &mut self.new_grid);
        linear_onto(&self.grid, &y0, self.n, &self.new_grid, &mut self.y);
        self.swap_grids();
        self.halvings += 1;
        Next::Mesh
    }

    /// After Newton converged on a mesh of `m` intervals: the deferred corrections, the
    /// error estimate, then acceptance or the next mesh.
    fn corrected(&mut self, m: usize) -> Next {
        let (p, n, tol) = (self.p, self.n, self.tol);
        let err4 = correct6(p, &self.grid, &mut self.y, self.ws, tol, &mut self.stats);
        let err = estimate8(p, &self.grid, &self.y, self.ws, &mut self.stats);
        if !err.is_finite() {
            return Next::Done(Status::NewtonFailure, self.current(err));
        }
        let dmax = self.pieces(err, err4);
        let sol = Solution {
            n,
            mesh: self.grid.clone(),
            values: self.y.clone(),
            derivatives: self.ws.bufs.f[..(m + 1) * n].to_vec(),
            max_error_estimate: err,
            midpoint_values: self.ws.mids[..2 * m * n].to_vec(),
        };
        if err <= tol {
            self.accept(sol)
        } else {
            self.refine(sol, err, err4, dmax)
        }
    }

    /// The order-6 equidistribution of the local estimates into `ws.pieces` (see the module
    /// docs for the target); returns the largest local estimate.
    fn pieces(&mut self, err: f64, err4: f64) -> f64 {
        let ws = &mut *self.ws;
        let dmax = ws.local6.iter().fold(0.0f64, |a, &b| a.max(b));
        let dsum: f64 = ws.local6.iter().sum();
        let target = TARGET_FACTOR * self.tol * (dsum / err).min(MAX_SUM_RATIO);
        piece_counts_order(&ws.local6, target.max(f64::MIN_POSITIVE), 6, &mut ws.pieces);
        tracing::debug!(
            points = self.grid.len(),
            err,
            err4,
            dmax,
            dsum,
            newton = self.stats.newton_iterations,
            "bvp mesh"
        );
        dmax
    }

    /// An accepted solution: returned, or kept while a coarser equidistributing mesh (at most
    /// `COARSEN_BELOW` of the points) is tried.
    fn accept(&mut self, sol: Solution) -> Next {
        if self.stats.mesh_changes < self.settings.max_mesh_changes {
            regrid_clamped(
                &self.grid,
                &self.ws.pieces,
                COARSEN_LO,
                MAX_SPLIT as f64,
                &mut self.new_grid,
            );
            if self.new_grid.len() >= 3
                && COARSEN_BELOW * self.grid.len() as f64 >= self.new_grid.len() as f64
            {
                transfer(&sol, &self.new_grid, &mut self.y);
                self.swap_grids();
                self.accepted = Some(sol);
                return Next::Mesh;
            }
        }
        Next::Done(Status::Converged, sol)
    }

    /// A solution that missed the tolerance: the next mesh and the start on it, within the
    /// limits.
    fn refine(&mut self, sol: Solution, err: f64, err4: f64, dmax: f64) -> Next {
        if let Some(acc) = self.accepted.take() {
            // A coarsened mesh did not meet the tolerance: keep the finer accepted solution.
            return Next::Done(Status::Converged, acc);
        }
        if self.stats.mesh_changes >= self.settings.max_mesh_changes {
            return Next::Done(Status::MeshLimit, sol);
        }
        let resolved = err <= REGRID_BELOW * self.tol;
        next_mesh(&self.grid, self.ws, resolved, dmax, &mut self.new_grid);
        if self.new_grid.len() > self.settings.max_mesh_points {
            return Next::Done(Status::MeshLimit, sol);
        }
        if err4 > UNRESOLVED {
            // The order-4 and order-6 solutions disagree in the leading digits: the discrete
            // solution is meaningless (a feature the mesh cannot see) and a worse start than
            // the caller's guess.
            linear_onto(&self.grid0, &self.y0, self.n, &self.new_grid, &mut self.y);
        } else {
            transfer(&sol, &self.new_grid, &mut self.y);
        }
        self.swap_grids();
        Next::Mesh
    }
}

/// The deferred correction of order 6 from Newton's last iterate `y` (`η⁴ = y + ws.dx`, the
/// residual, `f` and midpoints at `y` in `ws`): `y` becomes `η⁶`. Returns the order-4
/// estimate `max |η⁶ − η⁴| / (1 + |η⁶|)`.
fn correct6<P: Problem + ?Sized>(
    p: &P,
    grid: &[f64],
    y: &mut [f64],
    ws: &mut Workspace,
    tol: f64,
    stats: &mut Statistics,
) -> f64 {
    // Deferred correction: φ(η⁶) = −ψ(η⁴) by simplified Newton on the factorised matrix,
    // started from Newton's last iterate Y (residual, f and midpoints already known there):
    // η⁴ = Y + ΔY, and ψ is evaluated at Y (|Y − η⁴| ≤ tol/10, ψ' = O(h⁵)).
    for ((e, a), d) in ws.eta4.iter_mut().zip(y.iter()).zip(&ws.dx) {
        *e = a + d;
    }
    defect6(p, grid, y, &mut ws.bufs, &mut ws.psi, &mut ws.local, stats);
    for it in 0..MAX_DC_ITERATIONS {
        stats.correction_iterations += 1;
        for (r, q) in ws.res.iter_mut().zip(&ws.psi) {
            *r += q;
        }
        ws.dx.copy_from_slice(&ws.res);
        ws.abd.solve(&mut ws.dx);
        for (a, d) in y.iter_mut().zip(&ws.dx) {
            *a -= d;
        }
        let (_, step) = norms(&ws.dx, y);
        if step <= DC_TOL_FACTOR * tol || it + 1 == MAX_DC_ITERATIONS {
            break;
        }
        residual(p, grid, y, &mut ws.bufs, &mut ws.res, false, stats);
    }
    // The order-4 estimate |η⁶ − η⁴| (diagnostics only).
    let mut err4 = 0.0f64;
    for (a, b) in y.iter().zip(&ws.eta4) {
        err4 = err4.max((a - b).abs() / (1.0 + a.abs()));
    }
    err4
}

/// The error estimate of `η⁶ = y`: `max |η⁸ − η⁶| / (1 + |η⁶|)`; leaves the local estimates in
/// `ws.local6`, the dense-output midpoint data in `ws.mids` and `f` at `y` in `ws.bufs`.
fn estimate8<P: Problem + ?Sized>(
    p: &P,
    grid: &[f64],
    y: &[f64],
    ws: &mut Workspace,
    stats: &mut Statistics,
) -> f64 {
    // Order-8 correction: η⁸ − η⁶ = −J⁻¹ φ⁸(η⁶) (one simplified-Newton step on the
    // factorised MIRK4 matrix, from η⁶: φ(η⁶) + ψ⁸(η⁶) = φ⁸(η⁶)).
    eval_f_mesh(p, grid, y, &mut ws.bufs, stats);
    let out = Defect8Out {
        phi8: &mut ws.psi,
        local: &mut ws.local6,
        mids: &mut ws.mids,
    };
    defect8(p, grid, y, &mut ws.bufs, out, stats);
    stats.correction_iterations += 1;
    ws.dx.copy_from_slice(&ws.psi);
    ws.abd.solve(&mut ws.dx);
    let mut err = 0.0f64;
    for (d, a) in ws.dx.iter().zip(y) {
        err = err.max(d.abs() / (1.0 + a.abs()));
    }
    err
}

/// The mesh after one whose estimate missed the tolerance, into `out`: a global regrid when
/// the solution is `resolved`, local splitting and merging otherwise; if neither splits, the
/// intervals carrying the largest local errors (`≥ dmax / 10`) are halved.
fn next_mesh(grid: &[f64], ws: &Workspace, resolved: bool, dmax: f64, out: &mut Vec<f64>) {
    let resolved = resolved && ws.pieces.iter().all(|&w| w <= MAX_SPLIT as f64);
    let split = if resolved {
        regrid(grid, &ws.pieces, out);
        usize::from(out.len() > grid.len())
    } else {
        select(grid, &ws.local6, &ws.pieces, true, out)
    };
    if split == 0 {
        // The local estimates do not explain the global one: halve the intervals that
        // carry the largest local errors.
        let thr = 0.1 * dmax;
        out.clear();
        for (i, w) in grid.windows(2).enumerate() {
            out.push(w[0]);
            if ws.local6[i] >= thr {
                out.push(0.5 * (w[0] + w[1]));
            }
        }
        out.push(grid[grid.len() - 1]);
    }
}

/// Every interval of `grid` halved, into `out`.
fn halve_all(grid: &[f64], out: &mut Vec<f64>) {
    out.clear();
    for w in grid.windows(2) {
        out.push(w[0]);
        out.push(0.5 * (w[0] + w[1]));
    }
    out.push(grid[grid.len() - 1]);
}

/// The piecewise-linear interpolant of `(grid0, y0)` (`n` components) on `grid`, into `y`.
fn linear_onto(grid0: &[f64], y0: &[f64], n: usize, grid: &[f64], y: &mut Vec<f64>) {
    y.resize(grid.len() * n, 0.0);
    let mut hint = 0;
    for (j, &s) in grid.iter().enumerate() {
        let out = &mut y[j * n..(j + 1) * n];
        interpolate_first_from(Dense::linear(grid0, y0, n), n, s, &mut hint, out);
    }
}

/// Values of `sol` on `grid` (dense output) into `y`.
fn transfer(sol: &Solution, grid: &[f64], y: &mut Vec<f64>) {
    let n = sol.n;
    y.resize(grid.len() * n, 0.0);
    let mut hint = 0;
    for (j, &s) in grid.iter().enumerate() {
        sol.eval_first_from(s, n, &mut hint, &mut y[j * n..(j + 1) * n]);
    }
}
