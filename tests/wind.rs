//! Flying in the wind (issue 22): the physics checked independently of the solver.
//!
//! * the returned headings, flown in the wind by an RK4 integration written here (not the
//!   solver's equations), reach the goal in the returned time and stay clear of the obstacles;
//! * the paper's ex1 in uniform winds against its exact minimum times;
//! * Zermelo's linear shear `w = (a y, 0)` against its closed form;
//! * a uniform field given as a grid gives the uniform answer; a zero wind is still air.
use std::sync::atomic::AtomicBool;

use uavplan::planner::{self, PlanResult, PlanStatus, Strategy};
use uavplan::scenario::{Scenario, WindGrid, WindSpec};

fn load(name: &str) -> Scenario {
    let path = format!("{}/scenarios/{name}.json", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_json(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn uniform(w: [f64; 2]) -> Option<WindSpec> {
    Some(WindSpec {
        velocity: Some(w.to_vec()),
        speed: None,
        from_deg: None,
        grid: None,
    })
}

/// A grid of `nx × ny` nodes from `origin` with spacing `h`, `f(x, y)` at each node.
fn grid(
    origin: [f64; 2],
    h: f64,
    nx: usize,
    ny: usize,
    f: impl Fn(f64, f64) -> [f64; 2],
) -> Option<WindSpec> {
    let node = |i: usize, j: usize| f(origin[0] + i as f64 * h, origin[1] + j as f64 * h);
    let rows = |c: usize| -> Vec<Vec<f64>> {
        (0..ny)
            .map(|j| (0..nx).map(|i| node(i, j)[c]).collect())
            .collect()
    };
    Some(WindSpec {
        velocity: None,
        speed: None,
        from_deg: None,
        grid: Some(WindGrid {
            origin: origin.to_vec(),
            spacing: vec![h, h],
            u: rows(0),
            v: rows(1),
        }),
    })
}

fn solve(sc: &Scenario, strategy: Strategy) -> PlanResult {
    let mut sc = sc.clone();
    sc.solver.strategy = strategy;
    planner::plan(&sc, &mut |_| {}, &AtomicBool::new(false)).unwrap()
}

fn assert_succeeded(r: &PlanResult, what: &str) {
    assert_eq!(r.status, PlanStatus::Succeeded, "{what}: {:?}", r.failure);
    for (i, o) in r.obstacles.iter().enumerate() {
        assert!(o.clearance.unwrap() >= 0.0, "{what}: obstacle {i}");
    }
}

/// Fly the result's headings (and in 3D pitches; linear in time between samples, unwrapped)
/// at airspeed `v` in the wind `w(x)` by RK4, `sub` steps per sample interval; the path (every
/// sub-step; z = 0 in 2D).
fn resimulate(
    r: &PlanResult,
    v: f64,
    w: &dyn Fn([f64; 3]) -> [f64; 3],
    sub: usize,
) -> Vec<[f64; 3]> {
    let t = &r.trajectory;
    let mut headings: Vec<f64> = t.iter().map(|p| p.heading.expect("heading")).collect();
    for k in 1..headings.len() {
        let d = headings[k] - headings[k - 1];
        headings[k] -= (d / std::f64::consts::TAU).round() * std::f64::consts::TAU;
    }
    let pitches: Vec<f64> = t.iter().map(|p| p.pitch.unwrap_or(0.0)).collect();
    let angles_at = |time: f64| {
        let k = t.partition_point(|p| p.t <= time).clamp(1, t.len() - 1);
        let (a, b) = (&t[k - 1], &t[k]);
        let s = ((time - a.t) / (b.t - a.t)).clamp(0.0, 1.0);
        let lerp = |x: &[f64]| x[k - 1] + s * (x[k] - x[k - 1]);
        (lerp(&headings), lerp(&pitches))
    };
    let f = |time: f64, x: [f64; 3]| {
        let ((h, g), wx) = (angles_at(time), w(x));
        [
            v * g.cos() * h.cos() + wx[0],
            v * g.cos() * h.sin() + wx[1],
            v * g.sin() + wx[2],
        ]
    };
    let step = |x: [f64; 3], k: [f64; 3], h: f64| [0, 1, 2].map(|a| x[a] + h * k[a]);
    let p0 = &t[0].position;
    let mut x = [p0[0], p0[1], p0.get(2).copied().unwrap_or(0.0)];
    let mut path = vec![x];
    for k in 1..t.len() {
        let dt = (t[k].t - t[k - 1].t) / sub as f64;
        for m in 0..sub {
            let t0 = t[k - 1].t + m as f64 * dt;
            let k1 = f(t0, x);
            let k2 = f(t0 + dt / 2.0, step(x, k1, dt / 2.0));
            let k3 = f(t0 + dt / 2.0, step(x, k2, dt / 2.0));
            let k4 = f(t0 + dt, step(x, k3, dt));
            for a in 0..3 {
                x[a] += dt / 6.0 * (k1[a] + 2.0 * k2[a] + 2.0 * k3[a] + k4[a]);
            }
            path.push(x);
        }
    }
    path
}

/// The re-simulated path ends within 1e-4 of the leg length at the goal, and every point of it
/// is outside every obstacle.
fn check_resimulation(sc: &Scenario, r: &PlanResult, w: &dyn Fn([f64; 3]) -> [f64; 3], what: &str) {
    let path = resimulate(r, sc.speed, w, 8);
    let d = sc.start.len();
    let end = path.last().unwrap();
    let dist = |a: &[f64], b: &[f64]| {
        (0..d)
            .map(|k| (a[k] - b[k]) * (a[k] - b[k]))
            .sum::<f64>()
            .sqrt()
    };
    let (leg, miss) = (dist(&sc.goal, &sc.start), dist(end, &sc.goal));
    eprintln!("{what}: re-simulated miss {miss:.3e} (leg {leg})");
    assert!(
        miss <= 1e-4 * leg,
        "{what}: the headings miss the goal by {miss}"
    );
    for (i, ob) in sc.obstacles.iter().enumerate() {
        let worst = path
            .iter()
            .map(|p| ob.g(&p[..d]))
            .fold(f64::INFINITY, f64::min);
        assert!(
            worst >= 0.0,
            "{what}: the flown path enters obstacle {i} (g = {worst})"
        );
    }
}

/// A 2D wind as the re-simulation's 3D one.
fn flat(w: [f64; 2]) -> [f64; 3] {
    [w[0], w[1], 0.0]
}

/// The ex1 table of issue 22: exact minimum times in uniform winds (V = 1).
const EX1_TABLE: [([f64; 2], f64); 5] = [
    ([0.0, 0.0], 14.755148),
    ([0.3, 0.0], 12.545904),
    ([-0.3, 0.0], 19.139310),
    ([0.0, 0.3], 12.549170),
    ([0.2, -0.2], 15.436419),
];

#[test]
fn ex1_in_uniform_winds_is_flyable_and_never_beats_the_exact_optimum() {
    let base = load("ex1");
    for (w, exact) in EX1_TABLE {
        for strategy in [
            Strategy::Sequential,
            Strategy::Simultaneous,
            Strategy::Global,
        ] {
            let mut sc = base.clone();
            sc.wind = uniform(w);
            sc.samples = Some(2001);
            let r = solve(&sc, strategy);
            let what = format!("ex1 wind {w:?} {}", strategy.as_str());
            assert_succeeded(&r, &what);
            let t = r.flight_time.unwrap();
            eprintln!(
                "{what}: t = {t:.6}, exact {exact}, gap {:+.3e}, {} BVP solves",
                t / exact - 1.0,
                r.stats.bvp_solves
            );
            // A feasible route can not be faster than the exact optimum (to its 7 digits).
            assert!(
                t >= exact * (1.0 - 1e-6),
                "{what}: t = {t} beats the exact optimum"
            );
            if strategy == Strategy::Global {
                // At the default k_floor 1e-5 the penalty Σ k_i/g_i keeps the path ≈ 4e-3 off
                // the obstacles: measured 3.2e-4 … 4.0e-4 over the optimum, as in still air
                // (3.5e-4). 5e-4 is that bias with a margin; the issue's 1e-5 needs a smaller
                // k_floor (next test).
                assert!(t <= exact * (1.0 + 5e-4), "{what}: t = {t}, exact {exact}");
            }
            check_resimulation(&sc, &r, &|_| flat(w), &what);
            let p = &r.trajectory[r.trajectory.len() / 2];
            assert_eq!(p.heading, Some(p.yaw), "{what}: heading is yaw");
            assert_eq!(p.wind.as_deref(), Some(&w[..]), "{what}: wind at a point");
        }
    }
}

/// With `solver.k_floor` 1e-9 (a user setting; the default is 1e-5) the penalty's bias falls
/// below the issue's 1e-5: `global` matches the ex1 table to 1e-5 relative in every wind (the gap
/// shrinks like √k_floor: measured 3.0e-6 … 3.7e-6 here, docs/benchmarks.md), every k reaches
/// the floor, the clearance stays certified and the headings still fly the route.
#[test]
fn ex1_in_uniform_winds_matches_the_exact_table_to_1e_5_with_a_low_k_floor() {
    let base = load("ex1");
    for (w, exact) in EX1_TABLE {
        let mut sc = base.clone();
        sc.wind = uniform(w);
        sc.samples = Some(2001);
        sc.solver.k_floor = 1e-9;
        let r = solve(&sc, Strategy::Global);
        let what = format!("ex1 wind {w:?} global k_floor 1e-9");
        assert_succeeded(&r, &what);
        let t = r.flight_time.unwrap();
        eprintln!(
            "{what}: t = {t:.7}, exact {exact}, gap {:+.3e}, {} BVP solves",
            t / exact - 1.0,
            r.stats.bvp_solves
        );
        assert!(
            (t / exact - 1.0).abs() <= 1e-5,
            "{what}: t = {t}, exact {exact}"
        );
        for (i, o) in r.obstacles.iter().enumerate() {
            assert!(o.k <= 1e-9 * (1.0 + 1e-9), "{what}: k of {i} is {}", o.k);
        }
        check_resimulation(&sc, &r, &|_| flat(w), &what);
    }
}

/// 3D with ellipsoids (the paper's ex4, `global` seeded by the 3D roadmap) in a uniform wind:
/// every strategy flies, the headings and pitches re-simulated reach the goal clear of the
/// obstacles, and `global` is no slower than the paper's strategies.
#[test]
fn ex4_with_ellipsoids_in_a_uniform_wind_global_flies_and_is_fastest() {
    let w = [0.3, -0.15, 0.0];
    let mut sc = load("ex4");
    sc.wind = Some(WindSpec {
        velocity: Some(w.to_vec()),
        speed: None,
        from_deg: None,
        grid: None,
    });
    sc.samples = Some(2001);
    let mut paper = f64::INFINITY;
    for strategy in [
        Strategy::Sequential,
        Strategy::Simultaneous,
        Strategy::Global,
    ] {
        let r = solve(&sc, strategy);
        let what = format!("ex4 wind {w:?} {}", strategy.as_str());
        assert_succeeded(&r, &what);
        let t = r.flight_time.unwrap();
        eprintln!("{what}: t = {t:.7}, {} BVP solves", r.stats.bvp_solves);
        check_resimulation(&sc, &r, &|_| w, &what);
        if strategy == Strategy::Global {
            assert!(t <= paper, "{what}: t = {t}, the paper's best {paper}");
        } else {
            paper = paper.min(t);
        }
    }
}

/// Zermelo's problem in the shear `w = (a y, 0)`, from the origin to `(X, 0)` at `V = 1`:
/// the heading's tangent falls linearly, `tan θ = tan θ0 − a t`, the path returns to `y = 0`
/// at `θ = −θ0`, so `T = 2 tan θ0 / a` with `a X = ln(sec θ0 + tan θ0) + sec θ0 tan θ0`.
#[test]
fn zermelo_linear_shear_matches_its_closed_form() {
    let (a, x_goal) = (0.2, 10.0);
    let lhs = |th: f64| {
        let (s, t) = (1.0 / th.cos(), th.tan());
        (s + t).ln() + s * t
    };
    let (mut lo, mut hi) = (0.0, 1.2);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if lhs(mid) < a * x_goal {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let exact = 2.0 * lo.tan() / a;
    let mut sc =
        Scenario::from_json(r#"{"start":[0,0],"goal":[10,0],"speed":1,"samples":2001}"#).unwrap();
    // The shear on a grid (the interpolant reproduces a linear field exactly).
    sc.wind = grid([-1.0, -3.0], 0.5, 25, 13, |_, y| [a * y, 0.0]);
    for strategy in [Strategy::Sequential, Strategy::Global] {
        let r = solve(&sc, strategy);
        let what = format!("zermelo {}", strategy.as_str());
        assert_succeeded(&r, &what);
        let t = r.flight_time.unwrap();
        eprintln!("{what}: t = {t:.8}, closed form {exact:.8}");
        assert!(
            (t / exact - 1.0).abs() < 1e-6,
            "{what}: t = {t}, closed form {exact}"
        );
        assert_eq!(r.left_wind_grid, Some(false), "{what}");
        check_resimulation(&sc, &r, &|p| [a * p[1], 0.0, 0.0], &what);
    }
}

#[test]
fn a_uniform_field_given_as_a_grid_gives_the_uniform_answer() {
    let base = load("ex1");
    let w = [0.2, -0.2];
    let mut as_uniform = base.clone();
    as_uniform.wind = uniform(w);
    let mut as_grid = base.clone();
    as_grid.wind = grid([-1.0, -1.0], 1.0, 13, 13, |_, _| w);
    let (u, g) = (
        solve(&as_uniform, Strategy::Sequential),
        solve(&as_grid, Strategy::Sequential),
    );
    assert_succeeded(&u, "uniform");
    assert_succeeded(&g, "grid");
    let (tu, tg) = (u.flight_time.unwrap(), g.flight_time.unwrap());
    eprintln!("uniform {tu:.9}, as a grid {tg:.9}");
    assert!((tu / tg - 1.0).abs() < 1e-7, "uniform {tu} vs grid {tg}");
    assert_eq!(g.left_wind_grid, Some(false));
    assert_eq!(u.left_wind_grid, None);
}

#[test]
fn a_zero_wind_is_still_air_bit_for_bit() {
    let still = load("ex1");
    let mut calm = still.clone();
    calm.wind = uniform([0.0, 0.0]);
    for strategy in [Strategy::Sequential, Strategy::Global] {
        let (a, b) = (solve(&still, strategy), solve(&calm, strategy));
        assert_eq!(
            a.flight_time.map(f64::to_bits),
            b.flight_time.map(f64::to_bits)
        );
        assert_eq!(
            a.path_length.map(f64::to_bits),
            b.path_length.map(f64::to_bits)
        );
        assert_eq!(a.obstacles, b.obstacles);
        assert_eq!(a.stats.totals, b.stats.totals);
        assert_eq!(a.trajectory.len(), b.trajectory.len());
        for (p, q) in a.trajectory.iter().zip(&b.trajectory) {
            assert_eq!(
                (p.t.to_bits(), p.yaw.to_bits()),
                (q.t.to_bits(), q.yaw.to_bits())
            );
            assert_eq!(p.position, q.position);
            // In still air heading, course and yaw agree, and the ground speed is V.
            assert_eq!(q.heading, Some(p.yaw));
            assert!((q.course.unwrap() - p.yaw).abs() < 1e-12);
            assert!((q.ground_speed.unwrap() - still.speed).abs() < 1e-12);
            assert!(
                p.heading.is_none() && p.course.is_none(),
                "no wind, no wind fields"
            );
        }
    }
}
