//! An independent direct transcription of the minimum-time problem in a wind (issue 22, item 7),
//! to compare `global` against in gridded fields. It shares nothing with the planner but the
//! problem: the scenario's ellipses and the library's wind interpolant (`WindField`).
//!
//! Internal frame (`V = 1`, lengths in `|goal − start|`). Nodes `x_0 = start, …, x_N = goal`,
//! one heading `θ_k` and one step `h_k` per interval, midpoint collocation
//! `x_{k+1} − x_k = h_k ((cos θ_k, sin θ_k) + w((x_k + x_{k+1}) / 2))`, `tf = Σ h_k`, and
//! `g_i ≥ 0` at every node and every midpoint. The heading and the step of an interval are
//! eliminated in closed form (the wind triangle: `|Δx / h − w| = 1`), leaving the free nodes
//! as unknowns. The objective is `Σ h_k + c Σ h_k²`: for a given route the second sum is least
//! with equal steps, where the objective is `tf + c tf² / N`, increasing in `tf`, so its
//! minimiser is the minimum-time one with (near) equal steps, the uniform mesh of the
//! textbook transcription. Solver: an augmented Lagrangian (PHR) for the obstacle
//! constraints, its inner problems by Newton's method (the Hessian is block tridiagonal: the
//! interval times' second derivatives by central differences of their analytic gradients,
//! banded Cholesky, Levenberg shift, Armijo backtracking). Started from the straight line
//! and from bent lines on both sides (never from the planner's answer); the best feasible
//! answer wins.
#![allow(dead_code, clippy::needless_range_loop)]

use uavplan::model::frame::Frame;
use uavplan::model::wind::WindField;
use uavplan::scenario::{ObstacleSpec, Scenario};

/// An ellipse in the internal frame: `g = (u/a)² + (v/b)² − 1` in its rotated axes.
#[derive(Clone, Copy, Debug)]
pub struct Ellipse {
    pub center: [f64; 2],
    pub axes: [f64; 2],
    pub rotation: f64,
    /// `(sin, cos)` of the rotation.
    pub sin_cos: (f64, f64),
}

impl Ellipse {
    /// `g`, its gradient and its (constant) Hessian at `p`.
    fn eval(&self, p: [f64; 2]) -> (f64, [f64; 2], [[f64; 2]; 2]) {
        let (s, c) = self.sin_cos;
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
        let (ia, ib) = (
            1.0 / (self.axes[0] * self.axes[0]),
            1.0 / (self.axes[1] * self.axes[1]),
        );
        let g = u * u * ia + v * v * ib - 1.0;
        let grad = [
            2.0 * (u * ia * c - v * ib * s),
            2.0 * (u * ia * s + v * ib * c),
        ];
        let hxy = 2.0 * (ia - ib) * c * s;
        let hess = [
            [2.0 * (ia * c * c + ib * s * s), hxy],
            [hxy, 2.0 * (ia * s * s + ib * c * c)],
        ];
        (g, grad, hess)
    }

    /// `g` at `p`.
    pub fn g(&self, p: [f64; 2]) -> f64 {
        self.eval(p).0
    }
}

/// A planar problem in the internal frame (`V = 1`).
pub struct Problem {
    pub frame: Frame,
    pub start: [f64; 2],
    pub goal: [f64; 2],
    pub obstacles: Vec<Ellipse>,
    pub wind: Option<WindField>,
}

impl Problem {
    /// The problem of a 2D scenario of ellipses, with the library's wind interpolant.
    pub fn of(sc: &Scenario) -> Self {
        let frame = Frame::new(&sc.start, &sc.goal, sc.speed);
        let two = |p: [f64; 3]| [p[0], p[1]];
        let obstacles = sc
            .obstacles
            .iter()
            .map(|o| match o {
                ObstacleSpec::Ellipse {
                    center,
                    semi_axes,
                    rotation,
                } => Ellipse {
                    center: two(frame.to_internal(center)),
                    axes: [semi_axes[0] / frame.length, semi_axes[1] / frame.length],
                    rotation: *rotation,
                    sin_cos: rotation.sin_cos(),
                },
                other => panic!("the direct transcription is planar, not {}", other.kind()),
            })
            .collect();
        let wind = sc.wind.as_ref().and_then(|w| w.field(&frame));
        Self {
            start: two(frame.to_internal(&sc.start)),
            goal: two(frame.to_internal(&sc.goal)),
            frame,
            obstacles,
            wind,
        }
    }

    /// The wind and its Jacobian `jac[c][a] = ∂w_c/∂x_a` at `p`.
    fn wind_at(&self, p: [f64; 2]) -> ([f64; 2], [[f64; 2]; 2]) {
        match &self.wind {
            None => ([0.0; 2], [[0.0; 2]; 2]),
            Some(w) => {
                let s = w.sample(&[p[0], p[1], 0.0]);
                (
                    [s.w[0], s.w[1]],
                    [[s.jac[0][0], s.jac[0][1]], [s.jac[1][0], s.jac[1][1]]],
                )
            }
        }
    }

    /// The step of the interval `a → b` (wind at its midpoint) and its gradient with respect
    /// to `(a, b)`; `None` where it is undefined (a zero interval, a non-finite value).
    fn step(&self, a: [f64; 2], b: [f64; 2]) -> Option<(f64, [f64; 4])> {
        let d = [b[0] - a[0], b[1] - a[1]];
        let (w, jac) = self.wind_at([0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]);
        let dd = d[0] * d[0] + d[1] * d[1];
        let dw = d[0] * w[0] + d[1] * w[1];
        let disc = dw * dw + (1.0 - w[0] * w[0] - w[1] * w[1]) * dd;
        if dd <= 0.0 || disc.is_nan() || disc <= 0.0 {
            return None;
        }
        let root = disc.sqrt();
        let h = dd / (dw + root);
        // F(h, d, w) = (1 − |w|²)h² + 2(d·w)h − |d|² = 0: ∂h/∂d = e, ∂h/∂w = −h e.
        let e = [(d[0] - w[0] * h) / root, (d[1] - w[1] * h) / root];
        let jt = [
            -0.5 * h * (jac[0][0] * e[0] + jac[1][0] * e[1]),
            -0.5 * h * (jac[0][1] * e[0] + jac[1][1] * e[1]),
        ];
        let grad = [-e[0] + jt[0], -e[1] + jt[1], e[0] + jt[0], e[1] + jt[1]];
        (h.is_finite() && h > 0.0).then_some((h, grad))
    }
}

/// A direct solution: the nodes, and per interval the heading (air-relative) and the step.
#[derive(Clone, Debug)]
pub struct DirectSolution {
    pub nodes: Vec<[f64; 2]>,
    pub headings: Vec<f64>,
    pub steps: Vec<f64>,
    /// `Σ steps` (internal time).
    pub tf: f64,
    /// The least `g` over every node and midpoint.
    pub min_g: f64,
}

/// The augmented Lagrangian of the obstacle constraints at a point: the multipliers, their
/// penalty, and the objective's regularisation weight.
struct Lagrangian<'a> {
    problem: &'a Problem,
    n: usize,
    /// Per node (index `k`, 1..N−1 used) then per midpoint (index `N + k`): one per obstacle.
    mu: Vec<Vec<f64>>,
    rho: f64,
    c: f64,
}

/// A symmetric band matrix (half bandwidth 3) and a vector.
struct Band {
    diag: Vec<[f64; 4]>,
}

impl Band {
    fn new(n: usize) -> Self {
        Self {
            diag: vec![[0.0; 4]; n],
        }
    }
    /// `H[i][j] += v` for `|i − j| ≤ 3` (the lower triangle is kept).
    fn add(&mut self, i: usize, j: usize, v: f64) {
        if i >= j {
            self.diag[i][i - j] += v;
        }
    }
    /// Solve `(H + shift I) x = b` by banded Cholesky (`None` if not positive definite).
    fn solve(&self, shift: f64, b: &[f64]) -> Option<Vec<f64>> {
        let n = self.diag.len();
        let mut l = vec![[0.0f64; 4]; n];
        for i in 0..n {
            for back in (0..=3.min(i)).rev() {
                let j = i - back;
                let mut s = self.diag[i][back] + if back == 0 { shift } else { 0.0 };
                for k in i.saturating_sub(3)..j {
                    s -= l[i][i - k] * l[j][j - k];
                }
                if back == 0 {
                    if s.is_nan() || s <= 0.0 {
                        return None;
                    }
                    l[i][0] = s.sqrt();
                } else {
                    l[i][back] = s / l[j][0];
                }
            }
        }
        let mut y = b.to_vec();
        for i in 0..n {
            for k in i.saturating_sub(3)..i {
                y[i] -= l[i][i - k] * y[k];
            }
            y[i] /= l[i][0];
        }
        for i in (0..n).rev() {
            for k in i + 1..(i + 4).min(n) {
                y[i] -= l[k][k - i] * y[k];
            }
            y[i] /= l[i][0];
        }
        Some(y)
    }
}

impl Lagrangian<'_> {
    fn node(&self, z: &[f64], k: usize) -> [f64; 2] {
        if k == 0 {
            self.problem.start
        } else if k == self.n {
            self.problem.goal
        } else {
            [z[2 * (k - 1)], z[2 * (k - 1) + 1]]
        }
    }

    /// The penalty terms of the obstacles at `p` with multipliers `mu`: value, gradient,
    /// Hessian.
    fn penalty(&self, p: [f64; 2], mu: &[f64]) -> (f64, [f64; 2], [[f64; 2]; 2]) {
        let (mut f, mut g, mut h) = (0.0, [0.0; 2], [[0.0; 2]; 2]);
        for (o, &m) in self.problem.obstacles.iter().zip(mu) {
            let (gi, dg, d2g) = o.eval(p);
            let r = m - self.rho * gi;
            if r > 0.0 {
                f += (r * r - m * m) / (2.0 * self.rho);
                for a in 0..2 {
                    g[a] -= r * dg[a];
                    for b in 0..2 {
                        h[a][b] += self.rho * dg[a] * dg[b] - r * d2g[a][b];
                    }
                }
            } else {
                f -= m * m / (2.0 * self.rho);
            }
        }
        (f, g, h)
    }

    /// The objective; with `grad`, also its gradient and Hessian. `None` where undefined.
    fn eval(&self, z: &[f64], grad: Option<(&mut [f64], &mut Band)>) -> Option<f64> {
        let n = self.n;
        let mut f = 0.0;
        let mut out = grad;
        if let Some((g, h)) = out.as_mut() {
            g.fill(0.0);
            h.diag.iter_mut().for_each(|r| *r = [0.0; 4]);
        }
        for k in 0..n {
            let (a, b) = (self.node(z, k), self.node(z, k + 1));
            let (t, dt) = self.problem.step(a, b)?;
            let m = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
            let (pf, pg, ph) = self.penalty(m, &self.mu[n + k]);
            f += t + self.c * t * t + pf;
            if k > 0 {
                let (qf, _, _) = self.penalty(a, &self.mu[k]);
                f += qf;
            }
            let Some((g, h)) = out.as_mut() else {
                continue;
            };
            // local gradient and Hessian over (a, b)
            let w = 1.0 + 2.0 * self.c * t;
            let mut lg = [0.0; 4];
            let mut lh = [[0.0; 4]; 4];
            for i in 0..4 {
                lg[i] = w * dt[i] + 0.5 * pg[i % 2];
            }
            let x = [a[0], a[1], b[0], b[1]];
            for j in 0..4 {
                let delta = 1e-7;
                let (mut xp, mut xm) = (x, x);
                xp[j] += delta;
                xm[j] -= delta;
                let (_, gp) = self.problem.step([xp[0], xp[1]], [xp[2], xp[3]])?;
                let (_, gm) = self.problem.step([xm[0], xm[1]], [xm[2], xm[3]])?;
                for i in 0..4 {
                    let d2 = (gp[i] - gm[i]) / (2.0 * delta);
                    lh[i][j] += 0.5 * w * d2;
                    lh[j][i] += 0.5 * w * d2;
                    lh[i][j] += 2.0 * self.c * dt[i] * dt[j];
                    lh[i][j] += 0.25 * ph[i % 2][j % 2];
                }
            }
            if k > 0 {
                let (_, qg, qh) = self.penalty(a, &self.mu[k]);
                for i in 0..2 {
                    lg[i] += qg[i];
                    for j in 0..2 {
                        lh[i][j] += qh[i][j];
                    }
                }
            }
            // scatter: local index i → node k + i/2, coordinate i%2
            let var = |i: usize| {
                let node = k + i / 2;
                (node >= 1 && node < n).then(|| 2 * (node - 1) + i % 2)
            };
            for i in 0..4 {
                let Some(vi) = var(i) else { continue };
                g[vi] += lg[i];
                for j in 0..4 {
                    if let Some(vj) = var(j) {
                        h.add(vi, vj, lh[i][j]);
                    }
                }
            }
        }
        f.is_finite().then_some(f)
    }

    /// Newton's method on the objective from `z`: whether the gradient fell below `tol`.
    fn minimise(&self, z: &mut [f64], tol: f64) -> bool {
        let m = z.len();
        let (mut g, mut h) = (vec![0.0; m], Band::new(m));
        let mut shift = 1e-10;
        for _ in 0..300 {
            let Some(f) = self.eval(z, Some((&mut g, &mut h))) else {
                return false;
            };
            if g.iter().fold(0.0f64, |a, v| a.max(v.abs())) < tol {
                return true;
            }
            let rhs: Vec<f64> = g.iter().map(|v| -v).collect();
            let p = loop {
                match h.solve(shift, &rhs) {
                    Some(p) => break p,
                    None => shift = (shift * 10.0).max(1e-8),
                }
                if shift > 1e12 {
                    return false;
                }
            };
            let slope: f64 = g.iter().zip(&p).map(|(a, b)| a * b).sum();
            let mut t = 1.0;
            let mut moved = false;
            for _ in 0..50 {
                let trial: Vec<f64> = z.iter().zip(&p).map(|(a, b)| a + t * b).collect();
                if self
                    .eval(&trial, None)
                    .is_some_and(|ft| ft <= f + 1e-4 * t * slope)
                {
                    z.copy_from_slice(&trial);
                    moved = true;
                    break;
                }
                t *= 0.5;
            }
            if !moved {
                shift = (shift * 100.0).max(1e-6);
                continue;
            }
            shift = (shift / 10.0).max(1e-12);
            if t * p.iter().fold(0.0f64, |a, v| a.max(v.abs())) < 1e-15 {
                return g.iter().fold(0.0f64, |a, v| a.max(v.abs())) < 1e3 * tol;
            }
        }
        false
    }

    /// The constraint values at every node (`k`, 1..N−1) and midpoint (`N + k`).
    fn constraints(&self, z: &[f64]) -> Vec<Vec<f64>> {
        let n = self.n;
        let obs = &self.problem.obstacles;
        (0..2 * n)
            .map(|j| {
                let p = if j < n {
                    self.node(z, j)
                } else {
                    let (a, b) = (self.node(z, j - n), self.node(z, j - n + 1));
                    [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]
                };
                if j == 0 {
                    return vec![f64::INFINITY; obs.len()];
                }
                obs.iter().map(|o| o.g(p)).collect()
            })
            .collect()
    }
}

/// The direct solution from the interior nodes `z`, if it converges to a feasible point.
fn solve_from(problem: &Problem, n: usize, mut z: Vec<f64>) -> Option<DirectSolution> {
    let p = problem.obstacles.len();
    let t0 = {
        let d = [
            problem.goal[0] - problem.start[0],
            problem.goal[1] - problem.start[1],
        ];
        d[0].hypot(d[1])
    };
    let mut al = Lagrangian {
        problem,
        n,
        mu: vec![vec![0.0; p]; 2 * n],
        rho: 10.0,
        c: 2.0 * n as f64 / t0,
    };
    let (mut last_viol, mut last_tf) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..40 {
        al.minimise(&mut z, 1e-10);
        let g = al.constraints(&z);
        let viol = g.iter().flatten().fold(0.0f64, |a, &v| a.max(-v));
        for (mu, gs) in al.mu.iter_mut().zip(&g) {
            for (m, &gi) in mu.iter_mut().zip(gs) {
                if gi.is_finite() {
                    *m = (*m - al.rho * gi).max(0.0);
                }
            }
        }
        let tf = finish(problem, n, &z)?.tf;
        // Feasible, and the time settled (the multipliers with it).
        if viol <= 1e-9 && (tf - last_tf).abs() <= 1e-10 * tf {
            return finish(problem, n, &z);
        }
        if viol > 1e-9 && viol > 0.25 * last_viol {
            al.rho = (al.rho * 10.0).min(1e9);
        }
        (last_viol, last_tf) = (viol, tf);
    }
    None
}

/// The solution's headings, steps and clearance from its nodes.
fn finish(problem: &Problem, n: usize, z: &[f64]) -> Option<DirectSolution> {
    let mut nodes = vec![problem.start];
    nodes.extend(z.chunks(2).map(|c| [c[0], c[1]]));
    nodes.push(problem.goal);
    debug_assert_eq!(nodes.len(), n + 1);
    let (mut headings, mut steps, mut min_g) = (Vec::new(), Vec::new(), f64::INFINITY);
    for w in nodes.windows(2) {
        let (h, _) = problem.step(w[0], w[1])?;
        let m = [0.5 * (w[0][0] + w[1][0]), 0.5 * (w[0][1] + w[1][1])];
        let (wind, _) = problem.wind_at(m);
        let u = [
            (w[1][0] - w[0][0]) / h - wind[0],
            (w[1][1] - w[0][1]) / h - wind[1],
        ];
        headings.push(u[1].atan2(u[0]));
        steps.push(h);
        for o in &problem.obstacles {
            min_g = min_g.min(o.g(m)).min(o.g(w[1]));
        }
    }
    Some(DirectSolution {
        tf: steps.iter().sum(),
        nodes,
        headings,
        steps,
        min_g,
    })
}

/// A lateral offset (in units of the distance) along the straight line, `t ∈ [0, 1]`.
type Shape = Box<dyn Fn(f64) -> f64>;

/// The starting routes of [`solve`]: the straight line, arcs bowed to either side by 10, 25
/// and 45 % of the distance, and S-bends of ±20 %.
fn few_starts() -> Vec<Shape> {
    let mut shapes: Vec<Shape> = vec![Box::new(|_| 0.0)];
    for a in [0.1, -0.1, 0.25, -0.25, 0.45, -0.45] {
        shapes.push(Box::new(move |t| 4.0 * a * t * (1.0 - t)));
    }
    for a in [0.2, -0.2] {
        shapes.push(Box::new(move |t| a * (std::f64::consts::TAU * t).sin()));
    }
    shapes
}

/// The starting routes of [`solve_wide`]: those of [`solve`], arcs of ±5, 15, 35 and 60 %,
/// S-bends of ±10 and ±35 %, and arcs of ±20 and ±40 % with their peak early or late.
fn many_starts() -> Vec<Shape> {
    let mut shapes = few_starts();
    for a in [0.05, 0.15, 0.35, 0.6] {
        for a in [a, -a] {
            shapes.push(Box::new(move |t| 4.0 * a * t * (1.0 - t)));
        }
    }
    for a in [0.1, -0.1, 0.35, -0.35] {
        shapes.push(Box::new(move |t| a * (std::f64::consts::TAU * t).sin()));
    }
    for a in [0.2, -0.2, 0.4, -0.4] {
        // 27/4 t(1 − t)² peaks at t = 1/3 with 1; mirrored, at t = 2/3
        shapes.push(Box::new(move |t| 6.75 * a * t * (1.0 - t) * (1.0 - t)));
        shapes.push(Box::new(move |t| 6.75 * a * t * t * (1.0 - t)));
    }
    shapes
}

/// The best direct solution with `n` intervals over the starting routes of [`few_starts`]
/// that converges to a feasible point and whose headings, flown by RK4, stay on its nodes
/// (within 1e-4 of the distance) and clear of the obstacles but for shallow corners
/// (`g > −1e-2`); `None` if none does.
pub fn solve(problem: &Problem, n: usize) -> Option<DirectSolution> {
    best_of(problem, n, few_starts())
}

/// [`solve`] over the 29 starting routes of [`many_starts`] (slower, a stronger reference).
pub fn solve_wide(problem: &Problem, n: usize) -> Option<DirectSolution> {
    best_of(problem, n, many_starts())
}

fn best_of(problem: &Problem, n: usize, shapes: Vec<Shape>) -> Option<DirectSolution> {
    let (s, g) = (problem.start, problem.goal);
    let d = [g[0] - s[0], g[1] - s[1]];
    let normal = [-d[1], d[0]];
    shapes
        .iter()
        .filter_map(|shape| {
            let z: Vec<f64> = (1..n)
                .flat_map(|k| {
                    let t = k as f64 / n as f64;
                    let off = shape(t);
                    [
                        s[0] + t * d[0] + off * normal[0],
                        s[1] + t * d[1] + off * normal[1],
                    ]
                })
                .collect();
            solve_from(problem, n, z).filter(|sol| {
                let f = resimulate(problem, sol, 8);
                f.drift < 1e-4 && f.min_g > -1e-2
            })
        })
        .min_by(|a, b| a.tf.total_cmp(&b.tf))
}

/// The solution's headings flown by RK4 through the wind.
#[derive(Clone, Copy, Debug)]
pub struct Flown {
    /// The largest distance between the flown position and the node at the end of an interval.
    pub drift: f64,
    /// The distance from the goal at the end.
    pub miss: f64,
    /// The least `g` over every RK4 point (constraints hold at nodes and midpoints only, so
    /// the flown path may cut into an obstacle by `O(h²)` between them).
    pub min_g: f64,
}

/// Fly the solution's headings for its steps through the wind by RK4 (`sub` steps per
/// interval).
pub fn resimulate(problem: &Problem, sol: &DirectSolution, sub: usize) -> Flown {
    let wind = |p: [f64; 2]| problem.wind_at(p).0;
    let mut x = problem.start;
    let (mut min_g, mut drift) = (f64::INFINITY, 0.0f64);
    for (k, (&theta, &h)) in sol.headings.iter().zip(&sol.steps).enumerate() {
        let u = [theta.cos(), theta.sin()];
        let f = |p: [f64; 2]| {
            let w = wind(p);
            [u[0] + w[0], u[1] + w[1]]
        };
        let dt = h / sub as f64;
        for _ in 0..sub {
            let k1 = f(x);
            let k2 = f([x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1]]);
            let k3 = f([x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1]]);
            let k4 = f([x[0] + dt * k3[0], x[1] + dt * k3[1]]);
            for a in 0..2 {
                x[a] += dt / 6.0 * (k1[a] + 2.0 * k2[a] + 2.0 * k3[a] + k4[a]);
            }
            for o in &problem.obstacles {
                min_g = min_g.min(o.g(x));
            }
        }
        let node = sol.nodes[k + 1];
        drift = drift.max((x[0] - node[0]).hypot(x[1] - node[1]));
    }
    Flown {
        drift,
        miss: (x[0] - problem.goal[0]).hypot(x[1] - problem.goal[1]),
        min_g,
    }
}
