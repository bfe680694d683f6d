//! The Hamiltonian BVP of the paper (eqs. 10–12 in 2D, the analogue of section 4 in 3D).
//!
//! Nondimensional frame (see [`super::frame::Frame`]): speed `V = 1`, start at the origin,
//! `|goal − start| = 1`. Unknowns on `s = t / tf ∈ [0, 1]`, with `d ∈ {2, 3}`:
//!
//! ```text
//! y = (x_1..x_d, λ_1..λ_d, tf)            n = 2d + 1
//! x'  = −V tf λ / |λ|                      (optimal heading: the "negative" root, eq. 10)
//! λ'  = −tf ∇P(x)                          (adjoint, eq. 9)
//! tf' = 0
//! P(x) = Σ_i k_i / (q_i(x) − σ_i)          (penalty, σ_i = n / N_i of the continuation)
//! BC:  x(0) = x_0 (d conditions),  x(1) = x_f,  H(1) = 1 + P(x(1)) − V |λ(1)| = 0   (eqs. 11–12)
//! ```
//!
//! The Jacobian `∂f/∂y` (rows: x', λ', tf'; columns: x, λ, tf):
//!
//! ```text
//!          x            λ                               tf
//! x'  [    0     −V tf (I − λ̂λ̂ᵀ)/|λ|                  −V λ̂  ]
//! λ'  [ −tf ∇²P          0                              −∇P  ]
//! tf' [    0             0                               0   ]
//! ∇P  = −Σ k_i ∇q_i / g_i²,    ∇²P = Σ k_i (2 ∇q_i ∇q_iᵀ / g_i³ − 2 M_i / g_i²)
//! ```
//!
//! In a wind `w(x)` (see [`super::wind`]; internal units, `|w| < V`) the ground velocity is
//! the air velocity plus the wind, and the wind's terms are added to the still-air ones (which
//! are computed exactly as without wind):
//!
//! ```text
//! x'  = tf (−V λ/|λ| + w(x))
//! λ'  = −tf (∇P(x) + (∂w/∂x)ᵀ λ)
//! H   = 1 + P(x) − V |λ| + λ·w(x),   H(1) = 0
//! ```
use crate::bvp::Problem;

use super::layout::StateLayout;
use super::obstacle::Quadric;
use super::wind::WindField;

/// One active penalty term `k / (q(x) − σ)`.
#[derive(Clone, Debug)]
pub struct PenaltyTerm {
    /// The obstacle's quadric `q` at full size (`sigma` sets how far it is grown).
    pub quadric: Quadric,
    /// Shrink parameter: the term is singular on `q = σ` (`σ = 1`: full size).
    pub sigma: f64,
    /// Weight `k`.
    pub k: f64,
}

/// The UAV minimum-time BVP for a given set of penalty terms.
#[derive(Clone, Debug)]
pub struct UavProblem {
    /// Space dimension.
    pub d: usize,
    /// Start `x_0` (nondimensional).
    pub x0: [f64; 3],
    /// Goal `x_f` (nondimensional).
    pub xf: [f64; 3],
    /// Speed (1 in the nondimensional frame).
    pub v: f64,
    /// Active penalty terms.
    pub terms: Vec<PenaltyTerm>,
    /// The wind `w(x)` (`None`: still air, the paper's equations untouched).
    pub wind: Option<WindField>,
}

/// `with_dim!(d, |d| body)`: `body` with `d` bound to the literal 2 or 3 (the space
/// dimensions; the `#[inline(always)]` kernels it calls are then compiled once per dimension,
/// loops unrolled), or to the run-time value otherwise. Same arithmetic, same bits.
macro_rules! with_dim {
    ($dim:expr, |$d:ident| $body:expr) => {
        match $dim {
            2 => {
                let $d = 2;
                $body
            }
            3 => {
                let $d = 3;
                $body
            }
            $d => $body,
        }
    };
}

impl UavProblem {
    /// The layout of this problem's state `(x, λ, tf)`.
    #[inline(always)]
    pub fn layout(&self) -> StateLayout {
        StateLayout::new(self.d)
    }

    /// `P(x)`.
    pub fn penalty(&self, x: &[f64]) -> f64 {
        self.terms
            .iter()
            .map(|t| t.k / (t.quadric.q(x) - t.sigma))
            .sum()
    }

    /// `P(x)` and `∇P(x)` (into `grad[..d]`).
    pub fn penalty_grad(&self, x: &[f64], grad: &mut [f64; 3]) -> f64 {
        with_dim!(self.d, |d| self.penalty_grad_in(x, grad, d))
    }

    #[inline(always)]
    fn penalty_grad_in(&self, x: &[f64], grad: &mut [f64; 3], d: usize) -> f64 {
        self.penalty_grad_margin_in(x, grad, d).0
    }

    /// `P(x)`, `∇P(x)` (into `grad[..d]`) and [`UavProblem::min_margin`] at `x`, from one
    /// evaluation of each `q_i` (the same bits as the separate calls).
    #[inline(always)]
    fn penalty_grad_margin_in(&self, x: &[f64], grad: &mut [f64; 3], d: usize) -> (f64, f64) {
        *grad = [0.0; 3];
        let mut p = 0.0;
        let mut margin = f64::INFINITY;
        let mut gq = [0.0; 3];
        for t in &self.terms {
            let g = t.quadric.q_grad_in(x, &mut gq, d) - t.sigma;
            margin = margin.min(g);
            let w = t.k / g;
            p += w;
            let c = w / g;
            for a in 0..d {
                grad[a] -= c * gq[a];
            }
        }
        (p, margin)
    }

    /// `∇P(x)` and `∇²P(x)`.
    #[inline(always)]
    fn penalty_hessian_in(
        &self,
        x: &[f64],
        grad: &mut [f64; 3],
        hess: &mut [[f64; 3]; 3],
        d: usize,
    ) {
        *grad = [0.0; 3];
        *hess = [[0.0; 3]; 3];
        let mut gq = [0.0; 3];
        for t in &self.terms {
            let g = t.quadric.q_grad_in(x, &mut gq, d) - t.sigma;
            let c2 = t.k / (g * g);
            let c3 = 2.0 * c2 / g;
            for a in 0..d {
                grad[a] -= c2 * gq[a];
                for b in 0..d {
                    hess[a][b] += c3 * gq[a] * gq[b] - 2.0 * c2 * t.quadric.m[(a, b)];
                }
            }
        }
    }

    /// Smallest `q_i(x) − σ_i` over the active terms (`+∞` if none).
    pub fn min_margin(&self, x: &[f64]) -> f64 {
        with_dim!(self.d, |d| self.min_margin_in(x, d))
    }

    #[inline(always)]
    fn min_margin_in(&self, x: &[f64], d: usize) -> f64 {
        self.terms
            .iter()
            .map(|t| t.quadric.q_in(x, d) - t.sigma)
            .fold(f64::INFINITY, f64::min)
    }

    /// Hamiltonian `H = 1 + P(x) − V |λ|` at a state (constant along exact solutions).
    pub fn hamiltonian(&self, y: &[f64]) -> f64 {
        let l = self.layout();
        let h = 1.0 + self.penalty(l.pos(y)) - self.v * norm(l.costate(y));
        match &self.wind {
            None => h,
            Some(w) => {
                let wv = w.velocity(l.pos(y));
                h + (0..self.d).map(|a| l.costate(y)[a] * wv[a]).sum::<f64>()
            }
        }
    }

    #[inline(always)]
    fn rhs_in(&self, y: &[f64], f: &mut [f64], d: usize) {
        self.rhs_checked_in(y, f, d, false);
    }

    /// [`Problem::rhs`] into `f`; with `check`, first [`Problem::in_domain`] from the same
    /// `q_i(x) − σ_i` (returns `false`, `f` unspecified, outside the domain).
    #[inline(always)]
    fn rhs_checked_in(&self, y: &[f64], f: &mut [f64], d: usize, check: bool) -> bool {
        let l = StateLayout::new(d);
        let (x, lam, tf) = l.split(y);
        let ln = norm(lam);
        let positive = tf > 0.0 && ln > 0.0;
        if check && !positive {
            return false;
        }
        let mut gp = [0.0; 3];
        let (_, margin) = self.penalty_grad_margin_in(x, &mut gp, d);
        let clear = margin > 0.0;
        if check && !clear {
            return false;
        }
        for a in 0..d {
            f[a] = -self.v * tf * lam[a] / ln;
            f[l.costate_start() + a] = -tf * gp[a];
        }
        f[l.tf_index()] = 0.0;
        if let Some(wind) = &self.wind {
            wind_rhs(wind, y, f, d);
        }
        true
    }

    #[inline(always)]
    fn jacobian_in(&self, y: &[f64], jac: &mut [f64], d: usize) {
        let l = StateLayout::new(d);
        let (n, lc, tc) = (l.n(), l.costate_start(), l.tf_index());
        let (x, lam, tf) = l.split(y);
        let ln = norm(lam);
        let mut gp = [0.0; 3];
        let mut hp = [[0.0; 3]; 3];
        self.penalty_hessian_in(x, &mut gp, &mut hp, d);
        jac.iter_mut().for_each(|v| *v = 0.0);
        for a in 0..d {
            let la = lam[a] / ln;
            for b in 0..d {
                let lb = lam[b] / ln;
                let delta = if a == b { 1.0 } else { 0.0 };
                // ∂x'_a/∂λ_b
                jac[a * n + lc + b] = -self.v * tf * (delta - la * lb) / ln;
                // ∂λ'_a/∂x_b
                jac[(lc + a) * n + b] = -tf * hp[a][b];
            }
            jac[a * n + tc] = -self.v * la;
            jac[(lc + a) * n + tc] = -gp[a];
        }
        if let Some(wind) = &self.wind {
            wind_jacobian(wind, y, jac, d);
        }
    }
}

/// The wind's part of the right-hand side: `x' += tf w(x)`, `λ' −= tf (∂w/∂x)ᵀ λ`.
#[inline(always)]
fn wind_rhs(wind: &WindField, y: &[f64], f: &mut [f64], d: usize) {
    let l = StateLayout::new(d);
    let (x, lam, tf) = l.split(y);
    let s = wind.sample(x);
    for a in 0..d {
        f[a] += tf * s.w[a];
        let jt: f64 = (0..d).map(|c| s.jac[c][a] * lam[c]).sum();
        f[l.costate_start() + a] -= tf * jt;
    }
}

/// The wind's part of the Jacobian (see [`wind_rhs`]): `∂x'/∂x += tf ∂w/∂x`, `∂x'/∂tf += w`,
/// `∂λ'_a/∂x_b −= tf Σ_c λ_c ∂²w_c/∂x_a∂x_b`, `∂λ'_a/∂λ_c −= tf ∂w_c/∂x_a`,
/// `∂λ'/∂tf −= (∂w/∂x)ᵀ λ`.
#[inline(always)]
fn wind_jacobian(wind: &WindField, y: &[f64], jac: &mut [f64], d: usize) {
    let l = StateLayout::new(d);
    let (n, lc, tc) = (l.n(), l.costate_start(), l.tf_index());
    let (x, lam, tf) = l.split(y);
    if wind.is_uniform() {
        let w = wind.velocity(x);
        for a in 0..d {
            jac[a * n + tc] += w[a];
        }
        return;
    }
    let (s, hess) = wind.sample2(x);
    for a in 0..d {
        jac[a * n + tc] += s.w[a];
        let mut jt = 0.0;
        for c in 0..d {
            jac[a * n + c] += tf * s.jac[a][c];
            jac[(lc + a) * n + lc + c] -= tf * s.jac[c][a];
            jt += s.jac[c][a] * lam[c];
        }
        jac[(lc + a) * n + tc] -= jt;
        for b in 0..d {
            let h: f64 = (0..d).map(|c| lam[c] * hess[c][a][b]).sum();
            jac[(lc + a) * n + b] -= tf * h;
        }
    }
}

#[inline]
fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

impl Problem for UavProblem {
    fn dimension(&self) -> usize {
        self.layout().n()
    }

    fn left_bc_count(&self) -> usize {
        self.d
    }

    fn rhs(&self, _s: f64, y: &[f64], f: &mut [f64]) {
        with_dim!(self.d, |d| self.rhs_in(y, f, d))
    }

    fn jacobian(&self, _s: f64, y: &[f64], jac: &mut [f64]) {
        with_dim!(self.d, |d| self.jacobian_in(y, jac, d))
    }

    fn left_bc(&self, ya: &[f64], r: &mut [f64]) {
        for a in 0..self.d {
            r[a] = ya[a] - self.x0[a];
        }
    }

    fn left_bc_jacobian(&self, _ya: &[f64], jac: &mut [f64]) {
        let n = self.layout().n();
        jac.iter_mut().for_each(|v| *v = 0.0);
        for a in 0..self.d {
            jac[a * n + a] = 1.0;
        }
    }

    fn right_bc(&self, yb: &[f64], r: &mut [f64]) {
        let d = self.d;
        for a in 0..d {
            r[a] = yb[a] - self.xf[a];
        }
        r[d] = self.hamiltonian(yb);
    }

    fn right_bc_jacobian(&self, yb: &[f64], jac: &mut [f64]) {
        let (d, l) = (self.d, self.layout());
        let (n, lc) = (l.n(), l.costate_start());
        jac.iter_mut().for_each(|v| *v = 0.0);
        for a in 0..d {
            jac[a * n + a] = 1.0;
        }
        let mut gp = [0.0; 3];
        self.penalty_grad(l.pos(yb), &mut gp);
        let lam = l.costate(yb);
        let ln = norm(lam);
        // Row d: the Hamiltonian condition.
        for a in 0..d {
            jac[d * n + a] = gp[a];
            jac[d * n + lc + a] = -self.v * lam[a] / ln;
        }
        if let Some(wind) = &self.wind {
            // H += λ·w(x): ∂H/∂x_a += Σ_c λ_c ∂w_c/∂x_a, ∂H/∂λ_a += w_a.
            let s = wind.sample(l.pos(yb));
            for a in 0..d {
                let jt: f64 = (0..d).map(|c| lam[c] * s.jac[c][a]).sum();
                jac[d * n + a] += jt;
                jac[d * n + lc + a] += s.w[a];
            }
        }
    }

    fn in_domain(&self, _s: f64, y: &[f64]) -> bool {
        with_dim!(self.d, |d| {
            let (x, lam, tf) = StateLayout::new(d).split(y);
            tf > 0.0 && norm(lam) > 0.0 && self.min_margin_in(x, d) > 0.0
        })
    }

    fn rhs_in_domain(&self, _s: f64, y: &[f64], f: &mut [f64]) -> bool {
        with_dim!(self.d, |d| self.rhs_checked_in(y, f, d, true))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(d: usize) -> UavProblem {
        let mut terms = vec![
            PenaltyTerm {
                quadric: Quadric::new(d, [0.3, 0.2, 0.1], [0.1, 0.05, 0.2], 0.7, false),
                sigma: 0.6,
                k: 0.01,
            },
            PenaltyTerm {
                quadric: Quadric::new(d, [0.6, 0.5, -0.1], [0.08, 0.12, 0.3], -0.4, d == 3),
                sigma: 1.0,
                k: 0.0145,
            },
        ];
        if d == 3 {
            terms.push(PenaltyTerm {
                quadric: Quadric::new(3, [0.5, 0.1, 0.0], [0.1, 0.2, 0.1], 0.0, false),
                sigma: 0.3,
                k: 0.02,
            });
        }
        UavProblem {
            d,
            x0: [0.0; 3],
            xf: [0.7, 0.7, 0.1],
            v: 1.0,
            terms,
            wind: None,
        }
    }

    /// [`problem`] in a uniform wind (`grid: false`) or a sheared and swirling gridded one.
    fn windy(d: usize, grid: bool) -> UavProblem {
        use crate::model::frame::Frame;
        use crate::model::wind::GridInput;
        let frame = Frame::new(&[0.0; 3][..d], &[1.0, 0.0, 0.0][..d], 1.0);
        let wind = if grid {
            let (nx, ny) = (9, 8);
            let (mut u, mut v) = (vec![], vec![]);
            for j in 0..ny {
                for i in 0..nx {
                    let (x, y) = (-1.0 + 0.4 * i as f64, -1.0 + 0.35 * j as f64);
                    u.push(0.3 * y + 0.1 * (2.0 * x).sin());
                    v.push(-0.2 * x * y);
                }
            }
            let g = GridInput {
                origin: [-1.0, -1.0],
                spacing: [0.4, 0.35],
                nx,
                ny,
                u: &u,
                v: &v,
            };
            WindField::grid(&g, &frame)
        } else {
            WindField::uniform([0.3, -0.2, 0.1], &frame)
        };
        UavProblem {
            wind: Some(wind),
            ..problem(d)
        }
    }

    fn fd_check(
        n: usize,
        rows: usize,
        y: &[f64],
        f: impl Fn(&[f64], &mut [f64]),
        jac: &[f64],
    ) -> f64 {
        let mut worst: f64 = 0.0;
        for b in 0..n {
            let h = 1e-7 * (1.0 + y[b].abs());
            let (mut yp, mut ym) = (y.to_vec(), y.to_vec());
            yp[b] += h;
            ym[b] -= h;
            let (mut fp, mut fm) = (vec![0.0; rows], vec![0.0; rows]);
            f(&yp, &mut fp);
            f(&ym, &mut fm);
            for a in 0..rows {
                let fd = (fp[a] - fm[a]) / (2.0 * h);
                let an = jac[a * n + b];
                worst = worst.max((fd - an).abs() / (1.0 + an.abs()));
            }
        }
        worst
    }

    #[test]
    fn rhs_and_bc_jacobians_match_finite_differences() {
        let cases = [2, 3]
            .into_iter()
            .flat_map(|d| [problem(d), windy(d, false), windy(d, true)]);
        for p in cases {
            let d = p.d;
            let n = p.dimension();
            let y: Vec<f64> = (0..n)
                .map(|i| [0.41, 0.33, -0.6, -0.8, 1.3, 0.2, 0.9][i % 7] + 0.01 * i as f64)
                .collect();
            let mut y = y;
            p.layout().set_tf(&mut y, 1.3);
            assert!(p.in_domain(0.5, &y));
            let mut jac = vec![0.0; n * n];
            p.jacobian(0.5, &y, &mut jac);
            let e = fd_check(n, n, &y, |y, f| p.rhs(0.5, y, f), &jac);
            assert!(e < 1e-6, "d={d}: rhs Jacobian error {e}");

            let nb = n - d;
            let mut jb = vec![0.0; nb * n];
            p.right_bc_jacobian(&y, &mut jb);
            let e = fd_check(n, nb, &y, |y, r| p.right_bc(y, r), &jb);
            assert!(e < 1e-6, "d={d}: right BC Jacobian error {e}");

            let mut ja = vec![0.0; d * n];
            p.left_bc_jacobian(&y, &mut ja);
            let e = fd_check(n, d, &y, |y, r| p.left_bc(y, r), &ja);
            assert!(e < 1e-9, "d={d}: left BC Jacobian error {e}");
        }
    }

    /// The kernels compiled for the literal dimensions 2 and 3 ([`with_dim!`]) compute
    /// exactly what the run-time-sized ones do, bit for bit.
    #[test]
    fn dimension_specialised_kernels_match_the_generic_ones_bitwise() {
        for d in [2, 3] {
            let p = problem(d);
            let n = p.layout().n();
            let y: Vec<f64> = (0..n).map(|i| 0.2 + 0.13 * i as f64).collect();
            let gd = std::hint::black_box(d);
            let (mut f, mut fg) = (vec![0.0; n], vec![0.0; n]);
            p.rhs(0.5, &y, &mut f);
            p.rhs_in(&y, &mut fg, gd);
            assert_eq!(f, fg, "rhs, d={d}");
            let (mut j, mut jg) = (vec![0.0; n * n], vec![0.0; n * n]);
            p.jacobian(0.5, &y, &mut j);
            p.jacobian_in(&y, &mut jg, gd);
            assert_eq!(j, jg, "jacobian, d={d}");
            assert_eq!(
                p.min_margin(&y[..d]).to_bits(),
                p.min_margin_in(&y[..d], gd).to_bits()
            );
        }
    }

    /// The fused domain test and right-hand side agree with [`Problem::in_domain`] and
    /// [`Problem::rhs`] called one after the other, bit for bit, inside and outside the domain.
    #[test]
    fn rhs_in_domain_is_in_domain_then_rhs() {
        for p in [2, 3]
            .into_iter()
            .flat_map(|d| [problem(d), windy(d, true)])
        {
            let (n, l) = (p.dimension(), p.layout());
            let mut seen = [0; 2];
            for step in 0..60 {
                let t = f64::from(step) / 59.0;
                let mut y: Vec<f64> = (0..n).map(|i| 0.9 * t - 0.1 * i as f64).collect();
                l.pos_mut(&mut y)[0] = 0.3 + 0.1 * (7.0 * t).sin();
                l.set_tf(&mut y, if step % 7 == 3 { -0.5 } else { 1.2 });
                if step % 11 == 5 {
                    l.costate_mut(&mut y).fill(0.0);
                }
                let (mut f, mut g) = (vec![0.0; n], vec![0.0; n]);
                let inside = p.in_domain(0.5, &y);
                seen[usize::from(inside)] += 1;
                assert_eq!(p.rhs_in_domain(0.5, &y, &mut f), inside, "y = {y:?}");
                if inside {
                    p.rhs(0.5, &y, &mut g);
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&f), bits(&g), "y = {y:?}");
                }
            }
            // Both branches are exercised.
            assert!(seen[0] > 10 && seen[1] > 10, "{seen:?}");
        }
    }

    #[test]
    fn hamiltonian_is_zero_on_the_free_straight_line() {
        // No obstacles: x' = −tf λ̂, |λ| = 1/V makes H = 0.
        let p = UavProblem {
            d: 2,
            x0: [0.0; 3],
            xf: [1.0, 0.0, 0.0],
            v: 1.0,
            terms: vec![],
            wind: None,
        };
        assert!(p.hamiltonian(&[1.0, 0.0, -1.0, 0.0, 1.0]).abs() < 1e-15);
        let mut f = [0.0; 5];
        p.rhs(0.0, &[0.0, 0.0, -1.0, 0.0, 1.0], &mut f);
        assert_eq!(f, [1.0, 0.0, 0.0, 0.0, 0.0]);
    }
}
