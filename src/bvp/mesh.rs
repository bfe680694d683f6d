//! Mesh selection (refinement and coarsening) and the dense interpolants used for output and
//! for transferring a solution to a new mesh.
//!
//! Each interval carries a scaled local estimate `d_i ≈ C_i h_i⁵` (the MIRK4 local truncation
//! error from the deferred correction, see [`super::collocation::defect6`]). For a
//! well-conditioned problem the global error is about `Σ d_i`. Splitting interval `i` into
//! `k_i` pieces changes its share to `d_i / k_i⁴`; minimising `Σ k_i` subject to
//! `Σ d_i / k_i⁴ = T` gives the equidistributing piece counts
//!
//! `w_i = c · d_i^{1/5}`,  `c = (Σ_j d_j^{1/5} / T)^{1/4}`  ([`piece_counts`]).
//!
//! * Refine: an interval with `w_i > 1` is split into `⌈w_i⌉` equal pieces (at most
//!   [`MAX_SPLIT`]); intervals with `d_i < MINOR · max d` are split in two at most (their
//!   estimate is usually polluted by an unresolved layer elsewhere, e.g. the undamped
//!   oscillations of the A-stable but not L-stable Lobatto IIIA scheme).
//! * Coarsen: consecutive unsplit intervals are merged greedily (at most [`MAX_MERGE`] into one)
//!   while the merged interval's predicted piece count `H · max(w_i / h_i) ≤ 1/2`.

/// Largest number of pieces one interval is split into per mesh change.
pub const MAX_SPLIT: usize = 16;
/// Intervals whose estimate is below this fraction of the largest are split at most in two.
pub const MINOR: f64 = 0.05;
/// Largest number of intervals merged into one per mesh change.
pub const MAX_MERGE: usize = 4;
/// Merge while the merged interval's predicted piece count stays below this.
pub const MERGE_BELOW: f64 = 0.5;

/// Equidistributing piece counts `w` (into `w`) for a total error target `target`, for the
/// order-4 local estimates `d_i ∝ h_i⁵` ([`piece_counts_order`] with `order = 4`).
pub fn piece_counts(d: &[f64], target: f64, w: &mut [f64]) {
    piece_counts_order(d, target, 4, w);
}

/// Equidistributing piece counts for local estimates `d_i ∝ h_i^{p+1}` of a scheme of order
/// `p = order`: splitting interval `i` into `k_i` pieces changes its share of the global
/// error to `d_i / k_i^p`; minimising `Σ k_i` subject to `Σ d_i / k_i^p = T` gives
/// `w_i = c d_i^{1/(p+1)}`, `c = (Σ_j d_j^{1/(p+1)} / T)^{1/p}`.
pub fn piece_counts_order(d: &[f64], target: f64, order: u32, w: &mut [f64]) {
    let e = 1.0 / f64::from(order + 1);
    let sum: f64 = d.iter().map(|v| v.max(0.0).powf(e)).sum();
    let c = (sum / target).powf(1.0 / f64::from(order));
    for (wi, di) in w.iter_mut().zip(d) {
        *wi = c * di.max(0.0).powf(e);
    }
}

/// New mesh into `out` from `mesh`, per-interval estimates `d` and piece counts `w`
/// (`refine = false`: coarsening only). Returns the number of intervals that were split.
pub fn select(mesh: &[f64], d: &[f64], w: &[f64], refine: bool, out: &mut Vec<f64>) -> usize {
    let m = mesh.len() - 1;
    out.clear();
    out.push(mesh[0]);
    let dmax = d.iter().fold(0.0f64, |a, &b| a.max(b));
    let pieces = |i: usize| -> usize {
        if refine && w[i] > 1.0 {
            let k = (w[i].ceil() as usize).clamp(2, MAX_SPLIT);
            if d[i] < MINOR * dmax {
                k.min(2)
            } else {
                k
            }
        } else {
            1
        }
    };
    let mut split = 0;
    let mut i = 0;
    while i < m {
        let k = pieces(i);
        if k > 1 {
            split += 1;
            let h = (mesh[i + 1] - mesh[i]) / k as f64;
            for q in 1..k {
                out.push(mesh[i] + q as f64 * h);
            }
            out.push(mesh[i + 1]);
            i += 1;
            continue;
        }
        // Greedy merge of unsplit intervals i..=j.
        let mut j = i;
        let mut density = w[i] / (mesh[i + 1] - mesh[i]);
        while j + 1 < m && j + 1 - i < MAX_MERGE && pieces(j + 1) == 1 {
            let dn = density.max(w[j + 1] / (mesh[j + 2] - mesh[j + 1]));
            if dn * (mesh[j + 2] - mesh[i]) > MERGE_BELOW {
                break;
            }
            density = dn;
            j += 1;
        }
        out.push(mesh[j + 1]);
        i = j + 1;
    }
    split
}

/// Equidistributing regrid into `out`: the piece counts `w_i` (clamped to
/// `[1/MAX_MERGE, MAX_SPLIT]`) define a piecewise-constant mesh density `w_i / h_i`; the new
/// mesh has `N = ⌈Σ w_i⌉` intervals of equal density mass (points by inverting the cumulative
/// density). Used once the mesh resolves the solution (`max w_i ≤ MAX_SPLIT`): it refines and
/// coarsens in one step and does not let the mesh drift upwards over warm-started solves.
pub fn regrid(mesh: &[f64], w: &[f64], out: &mut Vec<f64>) {
    regrid_clamped(mesh, w, 1.0 / MAX_MERGE as f64, MAX_SPLIT as f64, out);
}

/// [`regrid`] with the piece counts clamped to `[lo, hi]` (e.g. `lo = 1/2`: no new interval
/// is longer than about two old ones).
pub fn regrid_clamped(mesh: &[f64], w: &[f64], lo: f64, hi: f64, out: &mut Vec<f64>) {
    let m = mesh.len() - 1;
    let total: f64 = w.iter().map(|v| v.clamp(lo, hi)).sum();
    let intervals = (total.ceil() as usize).max(1);
    out.clear();
    out.push(mesh[0]);
    let mut cum = 0.0;
    let mut i = 0;
    for k in 1..intervals {
        let goal = k as f64 * total / intervals as f64;
        loop {
            let wi = w[i].clamp(lo, hi);
            if cum + wi >= goal || i + 1 == m {
                let frac = ((goal - cum) / wi).clamp(0.0, 1.0);
                let s = mesh[i] + frac * (mesh[i + 1] - mesh[i]);
                if s > *out.last().expect("non-empty") && s < mesh[m] {
                    out.push(s);
                }
                break;
            }
            cum += wi;
            i += 1;
        }
    }
    out.push(mesh[m]);
}

/// Interval index `j` with `mesh[j] ≤ s ≤ mesh[j+1]` (`s` already clamped).
fn locate(mesh: &[f64], s: f64) -> usize {
    let m = mesh.len();
    match mesh.binary_search_by(|p| p.partial_cmp(&s).expect("finite mesh")) {
        Ok(j) => j.min(m - 2),
        Err(j) => j.saturating_sub(1).min(m - 2),
    }
}

/// The data of a dense interpolant: a mesh and, point-major with `n` components, the values
/// there, optionally the derivatives and the midpoint data (see [`interpolate`]).
#[derive(Clone, Copy, Debug)]
pub struct Dense<'a> {
    /// Mesh points.
    pub mesh: &'a [f64],
    /// Values at the mesh points (`len · n`).
    pub values: &'a [f64],
    /// Derivatives at the mesh points, or empty.
    pub derivs: &'a [f64],
    /// Midpoint values (`m × n`), optionally followed by the midpoint derivatives, or empty.
    pub mids: &'a [f64],
    /// Components per point.
    pub n: usize,
}

impl<'a> Dense<'a> {
    /// Piecewise-linear data: values only.
    pub fn linear(mesh: &'a [f64], values: &'a [f64], n: usize) -> Self {
        Self {
            mesh,
            values,
            derivs: &[],
            mids: &[],
            n,
        }
    }
}

/// Dense interpolant of `d` at `s` (clamped) into `out`.
///
/// * `derivs` and `mids` (`m × n` midpoint values) given: quartic
///   `p(t) = H(t) + 16 (y_{i+1/2} − H(½)) t²(1−t)²`, `H` the cubic Hermite interpolant of
///   values and derivatives, `t = (s − s_i)/h`; `O(h⁵)` when the data are.
/// * `mids` of length `2 m n` (midpoint values, then midpoint derivatives `y'_{i+1/2}`):
///   quintic Hermite through values and derivatives at `s_i`, `s_i + h/2`, `s_{i+1}`,
///   `p(t) + 16 (h y'_{i+1/2} − H'(½)) t²(1−t)²(t − ½)`; `O(h⁶)` when the data are (the
///   order-6 midpoint stage of [`super::collocation::defect8`]).
/// * only `derivs`: cubic Hermite, `O(h⁴)`.
/// * neither: piecewise linear (used for raw guesses).
pub fn interpolate(d: Dense, s: f64, out: &mut [f64]) {
    interpolate_first(d, d.n, s, out);
}

/// [`interpolate`] of the first `k ≤ n` components only (into `out[..k]`).
pub fn interpolate_first(d: Dense, k: usize, s: f64, out: &mut [f64]) {
    let s = s.clamp(d.mesh[0], d.mesh[d.mesh.len() - 1]);
    interpolate_on(d, k, s, locate(d.mesh, s), out);
}

/// [`interpolate_first`], the interval found by a walk from interval `*hint` (then set to
/// it) instead of a binary search: the same interval, so the same bits, and cheaper for a
/// sequence of nearby `s` (a uniform resampling).
pub fn interpolate_first_from(d: Dense, k: usize, s: f64, hint: &mut usize, out: &mut [f64]) {
    let mesh = d.mesh;
    let last = mesh.len() - 2;
    let s = s.clamp(mesh[0], mesh[last + 1]);
    // What `locate` returns: the last `j ≤ last` with `mesh[j] ≤ s` (0 if none).
    let mut j = (*hint).min(last);
    while j > 0 && mesh[j] > s {
        j -= 1;
    }
    while j < last && mesh[j + 1] <= s {
        j += 1;
    }
    *hint = j;
    interpolate_on(d, k, s, j, out);
}

/// The dense interpolant of `d` at `s` (already clamped) on interval `j`; the first `k`
/// components, `k` a literal for the positions of a path (2 or 3 components: the loops
/// unrolled; the same arithmetic, so the same bits).
#[inline(always)]
fn interpolate_on(d: Dense, k: usize, s: f64, j: usize, out: &mut [f64]) {
    match k {
        2 => interpolate_on_k(d, 2, s, j, out),
        3 => interpolate_on_k(d, 3, s, j, out),
        k => interpolate_on_k(d, k, s, j, out),
    }
}

#[inline(always)]
fn interpolate_on_k(d: Dense, k: usize, s: f64, j: usize, out: &mut [f64]) {
    let Dense {
        mesh,
        values,
        derivs,
        mids,
        n,
    } = d;
    small_dim!(n, |n| {
        let m = mesh.len();
        let (s0, s1) = (mesh[j], mesh[j + 1]);
        let h = s1 - s0;
        let t = (s - s0) / h;
        let y0 = &values[j * n..(j + 1) * n];
        let y1 = &values[(j + 1) * n..(j + 2) * n];
        if derivs.is_empty() {
            for i in 0..k {
                out[i] = (1.0 - t) * y0[i] + t * y1[i];
            }
            return;
        }
        let f0 = &derivs[j * n..(j + 1) * n];
        let f1 = &derivs[(j + 1) * n..(j + 2) * n];
        let (h00, h10, h01, h11) = (
            (1.0 + 2.0 * t) * (1.0 - t) * (1.0 - t),
            t * (1.0 - t) * (1.0 - t),
            t * t * (3.0 - 2.0 * t),
            t * t * (t - 1.0),
        );
        for i in 0..k {
            out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i];
        }
        if !mids.is_empty() {
            let intervals = m - 1;
            let ym = &mids[j * n..(j + 1) * n];
            let bump = 16.0 * t * t * (1.0 - t) * (1.0 - t);
            let quintic = mids.len() == 2 * intervals * n;
            for i in 0..k {
                let hm = hermite_mid(y0[i], y1[i], f0[i], f1[i], h);
                out[i] += bump * (ym[i] - hm);
            }
            if quintic {
                let fm = &mids[(intervals + j) * n..(intervals + j + 1) * n];
                let odd = bump * (t - 0.5);
                for i in 0..k {
                    let dhm = hermite_mid_slope(y0[i], y1[i], f0[i], f1[i], h);
                    out[i] += odd * (h * fm[i] - dhm);
                }
            }
        }
    })
}

/// `H(1/2) = (y0 + y1)/2 + h/8 (f0 − f1)`: the cubic Hermite interpolant of an interval of
/// length `h` at its midpoint.
#[inline(always)]
fn hermite_mid(y0: f64, y1: f64, f0: f64, f1: f64, h: f64) -> f64 {
    0.5 * (y0 + y1) + h / 8.0 * (f0 - f1)
}

/// `dH/dt(1/2) = 3/2 (y1 − y0) − h/4 (f0 + f1)`, `t = (s − s_j)/h`.
#[inline(always)]
fn hermite_mid_slope(y0: f64, y1: f64, f0: f64, f1: f64, h: f64) -> f64 {
    1.5 * (y1 - y0) - 0.25 * h * (f0 + f1)
}

/// Monomial coefficients, in `t = (s − s_j)/h` on `[0, 1]`, of the dense interpolant of
/// [`interpolate_first`] on interval `j` for the first `k` components: `out[i][p]` multiplies
/// `t^p`. The same polynomial as the point evaluation (up to rounding), for callers that need
/// derivatives or rigorous bounds of the continuous output.
pub fn interval_coefficients(d: Dense, k: usize, j: usize, out: &mut [[f64; 6]]) {
    let Dense {
        mesh,
        values,
        derivs,
        mids,
        n,
    } = d;
    // Monomial forms of the Hermite basis and of the midpoint corrections.
    const H00: [f64; 6] = [1.0, 0.0, -3.0, 2.0, 0.0, 0.0];
    const H10: [f64; 6] = [0.0, 1.0, -2.0, 1.0, 0.0, 0.0];
    const H01: [f64; 6] = [0.0, 0.0, 3.0, -2.0, 0.0, 0.0];
    const H11: [f64; 6] = [0.0, 0.0, -1.0, 1.0, 0.0, 0.0];
    const BUMP: [f64; 6] = [0.0, 0.0, 16.0, -32.0, 16.0, 0.0];
    const ODD: [f64; 6] = [0.0, 0.0, -8.0, 32.0, -40.0, 16.0];
    let m = mesh.len();
    let h = mesh[j + 1] - mesh[j];
    let y0 = &values[j * n..(j + 1) * n];
    let y1 = &values[(j + 1) * n..(j + 2) * n];
    for (i, c) in out.iter_mut().enumerate().take(k) {
        *c = [0.0; 6];
        if derivs.is_empty() {
            c[0] = y0[i];
            c[1] = y1[i] - y0[i];
            continue;
        }
        let (f0, f1) = (derivs[j * n + i], derivs[(j + 1) * n + i]);
        let mut terms = [([0.0; 6], 0.0); 6];
        terms[..4].copy_from_slice(&[(H00, y0[i]), (H10, h * f0), (H01, y1[i]), (H11, h * f1)]);
        if !mids.is_empty() {
            let intervals = m - 1;
            let hm = hermite_mid(y0[i], y1[i], f0, f1, h);
            terms[4] = (BUMP, mids[j * n + i] - hm);
            if mids.len() == 2 * intervals * n {
                let dhm = hermite_mid_slope(y0[i], y1[i], f0, f1, h);
                terms[5] = (ODD, h * mids[(intervals + j) * n + i] - dhm);
            }
        }
        for (basis, weight) in terms {
            for (cp, b) in c.iter_mut().zip(basis) {
                *cp += b * weight;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_coefficients_reproduce_the_interpolant() {
        let (n, mesh) = (2, [0.0, 0.3, 1.0]);
        let values = [0.1, -0.4, 0.7, 0.2, -0.3, 0.9];
        let derivs = [1.0, 0.5, -0.2, 0.8, 0.3, -1.1];
        let all_mids = [0.4, 0.0, 0.2, 0.6, 0.9, -0.7, 0.1, 0.4];
        for mids in [&all_mids[..0], &all_mids[..4], &all_mids[..]] {
            for derivs in [&derivs[..0], &derivs[..]] {
                let mids = if derivs.is_empty() {
                    &all_mids[..0]
                } else {
                    mids
                };
                for j in 0..2 {
                    let mut c = [[0.0; 6]; 2];
                    let d = Dense {
                        mesh: &mesh,
                        values: &values,
                        derivs,
                        mids,
                        n,
                    };
                    interval_coefficients(d, n, j, &mut c);
                    for step in 0..=10 {
                        let t = f64::from(step) / 10.0;
                        let s = mesh[j] + t * (mesh[j + 1] - mesh[j]);
                        let mut out = [0.0; 2];
                        interpolate(d, s, &mut out);
                        for i in 0..n {
                            let p: f64 = (0..6).rev().fold(0.0, |acc, k| acc * t + c[i][k]);
                            assert!((p - out[i]).abs() < 1e-13, "j={j} t={t}: {p} vs {}", out[i]);
                        }
                    }
                }
            }
        }
    }

    /// The walk finds the interval the binary search finds, so the values are the same bits,
    /// for queries in any order, at the mesh points and outside the mesh.
    #[test]
    fn interpolation_from_a_hint_is_the_interpolation() {
        let (n, mesh) = (2, [0.0, 0.1, 0.35, 0.4, 0.8, 1.0]);
        let values: Vec<f64> = (0..12).map(|i| (0.7 * i as f64).sin()).collect();
        let derivs: Vec<f64> = (0..12).map(|i| (0.3 * i as f64).cos()).collect();
        let mids: Vec<f64> = (0..20).map(|i| 0.1 * i as f64 - 0.4).collect();
        let d = Dense {
            mesh: &mesh,
            values: &values,
            derivs: &derivs,
            mids: &mids,
            n,
        };
        let mut queries: Vec<f64> = (0..=40).map(|i| f64::from(i) / 40.0).collect();
        queries.extend(mesh);
        queries.extend([-0.5, 1.5, 0.35, 0.0, 1.0, 0.37, 0.05]);
        let mut hint = 0;
        for s in queries {
            let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
            interpolate_first(d, n, s, &mut a);
            interpolate_first_from(d, n, s, &mut hint, &mut b);
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "s = {s}");
            assert_eq!(hint, locate(&mesh, s.clamp(0.0, 1.0)), "s = {s}");
        }
    }

    #[test]
    fn refine_and_coarsen() {
        let mesh: Vec<f64> = (0..=8).map(|i| i as f64 / 8.0).collect();
        let d = [1e-3, 1e-12, 1e-12, 1e-12, 1e-12, 1e-12, 1e-12, 1e-12];
        let mut w = [0.0; 8];
        piece_counts(&d, 1e-6, &mut w);
        // Σ d_i / w_i⁴ = target.
        let total: f64 = d.iter().zip(&w).map(|(d, w)| d / w.powi(4)).sum();
        assert!((total / 1e-6 - 1.0).abs() < 1e-12);
        let mut out = Vec::new();
        let split = select(&mesh, &d, &w, true, &mut out);
        assert_eq!(split, 1);
        // The first interval into ⌈w_0⌉ pieces, the other 7 merged into 4 + 3.
        let k0 = w[0].ceil() as usize;
        assert!(w[1] * 4.0 < MERGE_BELOW);
        assert_eq!(out.len(), 1 + k0 + 2);
        assert!(out.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(*out.last().unwrap(), 1.0);
    }

    #[test]
    fn regrid_equidistributes() {
        let mesh = [0.0, 0.5, 1.0];
        // Density 3/0.5 on the left, 1/0.5 on the right: 4 intervals, 3 of them on the left.
        let mut out = Vec::new();
        regrid(&mesh, &[3.0, 1.0], &mut out);
        let expect = [0.0, 1.0 / 6.0, 2.0 / 6.0, 0.5, 1.0];
        assert_eq!(out.len(), expect.len());
        for (a, b) in out.iter().zip(expect) {
            assert!((a - b).abs() < 1e-14, "{out:?}");
        }
    }
}
