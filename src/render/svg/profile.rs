//! The side profile of a 3D plan: altitude against distance along the path, with the
//! ellipsoids' vertical extent where the path passes them (and cylinders' where the path's
//! footprint enters them: a collision).
use std::fmt::Write;

use super::super::xy_ellipse;
use super::axes::{padded, Axis};
use super::doc::{px, Doc};
use super::layout::{coord, length_unit, RIGHT_L, RIGHT_W};
use crate::planner::{PlanResult, TrajectoryPoint};
use crate::scenario::{ObstacleSpec, Scenario};

/// (obstacle index, kind, polygon in (distance, z) data coordinates).
type Band = (usize, &'static str, Vec<(f64, f64)>);

/// What the profile shows of the obstacles, in data coordinates (distance, z).
struct Passes {
    /// Ellipsoids' vertical extent along each stretch of the path under or over them.
    bands: Vec<Band>,
    /// (obstacle, entry, exit distance) of each stretch whose footprint is inside a cylinder.
    cylinders: Vec<(usize, f64, f64)>,
    /// Altitude range of the path, start, goal and bands (0–1 when empty).
    zlo: f64,
    zhi: f64,
}

/// `((u/a)² + (v/b)²)` of the obstacle's xy footprint at `(x, y)`: < 1 inside.
fn xy_q(ob: &ObstacleSpec, x: f64, y: f64) -> f64 {
    let (c, ax, rot) = xy_ellipse(ob);
    let (cs, sn) = (rot.cos(), rot.sin());
    let (dx, dy) = (x - c[0], y - c[1]);
    let (u, v) = (cs * dx + sn * dy, -sn * dx + cs * dy);
    (u / ax[0]).powi(2) + (v / ax[1]).powi(2)
}

/// Cumulative distance along the trajectory (all coordinates).
fn arc_lengths(traj: &[TrajectoryPoint]) -> Vec<f64> {
    let mut s = Vec::with_capacity(traj.len());
    let mut acc = 0.0;
    for (i, p) in traj.iter().enumerate() {
        if i > 0 {
            let q = &traj[i - 1];
            acc += p
                .local()
                .iter()
                .zip(q.local())
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
        }
        s.push(acc);
    }
    s
}

/// The side profile panel, `h` pixels high from `top`.
pub(super) fn profile(d: &mut Doc, scenario: &Scenario, result: &PlanResult, top: f64, h: f64) {
    let traj = &result.trajectory;
    let s = arc_lengths(traj);
    let total = s.last().copied().unwrap_or(0.0);
    let Passes {
        bands,
        cylinders: cyl_runs,
        zlo,
        zhi,
    } = passes(scenario, traj, &s);
    let (z0, z1) = padded(zlo, zhi, 0.08);
    let (s0, s1) = if total > 0.0 {
        (0.0, total)
    } else {
        (0.0, 1.0)
    };
    let xa = Axis {
        lo: s0,
        hi: s1,
        p0: RIGHT_L,
        p1: RIGHT_L + RIGHT_W,
    };
    let ya = Axis {
        lo: z0,
        hi: z1,
        p0: top + h,
        p1: top,
    };
    let u = length_unit(scenario);
    let _ = writeln!(d.s, r#"<g id="panel-profile">"#);
    d.panel(
        "profile",
        &xa,
        &ya,
        (&format!("distance along path [{u}]"), &format!("z [{u}]")),
        "Side profile (altitude along the path)",
    );
    for (i, kind, poly) in &bands {
        let pts: Vec<(f64, f64)> = poly.iter().map(|(a, b)| (xa.map(*a), ya.map(*b))).collect();
        d.polygon(&pts, &format!(r#"class="extent {kind}" data-index="{i}""#));
    }
    for (i, a, b) in &cyl_runs {
        let (pa, pb) = (xa.map(*a), xa.map(*b));
        let _ = writeln!(
            d.s,
            r#"<rect class="extent cylinder" data-index="{i}" x="{}" y="{}" width="{}" height="{}"/>"#,
            px(pa),
            px(top),
            px((pb - pa).max(1.0)),
            px(h)
        );
    }
    let pts: Vec<(f64, f64)> = traj
        .iter()
        .zip(&s)
        .map(|(p, si)| (xa.map(*si), ya.map(coord(p.local(), 2))))
        .collect();
    if pts.len() >= 2 {
        d.polyline(&pts, r#"id="profile-path" class="trajectory""#);
    }
    d.s.push_str("</g>\n</g>\n");
}

/// The stretches of the path whose footprint is inside an obstacle, `s` the distance along
/// the path at each sample.
fn passes(scenario: &Scenario, traj: &[TrajectoryPoint], s: &[f64]) -> Passes {
    // Bands: (kind, polygon in data coordinates (s, z)); cylinders have infinite extent.
    let mut bands: Vec<Band> = Vec::new();
    let mut zlo = f64::INFINITY;
    let mut zhi = f64::NEG_INFINITY;
    for p in traj {
        zlo = zlo.min(coord(p.local(), 2));
        zhi = zhi.max(coord(p.local(), 2));
    }
    for v in [coord(&scenario.start, 2), coord(&scenario.goal, 2)] {
        zlo = zlo.min(v);
        zhi = zhi.max(v);
    }
    let mut cyl_runs: Vec<(usize, f64, f64)> = Vec::new();
    for (i, ob) in scenario.obstacles.iter().enumerate() {
        let q: Vec<f64> = traj
            .iter()
            .map(|p| xy_q(ob, coord(p.local(), 0), coord(p.local(), 1)))
            .collect();
        let mut j = 0;
        while j < q.len() {
            if q[j] >= 1.0 {
                j += 1;
                continue;
            }
            let j0 = j;
            while j < q.len() && q[j] < 1.0 {
                j += 1;
            }
            let j1 = j - 1;
            // Entry and exit where q crosses 1 (linear interpolation between samples).
            let cross = |a: usize, b: usize| {
                let w = (1.0 - q[a]) / (q[b] - q[a]);
                s[a] + w.clamp(0.0, 1.0) * (s[b] - s[a])
            };
            let s_in = if j0 > 0 { cross(j0 - 1, j0) } else { s[j0] };
            let s_out = if j1 + 1 < q.len() {
                cross(j1, j1 + 1)
            } else {
                s[j1]
            };
            match ob {
                ObstacleSpec::Ellipsoid {
                    center, semi_axes, ..
                } => {
                    let (zc, c) = (center[2], semi_axes[2]);
                    let mut upper = vec![(s_in, zc)];
                    let mut lower = vec![];
                    for k in j0..=j1 {
                        let half = c * (1.0 - q[k]).max(0.0).sqrt();
                        upper.push((s[k], zc + half));
                        lower.push((s[k], zc - half));
                        zlo = zlo.min(zc - half);
                        zhi = zhi.max(zc + half);
                    }
                    upper.push((s_out, zc));
                    upper.extend(lower.into_iter().rev());
                    bands.push((i, "ellipsoid", upper));
                }
                // No vertical extent: a run across the whole height.
                ObstacleSpec::Cylinder { .. } | ObstacleSpec::Ellipse { .. } => {
                    cyl_runs.push((i, s_in, s_out))
                }
            }
        }
    }
    if !zlo.is_finite() || !zhi.is_finite() || zlo > zhi {
        zlo = 0.0;
        zhi = 1.0;
    }
    Passes {
        bands,
        cylinders: cyl_runs,
        zlo,
        zhi,
    }
}
