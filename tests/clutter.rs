//! Strategy `global` in clutter (issue 15): the project's own seeded fields of 16 … 256 rotated
//! ellipses (and of vertical cylinders in 3D), generated here deterministically, each with its
//! exact lower bound (`lower_bound` of the result: shortest obstacle-free path / speed).
//!
//! * `global` within 0.1 % of the bound on ≥ 95 % of each set, worst ≤ 0.5 %, every answer a
//!   success (hence certified feasible: every obstacle's certified clearance ≥ 0, checked
//!   again here);
//! * never worse than the paper: on a cluttered set, `global` ≤ min(sequential, simultaneous)
//!   on every scenario where those succeed.
//!
//! Run with `--nocapture` for the per-scenario table.
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use uavplan::planner::{self, PlanResult, PlanStatus, Strategy};
use uavplan::scenario::{ObstacleSpec, Scenario};

/// splitmix64: a tiny deterministic generator (no dependency, same numbers everywhere).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[lo, hi)`.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// A field of `n` rotated ellipses (`d = 2`) or vertical elliptic cylinders (`d = 3`) along a
/// leg of 20–40 units in a random direction: semi-axes in [0.25, 1.1], rotation uniform, the
/// obstacles spread over a band round the leg (half-width growing with `n`, so that about a
/// fifth of the band is covered), their bounding circles 0.1 apart and 0.3 clear of the start
/// and the goal.
fn field(n: usize, d: usize, seed: u64) -> Scenario {
    let mut rng = Rng(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ (n as u64) << 32 ^ d as u64);
    let len = rng.uniform(20.0, 40.0);
    let dir = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
    let (c, s) = (dir.cos(), dir.sin());
    let start = [rng.uniform(-50.0, 50.0), rng.uniform(-50.0, 50.0)];
    let goal = [start[0] + len * c, start[1] + len * s];
    // Mean ellipse area ≈ π · 0.675² ≈ 1.43; a fifth of the band 2 W (len + 2) covered.
    let half_width = (n as f64 * 1.43 / (0.2 * 2.0 * (len + 2.0))).max(3.0);
    let mut placed: Vec<([f64; 2], f64)> = Vec::new();
    let mut obstacles = Vec::new();
    let mut tries = 0;
    while obstacles.len() < n {
        tries += 1;
        assert!(
            tries < 1_000_000,
            "field {n}/{seed}: cannot place the obstacles"
        );
        let a = rng.uniform(0.25, 1.1);
        let b = rng.uniform(0.25, 1.1);
        let rot = rng.uniform(0.0, std::f64::consts::PI);
        let (u, v) = (
            rng.uniform(-1.0, len + 1.0),
            rng.uniform(-half_width, half_width),
        );
        let center = [start[0] + u * c - v * s, start[1] + u * s + v * c];
        let r = a.max(b);
        let dist = |p: [f64; 2]| (p[0] - center[0]).hypot(p[1] - center[1]);
        if dist(start) < r + 0.3 || dist(goal) < r + 0.3 {
            continue;
        }
        if placed.iter().any(|&(q, rq)| dist(q) < r + rq + 0.1) {
            continue;
        }
        placed.push((center, r));
        obstacles.push(if d == 2 {
            ObstacleSpec::Ellipse {
                center: center.to_vec(),
                semi_axes: vec![a, b],
                rotation: rot,
            }
        } else {
            ObstacleSpec::Cylinder {
                center: center.to_vec(),
                semi_axes: vec![a, b],
                rotation: rot,
            }
        });
    }
    let (mut start, mut goal) = (start.to_vec(), goal.to_vec());
    if d == 3 {
        start.push(rng.uniform(0.0, 5.0));
        goal.push(rng.uniform(0.0, 5.0));
    }
    Scenario {
        name: Some(format!("clutter-{d}d-{n}-{seed}")),
        start,
        goal,
        speed: rng.uniform(0.5, 3.0),
        obstacles,
        solver: Default::default(),
        samples: Some(50),
        origin: None,
        geofences: None,
        frame: Default::default(),
        wind: None,
        waypoints: Vec::new(),
        metadata: None,
    }
}

/// A held-out-style 3D scenario: a leg of 6–12 units, 3–6 ellipsoids (semi-axes 0.5–2.5,
/// the vertical one 0.5–4) centred within 1.5 of the straight line, start and goal clear.
fn ellipsoids(seed: u64) -> Scenario {
    let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xE11);
    let len = rng.uniform(6.0, 12.0);
    let goal = [len, rng.uniform(-2.0, 2.0), rng.uniform(-1.0, 1.0)];
    let count = 3 + (rng.next() % 4) as usize;
    let mut obstacles = Vec::new();
    while obstacles.len() < count {
        let t = rng.uniform(0.15, 0.85);
        let center = vec![
            t * goal[0] + rng.uniform(-1.5, 1.5),
            t * goal[1] + rng.uniform(-1.5, 1.5),
            t * goal[2] + rng.uniform(-1.5, 1.5),
        ];
        let semi_axes = vec![
            rng.uniform(0.5, 2.5),
            rng.uniform(0.5, 2.5),
            rng.uniform(0.5, 4.0),
        ];
        let ob = ObstacleSpec::Ellipsoid { center, semi_axes };
        if ob.g(&[0.0, 0.0, 0.0]) > 0.3 && ob.g(&goal) > 0.3 {
            obstacles.push(ob);
        }
    }
    scene3(format!("ellipsoids-{seed}"), goal, obstacles)
}

/// Issue 25's family: a short climbing leg (3–6 units, climbing 0.1–0.3) past two tall
/// axis-aligned ellipsoids (vertical semi-axis 2.5–5) that overlap in plan view, centred at
/// different heights near the leg, and a third, ordinary one; start and goal clear.
fn tall_ellipsoids(seed: u64) -> Scenario {
    let mut rng = Rng(seed.wrapping_mul(0xD1B5_4A32_D192_ED03) ^ 0x7A11);
    let len = rng.uniform(3.0, 6.0);
    let goal = [len, rng.uniform(-0.5, 0.5), rng.uniform(0.1, 0.3)];
    let mut obstacles: Vec<ObstacleSpec> = Vec::new();
    while obstacles.len() < 3 {
        let ob = if obstacles.len() < 2 {
            let t = rng.uniform(0.3, 0.7);
            let side = if obstacles.is_empty() { -1.0 } else { 1.0 };
            let (a, b) = (rng.uniform(0.5, 1.3), rng.uniform(0.5, 1.3));
            // Plan-view centres closer than the sum of the semi-axes across the leg: the
            // footprints overlap.
            let dy = side * rng.uniform(0.1, 0.45) * (a.min(b));
            ObstacleSpec::Ellipsoid {
                center: vec![
                    t * goal[0] + rng.uniform(-0.3, 0.3),
                    t * goal[1] + dy,
                    t * goal[2] + rng.uniform(-2.0, 2.0),
                ],
                semi_axes: vec![a, b, rng.uniform(2.5, 5.0)],
            }
        } else {
            let t = rng.uniform(0.15, 0.85);
            ObstacleSpec::Ellipsoid {
                center: vec![
                    t * goal[0] + rng.uniform(-1.0, 1.0),
                    t * goal[1] + rng.uniform(-1.5, 1.5),
                    t * goal[2] + rng.uniform(-1.0, 1.0),
                ],
                semi_axes: vec![
                    rng.uniform(0.4, 1.2),
                    rng.uniform(0.4, 1.2),
                    rng.uniform(0.4, 1.5),
                ],
            }
        };
        if ob.g(&[0.0, 0.0, 0.0]) > 0.3 && ob.g(&goal) > 0.3 {
            obstacles.push(ob);
        }
    }
    scene3(format!("tall-{seed}"), goal, obstacles)
}

/// A still-air 3D scenario from the origin to `goal` (50 samples, default settings).
fn scene3(name: String, goal: [f64; 3], obstacles: Vec<ObstacleSpec>) -> Scenario {
    Scenario {
        name: Some(name),
        start: vec![0.0, 0.0, 0.0],
        goal: goal.to_vec(),
        speed: 1.0,
        obstacles,
        solver: Default::default(),
        samples: Some(50),
        origin: None,
        geofences: None,
        frame: Default::default(),
        wind: None,
        waypoints: Vec::new(),
        metadata: None,
    }
}

fn solve(sc: &Scenario, strategy: Strategy) -> PlanResult {
    let mut sc = sc.clone();
    sc.solver.strategy = strategy;
    planner::plan(&sc, &mut |_| {}, &AtomicBool::new(false)).unwrap()
}

fn gap(r: &PlanResult) -> f64 {
    r.flight_time.unwrap() / r.lower_bound.unwrap() - 1.0
}

/// `global` on `count` fields of `n` obstacles: the per-set criteria of issue 15.
fn check_set(n: usize, d: usize, count: u64) {
    let started = Instant::now();
    let mut gaps = Vec::new();
    for seed in 0..count {
        let sc = field(n, d, seed);
        let t = Instant::now();
        let r = solve(&sc, Strategy::Global);
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let name = sc.name.as_deref().unwrap();
        assert_eq!(r.status, PlanStatus::Succeeded, "{name}: {:?}", r.failure);
        for (i, o) in r.obstacles.iter().enumerate() {
            let c = o.clearance.expect("a success has clearances");
            assert!(c >= 0.0, "{name}: obstacle {i} certified clearance {c}");
        }
        let g = gap(&r);
        eprintln!(
            "{name}: gap {:.4} % ({:?}) in {ms:.0} ms, {} BVP solves",
            100.0 * g,
            r.candidate.as_ref().map(|c| (c.source, c.index)),
            r.stats.bvp_solves
        );
        gaps.push(g);
    }
    gaps.sort_by(f64::total_cmp);
    let within = gaps.iter().filter(|&&g| g <= 1e-3).count();
    let worst = *gaps.last().unwrap();
    eprintln!(
        "{d}D n = {n}: {within}/{count} within 0.1 %, median {:.4} %, worst {:.4} %, {:.1} s",
        100.0 * gaps[gaps.len() / 2],
        100.0 * worst,
        started.elapsed().as_secs_f64()
    );
    assert!(
        within as f64 >= 0.95 * count as f64,
        "{d}D n = {n}: only {within}/{count} within 0.1 % of the bound"
    );
    assert!(worst <= 5e-3, "{d}D n = {n}: worst gap {worst}");
}

/// Exploration aid: `CLUTTER_N=64 CLUTTER_D=2 CLUTTER_COUNT=20 cargo test --test clutter
/// explore -- --ignored --nocapture` (`CLUTTER_N=0`: held-out-style 3D ellipsoid scenarios;
/// `CLUTTER_N=1`: the tall ellipsoids of issue 25; `CLUTTER_CANDIDATES=4,8` also runs `global`
/// with each of those candidate counts; `CLUTTER_PAPER=1` also runs the paper's strategies; `CLUTTER_DUMP=dir` writes each
/// scenario there, e.g. for `uavplan solve` or callgrind).
#[test]
#[ignore]
fn explore() {
    let var = |k: &str, v: u64| std::env::var(k).map_or(v, |s| s.parse().unwrap());
    let (n, d, count) = (
        var("CLUTTER_N", 64) as usize,
        var("CLUTTER_D", 2) as usize,
        var("CLUTTER_COUNT", 20),
    );
    for seed in 0..count {
        let sc = if n == 1 {
            tall_ellipsoids(seed)
        } else if n == 0 {
            ellipsoids(seed)
        } else {
            field(n, d, seed)
        };
        if let Ok(dir) = std::env::var("CLUTTER_DUMP") {
            let path = format!("{dir}/{}.json", sc.name.as_deref().unwrap());
            std::fs::write(path, serde_json::to_string(&sc).unwrap()).unwrap();
        }
        let mut row = format!("{}:", sc.name.as_deref().unwrap());
        if let Ok(list) = std::env::var("CLUTTER_CANDIDATES") {
            for c in list.split(',') {
                let mut sc = sc.clone();
                sc.solver.candidates = c.parse().unwrap();
                let t = Instant::now();
                let r = solve(&sc, Strategy::Global);
                let ms = t.elapsed().as_secs_f64() * 1e3;
                row += &format!(
                    " c{c} t = {:.6} {ms:.0} ms {} solves;",
                    r.flight_time.unwrap_or(f64::NAN),
                    r.stats.bvp_solves
                );
            }
        }
        for strategy in [
            Strategy::Global,
            Strategy::Sequential,
            Strategy::Simultaneous,
        ] {
            if strategy != Strategy::Global && std::env::var("CLUTTER_PAPER").is_err() {
                continue;
            }
            let t = Instant::now();
            let r = solve(&sc, strategy);
            let ms = t.elapsed().as_secs_f64() * 1e3;
            if r.status == PlanStatus::Succeeded {
                row += &format!(
                    " {} {} {ms:.0} ms {:?};",
                    strategy.as_str(),
                    r.lower_bound
                        .map_or(format!("t = {:.6}", r.flight_time.unwrap()), |_| {
                            format!("{:.4} %", 100.0 * gap(&r))
                        }),
                    r.candidate.as_ref().map(|c| (c.source, c.index))
                );
            } else {
                row += &format!(" {} failed {ms:.0} ms;", strategy.as_str());
            }
        }
        eprintln!("{row}");
    }
}

#[test]
fn fields_of_16_ellipses() {
    check_set(16, 2, 40);
}

#[test]
fn fields_of_32_ellipses() {
    check_set(32, 2, 40);
}

#[test]
fn fields_of_64_ellipses() {
    check_set(64, 2, 40);
}

#[test]
fn fields_of_128_ellipses() {
    check_set(128, 2, 20);
}

#[test]
fn fields_of_256_ellipses() {
    check_set(256, 2, 20);
}

#[test]
fn fields_of_32_cylinders() {
    check_set(32, 3, 20);
}

#[test]
fn fields_of_128_cylinders() {
    check_set(128, 3, 20);
}

/// The best flight time known for `tall_ellipsoids(seed)`: the least of `global` with 4, 8,
/// 16 and 32 candidates, before and after issue 25's change, and both paper strategies
/// (`explore` with `CLUTTER_N=1 CLUTTER_CANDIDATES=4,8,16,32 CLUTTER_PAPER=1`). Seed 37 has
/// the pattern (4 candidates were 1.1 % over, 8 found it).
const TALL_BEST_KNOWN: [(u64, f64); 9] = [
    (0, 6.501022),
    (1, 4.798934),
    (2, 6.526791),
    (3, 5.425890),
    (4, 4.961283),
    (5, 4.776806),
    (6, 4.151057),
    (7, 6.177923),
    (37, 5.619757),
];

/// Issue 25: on the tall ellipsoids overlapping in plan view, with a short climbing leg,
/// `global` with the default candidates is within 0.1 % of the best that any method finds
/// (`global` with 8 and 16 candidates, each paper strategy, and the best flight time known
/// from a wider search, [`TALL_BEST_KNOWN`]), and no slower than `global` with 8 candidates;
/// every answer certified clear.
#[test]
fn tall_ellipsoids_overlapping_in_plan_view() {
    for (seed, known) in TALL_BEST_KNOWN {
        let sc = tall_ellipsoids(seed);
        let name = sc.name.clone().unwrap();
        let g = solve(&sc, Strategy::Global);
        assert_eq!(g.status, PlanStatus::Succeeded, "{name}: {:?}", g.failure);
        for (i, o) in g.obstacles.iter().enumerate() {
            let c = o.clearance.expect("a success has clearances");
            assert!(c >= 0.0, "{name}: obstacle {i} certified clearance {c}");
        }
        let tg = g.flight_time.unwrap();
        let mut others = Vec::new();
        for candidates in [8, 16] {
            let mut wide = sc.clone();
            wide.solver.candidates = candidates;
            let r = solve(&wide, Strategy::Global);
            others.push((format!("candidates {candidates}"), r));
        }
        for strategy in [Strategy::Sequential, Strategy::Simultaneous] {
            others.push((strategy.as_str().to_string(), solve(&sc, strategy)));
        }
        let mut best = tg.min(known);
        for (label, r) in &others {
            if r.status == PlanStatus::Succeeded {
                let t = r.flight_time.unwrap();
                eprintln!("{name}: global {tg:.6}, {label} {t:.6}, best known {known:.6}");
                best = best.min(t);
            }
        }
        assert!(
            tg <= best * (1.0 + 1e-3),
            "{name}: global {tg} > best {best}"
        );
        let t8 = others[0].1.flight_time.expect("candidates 8 succeeds");
        assert!(
            tg <= t8 * (1.0 + 1e-9),
            "{name}: global {tg} > candidates 8 {t8}"
        );
    }
}

/// On every field where a paper strategy succeeds, `global` is at least as fast.
#[test]
fn global_is_never_worse_than_the_paper_in_clutter() {
    let (mut compared, mut fallbacks) = (0, 0);
    for seed in 100..112 {
        let sc = field(24, 2, seed);
        let name = sc.name.as_deref().unwrap();
        let g = solve(&sc, Strategy::Global);
        assert_eq!(g.status, PlanStatus::Succeeded, "{name}: {:?}", g.failure);
        let source = g.candidate.as_ref().unwrap().source;
        if source != planner::CandidateSource::Homotopy {
            fallbacks += 1;
        }
        let tg = g.flight_time.unwrap();
        for strategy in [Strategy::Sequential, Strategy::Simultaneous] {
            let r = solve(&sc, strategy);
            if r.status != PlanStatus::Succeeded {
                continue;
            }
            compared += 1;
            let t = r.flight_time.unwrap();
            eprintln!(
                "{name}: global {tg:.6} ({source:?}), {} {t:.6}",
                strategy.as_str()
            );
            assert!(tg <= t, "{name}: global {tg} > {} {t}", strategy.as_str());
        }
    }
    eprintln!("{compared} comparisons, {fallbacks} answers from a paper strategy");
    assert!(
        compared >= 12,
        "only {compared} paper successes to compare with"
    );
}

/// A cancel raised during a `global` plan in a big field (here from the progress callback,
/// after the first BVP solve) ends it promptly as cancelled: the flag is polled between
/// candidates and inside every solve.
#[test]
fn a_cancel_stops_global_between_candidates() {
    let sc = field(256, 2, 3);
    let cancel = AtomicBool::new(false);
    let mut solves = 0;
    let r = planner::plan(
        &sc,
        &mut |_| {
            solves += 1;
            cancel.store(true, std::sync::atomic::Ordering::Relaxed);
        },
        &cancel,
    )
    .unwrap();
    assert_eq!(r.status, PlanStatus::Failed);
    let f = r.failure.unwrap();
    assert_eq!(f.code, planner::FailureCode::Cancelled, "{}", f.reason);
    assert_eq!(solves, 1, "BVP solves after the cancel");
}
