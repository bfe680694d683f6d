//! Strategy `global` (beyond the paper) and the geometric lower bound.
//!
//! For 2D scenarios and 3D scenarios with only vertical cylinders, the exact shortest path
//! among the obstacles (tangent visibility graph, [`crate::geometry`]) gives
//!
//! * a certified lower bound on the flight time, `L_min / V` (at constant speed and free
//!   heading, no trajectory can be faster), and
//! * seeds: the shortest path of each of the best few homotopy classes, computed around the
//!   obstacles inflated to `g = seed_margin`, turned into a BVP guess (position from the path,
//!   costate `λ = −(1 + P) · heading`, `tf` from its length). Each seed is solved directly at
//!   full obstacle size (from `k = initial_k`, or from a larger, safer `k` when that fails),
//!   then k-refined toward `k_floor`; the best feasible answer wins.
//!
//! For 3D scenarios with ellipsoids, the seeds are the best few distinct routes of a 3D
//! roadmap ([`crate::geometry::roadmap3d`]: points on the slightly inflated obstacle surfaces,
//! visibility edges, Dijkstra and penalised rounds for the next-best routes round / over /
//! between the obstacles), computed around the obstacles inflated to `g = seed_margin`,
//! each turned into a BVP guess the same way, solved at full size and k-refined; plus the
//! results of both paper strategies, each k-refined. The best feasible answer wins.
use crate::bvp::{Guess, Solution, Statistics};
use crate::continuation::{self, Context, Growth, Parameters, StepReport, Totals};
use crate::geometry::roadmap3d::{self, Obstacle3, Route3};
use crate::geometry::{self, Ellipse, GeoPath};
use crate::model::clearance::PathPolynomials;
use crate::model::Model;

use super::{CandidateInfo, CandidateSource, Settings};

/// Seeds are computed around the obstacles inflated to these values of `g` (axes × `sqrt(1 + m)`),
/// so that the guess lies strictly inside the penalty's domain. The tight margin keeps narrow
/// gaps open; the wide one starts closer to where the penalty puts the path. Each homotopy class
/// is tried with the tight seed first, then the wide one.
const SEED_MARGINS: [f64; 2] = [0.05, 0.25];
/// Mesh points of a seed guess.
const SEED_POINTS: usize = 81;
/// Multiples of `initial_k` tried in turn for a seed that does not converge at `initial_k`.
const SEED_K_FACTORS: [f64; 3] = [1.0, 4.0, 16.0];
/// An obstacle whose `g` stays ≥ this on every seed path of a homotopy class (about one radius
/// clear of its boundary) is left out of that class's penalty (planar case): its term would
/// bend the path by less than the penalty's own bias, and costs an evaluation per mesh point.
const G_PRUNE: f64 = 3.0;
/// A pruned obstacle whose certified `min g` on a solution falls below this is put back into
/// the penalty and the solve repeated (never only checked).
const G_READD: f64 = 1.5;
/// A 3D roadmap route whose length exceeds the best converged candidate's flight time by more
/// than this fraction is not solved (its class would have to be that much shorter than the
/// route around the slightly inflated obstacles to win).
const ROUTE_SLACK: f64 = 0.03;
/// `global` also runs the paper's strategies when its best own candidate is further than this
/// (relative) above the exact lower bound, or when it has none.
const PAPER_FALLBACK_GAP: f64 = 1e-3;

/// Whether the geometry module gives exact answers for this model (2D, or 3D with only
/// vertical cylinders).
pub fn planar(model: &Model) -> bool {
    model.d == 2 || model.obstacles.iter().all(|q| q.cylinder)
}

/// The obstacles as given, as the geometry's ellipses (xy cross-sections), inflated to
/// `g = inflate`.
fn ellipses(model: &Model, inflate: f64) -> Vec<Ellipse> {
    model
        .original
        .iter()
        .map(|q| Ellipse::from(q).inflated(inflate))
        .collect()
}

/// The shortest obstacle-free path length in the internal frame (`None` when not planar or
/// unreachable). Its ratio to the internal `tf` is the optimality gap.
pub fn shortest_length(model: &Model) -> Option<f64> {
    if !planar(model) {
        return None;
    }
    let (start, goal) = ([model.x0[0], model.x0[1]], [model.xf[0], model.xf[1]]);
    let all = ellipses(model, 0.0);
    let path = within_reach(start, goal, &all, 1.1 * dist(start, goal), |sub| {
        let p = geometry::shortest_path(start, goal, sub)?;
        let reach = p.length.max(p.polyline_length());
        Some((vec![p], reach))
    })?
    .pop()?;
    Some(if model.d == 3 {
        geometry::path_length_3d_cylinders(path.length, model.xf[2] - model.x0[2])
    } else {
        path.length
    })
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Geometry on the obstacles within reach only, exactly: `solve(sub)` on the ellipses whose
/// bounding circle meets the focal ellipse `|p − start| + |p − goal| ≤ reach` (no path of
/// length ≤ `reach` can touch the others) returns paths and the largest length among them;
/// if that is ≤ `reach`, every path lies in the focal ellipse, so avoids the left-out
/// obstacles too, and the answer is the one on the whole set (shortest paths, best homotopy
/// classes: a class of the whole set whose shortest path is within reach is one of the
/// subset's). Otherwise `reach` grows and the subset with it, up to the whole set. The
/// paths' `sides` are recomputed against the whole set. `None` when `solve` finds nothing on
/// a subset (a relaxation: nothing on the whole set either).
fn within_reach(
    start: [f64; 2],
    goal: [f64; 2],
    all: &[Ellipse],
    mut reach: f64,
    mut solve: impl FnMut(&[Ellipse]) -> Option<(Vec<GeoPath>, f64)>,
) -> Option<Vec<GeoPath>> {
    loop {
        let sub: Vec<Ellipse> = all
            .iter()
            .filter(|e| {
                let r = e.semi_axes[0].max(e.semi_axes[1]);
                dist(e.center, start) + dist(e.center, goal) - 2.0 * r <= reach
            })
            .cloned()
            .collect();
        if sub.len() == all.len() {
            return solve(all).map(|(p, _)| p);
        }
        let (mut paths, longest) = solve(&sub)?;
        if longest <= reach {
            for p in &mut paths {
                p.sides = geometry::polyline_sides(start, goal, all, &p.points);
            }
            return Some(paths);
        }
        reach = longest.max(1.5 * reach);
    }
}

/// [`geometry::best_paths_by_homotopy`] on the obstacles within reach of the paths it returns
/// (see [`within_reach`]): the same answer, at a fraction of the cost in a large field.
/// `reach` is the first guess of the longest length (grown as needed).
fn best_paths(
    start: [f64; 2],
    goal: [f64; 2],
    all: &[Ellipse],
    k: usize,
    reach: f64,
) -> Vec<GeoPath> {
    within_reach(start, goal, all, reach, |sub| {
        let paths = geometry::best_paths_by_homotopy(start, goal, sub, k);
        if paths.is_empty() {
            return None;
        }
        // Fewer than k classes may mean that the subset lacks some: grow it.
        let longest = if paths.len() < k {
            f64::INFINITY
        } else {
            paths
                .iter()
                .map(|p| p.length.max(p.polyline_length()))
                .fold(0.0, f64::max)
        };
        Some((paths, longest))
    })
    .unwrap_or_default()
}

/// One local minimum found by `global`.
pub struct Candidate {
    pub outcome: continuation::Outcome,
    /// Where it comes from (its `sides`: homotopy signature of the seed in the planar case,
    /// empty otherwise).
    pub info: CandidateInfo,
}

fn info(source: CandidateSource, index: usize, sides: Vec<i8>) -> CandidateInfo {
    CandidateInfo {
        source,
        index,
        sides,
    }
}

/// Run strategy `global`: candidates sorted by flight time (best first), empty if none
/// converged to a feasible answer; the work totals of every solve it made; and
/// [`shortest_length`] (computed on the way).
///
/// The paper's strategies (each k-refined) are candidates too whenever the own candidates do
/// not come within [`PAPER_FALLBACK_GAP`] of the exact lower bound (or there is none, or the
/// case is 3D with ellipsoids, which has no exact bound): the answer is never worse than
/// theirs. The cancel flag is polled between candidates (and inside every solve).
pub fn run(settings: &Settings, cx: &mut Context) -> (Vec<Candidate>, Totals, Option<f64>) {
    run_with(settings, PAPER_FALLBACK_GAP, cx)
}

/// [`run`] with the gap above which the paper's strategies join.
fn run_with(
    settings: &Settings,
    fallback_gap: f64,
    cx: &mut Context,
) -> (Vec<Candidate>, Totals, Option<f64>) {
    let model = cx.model;
    let mut all = Totals::default();
    let observer = &mut *cx.observer;
    let mut counting = |r: &StepReport| {
        all.add(r.stats);
        observer(r);
    };
    let cx = &mut Context {
        model,
        settings: cx.settings,
        bvp: cx.bvp,
        cancel: cx.cancel,
        observer: &mut counting,
    };
    let planar = planar(model);
    let p = model.obstacles.len();
    // Obstacles in the penalty of the paper's strategies: those near a seed (planar case).
    let mut union = vec![!planar; p];
    // The seeded solves penalise the obstacles as given: the paper's remedy for a centre on
    // the straight line (moved and enlarged obstacles) is for growing them from points, and an
    // enlarged obstacle could swallow a seed that hugs the original.
    let own = Model {
        obstacles: model.original.clone(),
        adjustments: Vec::new(),
        ..model.clone()
    };
    let (mut out, bound) = if planar {
        planar_candidates(settings, &mut cx.with_model(&own), &mut union)
    } else {
        // 3D with ellipsoids: seeds from the 3D roadmap, solved at full size and k-refined.
        (roadmap_candidates(settings, &mut cx.with_model(&own)), None)
    };
    // Only certified-feasible candidates compete: an infeasible one must not hide a feasible
    // one (the paper candidates below are certified as they are made).
    out.retain(|c| certified(model, &c.outcome));
    let best = out
        .iter()
        .map(|c| tf_of(&c.outcome))
        .fold(f64::INFINITY, f64::min);
    let close = bound.is_some_and(|b| best <= b * (1.0 + fallback_gap));
    if !close {
        if out.is_empty() && planar {
            // No seed worked: the paper's strategies see every obstacle.
            union = vec![true; p];
        }
        for growth in [Growth::Sequential, Growth::Simultaneous] {
            if cx.cancelled() {
                break;
            }
            if let Some(c) = paper_candidate(settings, cx, growth, &union, best) {
                out.push(c);
            }
        }
    }
    out.sort_by(|a, b| tf_of(&a.outcome).total_cmp(&tf_of(&b.outcome)));
    if !planar {
        // Several seeds may converge to one local minimum: report it once.
        out.dedup_by(|b, a| {
            let (ta, tb) = (tf_of(&a.outcome), tf_of(&b.outcome));
            (tb - ta).abs() <= 1e-7 * ta
        });
    }
    for c in &mut out {
        // An obstacle left out of the penalty is reported with k = 0.
        let params = &mut c.outcome.parameters;
        for (k, s) in params.k.iter_mut().zip(&params.sigma) {
            if s.is_none() {
                *k = 0.0;
            }
        }
    }
    (out, all, bound)
}

/// One of the paper's strategies as a candidate of `global`: run on the obstacles of `keep`
/// (the others are left out of the penalty), k-refined unless it is no better than `own_best`
/// as it stands; certified against every obstacle, and
/// re-run with any left-out obstacle that the result approaches put back.
fn paper_candidate(
    settings: &Settings,
    cx: &mut Context,
    growth: Growth,
    keep: &[bool],
    own_best: f64,
) -> Option<Candidate> {
    let model = cx.model;
    let source = match growth {
        Growth::Simultaneous => CandidateSource::Simultaneous,
        Growth::Sequential => CandidateSource::Sequential,
    };
    let mut keep = keep.to_vec();
    loop {
        if cx.cancelled() {
            return None;
        }
        let index: Vec<usize> = (0..keep.len()).filter(|&i| keep[i]).collect();
        let sub = sub_model(model, &index);
        let cx = &mut cx.with_model(&sub);
        let o = continuation::run(cx, growth);
        if o.failure.is_some() {
            return None;
        }
        // Already beaten as the paper strategy gives it: no need to refine it to stay never
        // worse than the paper (on 20 held-out 3D scenarios the answers stay within 1e-9).
        let o = if tf_of(&o) >= own_best {
            o
        } else {
            refine(settings, cx, o)?
        };
        let o = widen(model, &index, o);
        let sol = o.solution.as_ref()?;
        let near = approached(model, sol, &o.parameters);
        if near.is_empty() {
            if continuation::certified_clearance(model, sol) < 0.0 {
                return None;
            }
            return Some(Candidate {
                outcome: o,
                info: info(source, 0, Vec::new()),
            });
        }
        for i in near {
            keep[i] = true;
        }
    }
}

/// The model restricted to the obstacles `index` (in that order).
fn sub_model(model: &Model, index: &[usize]) -> Model {
    if index.len() == model.obstacles.len() {
        return model.clone();
    }
    Model {
        obstacles: index.iter().map(|&i| model.obstacles[i].clone()).collect(),
        original: index.iter().map(|&i| model.original[i].clone()).collect(),
        adjustments: Vec::new(),
        ..model.clone()
    }
}

/// An outcome on `sub_model(model, index)` as one on `model`: the obstacles left out are absent
/// (σ = None) with N = 0.
fn widen(model: &Model, index: &[usize], o: continuation::Outcome) -> continuation::Outcome {
    let p = model.obstacles.len();
    if index.len() == p {
        return o;
    }
    let mut sigma = vec![None; p];
    let mut k = vec![0.0; p];
    let mut n_steps = vec![0; p];
    for (j, &i) in index.iter().enumerate() {
        sigma[i] = o.parameters.sigma[j];
        k[i] = o.parameters.k[j];
        n_steps[i] = o.n_steps[j];
    }
    continuation::Outcome {
        parameters: Parameters { sigma, k },
        n_steps,
        failure: o.failure.map(|mut f| {
            f.obstacle = f.obstacle.map(|j| index[j]);
            f
        }),
        ..o
    }
}

/// The obstacles absent from `params` (left out of the penalty) that `sol` comes near:
/// certified `min g < G_READD`.
fn approached(model: &Model, sol: &Solution, params: &Parameters) -> Vec<usize> {
    if params.sigma.iter().all(Option::is_some) {
        return Vec::new();
    }
    let path = PathPolynomials::new(sol, model.d);
    (0..model.obstacles.len())
        .filter(|&i| {
            params.sigma[i].is_none() && {
                // NaN (a non-finite path) counts as near.
                let g = model.obstacles[i].certified_clearance(&path).lower;
                g.is_nan() || g < G_READD
            }
        })
        .collect()
}

/// Per obstacle: whether some seed path comes within `g < G_PRUNE` of it (exact minimum of
/// `q` over each segment of the polylines).
fn near_seeds(model: &Model, seeds: &[GeoPath]) -> Vec<bool> {
    let q_max = 1.0 + G_PRUNE;
    model
        .obstacles
        .iter()
        .map(|q| {
            // Bounding circle of the region q < q_max (radius largest axis · sqrt(q_max)).
            let r = q.semi_axes[0].max(q.semi_axes[1]) * q_max.sqrt();
            let c = [q.center[0], q.center[1]];
            seeds.iter().any(|seed| {
                seed.points.windows(2).any(|w| {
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

/// Euclidean distance from `c` to the segment `a → b`.
fn segment_distance(c: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (vx, vy) = (b[0] - a[0], b[1] - a[1]);
    let vv = vx * vx + vy * vy;
    let u = if vv > 0.0 {
        (((c[0] - a[0]) * vx + (c[1] - a[1]) * vy) / vv).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a[0] + u * vx - c[0]).hypot(a[1] + u * vy - c[1])
}

/// Whether the outcome has a solution certified clear of every obstacle of `model`.
fn certified(model: &Model, o: &continuation::Outcome) -> bool {
    o.solution
        .as_ref()
        .is_some_and(|s| continuation::certified_clearance(model, s) >= 0.0)
}

fn tf_of(o: &continuation::Outcome) -> f64 {
    o.solution.as_ref().map_or(f64::INFINITY, Model::tf)
}

fn planar_candidates(
    settings: &Settings,
    cx: &mut Context,
    union: &mut [bool],
) -> (Vec<Candidate>, Option<f64>) {
    let model = cx.model;
    if cx.cancelled() {
        return (Vec::new(), None);
    }
    // A lower bound per class: the exact shortest path of the class (around the obstacles as
    // given), lifted to 3D for cylinders. A class missing from the `k` best has a shortest
    // path at least as long as the `k`-th.
    let (start, goal) = ([model.x0[0], model.x0[1]], [model.xf[0], model.xf[1]]);
    let k = settings.candidates;
    let exact = best_paths(
        start,
        goal,
        &ellipses(model, 0.0),
        k,
        1.1 * dist(start, goal),
    );
    // Seeds around slightly inflated obstacles: a little longer than the exact paths.
    let reach = |margin: f64| {
        let longest = exact.iter().map(|p| p.length).fold(0.0, f64::max);
        if exact.len() == k {
            longest * (1.0 + margin)
        } else {
            1.1 * dist(start, goal)
        }
    };
    let seeds_at =
        |margin: f64| best_paths(start, goal, &ellipses(model, margin), k, reach(margin));
    // Homotopy classes in order of first appearance at the tight margin, each with its seeds;
    // the wide margin's seeds are computed when a class fails with its tight ones.
    let mut classes: Vec<(Vec<i8>, Vec<GeoPath>)> = Vec::new();
    for seed in seeds_at(SEED_MARGINS[0]) {
        match classes.iter_mut().find(|(s, _)| *s == seed.sides) {
            Some((_, list)) => list.push(seed),
            None => classes.push((seed.sides.clone(), vec![seed])),
        }
    }
    let mut wide: Option<Vec<GeoPath>> = None;
    let lift = |l: f64| {
        if model.d == 3 {
            geometry::path_length_3d_cylinders(l, model.xf[2] - model.x0[2])
        } else {
            l
        }
    };
    let beyond = if exact.len() == k {
        exact.iter().map(|p| lift(p.length)).fold(0.0, f64::max)
    } else {
        0.0
    };
    let bound_of = |sides: &[i8]| {
        exact
            .iter()
            .find(|p| p.sides == sides)
            .map_or(beyond, |p| lift(p.length))
    };
    // Classes by increasing lower bound; each solved at the seed's k and k-refined unless it
    // cannot win: its bound is at or above the best refined time (skipped unless the
    // alternatives are asked for), or its unrefined time exceeds the best refined one by more
    // than 1.5× the best one's own gain (kept unrefined, as an alternative; refinement lowers a
    // flight time by about the same amount in every class).
    let mut order: Vec<(usize, f64)> = classes
        .iter()
        .enumerate()
        .map(|(j, (sides, _))| (j, bound_of(sides)))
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
            let wide = wide.get_or_insert_with(|| {
                SEED_MARGINS[1..]
                    .iter()
                    .flat_map(|&m| seeds_at(m))
                    .collect()
            });
            let seeds: Vec<GeoPath> = wide.iter().filter(|p| p.sides == *sides).cloned().collect();
            if !seeds.is_empty() {
                for (m, n) in mask.iter_mut().zip(near_seeds(model, &seeds)) {
                    *m |= n;
                }
                solved = solve_class(cx, &seeds, &mut mask);
            }
        }
        for (u, m) in union.iter_mut().zip(&mask) {
            *u |= *m;
        }
        let Some(o) = solved else {
            continue;
        };
        let o = refine_if_it_can_win(settings, cx, o, &mut best);
        out.push(Candidate {
            outcome: o,
            info: info(CandidateSource::Homotopy, index, sides.clone()),
        });
    }
    if out.is_empty() && !cx.cancelled() {
        // No class worked: the classes that only the wide margin has, each k-refined.
        let wide = wide.unwrap_or_else(|| {
            SEED_MARGINS[1..]
                .iter()
                .flat_map(|&m| seeds_at(m))
                .collect()
        });
        let mut extra: Vec<(Vec<i8>, Vec<GeoPath>)> = Vec::new();
        for seed in wide {
            if classes.iter().any(|(s, _)| *s == seed.sides) {
                continue;
            }
            match extra.iter_mut().find(|(s, _)| *s == seed.sides) {
                Some((_, list)) => list.push(seed),
                None => extra.push((seed.sides.clone(), vec![seed])),
            }
        }
        let mut solved = Vec::new();
        for (j, (sides, seeds)) in extra.into_iter().enumerate() {
            let mut mask = near_seeds(model, &seeds);
            if let Some(o) = solve_class(cx, &seeds, &mut mask) {
                let index = classes.len() + j;
                solved.push((o, info(CandidateSource::Homotopy, index, sides)));
            }
            for (u, m) in union.iter_mut().zip(&mask) {
                *u |= *m;
            }
        }
        out = refine_winners(settings, cx, solved);
    }
    (out, exact.first().map(|p| lift(p.length)))
}

/// One homotopy class from its seeds (each from `k = initial_k`, then larger), with the
/// obstacles of `mask` in the penalty: the first converged answer certified feasible against
/// every obstacle. A left-out obstacle that it approaches joins `mask` and the class is
/// solved again.
fn solve_class(
    cx: &mut Context,
    seeds: &[GeoPath],
    mask: &mut [bool],
) -> Option<continuation::Outcome> {
    let model = cx.model;
    let p = model.obstacles.len();
    'again: loop {
        for seed in seeds {
            for factor in SEED_K_FACTORS {
                if cx.cancelled() {
                    return None;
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

/// k-refines `o` unless it cannot win: refinement lowers a flight time by about the same
/// amount in every class, so an unrefined time above the best refined one by more than 1.5×
/// that one's own gain is kept as it is. `best` is (refined tf, its gain) so far.
fn refine_if_it_can_win(
    settings: &Settings,
    cx: &mut Context,
    o: continuation::Outcome,
    best: &mut Option<(f64, f64)>,
) -> continuation::Outcome {
    let tf0 = tf_of(&o);
    if !best.is_none_or(|(tf, gain)| tf0 - tf < 1.5 * gain) {
        return o;
    }
    let r = refine_checked(settings, cx, o);
    let tf = tf_of(&r);
    if best.is_none_or(|(b, _)| tf < b) {
        *best = Some((tf, tf0 - tf));
    }
    r
}

/// k-refine candidates in order of their unrefined flight time. Refinement lowers a flight
/// time by about the same amount in every class, so a candidate whose unrefined time exceeds
/// the best refined time by more than 1.5× the best one's own gain cannot win and is kept
/// unrefined (as an alternative).
fn refine_winners(
    settings: &Settings,
    cx: &mut Context,
    mut solved: Vec<(continuation::Outcome, CandidateInfo)>,
) -> Vec<Candidate> {
    solved.sort_by(|a, b| tf_of(&a.0).total_cmp(&tf_of(&b.0)));
    let mut out: Vec<Candidate> = Vec::new();
    let mut best: Option<(f64, f64)> = None; // (refined tf, gain)
    for (o, info) in solved {
        let o = refine_if_it_can_win(settings, cx, o, &mut best);
        out.push(Candidate { outcome: o, info });
    }
    out
}

/// k-refinement of a converged outcome whose left-out obstacles it does not approach; should
/// the refined path approach one, it joins the penalty (the unrefined path is clear of it, so
/// it is a valid guess) and the refinement is repeated; if that fails, the unrefined outcome.
fn refine_checked(
    settings: &Settings,
    cx: &mut Context,
    mut o: continuation::Outcome,
) -> continuation::Outcome {
    let model = cx.model;
    loop {
        let r = refine_outcome(settings, cx, o.clone());
        let Some(sol) = r.solution.as_ref() else {
            return o;
        };
        let near = approached(model, sol, &r.parameters);
        if near.is_empty() {
            return r;
        }
        let Some(base) = o.solution.as_ref() else {
            return o;
        };
        let mut params = o.parameters.clone();
        let k = params
            .k
            .iter()
            .copied()
            .fold(cx.settings.initial_k, f64::max);
        for i in near {
            params.sigma[i] = Some(1.0);
            params.k[i] = k;
        }
        let guess = Guess::from_solution(base);
        let Some((sol, last, totals)) = continuation::solve_from_guess(cx, guess, &params) else {
            return o;
        };
        if continuation::certified_clearance(model, &sol) < 0.0 {
            return o;
        }
        let mut next = outcome(model, sol, params, last, totals);
        next.totals += &o.totals;
        if !approached(
            model,
            next.solution.as_ref().expect("set"),
            &next.parameters,
        )
        .is_empty()
        {
            return o;
        }
        o = next;
    }
}

fn outcome(
    model: &Model,
    sol: Solution,
    parameters: Parameters,
    last: Statistics,
    totals: Totals,
) -> continuation::Outcome {
    continuation::Outcome {
        failure: None,
        solution: Some(sol),
        parameters,
        n_steps: vec![0; model.obstacles.len()],
        last,
        totals,
    }
}

/// k-refinement of a converged continuation outcome (used by every strategy when enabled).
pub fn refine_outcome(
    settings: &Settings,
    cx: &mut Context,
    o: continuation::Outcome,
) -> continuation::Outcome {
    let fallback = o.clone();
    refine(settings, cx, o).unwrap_or(fallback)
}

/// k-refinement of a converged outcome when enabled (it is by default for `global`).
fn refine(
    settings: &Settings,
    cx: &mut Context,
    mut o: continuation::Outcome,
) -> Option<continuation::Outcome> {
    let sol = o.solution.take()?;
    if !settings.k_refinement {
        o.solution = Some(sol);
        return Some(o);
    }
    let (sol, params, t, last) = continuation::refine_k(cx, sol, o.parameters.clone());
    o.parameters = params;
    if t.bvp_solves > 0 {
        o.last = last;
    }
    o.totals += &t;
    o.solution = Some(sol);
    Some(o)
}

/// A BVP guess from a planar path: `x` uniform in arc length (3D: `z` climbing linearly),
/// `λ = −(1 + P(x)) · direction` (so that `H = 1 + P − |λ| = 0`), `tf` = path length.
fn seed_guess(model: &Model, seed: &GeoPath, params: &Parameters) -> Guess {
    let d = model.d;
    let problem = params.problem(model);
    let pts = seed.resample_with_headings(SEED_POINTS);
    let dz = if d == 3 {
        model.xf[2] - model.x0[2]
    } else {
        0.0
    };
    let total = seed.length.hypot(dz);
    let mesh: Vec<f64> = (0..SEED_POINTS)
        .map(|j| j as f64 / (SEED_POINTS - 1) as f64)
        .collect();
    let l = model.layout();
    Guess::from_fn(l.n(), mesh, |s, y| {
        let j = ((s * (SEED_POINTS - 1) as f64).round() as usize).min(SEED_POINTS - 1);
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
        let scale = 1.0 + problem.penalty(l.pos(y)).max(0.0);
        for (lam, dir) in l.costate_mut(y).iter_mut().zip(dir) {
            *lam = -scale * dir;
        }
        l.set_tf(y, total);
    })
}

/// The model's obstacles (as the penalty sees them at full size) for the 3D roadmap, inflated
/// to `g = inflate`.
fn obstacles_3d(model: &Model, inflate: f64) -> Vec<Obstacle3> {
    model
        .obstacles
        .iter()
        .map(|q| Obstacle3::from(q).inflated(inflate))
        .collect()
}

/// Candidates of the 3D-with-ellipsoids case seeded by roadmap routes.
///
/// Every seed is solved at full size with a small budget (no mesh halving after a Newton
/// failure, at most 20 Newton iterations): a bad seed fails slowly with the full budget and a
/// good one converges in a few iterations. Phase 1: the routes around the obstacles inflated
/// by the tight margin, from `k = initial_k`, shortest first, skipping those longer than
/// [`ROUTE_SLACK`] above the best converged flight time. Phase 2 (only if phase 1 found nothing): the
/// routes of every seed margin, grouped by [`Route3::passes`], each class from its first seed
/// that converges to a feasible answer, at larger `k` too (nothing tried twice). Then
/// k-refinement best first, with the planar case's pruning rule.
fn roadmap_candidates(settings: &Settings, cx: &mut Context) -> Vec<Candidate> {
    let model = cx.model;
    if model.d != 3 || cx.cancelled() {
        return Vec::new();
    }
    let p = model.obstacles.len();
    // A seed either converges from its guess or is dropped: no mesh halvings after a Newton
    // failure, at most 20 iterations (the converging seeds need about 8–16).
    let seed_bvp = crate::bvp::Settings {
        max_newton_iterations: cx.bvp.max_newton_iterations.min(20),
        max_newton_halvings: 0,
        ..cx.bvp.clone()
    };
    let attempt = |cx: &mut Context, route: &Route3, factor: f64| {
        if cx.cancelled() {
            return None;
        }
        let params = Parameters {
            sigma: vec![Some(1.0); p],
            k: vec![cx.settings.initial_k * factor; p],
        };
        let guess = route_guess(model, route, &params);
        let (sol, last, totals) =
            continuation::solve_from_guess(&mut cx.with_bvp(&seed_bvp), guess, &params)?;
        if continuation::certified_clearance(model, &sol) < 0.0 {
            return None;
        }
        Some(outcome(model, sol, params, last, totals))
    };
    let routes_of = |margin: f64| {
        roadmap3d::best_routes(
            model.x0,
            model.xf,
            &obstacles_3d(model, margin),
            settings.candidates,
        )
    };
    let tight = routes_of(SEED_MARGINS[0]);
    let mut solved: Vec<(continuation::Outcome, usize)> = Vec::new();
    let mut best = f64::INFINITY;
    for (j, r) in tight.iter().enumerate() {
        // A route this much longer than a converged candidate is not worth its solve.
        if best < r.length * (1.0 - ROUTE_SLACK) {
            continue;
        }
        if let Some(o) = attempt(cx, r, 1.0) {
            best = best.min(tf_of(&o));
            solved.push((o, j));
        }
    }
    if solved.is_empty() {
        // Each class from its first seed that converges: the tight routes at larger k (they
        // failed at `initial_k` above), then the wide routes from `initial_k`.
        let wide = SEED_MARGINS[1..].iter().flat_map(|&m| routes_of(m));
        let classes = by_class(
            tight
                .into_iter()
                .map(|r| (r, 1))
                .chain(wide.map(|r| (r, 0))),
        );
        'class: for (j, routes) in classes.iter().enumerate() {
            for (route, tried) in routes {
                for &factor in &SEED_K_FACTORS[*tried..] {
                    if let Some(o) = attempt(cx, route, factor) {
                        solved.push((o, j));
                        continue 'class;
                    }
                }
            }
        }
    }
    solved.sort_by(|a, b| tf_of(&a.0).total_cmp(&tf_of(&b.0)));
    // Several seeds may converge to one local minimum: keep it once.
    solved.dedup_by(|b, a| (tf_of(&b.0) - tf_of(&a.0)).abs() <= 1e-7 * tf_of(&a.0));
    let solved = solved
        .into_iter()
        .map(|(o, j)| (o, info(CandidateSource::Roadmap, j, Vec::new())))
        .collect();
    refine_winners(settings, cx, solved)
}

/// Routes grouped by [`Route3::passes`] (in order of first appearance), each with a tag.
fn by_class<T>(routes: impl Iterator<Item = (Route3, T)>) -> Vec<Vec<(Route3, T)>> {
    let mut classes: Vec<Vec<(Route3, T)>> = Vec::new();
    for (r, tag) in routes {
        match classes.iter_mut().find(|c| c[0].0.passes == r.passes) {
            Some(list) => list.push((r, tag)),
            None => classes.push(vec![(r, tag)]),
        }
    }
    classes
}

/// A BVP guess from a 3D polyline: `x` uniform in arc length, `λ = −(1 + P(x)) · direction`,
/// `tf` = route length.
fn route_guess(model: &Model, route: &Route3, params: &Parameters) -> Guess {
    let l = model.layout();
    let problem = params.problem(model);
    let pts = route.resample_with_directions(SEED_POINTS);
    let mesh: Vec<f64> = (0..SEED_POINTS)
        .map(|j| j as f64 / (SEED_POINTS - 1) as f64)
        .collect();
    Guess::from_fn(l.n(), mesh, |s, y| {
        let j = ((s * (SEED_POINTS - 1) as f64).round() as usize).min(SEED_POINTS - 1);
        let (p, dir) = pts[j];
        l.pos_mut(y).copy_from_slice(&p[..l.dim]);
        let scale = 1.0 + problem.penalty(l.pos(y)).max(0.0);
        for (lam, dir) in l.costate_mut(y).iter_mut().zip(dir) {
            *lam = -scale * dir;
        }
        l.set_tf(y, route.length);
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use std::sync::atomic::AtomicBool;

    /// `f` with a context on `model` with the default settings and no observer.
    fn with_context<T>(model: &Model, f: impl FnOnce(&mut Context) -> T) -> T {
        f(&mut Context {
            model,
            settings: &continuation::Settings::default(),
            bvp: &crate::bvp::Settings::default(),
            cancel: &AtomicBool::new(false),
            observer: &mut |_| {},
        })
    }

    fn ex1() -> Model {
        let text =
            std::fs::read_to_string(format!("{}/scenarios/ex1.json", env!("CARGO_MANIFEST_DIR")))
                .unwrap();
        let sc = Scenario::from_json(&text).unwrap();
        Model::new(&sc.start, &sc.goal, sc.speed, &sc.obstacles, 0.05)
    }

    /// Pruning is never a way to ignore an obstacle: started with every obstacle left out of
    /// the penalty, a class is re-solved with each obstacle its solution approaches put back,
    /// until the solution comes near none of those still left out.
    #[test]
    fn left_out_obstacles_that_the_path_approaches_are_put_back() {
        let model = ex1();
        let (start, goal) = ([model.x0[0], model.x0[1]], [model.xf[0], model.xf[1]]);
        let reach = 1.1 * dist(start, goal);
        let seeds = best_paths(start, goal, &ellipses(&model, SEED_MARGINS[0]), 1, reach);
        let near = near_seeds(&model, &seeds);
        assert!(
            near.iter().any(|&n| n),
            "ex1's shortest path passes near obstacles"
        );
        let mut mask = vec![false; model.obstacles.len()];
        let o = with_context(&model, |cx| solve_class(cx, &seeds, &mut mask))
            .expect("ex1's best class converges");
        let sol = o.solution.as_ref().unwrap();
        assert!(mask.iter().any(|&m| m), "some obstacle was put back");
        for (i, &m) in mask.iter().enumerate() {
            assert_eq!(o.parameters.sigma[i].is_some(), m, "obstacle {i}");
        }
        assert!(approached(&model, sol, &o.parameters).is_empty());
        assert!(continuation::certified_clearance(&model, sol) >= 0.0);
    }

    /// The geometry on the obstacles within reach gives the same shortest path, and the same
    /// homotopy classes with the same signatures, as on the whole set.
    #[test]
    fn geometry_within_reach_is_the_geometry_of_the_whole_set() {
        let model = ex1();
        let (start, goal) = ([model.x0[0], model.x0[1]], [model.xf[0], model.xf[1]]);
        // ex1's obstacles plus far ones that no short path comes near.
        let mut all = ellipses(&model, 0.0);
        for j in 0..40 {
            let t = j as f64 * 0.37;
            all.push(Ellipse::new(
                [3.0 + 0.1 * t.cos(), -2.0 - 0.05 * j as f64],
                [0.02, 0.03],
                t,
            ));
        }
        let exact = geometry::best_paths_by_homotopy(start, goal, &all, 4);
        let reach = best_paths(start, goal, &all, 4, 1.1 * dist(start, goal));
        assert_eq!(exact.len(), reach.len());
        for (a, b) in exact.iter().zip(&reach) {
            assert!((a.length - b.length).abs() <= 1e-12 * a.length);
            assert_eq!(a.sides, b.sides);
        }
    }

    /// When the own candidates are not within the fallback gap of the bound (here: a gap of
    /// −1, never met), the paper's strategies run too, certified, and the best of all comes
    /// first.
    #[test]
    fn the_paper_strategies_join_when_the_own_candidates_are_not_close() {
        let model = ex1();
        let settings = Settings::default();
        let (close, _, bound) = with_context(&model, |cx| run(&settings, cx));
        assert_eq!(bound, shortest_length(&model));
        assert!(close
            .iter()
            .all(|c| c.info.source == CandidateSource::Homotopy));
        let (all, _, _) = with_context(&model, |cx| run_with(&settings, -1.0, cx));
        for source in [CandidateSource::Sequential, CandidateSource::Simultaneous] {
            let c = all.iter().find(|c| c.info.source == source).expect("ran");
            let sol = c.outcome.solution.as_ref().unwrap();
            assert!(continuation::certified_clearance(&model, sol) >= 0.0);
        }
        let tf: Vec<f64> = all.iter().map(|c| tf_of(&c.outcome)).collect();
        assert!(tf.windows(2).all(|w| w[0] <= w[1]), "{tf:?}");
        assert_eq!(tf[0], tf_of(&close[0].outcome));
    }
}
