//! Nondimensionalisation: a scenario in metres (2 km at 15 m/s) solves exactly like its
//! unit-scale twin.
//!
//! Lengths are measured in units of `L = |goal − start|` from the start, times in units of
//! `L / V`, so the internal problem always has `x_0 = 0`, `|x_f| = 1`, `V = 1`, `tf ≈ 1`.
//! The penalty `k / g` is dimensionless (`g` is a ratio of squared lengths) and the running
//! cost `1 + P` is per unit time, so `k` is unchanged by the scaling.

/// The map between scenario units and the internal frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Scenario coordinates of the internal origin (the start).
    pub origin: [f64; 3],
    /// Length unit `L` (scenario units).
    pub length: f64,
    /// Speed `V` (scenario units).
    pub speed: f64,
    /// Space dimension.
    pub dim: usize,
}

impl Frame {
    /// The frame of a (validated) start, goal and speed.
    pub fn new(start: &[f64], goal: &[f64], speed: f64) -> Self {
        let dim = start.len();
        let mut origin = [0.0; 3];
        origin[..dim].copy_from_slice(start);
        let length = start
            .iter()
            .zip(goal)
            .map(|(a, b)| (b - a) * (b - a))
            .sum::<f64>()
            .sqrt();
        Self {
            origin,
            length,
            speed,
            dim,
        }
    }

    /// Scenario point → internal point.
    pub fn to_internal(&self, p: &[f64]) -> [f64; 3] {
        let mut q = [0.0; 3];
        for a in 0..self.dim {
            q[a] = (p[a] - self.origin[a]) / self.length;
        }
        q
    }

    /// Internal point → scenario point.
    pub fn to_world(&self, p: &[f64]) -> Vec<f64> {
        self.to_world_point(p)[..self.dim].to_vec()
    }

    /// [`Frame::to_world`] without the allocation (components past `dim` are 0).
    pub fn to_world_point(&self, p: &[f64]) -> [f64; 3] {
        let mut w = [0.0; 3];
        for a in 0..self.dim {
            w[a] = self.origin[a] + self.length * p[a];
        }
        w
    }

    /// Internal time → scenario time (`× L / V`).
    pub fn time_to_world(&self, t: f64) -> f64 {
        t * self.length / self.speed
    }

    /// Scenario time → internal time.
    pub fn time_to_internal(&self, t: f64) -> f64 {
        t * self.speed / self.length
    }
}
