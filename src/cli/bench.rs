//! `uavplan bench`: the whole continuation of each paper example, timed on one core.
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use uavplan::planner::{self, Strategy};
use uavplan::scenario::Scenario;

/// (file, strategy) pairs: the paper's examples as the paper ran them, then strategy `global`.
const CASES: &[(&str, Strategy)] = &[
    ("ex1", Strategy::Simultaneous),
    ("ex1", Strategy::Sequential),
    ("ex2", Strategy::Sequential),
    ("ex3", Strategy::Simultaneous),
    ("ex3", Strategy::Sequential),
    ("ex4", Strategy::Sequential),
    ("ex1", Strategy::Global),
    ("ex2", Strategy::Global),
    ("ex3", Strategy::Global),
    ("ex4", Strategy::Global),
];

/// Run every case `repeats` times; print median/min wall time, solves per second, final mesh
/// points and ODE evaluations of the last BVP, and totals. `json`: one JSON line per case.
pub fn run(
    dir: &std::path::Path,
    repeats: usize,
    only: Option<&str>,
    json: bool,
) -> Result<(), String> {
    if !json {
        println!(
            "{:<5} {:<12} {:>10} {:>10} {:>9} {:>10} {:>6} {:>9} {:>7} {:>10}",
            "case",
            "strategy",
            "flight",
            "median ms",
            "min ms",
            "solves/s",
            "mesh",
            "ODE evals",
            "BVPs",
            "status"
        );
    }
    for &(name, strategy) in CASES {
        if only.is_some_and(|o| o != name) {
            continue;
        }
        let path = dir.join(format!("{name}.json"));
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut sc = Scenario::from_json(&text).map_err(|e| e.to_string())?;
        sc.solver.strategy = strategy;
        let cancel = AtomicBool::new(false);
        let mut times = Vec::with_capacity(repeats);
        let mut last = None;
        for _ in 0..repeats.max(1) {
            let t0 = Instant::now();
            let r = planner::plan(&sc, &mut |_| {}, &cancel).map_err(|e| e.to_string())?;
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            last = Some(r);
        }
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        let r = last.expect("at least one run");
        let status = serde_json::to_value(r.status).unwrap();
        if json {
            // `totals` as in the result's JSON (its `WorkTotals` fields).
            let stats = serde_json::to_value(&r.stats).unwrap();
            println!(
                "{}",
                serde_json::json!({
                    "case": name, "strategy": strategy, "status": status,
                    "flight_time": r.flight_time, "median_ms": median, "min_ms": times[0],
                    "solves_per_second": 1e3 / median, "mesh_points": r.stats.mesh_points,
                    "ode_evals": r.stats.ode_evals, "bc_evals": r.stats.bc_evals,
                    "bvp_solves": r.stats.bvp_solves, "totals": stats["totals"],
                    "N": r.obstacles.iter().map(|o| o.n).collect::<Vec<_>>(),
                    "k": r.obstacles.iter().map(|o| o.k).collect::<Vec<_>>(),
                })
            );
        } else {
            println!(
                "{:<5} {:<12} {:>10} {:>10.3} {:>9.3} {:>10.1} {:>6} {:>9} {:>7} {:>10}",
                name,
                strategy.as_str(),
                r.flight_time.map_or("-".into(), |t| format!("{t:.4}")),
                median,
                times[0],
                1e3 / median,
                r.stats.mesh_points,
                r.stats.ode_evals,
                r.stats.bvp_solves,
                status.as_str().unwrap_or("?"),
            );
        }
    }
    Ok(())
}

/// `uavplan bench --sustained SECS`: the scenario solved back to back on `threads` threads
/// (each with its own copy) for `secs` seconds. Solves per second = solves / elapsed: the
/// sustained throughput, the figure to set beside `uavplan loadgen`'s (the per-case table's
/// `solves/s` is 1 / median, a latency figure, which ignores the slow tail).
pub fn run_sustained(
    scenario: &std::path::Path,
    secs: f64,
    threads: usize,
    json: bool,
) -> Result<(), String> {
    if !(secs.is_finite() && secs > 0.0) {
        return Err("--sustained must be a positive number of seconds".into());
    }
    if threads == 0 {
        return Err("--threads must be ≥ 1".into());
    }
    let text =
        std::fs::read_to_string(scenario).map_err(|e| format!("{}: {e}", scenario.display()))?;
    let sc = Scenario::from_json(&text).map_err(|e| e.to_string())?;
    let duration = std::time::Duration::from_secs_f64(secs);
    let t0 = Instant::now();
    let counts = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                let sc = sc.clone();
                s.spawn(move || {
                    let cancel = AtomicBool::new(false);
                    let (mut ok, mut other) = (0u64, 0u64);
                    while t0.elapsed() < duration {
                        match planner::plan(&sc, &mut |_| {}, &cancel) {
                            Ok(r) if r.status == planner::PlanStatus::Succeeded => ok += 1,
                            _ => other += 1,
                        }
                    }
                    (ok, other)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a bench thread panicked"))
            .collect::<Vec<_>>()
    });
    let elapsed = t0.elapsed().as_secs_f64();
    let ok: u64 = counts.iter().map(|c| c.0).sum();
    let other: u64 = counts.iter().map(|c| c.1).sum();
    let rate = ok as f64 / elapsed;
    if json {
        println!(
            "{}",
            serde_json::json!({
                "scenario": scenario.display().to_string(), "threads": threads,
                "duration_s": elapsed, "succeeded": ok, "other": other,
                "solves_per_second": rate,
                "mean_ms": if ok > 0 { 1e3 * elapsed * threads as f64 / ok as f64 } else { f64::NAN },
            })
        );
    } else {
        println!(
            "{}: {threads} thread(s), {elapsed:.1} s: {ok} solves ({other} not succeeded), {rate:.1} solves/s",
            scenario.display()
        );
    }
    Ok(())
}
