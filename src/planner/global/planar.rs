//! The candidates of `global` in the planar case (2D, or 3D with vertical cylinders only):
//! the shortest path of each of the best homotopy classes as a seed, solved at full size.
use crate::bvp::Guess;
use crate::continuation::{self, Context, Parameters};
use crate::geometry::{self, length, Ellipse, GeoPath, Interrupt, TimedPath, V2};
use crate::model::Model;

use super::candidate::{approached, certified, info, outcome, Candidate};
use super::reach::{best_paths, dist, ellipses};
use super::refine::{refine_if_it_can_win, refine_winners};
use super::seed::{grouped, guess_along, Group};
use super::seed::{SEED_K_FACTORS, SEED_MARGINS, SEED_POINTS};
use super::wind::{self, Use};
use crate::planner::{CandidateSource, Settings};

/// An obstacle whose `g` stays ≥ this on every seed path of a homotopy class (about one radius
/// clear of its boundary) is left out of that class's penalty (planar case): its term would
/// bend the path by less than the penalty's own bias, and costs an evaluation per mesh point.
const G_PRUNE: f64 = 3.0;

/// A homotopy class: its signature (`sides`) and its seed paths.
type Class = Group<GeoPath>;

/// Candidates of the planar case, one per homotopy class that converges, and the exact lower
/// bound (the shortest path, lifted to 3D for cylinders); `union` gets the obstacles near a
/// seed (those of every class's penalty).
pub(super) fn planar_candidates(
    settings: &Settings,
    cx: &mut Context,
    union: &mut [bool],
) -> (Vec<Candidate>, Option<f64>) {
    if cx.cancelled() {
        return (Vec::new(), None);
    }
    let geo = Seeds::new(cx.model, settings.candidates, Interrupt::new(cx.cancel));
    // Homotopy classes in order of first appearance at the tight margin, each with its seeds;
    // the wide margin's seeds are computed when a class fails with its tight ones.
    let classes = by_sides(geo.at(SEED_MARGINS[0]));
    let mut wide: Option<Vec<GeoPath>> = None;
    let mut out = by_bound(settings, cx, &geo, &classes, &mut wide, union);
    if out.is_empty() && !cx.cancelled() {
        let wide = wide.unwrap_or_else(|| geo.wide());
        out = wide_only(settings, cx, &classes, wide, union);
    }
    (out, geo.exact.first().map(|p| geo.bound(p)))
}

/// The planar geometry of a plan: the exact shortest paths of the `k` best homotopy classes
/// (around the obstacles as given), and the seeds around the inflated obstacles. In a wind:
/// the fastest paths, in the metric of the wind's bound ([`wind`]).
struct Seeds<'a> {
    model: &'a Model,
    start: [f64; 2],
    goal: [f64; 2],
    k: usize,
    exact: Vec<TimedPath>,
    /// The lower bound of a class missing from the `k` best (0 when fewer exist).
    beyond: f64,
    /// The plan's cancel flag, polled by the geometry.
    stop: Interrupt<'a>,
}

impl<'a> Seeds<'a> {
    fn new(model: &'a Model, k: usize, stop: Interrupt<'a>) -> Self {
        let (start, goal) = ([model.x0[0], model.x0[1]], [model.xf[0], model.xf[1]]);
        let mut geo = Self {
            model,
            start,
            goal,
            k,
            exact: Vec::new(),
            beyond: 0.0,
            stop,
        };
        let reach = 1.1 * dist(start, goal);
        geo.exact = geo.classes(&ellipses(model, 0.0), reach, Use::Bound);
        if geo.exact.len() == k {
            geo.beyond = geo.exact.iter().map(|p| geo.bound(p)).fold(0.0, f64::max);
        }
        geo
    }

    /// The `k` best classes among `obstacles` (shortest paths in still air, fastest in a wind).
    fn classes(&self, obstacles: &[Ellipse], reach: f64, purpose: Use) -> Vec<TimedPath> {
        let (start, goal, k, stop) = (self.start, self.goal, self.k, self.stop);
        match &self.model.wind {
            None => best_paths(start, goal, obstacles, k, reach, stop)
                .into_iter()
                .map(|path| TimedPath {
                    time: path.length,
                    path,
                })
                .collect(),
            Some(w) => wind::classes(self.model, w, obstacles, (k, reach), purpose, stop),
        }
    }

    /// The lower bound of the class of an exact path: its length lifted to 3D in still air,
    /// [`wind::class_bound`] in a wind.
    fn bound(&self, p: &TimedPath) -> f64 {
        match &self.model.wind {
            None => self.lift(p.path.length),
            Some(w) => wind::class_bound(self.model, w, p.time),
        }
    }

    /// The seeds around the obstacles inflated to `g = margin`.
    fn at(&self, margin: f64) -> Vec<GeoPath> {
        let (start, goal) = (self.start, self.goal);
        // Seeds around slightly inflated obstacles: a little longer than the exact paths.
        let longest = self.exact.iter().map(|p| p.path.length).fold(0.0, f64::max);
        let reach = if self.exact.len() == self.k {
            longest * (1.0 + margin)
        } else {
            1.1 * dist(start, goal)
        };
        self.classes(&ellipses(self.model, margin), reach, Use::Seed)
            .into_iter()
            .map(|p| p.path)
            .collect()
    }

    /// The seeds of every wide margin.
    fn wide(&self) -> Vec<GeoPath> {
        SEED_MARGINS[1..].iter().flat_map(|&m| self.at(m)).collect()
    }

    /// A planar length lifted to 3D for cylinders (climbing at constant rate).
    fn lift(&self, l: f64) -> f64 {
        let model = self.model;
        if model.d == 3 {
            geometry::path_length_3d_cylinders(l, model.xf[2] - model.x0[2])
        } else {
            l
        }
    }

    /// A lower bound per class: the exact shortest path of the class, lifted. A class missing
    /// from the `k` best has a shortest path at least as long as the `k`-th.
    fn bound_of(&self, sides: &[i8]) -> f64 {
        self.exact
            .iter()
            .find(|p| p.path.sides == sides)
            .map_or(self.beyond, |p| self.bound(p))
    }
}

/// Seeds grouped by homotopy class, in order of first appearance.
fn by_sides(seeds: impl IntoIterator<Item = GeoPath>) -> Vec<Class> {
    grouped(seeds, |s| &s.sides)
}

/// `union |= mask` (per obstacle).
fn add(union: &mut [bool], mask: &[bool]) {
    for (u, m) in union.iter_mut().zip(mask) {
        *u |= *m;
    }
}

/// Classes by increasing lower bound; each solved at the seed's k (from its wide seeds, into
/// `wide` on first need, when its tight ones fail) and k-refined unless it cannot win: its
/// bound is at or above the best refined time (skipped unless the alternatives are asked
/// for), or its unrefined time exceeds the best refined one by more than 1.5× the best one's
/// own gain (kept unrefined, as an alternative; refinement lowers a flight time by about the
/// same amount in every class).
fn by_bound(
    settings: &Settings,
    cx: &mut Context,
    geo: &Seeds,
    classes: &[Class],
    wide: &mut Option<Vec<GeoPath>>,
    union: &mut [bool],
) -> Vec<Candidate> {
    let model = cx.model;
    let mut order: Vec<(usize, f64)> = classes
        .iter()
        .enumerate()
        .map(|(j, (sides, _))| (j, geo.bound_of(sides)))
        .collect();
    order.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut out: Vec<Candidate> = Vec::new();
    let mut best: Option<(f64, f64)> = None; // (refined tf, gain)
    for (index, bound) in order {
        if cx.cancelled() {
            break;
        }
        if !settings.alternatives && best.is_some_and(|(tf, _)| bound >= tf) {
            break;
        }
        let (sides, seeds) = &classes[index];
        let mut mask = near_seeds(model, seeds);
        let mut solved = solve_class(cx, seeds, &mut mask);
        if solved.is_none() && !cx.cancelled() {
            let wide = wide.get_or_insert_with(|| geo.wide());
            solved = solve_wide(cx, wide, sides, &mut mask);
        }
        add(union, &mask);
        let Some(o) = solved else {
            continue;
        };
        let o = refine_if_it_can_win(settings, cx, o, &mut best);
        out.push(Candidate {
            outcome: o,
            info: info(CandidateSource::Homotopy, index, sides.clone()),
        });
    }
    out
}

/// The class `sides` from its seeds among `wide`, their near obstacles added to `mask`.
fn solve_wide(
    cx: &mut Context,
    wide: &[GeoPath],
    sides: &[i8],
    mask: &mut [bool],
) -> Option<continuation::Outcome> {
    let seeds: Vec<GeoPath> = wide.iter().filter(|p| p.sides == *sides).cloned().collect();
    if seeds.is_empty() {
        return None;
    }
    add(mask, &near_seeds(cx.model, &seeds));
    solve_class(cx, &seeds, mask)
}

/// No class worked: the classes that only the wide margin has (numbered after `classes`),
/// each k-refined.
fn wide_only(
    settings: &Settings,
    cx: &mut Context,
    classes: &[Class],
    wide: Vec<GeoPath>,
    union: &mut [bool],
) -> Vec<Candidate> {
    let model = cx.model;
    let new = |seed: &GeoPath| !classes.iter().any(|(s, _)| *s == seed.sides);
    let extra = by_sides(wide.into_iter().filter(new));
    let mut solved = Vec::new();
    for (j, (sides, seeds)) in extra.into_iter().enumerate() {
        let mut mask = near_seeds(model, &seeds);
        if let Some(o) = solve_class(cx, &seeds, &mut mask) {
            let index = classes.len() + j;
            solved.push((o, info(CandidateSource::Homotopy, index, sides)));
        }
        add(union, &mask);
    }
    refine_winners(settings, cx, solved)
}

/// One homotopy class from its seeds (each from `k = initial_k`, then larger), with the
/// obstacles of `mask` in the penalty: the first converged answer certified feasible against
/// every obstacle. A left-out obstacle that it approaches joins `mask` and the class is
/// solved again; if the plan is cancelled meanwhile, the first converged answer is the
/// class's answer when it is certified feasible (a best so far).
pub(super) fn solve_class(
    cx: &mut Context,
    seeds: &[GeoPath],
    mask: &mut [bool],
) -> Option<continuation::Outcome> {
    let model = cx.model;
    let p = model.obstacles.len();
    let mut pending: Option<continuation::Outcome> = None;
    let stopped = |pending: Option<continuation::Outcome>| pending.filter(|o| certified(model, o));
    'again: loop {
        for seed in seeds {
            for factor in SEED_K_FACTORS {
                if cx.cancelled() {
                    return stopped(pending);
                }
                let params = Parameters {
                    sigma: mask.iter().map(|&a| a.then_some(1.0)).collect(),
                    k: vec![cx.settings.initial_k * factor; p],
                };
                let guess = seed_guess(model, seed, &params);
                let Some((sol, last, totals)) = continuation::solve_from_guess(cx, guess, &params)
                else {
                    continue;
                };
                let near = approached(model, &sol, &params);
                if !near.is_empty() {
                    for i in near {
                        mask[i] = true;
                    }
                    if pending.is_none() {
                        pending = Some(outcome(model, sol, params, last, totals));
                    }
                    continue 'again;
                }
                if continuation::certified_clearance(model, &sol) < 0.0 {
                    continue;
                }
                return Some(outcome(model, sol, params, last, totals));
            }
        }
        return None;
    }
}

/// Per obstacle: whether some seed path comes within `g < G_PRUNE` of it (exact minimum of
/// `q` over each segment of the polylines).
///
/// The segments go in runs of [`RUN`], each with its bounding box; a run whose box is farther
/// than `r + 1e-9 · (r + |c| + |box|)` from the obstacle's centre `c` is skipped: each of its
/// segments is at least that far (it lies in the box), so its computed distance exceeds `r`
/// (the rounding of either distance is a few ulps of those magnitudes) and the segment would
/// be skipped one by one. The same answer.
pub(super) fn near_seeds(model: &Model, seeds: &[GeoPath]) -> Vec<bool> {
    let q_max = 1.0 + G_PRUNE;
    let runs: Vec<(&[[f64; 2]], [f64; 4])> = seeds
        .iter()
        .flat_map(|seed| {
            let last = seed.points.len().saturating_sub(1);
            (0..last).step_by(RUN).map(move |k| {
                let pts = &seed.points[k..(k + RUN + 1).min(last + 1)];
                (pts, bounding_box(pts))
            })
        })
        .collect();
    model
        .obstacles
        .iter()
        .map(|q| {
            // Bounding circle of the region q < q_max (radius largest axis · sqrt(q_max)).
            let r = q.semi_axes[0].max(q.semi_axes[1]) * q_max.sqrt();
            let c = [q.center[0], q.center[1]];
            runs.iter().any(|(pts, bx)| {
                let scale =
                    r + c[0].abs().max(c[1].abs()) + bx.iter().fold(0.0, |m, v| v.abs().max(m));
                if box_distance(c, bx) > r + 1e-9 * scale {
                    return false;
                }
                pts.windows(2).any(|w| {
                    if segment_distance(c, w[0], w[1]) > r {
                        return false;
                    }
                    let (a, b) = ([w[0][0], w[0][1], 0.0], [w[1][0], w[1][1], 0.0]);
                    q.chord_min(&a[..q.dim], &b[..q.dim]).0 < q_max
                })
            })
        })
        .collect()
}

/// Segments per run of [`near_seeds`].
const RUN: usize = 32;

/// `[x_min, y_min, x_max, y_max]` of some points.
fn bounding_box(pts: &[[f64; 2]]) -> [f64; 4] {
    pts.iter().fold(
        [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ],
        |b, p| {
            [
                b[0].min(p[0]),
                b[1].min(p[1]),
                b[2].max(p[0]),
                b[3].max(p[1]),
            ]
        },
    )
}

/// Euclidean distance from `c` to the box `b` (0 inside).
fn box_distance(c: [f64; 2], b: &[f64; 4]) -> f64 {
    let dx = (b[0] - c[0]).max(c[0] - b[2]).max(0.0);
    let dy = (b[1] - c[1]).max(c[1] - b[3]).max(0.0);
    dx.hypot(dy)
}

/// Euclidean distance from `c` to the segment `a → b`.
fn segment_distance(c: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (c, a) = (V2::from(c), V2::from(a));
    let v = V2::from(b) - a;
    let vv = v.norm_squared();
    let u = if vv > 0.0 {
        ((c - a).dot(&v) / vv).clamp(0.0, 1.0)
    } else {
        0.0
    };
    length(a + v * u - c)
}

/// A BVP guess from a planar path: `x` uniform in arc length (3D: `z` climbing linearly),
/// `tf` = path length ([`guess_along`]).
fn seed_guess(model: &Model, seed: &GeoPath, params: &Parameters) -> Guess {
    if let Some(w) = &model.wind {
        return wind::seed_guess(model, w, seed, params);
    }
    let d = model.d;
    let pts = seed.resample_with_headings(SEED_POINTS);
    let dz = if d == 3 {
        model.xf[2] - model.x0[2]
    } else {
        0.0
    };
    let total = seed.length.hypot(dz);
    guess_along(model, params, total, |j, s, y| {
        let (p, h) = pts[j];
        y[0] = p[0];
        y[1] = p[1];
        let mut dir = [
            h.cos() * seed.length / total,
            h.sin() * seed.length / total,
            0.0,
        ];
        if d == 3 {
            y[2] = model.x0[2] + s * dz;
            dir[2] = dz / total;
        }
        dir
    })
}
