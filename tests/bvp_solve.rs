//! Full solves against exact solutions, every failure status, settings/guess validation,
//! coarsening, the domain rule, a warm-started sequence, and a statistics snapshot.
mod bvp_helpers;

use std::cell::Cell;
use std::sync::atomic::AtomicBool;

use uavplan::bvp::{
    solve, solve_in, Guess, Outcome, Problem, Settings, SettingsError, Status, Workspace,
};

fn uniform(a: f64, b: f64, points: usize) -> Vec<f64> {
    (0..points)
        .map(|i| a + (b - a) * i as f64 / (points - 1) as f64)
        .collect()
}

/// Largest scaled error `|y − y_exact| / (1 + |y_exact|)` at 1000 points not on the mesh.
fn max_error(out: &Outcome, exact: impl Fn(f64, &mut [f64])) -> f64 {
    let sol = &out.solution;
    let n = sol.n;
    let (a, b) = (sol.mesh[0], *sol.mesh.last().unwrap());
    let mut y = vec![0.0; n];
    let mut e = vec![0.0; n];
    let mut worst = 0.0f64;
    for k in 0..1000 {
        // Irrational offsets: independent of any mesh.
        let s = a + (b - a) * ((k as f64 + 0.5 * std::f64::consts::FRAC_1_SQRT_2) / 1000.0);
        sol.eval(s, &mut y);
        exact(s, &mut e);
        for i in 0..n {
            worst = worst.max((y[i] - e[i]).abs() / (1.0 + e[i].abs()));
        }
    }
    worst
}

/// `u'' = u` on `[0, 1]`, `u(0) = 1`, `u(1) = 2`.
struct Linear;
impl Problem for Linear {
    fn dimension(&self) -> usize {
        2
    }
    fn left_bc_count(&self) -> usize {
        1
    }
    fn rhs(&self, _s: f64, y: &[f64], f: &mut [f64]) {
        f[0] = y[1];
        f[1] = y[0];
    }
    fn jacobian(&self, _s: f64, _y: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[0.0, 1.0, 1.0, 0.0]);
    }
    fn left_bc(&self, ya: &[f64], r: &mut [f64]) {
        r[0] = ya[0] - 1.0;
    }
    fn left_bc_jacobian(&self, _ya: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
    fn right_bc(&self, yb: &[f64], r: &mut [f64]) {
        r[0] = yb[0] - 2.0;
    }
    fn right_bc_jacobian(&self, _yb: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
}
fn linear_exact(s: f64, e: &mut [f64]) {
    // u = cosh s + c sinh s with cosh 1 + c sinh 1 = 2.
    let c = (2.0 - 1f64.cosh()) / 1f64.sinh();
    e[0] = s.cosh() + c * s.sinh();
    e[1] = s.sinh() + c * s.cosh();
}

/// Bratu `u'' + λ e^u = 0`, `u(0) = u(1) = 0`.
struct Bratu {
    lambda: f64,
}
impl Problem for Bratu {
    fn dimension(&self) -> usize {
        2
    }
    fn left_bc_count(&self) -> usize {
        1
    }
    fn rhs(&self, _s: f64, y: &[f64], f: &mut [f64]) {
        f[0] = y[1];
        f[1] = -self.lambda * y[0].exp();
    }
    fn jacobian(&self, _s: f64, y: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[0.0, 1.0, -self.lambda * y[0].exp(), 0.0]);
    }
    fn left_bc(&self, ya: &[f64], r: &mut [f64]) {
        r[0] = ya[0];
    }
    fn left_bc_jacobian(&self, _ya: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
    fn right_bc(&self, yb: &[f64], r: &mut [f64]) {
        r[0] = yb[0];
    }
    fn right_bc_jacobian(&self, _yb: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
}
fn bratu_exact(s: f64, e: &mut [f64]) {
    // θ = √2 cosh(θ/4), lower branch, by Newton.
    let mut t: f64 = 1.5;
    for _ in 0..50 {
        let g = t - 2f64.sqrt() * (t / 4.0).cosh();
        let dg = 1.0 - 2f64.sqrt() * (t / 4.0).sinh() / 4.0;
        t -= g / dg;
    }
    let z = (s - 0.5) * t / 2.0;
    e[0] = -2.0 * (z.cosh() / (t / 4.0).cosh()).ln();
    e[1] = -t * z.tanh();
}

/// `ε u'' + u' = 0`, `u(0) = 0`, `u(1) = 1`: boundary layer of width `ε` at `s = 0`.
struct Layer {
    eps: f64,
}
impl Problem for Layer {
    fn dimension(&self) -> usize {
        2
    }
    fn left_bc_count(&self) -> usize {
        1
    }
    fn rhs(&self, _s: f64, y: &[f64], f: &mut [f64]) {
        f[0] = y[1];
        f[1] = -y[1] / self.eps;
    }
    fn jacobian(&self, _s: f64, _y: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[0.0, 1.0, 0.0, -1.0 / self.eps]);
    }
    fn left_bc(&self, ya: &[f64], r: &mut [f64]) {
        r[0] = ya[0];
    }
    fn left_bc_jacobian(&self, _ya: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
    fn right_bc(&self, yb: &[f64], r: &mut [f64]) {
        r[0] = yb[0] - 1.0;
    }
    fn right_bc_jacobian(&self, _yb: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
}
fn layer_exact(eps: f64) -> impl Fn(f64, &mut [f64]) {
    move |s, e| {
        let d = -(-1.0 / eps).exp_m1();
        e[0] = -(-s / eps).exp_m1() / d;
        e[1] = (-s / eps).exp() / (eps * d);
    }
}

fn linear_guess(points: usize) -> Guess {
    Guess::from_fn(2, uniform(0.0, 1.0, points), |s, y| {
        y[0] = s;
        y[1] = 1.0;
    })
}

fn settings(tol: f64) -> Settings {
    Settings {
        tolerance: tol,
        ..Settings::default()
    }
}

#[test]
fn linear_problem_meets_tolerance() {
    for tol in [1e-4, 1e-6, 1e-9] {
        let out = solve(&Linear, linear_guess(5), &settings(tol), None).unwrap();
        assert_eq!(out.status, Status::Converged);
        let err = max_error(&out, linear_exact);
        assert!(err <= 10.0 * tol, "tol {tol}: error {err}");
        assert!(out.solution.max_error_estimate <= tol);
        println!("linear tol {tol:e}: err {err:.2e} {:?}", out.stats);
    }
}

#[test]
fn bratu_meets_tolerance() {
    for tol in [1e-5, 1e-6, 1e-8] {
        let guess = Guess::from_fn(2, uniform(0.0, 1.0, 6), |_, y| y.fill(0.0));
        let out = solve(&Bratu { lambda: 1.0 }, guess, &settings(tol), None).unwrap();
        assert_eq!(out.status, Status::Converged);
        let err = max_error(&out, bratu_exact);
        assert!(err <= 10.0 * tol, "tol {tol}: error {err}");
        // Derivatives are f at the returned values.
        let s = &out.solution;
        for j in 0..s.mesh.len() {
            assert!((s.derivatives[2 * j] - s.values[2 * j + 1]).abs() < 1e-14);
        }
        println!("bratu tol {tol:e}: err {err:.2e} {:?}", out.stats);
    }
}

#[test]
fn boundary_layer_meets_tolerance_with_bounded_mesh() {
    for (eps, tol, bound) in [(1e-3, 1e-6, 200), (1e-4, 1e-6, 350), (1e-4, 1e-8, 2000)] {
        let out = solve(&Layer { eps }, linear_guess(11), &settings(tol), None).unwrap();
        assert_eq!(out.status, Status::Converged, "eps {eps}");
        let err = max_error(&out, layer_exact(eps));
        println!(
            "layer eps {eps:e} tol {tol:e}: err {err:.2e}, {:?}",
            out.stats
        );
        assert!(err <= 10.0 * tol, "eps {eps} tol {tol}: error {err}");
        assert!(
            out.stats.mesh_points <= bound,
            "eps {eps}: {} points",
            out.stats.mesh_points
        );
    }
}

/// A workspace left by other solves (larger mesh, other values), even with its arrays
/// poisoned with NaN, gives the same outcome bit for bit as a fresh one.
#[test]
fn a_reused_workspace_changes_nothing() {
    let bratu = || Guess::from_fn(2, uniform(0.0, 1.0, 6), |_, y| y.fill(0.0));
    let fresh = solve(&Bratu { lambda: 1.0 }, bratu(), &settings(1e-8), None).unwrap();
    let mut ws = Workspace::default();
    let layer = solve_in(
        &Layer { eps: 1e-4 },
        linear_guess(11),
        &settings(1e-6),
        None,
        &mut ws,
    )
    .unwrap();
    assert_eq!(layer.status, Status::Converged);
    for v in [
        &mut ws.res,
        &mut ws.res_t,
        &mut ws.dx,
        &mut ws.dxbar,
        &mut ws.trial,
        &mut ws.psi,
        &mut ws.eta4,
        &mut ws.local,
        &mut ws.local6,
        &mut ws.mids,
        &mut ws.pieces,
        &mut ws.wt,
    ] {
        v.fill(f64::NAN);
    }
    for _ in 0..2 {
        let again = solve_in(
            &Bratu { lambda: 1.0 },
            bratu(),
            &settings(1e-8),
            None,
            &mut ws,
        )
        .unwrap();
        assert_eq!(again.status, fresh.status);
        assert_eq!(again.solution.mesh, fresh.solution.mesh);
        assert_eq!(again.solution.values, fresh.solution.values);
        assert_eq!(again.solution.derivatives, fresh.solution.derivatives);
        assert_eq!(
            again.solution.midpoint_values,
            fresh.solution.midpoint_values
        );
        let mut a = again.stats.clone();
        a.wall_time_s = fresh.stats.wall_time_s;
        assert_eq!(format!("{a:?}"), format!("{:?}", fresh.stats));
    }
}

#[test]
fn coarsens_an_overfine_mesh() {
    let out = solve(&Linear, linear_guess(2000), &settings(1e-6), None).unwrap();
    assert_eq!(out.status, Status::Converged);
    println!("coarsening: {:?}", out.stats);
    assert!(
        out.stats.mesh_points <= 100,
        "final mesh {}",
        out.stats.mesh_points
    );
    assert!(max_error(&out, linear_exact) <= 1e-5);
}

#[test]
fn mesh_limit() {
    let s = Settings {
        tolerance: 1e-8,
        max_mesh_points: 12,
        ..Settings::default()
    };
    let out = solve(&Layer { eps: 1e-3 }, linear_guess(11), &s, None).unwrap();
    assert_eq!(out.status, Status::MeshLimit);
    let s = Settings {
        tolerance: 1e-8,
        max_mesh_changes: 1,
        ..Settings::default()
    };
    let out = solve(&Layer { eps: 1e-3 }, linear_guess(11), &s, None).unwrap();
    assert_eq!(out.status, Status::MeshLimit);
}

/// `u'' = 0` with the left condition missing (`0 · u(0) = 0`): singular for any mesh.
struct Degenerate;
impl Problem for Degenerate {
    fn dimension(&self) -> usize {
        2
    }
    fn left_bc_count(&self) -> usize {
        1
    }
    fn rhs(&self, _s: f64, y: &[f64], f: &mut [f64]) {
        f[0] = y[1];
        f[1] = 0.0;
    }
    fn jacobian(&self, _s: f64, _y: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[0.0, 1.0, 0.0, 0.0]);
    }
    fn left_bc(&self, _ya: &[f64], r: &mut [f64]) {
        r[0] = 0.0;
    }
    fn left_bc_jacobian(&self, _ya: &[f64], j: &mut [f64]) {
        j.fill(0.0);
    }
    fn right_bc(&self, yb: &[f64], r: &mut [f64]) {
        r[0] = yb[0] - 1.0;
    }
    fn right_bc_jacobian(&self, _yb: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
}

#[test]
fn singular_jacobian() {
    let out = solve(&Degenerate, linear_guess(8), &Settings::default(), None).unwrap();
    assert_eq!(out.status, Status::SingularJacobian);
}

#[test]
fn newton_failure() {
    // Bratu has no solution for λ > 3.5138…
    let s = Settings {
        max_mesh_changes: 2,
        ..Settings::default()
    };
    let guess = Guess::from_fn(2, uniform(0.0, 1.0, 11), |_, y| y.fill(0.0));
    let out = solve(&Bratu { lambda: 10.0 }, guess, &s, None).unwrap();
    assert_eq!(out.status, Status::NewtonFailure);
    println!("newton failure: {:?}", out.stats);
}

#[test]
fn newton_failure_is_fast_with_bounded_mesh() {
    // No solution: with the default settings the failure comes back after at most
    // `max_newton_halvings` halvings of the initial mesh.
    let guess = Guess::from_fn(2, uniform(0.0, 1.0, 41), |_, y| y.fill(0.0));
    let s = Settings::default();
    let out = solve(&Bratu { lambda: 10.0 }, guess, &s, None).unwrap();
    println!("fast newton failure: {:?}", out.stats);
    assert_eq!(out.status, Status::NewtonFailure);
    assert!(out.stats.mesh_changes <= s.max_newton_halvings);
    let bound = 40 * (1 << s.max_newton_halvings) + 1;
    assert!(out.stats.mesh_points <= bound, "{:?}", out.stats);
    assert!(
        out.stats.newton_iterations <= (s.max_newton_halvings + 1) * s.max_newton_iterations,
        "{:?}",
        out.stats
    );
    // No halving at all.
    let s0 = Settings {
        max_newton_halvings: 0,
        ..Settings::default()
    };
    let guess = Guess::from_fn(2, uniform(0.0, 1.0, 41), |_, y| y.fill(0.0));
    let out = solve(&Bratu { lambda: 10.0 }, guess, &s0, None).unwrap();
    assert_eq!(out.status, Status::NewtonFailure);
    assert_eq!(out.stats.mesh_points, 41);
    assert_eq!(out.stats.mesh_changes, 0);
}

#[test]
fn cancelled() {
    let flag = AtomicBool::new(true);
    let guess = Guess::from_fn(2, uniform(0.0, 1.0, 11), |_, y| y.fill(0.0));
    let out = solve(
        &Bratu { lambda: 1.0 },
        guess,
        &Settings::default(),
        Some(&flag),
    )
    .unwrap();
    assert_eq!(out.status, Status::Cancelled);
    assert_eq!(out.stats.newton_iterations, 0);
}

#[test]
fn invalid_settings_name_the_field() {
    let cases: [(Settings, &str); 5] = [
        (settings(0.0), "tolerance"),
        (settings(0.5), "tolerance"),
        (settings(f64::NAN), "tolerance"),
        (
            Settings {
                max_mesh_points: 5,
                ..Settings::default()
            },
            "max_mesh_points",
        ),
        (
            Settings {
                max_newton_iterations: 0,
                ..Settings::default()
            },
            "max_newton_iterations",
        ),
    ];
    // `solve` takes its settings as valid (asserted in debug builds); `validate` is the check.
    for (s, name) in cases {
        match s.validate() {
            Err(SettingsError::Setting { field, .. }) => assert_eq!(field, name),
            other => panic!("expected a settings error for {name}, got {other:?}"),
        }
    }
    let s = Settings {
        max_mesh_changes: 0,
        ..Settings::default()
    };
    assert!(matches!(
        s.validate(),
        Err(SettingsError::Setting {
            field: "max_mesh_changes",
            ..
        })
    ));
    assert_eq!(Settings::default().validate(), Ok(()));
}

#[test]
fn invalid_guesses() {
    let bad = [
        Guess {
            mesh: vec![0.0],
            values: vec![0.0, 0.0],
        },
        Guess {
            mesh: vec![0.0, 0.5, 0.5, 1.0],
            values: vec![0.0; 8],
        },
        Guess {
            mesh: vec![0.0, 1.0],
            values: vec![0.0; 3],
        },
        Guess {
            mesh: vec![0.0, 1.0],
            values: vec![0.0, f64::NAN, 0.0, 0.0],
        },
        Guess {
            mesh: vec![0.0, f64::INFINITY],
            values: vec![0.0; 4],
        },
    ];
    for g in bad {
        let r = solve(&Linear, g.clone(), &Settings::default(), None);
        assert!(matches!(r, Err(SettingsError::Guess(_))), "{g:?} → {r:?}");
    }
}

/// Bratu restricted to `u > lower` (the solution's side); `rhs` counts calls outside.
struct BratuAbove {
    lower: f64,
    enforce: bool,
    outside_calls: Cell<usize>,
}
impl Problem for BratuAbove {
    fn dimension(&self) -> usize {
        2
    }
    fn left_bc_count(&self) -> usize {
        1
    }
    fn rhs(&self, s: f64, y: &[f64], f: &mut [f64]) {
        if y[0] <= self.lower {
            self.outside_calls.set(self.outside_calls.get() + 1);
        }
        Bratu { lambda: 1.0 }.rhs(s, y, f)
    }
    fn jacobian(&self, s: f64, y: &[f64], j: &mut [f64]) {
        Bratu { lambda: 1.0 }.jacobian(s, y, j)
    }
    fn left_bc(&self, ya: &[f64], r: &mut [f64]) {
        r[0] = ya[0];
    }
    fn left_bc_jacobian(&self, _ya: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
    fn right_bc(&self, yb: &[f64], r: &mut [f64]) {
        r[0] = yb[0];
    }
    fn right_bc_jacobian(&self, _yb: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
    fn in_domain(&self, _s: f64, y: &[f64]) -> bool {
        !self.enforce || y[0] > self.lower
    }
}

#[test]
fn newton_stays_in_domain() {
    // From u = 2 sin(πs) the undamped-by-domain Newton visits u < −0.05 on its way to the
    // lower Bratu branch; with the rule it never evaluates f there.
    let guess = || {
        Guess::from_fn(2, uniform(0.0, 1.0, 11), |s, y| {
            y[0] = 2.0 * (std::f64::consts::PI * s).sin();
            y[1] = 0.0;
        })
    };
    let free = BratuAbove {
        lower: -0.05,
        enforce: false,
        outside_calls: Cell::new(0),
    };
    let out_free = solve(&free, guess(), &settings(1e-6), None).unwrap();
    assert_eq!(out_free.status, Status::Converged);
    assert!(
        free.outside_calls.get() > 0,
        "the test problem must exercise the rule"
    );
    let p = BratuAbove {
        lower: -0.05,
        enforce: true,
        outside_calls: Cell::new(0),
    };
    let out = solve(&p, guess(), &settings(1e-6), None).unwrap();
    assert_eq!(out.status, Status::Converged);
    assert_eq!(p.outside_calls.get(), 0, "rhs evaluated outside the domain");
    let err = max_error(&out, bratu_exact);
    assert!(err <= 1e-5, "error {err}");
}

#[test]
fn domain_not_enforced_from_an_outside_guess() {
    // The guess is already outside (u < −0.05 inside the interval): no enforcement, and the
    // solve still converges.
    let p = BratuAbove {
        lower: -0.05,
        enforce: true,
        outside_calls: Cell::new(0),
    };
    let g = Guess::from_fn(2, uniform(0.0, 1.0, 11), |s, y| {
        y[0] = -0.5 * (std::f64::consts::PI * s).sin();
        y[1] = 0.0;
    });
    let out = solve(&p, g, &settings(1e-6), None).unwrap();
    assert_eq!(out.status, Status::Converged);
    assert!(max_error(&out, bratu_exact) <= 1e-5);
}

#[test]
fn statistics_snapshot() {
    let guess = Guess::from_fn(2, uniform(0.0, 1.0, 6), |_, y| y.fill(0.0));
    let mut out = solve(&Bratu { lambda: 1.0 }, guess, &settings(1e-6), None).unwrap();
    assert_eq!(out.status, Status::Converged);
    out.stats.wall_time_s = 0.0;
    insta::assert_json_snapshot!("bratu_stats", out.stats);
}

#[test]
fn warm_start_is_cheap() {
    let guess = Guess::from_fn(2, uniform(0.0, 1.0, 6), |_, y| y.fill(0.0));
    let first = solve(&Bratu { lambda: 1.0 }, guess, &settings(1e-6), None).unwrap();
    // Same problem, slightly perturbed parameter, from the previous solution.
    let out = solve(
        &Bratu { lambda: 1.02 },
        Guess::from_solution(&first.solution),
        &settings(1e-6),
        None,
    )
    .unwrap();
    assert_eq!(out.status, Status::Converged);
    assert_eq!(out.stats.factorizations, 1, "{:?}", out.stats);
    assert_eq!(out.stats.mesh_changes, 0, "{:?}", out.stats);
    assert!(out.stats.newton_iterations <= 4, "{:?}", out.stats);
    assert_eq!(out.stats.mesh_points, first.stats.mesh_points);
}

/// `ε u'' = u`, `u(0) = 1`, `u(1) = 2`: two boundary layers of width `√ε`.
struct TwoLayers {
    eps: f64,
}
impl Problem for TwoLayers {
    fn dimension(&self) -> usize {
        2
    }
    fn left_bc_count(&self) -> usize {
        1
    }
    fn rhs(&self, _s: f64, y: &[f64], f: &mut [f64]) {
        f[0] = y[1];
        f[1] = y[0] / self.eps;
    }
    fn jacobian(&self, _s: f64, _y: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[0.0, 1.0, 1.0 / self.eps, 0.0]);
    }
    fn left_bc(&self, ya: &[f64], r: &mut [f64]) {
        r[0] = ya[0] - 1.0;
    }
    fn left_bc_jacobian(&self, _ya: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
    fn right_bc(&self, yb: &[f64], r: &mut [f64]) {
        r[0] = yb[0] - 2.0;
    }
    fn right_bc_jacobian(&self, _yb: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[1.0, 0.0]);
    }
}

#[test]
fn two_boundary_layers() {
    for (eps, bound) in [(1e-4f64, 350usize), (1e-6, 500)] {
        let d = eps.sqrt();
        let exact = move |s: f64, e: &mut [f64]| {
            let den = -(-2.0 / d).exp_m1();
            let a = (-s / d).exp() * (-(-2.0 * (1.0 - s) / d).exp_m1()) / den;
            let b = 2.0 * (-(1.0 - s) / d).exp() * (-(-2.0 * s / d).exp_m1()) / den;
            let ap = -(-s / d).exp() * (1.0 + (-2.0 * (1.0 - s) / d).exp()) / (d * den);
            let bp = 2.0 * (-(1.0 - s) / d).exp() * (1.0 + (-2.0 * s / d).exp()) / (d * den);
            e[0] = a + b;
            e[1] = ap + bp;
        };
        let guess = Guess::from_fn(2, uniform(0.0, 1.0, 11), |s, y| {
            y[0] = 1.0 + s;
            y[1] = 1.0;
        });
        let tol = 1e-6;
        let out = solve(&TwoLayers { eps }, guess, &settings(tol), None).unwrap();
        println!("two layers eps {eps:e}: {:?}", out.stats);
        assert_eq!(out.status, Status::Converged);
        let err = max_error(&out, exact);
        assert!(err <= 10.0 * tol, "eps {eps}: error {err}");
        assert!(out.stats.mesh_points <= bound, "{}", out.stats.mesh_points);
    }
}

/// The UAV use case: a cold solve, then [`bvp_helpers::STEPS`] solves of a slowly moving problem,
/// each from the previous solution; every one converges (`benches/bvp_warm.rs` times them).
#[test]
fn warm_started_sequences_converge() {
    for (three_d, tol) in bvp_helpers::CASES {
        let mut p = bvp_helpers::Steer::new(three_d);
        let settings = settings(tol);
        let cold = solve(&p, p.cold_guess(), &settings, None).unwrap();
        assert_eq!(
            cold.status,
            Status::Converged,
            "cold, 3d {three_d}, tol {tol:e}"
        );
        let mut prev = cold.solution;
        for k in 0..bvp_helpers::STEPS {
            p.step(k);
            let out = solve(&p, Guess::from_solution(&prev), &settings, None).unwrap();
            assert_eq!(
                out.status,
                Status::Converged,
                "warm step {k}, 3d {three_d}, tol {tol:e}"
            );
            prev = out.solution;
        }
    }
}
