//! The seeded wind benchmark family of issue 22, item 7 (shared by `benches/wind.rs` and the
//! tests): 2–10 rotated ellipses near the line from (0, 0) to (10, 0), each field in a uniform
//! wind and in a smooth gridded one.
#![allow(dead_code)]

use serde_json::{json, Value};

/// splitmix64, so the fields are the same on every run.
pub struct Rng(u64);
impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// One field: the still-air scenario JSON, its scale (length unit) and speed, its uniform wind.
pub struct Field {
    pub base: Value,
    pub scale: f64,
    pub speed: f64,
    pub wind: [f64; 2],
    pub fraction: f64,
}

/// Field `i`: 2–10 ellipses near the line from (0, 0) to (10, 0) (times 400 m at 15 m/s for
/// odd `i`), a uniform wind of 10–70 % of V in a random direction.
pub fn field(i: u64) -> Field {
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
pub fn grid(f: &Field, i: u64) -> Value {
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
