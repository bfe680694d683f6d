//! Strategy `global` in the wind (issue 22, item 7): on 24 seeded fields of 2–10 rotated
//! ellipses, half at unit scale and half on 4 km legs at 15 m/s, each in a uniform wind of
//! 10–70 % of the airspeed and in a smooth gridded field (shear, jet or vortex, peaks up to
//! 70 %): the gap to the exact optimum (uniform wind), the share solved, and the cost against
//! the same field in still air (best of 3 wall times, one thread); in the gridded field,
//! `global` against an independent direct transcription of the same problem
//! (`tests/wind_helpers/direct.rs`: midpoint collocation, 100 intervals, the same wind
//! interpolant, started from 29 straight and bent lines).
//!
//! `cargo bench --bench wind` (`-- grid`: the gridded fields only; `nodirect`: without the direct transcription;
//! `grid wide`: 48 gridded fields)
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde_json::{json, Value};

#[path = "../tests/wind_helpers/direct.rs"]
mod direct;
#[path = "../tests/wind_helpers/fields.rs"]
mod fields;
use fields::{field, grid};
use uavplan::planner::{self, LowerBoundKind, PlanResult, PlanStatus};
use uavplan::scenario::Scenario;

/// The best of 3 plans of `sc` (the result of the last).
fn timed(sc: &Scenario) -> (PlanResult, f64) {
    let cancel = AtomicBool::new(false);
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..3 {
        let t0 = Instant::now();
        let r = planner::plan(sc, &mut |_| {}, &cancel).expect("valid");
        best = best.min(t0.elapsed().as_secs_f64() * 1e3);
        last = Some(r);
    }
    (last.unwrap(), best)
}

fn scenario(v: &Value) -> Scenario {
    Scenario::from_json(&v.to_string()).expect("valid scenario")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    0.5 * (v[(n - 1) / 2] + v[n / 2])
}

fn main() {
    println!(
        "{:>3} {:>3} {:>6} {:>5} | {:>9} {:>9} {:>7} | {:>8} {:>8} {:>8} | {:>8} {:>7} {:>9} {:>9} {:>12}",
        "i",
        "n",
        "scale",
        "w/V",
        "tf",
        "exact",
        "gap%",
        "still ms",
        "wind ms",
        "grid ms",
        "grid gap",
        "grid",
        "vs direct",
        "direct ms",
        "grid tf"
    );
    let grid_only = std::env::args().any(|a| a == "grid");
    let no_direct = std::env::args().any(|a| a == "nodirect");
    let (mut vs_direct, mut at_or_below) = (Vec::new(), 0);
    let (mut gaps, mut solved, mut r_uni, mut r_grid) = (Vec::new(), 0, Vec::new(), Vec::new());
    let (mut grid_solved, mut exact_kind) = (0, 0);
    // `wide`: 48 gridded fields (the 24 and 24 more of the same families), to test a change
    // on fields it was not tuned on (the uniform winds of fields 24+ would reach V: grid only).
    let n = if grid_only && std::env::args().any(|a| a == "wide") {
        48u64
    } else {
        24u64
    };
    for i in 0..n {
        let f = field(i);
        let (still, t_still) = timed(&scenario(&f.base));
        let mut windy = f.base.clone();
        windy["wind"] = json!({"velocity": f.wind});
        let (r, t_wind) = if grid_only {
            (still.clone(), f64::NAN)
        } else {
            timed(&scenario(&windy))
        };
        let mut gridded = f.base.clone();
        gridded["wind"] = grid(&f, i);
        let gridded = scenario(&gridded);
        let (rg, t_grid) = timed(&gridded);
        let (vs, t_direct) = if no_direct {
            (f64::NAN, f64::NAN)
        } else {
            against_direct(&gridded, &rg)
        };
        if vs <= 1e-3 {
            at_or_below += 1;
        }
        vs_direct.push(vs);
        let ok = r.status == PlanStatus::Succeeded;
        let gap = r.optimality_gap.unwrap_or(f64::NAN);
        if ok {
            solved += 1;
            gaps.push(gap);
        }
        if r.lower_bound_kind == Some(LowerBoundKind::Exact) {
            exact_kind += 1;
        }
        if rg.status == PlanStatus::Succeeded {
            grid_solved += 1;
        }
        if still.status == PlanStatus::Succeeded {
            r_uni.push(t_wind / t_still);
            r_grid.push(t_grid / t_still);
        }
        println!(
            "{i:>3} {:>3} {:>6} {:>5.2} | {:>9.4} {:>9.4} {:>7.4} | {t_still:>8.1} {t_wind:>8.1} {t_grid:>8.1} | {:>7.3}% {:>7} {:>8.4}% {t_direct:>9.1} {:>12.9}",
            f.base["obstacles"].as_array().unwrap().len(),
            f.scale,
            f.fraction,
            r.flight_time.unwrap_or(f64::NAN),
            r.lower_bound.unwrap_or(f64::NAN),
            gap * 100.0,
            rg.optimality_gap.unwrap_or(f64::NAN) * 100.0,
            format!("{:?}", rg.status).to_lowercase(),
            vs * 100.0,
            rg.flight_time.unwrap_or(f64::NAN),
        );
    }
    let worst = gaps.iter().copied().fold(0.0, f64::max);
    println!(
        "uniform wind: solved {solved}/{n}, bound exact {exact_kind}/{n}, gap median {:.4}% worst {:.4}%",
        median(gaps) * 100.0,
        worst * 100.0
    );
    println!(
        "cost vs still air (median of per-field ratios): uniform {:.2}x (worst {:.2}x), grid {:.2}x (worst {:.2}x); grid solved {grid_solved}/{n}",
        median(r_uni.clone()),
        r_uni.iter().copied().fold(0.0, f64::max),
        median(r_grid.clone()),
        r_grid.iter().copied().fold(0.0, f64::max),
    );
    println!(
        "grid against the direct transcription: global <= direct (1 + 1e-3) in {at_or_below}/{n}, global/direct - 1 median {:.4}% worst {:.4}%",
        median(vs_direct.clone()) * 100.0,
        vs_direct.iter().copied().fold(f64::NEG_INFINITY, f64::max) * 100.0,
    );
}

/// `global`'s flight time over the direct transcription's, minus 1 (infinite when `global`
/// failed, NaN when the direct method found nothing), and the direct solve's wall time (ms).
fn against_direct(sc: &Scenario, r: &PlanResult) -> (f64, f64) {
    let problem = direct::Problem::of(sc);
    let t0 = Instant::now();
    let d = direct::solve_wide(&problem, 100);
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    let Some(d) = d else {
        return (f64::NAN, ms);
    };
    let flown = direct::resimulate(&problem, &d, 8);
    assert!(
        flown.drift < 1e-3,
        "{:?}: the direct headings drift {flown:?}",
        sc.name
    );
    match (r.status, r.flight_time) {
        (PlanStatus::Succeeded, Some(t)) => (t / problem.frame.time_to_world(d.tf) - 1.0, ms),
        _ => (f64::INFINITY, ms),
    }
}
