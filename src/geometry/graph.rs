//! The tangent visibility graph (nodes at tangent points, segment and boundary-arc edges),
//! Dijkstra's shortest path on it, and the assembly of a path from its edges.

use super::air::Air;
use super::blockers::Blockers;
use super::ellipse::{ArcTable, Ellipse, Prepared};
use super::interrupt::Interrupt;
use super::path::GeoPath;
use super::side_frame::SideFrame;
use super::tangents::{common_tangents, support_table, tangent_grid};
use super::vector::{length, V2};
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::TAU;

/// Most polygon pieces per full revolution of an ellipse in [`GeoPath::points`].
pub const ARC_PIECES_PER_TURN: f64 = 100_000.0;

/// Parameters closer than this (rad) on the same ellipse and orientation are one node.
const MERGE_TOL: f64 = 1e-11;

/// A graph node: start, goal, or a directed tangent point `(ellipse, orientation, t)`
/// (ellipse and orientation are implied by the per-(ellipse, orientation) ring it is in);
/// orientation `+1` = travelling counterclockwise around the ellipse (obstacle on the
/// left), `−1` = clockwise (obstacle on the right).
#[derive(Clone, Copy, Debug)]
pub(crate) enum Node {
    Start,
    Goal,
    Boundary { t: f64 },
}

/// Geometry of an edge.
#[derive(Clone, Copy, Debug)]
pub(crate) enum EdgeKind {
    /// Straight segment between the end nodes' positions.
    Segment,
    /// Boundary arc of ellipse `e` from parameter `t0`, the parameter moving by `o·s`,
    /// `s ∈ [0, dt]`.
    Arc { e: usize, o: i8, t0: f64, dt: f64 },
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct Edge {
    pub from: usize,
    pub to: usize,
    pub len: f64,
    pub kind: EdgeKind,
}

/// The tangent visibility graph. Node 0 is the start, node 1 the goal.
pub(crate) struct Graph<'a> {
    pub obstacles: &'a [Ellipse],
    pub start: V2,
    pub goal: V2,
    pub nodes: Vec<Node>,
    pub pos: Vec<V2>,
    pub edges: Vec<Edge>,
    pub out: Vec<Vec<usize>>,
    /// Polled by the searches on the graph.
    pub stop: Interrupt<'a>,
    /// The weight of each edge in the searches: its length, or its time in `air`.
    pub cost: Vec<f64>,
    /// The air of the costs (`None`: still air, the costs are the lengths).
    pub air: Option<Air<'a>>,
}

#[derive(Clone, Copy)]
enum End {
    Start,
    Goal,
    B(usize, i8, f64),
}

/// Orientation when moving along direction `d` at boundary point `p` of `e`: `+1` if the
/// ellipse (its centre) is on the left of `d` (counterclockwise travel), else `−1`.
fn orientation(e: &Prepared, p: V2, d: V2) -> i8 {
    if d.perp(&(e.c - p)) > 0.0 {
        1
    } else {
        -1
    }
}

/// Tests whether the counterclockwise parameter range `[t0, t0 + dt]` meets any of the
/// open intervals `blocked` (`(begin, length)`, counterclockwise) by more than `tol`.
fn arc_blocked(blocked: &[(f64, f64)], t0: f64, dt: f64) -> bool {
    const TOL: f64 = 1e-12;
    blocked.iter().any(|&(b0, bl)| {
        if bl >= TAU - TOL {
            return true;
        }
        let off = (b0 - t0).rem_euclid(TAU);
        off < dt - TOL || off + bl > TAU + TOL
    })
}

/// A candidate segment edge: its two ends and its length.
type Seg = (End, End, f64);

/// The segment from end `a` at `pa` to end `b` at `pb`.
fn seg(a: End, pa: V2, b: End, pb: V2) -> Seg {
    (a, b, length(pb - pa))
}

/// The graph's nodes, merged from the segments' ends.
struct Nodes {
    nodes: Vec<Node>,
    pos: Vec<V2>,
    /// Node of each segment end (`2k`: from, `2k + 1`: to, of segment `k`).
    end_node: Vec<usize>,
    /// Per (ellipse `e`, orientation): its nodes sorted by `t`, at `2e` (`+1`) and `2e + 1` (`−1`).
    ring: Vec<Vec<usize>>,
}

impl<'a> Graph<'a> {
    /// Builds the graph; `None` if start or goal is inside an ellipse (`g < −1e-12`), on
    /// invalid input (non-finite coordinates, semi-axes not `> 0`), or when `stop` is raised
    /// (polled per obstacle).
    pub fn build(
        start: [f64; 2],
        goal: [f64; 2],
        obstacles: &'a [Ellipse],
        stop: Interrupt<'a>,
    ) -> Option<Self> {
        if !valid_input(start, goal, obstacles) {
            return None;
        }
        let (start, goal) = (V2::from(start), V2::from(goal));
        let preps: Vec<Prepared> = obstacles.iter().map(|e| e.prep()).collect();
        let mut blockers = Blockers::new(&preps);
        let mut segs = point_segments(start, goal, obstacles, &mut blockers, stop)?;
        pair_segments(&preps, &mut blockers, &mut segs, stop)?;
        let Nodes {
            nodes,
            pos,
            end_node,
            ring,
        } = merge_nodes(start, goal, &preps, &segs);
        let mut edges: Vec<Edge> = segs
            .iter()
            .enumerate()
            .map(|(k, s)| Edge {
                from: end_node[2 * k],
                to: end_node[2 * k + 1],
                len: s.2,
                kind: EdgeKind::Segment,
            })
            .collect();
        boundary_arcs(obstacles, &nodes, &ring, &mut edges, stop)?;
        let mut out = vec![Vec::new(); nodes.len()];
        for (k, ed) in edges.iter().enumerate() {
            out[ed.from].push(k);
        }
        let cost = edges.iter().map(|ed| ed.len).collect();
        Some(Graph {
            obstacles,
            start,
            goal,
            nodes,
            pos,
            edges,
            out,
            stop,
            cost,
            air: None,
        })
    }

    /// Dijkstra from the start to the goal (on the edges' [`Graph::cost`]); returns the edge
    /// sequence (`None` when unreachable or stopped).
    pub fn shortest(&self) -> Option<Vec<usize>> {
        let nn = self.nodes.len();
        let mut dist = vec![f64::INFINITY; nn];
        let mut prev = vec![usize::MAX; nn];
        let mut heap = BinaryHeap::new();
        dist[0] = 0.0;
        heap.push(HeapItem(0.0, 0));
        let mut pops = 0usize;
        while let Some(HeapItem(d, v)) = heap.pop() {
            pops += 1;
            if self.stop.raised_at(pops) {
                return None;
            }
            if d > dist[v] {
                continue;
            }
            if v == 1 {
                break;
            }
            for &k in &self.out[v] {
                let ed = &self.edges[k];
                let nd = d + self.cost[k];
                if nd < dist[ed.to] {
                    dist[ed.to] = nd;
                    prev[ed.to] = k;
                    heap.push(HeapItem(nd, ed.to));
                }
            }
        }
        if !dist[1].is_finite() {
            return None;
        }
        let mut seq = Vec::new();
        let mut v = 1;
        while v != 0 {
            let k = prev[v];
            seq.push(k);
            v = self.edges[k].from;
        }
        seq.reverse();
        Some(seq)
    }

    /// Homotopy signature contributions of edge `k` (see [`super::GeoPath::sides`]).
    pub fn edge_sides(&self, k: usize, frame: &SideFrame, acc: &mut [i8]) {
        let ed = &self.edges[k];
        match ed.kind {
            EdgeKind::Segment => frame.segment(self.pos[ed.from], self.pos[ed.to], acc),
            EdgeKind::Arc { e, o, t0, dt } => frame.arc(&self.obstacles[e], o, t0, dt, acc),
        }
    }

    /// Assembles a [`GeoPath`] from an edge sequence (arcs drawn with at most
    /// [`ARC_PIECES_PER_TURN`] pieces per revolution).
    pub fn assemble(&self, seq: &[usize], frame: &SideFrame) -> GeoPath {
        let mut points: Vec<[f64; 2]> = vec![self.start.into()];
        let mut length = 0.0;
        let mut sides = vec![0i8; self.obstacles.len()];
        for &k in seq {
            let ed = &self.edges[k];
            length += ed.len;
            self.edge_sides(k, frame, &mut sides);
            if let EdgeKind::Arc { e, o, t0, dt } = ed.kind {
                let el = &self.obstacles[e];
                let [a, b] = el.semi_axes;
                // At most ARC_PIECES_PER_TURN pieces per revolution, whatever the aspect
                // ratio: a 1e9:1 ellipse must not ask for 10¹² points (the polygon stays
                // circumscribed, so feasible; only its length error grows).
                let dmax = (TAU / 64.0)
                    .min(1e-3 * a.min(b) / a.max(b))
                    .max(TAU / ARC_PIECES_PER_TURN);
                let m = (dt / dmax).ceil() as usize;
                if m > 0 {
                    // circumscribed polygon: vertices at t0 + o(i + ½)h, radius 1/cos(h/2);
                    // angles by the rotation recurrence (error ≪ 1e-12 over 10⁵ steps)
                    let h = dt / m as f64;
                    let rho = 1.0 / (0.5 * h).cos();
                    let pr = el.prep();
                    let (mut sn, mut cs) = (t0 + f64::from(o) * 0.5 * h).sin_cos();
                    let (sh, ch) = (f64::from(o) * h).sin_cos();
                    for i in 0..m {
                        if i % 256 == 255 {
                            (sn, cs) = (t0 + f64::from(o) * (i as f64 + 0.5) * h).sin_cos();
                        }
                        points.push(pr.local(rho * pr.a * cs, rho * pr.b * sn).into());
                        (sn, cs) = (sn * ch + cs * sh, cs * ch - sn * sh);
                    }
                }
            }
            let p: [f64; 2] = self.pos[ed.to].into();
            if *points.last().unwrap() != p {
                points.push(p);
            }
        }
        if points.len() == 1 {
            points.push(self.goal.into());
        }
        GeoPath {
            length,
            points,
            sides,
        }
    }
}

/// Finite input, positive semi-axes, start and goal not inside an ellipse.
fn valid_input(start: [f64; 2], goal: [f64; 2], obstacles: &[Ellipse]) -> bool {
    let finite = |p: [f64; 2]| p[0].is_finite() && p[1].is_finite();
    let valid = |e: &Ellipse| {
        finite(e.center)
            && e.rotation.is_finite()
            && finite(e.semi_axes)
            && e.semi_axes[0] > 0.0
            && e.semi_axes[1] > 0.0
    };
    if !(finite(start) && finite(goal) && obstacles.iter().all(valid)) {
        return false;
    }
    if obstacles
        .iter()
        .any(|e| e.g(start) < -1e-12 || e.g(goal) < -1e-12)
    {
        return false;
    }
    true
}

/// The free segments start → goal, start → tangent points and tangent points → goal (a start
/// or goal on a boundary links to both orientations there, with length 0); `None` if stopped.
fn point_segments(
    start: V2,
    goal: V2,
    obstacles: &[Ellipse],
    blockers: &mut Blockers,
    stop: Interrupt,
) -> Option<Vec<Seg>> {
    let preps = blockers.obstacles();
    let mut segs: Vec<Seg> = Vec::new();
    if blockers.segment_free(start, goal) {
        segs.push(seg(End::Start, start, End::Goal, goal));
    }
    for (i, (e, pe)) in obstacles.iter().zip(preps).enumerate() {
        if stop.raised() {
            return None;
        }
        for (is_start, q) in [(true, start), (false, goal)] {
            match e.tangent_params_from(q.into()) {
                Some(ts) => {
                    for t in ts {
                        let p = pe.point_scaled(t, 1.0);
                        if !blockers.segment_free(q, p) {
                            continue;
                        }
                        if is_start {
                            let o = orientation(pe, p, p - q);
                            segs.push(seg(End::Start, q, End::B(i, o, t), p));
                        } else {
                            let o = orientation(pe, p, q - p);
                            segs.push(seg(End::B(i, o, t), p, End::Goal, q));
                        }
                    }
                }
                None => {
                    // q on the boundary: zero-length link to both orientations
                    let qu = pe.unit_coords(q);
                    let t = qu.y.atan2(qu.x);
                    for o in [1i8, -1] {
                        if is_start {
                            segs.push(seg(End::Start, q, End::B(i, o, t), q));
                        } else {
                            segs.push(seg(End::B(i, o, t), q, End::Goal, q));
                        }
                    }
                }
            }
        }
    }
    Some(segs)
}

/// The free common tangents of each pair of ellipses, both directions of each; `None` if
/// stopped.
fn pair_segments(
    preps: &[Prepared],
    blockers: &mut Blockers,
    segs: &mut Vec<Seg>,
    stop: Interrupt,
) -> Option<()> {
    let n = preps.len();
    let grid = tangent_grid();
    let tables: Vec<Vec<f64>> = preps.iter().map(|e| support_table(e, &grid)).collect();
    for i in 0..n {
        if stop.raised() {
            return None;
        }
        for j in (i + 1)..n {
            let (a, b) = (&preps[i], &preps[j]);
            for (ta, tb) in common_tangents(a, b, &tables[i], &tables[j], &grid) {
                let (pa, pb) = (a.point_scaled(ta, 1.0), b.point_scaled(tb, 1.0));
                let d = pb - pa;
                if length(d) < 1e-12 || !blockers.segment_free(pa, pb) {
                    continue;
                }
                let (oa, ob) = (orientation(a, pa, d), orientation(b, pb, d));
                segs.push(seg(End::B(i, oa, ta), pa, End::B(j, ob, tb), pb));
                segs.push(seg(End::B(j, -ob, tb), pb, End::B(i, -oa, ta), pa));
            }
        }
    }
    Some(())
}

/// Merges the segments' boundary ends per (ellipse, orientation) into nodes: ends closer than
/// `MERGE_TOL` in `t` (also across the wrap at 2π) are one node.
fn merge_nodes(start: V2, goal: V2, obstacles: &[Prepared], segs: &[Seg]) -> Nodes {
    let n = obstacles.len();
    let mut nodes = vec![Node::Start, Node::Goal];
    let mut pos = vec![start, goal];
    let mut lists: Vec<Vec<(f64, usize)>> = vec![Vec::new(); 2 * n]; // (t, raw end id)
    let mut ends: Vec<End> = Vec::with_capacity(2 * segs.len());
    for s in segs {
        ends.push(s.0);
        ends.push(s.1);
    }
    for (k, end) in ends.iter().enumerate() {
        if let End::B(e, o, t) = *end {
            lists[2 * e + usize::from(o < 0)].push((t.rem_euclid(TAU), k));
        }
    }
    let mut end_node = vec![0usize; ends.len()];
    for (k, end) in ends.iter().enumerate() {
        match end {
            End::Start => end_node[k] = 0,
            End::Goal => end_node[k] = 1,
            End::B(..) => {}
        }
    }
    // per list: canonical nodes sorted by t
    let mut ring: Vec<Vec<usize>> = vec![Vec::new(); 2 * n];
    for (li, list) in lists.iter_mut().enumerate() {
        if list.is_empty() {
            continue;
        }
        list.sort_by(|a, b| a.0.total_cmp(&b.0));
        let e = li / 2;
        let mut last_t = f64::NEG_INFINITY;
        let first_t = list[0].0;
        for &(t, k) in list.iter() {
            let wraps = !ring[li].is_empty() && (first_t + TAU - t) < MERGE_TOL;
            if wraps {
                end_node[k] = ring[li][0];
                continue;
            }
            if t - last_t >= MERGE_TOL {
                nodes.push(Node::Boundary { t });
                pos.push(obstacles[e].point_scaled(t, 1.0));
                ring[li].push(nodes.len() - 1);
                last_t = t;
            }
            end_node[k] = *ring[li].last().unwrap();
        }
    }
    Nodes {
        nodes,
        pos,
        end_node,
        ring,
    }
}

/// Arc edges between consecutive nodes of each ring, skipping parts inside other ellipses;
/// `None` if stopped.
fn boundary_arcs(
    obstacles: &[Ellipse],
    nodes: &[Node],
    ring: &[Vec<usize>],
    edges: &mut Vec<Edge>,
    stop: Interrupt,
) -> Option<()> {
    for (i, e) in obstacles.iter().enumerate() {
        if stop.raised() {
            return None;
        }
        if ring[2 * i].len() + ring[2 * i + 1].len() < 2 {
            continue;
        }
        let mut blocked = Vec::new();
        for (j, other) in obstacles.iter().enumerate() {
            if j != i {
                blocked.extend(e.intervals_inside(other));
            }
        }
        let table = ArcTable::new(e);
        let perim = table.perimeter();
        for (li, o) in [(2 * i, 1i8), (2 * i + 1, -1i8)] {
            let r = &ring[li];
            if r.len() < 2 {
                continue;
            }
            let ts: Vec<f64> = r
                .iter()
                .map(|&k| match nodes[k] {
                    Node::Boundary { t, .. } => t,
                    Node::Start | Node::Goal => unreachable!(),
                })
                .collect();
            let cum: Vec<f64> = ts.iter().map(|&t| table.at(t)).collect();
            for k in 0..r.len() {
                let k1 = (k + 1) % r.len();
                let dt = (ts[k1] - ts[k]).rem_euclid(TAU);
                if arc_blocked(&blocked, ts[k], dt) {
                    continue;
                }
                let mut len = cum[k1] - cum[k];
                if k1 == 0 {
                    len += perim;
                }
                if o > 0 {
                    edges.push(Edge {
                        from: r[k],
                        to: r[k1],
                        len,
                        kind: EdgeKind::Arc {
                            e: i,
                            o,
                            t0: ts[k],
                            dt,
                        },
                    });
                } else {
                    edges.push(Edge {
                        from: r[k1],
                        to: r[k],
                        len,
                        kind: EdgeKind::Arc {
                            e: i,
                            o,
                            t0: ts[k1],
                            dt,
                        },
                    });
                }
            }
        }
    }
    Some(())
}

/// A heap entry `(priority, index)`: the smallest priority pops first, ties by the smaller index.
#[derive(PartialEq)]
pub(super) struct HeapItem(pub(super) f64, pub(super) usize);
impl Eq for HeapItem {}
impl PartialOrd for HeapItem {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for HeapItem {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .0
            .total_cmp(&self.0)
            .then_with(|| other.1.cmp(&self.1))
    }
}
