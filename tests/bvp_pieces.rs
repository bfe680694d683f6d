//! Kernel-level tests of the BVP solver: scheme residuals against hand-derived values, the
//! analytic Jacobian against finite differences, the ABD solver against a dense solve, and
//! the order of the MIRK6 correction.

use uavplan::bvp::abd::Abd;
use uavplan::bvp::collocation::{assemble, defect6, residual, Buffers};
use uavplan::bvp::{Problem, Statistics};

/// `y' = g(t)` (quadrature problem), one component; BC `y(a) = 0`.
struct Quad<G: Fn(f64) -> f64>(G);
impl<G: Fn(f64) -> f64> Problem for Quad<G> {
    fn dimension(&self) -> usize {
        1
    }
    fn left_bc_count(&self) -> usize {
        1
    }
    fn rhs(&self, s: f64, _y: &[f64], f: &mut [f64]) {
        f[0] = (self.0)(s);
    }
    fn jacobian(&self, _s: f64, _y: &[f64], j: &mut [f64]) {
        j[0] = 0.0;
    }
    fn left_bc(&self, ya: &[f64], r: &mut [f64]) {
        r[0] = ya[0];
    }
    fn left_bc_jacobian(&self, _ya: &[f64], j: &mut [f64]) {
        j[0] = 1.0;
    }
    fn right_bc(&self, _yb: &[f64], _r: &mut [f64]) {}
    fn right_bc_jacobian(&self, _yb: &[f64], _j: &mut [f64]) {}
}

/// A nonlinear 3-component system with 1 left and 2 right conditions.
struct Nonlin;
impl Problem for Nonlin {
    fn dimension(&self) -> usize {
        3
    }
    fn left_bc_count(&self) -> usize {
        1
    }
    fn rhs(&self, s: f64, y: &[f64], f: &mut [f64]) {
        f[0] = y[1] * y[2] + s;
        f[1] = -y[0].sin() + y[2] * y[2];
        f[2] = (y[0] - y[1]).exp() * 0.3 - s * y[2];
    }
    fn jacobian(&self, s: f64, y: &[f64], j: &mut [f64]) {
        let e = (y[0] - y[1]).exp() * 0.3;
        j.copy_from_slice(&[0.0, y[2], y[1], -y[0].cos(), 0.0, 2.0 * y[2], e, -e, -s]);
    }
    fn left_bc(&self, ya: &[f64], r: &mut [f64]) {
        r[0] = ya[0] * ya[1] - 0.5;
    }
    fn left_bc_jacobian(&self, ya: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[ya[1], ya[0], 0.0]);
    }
    fn right_bc(&self, yb: &[f64], r: &mut [f64]) {
        r[0] = yb[1] - yb[2] * yb[2];
        r[1] = yb[0] + yb[2];
    }
    fn right_bc_jacobian(&self, yb: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[0.0, 1.0, -2.0 * yb[2], 1.0, 0.0, 1.0]);
    }
}

#[test]
fn mirk4_residual_hand_values() {
    // y = t⁵ on one interval [0,1]: Simpson gives (0 + 4·5/16 + 5)/6 = 25/24, so φ = −1/24.
    let p = Quad(|t: f64| 5.0 * t.powi(4));
    let grid = [0.0, 1.0];
    let y = [0.0, 1.0];
    let mut b = Buffers::default();
    b.resize(1, 1);
    let mut res = vec![0.0; 2];
    let mut st = Statistics::default();
    assert!(residual(&p, &grid, &y, &mut b, &mut res, true, &mut st));
    assert!((res[1] + 1.0 / 24.0).abs() < 1e-15, "{res:?}");
    assert_eq!(res[0], 0.0);
    assert_eq!(st.ode_evals, 3);
    // Midpoint y_{1/2} = 1/2 − (5 − 0)/8 = −1/8.
    assert!((b.ymid[0] + 0.125).abs() < 1e-15);
}

#[test]
fn mirk4_exact_on_cubic_system() {
    // y0 = t³, y1 = 3t²: y0' = y1, y1' = 6t. MIRK4 integrates cubics exactly.
    struct Cubic;
    impl Problem for Cubic {
        fn dimension(&self) -> usize {
            2
        }
        fn left_bc_count(&self) -> usize {
            1
        }
        fn rhs(&self, s: f64, y: &[f64], f: &mut [f64]) {
            f[0] = y[1];
            f[1] = 6.0 * s;
        }
        fn jacobian(&self, _s: f64, _y: &[f64], j: &mut [f64]) {
            j.copy_from_slice(&[0.0, 1.0, 0.0, 0.0]);
        }
        fn left_bc(&self, ya: &[f64], r: &mut [f64]) {
            r[0] = ya[0] + 1.0;
        }
        fn left_bc_jacobian(&self, _ya: &[f64], j: &mut [f64]) {
            j.copy_from_slice(&[1.0, 0.0]);
        }
        fn right_bc(&self, yb: &[f64], r: &mut [f64]) {
            r[0] = yb[0] - 8.0;
        }
        fn right_bc_jacobian(&self, _yb: &[f64], j: &mut [f64]) {
            j.copy_from_slice(&[1.0, 0.0]);
        }
    }
    let grid = [-1.0, -0.3, 0.4, 1.1, 2.0];
    let mut y = vec![0.0; 10];
    for (j, &s) in grid.iter().enumerate() {
        y[2 * j] = s * s * s;
        y[2 * j + 1] = 3.0 * s * s;
    }
    let mut b = Buffers::default();
    b.resize(2, 4);
    let mut res = vec![0.0; 10];
    let mut st = Statistics::default();
    assert!(residual(&Cubic, &grid, &y, &mut b, &mut res, true, &mut st));
    assert!(res.iter().all(|r| r.abs() < 1e-13), "{res:?}");
}

#[test]
fn mirk6_exact_on_quintic_and_order_seven_defect() {
    // Boole's rule is exact for degree-5 integrands, so y' = 6t⁵ gives φ⁶ = φ + ψ = 0.
    let p = Quad(|t: f64| 6.0 * t.powi(5));
    let grid = [0.2, 0.9];
    let y = [0.2f64.powi(6), 0.9f64.powi(6)];
    let mut b = Buffers::default();
    b.resize(1, 1);
    let (mut res, mut psi, mut loc) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 1]);
    let mut st = Statistics::default();
    residual(&p, &grid, &y, &mut b, &mut res, false, &mut st);
    defect6(&p, &grid, &y, &mut b, &mut psi, &mut loc, &mut st);
    assert!((res[1] + psi[1]).abs() < 1e-15, "φ⁶ = {}", res[1] + psi[1]);
    assert!(res[1].abs() > 1e-4);

    // Nonlinear y' = −y², y = 1/(1+t): the MIRK6 local defect on the exact solution is O(h⁷),
    // the MIRK4 one O(h⁵).
    struct Riccati;
    impl Problem for Riccati {
        fn dimension(&self) -> usize {
            1
        }
        fn left_bc_count(&self) -> usize {
            1
        }
        fn rhs(&self, _s: f64, y: &[f64], f: &mut [f64]) {
            f[0] = -y[0] * y[0];
        }
        fn jacobian(&self, _s: f64, y: &[f64], j: &mut [f64]) {
            j[0] = -2.0 * y[0];
        }
        fn left_bc(&self, ya: &[f64], r: &mut [f64]) {
            r[0] = ya[0] - 1.0;
        }
        fn left_bc_jacobian(&self, _ya: &[f64], j: &mut [f64]) {
            j[0] = 1.0;
        }
        fn right_bc(&self, _yb: &[f64], _r: &mut [f64]) {}
        fn right_bc_jacobian(&self, _yb: &[f64], _j: &mut [f64]) {}
    }
    let defects = |h: f64| {
        let grid = [0.0, h];
        let y = [1.0, 1.0 / (1.0 + h)];
        let mut b = Buffers::default();
        b.resize(1, 1);
        let (mut res, mut psi, mut loc) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 1]);
        let mut st = Statistics::default();
        residual(&Riccati, &grid, &y, &mut b, &mut res, false, &mut st);
        defect6(&Riccati, &grid, &y, &mut b, &mut psi, &mut loc, &mut st);
        (res[1].abs(), (res[1] + psi[1]).abs())
    };
    let (a4, a6) = defects(0.1);
    let (b4, b6) = defects(0.05);
    let order4 = (a4 / b4).log2();
    let order6 = (a6 / b6).log2();
    assert!((order4 - 5.0).abs() < 0.3, "MIRK4 defect order {order4}");
    assert!((order6 - 7.0).abs() < 0.3, "MIRK6 defect order {order6}");
}

#[test]
fn analytic_blocks_match_finite_differences() {
    let p = Nonlin;
    let n = 3;
    let na = 1;
    let grid = [0.0, 0.3, 0.45, 1.0];
    let m = grid.len() - 1;
    let big = n * (m + 1);
    let y: Vec<f64> = (0..big).map(|k| 0.3 + 0.1 * (k as f64).sin()).collect();
    let mut b = Buffers::default();
    b.resize(n, m);
    let mut st = Statistics::default();
    let mut r0 = vec![0.0; big];
    residual(&p, &grid, &y, &mut b, &mut r0, false, &mut st);
    let mut abd = Abd::default();
    abd.resize(n, na, m);
    assemble(&p, &grid, &y, &mut b, &mut abd, &mut st);
    // Finite-difference full Jacobian (central differences).
    let eps = 1e-6;
    let mut fd = vec![0.0; big * big];
    let (mut rp, mut rm) = (vec![0.0; big], vec![0.0; big]);
    for c in 0..big {
        let mut yp = y.clone();
        yp[c] += eps;
        residual(&p, &grid, &yp, &mut b, &mut rp, false, &mut st);
        let mut ym = y.clone();
        ym[c] -= eps;
        residual(&p, &grid, &ym, &mut b, &mut rm, false, &mut st);
        for r in 0..big {
            fd[r * big + c] = (rp[r] - rm[r]) / (2.0 * eps);
        }
    }
    let mut worst = 0.0f64;
    // Left BC rows.
    let left = abd.left_rows_mut().to_vec();
    for c in 0..n {
        worst = worst.max((left[c] - fd[c]).abs());
    }
    for i in 0..m {
        let blk = abd.interval_rows_mut(i).to_vec();
        for r in 0..n {
            for c in 0..2 * n {
                let row = na + i * n + r;
                let col = i * n + c;
                worst = worst.max((blk[r * 2 * n + c] - fd[row * big + col]).abs());
            }
        }
    }
    let right = abd.right_rows_mut().to_vec();
    for r in 0..n - na {
        for c in 0..n {
            let row = na + m * n + r;
            worst = worst.max((right[r * n + c] - fd[row * big + m * n + c]).abs());
        }
    }
    assert!(worst < 1e-7, "largest Jacobian discrepancy {worst}");
}

/// Deterministic pseudo-random numbers in [-1, 1].
fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

#[test]
fn abd_solve_matches_dense_lu() {
    let (n, na, m) = (4usize, 2usize, 5usize);
    let big = n * (m + 1);
    let mut st = 7u64;
    let mut abd = Abd::default();
    abd.resize(n, na, m);
    let mut dense = nalgebra::DMatrix::<f64>::zeros(big, big);
    {
        let l = abd.left_rows_mut();
        for r in 0..na {
            for c in 0..n {
                let v = lcg(&mut st);
                l[r * 2 * n + c] = v;
                l[r * 2 * n + n + c] = 0.0;
                dense[(r, c)] = v;
            }
        }
    }
    for i in 0..m {
        let blk = abd.interval_rows_mut(i);
        for r in 0..n {
            for c in 0..2 * n {
                let v = lcg(&mut st);
                blk[r * 2 * n + c] = v;
                dense[(na + i * n + r, i * n + c)] = v;
            }
        }
    }
    {
        let rr = abd.right_rows_mut();
        for r in 0..n - na {
            for c in 0..n {
                let v = lcg(&mut st);
                rr[r * n + c] = v;
                dense[(na + m * n + r, m * n + c)] = v;
            }
        }
    }
    let rhs: Vec<f64> = (0..big).map(|_| lcg(&mut st)).collect();
    let expect = dense
        .clone()
        .lu()
        .solve(&nalgebra::DVector::from_vec(rhs.clone()))
        .expect("nonsingular");
    let mut x = rhs.clone();
    abd.factor().expect("nonsingular");
    abd.solve(&mut x);
    for k in 0..big {
        assert!(
            (x[k] - expect[k]).abs() < 1e-9 * (1.0 + expect[k].abs()),
            "component {k}: {} vs {}",
            x[k],
            expect[k]
        );
    }
}

/// `u'' = −u`: `y = (sin s, cos s)`.
struct Harmonic;
impl Problem for Harmonic {
    fn dimension(&self) -> usize {
        2
    }
    fn left_bc_count(&self) -> usize {
        1
    }
    fn rhs(&self, _s: f64, y: &[f64], f: &mut [f64]) {
        f[0] = y[1];
        f[1] = -y[0];
    }
    fn jacobian(&self, _s: f64, _y: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[0.0, 1.0, -1.0, 0.0]);
    }
    fn left_bc(&self, ya: &[f64], r: &mut [f64]) {
        r[0] = ya[0];
    }
    fn left_bc_jacobian(&self, _ya: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
    fn right_bc(&self, yb: &[f64], r: &mut [f64]) {
        r[0] = yb[0] - 1f64.sin();
    }
    fn right_bc_jacobian(&self, _yb: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
}

#[test]
fn dense_output_orders() {
    use uavplan::bvp::collocation::midpoints;
    use uavplan::bvp::Solution;
    // Exact mesh data; the interpolation error alone, quartic (with midpoints) vs cubic.
    let build = |m: usize, with_mid: bool| {
        let grid: Vec<f64> = (0..=m).map(|i| 3.0 * i as f64 / m as f64).collect();
        let mut values = Vec::new();
        let mut derivs = Vec::new();
        for &s in &grid {
            values.extend([s.sin(), s.cos()]);
            derivs.extend([s.cos(), -s.sin()]);
        }
        let mut mid = Vec::new();
        if with_mid {
            let mut b = Buffers::default();
            b.resize(2, m);
            b.f.copy_from_slice(&derivs);
            mid.resize(2 * m, 0.0);
            let mut st = Statistics::default();
            midpoints(&Harmonic, &grid, &values, &mut b, &mut mid, &mut st);
            assert_eq!(st.ode_evals, 2 * m);
        }
        Solution {
            n: 2,
            mesh: grid,
            values,
            derivatives: derivs,
            max_error_estimate: 0.0,
            midpoint_values: mid,
        }
    };
    let err = |sol: &Solution| {
        let mut out = [0.0; 2];
        let mut worst = 0.0f64;
        for k in 0..997 {
            let s = 3.0 * (k as f64 + 0.31) / 997.0;
            sol.eval(s, &mut out);
            worst = worst.max((out[0] - s.sin()).abs().max((out[1] - s.cos()).abs()));
        }
        worst
    };
    let (c8, c16) = (err(&build(8, false)), err(&build(16, false)));
    let (q8, q16) = (err(&build(8, true)), err(&build(16, true)));
    let cubic = (c8 / c16).log2();
    let quartic = (q8 / q16).log2();
    assert!(cubic > 3.8, "cubic Hermite order {cubic}");
    assert!(quartic > 4.8, "quartic order {quartic}");
    assert!(q16 < 0.2 * c16, "quartic {q16} vs cubic {c16}");
}

/// `y' = A(s) y + g(s)`-type nonlinear, non-autonomous 2-component system with a known
/// solution `y = (sin 2s + s², e^{−s} cos s)`: `f = exact' + N(y) − N(exact)`.
struct Manufactured;
impl Manufactured {
    fn exact(s: f64) -> [f64; 2] {
        [(2.0 * s).sin() + s * s, (-s).exp() * s.cos()]
    }
    fn dexact(s: f64) -> [f64; 2] {
        [
            2.0 * (2.0 * s).cos() + 2.0 * s,
            -(-s).exp() * (s.cos() + s.sin()),
        ]
    }
    fn nl(s: f64, y: &[f64]) -> [f64; 2] {
        [y[0] * y[1] + s * y[1].sin(), (y[0] - s * y[1]).exp() * 0.2]
    }
}
impl Problem for Manufactured {
    fn dimension(&self) -> usize {
        2
    }
    fn left_bc_count(&self) -> usize {
        1
    }
    fn rhs(&self, s: f64, y: &[f64], f: &mut [f64]) {
        let (d, a, b) = (
            Self::dexact(s),
            Self::nl(s, y),
            Self::nl(s, &Self::exact(s)),
        );
        f[0] = d[0] + a[0] - b[0];
        f[1] = d[1] + a[1] - b[1];
    }
    fn jacobian(&self, s: f64, y: &[f64], j: &mut [f64]) {
        let e = (y[0] - s * y[1]).exp() * 0.2;
        j.copy_from_slice(&[y[1], y[0] + s * y[1].cos(), e, -s * e]);
    }
    fn left_bc(&self, ya: &[f64], r: &mut [f64]) {
        r[0] = ya[0];
    }
    fn left_bc_jacobian(&self, _ya: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
    fn right_bc(&self, yb: &[f64], r: &mut [f64]) {
        r[0] = yb[1];
    }
    fn right_bc_jacobian(&self, _yb: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[0.0, 1.0]);
    }
}

#[test]
fn mirk8_defect_has_order_nine() {
    use uavplan::bvp::collocation::{defect8, eval_f_mesh, Defect8Out};
    // Exact for degree-7 solutions of y' = g(t) (the 5-point Lobatto quadrature).
    let p = Quad(|t: f64| 8.0 * t.powi(7));
    let grid = [0.2, 0.9];
    let y = [0.2f64.powi(8), 0.9f64.powi(8)];
    let mut b = Buffers::default();
    b.resize(1, 1);
    let (mut phi, mut loc, mut mids) = (vec![0.0; 2], vec![0.0; 1], vec![0.0; 2]);
    let mut st = Statistics::default();
    eval_f_mesh(&p, &grid, &y, &mut b, &mut st);
    let out = Defect8Out {
        phi8: &mut phi,
        local: &mut loc,
        mids: &mut mids,
    };
    defect8(&p, &grid, &y, &mut b, out, &mut st);
    assert!(phi[1].abs() < 1e-15, "φ⁸ = {}", phi[1]);
    assert_eq!(st.ode_evals, 2 + 6);
    // The nonlinear, non-autonomous system: local defect on the exact solution O(h⁹), and
    // the midpoint stage (dense output) O(h⁶) with its derivative f there O(h⁶).
    let defect = |s0: f64, h: f64| {
        let grid = [s0, s0 + h];
        let mut y = Vec::new();
        for &s in &grid {
            y.extend(Manufactured::exact(s));
        }
        let mut b = Buffers::default();
        b.resize(2, 1);
        let (mut phi, mut loc, mut mids) = (vec![0.0; 4], vec![0.0; 1], vec![0.0; 4]);
        let mut st = Statistics::default();
        eval_f_mesh(&Manufactured, &grid, &y, &mut b, &mut st);
        let out = Defect8Out {
            phi8: &mut phi,
            local: &mut loc,
            mids: &mut mids,
        };
        defect8(&Manufactured, &grid, &y, &mut b, out, &mut st);
        let em = Manufactured::exact(s0 + 0.5 * h);
        let dm = Manufactured::dexact(s0 + 0.5 * h);
        (
            phi[1].abs().max(phi[2].abs()),
            (mids[0] - em[0]).abs().max((mids[1] - em[1]).abs()),
            (mids[2] - dm[0]).abs().max((mids[3] - dm[1]).abs()),
        )
    };
    for s0 in [0.1, 0.7] {
        let (a8, am, ad) = defect(s0, 0.4);
        let (b8, bm, bd) = defect(s0, 0.2);
        let order8 = (a8 / b8).log2();
        let mid = (am / bm).log2();
        let der = (ad / bd).log2();
        println!("s0 {s0}: φ⁸ order {order8:.2}, midpoint {mid:.2}, derivative {der:.2}");
        // (h = 0.4 → 0.2 is slightly pre-asymptotic: the observed order is 9.0–9.8; an
        // order-7 defect, e.g. one wrong coefficient, shows ≤ 8.)
        assert!(order8 > 8.7 && order8 < 10.5, "MIRK8 defect order {order8}");
        assert!(mid > 5.7, "midpoint stage order {mid}");
        assert!(der > 5.7, "midpoint derivative order {der}");
    }
}

#[test]
fn quintic_dense_output_has_order_six() {
    use uavplan::bvp::Solution;
    // Exact data at the mesh and at the midpoints (values and derivatives): the interpolant
    // alone, quintic Hermite vs the quartic through the same midpoint values.
    let build = |m: usize, quintic: bool| {
        let grid: Vec<f64> = (0..=m).map(|i| 3.0 * i as f64 / m as f64).collect();
        let mut values = Vec::new();
        let mut derivs = Vec::new();
        for &s in &grid {
            values.extend([s.sin(), s.cos()]);
            derivs.extend([s.cos(), -s.sin()]);
        }
        let mut mid = Vec::new();
        let mut dmid = Vec::new();
        for w in grid.windows(2) {
            let s = 0.5 * (w[0] + w[1]);
            mid.extend([s.sin(), s.cos()]);
            dmid.extend([s.cos(), -s.sin()]);
        }
        if quintic {
            mid.extend(dmid);
        }
        Solution {
            n: 2,
            mesh: grid,
            values,
            derivatives: derivs,
            max_error_estimate: 0.0,
            midpoint_values: mid,
        }
    };
    let err = |sol: &Solution| {
        let mut out = [0.0; 2];
        let mut worst = 0.0f64;
        for k in 0..997 {
            let s = 3.0 * (k as f64 + 0.31) / 997.0;
            sol.eval(s, &mut out);
            worst = worst.max((out[0] - s.sin()).abs().max((out[1] - s.cos()).abs()));
        }
        worst
    };
    let (q8, q16) = (err(&build(8, false)), err(&build(16, false)));
    let (p8, p16) = (err(&build(8, true)), err(&build(16, true)));
    let quartic = (q8 / q16).log2();
    let quintic = (p8 / p16).log2();
    println!("quartic {quartic:.2} ({q16:.1e}), quintic {quintic:.2} ({p16:.1e})");
    assert!(quartic > 4.8, "quartic order {quartic}");
    assert!(quintic > 5.8, "quintic order {quintic}");
    assert!(p16 < 0.2 * q16, "quintic {p16} vs quartic {q16}");
}
