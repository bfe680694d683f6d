//! Mesh points around obstacles the path passes near: an obstacle narrower than the mesh
//! spacing is invisible to the collocation (its penalty is evaluated only at mesh points and
//! midpoints), so the path can cross it unseen. Before each solve the guess's mesh gets points
//! clustered at the closest approach to every such obstacle whose scale (its smallest semi-axis
//! times the passing distance in radii) is below half the length of the chord there.
use super::obstacle::Quadric;
use super::Model;
use crate::bvp::Solution;

/// An obstacle grown to `q ≤ σ` is near the path when `q ≤ NEAR_Q σ` on it (within `√NEAR_Q`
/// of its radii).
const NEAR_Q: f64 = 100.0;
/// Points at the finest spacing on each side of the closest approach.
const FINE_POINTS: usize = 4;

impl Model {
    /// The mesh of `sol` with points added around each obstacle that the path passes near and
    /// whose size is below the local mesh spacing; `None` when no point is needed (then every
    /// mesh stays as the paper's continuation makes it).
    ///
    /// `sigma[i]` is obstacle `i`'s current size `q ≤ σ_i` (`None`: absent from the problem).
    pub fn resolving_mesh(&self, sol: &Solution, sigma: &[Option<f64>]) -> Option<Vec<f64>> {
        let mut extra = Vec::new();
        for (q, s) in self.obstacles.iter().zip(sigma) {
            if let Some(s) = s.filter(|&s| s > 0.0) {
                self.points_near(q, s, sol, &mut extra);
            }
        }
        if extra.is_empty() {
            return None;
        }
        extra.extend_from_slice(&sol.mesh);
        extra.sort_by(f64::total_cmp);
        let (a, b) = (sol.mesh[0], sol.mesh[sol.mesh.len() - 1]);
        let mut mesh: Vec<f64> = Vec::with_capacity(extra.len());
        for s in extra {
            let s = s.clamp(a, b);
            // Keep points apart by more than rounding; the original mesh's ends stay exact.
            if mesh.last().is_none_or(|&l| s - l > 1e-12 * (b - a)) {
                mesh.push(s);
            } else if s == b {
                *mesh.last_mut().expect("non-empty") = b;
            }
        }
        (mesh.len() > sol.mesh.len()).then_some(mesh)
    }

    /// Pushes to `out` the points that resolve obstacle `q` where the path comes closest to it.
    fn points_near(&self, q: &Quadric, sigma: f64, sol: &Solution, out: &mut Vec<f64>) {
        let (d, l) = (self.d, self.layout());
        let radius = q.smallest_axis();
        let mut closest = (f64::INFINITY, 0, 0.0);
        for j in 0..sol.mesh.len() - 1 {
            let (a, b) = (l.pos(sol.at_mesh(j)), l.pos(sol.at_mesh(j + 1)));
            let (qm, u) = q.chord_min(a, b);
            if qm < closest.0 {
                closest = (qm, j, u);
            }
        }
        let (qm, j, u) = closest;
        if qm.is_nan() || qm > NEAR_Q * sigma {
            return;
        }
        let (a, b) = (l.pos(sol.at_mesh(j)), l.pos(sol.at_mesh(j + 1)));
        let h = sol.mesh[j + 1] - sol.mesh[j];
        let arc = (0..d).map(|k| (b[k] - a[k]).powi(2)).sum::<f64>().sqrt();
        // The penalty of the obstacle grown to `q ≤ σ` varies on the scale of its radius or of
        // the passing distance, whichever is larger.
        let scale = radius * qm.max(sigma).sqrt();
        if arc <= 2.0 * scale {
            return;
        }
        // Arc-length spacing a quarter of that scale at the closest approach.
        let fine = h * (0.25 * scale / arc);
        let centre = sol.mesh[j] + u * h;
        out.push(centre);
        let mut offset = 0.0;
        let mut step = fine;
        let mut k = 0;
        while offset + step < 2.0 * h {
            offset += step;
            out.extend([centre - offset, centre + offset]);
            k += 1;
            if k >= FINE_POINTS {
                step *= 2.0;
            }
        }
    }
}
