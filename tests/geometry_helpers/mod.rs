//! Shared helpers for the geometry tests.
#![allow(dead_code)]

use std::f64::consts::PI;
use uavplan::geometry::{Ellipse, GeoPath};

/// splitmix64 PRNG.
pub struct Rng(pub u64);
impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

pub fn ex1() -> Vec<Ellipse> {
    vec![
        Ellipse::circle([2.2, 1.8], 1.0),
        Ellipse::circle([3.8, 4.2], 1.0),
        Ellipse::circle([6.2, 3.8], 1.0),
        Ellipse::new([7.4, 7.8], [2.25, 1.5], PI / 4.0),
    ]
}
pub fn ex2() -> Vec<Ellipse> {
    vec![
        Ellipse::circle([1.8, 1.4], 1.0),
        Ellipse::circle([2.8, 3.8], 1.0),
        Ellipse::circle([4.6, 5.4], 1.0),
        Ellipse::new([7.6, 7.2], [1.75, 3.5], PI / 4.0),
    ]
}
pub fn ex3() -> Vec<Ellipse> {
    vec![
        Ellipse::circle([1.5, 1.2], 1.0),
        Ellipse::circle([2.1, 3.6], 1.0),
        Ellipse::circle([7.9, 6.4], 1.0),
        Ellipse::circle([8.5, 8.8], 1.0),
        Ellipse::circle([4.5, 5.5], 1.5),
    ]
}

/// Polyline feasibility: every vertex and 7 interior points of every piece have
/// `g ≥ −tol` for every ellipse. Returns the minimum `g` found.
pub fn min_g_along(path: &GeoPath, obstacles: &[Ellipse]) -> f64 {
    let mut m = f64::INFINITY;
    for w in path.points.windows(2) {
        for k in 0..8 {
            let s = k as f64 / 8.0;
            let p = [
                w[0][0] + s * (w[1][0] - w[0][0]),
                w[0][1] + s * (w[1][1] - w[0][1]),
            ];
            for e in obstacles {
                m = m.min(e.g(p));
            }
        }
    }
    if let Some(p) = path.points.last() {
        for e in obstacles {
            m = m.min(e.g(*p));
        }
    }
    m
}

/// Checks the invariants of a returned path.
pub fn check_path(path: &GeoPath, start: [f64; 2], goal: [f64; 2], obstacles: &[Ellipse]) {
    assert_eq!(path.points[0], start);
    assert_eq!(*path.points.last().unwrap(), goal);
    assert_eq!(path.sides.len(), obstacles.len());
    let mg = min_g_along(path, obstacles);
    assert!(mg >= -1e-9, "polyline enters an obstacle: min g = {mg:e}");
    let pl = path.polyline_length();
    assert!(
        (pl - path.length).abs() <= 1e-6 * path.length.max(1e-12),
        "polyline length {pl} vs length {}",
        path.length
    );
    assert!(
        pl >= path.length * (1.0 - 1e-12),
        "circumscribed polyline shorter than exact"
    );
    let ps = uavplan::geometry::polyline_sides(start, goal, obstacles, &path.points);
    assert_eq!(ps, path.sides, "edge-wise and polyline signatures differ");
}

/// Brute force over a visibility graph: vertices of each ellipse's circumscribed `n`-gon (just
/// outside, so that consecutive vertices see each other), start and goal; every mutually visible
/// pair (segment with `g > 0` for every ellipse) is an edge of weight `cost(from, to)`; dense
/// Dijkstra with lazy visibility. Its cost is that of a feasible path, hence ≥ the exact
/// optimum, and exceeds it by O((2π/n)²). Infinite when the goal is not reached.
pub fn brute_force_graph(
    (start, goal): ([f64; 2], [f64; 2]),
    obs: &[Ellipse],
    n: usize,
    cost: impl Fn([f64; 2], [f64; 2]) -> f64,
) -> f64 {
    let rho = (1.0 + 1e-9) / (PI / n as f64).cos();
    let mut pts = vec![start, goal];
    for e in obs {
        for k in 0..n {
            let p = e.point_scaled(k as f64 * std::f64::consts::TAU / n as f64, rho);
            if obs.iter().all(|o| o.g(p) > 0.0) {
                pts.push(p);
            }
        }
    }
    let free = |p: [f64; 2], q: [f64; 2]| obs.iter().all(|e| e.segment_min_g(p, q) > 0.0);
    let mut dist = vec![f64::INFINITY; pts.len()];
    let mut done = vec![false; pts.len()];
    dist[0] = 0.0;
    loop {
        let (mut v, mut best) = (usize::MAX, f64::INFINITY);
        for i in 0..pts.len() {
            if !done[i] && dist[i] < best {
                (v, best) = (i, dist[i]);
            }
        }
        if v == usize::MAX || v == 1 {
            break;
        }
        done[v] = true;
        for i in 0..pts.len() {
            let t = best + cost(pts[v], pts[i]);
            if !done[i] && t < dist[i] && free(pts[v], pts[i]) {
                dist[i] = t;
            }
        }
    }
    dist[1]
}
