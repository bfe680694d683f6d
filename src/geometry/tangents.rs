//! Common tangents of two ellipses: roots of the support-function conditions, bracketed on
//! a grid of directions and refined by the Illinois method.
use std::f64::consts::TAU;

use super::ellipse::Prepared;
use super::vector::{length, V2};

/// Samples per turn when bracketing the roots of the common-tangent conditions.
const TANGENT_SAMPLES: usize = 192;

/// The unit directions `(cos α_k, sin α_k)`, `α_k = 2πk/TANGENT_SAMPLES`, of the root bracketing.
pub(super) fn tangent_grid() -> Vec<V2> {
    (0..TANGENT_SAMPLES)
        .map(|k| {
            let al = k as f64 * TAU / TANGENT_SAMPLES as f64;
            V2::new(al.cos(), al.sin())
        })
        .collect()
}

/// Support function of `e` sampled at `α_k = 2πk/TANGENT_SAMPLES`.
pub(super) fn support_table(e: &Prepared, grid: &[V2]) -> Vec<f64> {
    grid.iter().map(|&n| e.support(n)).collect()
}

/// Common tangent lines of two ellipses as pairs of boundary parameters `(t_A, t_B)`.
///
/// A line `{x : n·x = s}`, `n = (cos α, sin α)`, supports both ellipses with both on the
/// side `n·x ≤ s` (outer tangent) iff `F_o(α) = h_A(n) − h_B(n) = 0`, and separates them
/// (inner tangent: A on `n·x ≤ s`, B on `n·x ≥ s`) iff `F_i(α) = h_A(n) + h_B(−n) = 0`,
/// where `h` is the support function. Each root gives one line; the tangent points are
/// the support points `t_A = σ_A(n)`, `t_B = σ_B(±n)`. Roots are bracketed on a grid in
/// `α ∈ [0, 2π)` and refined by the Illinois method to machine precision. Only the grid
/// cells that can hold a root are scanned ([`root_cells`]): the same roots as a scan of
/// every cell.
pub(crate) fn common_tangents(
    a: &Prepared,
    b: &Prepared,
    ha: &[f64],
    hb: &[f64],
    grid: &[V2],
) -> Vec<(f64, f64)> {
    let m = grid.len();
    let half = m / 2; // grid[k + half] = −grid[k]
    let mut out = Vec::new();
    for inner in [false, true] {
        // The grid value at `k mod m` (k < 2m; no integer division in the scan).
        let fk = |k: usize| {
            let k = if k < m { k } else { k - m };
            if inner {
                ha[k] + hb[if k < m - half { k + half } else { k + half - m }]
            } else {
                ha[k] - hb[k]
            }
        };
        let f = |al: f64| {
            let n = V2::new(al.cos(), al.sin());
            if inner {
                a.support(n) + b.support(-n)
            } else {
                a.support(n) - b.support(n)
            }
        };
        let h = TAU / m as f64;
        let mut alphas: Vec<f64> = Vec::new();
        for k in root_cells(a, b, inner, m) {
            let (f0, f1) = (fk(k), fk(k + 1));
            let (x0, x1) = (k as f64 * h, (k + 1) as f64 * h);
            if f0 == 0.0 {
                alphas.push(x0);
            } else if (f0 < 0.0) != (f1 < 0.0) && f1 != 0.0 {
                alphas.push(illinois(&f, x0, x1, f0, f1));
            } else {
                // two close roots between grid points (nearly nested ellipses): at a grid
                // extremum of s·f towards zero whose parabolic fit dips below half of it,
                // minimise s·f by golden section and split at the minimiser.
                let fm = fk(k + m - 1);
                let s = if f0 > 0.0 { 1.0 } else { -1.0 };
                if s * f0 <= s * fm && s * f0 <= s * f1 {
                    let d2 = f1 - 2.0 * f0 + fm;
                    let v = if s * d2 > 0.0 {
                        f0 - (f1 - fm) * (f1 - fm) / (8.0 * d2)
                    } else {
                        f0
                    };
                    if s * v < 0.5 * s * f0 {
                        let xm = x0 - h;
                        let xs = golden_min(&|x| s * f(x), xm, x1);
                        let fs = f(xs);
                        if s * fs < 0.0 {
                            alphas.push(illinois(&f, xm, xs, f(xm), fs));
                            alphas.push(illinois(&f, xs, x1, fs, f1));
                        }
                    }
                }
            }
        }
        for al in alphas {
            let n = V2::new(al.cos(), al.sin());
            let tb = if inner {
                b.support_param(-n)
            } else {
                b.support_param(n)
            };
            out.push((a.support_param(n), tb));
        }
    }
    out
}

/// The cells `k` (ascending, in `0..m`) of the scan of [`common_tangents`] that can add a
/// root; every other cell adds none, so skipping them leaves the answer unchanged.
///
/// Proof. Write `h_X(n) = n·c_X + ρ_X(n)` with `ρ_X(n) = |(a n·e₁, b n·e₂)| ∈ [min_X, max_X]`
/// (the semi-axes) for a unit `n`, and `D = c_A − c_B`. Then `F_o = n·D + ρ_A(n) − ρ_B(n)`
/// and `F_i = n·D + ρ_A(n) + ρ_B(−n)`, so `F = n·D + r` with `r ∈ [lo, hi]`: `[min_A − max_B,
/// max_A − min_B]` (outer), `[min_A + min_B, max_A + max_B]` (inner). Where `n·D > −lo + μ`,
/// `F > μ`; where `n·D < −hi − μ`, `F < −μ`; `μ` (below) is far above the rounding of the
/// computed `F` (a few ulps of `|c_A| + |c_B| + max_A + max_B`), so the computed `F` has that
/// sign there too. Cell `k` adds a root only if the computed `F` is 0 at `α_k`, changes sign
/// on `[α_k, α_{k+1}]`, or takes the sign opposite to `F(α_k)` somewhere in `[α_{k−1},
/// α_{k+1}]` (the golden-section branch): each needs a point of that interval where
/// `n·D ∈ [−hi − μ, −lo + μ]` (a connected interval without one has `F` of one strict sign
/// throughout). With `n·D = d cos(α − φ)`, those points form two arcs `φ ± [β₁, β₂]`; the
/// cells returned are those within two cells of either arc (rounding of `acos` and of the
/// grid ≪ one cell).
fn root_cells(a: &Prepared, b: &Prepared, inner: bool, m: usize) -> Vec<usize> {
    let (min_a, max_a) = (a.a.min(a.b), a.a.max(a.b));
    let (min_b, max_b) = (b.a.min(b.b), b.a.max(b.b));
    let (lo, hi) = if inner {
        (min_a + min_b, max_a + max_b)
    } else {
        (min_a - max_b, max_a - min_b)
    };
    let d_vec = a.c - b.c;
    let d = length(d_vec);
    let mu = 1e-9 * (1.0 + a.c.abs().sum() + b.c.abs().sum() + max_a + max_b);
    let (u_lo, u_hi) = ((-hi - mu) / d, (-lo + mu) / d);
    if !(d > 0.0 && u_lo.is_finite() && u_hi.is_finite()) || u_lo <= -1.0 && u_hi >= 1.0 {
        return (0..m).collect();
    }
    let mut want = vec![false; m];
    if u_lo <= 1.0 && u_hi >= -1.0 {
        let (b1, b2) = (u_hi.min(1.0).acos(), u_lo.max(-1.0).acos());
        let phi = d_vec.y.atan2(d_vec.x);
        let h = TAU / m as f64;
        for (lo_al, hi_al) in [(phi + b1, phi + b2), (phi - b2, phi - b1)] {
            let (k0, k1) = (
                (lo_al / h).floor() as i64 - 2,
                (hi_al / h).ceil() as i64 + 2,
            );
            for k in k0..=k1.min(k0 + m as i64 - 1) {
                want[k.rem_euclid(m as i64) as usize] = true;
            }
        }
    }
    (0..m).filter(|&k| want[k]).collect()
}

/// Golden-section minimisation of a unimodal `f` on `[a, b]`.
fn golden_min(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    const R: f64 = 0.618_033_988_749_894_9;
    let mut c = b - R * (b - a);
    let mut d = a + R * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..80 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - R * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + R * (b - a);
            fd = f(d);
        }
        if b - a < 1e-15 {
            break;
        }
    }
    0.5 * (a + b)
}

/// Illinois (modified regula falsi) root of `f` in the bracket `[a, b]`, `f(a) = fa`, `f(b) = fb`.
fn illinois(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, mut fa: f64, mut fb: f64) -> f64 {
    let mut side = 0;
    for _ in 0..100 {
        let c = (a * fb - b * fa) / (fb - fa);
        if !(c > a.min(b) && c < a.max(b)) || (b - a).abs() < 1e-15 {
            break;
        }
        let fc = f(c);
        if fc == 0.0 {
            return c;
        }
        if (fc < 0.0) == (fb < 0.0) {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    if fa.abs() < fb.abs() {
        a
    } else {
        b
    }
}
