//! Exact geometric shortest paths among ellipses (tangent visibility graph), lower bounds.
//!
//! At constant speed `V` and free heading, the minimum flight time between two points
//! among obstacles is `L / V`, `L` the length of the shortest path in the closed free
//! space (the complement of the open obstacle interiors). [`shortest_path`] computes `L`
//! exactly (to rounding and root-finding precision, ≈ 1e-12 relative) for rotated,
//! possibly overlapping or nested ellipses; [`best_paths_by_homotopy`] gives the shortest
//! path of each of the `k` best homotopy classes, used to seed the optimal-control solver.
//!
//! # Method: the tangent visibility graph
//!
//! A shortest path among convex obstacles consists of straight segments tangent to the
//! obstacles (or ending at start / goal) and boundary arcs, joined smoothly (G1). Nodes
//! are start, goal and *directed* tangent points `(ellipse, t, orientation)` where
//! orientation `+1` = counterclockwise travel (obstacle on the left), `−1` = clockwise.
//! Edges:
//!
//! * segments start→ellipse and ellipse→goal along the two tangents from the point
//!   (`t = atan2(Q) ± acos(1/|Q|)` with `Q` the point in the ellipse's unit coordinates);
//! * the up to 4 common tangents of each pair (2 outer, 2 inner; up to 4 outer for crossing
//!   ellipses), found as roots of the support-function conditions
//!   `h_A(n) − h_B(n) = 0` (outer) and `h_A(n) + h_B(−n) = 0` (inner) in the normal angle,
//!   each used in both directions;
//! * the direct segment start→goal;
//! * every segment kept only if it does not enter the open interior of any ellipse (exact:
//!   the minimum of the convex quadratic `g` along the segment, tolerance 1e-10 on `g`);
//! * boundary arcs between consecutive nodes of the same ellipse and orientation, in the
//!   direction of the orientation, dropped if any part lies inside another ellipse; arc
//!   length `∫ sqrt(a² sin² t + b² cos² t) dt` by adaptive 10-point Gauss–Legendre.
//!
//! A segment arriving at a node continues only along that node's arc (same orientation)
//! or leaves along a segment of the same orientation, so graph paths are G1. Dijkstra
//! gives the shortest path.
//!
//! # Homotopy signature
//!
//! See [`GeoPath::sides`]. Signatures are additive over edges, so the `k` best classes
//! are found by A* on the product graph (node, partial signature), see
//! [`best_paths_by_homotopy`].
//!
//! # Wind
//!
//! In a uniform wind the travel time is a (non-symmetric) norm and the same graph, weighted
//! with each edge's time in its direction, gives the exact minimum time ([`fastest_path`],
//! [`fastest_paths_by_homotopy`]); in a wind field the graph weighted with the local winds
//! gives seeds (see the `wind_metric` module's docs).
//!
//! # 3D, vertical cylinders
//!
//! See [`path_length_3d_cylinders`].

mod air;
mod blockers;
mod ellipse;
mod graph;
mod homotopy;
mod interrupt;
mod path;
mod polyline;
pub mod roadmap3d;
mod side_frame;
mod tangents;
mod vector;
mod wind_metric;

pub use air::{ground_speed, straight_time, Air, FieldAir};
pub use ellipse::Ellipse;
pub use homotopy::{HOMOTOPY_MAX_EXPANSIONS, HOMOTOPY_MAX_STATES};
pub use interrupt::Interrupt;
pub use path::GeoPath;
pub(crate) use vector::{length, V2};
pub use wind_metric::{fastest_path, fastest_paths_by_homotopy, stations_in_time, TimedPath};

use graph::Graph;
use side_frame::SideFrame;

/// The shortest path from `start` to `goal` in the closed free space among `obstacles`.
///
/// Returns `None` if `start` or `goal` is strictly inside an ellipse (`g < −1e-12`), if
/// the goal is unreachable (e.g. enclosed by overlapping ellipses), or on invalid input
/// (non-finite numbers, a semi-axis `≤ 0`). Start and goal may lie on a boundary. Minimum flight time at
/// speed `V` is `length / V`.
pub fn shortest_path(start: [f64; 2], goal: [f64; 2], obstacles: &[Ellipse]) -> Option<GeoPath> {
    shortest_path_until(start, goal, obstacles, Interrupt::NEVER)
}

/// [`shortest_path`], `None` as soon as `stop` is raised (polled per obstacle while the graph
/// is built, every few hundred steps of the search).
pub fn shortest_path_until(
    start: [f64; 2],
    goal: [f64; 2],
    obstacles: &[Ellipse],
    stop: Interrupt,
) -> Option<GeoPath> {
    let g = Graph::build(start, goal, obstacles, stop)?;
    let seq = g.shortest()?;
    let frame = SideFrame::new(start, goal, obstacles);
    Some(g.assemble(&seq, &frame))
}

/// Up to `k` paths, each the shortest with its own [`GeoPath::sides`] signature (hence
/// the shortest in its homotopy class), sorted by length; the first is
/// [`shortest_path`].
///
/// Method: A* on the product graph `(node, partial signature)` of the tangent graph with
/// the Euclidean distance to the goal as (consistent) heuristic; the first arrival at the
/// goal with a new signature is the shortest path with that signature. Partial
/// signatures with a component `|·| > 2` (full windings) are pruned, and at most
/// [`HOMOTOPY_MAX_EXPANSIONS`] states are expanded ([`HOMOTOPY_MAX_STATES`] created), so
/// with many obstacles and large `k` fewer than `k` classes may be returned (measured: 40
/// classes among 64 random ellipses in ≈ 25 ms). Only obstacles within reach of the `k`-th length matter to
/// the search (the heuristic bound confines it to an ellipse with foci start and goal).
pub fn best_paths_by_homotopy(
    start: [f64; 2],
    goal: [f64; 2],
    obstacles: &[Ellipse],
    k: usize,
) -> Vec<GeoPath> {
    best_paths_by_homotopy_until(start, goal, obstacles, k, Interrupt::NEVER)
}

/// [`best_paths_by_homotopy`], stopping as soon as `stop` is raised: empty when raised
/// before the shortest path is known, else the classes found until then.
pub fn best_paths_by_homotopy_until(
    start: [f64; 2],
    goal: [f64; 2],
    obstacles: &[Ellipse],
    k: usize,
    stop: Interrupt,
) -> Vec<GeoPath> {
    if k == 0 {
        return Vec::new();
    }
    let Some(g) = Graph::build(start, goal, obstacles, stop) else {
        return Vec::new();
    };
    let Some(seq) = g.shortest() else {
        return Vec::new();
    };
    let frame = SideFrame::new(start, goal, obstacles);
    let first = g.assemble(&seq, &frame);
    let mut others: Vec<GeoPath> = g
        .k_homotopy(k, &frame, HOMOTOPY_MAX_EXPANSIONS, HOMOTOPY_MAX_STATES)
        .iter()
        .map(|s| g.assemble(s, &frame))
        .filter(|p| p.sides != first.sides)
        .collect();
    others.sort_by(|a, b| a.length.total_cmp(&b.length));
    others.truncate(k - 1);
    let mut out = vec![first];
    out.extend(others);
    out
}

/// Shortest 3D path length among **vertical cylinders** (infinite in `z`), given the
/// shortest planar length `xy_length` and the altitude change `dz`:
/// `L₃ = sqrt(L_xy² + dz²)`.
///
/// Why: a 3D path `(x(s), y(s), z(s))` avoids vertical cylinders iff its planar projection
/// avoids their cross-sections, and its length is `∫ sqrt(|ẋy|² + ż²) ≥
/// sqrt((∫|ẋy|)² + (∫ż)²) ≥ sqrt(L_xy² + dz²)` (Minkowski / triangle inequality for the
/// integral of the vector `(|ẋy|, ż)`); equality is reached by the planar shortest path
/// lifted with a constant climb rate `dz/ds = dz/L_xy`.
pub fn path_length_3d_cylinders(xy_length: f64, dz: f64) -> f64 {
    xy_length.hypot(dz)
}

#[doc(hidden)]
/// Signature of a polyline computed from its points (testing aid: must equal the
/// [`GeoPath::sides`] computed edge by edge).
pub fn polyline_sides(
    start: [f64; 2],
    goal: [f64; 2],
    obstacles: &[Ellipse],
    points: &[[f64; 2]],
) -> Vec<i8> {
    SideFrame::new(start, goal, obstacles).polyline(points, obstacles.len())
}
