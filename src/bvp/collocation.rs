//! Discretisation kernels: the order-4 Lobatto IIIA (MIRK4, Hermite–Simpson) residual and its
//! analytic Jacobian blocks, the order-6 MIRK defect used by the deferred correction, and the
//! order-5 midpoint values used by the dense output.
//!
//! Notation (per interval `i`, `h = s_{i+1} − s_i`, `f_i = f(s_i, y_i)`, `J = ∂f/∂y`):
//!
//! * MIRK4 (3-stage Lobatto IIIA collocation, mono-implicit form):
//!   `y_{i+1/2} = (y_i + y_{i+1})/2 − h/8 (f_{i+1} − f_i)`,
//!   `φ_i = y_{i+1} − y_i − h/6 (f_i + 4 f_{i+1/2} + f_{i+1})`.
//! * Blocks (`J_m = J(s_i + h/2, y_{i+1/2})`):
//!   `A_i = ∂φ_i/∂y_i     = −I − h/6 J_i     − h/3 J_m − h²/12 J_m J_i`,
//!   `C_i = ∂φ_i/∂y_{i+1} =  I − h/6 J_{i+1} − h/3 J_m + h²/12 J_m J_{i+1}`.
//! * MIRK6 (5 stages, Boole quadrature; the order-6 scheme of the TWPBVP family):
//!   `Y_3 = 27/32 y_i + 5/32 y_{i+1} + h (9/64 f_i − 3/64 f_{i+1})`   at `s_i + h/4`,
//!   `Y_4 = 5/32 y_i + 27/32 y_{i+1} + h (3/64 f_i − 9/64 f_{i+1})`   at `s_i + 3h/4`,
//!   `Y_5 = (y_i + y_{i+1})/2 + h (−5/24 f_i + 5/24 f_{i+1} + 2/3 f_3 − 2/3 f_4)` at `s_i + h/2`,
//!   `φ⁶_i = y_{i+1} − y_i − h (7/90 (f_i + f_{i+1}) + 16/45 (f_3 + f_4) + 2/15 f_5)`.
//!   Its stability function is `e^z + z⁷/100800 + …`.
//! * Deferred-correction operator `ψ_i = φ⁶_i − φ_i = h (S⁴_i − S⁶_i)` (the `y` terms cancel),
//!   `S⁴, S⁶` the two quadratures above. `ψ_i(y) = O(h⁵)` is the local truncation error of
//!   MIRK4.
//! * Dense-output midpoint (exact for quintics when `f` is exact):
//!   `y_{i+1/2} ≈ (y_i + y_{i+1})/2 + h/24 (f_i − f_{i+1}) + h/6 (f_3 − f_4)`.
//!
//! The residual vector has the Newton matrix's row ordering:
//! `[g_a (n_a) | φ_0 (n) | … | φ_{m−1} (n) | g_b (n_b)]`, total `n (m + 1)`.

use super::abd::Abd;
use super::problem::Problem;
use super::solution::Statistics;

/// Per-mesh scratch arrays of the kernels (sized by [`Buffers::resize`]).
#[derive(Debug, Clone, Default)]
pub struct Buffers {
    /// `f` at the mesh points, `(m+1) × n`.
    pub f: Vec<f64>,
    /// MIRK4 midpoints `y_{i+1/2}`, `m × n`.
    pub ymid: Vec<f64>,
    /// `f` at the midpoints, `m × n`.
    pub fmid: Vec<f64>,
    /// `∂f/∂y` at the mesh points, `(m+1) × n²`.
    pub jac: Vec<f64>,
    /// Scratch `n²` matrices and `n` vectors.
    jm: Vec<f64>,
    t1: Vec<f64>,
    y3: Vec<f64>,
    y4: Vec<f64>,
    f3: Vec<f64>,
    f4: Vec<f64>,
    y5: Vec<f64>,
    f5: Vec<f64>,
    y6: Vec<f64>,
    f6: Vec<f64>,
    y7: Vec<f64>,
    f7: Vec<f64>,
}

impl Buffers {
    /// Size for dimension `n` and `m` intervals.
    pub fn resize(&mut self, n: usize, m: usize) {
        self.f.resize((m + 1) * n, 0.0);
        self.ymid.resize(m * n, 0.0);
        self.fmid.resize(m * n, 0.0);
        self.jac.resize((m + 1) * n * n, 0.0);
        self.jm.resize(n * n, 0.0);
        self.t1.resize(n * n, 0.0);
        for v in [
            &mut self.y3,
            &mut self.y4,
            &mut self.f3,
            &mut self.f4,
            &mut self.y5,
            &mut self.f5,
            &mut self.y6,
            &mut self.f6,
            &mut self.y7,
            &mut self.f7,
        ] {
            v.resize(n, 0.0);
        }
    }
}

/// Evaluate `f` at all mesh points of `y` into `b.f`.
pub fn eval_f_mesh<P: Problem + ?Sized>(
    p: &P,
    mesh: &[f64],
    y: &[f64],
    b: &mut Buffers,
    stats: &mut Statistics,
) {
    let n = p.dimension();
    for (j, &s) in mesh.iter().enumerate() {
        p.rhs(s, &y[j * n..(j + 1) * n], &mut b.f[j * n..(j + 1) * n]);
    }
    stats.ode_evals += mesh.len();
}

/// MIRK4 residual `F(y)` into `res` (ordering in the module doc); fills `b.f`, `b.ymid`,
/// `b.fmid`. With `check_domain`, returns `false` as soon as a mesh point or a midpoint is
/// outside [`Problem::in_domain`] (each point tested and evaluated in one
/// [`Problem::rhs_in_domain`] call; the evaluations made before are counted). Also `false`
/// when the residual is not finite.
pub fn residual<P: Problem + ?Sized>(
    p: &P,
    mesh: &[f64],
    y: &[f64],
    b: &mut Buffers,
    res: &mut [f64],
    check_domain: bool,
    stats: &mut Statistics,
) -> bool {
    small_dim!(p.dimension(), |n| {
        let na = p.left_bc_count();
        let m = mesh.len() - 1;
        if check_domain {
            for (j, &s) in mesh.iter().enumerate() {
                let (yj, fj) = (&y[j * n..(j + 1) * n], &mut b.f[j * n..(j + 1) * n]);
                if !p.rhs_in_domain(s, yj, fj) {
                    stats.ode_evals += j;
                    return false;
                }
            }
            stats.ode_evals += mesh.len();
        } else {
            eval_f_mesh(p, mesh, y, b, stats);
        }
        for i in 0..m {
            let h = mesh[i + 1] - mesh[i];
            let (y0, y1) = (&y[i * n..(i + 1) * n], &y[(i + 1) * n..(i + 2) * n]);
            let (f0, f1) = (&b.f[i * n..(i + 1) * n], &b.f[(i + 1) * n..(i + 2) * n]);
            let ym = &mut b.ymid[i * n..(i + 1) * n];
            for k in 0..n {
                ym[k] = 0.5 * (y0[k] + y1[k]) - h / 8.0 * (f1[k] - f0[k]);
            }
            let sm = mesh[i] + 0.5 * h;
            let fm = &mut b.fmid[i * n..(i + 1) * n];
            if !check_domain {
                p.rhs(sm, ym, fm);
            } else if !p.rhs_in_domain(sm, ym, fm) {
                stats.ode_evals += i;
                return false;
            }
        }
        stats.ode_evals += m;
        for i in 0..m {
            let h = mesh[i + 1] - mesh[i];
            let (y0, y1) = (&y[i * n..(i + 1) * n], &y[(i + 1) * n..(i + 2) * n]);
            let (f0, f1) = (&b.f[i * n..(i + 1) * n], &b.f[(i + 1) * n..(i + 2) * n]);
            let fm = &b.fmid[i * n..(i + 1) * n];
            let r = &mut res[na + i * n..na + (i + 1) * n];
            for k in 0..n {
                r[k] = y1[k] - y0[k] - h / 6.0 * (f0[k] + 4.0 * fm[k] + f1[k]);
            }
        }
        p.left_bc(&y[..n], &mut res[..na]);
        p.right_bc(&y[m * n..], &mut res[na + m * n..]);
        stats.bc_evals += 1;
        res.iter().all(|v| v.is_finite())
    })
}

/// Assemble the Newton matrix at `y` into `abd` (needs `b.ymid` from [`residual`] at `y`).
///
/// Evaluates `∂f/∂y` at the `m + 1` mesh points and the `m` midpoints.
pub fn assemble<P: Problem + ?Sized>(
    p: &P,
    mesh: &[f64],
    y: &[f64],
    b: &mut Buffers,
    abd: &mut Abd,
    stats: &mut Statistics,
) {
    small_dim!(p.dimension(), |n| {
        let na = p.left_bc_count();
        let m = mesh.len() - 1;
        let nn = n * n;
        for (j, &s) in mesh.iter().enumerate() {
            p.jacobian(s, &y[j * n..(j + 1) * n], &mut b.jac[j * nn..(j + 1) * nn]);
        }
        // Left BC rows (stride 2n, zeros in the y_1 columns).
        p.left_bc_jacobian(&y[..n], &mut b.t1[..na * n]);
        {
            let l = abd.left_rows_mut();
            for r in 0..na {
                l[r * 2 * n..r * 2 * n + n].copy_from_slice(&b.t1[r * n..(r + 1) * n]);
                l[r * 2 * n + n..(r + 1) * 2 * n].fill(0.0);
            }
        }
        p.right_bc_jacobian(&y[m * n..], abd.right_rows_mut());
        stats.bc_evals += 1;
        for i in 0..m {
            let h = mesh[i + 1] - mesh[i];
            let sm = mesh[i] + 0.5 * h;
            p.jacobian(sm, &b.ymid[i * n..(i + 1) * n], &mut b.jm);
            let ji = &b.jac[i * nn..(i + 1) * nn];
            let jn = &b.jac[(i + 1) * nn..(i + 2) * nn];
            interval_block(n, h, ji, jn, &b.jm, abd.interval_rows_mut(i));
        }
        stats.jacobian_evals += 2 * m + 1;
    })
}

/// The Newton-matrix rows `[A_i | C_i]` (`n × 2n`, into `blk`) of an interval of length `h`,
/// from `∂f/∂y` at its ends (`ji`, `jn`) and at its midpoint (`jm`).
#[inline(always)]
fn interval_block(n: usize, h: f64, ji: &[f64], jn: &[f64], jm: &[f64], blk: &mut [f64]) {
    let (c6, c3, c12) = (h / 6.0, h / 3.0, h * h / 12.0);
    for r in 0..n {
        // Row r of A_i and C_i: start from −h/6 J − h/3 J_m ± I, then add ∓h²/12 (J_m J).
        let (ra, rc) = blk[r * 2 * n..(r + 1) * 2 * n].split_at_mut(n);
        let jmr = &jm[r * n..(r + 1) * n];
        for c in 0..n {
            let id = if r == c { 1.0 } else { 0.0 };
            ra[c] = -id - c6 * ji[r * n + c] - c3 * jmr[c];
            rc[c] = id - c6 * jn[r * n + c] - c3 * jmr[c];
        }
        for (k, &a) in jmr.iter().enumerate() {
            if a != 0.0 {
                let (ai, an) = (c12 * a, c12 * a);
                for (x, v) in ra.iter_mut().zip(&ji[k * n..(k + 1) * n]) {
                    *x -= ai * v;
                }
                for (x, v) in rc.iter_mut().zip(&jn[k * n..(k + 1) * n]) {
                    *x += an * v;
                }
            }
        }
    }
}

/// One mesh interval as the higher-order kernels see it: where it starts, its length, and
/// `y`, `f` at both ends.
#[derive(Clone, Copy)]
struct Interval<'a> {
    s0: f64,
    h: f64,
    y0: &'a [f64],
    y1: &'a [f64],
    f0: &'a [f64],
    f1: &'a [f64],
}

impl<'a> Interval<'a> {
    /// Interval `i` of `mesh`, with `y` and `f` at the mesh points (`n` values each).
    #[inline(always)]
    fn of(mesh: &[f64], y: &'a [f64], f: &'a [f64], n: usize, i: usize) -> Self {
        Self {
            s0: mesh[i],
            h: mesh[i + 1] - mesh[i],
            y0: &y[i * n..(i + 1) * n],
            y1: &y[(i + 1) * n..(i + 2) * n],
            f0: &f[i * n..(i + 1) * n],
            f1: &f[(i + 1) * n..(i + 2) * n],
        }
    }
}

/// The MIRK6 stages `Y_3, Y_4` of an interval and `f` there (into the buffers' scratch).
#[inline(always)]
fn stages34<P: Problem + ?Sized>(p: &P, iv: &Interval, b: &mut Buffers) {
    let Interval {
        s0,
        h,
        y0,
        y1,
        f0,
        f1,
    } = *iv;
    let n = y0.len();
    for k in 0..n {
        b.y3[k] = 27.0 / 32.0 * y0[k]
            + 5.0 / 32.0 * y1[k]
            + h * (9.0 / 64.0 * f0[k] - 3.0 / 64.0 * f1[k]);
        b.y4[k] = 5.0 / 32.0 * y0[k]
            + 27.0 / 32.0 * y1[k]
            + h * (3.0 / 64.0 * f0[k] - 9.0 / 64.0 * f1[k]);
    }
    p.rhs(s0 + 0.25 * h, &b.y3, &mut b.f3);
    p.rhs(s0 + 0.75 * h, &b.y4, &mut b.f4);
}

/// Deferred-correction operator `ψ = φ⁶ − φ` at `y` into `psi` (residual ordering; zero in
/// the BC rows). Needs `b.f` and `b.fmid` at `y` (from [`residual`]). Returns the per-interval
/// scaled size `max_k |ψ_{i,k}| / (1 + max(|y_{i,k}|, |y_{i+1,k}|))` in `local`.
pub fn defect6<P: Problem + ?Sized>(
    p: &P,
    mesh: &[f64],
    y: &[f64],
    b: &mut Buffers,
    psi: &mut [f64],
    local: &mut [f64],
    stats: &mut Statistics,
) {
    let n = p.dimension();
    let na = p.left_bc_count();
    let m = mesh.len() - 1;
    psi[..na].fill(0.0);
    psi[na + m * n..].fill(0.0);
    for i in 0..m {
        // Move `f` out of the buffers (no allocation) so the stages can borrow both.
        let f = std::mem::take(&mut b.f);
        let iv = Interval::of(mesh, y, &f, n, i);
        let Interval {
            s0,
            h,
            y0,
            y1,
            f0,
            f1,
        } = iv;
        stages34(p, &iv, b);
        for k in 0..n {
            b.y5[k] = 0.5 * (y0[k] + y1[k])
                + h * (-5.0 / 24.0 * f0[k] + 5.0 / 24.0 * f1[k] + 2.0 / 3.0 * (b.f3[k] - b.f4[k]));
        }
        p.rhs(s0 + 0.5 * h, &b.y5, &mut b.f5);
        let fm = &b.fmid[i * n..(i + 1) * n];
        let out = &mut psi[na + i * n..na + (i + 1) * n];
        let mut worst = 0.0f64;
        for k in 0..n {
            let s4 = (f0[k] + 4.0 * fm[k] + f1[k]) / 6.0;
            let s6 = 7.0 / 90.0 * (f0[k] + f1[k])
                + 16.0 / 45.0 * (b.f3[k] + b.f4[k])
                + 2.0 / 15.0 * b.f5[k];
            out[k] = h * (s4 - s6);
            let scale = 1.0 + y0[k].abs().max(y1[k].abs());
            worst = worst.max(out[k].abs() / scale);
        }
        local[i] = worst;
        b.f = f;
    }
    stats.ode_evals += 3 * m;
}

/// Order-5 midpoint values for the dense output into `mid` (`m × n`); needs `b.f` at `y`.
pub fn midpoints<P: Problem + ?Sized>(
    p: &P,
    mesh: &[f64],
    y: &[f64],
    b: &mut Buffers,
    mid: &mut [f64],
    stats: &mut Statistics,
) {
    let n = p.dimension();
    let m = mesh.len() - 1;
    let f = std::mem::take(&mut b.f);
    for i in 0..m {
        let iv = Interval::of(mesh, y, &f, n, i);
        let Interval {
            h, y0, y1, f0, f1, ..
        } = iv;
        stages34(p, &iv, b);
        for k in 0..n {
            mid[i * n + k] =
                0.5 * (y0[k] + y1[k]) + h * ((f0[k] - f1[k]) / 24.0 + (b.f3[k] - b.f4[k]) / 6.0);
        }
    }
    b.f = f;
    stats.ode_evals += 2 * m;
}

/// `√21` (the interior 5-point Lobatto nodes are `½ ± √21/14`).
const S21: f64 = 4.582_575_694_955_84;
/// Order-8 defect coefficients (module doc): stage `Y₊` at `½ + √21/14`.
const D8_V: f64 = 0.5 + 69.0 * S21 / 686.0;
const D8_X0: f64 = 13.0 / 294.0 - 8.0 * S21 / 1029.0;
const D8_X1: f64 = -13.0 / 294.0 - 8.0 * S21 / 1029.0;
const D8_XA: f64 = -8.0 / 147.0 - 16.0 * S21 / 1029.0;
const D8_XB: f64 = 8.0 / 147.0 - 16.0 * S21 / 1029.0;
const D8_XC: f64 = 6.0 * S21 / 343.0;
const D8_XE: f64 = 7.0 * S21 / 128.0;

/// Where [`defect8`] writes, each in the residual ordering of its rows or per interval.
pub struct Defect8Out<'a> {
    /// `φ⁸(y)` (`n (m + 1)`; the BC rows get `g_a(y)`, `g_b(y)`).
    pub phi8: &'a mut [f64],
    /// Per interval, `max_k |φ⁸_{i,k}| / (1 + max(|y_{i,k}|, |y_{i+1,k}|))` (`m`).
    pub local: &'a mut [f64],
    /// Dense-output data (`2 m n`): the stage values `Y_{1/2}` at the midpoints, then `f` there.
    pub mids: &'a mut [f64],
}

/// Order-8 defect `φ⁸(y)`, its per-interval scaled sizes and the dense-output data, into
/// `out` (see [`Defect8Out`]). Needs `b.f` at `y` (e.g. from [`eval_f_mesh`]). Six `f`
/// evaluations per interval.
///
/// Applied to the order-6 solution `η⁶`, `φ⁸_i(η⁶)` is the local truncation error of the
/// order-6 scheme (`∝ h⁷`) and `−J⁻¹ φ⁸(η⁶) ≈ η⁸ − η⁶` estimates the error of `η⁶`.
pub fn defect8<P: Problem + ?Sized>(
    p: &P,
    mesh: &[f64],
    y: &[f64],
    b: &mut Buffers,
    out: Defect8Out,
    stats: &mut Statistics,
) {
    let Defect8Out { phi8, local, mids } = out;
    let n = p.dimension();
    let na = p.left_bc_count();
    let m = mesh.len() - 1;
    let f = std::mem::take(&mut b.f);
    for i in 0..m {
        let iv = Interval::of(mesh, y, &f, n, i);
        let Interval {
            h, y0, y1, f0, f1, ..
        } = iv;
        stages8(p, &iv, b);
        let out = &mut phi8[na + i * n..na + (i + 1) * n];
        let mut worst = 0.0f64;
        for k in 0..n {
            let q =
                (f0[k] + f1[k]) / 20.0 + 49.0 / 180.0 * (b.f6[k] + b.f7[k]) + 16.0 / 45.0 * b.f5[k];
            out[k] = y1[k] - y0[k] - h * q;
            let scale = 1.0 + y0[k].abs().max(y1[k].abs());
            worst = worst.max(out[k].abs() / scale);
        }
        local[i] = worst;
        mids[i * n..(i + 1) * n].copy_from_slice(&b.y5);
        mids[(m + i) * n..(m + i + 1) * n].copy_from_slice(&b.f5);
    }
    b.f = f;
    p.left_bc(&y[..n], &mut phi8[..na]);
    p.right_bc(&y[m * n..], &mut phi8[na + m * n..]);
    stats.bc_evals += 1;
    stats.ode_evals += 6 * m;
}

/// The stages of [`defect8`] on an interval and `f` there, into the buffers' scratch:
/// `Y_{1/4}`, `Y_{3/4}` (y3, y4), `Y₊`, `Y₋` at `½ ± √21/14` (y6, y7) and the order-6
/// midpoint (y5).
#[inline(always)]
fn stages8<P: Problem + ?Sized>(p: &P, iv: &Interval, b: &mut Buffers) {
    let Interval {
        s0,
        h,
        y0,
        y1,
        f0,
        f1,
    } = *iv;
    let n = y0.len();
    let alpha = S21 / 14.0;
    // Y_{1/4} → y3/f3, Y_{3/4} → y4/f4 (cubic Hermite).
    stages34(p, iv, b);
    // Cubic Hermite midpoint → y5/f5.
    for k in 0..n {
        b.y5[k] = 0.5 * (y0[k] + y1[k]) + h / 8.0 * (f0[k] - f1[k]);
    }
    p.rhs(s0 + 0.5 * h, &b.y5, &mut b.f5);
    // Y₊ at ½ + α → y6/f6, Y₋ at ½ − α → y7/f7.
    for k in 0..n {
        b.y6[k] = (1.0 - D8_V) * y0[k]
            + D8_V * y1[k]
            + h * (D8_X0 * f0[k]
                + D8_X1 * f1[k]
                + D8_XA * b.f4[k]
                + D8_XB * b.f3[k]
                + D8_XC * b.f5[k]);
        b.y7[k] = D8_V * y0[k] + (1.0 - D8_V) * y1[k]
            - h * (D8_X1 * f0[k]
                + D8_X0 * f1[k]
                + D8_XB * b.f4[k]
                + D8_XA * b.f3[k]
                + D8_XC * b.f5[k]);
    }
    p.rhs(s0 + (0.5 + alpha) * h, &b.y6, &mut b.f6);
    p.rhs(s0 + (0.5 - alpha) * h, &b.y7, &mut b.f7);
    // Order-6 midpoint → y5/f5 (the cubic one is no longer needed).
    for k in 0..n {
        b.y5[k] = 0.5 * (y0[k] + y1[k])
            + h * ((f0[k] - f1[k]) / 384.0 + (b.f4[k] - b.f3[k]) / 12.0
                - D8_XE * (b.f6[k] - b.f7[k]));
    }
    p.rhs(s0 + 0.5 * h, &b.y5, &mut b.f5);
}
