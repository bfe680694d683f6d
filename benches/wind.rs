//! Strategy `global` in the wind (issue 22, item 7): on 24 seeded fields of 2–10 rotated
//! ellipses, half at unit scale and half on 4 km legs at 15 m/s, each in a uniform wind of
//! 10–70 % of the airspeed and in a smooth gridded field (shear, jet or vortex, peaks up to
//! 70 %): the gap to the exact optimum (uniform wind), the share solved, and the cost against
//! the same field in still air (best of 3 wall times, one thread).
//!
//! `cargo bench --bench wind`
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde_json::{json, Value};
use uavplan::planner::{self, LowerBoundKind, PlanResult, PlanStatus};
use uavplan::scenario::Scenario;

/// splitmix64, so the fields are the same on every run.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// One field: the still-air scenario JSON, its scale (length unit) and speed, its uniform wind.
struct Field {
    base: Value,
    scale: f64,
    speed: f64,
    wind: [f64; 2],
    fraction: f64,
}

/// Field `i`: 2–10 ellipses near the line from (0, 0) to (10, 0) (times 400 m at 15 m/s for
/// odd `i`), a uniform wind of 10–70 % of V in a random direction.
fn field(i: u64) -> Field {
    let mut rng = Rng(0x0077_1000 + i);
    let count = 2 + (i % 9) as usize;
    let (scale, speed) = if i.is_multiple_of(2) {
        (1.0, 1.0)
    } else {
        (400.0, 15.0)
    };
    let g = |c: &[f64], p: [f64; 2], ax: &[f64], rot: f64| {
        let (s, co) = rot.sin_cos();
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        let (u, v) = (co * dx + s * dy, -s * dx + co * dy);
        (u / ax[0]).powi(2) + (v / ax[1]).powi(2) - 1.0
    };
    let mut obstacles = Vec::new();
    while obstacles.len() < count {
        let c = [rng.range(1.5, 8.5), rng.range(-1.5, 1.5)];
        let ax = [rng.range(0.3, 1.2), rng.range(0.2, 0.9)];
        let rot = rng.range(-3.2, 3.2);
        if g(&c, [0.0, 0.0], &ax, rot) > 0.2 && g(&c, [10.0, 0.0], &ax, rot) > 0.2 {
            obstacles.push(json!({
                "type": "ellipse",
                "center": [c[0] * scale, c[1] * scale],
                "semi_axes": [ax[0] * scale, ax[1] * scale],
                "rotation": rot,
            }));
        }
    }
    let fraction = 0.1 + 0.6 * (i as f64 / 23.0);
    let dir = rng.range(-3.2, 3.2);
    Field {
        base: json!({
            "name": format!("wind-{i}"),
            "start": [0.0, 0.0], "goal": [10.0 * scale, 0.0], "speed": speed,
            "obstacles": obstacles,
            "solver": {"strategy": "global"},
        }),
        scale,
        speed,
        wind: [fraction * speed * dir.cos(), fraction * speed * dir.sin()],
        fraction,
    }
}

/// A smooth gridded field over `[−3, 13] × [−6, 6]` (times the scale), spacing 0.5: a shear
/// (`i % 3 = 0`), a jet (1) or a vortex (2), peak `0.7 V`.
fn grid(f: &Field, i: u64) -> Value {
    let (nx, ny, h) = (33, 25, 0.5);
    let peak = 0.7 * f.speed;
    let (mut u, mut v) = (Vec::new(), Vec::new());
    for j in 0..ny {
        let (mut ur, mut vr) = (Vec::new(), Vec::new());
        for k in 0..nx {
            let (x, y) = (-3.0 + k as f64 * h, -6.0 + j as f64 * h);
            let (a, b) = match i % 3 {
                0 => (peak * y / 6.0, 0.0),
                1 => (
                    peak * (-(y - 0.5) * (y - 0.5) / 4.0).exp(),
                    0.2 * peak * (x / 3.0).sin(),
                ),
                _ => {
                    let (dx, dy) = (x - 5.0, y - 1.5);
                    let r2 = dx * dx + dy * dy;
                    // r·exp(−r²/8) peaks at r = 2 with 2/√e ≈ 1.2131
                    let s = peak / 1.2131 * (-r2 / 8.0).exp();
                    (-s * dy, s * dx)
                }
            };
            ur.push(a);
            vr.push(b);
        }
        u.push(ur);
        v.push(vr);
    }
    json!({"grid": {
        "origin": [-3.0 * f.scale, -6.0 * f.scale],
        "spacing": [h * f.scale, h * f.scale],
        "u": u, "v": v,
    }})
}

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
        "{:>3} {:>3} {:>6} {:>5} | {:>9} {:>9} {:>7} | {:>8} {:>8} {:>8} | {:>8} {:>7}",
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
        "grid"
    );
    let (mut gaps, mut solved, mut r_uni, mut r_grid) = (Vec::new(), 0, Vec::new(), Vec::new());
    let (mut grid_solved, mut exact_kind) = (0, 0);
    let n = 24u64;
    for i in 0..n {
        let f = field(i);
        let (still, t_still) = timed(&scenario(&f.base));
        let mut windy = f.base.clone();
        windy["wind"] = json!({"velocity": f.wind});
        let (r, t_wind) = timed(&scenario(&windy));
        let mut gridded = f.base.clone();
        gridded["wind"] = grid(&f, i);
        let (rg, t_grid) = timed(&scenario(&gridded));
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
            "{i:>3} {:>3} {:>6} {:>5.2} | {:>9.4} {:>9.4} {:>7.4} | {t_still:>8.1} {t_wind:>8.1} {t_grid:>8.1} | {:>7.3}% {:>7}",
            f.base["obstacles"].as_array().unwrap().len(),
            f.scale,
            f.fraction,
            r.flight_time.unwrap_or(f64::NAN),
            r.lower_bound.unwrap_or(f64::NAN),
            gap * 100.0,
            rg.optimality_gap.unwrap_or(f64::NAN) * 100.0,
            format!("{:?}", rg.status).to_lowercase(),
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
}
