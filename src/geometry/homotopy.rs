//! Homotopy classes: the signature of a path (on which side of each obstacle it passes) and
//! the A* search for the shortest path of each of the best classes.
use std::collections::{BinaryHeap, HashMap};
use std::f64::consts::TAU;

use super::ellipse::Ellipse;
use super::graph::{norm, sub, Graph, HeapItem};

/// A state of the A* search: a node with the partial signature of the path reaching it.
struct State {
    node: usize,
    sig: Box<[i8]>,
    cost: f64,
    parent: usize,
    edge: usize,
    closed: bool,
}

/// The edge sequence from the start to state `s`, following the parents.
fn edge_path(states: &[State], s: usize) -> Vec<usize> {
    let mut seq = Vec::new();
    let mut c = s;
    while states[c].parent != usize::MAX {
        seq.push(states[c].edge);
        c = states[c].parent;
    }
    seq.reverse();
    seq
}

impl Graph<'_> {
    /// The nonzero contributions `(obstacle, ±1)` of edge `e` to the homotopy signature.
    fn edge_signature(&self, e: usize, frame: &SideFrame) -> Vec<(usize, i8)> {
        let mut acc = vec![0i8; self.obstacles.len()];
        self.edge_sides(e, frame, &mut acc);
        acc.iter()
            .enumerate()
            .filter(|(_, &v)| v != 0)
            .map(|(j, &v)| (j, v))
            .collect()
    }

    /// Up to `k` goal paths with distinct homotopy signatures, by A* (heuristic: Euclidean
    /// distance to the goal) on the product graph (node, partial signature). States whose
    /// partial signature has a component of modulus > 2 are pruned (they wind fully around
    /// an obstacle); at most `max_pops` states are expanded and `max_states` created.
    pub fn k_homotopy(
        &self,
        k: usize,
        frame: &SideFrame,
        max_pops: usize,
        max_states: usize,
    ) -> Vec<Vec<usize>> {
        let n = self.obstacles.len();
        // Edge signatures on first use: the search expands a fraction of the graph.
        let mut contrib: Vec<Option<Vec<(usize, i8)>>> = vec![None; self.edges.len()];
        let hn: Vec<f64> = self.pos.iter().map(|&p| norm(sub(p, self.goal))).collect();
        let mut states: Vec<State> = vec![State {
            node: 0,
            sig: vec![0i8; n].into_boxed_slice(),
            cost: 0.0,
            parent: usize::MAX,
            edge: usize::MAX,
            closed: false,
        }];
        let mut index: HashMap<(usize, Box<[i8]>), usize> = HashMap::new();
        index.insert((0, states[0].sig.clone()), 0);
        let mut heap = BinaryHeap::new();
        heap.push(HeapItem(hn[0], 0));
        let mut found: Vec<Vec<usize>> = Vec::new();
        let mut pops = 0;
        while let Some(HeapItem(f, s)) = heap.pop() {
            if states[s].closed || f > states[s].cost + hn[states[s].node] {
                continue;
            }
            states[s].closed = true;
            pops += 1;
            if pops > max_pops {
                break;
            }
            let v = states[s].node;
            if v == 1 {
                found.push(edge_path(&states, s));
                if found.len() >= k {
                    break;
                }
                continue;
            }
            for &ek in &self.out[v] {
                let ed = &self.edges[ek];
                let mut sig = states[s].sig.clone();
                let mut ok = true;
                let c = contrib[ek].get_or_insert_with(|| self.edge_signature(ek, frame));
                for &(j, dv) in c.iter() {
                    sig[j] += dv;
                    if sig[j].abs() > 2 {
                        ok = false;
                    }
                }
                if !ok {
                    continue;
                }
                let nc = states[s].cost + ed.len;
                let key = (ed.to, sig);
                match index.get(&key) {
                    Some(&t) if states[t].closed || states[t].cost <= nc => {}
                    Some(&t) => {
                        states[t].cost = nc;
                        states[t].parent = s;
                        states[t].edge = ek;
                        heap.push(HeapItem(nc + hn[ed.to], t));
                    }
                    None if states.len() >= max_states => {}
                    None => {
                        let t = states.len();
                        states.push(State {
                            node: ed.to,
                            sig: key.1.clone(),
                            cost: nc,
                            parent: s,
                            edge: ek,
                            closed: false,
                        });
                        index.insert(key, t);
                        heap.push(HeapItem(nc + hn[ed.to], t));
                    }
                }
            }
        }
        found
    }
}

/// Frame for the homotopy signature: `x' = u·(p − start)`, `y' = ν·(p − start)` with `u`
/// the unit vector start→goal and `ν` its left normal; one reference point `r_j` inside
/// each obstacle.
pub(crate) struct SideFrame {
    s: [f64; 2],
    u: [f64; 2],
    nu: [f64; 2],
    refs: Vec<[f64; 2]>, // (x'_j, y'_j)
}

impl SideFrame {
    pub fn new(start: [f64; 2], goal: [f64; 2], obstacles: &[Ellipse]) -> Self {
        let d = sub(goal, start);
        let l = norm(d);
        let u = if l > 0.0 {
            [d[0] / l, d[1] / l]
        } else {
            [1.0, 0.0]
        };
        let nu = [-u[1], u[0]];
        let refs = obstacles
            .iter()
            .map(|e| {
                let c = sub(e.center, start);
                let mut x = c[0] * u[0] + c[1] * u[1];
                let y = c[0] * nu[0] + c[1] * nu[1];
                let tol = 1e-9 * (1.0 + l);
                if x.abs() < tol || (x - l).abs() < tol {
                    // keep the reference ray off the start and goal: move inside along u
                    x += 0.25 * e.half_width(u);
                }
                [x, y]
            })
            .collect();
        SideFrame {
            s: start,
            u,
            nu,
            refs,
        }
    }

    fn xy(&self, p: [f64; 2]) -> [f64; 2] {
        let d = sub(p, self.s);
        [
            d[0] * self.u[0] + d[1] * self.u[1],
            d[0] * self.nu[0] + d[1] * self.nu[1],
        ]
    }

    /// Crossing contribution: a crossing of the line `x' = x'_j` in direction `dir` (±1 in
    /// `x'`) at `y'` adds `−dir` if `y' > y'_j` (obstacle on the right), `+dir` otherwise.
    fn add(acc: &mut i8, dir: i8, above: bool) {
        *acc += if above { -dir } else { dir };
    }

    pub fn segment(&self, p: [f64; 2], q: [f64; 2], acc: &mut [i8]) {
        let (a, b) = (self.xy(p), self.xy(q));
        for (j, r) in self.refs.iter().enumerate() {
            let (xa, xb) = (a[0] - r[0], b[0] - r[0]);
            if (xa < 0.0) != (xb < 0.0) {
                let lam = xa / (xa - xb);
                let y = a[1] + lam * (b[1] - a[1]) - r[1];
                Self::add(&mut acc[j], if xb >= 0.0 { 1 } else { -1 }, y > 0.0);
            }
        }
    }

    pub fn arc(&self, e: &Ellipse, o: i8, t0: f64, dt: f64, acc: &mut [i8]) {
        // x'(t) = α cos t + β sin t + γ0
        let (e1, e2) = e.axes();
        let [a, b] = e.semi_axes;
        let alpha = a * (e1[0] * self.u[0] + e1[1] * self.u[1]);
        let beta = b * (e2[0] * self.u[0] + e2[1] * self.u[1]);
        let c = self.xy(e.center);
        let rho = alpha.hypot(beta);
        let phi = beta.atan2(alpha);
        for (j, r) in self.refs.iter().enumerate() {
            let gamma = c[0] - r[0];
            if gamma.abs() >= rho {
                continue;
            }
            let del = (-gamma / rho).acos();
            for ts in [phi + del, phi - del] {
                let s = ((ts - t0) * f64::from(o)).rem_euclid(TAU);
                if s <= 0.0 || s >= dt {
                    continue;
                }
                let dx = (-alpha * ts.sin() + beta * ts.cos()) * f64::from(o);
                if dx == 0.0 {
                    continue;
                }
                let y = self.xy(e.point(ts))[1] - r[1];
                Self::add(&mut acc[j], if dx > 0.0 { 1 } else { -1 }, y > 0.0);
            }
        }
    }

    /// Signature of a polyline (sum of its segments' contributions).
    pub fn polyline(&self, pts: &[[f64; 2]], n: usize) -> Vec<i8> {
        let mut acc = vec![0i8; n];
        for w in pts.windows(2) {
            self.segment(w[0], w[1], &mut acc);
        }
        acc
    }
}
