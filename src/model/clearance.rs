//! Certified clearance: a rigorous lower bound of `min g` over the *continuous* dense output.
//!
//! The dense output is a polynomial of degree ≤ 5 per mesh interval ([`Solution::interval_coefficients`]).
//! On a piece `[t0, t1]` of an interval, write the path as its chord `L(t)` plus a deviation
//! `e(t)` that vanishes at both ends, so `|e_k(t)| ≤ (t1 − t0)²/8 · max |P_k''|` (the cubic
//! `P_k''` is bounded exactly by its Taylor expansion at the midpoint). With `‖v‖_M = √(vᵀMv)`,
//!
//! ```text
//! √q(P(t)) = ‖P(t) − c‖_M ≥ ‖L(t) − c‖_M − ‖e(t)‖_M ≥ √(min_chord q) − √λmax(M) ‖E‖₂ − ρ
//! ```
//!
//! where `min_chord q` is exact (a quadratic in the chord parameter) and `ρ` bounds the rounding
//! of the evaluation. Branch and bound on the pieces (smallest lower bound first, bisection)
//! stops when that lower bound is within [`TOLERANCE`]` · max(1, |U|)` of `U`, the smallest `g`
//! actually evaluated on the path: the result brackets the true minimum, `lower ≤ min g ≤ upper`.
use nalgebra::SVector;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::obstacle::Quadric;
use crate::bvp::Solution;

mod floor;

/// Relative gap `(upper − lower) / max(1, |upper|)` at which the bound counts as tight.
pub const TOLERANCE: f64 = 1e-6;
/// Bisections per obstacle before giving up on tightness (the bound stays rigorous).
const MAX_SPLITS: usize = 200_000;
/// Rounding allowance, in units of the machine epsilon, for a Horner evaluation and `p − c`.
const ROUNDING_EPS: f64 = 16.0 * f64::EPSILON;

/// A certified bracket of `min g` of one obstacle over a path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// Rigorous lower bound of `min g`.
    pub lower: f64,
    /// A value of `g` attained on the path (so `min g ≤ upper`).
    pub upper: f64,
    /// Where `upper` is attained (the path's parameter `s`).
    pub s: f64,
}

/// The dense output's position polynomials, prepared once per solution for many obstacles.
pub struct PathPolynomials {
    d: usize,
    mesh: Vec<f64>,
    /// Per interval, per component: monomial coefficients in `t ∈ [0, 1]`.
    coefficients: Vec<[[f64; 6]; 3]>,
    /// Per interval: `Σ_p |c_p|` per component plus 1 (scale of the rounding allowance).
    magnitude: Vec<f64>,
    /// Whether every coefficient is finite.
    finite: bool,
    /// Per interval, per component: the box round the path and the bound of any piece's
    /// chord deviation (see `floor.rs`).
    hulls: Vec<[(f64, f64, f64); 3]>,
}

impl PathPolynomials {
    /// The position components (`d` of them) of `sol`'s dense output.
    pub fn new(sol: &Solution, d: usize) -> Self {
        let intervals = sol.mesh.len() - 1;
        let mut coefficients = vec![[[0.0; 6]; 3]; intervals];
        let mut magnitude = vec![0.0; intervals];
        for (j, c) in coefficients.iter_mut().enumerate() {
            sol.interval_coefficients(j, d, &mut c[..d]);
            magnitude[j] = 1.0
                + c[..d]
                    .iter()
                    .map(|ck| ck.iter().map(|v| v.abs()).sum::<f64>())
                    .fold(0.0, f64::max);
        }
        let finite = magnitude.iter().all(|m| m.is_finite());
        let mut path = Self {
            d,
            mesh: sol.mesh.clone(),
            coefficients,
            magnitude,
            finite,
            hulls: Vec::new(),
        };
        path.hulls = (0..intervals)
            .map(|j| {
                std::array::from_fn(|k| {
                    if k < d {
                        path.hull(j, k)
                    } else {
                        (0.0, 0.0, 0.0)
                    }
                })
            })
            .collect();
        path
    }

    /// Number of mesh intervals.
    pub fn intervals(&self) -> usize {
        self.coefficients.len()
    }

    /// Position at `t` of interval `j`.
    pub fn point(&self, j: usize, t: f64) -> [f64; 3] {
        let mut p = [0.0; 3];
        for (pk, c) in p.iter_mut().zip(&self.coefficients[j]).take(self.d) {
            *pk = c.iter().rev().fold(0.0, |acc, v| acc * t + v);
        }
        p
    }

    /// `s` of `t` on interval `j`.
    pub fn s_of(&self, j: usize, t: f64) -> f64 {
        self.mesh[j] + t * (self.mesh[j + 1] - self.mesh[j])
    }

    /// Per component, a bound of `|P_k − chord|` on `[t0, t1]` of interval `j`.
    fn chord_deviation(&self, j: usize, t0: f64, t1: f64) -> [f64; 3] {
        let (m, r) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
        let mut e = [0.0; 3];
        for (ek, c) in e.iter_mut().zip(&self.coefficients[j]).take(self.d) {
            // Taylor coefficients at m of the cubic P'' = Σ p(p−1) c_p t^(p−2).
            let q = [2.0 * c[2], 6.0 * c[3], 12.0 * c[4], 20.0 * c[5]];
            let q0 = ((q[3] * m + q[2]) * m + q[1]) * m + q[0];
            let q1 = (3.0 * q[3] * m + 2.0 * q[2]) * m + q[1];
            let q2 = 3.0 * q[3] * m + q[2];
            let q3 = q[3];
            let bound = q0.abs() + r * (q1.abs() + r * (q2.abs() + r * q3.abs()));
            *ek = (t1 - t0).powi(2) / 8.0 * bound * (1.0 + ROUNDING_EPS);
        }
        e
    }
}

impl Quadric {
    /// Smallest semi-axis (the cylinder's vertical axis is infinite and never smallest).
    pub fn smallest_axis(&self) -> f64 {
        let n = if self.dim == 3 && !self.cylinder {
            3
        } else {
            2
        };
        self.semi_axes[..n]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    /// `min q` over the segment `a → b`, with the segment parameter `u ∈ [0, 1]` where it is
    /// reached (`q` along a segment is a quadratic in `u`).
    pub fn chord_min(&self, a: &[f64], b: &[f64]) -> (f64, f64) {
        let u = match self.dim {
            2 => self.chord_argmin::<2>(a, b),
            _ => self.chord_argmin::<3>(a, b),
        };
        let d = self.dim;
        let mut p = [0.0; 3];
        for i in 0..d {
            p[i] = a[i] + u * (b[i] - a[i]);
        }
        (self.q(&p[..d]).min(self.q(a)).min(self.q(b)), u)
    }

    /// The `u ∈ [0, 1]` minimising `q(a + u (b − a))`: `−(a − c)ᵀ M v / vᵀ M v` clamped.
    fn chord_argmin<const D: usize>(&self, a: &[f64], b: &[f64]) -> f64 {
        let r = SVector::<f64, D>::from_fn(|i, _| a[i] - self.center[i]);
        let v = SVector::<f64, D>::from_fn(|i, _| b[i] - a[i]);
        let m = self.m.fixed_view::<D, D>(0, 0);
        let (rv, vv) = (v.dot(&(m * r)), v.dot(&(m * v)));
        if vv > 0.0 {
            (-rv / vv).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// Certified bracket of `min g` over the whole continuous path (see the module docs); a
    /// path with a non-finite coefficient gets `lower = −∞`.
    pub fn certified_clearance(&self, path: &PathPolynomials) -> Clearance {
        if !path.finite {
            return Clearance {
                lower: f64::NEG_INFINITY,
                upper: f64::NAN,
                s: 0.0,
            };
        }
        Certifier::new(self, path).run()
    }
}

/// A piece `[t0, t1]` of interval `j`, keyed by its lower bound of `g`.
struct Piece {
    lower: f64,
    j: usize,
    t0: f64,
    t1: f64,
}

impl PartialEq for Piece {
    fn eq(&self, o: &Self) -> bool {
        self.lower.total_cmp(&o.lower) == Ordering::Equal
    }
}
impl Eq for Piece {}
impl PartialOrd for Piece {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Piece {
    // Reversed: the max-heap pops the smallest lower bound first.
    fn cmp(&self, o: &Self) -> Ordering {
        o.lower.total_cmp(&self.lower)
    }
}

struct Certifier<'a> {
    q: &'a Quadric,
    path: &'a PathPolynomials,
    sqrt_lambda_max: f64,
    /// Components that enter `q` (2 for ellipses and cylinders, 3 for ellipsoids).
    dims: usize,
    center_norm: f64,
    best: Clearance,
}

impl<'a> Certifier<'a> {
    fn new(q: &'a Quadric, path: &'a PathPolynomials) -> Self {
        Self {
            q,
            path,
            sqrt_lambda_max: 1.0 / q.smallest_axis(),
            dims: if q.dim == 3 && !q.cylinder { 3 } else { 2 },
            center_norm: q.center.iter().map(|c| c.abs()).fold(0.0, f64::max),
            best: Clearance {
                lower: f64::INFINITY,
                upper: f64::INFINITY,
                s: 0.0,
            },
        }
    }

    fn tolerance(&self) -> f64 {
        TOLERANCE * self.best.upper.abs().max(1.0)
    }

    /// Lower bound of `g` on the piece; records the best value of `g` seen on the path.
    fn piece(&mut self, j: usize, t0: f64, t1: f64) -> Piece {
        let d = self.q.dim;
        let (a, b) = (self.path.point(j, t0), self.path.point(j, t1));
        let (q_chord, u) = self.q.chord_min(&a[..d], &b[..d]);
        let t = t0 + u * (t1 - t0);
        let g_at = self.q.q(&self.path.point(j, t)[..d]) - 1.0;
        if g_at < self.best.upper {
            self.best.upper = g_at;
            self.best.s = self.path.s_of(j, t);
        }
        let e = self.path.chord_deviation(j, t0, t1);
        let e_norm = e[..self.dims].iter().map(|v| v * v).sum::<f64>().sqrt();
        let rounding = ROUNDING_EPS
            * (self.path.magnitude[j] + self.center_norm)
            * self.sqrt_lambda_max
            * (self.dims as f64).sqrt();
        let root = q_chord.max(0.0).sqrt() * (1.0 - ROUNDING_EPS);
        let lower = (root - self.sqrt_lambda_max * e_norm - rounding).max(0.0);
        Piece {
            lower: lower * lower - 1.0,
            j,
            t0,
            t1,
        }
    }

    fn run(mut self) -> Clearance {
        let mut heap = BinaryHeap::new();
        for j in 0..self.path.intervals() {
            let p = self.piece(j, 0.0, 1.0);
            heap.push(p);
        }
        // Smallest lower bound among the pieces set aside as already tight enough.
        let mut floor = f64::INFINITY;
        let mut splits = 0;
        while let Some(p) = heap.pop() {
            if self.best.upper - p.lower <= self.tolerance()
                || splits >= MAX_SPLITS
                || p.t1 - p.t0 < 1e-13
            {
                self.best.lower = p.lower.min(floor);
                return self.best;
            }
            splits += 1;
            let mid = 0.5 * (p.t0 + p.t1);
            for child in [self.piece(p.j, p.t0, mid), self.piece(p.j, mid, p.t1)] {
                if self.best.upper - child.lower <= self.tolerance() {
                    floor = floor.min(child.lower);
                } else {
                    heap.push(child);
                }
            }
        }
        self.best.lower = floor.min(self.best.upper);
        self.best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A solution whose dense output (cubic Hermite) is exactly `p(s) = (s, c s² + e, 0…)`.
    fn parabola(c: f64, e: f64, points: usize) -> Solution {
        let n = 5;
        let mesh: Vec<f64> = (0..points)
            .map(|j| j as f64 / (points - 1) as f64)
            .collect();
        let mut values = vec![0.0; points * n];
        let mut derivatives = vec![0.0; points * n];
        for (j, &s) in mesh.iter().enumerate() {
            values[j * n] = s;
            values[j * n + 1] = c * s * s + e;
            derivatives[j * n] = 1.0;
            derivatives[j * n + 1] = 2.0 * c * s;
        }
        Solution {
            n,
            mesh,
            values,
            derivatives,
            max_error_estimate: 0.0,
            midpoint_values: Vec::new(),
        }
    }

    fn check(q: &Quadric, sol: &Solution, exact: impl Fn(f64) -> f64) {
        let c = q.certified_clearance(&PathPolynomials::new(sol, 2));
        // The true minimum by dense sampling and a golden-section refinement.
        let m = 200_000;
        let (mut best, mut at) = (f64::INFINITY, 0.0);
        for j in 0..=m {
            let s = j as f64 / m as f64;
            if exact(s) < best {
                (best, at) = (exact(s), s);
            }
        }
        let (mut a, mut b) = ((at - 1e-5).max(0.0), (at + 1e-5).min(1.0));
        for _ in 0..100 {
            let (x1, x2) = (b - 0.618 * (b - a), a + 0.618 * (b - a));
            if exact(x1) < exact(x2) {
                b = x2;
            } else {
                a = x1;
            }
            best = best.min(exact(x1)).min(exact(x2));
        }
        assert!(c.lower <= best + 1e-13, "{c:?} vs {best}");
        assert!(c.upper >= best - 1e-13, "{c:?} vs {best}");
        assert!(
            best - c.lower <= TOLERANCE * best.abs().max(1.0),
            "{c:?} vs {best}"
        );
    }

    #[test]
    fn a_straight_pass_is_bracketed_tightly() {
        for r in [0.3, 1e-3, 1e-6] {
            let q = Quadric::new(2, [0.4, 1.5 * r, 0.0], [r, r, 1.0], 0.0, false);
            check(&q, &parabola(0.0, 0.0, 3), |s| {
                ((s - 0.4) / r).powi(2) + (1.5f64).powi(2) - 1.0
            });
        }
    }

    #[test]
    fn a_curved_pass_between_mesh_points_is_seen() {
        // A tiny rotated ellipse under the middle of a long mesh interval of a bent path.
        for (r, points) in [(1e-2, 2), (1e-4, 3), (2e-6, 5)] {
            let (cx, cy) = (0.37, 0.2 * 0.37 * 0.37 - 1.2 * r);
            let q = Quadric::new(2, [cx, cy, 0.0], [r, 0.5 * r, 1.0], 0.7, false);
            check(&q, &parabola(0.2, 0.0, points), |s| {
                q.q(&[s, 0.2 * s * s]) - 1.0
            });
        }
    }

    #[test]
    fn a_path_through_an_obstacle_between_mesh_points_is_negative() {
        let q = Quadric::new(2, [0.5, 0.0, 0.0], [1e-4, 1e-4, 1.0], 0.0, false);
        let c = q.certified_clearance(&PathPolynomials::new(&parabola(0.0, 0.0, 2), 2));
        assert!(c.lower <= -1.0 + 1e-6 && c.upper < 0.0, "{c:?}");
    }

    #[test]
    fn the_floor_is_below_the_certified_bound_and_rises_with_distance() {
        // Obstacles at every distance from bent paths (rotated ellipses, near and far),
        // meshes of 2 to 40 points.
        let mut far_floors = 0;
        for (curve, points) in [(0.0, 2), (0.2, 3), (-1.5, 7), (3.0, 40)] {
            let sol = parabola(curve, 0.1, points);
            let path = PathPolynomials::new(&sol, 2);
            for k in 0..60 {
                let (x, y) = (
                    -1.0 + 0.05 * k as f64,
                    0.3 * (k as f64 * 0.7).sin() * k as f64,
                );
                let (a, b) = (0.05 + 0.01 * (k % 7) as f64, 0.02 + 0.03 * (k % 5) as f64);
                let q = Quadric::new(2, [x, y, 0.0], [a, b, 1.0], 0.3 * k as f64, false);
                let floor = q.clearance_floor(&path);
                let lower = q.certified_clearance(&path).lower;
                assert!(
                    floor <= lower,
                    "floor {floor} > lower {lower} ({curve}, {k})"
                );
                if floor > 1.0 {
                    far_floors += 1;
                }
            }
        }
        assert!(
            far_floors > 40,
            "the floor skips far obstacles: {far_floors}"
        );
    }
}
