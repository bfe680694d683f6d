//! Cost of the certified clearance (issue 16): one certification of every obstacle on the final
//! path of a plan, against the whole plan, medians on one thread.
//!
//! `cargo bench --bench certify`
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use uavplan::planner::{self, Strategy};
use uavplan::scenario::Scenario;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let cases = [
        ("ex1", Strategy::Sequential),
        ("ex1", Strategy::Simultaneous),
        ("ex1", Strategy::Global),
        ("ex4", Strategy::Global),
        ("poles", Strategy::Sequential),
    ];
    println!(
        "{:<6} {:<13} {:>11} {:>14} {:>9}",
        "case", "strategy", "plan ms", "certify µs", "share"
    );
    for (name, strategy) in cases {
        let path = format!("{}/scenarios/{name}.json", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).expect("scenario");
        let mut sc = Scenario::from_json(&text).expect("valid");
        sc.solver.strategy = strategy;
        let cancel = AtomicBool::new(false);
        let mut plan_ms = Vec::new();
        let mut continuous = None;
        for _ in 0..30 {
            let t0 = Instant::now();
            let (_, p) = planner::plan_continuous(&sc, &mut |_| {}, &cancel).expect("plan");
            plan_ms.push(t0.elapsed().as_secs_f64() * 1e3);
            continuous = p;
        }
        let continuous = continuous.expect("a path");
        let mut cert_us = Vec::new();
        for _ in 0..200 {
            let t0 = Instant::now();
            std::hint::black_box(continuous.clearances());
            cert_us.push(t0.elapsed().as_secs_f64() * 1e6);
        }
        let (p, c) = (median(plan_ms), median(cert_us));
        println!(
            "{name:<6} {:<13} {p:>11.3} {c:>14.1} {:>8.1}%",
            format!("{strategy:?}").to_lowercase(),
            100.0 * c * 1e-3 / p
        );
    }
}
