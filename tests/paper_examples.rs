//! Reproduction of the paper's examples (section 3.4 and 4.1) and of the scenario invariants.
//!
//! Printed values (flight times to 4 decimals) come from the paper; see
//! `../shared/paper/paper-examples.json` and docs/benchmarks.md for the discussion.
use std::sync::atomic::AtomicBool;

use uavplan::planner::{self, PlanResult, PlanStatus, Strategy};
use uavplan::scenario::Scenario;

fn load(name: &str) -> Scenario {
    let path = format!("{}/scenarios/{name}.json", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_json(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn solve(name: &str, strategy: Strategy) -> PlanResult {
    let mut sc = load(name);
    sc.solver.strategy = strategy;
    planner::plan(&sc, &mut |_| {}, &AtomicBool::new(false)).unwrap()
}

/// A success must be feasible on the dense check and carry a positive flight time.
fn assert_feasible(r: &PlanResult) {
    assert_eq!(r.status, PlanStatus::Succeeded, "{:?}", r.failure);
    assert!(r.flight_time.unwrap() > 0.0);
    for (i, o) in r.obstacles.iter().enumerate() {
        let c = o.clearance.expect("clearance of a success");
        assert!(c >= 0.0, "obstacle {i}: clearance {c}");
    }
    assert_eq!(r.trajectory.len(), 200);
}

fn ks(r: &PlanResult) -> Vec<f64> {
    r.obstacles.iter().map(|o| o.k).collect()
}

fn ns(r: &PlanResult) -> Vec<u32> {
    r.obstacles.iter().map(|o| o.n).collect()
}

#[test]
fn ex1_simultaneous_matches_the_paper() {
    let r = solve("ex1", Strategy::Simultaneous);
    assert_feasible(&r);
    let t = r.flight_time.unwrap();
    // 15.1876 with every k = 0.01 (bvptwp's row), 15.2053 with k1 = 0.0145 (bvp4c's row).
    let k = ks(&r);
    eprintln!("ex1 simultaneous: t = {t}, N = {:?}, k = {k:?}", ns(&r));
    if k.iter().all(|&k| (k - 0.01).abs() < 1e-12) {
        assert!((t - 15.1876).abs() < 1e-4, "t = {t}");
        // Table 1, first strategy, bvptwp row.
        assert_eq!(ns(&r), vec![9, 8, 1, 6]);
    } else {
        assert!((k[0] - 0.0145).abs() < 1e-12 && k[1..].iter().all(|&k| (k - 0.01).abs() < 1e-12));
        assert!((t - 15.2053).abs() < 1e-4, "t = {t}");
        // The paper's bvp4c/bvp5c row of Table 1.
        assert_eq!(ns(&r), vec![10, 8, 1, 6]);
    }
}

#[test]
fn ex1_sequential_matches_the_paper() {
    let r = solve("ex1", Strategy::Sequential);
    assert_feasible(&r);
    let t = r.flight_time.unwrap();
    eprintln!(
        "ex1 sequential: t = {t}, N = {:?}, k = {:?}",
        ns(&r),
        ks(&r)
    );
    assert!(ks(&r).iter().all(|&k| (k - 0.01).abs() < 1e-12));
    assert!((t - 14.9766).abs() < 1e-4, "t = {t}");
    // Table 1, second strategy, bvptwp row.
    assert_eq!(ns(&r), vec![8, 1, 6, 5]);
}

#[test]
fn ex2_sequential_matches_the_paper() {
    let r = solve("ex2", Strategy::Sequential);
    assert_feasible(&r);
    let t = r.flight_time.unwrap();
    eprintln!(
        "ex2 sequential: t = {t}, N = {:?}, k = {:?}",
        ns(&r),
        ks(&r)
    );
    // The paper: k = (0.01, 0.01, 0.01, 0.0145), N = (1, 2, 1, 17), 16.1760.
    let expect = [0.01, 0.01, 0.01, 0.0145];
    assert!(
        ks(&r)
            .iter()
            .zip(expect)
            .all(|(k, e)| (k - e).abs() < 1e-12),
        "k = {:?}",
        ks(&r)
    );
    assert!((t - 16.1760).abs() < 1e-4, "t = {t}");
    assert_eq!(ns(&r), vec![1, 2, 1, 17]);
}

#[test]
fn ex3_simultaneous_matches_the_paper() {
    let r = solve("ex3", Strategy::Simultaneous);
    assert_feasible(&r);
    let t = r.flight_time.unwrap();
    eprintln!(
        "ex3 simultaneous: t = {t}, N = {:?}, k = {:?}",
        ns(&r),
        ks(&r)
    );
    assert!((t - 15.3833).abs() < 1e-4, "t = {t}");
    // Table 3 lists the radius-1.5 cylinder (our fifth) third: its N = (10, 1, 7, 8, 9) is ours
    // in input order (10, 1, 8, 9, 7); likewise k.
    assert_eq!(ns(&r), vec![10, 1, 8, 9, 7]);
    let expect = [0.0145, 0.01, 0.01, 0.01, 0.01];
    assert!(ks(&r)
        .iter()
        .zip(expect)
        .all(|(k, e)| (k - e).abs() < 1e-12));
}

#[test]
fn ex2_simultaneous_is_reported_honestly() {
    // The paper's codes fail here. Whatever ours does, a success must be feasible and a failure
    // must say where.
    let r = solve("ex2", Strategy::Simultaneous);
    eprintln!(
        "ex2 simultaneous: {:?} t = {:?}, N = {:?}, k = {:?}, failure = {:?}",
        r.status,
        r.flight_time,
        ns(&r),
        ks(&r),
        r.failure
    );
    match r.status {
        PlanStatus::Succeeded => assert_feasible(&r),
        PlanStatus::Failed => assert!(r.failure.unwrap().continuation_step.is_some()),
    }
}

#[test]
fn ex4_sequential_is_feasible_and_in_a_known_local_minimum() {
    let r = solve("ex4", Strategy::Sequential);
    assert_feasible(&r);
    let t = r.flight_time.unwrap();
    eprintln!(
        "ex4 sequential: t = {t}, N = {:?}, k = {:?}",
        ns(&r),
        ks(&r)
    );
    // The exact optimum of the printed data is 8.96194; the penalty keeps any answer above it.
    assert!(t > 8.96194);
    assert!(
        t < 9.7,
        "t = {t}: not one of the local minima reported for this example"
    );
}

#[test]
fn the_metre_scale_twin_gives_the_scaled_answer() {
    for strategy in [Strategy::Simultaneous, Strategy::Sequential] {
        let unit = solve("ex1", strategy);
        let metres = solve("ex1-metres", strategy);
        assert_feasible(&metres);
        let (tu, tm) = (unit.flight_time.unwrap(), metres.flight_time.unwrap());
        // Positions ×200, speed 15: time × 200/15.
        let expect = tu * 200.0 / 15.0;
        assert!(
            ((tm - expect) / expect).abs() < 1e-9,
            "{strategy:?}: {tm} vs {expect}"
        );
        assert_eq!(ns(&unit), ns(&metres));
        let (pu, pm) = (
            &unit.trajectory[77].position,
            &metres.trajectory[77].position,
        );
        assert!((pm[0] - 200.0 * pu[0]).abs() < 1e-6 && (pm[1] - 200.0 * pu[1]).abs() < 1e-6);
    }
}

#[test]
fn no_obstacles_gives_the_straight_line() {
    let r = solve("no-obstacles", Strategy::Sequential);
    assert_feasible(&r);
    let d = (10.0f64 * 10.0 + 5.0 * 5.0).sqrt();
    assert!((r.flight_time.unwrap() - d / 2.0).abs() < 1e-9);
    assert!((r.path_length.unwrap() - d).abs() < 1e-6);
    let yaw = 5.0f64.atan2(10.0);
    assert!(r.trajectory.iter().all(|p| (p.yaw - yaw).abs() < 1e-9));
}

#[test]
fn an_obstacle_centred_on_the_line_is_avoided() {
    for strategy in [Strategy::Simultaneous, Strategy::Sequential] {
        let r = solve("centred-obstacle", strategy);
        assert_feasible(&r);
        // Around a 1.5 × 1 ellipse centred on a 10-long line: longer than 10, shorter than
        // the detour over the box corners.
        let t = r.flight_time.unwrap();
        assert!(t > 10.0 && t < 2.0 * (5.0f64.hypot(1.0)) + 0.5, "t = {t}");
    }
}

#[test]
fn a_3d_mix_of_cylinders_and_ellipsoids_is_solved() {
    for strategy in [Strategy::Simultaneous, Strategy::Sequential] {
        let r = solve("mixed-3d", strategy);
        eprintln!(
            "mixed-3d {strategy:?}: {:?} {:?} {:?}",
            r.status, r.flight_time, r.failure
        );
        assert_feasible(&r);
        assert!(r.trajectory.iter().all(|p| p.pitch.is_some()));
        assert!(r.flight_time.unwrap() > (100.0f64 + 64.0 + 4.0).sqrt());
    }
}

/// The amount of work of the paper's first example, pinned: a change in the solver or the
/// continuation that changes it shows up here (review, then `cargo insta accept`).
#[test]
fn work_statistics_are_pinned() {
    let mut rows = Vec::new();
    for (name, strategy) in [
        ("ex1", Strategy::Simultaneous),
        ("ex1", Strategy::Sequential),
    ] {
        let r = solve(name, strategy);
        rows.push(serde_json::json!({
            "case": format!("{name} {}", strategy.as_str()),
            "N": ns(&r),
            "last_bvp": {"mesh_points": r.stats.mesh_points, "ode_evals": r.stats.ode_evals, "bc_evals": r.stats.bc_evals},
            "bvp_solves": r.stats.bvp_solves,
            "newton_iterations": r.stats.newton_iterations,
            "factorizations": r.stats.totals.factorizations,
            "mesh_changes": r.stats.totals.mesh_changes,
        }));
    }
    insta::assert_json_snapshot!("paper_ex1_work", rows);
}

#[test]
fn a_raised_cancel_flag_ends_every_strategy_as_cancelled() {
    for strategy in [
        Strategy::Simultaneous,
        Strategy::Sequential,
        Strategy::Global,
    ] {
        let mut sc = load("ex1");
        sc.solver.strategy = strategy;
        let r = planner::plan(&sc, &mut |_| {}, &AtomicBool::new(true)).unwrap();
        assert_eq!(r.status, PlanStatus::Failed);
        let f = r.failure.unwrap();
        assert_eq!(
            f.code,
            uavplan::planner::FailureCode::Cancelled,
            "{strategy:?}: {}",
            f.reason
        );
    }
}
