//! Obstacles as quadrics in the nondimensional frame.
//!
//! Every obstacle of a scenario (ellipse, vertical cylinder, ellipsoid) is the sublevel set of a
//! quadratic form
//!
//! ```text
//! q(p) = (p − c)ᵀ M (p − c),      g(p) = q(p) − 1,
//! M = R(α) diag(1/a², 1/b², 1/c²) R(α)ᵀ
//! ```
//!
//! with `R(α)` the counterclockwise rotation by `α` in the xy-plane, and `1/c² = 0` for a
//! vertical cylinder (no dependence on z). The continuation of section 3.3 shrinks the obstacle
//! to `g^(n) = q − n/N` (axes scaled by `sqrt(n/N)`): here `g_σ = q − σ`, `σ ∈ [0, 1]`.

use nalgebra::{Matrix3, SVector, Vector3};

/// A quadric obstacle `q(p) = (p − c)ᵀ M (p − c)` in `dim` (2 or 3) dimensions.
#[derive(Clone, Debug, PartialEq)]
pub struct Quadric {
    /// Space dimension (2 or 3).
    pub dim: usize,
    /// Centre `c` (unused components are 0).
    pub center: Vector3<f64>,
    /// Symmetric matrix `M` (unused rows/columns are 0).
    pub m: Matrix3<f64>,
    /// Semi-axes `(a, b, c)`; `c = ∞` for a cylinder, unused in 2D.
    pub semi_axes: [f64; 3],
    /// Rotation `α` of the first axis (xy-plane), radians.
    pub rotation: f64,
    /// `true` for an infinite vertical cylinder.
    pub cylinder: bool,
}

impl Quadric {
    /// This obstacle (given in scenario units) in the frame `p ↦ (p − origin) / scale`: the
    /// coordinates it has are mapped (a cylinder's unused `center[2]` stays as it is), every
    /// semi-axis is divided by `scale`.
    pub fn in_frame(&self, origin: &[f64], scale: f64) -> Self {
        let n = if self.cylinder { 2 } else { self.dim };
        let mut center: [f64; 3] = self.center.into();
        for (i, ci) in center.iter_mut().enumerate().take(n) {
            *ci = (*ci - origin[i]) / scale;
        }
        let ax = self.semi_axes.map(|a| a / scale);
        Self::new(self.dim, center, ax, self.rotation, self.cylinder)
    }

    /// Build from centre, semi-axes and rotation (all in the frame where it is used).
    pub fn new(
        dim: usize,
        center: [f64; 3],
        semi_axes: [f64; 3],
        rotation: f64,
        cylinder: bool,
    ) -> Self {
        let center = Vector3::from(center);
        let (cs, sn) = (rotation.cos(), rotation.sin());
        let (ia, ib) = (1.0 / semi_axes[0].powi(2), 1.0 / semi_axes[1].powi(2));
        let ic = if dim == 3 && !cylinder {
            1.0 / semi_axes[2].powi(2)
        } else {
            0.0
        };
        // M = R diag(ia, ib) Rᵀ with R = [[c, −s], [s, c]], in closed form (the product
        // R D Rᵀ would round differently, and not always symmetrically).
        let m01 = cs * sn * (ia - ib);
        #[rustfmt::skip]
        let m = Matrix3::new(
            cs * cs * ia + sn * sn * ib, m01, 0.0,
            m01, sn * sn * ia + cs * cs * ib, 0.0,
            0.0, 0.0, ic,
        );
        Self {
            dim,
            center,
            m,
            semi_axes,
            rotation,
            cylinder,
        }
    }

    /// `q(p)`.
    #[inline]
    pub fn q(&self, p: &[f64]) -> f64 {
        self.q_in(p, self.dim)
    }

    /// `q(p)` and `∇q(p) = 2 M (p − c)` (written to `grad[..dim]`).
    #[inline]
    pub fn q_grad(&self, p: &[f64], grad: &mut [f64; 3]) -> f64 {
        self.q_grad_in(p, grad, self.dim)
    }

    /// [`Quadric::q`] with the dimension passed in (`d = self.dim`), for callers that know it
    /// at compile time: inlined there, the loops unroll.
    #[inline(always)]
    pub fn q_in(&self, p: &[f64], d: usize) -> f64 {
        debug_assert_eq!(d, self.dim);
        match d {
            2 => self.q_grad_d::<2>(p).0,
            _ => self.q_grad_d::<3>(p).0,
        }
    }

    /// [`Quadric::q_grad`] with the dimension passed in (`d = self.dim`), as [`Quadric::q_in`].
    #[inline(always)]
    pub fn q_grad_in(&self, p: &[f64], grad: &mut [f64; 3], d: usize) -> f64 {
        debug_assert_eq!(d, self.dim);
        match d {
            2 => {
                let (q, mr) = self.q_grad_d::<2>(p);
                grad[..2].copy_from_slice((mr * 2.0).as_slice());
                q
            }
            _ => {
                let (q, mr) = self.q_grad_d::<3>(p);
                grad[..3].copy_from_slice((mr * 2.0).as_slice());
                q
            }
        }
    }

    /// `p − c` in the leading `D` coordinates.
    #[inline(always)]
    fn offset<const D: usize>(&self, p: &[f64]) -> SVector<f64, D> {
        SVector::from_fn(|i, _| p[i] - self.center[i])
    }

    /// `(q(p), M (p − c))` in dimension `D` (`∇q = 2 M (p − c)`).
    #[inline(always)]
    fn q_grad_d<const D: usize>(&self, p: &[f64]) -> (f64, SVector<f64, D>) {
        let r = self.offset::<D>(p);
        let mr = self.m.fixed_view::<D, D>(0, 0) * r;
        (r.dot(&mr), mr)
    }

    /// `g(p) = q(p) − 1`: negative inside the full-size obstacle.
    #[inline]
    pub fn g(&self, p: &[f64]) -> f64 {
        self.q(p) - 1.0
    }

    /// A copy moved by `shift` and with all semi-axes multiplied by `factor`.
    pub fn moved_and_scaled(&self, shift: &[f64; 3], factor: f64) -> Self {
        let c = (self.center + Vector3::from(*shift)).into();
        let ax = [
            self.semi_axes[0] * factor,
            self.semi_axes[1] * factor,
            self.semi_axes[2] * factor,
        ];
        Self::new(self.dim, c, ax, self.rotation, self.cylinder)
    }

    /// `max(a, b, c)` over the finite semi-axes (the "size" used to order obstacles).
    pub fn largest_axis(&self) -> f64 {
        let n = if self.dim == 3 && !self.cylinder {
            3
        } else {
            2
        };
        self.semi_axes[..n].iter().fold(0.0f64, |m, &v| m.max(v))
    }

    /// Metric distance of the centre from the segment `p0 → p1`: `sqrt(min_t q(p0 + t (p1 − p0)))`
    /// and the minimising point.
    pub fn segment_metric_distance(&self, p0: &[f64], p1: &[f64]) -> (f64, [f64; 3]) {
        // q(p0 + t d) is quadratic in t: q0 + 2 t (p0 − c)ᵀ M d + t² dᵀ M d.
        let d = self.dim;
        let mut dir = [0.0; 3];
        let mut r0 = [0.0; 3];
        for a in 0..d {
            dir[a] = p1[a] - p0[a];
            r0[a] = p0[a] - self.center[a];
        }
        let (mut b, mut c2) = (0.0, 0.0);
        for a in 0..d {
            for e in 0..d {
                b += r0[a] * self.m[(a, e)] * dir[e];
                c2 += dir[a] * self.m[(a, e)] * dir[e];
            }
        }
        let t = if c2 > 0.0 {
            (-b / c2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mut p = [0.0; 3];
        for a in 0..d {
            p[a] = p0[a] + t * dir[a];
        }
        (self.q(&p[..d]).max(0.0).sqrt(), p)
    }

    /// The metric length `|A⁻¹ Rᵀ v|` of a displacement `v` (how far, in units of the obstacle's
    /// own axes, `v` moves a point).
    pub fn metric_length(&self, v: &[f64; 3]) -> f64 {
        let d = self.dim;
        let mut s = 0.0;
        for a in 0..d {
            for b in 0..d {
                s += v[a] * self.m[(a, b)] * v[b];
            }
        }
        s.max(0.0).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_ellipse_matches_its_formula() {
        let q = Quadric::new(
            2,
            [7.4, 7.8, 0.0],
            [2.25, 1.5, 1.0],
            std::f64::consts::FRAC_PI_4,
            false,
        );
        let (s, c) = std::f64::consts::FRAC_PI_4.sin_cos();
        for p in [[7.4, 7.8], [9.0, 9.5], [5.0, 9.0], [0.0, 0.0]] {
            let (dx, dy) = (p[0] - 7.4, p[1] - 7.8);
            let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
            let g = (u / 2.25).powi(2) + (v / 1.5).powi(2) - 1.0;
            assert!((q.g(&p) - g).abs() < 1e-12);
        }
        // On the first axis at distance a: boundary.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let p = [7.4 + 2.25 * s, 7.8 + 2.25 * s];
        assert!(q.g(&p).abs() < 1e-12);
    }

    #[test]
    fn gradient_is_consistent() {
        let q = Quadric::new(3, [1.0, 2.0, 0.5], [2.0, 1.0, 3.0], 0.3, false);
        let p = [0.3, -0.7, 1.1];
        let mut g = [0.0; 3];
        q.q_grad(&p, &mut g);
        for a in 0..3 {
            let mut pp = p;
            let h = 1e-6;
            pp[a] += h;
            let mut pm = p;
            pm[a] -= h;
            let fd = (q.q(&pp) - q.q(&pm)) / (2.0 * h);
            assert!((fd - g[a]).abs() < 1e-7, "{a}: {fd} vs {}", g[a]);
        }
    }

    #[test]
    fn cylinder_ignores_altitude() {
        let q = Quadric::new(3, [1.0, 1.0, 0.0], [1.0, 2.0, f64::INFINITY], 0.0, true);
        assert_eq!(q.q(&[2.0, 1.0, 0.0]), q.q(&[2.0, 1.0, 100.0]));
        assert!((q.g(&[2.0, 1.0, 7.0])).abs() < 1e-15);
    }
}
