//! A cheap floor under the certified clearance: `Quadric::clearance_floor(path)` is at most
//! `certified_clearance(path).lower`, so an obstacle whose floor is above a value already
//! found cannot lower a minimum over obstacles, and one whose floor is above a threshold
//! cannot come below it: its branch and bound is skipped with the same answer.
//!
//! Why it is a floor. Every value that the branch and bound of [`Certifier`] can return is a
//! piece's lower bound `((√q_chord · (1 − ε) − √λmax ‖e‖ − ρ)⁺)² − 1`, or `g` at a point of
//! the path. On interval `j`, every point of the path (as evaluated: Horner, a few ulps) lies
//! in the box `c₀ ± Σ_{p≥1} |c_p|` grown by `1e-12 · magnitude_j`, and so does every chord
//! between two of them (the box is convex), so `q ≥ λmin(M) · dist(centre, box)²` there,
//! `λmin = 1 / (largest semi-axis)²`; and every piece's deviation bound (`chord_deviation`:
//! `(t₁ − t₀)²/8` times a Taylor bound of `|P''|` at the midpoint, with `t₀, t₁, m ∈ [0, 1]`,
//! `r ≤ ½`) is at most `1/8 · (Σ|q_i| + ½(|q₁| + 2|q₂| + 3|q₃|) + ¼(|q₂| + 3|q₃|) + ⅛|q₃|)`
//! per component. The same expression with those bounds, less a margin (`1e-9`, relative on
//! the root and absolute at the end) far above the rounding of either side, is below every
//! value the branch and bound can return, and `g ≥ q − 1` at a path point likewise.
use super::{Certifier, PathPolynomials, ROUNDING_EPS};
use crate::model::obstacle::Quadric;

/// Relative (and absolute) margin of the floor, far above the rounding of both sides.
const MARGIN: f64 = 1e-9;

impl PathPolynomials {
    /// Per component `k < d`, the box `[lo, hi]` holding the path on interval `j` (grown by
    /// the rounding allowance), and the bound of the chord deviation of any piece of it.
    pub(super) fn hull(&self, j: usize, k: usize) -> (f64, f64, f64) {
        let c = &self.coefficients[j][k];
        let spread: f64 = c[1..].iter().map(|v| v.abs()).sum::<f64>();
        let grow = 1e-12 * self.magnitude[j];
        let q = [
            (2.0 * c[2]).abs(),
            (6.0 * c[3]).abs(),
            (12.0 * c[4]).abs(),
            (20.0 * c[5]).abs(),
        ];
        let taylor = q.iter().sum::<f64>()
            + 0.5 * (q[1] + 2.0 * q[2] + 3.0 * q[3])
            + 0.25 * (q[2] + 3.0 * q[3])
            + 0.125 * q[3];
        let dev = taylor / 8.0 * (1.0 + MARGIN);
        (c[0] - spread - grow, c[0] + spread + grow, dev)
    }
}

impl Quadric {
    /// A value at most `self.certified_clearance(path).lower` (see the module docs); `−∞` for
    /// a non-finite path, NaN never (a NaN compares as "not above" everywhere it is used).
    pub fn clearance_floor(&self, path: &PathPolynomials) -> f64 {
        if !path.finite {
            return f64::NEG_INFINITY;
        }
        let cert = Certifier::new(self, path);
        let dims = cert.dims;
        let largest = self.semi_axes[..dims].iter().copied().fold(0.0, f64::max);
        let mut least = f64::INFINITY;
        for j in 0..path.intervals() {
            let (mut dist2, mut dev2) = (0.0, 0.0);
            for k in 0..dims {
                let (lo, hi, dev) = path.hulls[j][k];
                let c = self.center[k];
                let gap = (lo - c).max(c - hi).max(0.0);
                dist2 += gap * gap;
                dev2 += dev * dev;
            }
            let root = dist2.sqrt() / largest * (1.0 - MARGIN) * (1.0 - ROUNDING_EPS);
            let rounding = ROUNDING_EPS
                * (path.magnitude[j] + cert.center_norm)
                * cert.sqrt_lambda_max
                * (dims as f64).sqrt();
            let x = root - cert.sqrt_lambda_max * dev2.sqrt() * (1.0 + MARGIN) - rounding;
            least = least.min(x);
        }
        let x = least.max(0.0);
        x * x - 1.0 - MARGIN
    }
}
