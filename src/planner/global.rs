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
use std::sync::atomic::AtomicBool;

use crate::bvp::{Guess, Solution, Statistics};
use crate::continuation::{self, Parameters, Settings, StepReport, Strategy, Totals};
use crate::geometry::roadmap3d::{self, Obstacle3, Route3};
use crate::geometry::{self, Ellipse, GeoPath};
use crate::model::Model;

/// Seeds are computed around the obstacles inflated to these values of `g` (axes × `sqrt(1 + m)`),
/// so that the guess lies strictly inside the penalty's domain. The tight margin keeps narrow
/// gaps open; the wide one starts closer to where the penalty puts the path. Each homotopy class
/// is tried with the tight seed first, then the wide one.
const SEED_MARGINS: [f64; 2] = [0.05, 0.25];
/// Mesh points of a seed guess.
const SEED_POINTS: usize = 81;
/// Multiples of `initial_k` tried in turn for a seed that does not converge at `initial_k`.
const SEED_K_FACTORS: [f64; 3] = [1.0, 4.0, 16.0];

/// Whether the geometry module gives exact answers for this model (2D, or 3D with only
/// vertical cylinders).
pub fn planar(model: &Model) -> bool {
    model.d == 2 || model.obstacles.iter().all(|q| q.cylinder)
}

fn ellipses(model: &Model, inflate: f64) -> Vec<Ellipse> {
    let f = (1.0 + inflate).sqrt();
    model
        .original
        .iter()
        .map(|q| {
            Ellipse::new(
                [q.center[0], q.center[1]],
                [q.semi_axes[0] * f, q.semi_axes[1] * f],
                q.rotation,
            )
        })
        .collect()
}

/// The shortest obstacle-free path length in the internal frame (`None` when not planar or
/// unreachable). Its ratio to the internal `tf` is the optimality gap.
pub fn shortest_length(model: &Model) -> Option<f64> {
    if !planar(model) {
        return None;
    }
    let path = geometry::shortest_path(
        [model.x0[0], model.x0[1]],
        [model.xf[0], model.xf[1]],
        &ellipses(model, 0.0),
    )?;
    Some(if model.d == 3 {
        geometry::path_length_3d_cylinders(path.length, model.xf[2] - model.x0[2])
    } else {
        path.length
    })
}

/// One local minimum found by `global`.
pub struct Candidate {
    pub outcome: continuation::Outcome,
    /// Homotopy signature of the seed (planar case), empty otherwise.
    pub sides: Vec<i8>,
}

/// Run strategy `global`: candidates sorted by flight time (best first), empty if none
/// converged to a feasible answer; and the work totals of every solve it made.
pub fn run(
    model: &Model,
    settings: &Settings,
    cancel: &AtomicBool,
    observer: &mut dyn FnMut(&StepReport),
) -> (Vec<Candidate>, Totals) {
    let mut all = Totals::default();
    let mut counting = |r: &StepReport| {
        all.add(r.stats);
        observer(r);
    };
    let observer: &mut dyn FnMut(&StepReport) = &mut counting;
    let mut out = if planar(model) {
        planar_candidates(model, settings, cancel, observer)
    } else {
        Vec::new()
    };
    if !planar(model) {
        // 3D with ellipsoids: seeds from the 3D roadmap, solved at full size and k-refined.
        out = roadmap_candidates(model, settings, cancel, observer);
    }
    if out.is_empty() || !planar(model) {
        // 3D with ellipsoids (or no planar seed worked): both paper strategies, k-refined.
        for strategy in [Strategy::Sequential, Strategy::Simultaneous] {
            let s = Settings {
                strategy,
                ..settings.clone()
            };
            let o = continuation::run(model, &s, cancel, observer);
            if o.failure.is_none() {
                if let Some(c) = refine(model, settings, o, cancel, observer) {
                    out.push(Candidate {
                        outcome: c,
                        sides: Vec::new(),
                    });
                }
            }
        }
    }
    // Only certified-feasible candidates compete: an infeasible one must not hide a feasible one.
    out.retain(|c| {
        c.outcome
            .solution
            .as_ref()
            .is_some_and(|s| continuation::certified_clearance(model, s) >= 0.0)
    });
    out.sort_by(|a, b| tf_of(&a.outcome).total_cmp(&tf_of(&b.outcome)));
    if !planar(model) {
        // Several seeds may converge to one local minimum: report it once.
        out.dedup_by(|b, a| {
            let (ta, tb) = (tf_of(&a.outcome), tf_of(&b.outcome));
            (tb - ta).abs() <= 1e-7 * ta
        });
    }
    (out, all)
}

fn tf_of(o: &continuation::Outcome) -> f64 {
    o.solution
        .as_ref()
        .map_or(f64::INFINITY, |s| s.values[s.n - 1])
}

fn planar_candidates(
    model: &Model,
    settings: &Settings,
    cancel: &AtomicBool,
    observer: &mut dyn FnMut(&StepReport),
) -> Vec<Candidate> {
    // Homotopy classes in order of first appearance, each with its seeds (tight margin first).
    let mut classes: Vec<(Vec<i8>, Vec<GeoPath>)> = Vec::new();
    for margin in SEED_MARGINS {
        let seeds = geometry::best_paths_by_homotopy(
            [model.x0[0], model.x0[1]],
            [model.xf[0], model.xf[1]],
            &ellipses(model, margin),
            settings.candidates,
        );
        for seed in seeds {
            match classes.iter_mut().find(|(s, _)| *s == seed.sides) {
                Some((_, list)) => list.push(seed),
                None => classes.push((seed.sides.clone(), vec![seed])),
            }
        }
    }
    // Solve every class at the seed's k; keep the converged, feasible ones.
    let p = model.obstacles.len();
    let mut solved: Vec<(continuation::Outcome, Vec<i8>)> = Vec::new();
    'class: for (sides, seeds) in &classes {
        for seed in seeds {
            for factor in SEED_K_FACTORS {
                let params = Parameters {
                    sigma: vec![Some(1.0); p],
                    k: vec![settings.initial_k * factor; p],
                };
                let guess = seed_guess(model, seed, &params);
                let Some((sol, last, totals)) = continuation::solve_from_guess(
                    model, settings, guess, &params, cancel, observer,
                ) else {
                    continue;
                };
                if continuation::certified_clearance(model, &sol) < 0.0 {
                    continue;
                }
                solved.push((outcome(model, sol, params, last, totals), sides.clone()));
                continue 'class;
            }
        }
    }
    refine_winners(model, settings, solved, cancel, observer)
}

/// k-refine candidates in order of their unrefined flight time. Refinement lowers a flight
/// time by about the same amount in every class, so a candidate whose unrefined time exceeds
/// the best refined time by more than 1.5× the best one's own gain cannot win and is kept
/// unrefined (as an alternative).
fn refine_winners(
    model: &Model,
    settings: &Settings,
    mut solved: Vec<(continuation::Outcome, Vec<i8>)>,
    cancel: &AtomicBool,
    observer: &mut dyn FnMut(&StepReport),
) -> Vec<Candidate> {
    solved.sort_by(|a, b| tf_of(&a.0).total_cmp(&tf_of(&b.0)));
    let mut out: Vec<Candidate> = Vec::new();
    let mut best: Option<(f64, f64)> = None; // (refined tf, gain)
    for (o, sides) in solved {
        let tf0 = tf_of(&o);
        let worth = best.is_none_or(|(tf, gain)| tf0 - tf < 1.5 * gain);
        let o = if worth {
            let r = refine_outcome(model, settings, o, cancel, observer);
            let tf = tf_of(&r);
            if best.is_none_or(|(b, _)| tf < b) {
                best = Some((tf, tf0 - tf));
            }
            r
        } else {
            o
        };
        out.push(Candidate { outcome: o, sides });
    }
    out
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
    model: &Model,
    settings: &Settings,
    o: continuation::Outcome,
    cancel: &AtomicBool,
    observer: &mut dyn FnMut(&StepReport),
) -> continuation::Outcome {
    let fallback = o.clone();
    refine(model, settings, o, cancel, observer).unwrap_or(fallback)
}

/// k-refinement of a converged outcome when enabled (it is by default for `global`).
fn refine(
    model: &Model,
    settings: &Settings,
    mut o: continuation::Outcome,
    cancel: &AtomicBool,
    observer: &mut dyn FnMut(&StepReport),
) -> Option<continuation::Outcome> {
    let sol = o.solution.take()?;
    if !settings.k_refinement_enabled() {
        o.solution = Some(sol);
        return Some(o);
    }
    let (sol, params, t, last) =
        continuation::refine_k(model, settings, sol, o.parameters.clone(), cancel, observer);
    o.parameters = params;
    if t.bvp_solves > 0 {
        o.last = last;
    }
    o.totals.merge(&t);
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
    Guess::from_fn(2 * d + 1, mesh, |s, y| {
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
        let scale = 1.0 + problem.penalty(&y[..d]).max(0.0);
        for a in 0..d {
            y[d + a] = -scale * dir[a];
        }
        y[2 * d] = total;
    })
}

/// The model's obstacles (as the penalty sees them at full size) for the 3D roadmap, inflated
/// to `g = inflate`.
fn obstacles_3d(model: &Model, inflate: f64) -> Vec<Obstacle3> {
    model
        .obstacles
        .iter()
        .map(|q| {
            Obstacle3 {
                center: q.center,
                semi_axes: q.semi_axes,
                rotation: q.rotation,
                cylinder: q.cylinder,
            }
            .inflated(inflate)
        })
        .collect()
}

/// Candidates of the 3D-with-ellipsoids case seeded by roadmap routes.
///
/// Phase 1 (cheap): the routes around the obstacles inflated by the tight margin, each solved
/// at full size from `k = initial_k` with a small budget (no mesh doubling on a Newton
/// failure, at most 20 Newton iterations), since a bad seed fails slowly with the full budget
/// and a good one converges in a few iterations. Phase 2 (only if phase 1 found nothing):
/// the routes of every seed margin, grouped by [`Route3::passes`], each class from its first
/// seed that converges to a feasible answer, from `k = initial_k`, then larger, with the full
/// budget. Then k-refinement best first, with the planar case's pruning rule.
fn roadmap_candidates(
    model: &Model,
    settings: &Settings,
    cancel: &AtomicBool,
    observer: &mut dyn FnMut(&StepReport),
) -> Vec<Candidate> {
    if model.d != 3 {
        return Vec::new();
    }
    let p = model.obstacles.len();
    let mut attempt = |route: &Route3, factor: f64, s: &Settings| {
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            return None;
        }
        let params = Parameters {
            sigma: vec![Some(1.0); p],
            k: vec![settings.initial_k * factor; p],
        };
        let guess = route_guess(model, route, &params);
        let (sol, last, totals) =
            continuation::solve_from_guess(model, s, guess, &params, cancel, observer)?;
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
    let cheap = Settings {
        max_mesh_points: settings.max_mesh_points.min(2 * SEED_POINTS - 2),
        max_newton_iterations: settings.max_newton_iterations.min(20),
        ..settings.clone()
    };
    let mut solved: Vec<continuation::Outcome> = tight
        .iter()
        .filter_map(|r| attempt(r, 1.0, &cheap))
        .collect();
    if solved.is_empty() {
        let mut classes: Vec<(Vec<i8>, Vec<Route3>)> = Vec::new();
        for r in tight
            .into_iter()
            .chain(SEED_MARGINS[1..].iter().flat_map(|&m| routes_of(m)))
        {
            match classes.iter_mut().find(|(s, _)| *s == r.passes) {
                Some((_, list)) => list.push(r),
                None => classes.push((r.passes.clone(), vec![r])),
            }
        }
        'class: for (_, routes) in &classes {
            for route in routes {
                for factor in SEED_K_FACTORS {
                    if let Some(o) = attempt(route, factor, settings) {
                        solved.push(o);
                        continue 'class;
                    }
                }
            }
        }
    }
    solved.sort_by(|a, b| tf_of(a).total_cmp(&tf_of(b)));
    // Several seeds may converge to one local minimum: keep it once.
    solved.dedup_by(|b, a| (tf_of(b) - tf_of(a)).abs() <= 1e-7 * tf_of(a));
    let solved = solved.into_iter().map(|o| (o, Vec::new())).collect();
    refine_winners(model, settings, solved, cancel, observer)
}

/// A BVP guess from a 3D polyline: `x` uniform in arc length, `λ = −(1 + P(x)) · direction`,
/// `tf` = route length.
fn route_guess(model: &Model, route: &Route3, params: &Parameters) -> Guess {
    let d = model.d;
    let problem = params.problem(model);
    let pts = route.resample_with_directions(SEED_POINTS);
    let mesh: Vec<f64> = (0..SEED_POINTS)
        .map(|j| j as f64 / (SEED_POINTS - 1) as f64)
        .collect();
    Guess::from_fn(2 * d + 1, mesh, |s, y| {
        let j = ((s * (SEED_POINTS - 1) as f64).round() as usize).min(SEED_POINTS - 1);
        let (p, dir) = pts[j];
        y[..d].copy_from_slice(&p[..d]);
        let scale = 1.0 + problem.penalty(&y[..d]).max(0.0);
        for a in 0..d {
            y[d + a] = -scale * dir[a];
        }
        y[2 * d] = route.length;
    })
}
