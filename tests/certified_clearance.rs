//! Certified clearance (issue 16): every `succeeded` plan is checked against an independent
//! brute-force evaluation of its continuous trajectory — a million points, the chord minima
//! between them, and a local refinement at the deepest chord — written here from the obstacle
//! formulas, not the library's quadrics.
use std::sync::atomic::AtomicBool;

use uavplan::planner::{self, ContinuousPath, PlanResult, PlanStatus, Strategy};
use uavplan::scenario::Scenario;

const BRUTE_POINTS: usize = 1_000_000;

/// An obstacle as given in the scenario's JSON, with its own `g` (independent of the library).
struct Obstacle {
    center: [f64; 3],
    axes: [f64; 3],
    rotation: (f64, f64),
    ellipsoid: bool,
}

impl Obstacle {
    fn from_json(ob: &serde_json::Value) -> Self {
        let c: Vec<f64> = serde_json::from_value(ob["center"].clone()).unwrap();
        let ax: Vec<f64> = serde_json::from_value(ob["semi_axes"].clone()).unwrap();
        let rot = ob["rotation"].as_f64().unwrap_or(0.0);
        Self {
            center: [c[0], c[1], c.get(2).copied().unwrap_or(0.0)],
            axes: [ax[0], ax[1], ax.get(2).copied().unwrap_or(f64::INFINITY)],
            rotation: (rot.cos(), rot.sin()),
            ellipsoid: ob["type"] == "ellipsoid",
        }
    }

    fn g(&self, p: &[f64; 3]) -> f64 {
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        let (cs, sn) = self.rotation;
        let u = (cs * dx + sn * dy) / self.axes[0];
        let v = (-sn * dx + cs * dy) / self.axes[1];
        let mut q = u * u + v * v;
        if self.ellipsoid {
            q += ((p[2] - self.center[2]) / self.axes[2]).powi(2);
        }
        q - 1.0
    }
}

fn g(ob: &serde_json::Value, p: &[f64; 3]) -> f64 {
    Obstacle::from_json(ob).g(p)
}

/// A million points of the continuous path, uniform in time.
fn dense_points(path: &ContinuousPath) -> Vec<[f64; 3]> {
    (0..BRUTE_POINTS)
        .map(|j| path.position(j as f64 / (BRUTE_POINTS - 1) as f64))
        .collect()
}

/// Brute-force minimum of `g` along the path: the smallest of the million points, then a
/// golden-section search on the continuous path around the deepest point and around the
/// deepest chord between points, giving a value of `g` attained close to the true minimum.
fn brute_min(ob: &Obstacle, path: &ContinuousPath, points: &[[f64; 3]]) -> f64 {
    let mut best = (f64::INFINITY, 0);
    let mut chord_best = (f64::INFINITY, 0);
    for (j, p) in points.iter().enumerate() {
        let v = ob.g(p);
        if v < best.0 {
            best = (v, j);
        }
        if j > 0 {
            let q = &points[j - 1];
            let mid = [
                0.5 * (p[0] + q[0]),
                0.5 * (p[1] + q[1]),
                0.5 * (p[2] + q[2]),
            ];
            let c = ob.g(&mid);
            if c < chord_best.0 {
                chord_best = (c, j);
            }
        }
    }
    let h = 1.0 / (points.len() - 1) as f64;
    let mut attained = best.0;
    for centre in [best.1, chord_best.1] {
        let (mut a, mut b) = (
            ((centre as f64 - 2.0) * h).max(0.0),
            ((centre as f64 + 2.0) * h).min(1.0),
        );
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let (x1, x2) = (b - phi * (b - a), a + phi * (b - a));
            let (f1, f2) = (ob.g(&path.position(x1)), ob.g(&path.position(x2)));
            attained = attained.min(f1).min(f2);
            if f1 < f2 {
                b = x2;
            } else {
                a = x1;
            }
        }
    }
    attained
}

fn solve(text: &str, strategy: Strategy) -> (PlanResult, Option<ContinuousPath>) {
    let mut scenario = Scenario::from_json(text).expect("valid scenario");
    scenario.solver.strategy = strategy;
    planner::plan_continuous(&scenario, &mut |_| {}, &AtomicBool::new(false)).unwrap()
}

/// Checks a success against the brute force; returns the largest `brute − certified` gap
/// relative to `max(1, |g|)`.
fn check_success(text: &str, r: &PlanResult, path: &ContinuousPath) -> f64 {
    let json: serde_json::Value = serde_json::from_str(text).unwrap();
    let obstacles = json["obstacles"].as_array().unwrap();
    assert!(r.flight_time.is_some_and(f64::is_finite));
    assert!(r.path_length.is_some_and(f64::is_finite));
    assert!(r.optimality_gap.is_none_or(|g| g >= 0.0 && g.is_finite()));
    for p in &r.trajectory {
        assert!(p.t.is_finite() && p.yaw.is_finite());
        assert!(p.position.iter().all(|v| v.is_finite()));
    }
    let points = dense_points(path);
    let mut worst_gap: f64 = 0.0;
    for (i, (ob, rep)) in obstacles.iter().zip(&r.obstacles).enumerate() {
        let ob = Obstacle::from_json(ob);
        let c = rep.clearance.expect("a success reports every clearance");
        assert!(
            c >= 0.0,
            "obstacle {i}: certified clearance {c} < 0 on a success"
        );
        let brute = brute_min(&ob, path, &points);
        let slack = 1e-12 * brute.abs().max(1.0);
        assert!(
            c <= brute + slack,
            "obstacle {i}: certified {c} is above the brute-force minimum {brute}"
        );
        let gap = (brute - c) / brute.abs().max(1.0);
        assert!(
            gap <= 1e-6 + 1e-12,
            "obstacle {i}: certified {c} is {gap:e} below {brute}"
        );
        // The samples of the result lie on the path: none of them is below the certificate.
        for p in &r.trajectory {
            let w = [
                p.position[0],
                p.position[1],
                p.position.get(2).copied().unwrap_or(0.0),
            ];
            assert!(ob.g(&w) >= c - slack);
        }
        worst_gap = worst_gap.max(gap);
    }
    worst_gap
}

/// Issue 16's poles: 0.5 m poles within 2 m of a 10 km leg. The default strategy used to
/// return a route through poles 5 and 6 as a success.
#[test]
fn the_poles_of_issue_16_are_avoided_by_every_strategy() {
    let text = include_str!("../scenarios/poles.json");
    for strategy in [
        Strategy::Sequential,
        Strategy::Simultaneous,
        Strategy::Global,
    ] {
        let (r, path) = solve(text, strategy);
        assert_eq!(
            r.status,
            PlanStatus::Succeeded,
            "{strategy:?}: {:?}",
            r.failure
        );
        check_success(text, &r, &path.unwrap());
    }
}

/// A small xorshift generator: the scenario set is the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
    fn log_range(&mut self, a: f64, b: f64) -> f64 {
        (self.range(a.ln(), b.ln())).exp()
    }
}

/// A random scenario: a leg of 100 m – 10 km (3D: climbing), 1–8 obstacles whose semi-axes
/// are 1e-6 – 1 of the leg, centred near the straight line; start and goal kept outside.
fn random_scenario(rng: &mut Rng, dim: usize, index: usize) -> String {
    let length = rng.log_range(100.0, 10_000.0);
    let climb = if dim == 3 {
        rng.range(-0.05, 0.05) * length
    } else {
        0.0
    };
    let (start, goal) = ([0.0, 0.0, 0.0], [length, 0.0, climb]);
    let count = 1 + (rng.next() * 8.0) as usize;
    let mut obstacles = Vec::new();
    while obstacles.len() < count {
        let ratio = rng.log_range(1e-6, 1.0);
        let a = ratio * length;
        let b = a * rng.log_range(0.2, 1.0);
        let x = rng.range(0.1, 0.9) * length;
        let lateral = rng.range(-2.0, 2.0) * b.min(a);
        let z = climb * x / length + rng.range(-1.5, 1.5) * a;
        let rotation = rng.range(-3.2, 3.2);
        let ob = match (dim, rng.next() < 0.5) {
            (2, _) => serde_json::json!({"type": "ellipse", "center": [x, lateral],
                "semi_axes": [a, b], "rotation": rotation}),
            (_, true) => serde_json::json!({"type": "cylinder", "center": [x, lateral],
                "semi_axes": [a, b], "rotation": rotation}),
            _ => serde_json::json!({"type": "ellipsoid", "center": [x, lateral, z],
                "semi_axes": [a, b, a.min(b) * rng.range(0.5, 1.0)]}),
        };
        let clear = |p: &[f64; 3]| g(&ob, p) > 0.5;
        if clear(&start) && clear(&goal) {
            obstacles.push(ob);
        }
    }
    let point = |p: [f64; 3]| p[..dim].to_vec();
    serde_json::json!({"name": format!("random-{dim}d-{index}"), "start": point(start),
        "goal": point(goal), "speed": 15.0, "obstacles": obstacles})
    .to_string()
}

/// Seeded random scenarios, 2D and 3D, every strategy: every success passes the brute force.
/// Prints the success rate per strategy (`--nocapture`).
#[test]
fn every_success_on_random_scales_passes_the_brute_force() {
    let mut rng = Rng(0x005e_ed16);
    let mut rows = Vec::new();
    for dim in [2, 3] {
        for index in 0..16 {
            rows.push(random_scenario(&mut rng, dim, index));
        }
    }
    let strategies = [
        Strategy::Sequential,
        Strategy::Simultaneous,
        Strategy::Global,
    ];
    let mut successes = [0usize; 3];
    let mut worst_gap: f64 = 0.0;
    for text in &rows {
        for (k, &strategy) in strategies.iter().enumerate() {
            let (r, path) = solve(text, strategy);
            println!(
                "{} {strategy:?}: {:?} {:?} in {:.0} ms",
                r.name.as_deref().unwrap_or(""),
                r.status,
                r.failure.as_ref().map(|f| f.code),
                r.stats.wall_time_ms
            );
            if r.status == PlanStatus::Succeeded {
                successes[k] += 1;
                worst_gap = worst_gap.max(check_success(text, &r, &path.unwrap()));
            } else {
                let f = r.failure.as_ref().expect("a failure says why");
                assert!(!f.reason.is_empty());
                for c in r.obstacles.iter().filter_map(|o| o.clearance) {
                    assert!(!c.is_nan());
                }
            }
        }
    }
    for (k, s) in strategies.iter().enumerate() {
        println!("{s:?}: {} of {} succeeded", successes[k], rows.len());
    }
    println!("largest (brute − certified) / max(1, |g|): {worst_gap:e}");
    // Measured: every strategy solved all of them; `global` must keep solving nine in ten.
    assert!(successes[2] * 10 >= rows.len() * 9, "global: {successes:?}");
}
