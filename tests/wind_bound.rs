//! The exact minimum time in a uniform wind (issue 22): the directed, time-weighted tangent
//! graph against the issue's table for ex1 and against an independent brute force (a fine
//! visibility graph over sampled boundaries, each edge timed by solving the wind triangle).

mod geometry_helpers;
mod wind_helpers;

use geometry_helpers::*;
use serde_json::{json, Value};
use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;
use uavplan::geometry::{self, shortest_path, Air, Ellipse, FieldAir, Interrupt, TimedPath};
use uavplan::planner::{self, LowerBoundKind, PlanStatus};
use uavplan::scenario::Scenario;

/// The issue's table: exact minimum times of ex1 (start (0, 0), goal (10, 10), V = 1).
const EX1_TABLE: [([f64; 2], f64); 5] = [
    ([0.0, 0.0], 14.755148),
    ([0.3, 0.0], 12.545904),
    ([-0.3, 0.0], 19.139310),
    ([0.0, 0.3], 12.549170),
    ([0.2, -0.2], 15.436419),
];

/// How far above the exact optimum `global`'s flight time may be (relative): the penalty's
/// bias at the default `k_floor`.
const GLOBAL_TOL: f64 = 1e-3;

/// The time to fly `d` straight at airspeed `v` in the wind `w`, from the wind triangle
/// `|d/T − w| = v`: the positive root of `(v² − |w|²)T² + 2(d·w)T − |d|² = 0`.
fn triangle_time(d: [f64; 2], w: [f64; 2], v: f64) -> f64 {
    let a = v * v - (w[0] * w[0] + w[1] * w[1]);
    let b = 2.0 * (d[0] * w[0] + d[1] * w[1]);
    let c = -(d[0] * d[0] + d[1] * d[1]);
    (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)
}

fn uniform(wind: [f64; 2], speed: f64) -> Air<'static> {
    Air::Uniform { wind, speed }
}

fn fastest_path(s: [f64; 2], g: [f64; 2], obs: &[Ellipse], air: Air) -> Option<TimedPath> {
    geometry::fastest_path(s, g, obs, air, Interrupt::NEVER)
}

fn fastest_paths_by_homotopy(
    s: [f64; 2],
    g: [f64; 2],
    obs: &[Ellipse],
    air: Air,
    k: usize,
) -> Vec<TimedPath> {
    geometry::fastest_paths_by_homotopy(s, g, obs, air, k, Interrupt::NEVER)
}

#[test]
fn ex1_in_the_issue_winds_takes_the_exact_times() {
    let obs = ex1();
    for (wind, exact) in EX1_TABLE {
        let p = fastest_path([0.0, 0.0], [10.0, 10.0], &obs, uniform(wind, 1.0)).unwrap();
        let rel = (p.time - exact).abs() / exact;
        println!("wind {wind:?}: {:.7} vs {exact} (rel {rel:.1e})", p.time);
        assert!(rel < 1e-6, "wind {wind:?}: {} vs {exact}", p.time);
    }
}

/// In still air the time-weighted graph is the length graph over `V`.
#[test]
fn no_wind_is_the_shortest_path_over_the_speed() {
    let obs = ex1();
    let a = shortest_path([0.0, 0.0], [10.0, 10.0], &obs).unwrap();
    let b = fastest_path([0.0, 0.0], [10.0, 10.0], &obs, uniform([0.0, 0.0], 2.0)).unwrap();
    assert!((b.time - a.length / 2.0).abs() < 1e-12 * a.length);
    assert_eq!(a.sides, b.path.sides);
}

/// Samples per ellipse of the brute force.
const N: usize = 360;

/// Brute force ([`brute_force_graph`]) with each edge timed by [`triangle_time`] in the wind.
fn brute_force(start: [f64; 2], goal: [f64; 2], obs: &[Ellipse], w: [f64; 2]) -> f64 {
    brute_force_graph((start, goal), obs, N, |p, q| {
        triangle_time([q[0] - p[0], q[1] - p[1]], w, 1.0)
    })
}

/// A seeded scene of 2–5 rotated (possibly overlapping) ellipses and a wind of 10–70 % of V.
fn scene(seed: u64) -> ([f64; 2], [f64; 2], Vec<Ellipse>, [f64; 2]) {
    let mut rng = Rng(seed);
    let n = 2 + (rng.next_u64() % 4) as usize;
    let start = [0.0, rng.uniform(0.0, 3.0)];
    let goal = [10.0, rng.uniform(7.0, 10.0)];
    let mut obs = Vec::new();
    while obs.len() < n {
        let e = Ellipse::new(
            [rng.uniform(1.5, 8.5), rng.uniform(1.0, 9.0)],
            [rng.uniform(0.5, 2.0), rng.uniform(0.3, 1.5)],
            rng.uniform(-PI, PI),
        );
        if e.g(start) > 0.05 && e.g(goal) > 0.05 {
            obs.push(e);
        }
    }
    let (m, a) = (rng.uniform(0.1, 0.7), rng.uniform(-PI, PI));
    (start, goal, obs, [m * a.cos(), m * a.sin()])
}

/// The exact graph agrees with the brute force both ways (the metric is not symmetric), and
/// its homotopy classes are distinct, sorted by time and no faster than the fastest path.
#[test]
fn exact_times_match_a_brute_force_visibility_graph_both_ways() {
    let mut worst: f64 = 0.0;
    for seed in 0..12u64 {
        let (s, g, obs, w) = scene(0x0057_1d00 + seed);
        for (a, b) in [(s, g), (g, s)] {
            let Some(p) = fastest_path(a, b, &obs, uniform(w, 1.0)) else {
                assert!(brute_force(a, b, &obs, w).is_infinite(), "seed {seed}");
                continue;
            };
            let bf = brute_force(a, b, &obs, w);
            let rel = (bf - p.time) / p.time;
            worst = worst.max(rel);
            assert!(
                p.time <= bf * (1.0 + 1e-12),
                "seed {seed}: {} > {bf}",
                p.time
            );
            assert!(rel < 2e-4, "seed {seed}: exact {} brute {bf}", p.time);
            // the polyline is feasible and its time is the path's (to the polygon's excess)
            let poly: f64 = p
                .path
                .points
                .windows(2)
                .map(|q| triangle_time([q[1][0] - q[0][0], q[1][1] - q[0][1]], w, 1.0))
                .sum();
            assert!(poly >= p.time * (1.0 - 1e-12) && poly <= p.time * (1.0 + 1e-6));
            for q in p.path.points.windows(2) {
                assert!(obs.iter().all(|e| e.segment_min_g(q[0], q[1]) > -1e-9));
            }
            let ks = fastest_paths_by_homotopy(a, b, &obs, uniform(w, 1.0), 4);
            assert_eq!(ks[0], p);
            for i in 1..ks.len() {
                assert!(ks[i].time >= ks[i - 1].time * (1.0 - 1e-12));
                for j in 0..i {
                    assert_ne!(ks[i].path.sides, ks[j].path.sides);
                }
            }
        }
    }
    println!("worst brute/exact − 1 = {worst:e}");
}

/// A head wind and a tail wind along the straight line, no obstacle: `L/(V ∓ |w|)`.
#[test]
fn a_free_straight_line_in_a_head_and_a_tail_wind() {
    let (s, g) = ([0.0, 0.0], [3.0, 4.0]);
    let tail = fastest_path(s, g, &[], uniform([0.3, 0.4], 1.0)).unwrap();
    assert!((tail.time - 5.0 / 1.5).abs() < 1e-14);
    let head = fastest_path(s, g, &[], uniform([-0.3, -0.4], 1.0)).unwrap();
    assert!((head.time - 5.0 / 0.5).abs() < 1e-13);
}

/// A field given as a uniform closure gives the uniform answer; a non-uniform field's
/// graph time is that of its path re-timed by a fine quadrature through the field.
#[test]
fn field_times_are_the_times_through_the_field() {
    let obs = ex1();
    let shear = |p: [f64; 2]| [0.04 * p[1], 0.0];
    let air = Air::Field(FieldAir {
        wind: &shear,
        speed: 1.0,
        max_wind: 0.4,
        step: 0.25,
    });
    let p = fastest_path([0.0, 0.0], [10.0, 10.0], &obs, air).unwrap();
    // re-time the polyline: each piece split in 64, the wind at each sub-piece's midpoint
    let mut t = 0.0;
    for q in p.path.points.windows(2) {
        let d = [q[1][0] - q[0][0], q[1][1] - q[0][1]];
        for j in 0..64 {
            let f = (j as f64 + 0.5) / 64.0;
            let m = [q[0][0] + f * d[0], q[0][1] + f * d[1]];
            t += triangle_time([d[0] / 64.0, d[1] / 64.0], shear(m), 1.0);
        }
    }
    assert!((t - p.time).abs() < 1e-5 * p.time, "{t} vs {}", p.time);
}

/// ex1 with a `wind` (uniform velocity or any wind JSON) and `solver` overrides.
fn ex1_in(wind: Value) -> Scenario {
    let path = format!("{}/scenarios/ex1.json", env!("CARGO_MANIFEST_DIR"));
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["wind"] = wind;
    v["solver"] = json!({"strategy": "global"});
    Scenario::from_json(&v.to_string()).unwrap()
}

/// The issue's table by `lower_bound` (exact, to the geometry's precision) and by `global`'s
/// flight time (a feasible trajectory: never below the optimum, and within `GLOBAL_TOL`).
#[test]
fn lower_bound_and_global_take_the_exact_times_of_ex1_in_the_issue_winds() {
    for (wind, exact) in EX1_TABLE {
        let r = planner::plan(
            &ex1_in(json!({"velocity": wind})),
            &mut |_| {},
            &AtomicBool::new(false),
        )
        .unwrap();
        let lb = r.lower_bound.expect("a planar scenario has a bound");
        let want_kind = (wind != [0.0, 0.0]).then_some(LowerBoundKind::Exact);
        assert_eq!(r.lower_bound_kind, want_kind, "wind {wind:?}");
        assert!(
            (lb - exact).abs() < 1e-6 * exact,
            "wind {wind:?}: bound {lb} vs {exact}"
        );
        assert_eq!(
            r.status,
            PlanStatus::Succeeded,
            "wind {wind:?}: {:?}",
            r.failure
        );
        let tf = r.flight_time.unwrap();
        println!(
            "wind {wind:?}: bound {lb:.7}, global {tf:.7}, exact {exact}, gap {:.2e}",
            tf / exact - 1.0
        );
        assert!(
            tf >= exact * (1.0 - 1e-7),
            "wind {wind:?}: {tf} below the optimum {exact}"
        );
        assert!(
            tf <= exact * (1.0 + GLOBAL_TOL),
            "wind {wind:?}: {tf} vs {exact}"
        );
        assert_eq!(r.optimality_gap, Some((tf / lb - 1.0).max(0.0)));
    }
}

/// A uniform wind given as a grid: the field's bound (the disc of every ground velocity it
/// allows) is the uniform wind's exact time, reported as `relaxed`.
#[test]
fn a_uniform_grid_bounds_like_the_uniform_wind() {
    let row = |c: f64| vec![c; 5];
    let grid = json!({"grid": {"origin": [-2.0, -2.0], "spacing": [4.0, 4.0],
        "u": vec![row(0.3); 5], "v": vec![row(0.0); 5]}});
    let r = planner::plan(&ex1_in(grid), &mut |_| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(r.lower_bound_kind, Some(LowerBoundKind::Relaxed));
    let lb = r.lower_bound.unwrap();
    assert!((lb - 12.545904).abs() < 1e-6 * lb, "{lb}");
}

/// ex1's obstacles as vertical cylinders in 3D: level flight with no vertical wind has the
/// planar exact time (`exact`); a climb gets a valid `relaxed` bound below the flight time.
#[test]
fn cylinders_in_a_wind_level_is_exact_and_a_climb_is_relaxed() {
    let path = format!("{}/scenarios/ex1.json", env!("CARGO_MANIFEST_DIR"));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let cylinders: Vec<Value> = v["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            let mut o = o.clone();
            o["type"] = json!("cylinder");
            o
        })
        .collect();
    for (goal, kind) in [
        ([10.0, 10.0, 0.0], LowerBoundKind::Exact),
        ([10.0, 10.0, 2.0], LowerBoundKind::Relaxed),
    ] {
        let sc = json!({"start": [0.0, 0.0, 0.0], "goal": goal, "speed": 1.0,
            "obstacles": cylinders, "wind": {"velocity": [0.3, 0.0, 0.0]},
            "solver": {"strategy": "global"}});
        let sc = Scenario::from_json(&sc.to_string()).unwrap();
        let r = planner::plan(&sc, &mut |_| {}, &AtomicBool::new(false)).unwrap();
        assert_eq!(r.lower_bound_kind, Some(kind), "goal {goal:?}");
        let lb = r.lower_bound.unwrap();
        if kind == LowerBoundKind::Exact {
            assert!((lb - 12.545904).abs() < 1e-6 * lb, "{lb}");
        }
        assert_eq!(
            r.status,
            PlanStatus::Succeeded,
            "goal {goal:?}: {:?}",
            r.failure
        );
        let tf = r.flight_time.unwrap();
        println!("cylinders, goal {goal:?}: bound {lb:.7} ({kind:?}), global {tf:.7}");
        assert!(
            tf >= lb * (1.0 - 1e-7),
            "goal {goal:?}: {tf} below the bound {lb}"
        );
    }
}

/// In smooth gridded fields (a shear, a jet and a vortex of peak 0.7 V, the benchmark's first
/// three), `global` is at or below an independent direct transcription of the same problem
/// (midpoint collocation, 100 intervals, the library's wind interpolant, started from straight
/// and bent lines, never from `global`), whose headings, flown by RK4, reach the goal clear of
/// the obstacles (up to the corners that the transcription cuts between its points, which
/// makes its time, if anything, optimistic).
#[test]
fn global_in_a_grid_is_at_or_below_a_direct_transcription() {
    use wind_helpers::{direct, fields};
    for i in 0..3 {
        let f = fields::field(i);
        let mut v = f.base.clone();
        v["wind"] = fields::grid(&f, i);
        let sc = Scenario::from_json(&v.to_string()).unwrap();
        let problem = direct::Problem::of(&sc);
        let d = direct::solve(&problem, 100).expect("the direct transcription converges");
        assert!(d.min_g >= -1e-9, "field {i}: direct min g {}", d.min_g);
        let flown = direct::resimulate(&problem, &d, 8);
        eprintln!("field {i}: {flown:?}");
        assert!(
            flown.drift < 1e-3,
            "field {i}: the direct headings drift {flown:?}"
        );
        assert!(
            flown.miss < 1e-3,
            "field {i}: the direct headings miss {flown:?}"
        );
        // Between nodes and midpoints the route may cut a corner by O(h²) (in g: a few 1e-3).
        assert!(
            flown.min_g > -1e-2,
            "field {i}: the direct path enters {flown:?}"
        );
        let r = planner::plan(&sc, &mut |_| {}, &AtomicBool::new(false)).unwrap();
        assert_eq!(r.status, PlanStatus::Succeeded, "field {i}");
        let (t, direct) = (r.flight_time.unwrap(), problem.frame.time_to_world(d.tf));
        eprintln!("field {i}: global {t:.6}, direct {direct:.6}");
        assert!(
            t <= direct * (1.0 + 1e-3),
            "field {i}: global {t} > direct {direct}"
        );
    }
}
