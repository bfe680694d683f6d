//! The UAV model: obstacles and the optimal-control problem of the paper as a BVP.
//!
//! * [`frame`] — nondimensionalisation;
//! * [`obstacle`] — obstacles as quadrics `q(p) = (p − c)ᵀ M (p − c)`;
//! * [`ocp`] — the Hamiltonian BVP (eqs. 10–12) with analytic Jacobians;
//! * [`layout`] — where position, costate and `tf` sit in the BVP's state;
//! * [`Model`] — a scenario turned into internal quantities, with the paper's remedy for an
//!   obstacle centre on the initial straight line, and the initial guess.
pub mod clearance;
pub mod frame;
pub mod layout;
pub mod obstacle;
pub mod ocp;
pub mod resolution;
pub mod wind;

use crate::bvp::{Guess, Solution};
use frame::Frame;
use layout::StateLayout;
use obstacle::Quadric;
use wind::WindField;

/// An obstacle that was moved off the initial straight line (section 3.3's remedy).
#[derive(Clone, Debug, PartialEq)]
pub struct Adjustment {
    /// Input index.
    pub obstacle: usize,
    /// Centre shift, scenario units.
    pub shift: Vec<f64>,
    /// Factor applied to every semi-axis (> 1, so the new obstacle contains the original).
    pub enlargement: f64,
}

/// A validated scenario in the internal frame.
#[derive(Clone, Debug)]
pub struct Model {
    /// Scenario units ↔ the nondimensional internal frame.
    pub frame: Frame,
    /// Space dimension, 2 or 3.
    pub d: usize,
    /// Start, internal frame (the origin).
    pub x0: [f64; 3],
    /// Goal, internal frame (at distance 1).
    pub xf: [f64; 3],
    /// The obstacles the continuation grows (after the remedy), input order.
    pub obstacles: Vec<Quadric>,
    /// The obstacles as given (internal frame), for the final clearance check.
    pub original: Vec<Quadric>,
    /// Obstacles moved off the initial straight line.
    pub adjustments: Vec<Adjustment>,
    /// The wind, internal frame (`None`: still air). Set after [`Model::new`], from the
    /// frame: `model.wind = spec.field(&model.frame)`.
    pub wind: Option<WindField>,
}

impl Model {
    /// Build from validated scenario data (the obstacles in scenario units). `center_offset` is the metric distance (in units of
    /// the obstacle's own axes) below which an obstacle centre counts as lying on the initial
    /// straight line.
    pub fn new(
        start: &[f64],
        goal: &[f64],
        speed: f64,
        obstacles: &[Quadric],
        center_offset: f64,
    ) -> Self {
        let frame = Frame::new(start, goal, speed);
        let d = frame.dim;
        let x0 = frame.to_internal(start);
        let xf = frame.to_internal(goal);
        let original: Vec<Quadric> = obstacles
            .iter()
            .map(|o| o.in_frame(&frame.origin[..d], frame.length))
            .collect();
        let mut obstacles = original.clone();
        let mut adjustments = Vec::new();
        for (i, ob) in obstacles.iter_mut().enumerate() {
            if let Some((moved, shift, factor)) = move_off_line(ob, &x0, &xf, center_offset) {
                adjustments.push(Adjustment {
                    obstacle: i,
                    shift: shift[..d].iter().map(|s| s * frame.length).collect(),
                    enlargement: factor,
                });
                *ob = moved;
            }
        }
        Self {
            frame,
            d,
            x0,
            xf,
            obstacles,
            original,
            adjustments,
            wind: None,
        }
    }

    /// The final time `tf` of a solution of this model's BVP: its last (constant) component.
    pub fn tf(sol: &Solution) -> f64 {
        StateLayout::of_len(sol.n).tf(&sol.values)
    }

    /// The layout of this model's BVP state.
    pub fn layout(&self) -> StateLayout {
        StateLayout::new(self.d)
    }

    /// Dimension of the BVP, `2d + 1`.
    pub fn n(&self) -> usize {
        self.layout().n()
    }

    /// The straight line from start to goal at unit speed: `x = x_0 + s (x_f − x_0)`,
    /// `λ = −(x_f − x_0) / |x_f − x_0|` (so `H = 0` without obstacles), `tf = |x_f − x_0| = 1`,
    /// on `points` uniform mesh points.
    ///
    /// In a wind, the same line flown at the ground speed of each point: the mesh uniform in
    /// time, `tf` the line's time at those ground speeds, the heading the one that holds the
    /// line, `λ = −û / (1 + û·w)` (so `H = 0` without obstacles).
    pub fn straight_line_guess(&self, points: usize) -> Guess {
        if let Some(wind) = &self.wind {
            return self.straight_line_guess_in(wind, points);
        }
        let l = self.layout();
        let mesh: Vec<f64> = (0..points)
            .map(|j| j as f64 / (points - 1) as f64)
            .collect();
        let (x0, xf) = (self.x0, self.xf);
        Guess::from_fn(l.n(), mesh, |s, y| {
            for (a, x) in l.pos_mut(y).iter_mut().enumerate() {
                *x = x0[a] + s * (xf[a] - x0[a]);
            }
            for (a, lam) in l.costate_mut(y).iter_mut().enumerate() {
                *lam = -(xf[a] - x0[a]);
            }
            l.set_tf(y, 1.0);
        })
    }

    /// [`Model::straight_line_guess`] in `wind`.
    fn straight_line_guess_in(&self, wind: &WindField, points: usize) -> Guess {
        let l = self.layout();
        let (x0, xf) = (self.x0, self.xf);
        let mut e = [0.0; 3];
        for a in 0..self.d {
            e[a] = xf[a] - x0[a];
        }
        let at = |r: f64| [0, 1, 2].map(|a| x0[a] + r * e[a]);
        // Time along the line: Simpson's rule on 1 / ground speed, 8 panels per guess interval.
        let panels = 8 * (points - 1);
        let pace = |r: f64| 1.0 / wind.track(&at(r), &e).0;
        let mut times = vec![0.0; points];
        let h = 1.0 / panels as f64;
        for j in 1..points {
            let mut t = 0.0;
            for k in (j - 1) * 8..j * 8 {
                let r = k as f64 * h;
                t += h / 6.0 * (pace(r) + 4.0 * pace(r + 0.5 * h) + pace(r + h));
            }
            times[j] = times[j - 1] + t;
        }
        let tf = times[points - 1];
        let mesh: Vec<f64> = times.iter().map(|t| t / tf).collect();
        let mut j = 0;
        Guess::from_fn(l.n(), mesh, |_, y| {
            let r = j as f64 / (points - 1) as f64;
            j += 1;
            let p = at(r);
            let (_, u) = wind.track(&p, &e);
            let w = wind.velocity(&p);
            let mu = 1.0 / (1.0 + (0..self.d).map(|a| u[a] * w[a]).sum::<f64>());
            l.pos_mut(y).copy_from_slice(&p[..self.d]);
            for (a, lam) in l.costate_mut(y).iter_mut().enumerate() {
                *lam = -mu * u[a];
            }
            l.set_tf(y, tf);
        })
    }
}

/// The paper's remedy (section 3.3): an obstacle whose centre lies on, or metrically within
/// `offset` of, the initial straight line is moved orthogonally to the line until its centre is
/// `offset` away (in units of its own axes), and enlarged by `1 + |shift|_M` so that it contains
/// the original (in the metric where the obstacle is the unit ball, a unit ball shifted by `ρ`
/// lies in the concentric ball of radius `1 + ρ`). Returns `None` when no move is needed.
fn move_off_line(
    ob: &Quadric,
    x0: &[f64; 3],
    xf: &[f64; 3],
    offset: f64,
) -> Option<(Quadric, [f64; 3], f64)> {
    let d = ob.dim;
    if offset <= 0.0 {
        return None;
    }
    let (rho, closest) = ob.segment_metric_distance(&x0[..d], &xf[..d]);
    if rho >= offset {
        return None;
    }
    let dir = away_from_line(ob, x0, xf, &closest);
    // Grow the shift until the enlarged obstacle's centre is `offset` from the line in its own
    // metric (monotone in the shift: bisection on the Euclidean shift length).
    let unit = ob.metric_length(&dir);
    let trial = |t: f64| {
        let shift = [dir[0] * t, dir[1] * t, dir[2] * t];
        let factor = 1.0 + unit * t;
        let q = ob.moved_and_scaled(&shift, factor);
        (
            q.segment_metric_distance(&x0[..d], &xf[..d]).0,
            q,
            shift,
            factor,
        )
    };
    let (mut lo, mut hi) = (0.0, 1.0 / unit);
    while trial(hi).0 < offset {
        hi *= 2.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if trial(mid).0 < offset {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (_, q, shift, factor) = trial(hi);
    Some((q, shift, factor))
}

/// The unit direction (Euclidean) in which [`move_off_line`] moves `ob`: from `closest`, the
/// point of the line nearest its centre, towards the centre, orthogonal to the line (and
/// horizontal for a cylinder); the left normal when the centre is on the line.
fn away_from_line(ob: &Quadric, x0: &[f64; 3], xf: &[f64; 3], closest: &[f64]) -> [f64; 3] {
    let d = ob.dim;
    let mut dir = [0.0; 3];
    let mut line = [0.0; 3];
    for a in 0..d {
        line[a] = xf[a] - x0[a];
    }
    let ll = line.iter().map(|v| v * v).sum::<f64>().sqrt();
    for v in line.iter_mut() {
        *v /= ll;
    }
    for a in 0..d {
        dir[a] = ob.center[a] - closest[a];
    }
    // Remove any component along the line, and for cylinders any vertical component.
    let along: f64 = (0..d).map(|a| dir[a] * line[a]).sum();
    for a in 0..d {
        dir[a] -= along * line[a];
    }
    if ob.cylinder {
        dir[2] = 0.0;
    }
    let mut len = dir.iter().map(|v| v * v).sum::<f64>().sqrt();
    if len < 1e-12 {
        // Centre exactly on the line: pick the left normal in the xy-plane (or, for a vertical
        // line, the x direction).
        dir = [-line[1], line[0], 0.0];
        len = dir.iter().map(|v| v * v).sum::<f64>().sqrt();
        if len < 1e-12 {
            dir = [1.0, 0.0, 0.0];
            len = 1.0;
        }
    }
    for v in dir.iter_mut() {
        *v /= len;
    }
    dir
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn model(sc: &Scenario, offset: f64) -> Model {
        Model::new(&sc.start, &sc.goal, sc.speed, &sc.quadrics(), offset)
    }

    #[test]
    fn centred_obstacle_is_moved_and_contains_the_original() {
        let sc = Scenario::from_json(
            r#"{"start":[0,0],"goal":[10,0],"speed":2,
                "obstacles":[{"type":"ellipse","center":[5,0],"semi_axes":[2,1],"rotation":0.3}]}"#,
        )
        .unwrap();
        let m = model(&sc, 0.05);
        assert_eq!(m.adjustments.len(), 1);
        let (moved, orig) = (&m.obstacles[0], &m.original[0]);
        let (rho, _) = moved.segment_metric_distance(&m.x0[..2], &m.xf[..2]);
        assert!((rho - 0.05).abs() < 1e-9, "rho = {rho}");
        // Every boundary point of the original is inside (or on) the moved one.
        for k in 0..720 {
            let t = k as f64 * std::f64::consts::PI / 360.0;
            let (u, v) = (orig.semi_axes[0] * t.cos(), orig.semi_axes[1] * t.sin());
            let (c, s) = (orig.rotation.cos(), orig.rotation.sin());
            let p = [
                orig.center[0] + c * u - s * v,
                orig.center[1] + s * u + c * v,
            ];
            assert!(moved.g(&p) <= 1e-12, "boundary point {p:?} outside");
        }
    }

    #[test]
    fn paper_examples_are_not_moved() {
        for ex in ["ex1", "ex2", "ex3", "ex4"] {
            let text = std::fs::read_to_string(format!(
                "{}/scenarios/{ex}.json",
                env!("CARGO_MANIFEST_DIR")
            ))
            .unwrap();
            let sc = Scenario::from_json(&text).unwrap();
            let m = model(&sc, 0.05);
            assert!(m.adjustments.is_empty(), "{ex}: {:?}", m.adjustments);
        }
    }
}
