//! A warm-started BVP sequence shared by `bvp_solve.rs` (every solve converges) and
//! `benches/bvp_warm.rs` (how long it takes): the UAV use case, 20–60 solves in a row, each
//! from the previous solution.
#![allow(dead_code)]

use uavplan::bvp::{Guess, Problem, Settings};

/// The cases: (`three_d`, tolerance).
pub const CASES: [(bool, f64); 5] = [
    (false, 1e-6),
    (false, 1e-8),
    (false, 1e-10),
    (true, 1e-6),
    (true, 1e-8),
];

/// Warm-started solves in one sequence.
pub const STEPS: usize = 50;

/// A Dubins-like steering problem in normalised time `s ∈ [0, 1]` with final time `T`:
/// `x' = T cos θ`, `y' = T sin θ`, `θ' = −T λ`, `λ' = T (a sin θ − b cos θ + c sin 3θ)`,
/// `T' = 0`; `x(0) = y(0) = θ(0) = 0`, `x(1) = X`, `y(1) = Y`.
///
/// With `three_d`, two more states `z' = T w`, `w' = −T sin z / 2` with `z(0) = 0`,
/// `z(1) = 0.3` make it 7-dimensional (4 left, 3 right conditions).
pub struct Steer {
    pub target: (f64, f64),
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub three_d: bool,
}

impl Problem for Steer {
    fn dimension(&self) -> usize {
        if self.three_d {
            7
        } else {
            5
        }
    }
    fn left_bc_count(&self) -> usize {
        if self.three_d {
            4
        } else {
            3
        }
    }
    fn rhs(&self, _s: f64, y: &[f64], f: &mut [f64]) {
        let (th, lam, t) = (y[2], y[3], y[4]);
        f[0] = t * th.cos();
        f[1] = t * th.sin();
        f[2] = -t * lam;
        f[3] = t * (self.a * th.sin() - self.b * th.cos() + self.c * (3.0 * th).sin());
        f[4] = 0.0;
        if self.three_d {
            f[5] = t * y[6];
            f[6] = -0.5 * t * y[5].sin();
        }
    }
    fn jacobian(&self, _s: f64, y: &[f64], j: &mut [f64]) {
        let (th, lam, t) = (y[2], y[3], y[4]);
        let g = self.a * th.sin() - self.b * th.cos() + self.c * (3.0 * th).sin();
        let dg = self.a * th.cos() + self.b * th.sin() + 3.0 * self.c * (3.0 * th).cos();
        let n = self.dimension();
        j.fill(0.0);
        j[2] = -t * th.sin();
        j[4] = th.cos();
        j[n + 2] = t * th.cos();
        j[n + 4] = th.sin();
        j[2 * n + 3] = -t;
        j[2 * n + 4] = -lam;
        j[3 * n + 2] = t * dg;
        j[3 * n + 4] = g;
        if self.three_d {
            j[5 * n + 6] = t;
            j[5 * n + 4] = y[6];
            j[6 * n + 5] = -0.5 * t * y[5].cos();
            j[6 * n + 4] = -0.5 * y[5].sin();
        }
    }
    fn left_bc(&self, ya: &[f64], r: &mut [f64]) {
        r[..3].copy_from_slice(&ya[..3]);
        if self.three_d {
            r[3] = ya[5];
        }
    }
    fn left_bc_jacobian(&self, _ya: &[f64], j: &mut [f64]) {
        let n = self.dimension();
        j.fill(0.0);
        j[0] = 1.0;
        j[n + 1] = 1.0;
        j[2 * n + 2] = 1.0;
        if self.three_d {
            j[3 * n + 5] = 1.0;
        }
    }
    fn right_bc(&self, yb: &[f64], r: &mut [f64]) {
        r[0] = yb[0] - self.target.0;
        r[1] = yb[1] - self.target.1;
        if self.three_d {
            r[2] = yb[5] - 0.3;
        }
    }
    fn right_bc_jacobian(&self, _yb: &[f64], j: &mut [f64]) {
        let n = self.dimension();
        j.fill(0.0);
        j[0] = 1.0;
        j[n + 1] = 1.0;
        if self.three_d {
            j[2 * n + 5] = 1.0;
        }
    }
}

impl Steer {
    /// The first problem of a sequence.
    pub fn new(three_d: bool) -> Self {
        Steer {
            target: (3.0, 2.0),
            a: 0.3,
            b: 0.2,
            c: 0.4,
            three_d,
        }
    }

    /// Move to step `k` (0-based) of the sequence: the target and the drift shift a little.
    pub fn step(&mut self, k: usize) {
        self.target.1 = 2.0 + 0.02 * (k + 1) as f64;
        self.c = 0.4 + 0.004 * (k + 1) as f64;
    }

    /// The cold-start guess: a straight line on 21 points, `T = 3.6`.
    pub fn cold_guess(&self) -> Guess {
        let three_d = self.three_d;
        let mesh: Vec<f64> = (0..=20).map(|i| i as f64 / 20.0).collect();
        Guess::from_fn(self.dimension(), mesh, |s, y| {
            y.fill(0.0);
            y[0] = 3.0 * s;
            y[1] = 2.0 * s;
            y[4] = 3.6;
            if three_d {
                y[5] = 0.3 * s;
            }
        })
    }
}

/// The solver settings of a case.
pub fn settings(tolerance: f64) -> Settings {
    Settings {
        tolerance,
        ..Settings::default()
    }
}
