//! Which obstacles can block a segment: a uniform grid over the obstacles' bounding boxes, so
//! that the segment test of the tangent graph looks at the obstacles along the segment only,
//! not at every obstacle (the graph's `O(n²)` segments against `n` obstacles each).
use super::ellipse::Prepared;
use super::vector::V2;

/// Tolerance on `g` for "a segment enters the open interior": rejected iff `min g < −SEG_TOL`.
pub(crate) const SEG_TOL: f64 = 1e-10;

/// Most cells per side of the grid.
const MAX_CELLS_PER_SIDE: usize = 1024;

/// The obstacles and their grid: cell `(i, j)` (column `i`, row `j`) lists every obstacle
/// whose bounding box `c ± max(a, b)`, grown by `pad`, meets the cell.
pub(crate) struct Blockers<'a> {
    obstacles: &'a [Prepared],
    origin: V2,
    cell: f64,
    nx: usize,
    ny: usize,
    /// Cell `i + nx·j` lists `items[first[i + nx·j]..first[i + nx·j + 1]]`.
    first: Vec<usize>,
    items: Vec<usize>,
    /// How far every box and every segment is grown (far above the rounding of positions).
    pad: f64,
    /// Per obstacle: the query that last tested it (`epoch`), so that each is tested once.
    seen: Vec<u32>,
    epoch: u32,
}

/// Bounding box `(lo, hi)` of obstacle `e`: the square round its bounding disc.
fn bounds(e: &Prepared) -> (V2, V2) {
    let r = V2::repeat(e.a.max(e.b));
    (e.c - r, e.c + r)
}

impl<'a> Blockers<'a> {
    pub fn new(obstacles: &'a [Prepared]) -> Self {
        let (mut lo, mut hi) = (V2::repeat(f64::INFINITY), V2::repeat(f64::NEG_INFINITY));
        for e in obstacles {
            let (a, b) = bounds(e);
            (lo, hi) = (lo.inf(&a), hi.sup(&b));
        }
        let n = obstacles.len();
        let span = if n == 0 { V2::zeros() } else { hi - lo };
        let pad = 1e-9 * (1.0 + lo.abs().max().max(hi.abs().max()) + span.max());
        // About one obstacle per cell, never below the mean box side.
        let mean_side = obstacles.iter().map(|e| 2.0 * e.a.max(e.b)).sum::<f64>() / n.max(1) as f64;
        let cell = ((span.x * span.y / n.max(1) as f64).sqrt())
            .max(mean_side)
            .max(span.max() / MAX_CELLS_PER_SIDE as f64)
            .max(f64::MIN_POSITIVE);
        let cells = |w: f64| ((w / cell).floor() as usize + 1).min(MAX_CELLS_PER_SIDE);
        let (nx, ny) = if n == 0 {
            (0, 0)
        } else {
            (cells(span.x), cells(span.y))
        };
        let mut grid = Blockers {
            obstacles,
            origin: if n == 0 { V2::zeros() } else { lo },
            cell,
            nx,
            ny,
            first: Vec::new(),
            items: Vec::new(),
            pad,
            seen: vec![0; n],
            epoch: 0,
        };
        grid.fill();
        grid
    }

    /// The obstacles, as given.
    pub fn obstacles(&self) -> &'a [Prepared] {
        self.obstacles
    }

    /// The column (or row) range `[lo, hi]` of coordinates `lo..=hi` along axis `axis`,
    /// clamped to the grid; `None` when it misses the grid.
    fn range(&self, axis: usize, lo: f64, hi: f64) -> Option<(usize, usize)> {
        let count = if axis == 0 { self.nx } else { self.ny };
        let o = self.origin[axis];
        let (a, b) = (
            ((lo - self.pad - o) / self.cell).floor(),
            ((hi + self.pad - o) / self.cell).floor(),
        );
        if count == 0 || b < 0.0 || a >= count as f64 || a.is_nan() || b.is_nan() {
            return None;
        }
        Some((a.max(0.0) as usize, (b as usize).min(count - 1)))
    }

    /// Lists every obstacle in every cell its grown box meets (counting sort by cell).
    fn fill(&mut self) {
        let mut spans = Vec::with_capacity(self.obstacles.len());
        let mut count = vec![0usize; self.nx * self.ny + 1];
        for e in self.obstacles {
            let (lo, hi) = bounds(e);
            let span = self.range(0, lo.x, hi.x).zip(self.range(1, lo.y, hi.y));
            if let Some(((i0, i1), (j0, j1))) = span {
                for j in j0..=j1 {
                    for i in i0..=i1 {
                        count[i + self.nx * j + 1] += 1;
                    }
                }
            }
            spans.push(span);
        }
        for c in 1..count.len() {
            count[c] += count[c - 1];
        }
        let mut next = count.clone();
        self.items = vec![0; count[count.len() - 1]];
        for (k, span) in spans.into_iter().enumerate() {
            let Some(((i0, i1), (j0, j1))) = span else {
                continue;
            };
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let c = i + self.nx * j;
                    self.items[next[c]] = k;
                    next[c] += 1;
                }
            }
        }
        self.first = count;
    }

    /// True if the closed segment `[p, q]` enters the open interior of no obstacle: the same
    /// answer as testing every obstacle (bounding boxes first, then the exact minimum of `g`
    /// along the segment against `−SEG_TOL`).
    ///
    /// Why no blocking obstacle is missed: one that blocks has, by the exact test, a point
    /// `x` of the segment inside it up to the rounding of positions (a few ulps of the
    /// coordinates, far below `pad`), so inside its box grown by `pad`. The cells visited
    /// are all those that meet the segment grown by `pad` (along the longer axis of `p → q`,
    /// slope ≤ 1, so the rounding of the other coordinate stays below `pad` too), among them
    /// the cell of `x`, and that cell lists the obstacle. The obstacles visited get the same
    /// test as before, so the answer is the same.
    pub fn segment_free(&mut self, p: V2, q: V2) -> bool {
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.seen.iter_mut().for_each(|s| *s = 0);
            self.epoch = 1;
        }
        let d = q - p;
        // Walk along the longer axis `u`, one column (or row) of cells at a time.
        let (u, v) = if d.x.abs() >= d.y.abs() {
            (0, 1)
        } else {
            (1, 0)
        };
        let (lo_u, hi_u) = (p[u].min(q[u]), p[u].max(q[u]));
        let Some((c0, c1)) = self.range(u, lo_u, hi_u) else {
            return true;
        };
        let slope = if d[u] != 0.0 { d[v] / d[u] } else { 0.0 };
        let (lo, hi) = (p.inf(&q), p.sup(&q));
        for c in c0..=c1 {
            // The part of the segment over this column, grown by `pad` along `u`.
            let o = self.origin[u] + c as f64 * self.cell;
            let (a, b) = (
                (o - self.pad).max(lo_u),
                (o + self.cell + self.pad).min(hi_u),
            );
            let (va, vb) = (p[v] + (a - p[u]) * slope, p[v] + (b - p[u]) * slope);
            let Some((r0, r1)) = self.range(v, va.min(vb), va.max(vb)) else {
                continue;
            };
            for r in r0..=r1 {
                let cell = if u == 0 {
                    c + self.nx * r
                } else {
                    r + self.nx * c
                };
                for &k in &self.items[self.first[cell]..self.first[cell + 1]] {
                    if self.seen[k] == self.epoch {
                        continue;
                    }
                    self.seen[k] = self.epoch;
                    let e = &self.obstacles[k];
                    let r = e.a.max(e.b);
                    if e.c.x + r < lo.x || e.c.x - r > hi.x || e.c.y + r < lo.y || e.c.y - r > hi.y
                    {
                        continue;
                    }
                    if e.segment_min_g(p, q) < -SEG_TOL {
                        return false;
                    }
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Ellipse;

    /// Every obstacle tested, as before the grid.
    fn free_by_all(obstacles: &[Prepared], p: V2, q: V2) -> bool {
        let (lo, hi) = (p.inf(&q), p.sup(&q));
        obstacles.iter().all(|e| {
            let r = e.a.max(e.b);
            if e.c.x + r < lo.x || e.c.x - r > hi.x || e.c.y + r < lo.y || e.c.y - r > hi.y {
                return true;
            }
            e.segment_min_g(p, q) >= -SEG_TOL
        })
    }

    #[test]
    fn the_grid_gives_the_answer_of_every_obstacle() {
        // A deterministic field (an LCG): ellipses of very different sizes, some
        // overlapping, and segments of every length and direction, with ends on boundaries
        // (grazing, the delicate case) and anywhere, inside and outside the grid.
        let mut x = 12345u64;
        let mut uniform = |lo: f64, hi: f64| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((x >> 11) as f64 / (1u64 << 53) as f64)
        };
        let ellipses: Vec<Ellipse> = (0..300)
            .map(|k| {
                let size = if k % 50 == 0 { 8.0 } else { 1.0 };
                Ellipse::new(
                    [uniform(-40.0, 40.0), uniform(-20.0, 20.0)],
                    [size * uniform(0.1, 1.2), size * uniform(0.1, 1.2)],
                    uniform(0.0, 3.2),
                )
            })
            .collect();
        let preps: Vec<Prepared> = ellipses.iter().map(|e| e.prep()).collect();
        let mut grid = Blockers::new(&preps);
        let (mut free, mut blocked) = (0, 0);
        for k in 0..20_000 {
            let mut end = |j: usize| -> V2 {
                if (k + j).is_multiple_of(3) {
                    let e = &preps[(uniform(0.0, 300.0) as usize).min(299)];
                    e.point_scaled(uniform(0.0, 6.3), 1.0)
                } else {
                    V2::new(uniform(-60.0, 60.0), uniform(-30.0, 30.0))
                }
            };
            let (p, mut q) = (end(0), end(1));
            if k.is_multiple_of(7) {
                q = p + (q - p) * 1e-3; // short
            }
            if k.is_multiple_of(11) {
                q.y = p.y; // axis-parallel
            }
            let want = free_by_all(&preps, p, q);
            assert_eq!(grid.segment_free(p, q), want, "segment {p:?} -> {q:?}");
            if want {
                free += 1;
            } else {
                blocked += 1;
            }
        }
        assert!(
            free > 1000 && blocked > 1000,
            "free {free}, blocked {blocked}"
        );
    }

    #[test]
    fn no_obstacles_block_nothing() {
        let mut grid = Blockers::new(&[]);
        assert!(grid.segment_free(V2::new(0.0, 0.0), V2::new(1.0, 1.0)));
    }
}
