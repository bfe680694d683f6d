//! Cancel and time limits reach every stage of every strategy (issue 21): at 1024 obstacles,
//! where the geometry alone (tangent graph, homotopy classes, 3D roadmap, lower bound) takes
//! minutes, a cancel flag raised from another thread ends the plan within a generous bound
//! (a liveness check, not a timing: the figures are in docs/benchmarks.md); and a plan stopped
//! after a candidate converged returns that candidate as `best_so_far`.
//!
//! Run with `--nocapture` for the latency of each case.
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use uavplan::geometry::roadmap3d::{self, Obstacle3, RoadmapSettings};
use uavplan::geometry::{self, Ellipse, Interrupt};
use uavplan::planner::{self, FailureCode, PlanResult, PlanStatus, Strategy};
use uavplan::scenario::{ObstacleSpec, Scenario};

/// The flag is raised this long after the plan starts (in the middle of its geometry).
const RAISE_AFTER: Duration = Duration::from_millis(300);
/// A stopped plan must be back within this long after the flag (generous: measured ≤ 50 ms).
const BACK_WITHIN: Duration = Duration::from_secs(2);

/// splitmix64: a tiny deterministic generator.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        lo + (hi - lo) * (((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// What the field is made of.
#[derive(Clone, Copy)]
enum Kind {
    Ellipses,
    Ellipsoids,
}

/// `n` obstacles (semi-axes 0.25–1.1, bounding circles 0.1 apart) spread over a band of
/// half-width ≥ 3 round a leg of `len` units along x, a fifth of the band covered.
fn field(n: usize, len: f64, kind: Kind, strategy: Strategy) -> Scenario {
    let mut rng = Rng(n as u64 ^ 0x5EED);
    let half_width = (n as f64 * 1.43 / (0.4 * (len + 2.0))).max(3.0);
    let (start, goal) = ([0.0, 0.0], [len, 0.0]);
    let mut placed: Vec<([f64; 2], f64)> = Vec::new();
    let mut obstacles = Vec::new();
    while obstacles.len() < n {
        let (a, b, rot) = (
            rng.uniform(0.25, 1.1),
            rng.uniform(0.25, 1.1),
            rng.uniform(0.0, std::f64::consts::PI),
        );
        let c = [
            rng.uniform(-1.0, len + 1.0),
            rng.uniform(-half_width, half_width),
        ];
        let r = a.max(b);
        let dist = |p: [f64; 2]| (p[0] - c[0]).hypot(p[1] - c[1]);
        if dist(start) < r + 0.3
            || dist(goal) < r + 0.3
            || placed.iter().any(|&(q, rq)| dist(q) < r + rq + 0.1)
        {
            continue;
        }
        placed.push((c, r));
        obstacles.push(match kind {
            Kind::Ellipses => ObstacleSpec::Ellipse {
                center: c.to_vec(),
                semi_axes: vec![a, b],
                rotation: rot,
            },
            Kind::Ellipsoids => ObstacleSpec::Ellipsoid {
                center: vec![c[0], c[1], rng.uniform(0.0, 3.0)],
                semi_axes: vec![a, b, rng.uniform(0.3, 2.0)],
            },
        });
    }
    let (start, goal) = match kind {
        Kind::Ellipses => (start.to_vec(), goal.to_vec()),
        Kind::Ellipsoids => (vec![0.0, 0.0, 1.0], vec![len, 0.0, 2.0]),
    };
    let mut sc = Scenario::from_json(r#"{"start":[0,0],"goal":[1,0],"speed":1}"#).unwrap();
    sc.start = start;
    sc.goal = goal;
    sc.obstacles = obstacles;
    sc.solver.strategy = strategy;
    sc
}

/// Plans `sc` on another thread, raises the cancel flag `after` the start, and returns the
/// result with the time from the flag to the answer; fails if the answer is not back within
/// [`BACK_WITHIN`] of the flag.
fn cancelled_plan(sc: Scenario, after: Duration) -> (PlanResult, Duration) {
    let cancel = Arc::new(AtomicBool::new(false));
    let (tx, rx) = mpsc::channel();
    let flag = cancel.clone();
    std::thread::spawn(move || {
        let r = planner::plan(&sc, &mut |_| {}, &flag);
        let _ = tx.send((r, Instant::now()));
    });
    let early = rx.recv_timeout(after);
    assert!(early.is_err(), "the plan ended before the flag was raised");
    cancel.store(true, Ordering::Relaxed);
    let raised = Instant::now();
    let (r, at) = rx
        .recv_timeout(BACK_WITHIN)
        .expect("the plan is back within the bound after the cancel flag");
    (
        r.expect("valid scenario"),
        at.saturating_duration_since(raised),
    )
}

/// A cancelled plan says so: status failed with code `cancelled`, or a route as `best_so_far`.
fn assert_cancelled(name: &str, r: &PlanResult, latency: Duration) {
    eprintln!(
        "{name}: back {:.1} ms after the flag",
        latency.as_secs_f64() * 1e3
    );
    assert_eq!(r.status, PlanStatus::Failed, "{name}");
    let f = r.failure.as_ref().expect("a failure");
    assert_eq!(f.code, FailureCode::Cancelled, "{name}: {}", f.reason);
}

#[test]
fn global_2d_is_cancelled_while_it_builds_its_geometry() {
    let sc = field(1024, 300.0, Kind::Ellipses, Strategy::Global);
    let (r, latency) = cancelled_plan(sc, RAISE_AFTER);
    assert_cancelled("global 2D, 1024 ellipses", &r, latency);
}

#[test]
fn global_3d_is_cancelled_while_it_builds_its_roadmap() {
    let sc = field(1024, 30.0, Kind::Ellipsoids, Strategy::Global);
    let (r, latency) = cancelled_plan(sc, RAISE_AFTER);
    assert_cancelled("global 3D, 1024 ellipsoids", &r, latency);
}

#[test]
fn the_paper_strategies_are_cancelled_while_the_lower_bound_is_computed() {
    for strategy in [Strategy::Sequential, Strategy::Simultaneous] {
        let sc = field(1024, 300.0, Kind::Ellipses, strategy);
        let (r, latency) = cancelled_plan(sc, RAISE_AFTER);
        assert_cancelled(strategy.as_str(), &r, latency);
    }
}

/// With a short leg the geometry is quick and the time goes to the continuation's BVP solves
/// among 1024 obstacles (polled once per Newton iteration).
#[test]
fn a_paper_strategy_is_cancelled_in_its_continuation() {
    let sc = field(1024, 30.0, Kind::Ellipses, Strategy::Sequential);
    let (r, latency) = cancelled_plan(sc, Duration::from_millis(1500));
    assert_cancelled("sequential continuation", &r, latency);
}

/// The geometry's entry points return at once when the stop is already requested, and give
/// the full answer when it is never requested.
#[test]
fn the_geometry_stops_when_asked() {
    let raised = AtomicBool::new(true);
    let stop = Interrupt::new(&raised);
    let obstacles = [
        Ellipse::new([5.0, 0.2], [1.0, 2.0], 0.3),
        Ellipse::new([2.0, -1.0], [0.5, 0.5], 0.0),
    ];
    let (s, g) = ([0.0, 0.0], [10.0, 0.0]);
    assert!(geometry::shortest_path_until(s, g, &obstacles, stop).is_none());
    assert!(geometry::best_paths_by_homotopy_until(s, g, &obstacles, 4, stop).is_empty());
    assert!(geometry::shortest_path_until(s, g, &obstacles, Interrupt::NEVER).is_some());
    assert_eq!(
        geometry::best_paths_by_homotopy_until(s, g, &obstacles, 4, Interrupt::NEVER),
        geometry::best_paths_by_homotopy(s, g, &obstacles, 4)
    );
    let obs3 = [Obstacle3::sphere([5.0, 0.0, 0.0], 1.5)];
    let (s3, g3) = ([0.0, 0.0, 0.0], [10.0, 0.0, 0.0]);
    let settings = RoadmapSettings::default();
    assert!(roadmap3d::best_routes_until(s3, g3, &obs3, 3, &settings, stop).is_empty());
    assert_eq!(
        roadmap3d::best_routes_until(s3, g3, &obs3, 3, &settings, Interrupt::NEVER),
        roadmap3d::best_routes(s3, g3, &obs3, 3)
    );
}

/// A time limit that strikes after `global` converged a candidate at full size returns it as
/// `best_so_far` (certified clear, status failed with code `cancelled`): stopped at the first,
/// second, … converged full-size solve, including one whose path approaches an obstacle left
/// out of the penalty (the class would be solved again).
#[test]
fn a_global_plan_stopped_after_a_converged_candidate_returns_it() {
    for (sc, m) in [
        (field(48, 30.0, Kind::Ellipses, Strategy::Global), 1),
        (field(48, 30.0, Kind::Ellipses, Strategy::Global), 2),
        (field(64, 20.0, Kind::Ellipses, Strategy::Global), 1),
        (field(24, 12.0, Kind::Ellipsoids, Strategy::Global), 1),
    ] {
        let cancel = AtomicBool::new(false);
        let mut seen = 0;
        let mut raise = |p: &planner::Progress| {
            if p.converged && p.scale.iter().all(|&s| s == 0.0 || s == 1.0) {
                seen += 1;
                if seen == m {
                    cancel.store(true, Ordering::Relaxed);
                }
            }
        };
        // The flag is raised from the observer; the plan polls the same flag.
        let r = planner::plan(&sc, &mut raise, &cancel).unwrap();
        assert!(cancel.load(Ordering::Relaxed), "some solve converged");
        assert_eq!(r.status, PlanStatus::Failed);
        assert_eq!(r.failure.as_ref().unwrap().code, FailureCode::Cancelled);
        let best = r.best_so_far.as_ref().expect("best_so_far");
        assert!(best.flight_time > 0.0 && best.flight_time.is_finite());
        assert!(best.obstacles.iter().all(|o| o.clearance.unwrap() >= 0.0));
    }
}
