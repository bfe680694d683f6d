//! The paper's continuation (section 3.3): obstacles grown from points to full size.
//!
//! Problem `n` of obstacle `i` uses `g_i^(n) = q_i − n/N_i` (axes scaled by `sqrt(n/N_i)`),
//! penalty `k_i / g_i^(n)`. After each solve, the dynamic rule checks the discrete trajectory
//! (the solution at the mesh points) against the next problem:
//!
//! ```text
//! while n < N_i and min_j g_i^(n+1)(x_j^(n)) < threshold:
//!     N_i += 1
//!     if N_i is a multiple of n_multiple: k_i += k_increment; solve problem n again
//! ```
//!
//! * [`Growth::Simultaneous`] (the paper's first): all obstacles grow together, `n = 0..max N_i`.
//! * [`Growth::Sequential`] (the paper's second): one obstacle at a time, largest first (a
//!   selection sort on the largest semi-axis, which swaps the largest into place, as the paper's
//!   reported `N` imply); the obstacles already grown are kept at full size, the later ones absent.
//!
//! Beyond the paper, a failed BVP is retried through intermediate problems (bisection of the
//! change of every `σ_i`, `k_i` since the last solved problem, [`Settings::max_bisections`]);
//! while a step can still be bisected, its failed solves skip the BVP's mesh halvings. After
//! convergence `k` can be lowered toward a floor ([`refine_k`]).
pub mod settings;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::bvp::{self, Guess, Problem, Solution, Statistics, Status};
use crate::model::clearance::PathPolynomials;
use crate::model::ocp::{PenaltyTerm, UavProblem};
use crate::model::Model;
pub use settings::{Growth, Settings, SettingsError};

/// What every solve of a continuation needs: the model, the settings of the continuation and
/// of its BVP solves, the cancel flag (polled between solves and inside Newton) and the
/// observer (called after every BVP solve).
pub struct Context<'a> {
    /// The UAV problem.
    pub model: &'a Model,
    /// The continuation's settings.
    pub settings: &'a Settings,
    /// The settings of every BVP solve.
    pub bvp: &'a bvp::Settings,
    /// Raised to stop.
    pub cancel: &'a AtomicBool,
    /// Told about every BVP solve.
    pub observer: &'a mut dyn FnMut(&StepReport),
}

impl Context<'_> {
    /// The same context, borrowed for a shorter while (to pass it on and use it again).
    pub fn reborrow(&mut self) -> Context<'_> {
        Context {
            model: self.model,
            settings: self.settings,
            bvp: self.bvp,
            cancel: self.cancel,
            observer: &mut *self.observer,
        }
    }

    /// The same context on another model (e.g. a subset of the obstacles).
    pub fn with_model<'b>(&'b mut self, model: &'b Model) -> Context<'b> {
        Context {
            model,
            ..self.reborrow()
        }
    }

    /// The same context with other BVP settings (e.g. a smaller budget).
    pub fn with_bvp<'b>(&'b mut self, bvp: &'b bvp::Settings) -> Context<'b> {
        Context {
            bvp,
            ..self.reborrow()
        }
    }

    /// Whether the cancel flag is raised.
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// Parameters of one problem of the continuation: per obstacle its shrink `σ_i ∈ [0, 1]`
/// (`None`: absent) and weight `k_i`.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameters {
    /// Shrink `σ_i` per obstacle (`None`: not yet present).
    pub sigma: Vec<Option<f64>>,
    /// Penalty weight `k_i` per obstacle.
    pub k: Vec<f64>,
}

impl Parameters {
    /// The BVP for these parameters.
    pub fn problem(&self, model: &Model) -> UavProblem {
        let terms = model
            .obstacles
            .iter()
            .zip(&self.sigma)
            .zip(&self.k)
            .filter_map(|((q, s), &k)| {
                s.map(|sigma| PenaltyTerm {
                    quadric: q.clone(),
                    sigma,
                    k,
                })
            })
            .collect();
        UavProblem {
            d: model.d,
            x0: model.x0,
            xf: model.xf,
            v: 1.0,
            terms,
            wind: model.wind.clone(),
        }
    }

    /// Linear interpolation `(1 − t) a + t b`. An obstacle absent from `a` but present in `b`
    /// fades in: `σ = t σ_b` and `k = t k_b` (a weak point singularity first). Obstacles absent
    /// from `b` are absent.
    fn lerp(a: &Self, b: &Self, t: f64) -> Self {
        let mut sigma = Vec::with_capacity(a.sigma.len());
        let mut k = Vec::with_capacity(a.k.len());
        for i in 0..a.sigma.len() {
            let (s, ki) = match (a.sigma[i], b.sigma[i]) {
                (_, None) => (None, b.k[i]),
                (None, Some(y)) => (Some(t * y), t * b.k[i]),
                (Some(x), Some(y)) => {
                    (Some((1.0 - t) * x + t * y), (1.0 - t) * a.k[i] + t * b.k[i])
                }
            };
            sigma.push(s);
            k.push(ki);
        }
        Self { sigma, k }
    }

    /// The parameters as a point of `R^{2p}` (absent obstacles at σ = 0, k = 0).
    fn coordinates(&self) -> Vec<f64> {
        self.sigma
            .iter()
            .zip(&self.k)
            .flat_map(|(s, &k)| match s {
                Some(s) => [*s, k],
                None => [0.0, 0.0],
            })
            .collect()
    }
}

/// What the continuation tells its observer after every BVP solve.
#[derive(Debug)]
pub struct StepReport<'a> {
    /// How the obstacles grow; `None` for a solve outside a continuation run ([`refine_k`],
    /// [`solve_from_guess`]).
    pub growth: Option<Growth>,
    /// Obstacle being grown (sequential), input index.
    pub obstacle: Option<usize>,
    /// Continuation step `n`.
    pub step: u32,
    /// Current `N_i`.
    pub n_steps: &'a [u32],
    /// Parameters of the problem just solved.
    pub parameters: &'a Parameters,
    /// BVP solves so far (this one included).
    pub bvp_solves: usize,
    /// How this BVP solve ended.
    pub status: Status,
    /// Statistics of this BVP solve.
    pub stats: &'a Statistics,
    /// `min_i min_j (q_i(x_j) − σ_i)` over the present obstacles at the mesh points.
    pub min_clearance: f64,
    /// The solution of this solve (the last iterate if it did not converge).
    pub solution: &'a Solution,
    /// Seconds since the continuation started.
    pub elapsed_s: f64,
}

/// Why the continuation stopped without a solution.
#[derive(Clone, Debug, PartialEq)]
pub enum FailureKind {
    /// A BVP did not converge (after the bisection retries).
    Bvp(Status),
    /// `N_i` exceeded `max_steps`.
    StepLimit,
    /// The cancellation flag was raised.
    Cancelled,
}

/// Where and why the continuation failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// Why it failed.
    pub kind: FailureKind,
    /// Step `n` at which it failed.
    pub step: u32,
    /// Obstacle concerned (sequential: the one being grown; step limit: the one whose `N_i` ran out).
    pub obstacle: Option<usize>,
}

/// Work totals over a continuation: the BVP solves' [`Statistics`] summed, with the number
/// of solves and of retries.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Totals {
    /// BVP solves.
    pub bvp_solves: usize,
    /// Retries through intermediate problems (beyond the paper).
    pub bisections: usize,
    /// The statistics of every BVP solve, summed.
    pub work: Statistics,
}

impl Totals {
    /// Count one BVP solve.
    pub fn add(&mut self, s: &Statistics) {
        self.bvp_solves += 1;
        self.work += s;
    }
}

impl std::ops::AddAssign<&Totals> for Totals {
    /// Add another run's totals.
    fn add_assign(&mut self, t: &Totals) {
        self.bvp_solves += t.bvp_solves;
        self.bisections += t.bisections;
        self.work += &t.work;
    }
}

/// The result of a continuation run.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// `None` when every problem was solved.
    pub failure: Option<Failure>,
    /// The last converged solution (of the final problem when `failure` is `None`).
    pub solution: Option<Solution>,
    /// Parameters of `solution`'s problem.
    pub parameters: Parameters,
    /// Final `N_i`.
    pub n_steps: Vec<u32>,
    /// Statistics of the last BVP solve.
    pub last: Statistics,
    /// Work totals of the run.
    pub totals: Totals,
}

/// The order in which the sequential strategy grows the obstacles: a selection sort by
/// decreasing largest semi-axis that swaps the largest remaining obstacle into place.
pub fn sequential_order(model: &Model) -> Vec<usize> {
    let mut order: Vec<usize> = (0..model.obstacles.len()).collect();
    let size = |i: usize| model.obstacles[i].largest_axis();
    for p in 0..order.len() {
        let mut best = p;
        for q in p + 1..order.len() {
            if size(order[q]) > size(order[best]) {
                best = q;
            }
        }
        order.swap(p, best);
    }
    order
}

/// `σ_j` of obstacle `j` at step `n` given the current `N`: the strategy's growth rule.
type SigmaRule = dyn Fn(&[u32], usize, u32) -> Option<f64>;

/// Runs a continuation: owns the current solution, the counters and the observer.
struct Runner<'a> {
    cx: Context<'a>,
    growth: Option<Growth>,
    started: Instant,
    totals: Totals,
    last: Statistics,
    /// Current solution and the parameters it solves.
    current: Solution,
    current_params: Parameters,
    /// Whether any BVP has converged yet.
    solved_any: bool,
    /// The converged solution before `current`, with its parameters (for the secant predictor).
    previous: Option<(Solution, Parameters)>,
    n_steps: Vec<u32>,
    /// The BVP solver's scratch arrays, shared by all the solves of this continuation.
    workspace: bvp::Workspace,
}

impl<'a> Runner<'a> {
    /// A runner whose current solution is `current` (solving `params` when `solved`).
    fn new(
        cx: Context<'a>,
        growth: Option<Growth>,
        current: Solution,
        params: Parameters,
        solved: bool,
    ) -> Self {
        let n_steps = vec![cx.settings.initial_steps; cx.model.obstacles.len()];
        Self {
            cx,
            growth,
            started: Instant::now(),
            totals: Totals::default(),
            last: Statistics::default(),
            current,
            current_params: params,
            solved_any: solved,
            previous: None,
            n_steps,
            workspace: bvp::Workspace::default(),
        }
    }

    /// Solve the problem with `target` parameters from the current solution; on failure, retry
    /// through intermediate problems. On success the current solution is replaced.
    fn solve(
        &mut self,
        target: &Parameters,
        step: u32,
        obstacle: Option<usize>,
    ) -> Result<(), Failure> {
        let fail = |kind| Failure {
            kind,
            step,
            obstacle,
        };
        let mut budget = self.cx.settings.max_bisections;
        // While a failed step can still be bisected, a failed solve gives up without refining
        // its mesh (a smaller step is the cheaper cure); the first solve and the last try get
        // the BVP settings as given.
        let full = self.cx.bvp;
        let quick = bvp::Settings {
            max_newton_halvings: 0,
            ..full.clone()
        };
        // Stack of targets still to reach; the last one is tried first.
        let mut pending = vec![target.clone()];
        while let Some(p) = pending.last().cloned() {
            if self.cx.cancelled() {
                return Err(fail(FailureKind::Cancelled));
            }
            let bvp = if budget > 0 && self.solved_any {
                &quick
            } else {
                full
            };
            let status = self.solve_once(&p, step, obstacle, bvp);
            match status {
                Status::Converged => {
                    pending.pop();
                }
                Status::Cancelled => return Err(fail(FailureKind::Cancelled)),
                other => {
                    if budget == 0 {
                        return Err(fail(FailureKind::Bvp(other)));
                    }
                    budget -= 1;
                    self.totals.bisections += 1;
                    let mid = Parameters::lerp(&self.current_params, &p, 0.5);
                    pending.push(mid);
                }
            }
        }
        Ok(())
    }

    /// One BVP solve from the current solution; reports to the observer.
    fn solve_once(
        &mut self,
        params: &Parameters,
        step: u32,
        obstacle: Option<usize>,
        bvp: &bvp::Settings,
    ) -> Status {
        let problem = params.problem(self.cx.model);
        let guess = self.predict(params, &problem);
        let outcome = match bvp::solve_in(
            &problem,
            guess,
            bvp,
            Some(self.cx.cancel),
            &mut self.workspace,
        ) {
            Ok(o) => o,
            // Settings were validated and the guess comes from a previous solution: an error
            // here means a non-finite iterate; report it as a Newton failure.
            Err(_) => return Status::NewtonFailure,
        };
        self.totals.add(&outcome.stats);
        self.last = outcome.stats.clone();
        let sol = &outcome.solution;
        let l = self.cx.model.layout();
        let min_clearance = (0..sol.mesh.len())
            .map(|j| problem.min_margin(l.pos(sol.at_mesh(j))))
            .fold(f64::INFINITY, f64::min);
        let mut status = outcome.status;
        // The mirror solution (x, −λ, −tf) solves the same equations: never accept tf ≤ 0.
        if status == Status::Converged && Model::tf(sol) <= 0.0 {
            status = Status::NewtonFailure;
        }
        (self.cx.observer)(&StepReport {
            growth: self.growth,
            obstacle,
            step,
            n_steps: &self.n_steps,
            parameters: params,
            bvp_solves: self.totals.bvp_solves,
            status,
            stats: &outcome.stats,
            min_clearance,
            solution: sol,
            elapsed_s: self.started.elapsed().as_secs_f64(),
        });
        if status == Status::Converged {
            let old = std::mem::replace(&mut self.current, outcome.solution);
            let old_params = std::mem::replace(&mut self.current_params, params.clone());
            self.previous = self.solved_any.then_some((old, old_params));
            self.solved_any = true;
        }
        status
    }

    /// The initial guess for `params`: the current solution, extrapolated along the secant
    /// through the previous one when the parameters move on in (nearly) the same direction
    /// (`y = y_n + θ (y_n − y_{n−1})` on the current mesh, `θ` the ratio of the parameter
    /// steps), and only if the extrapolated path stays in the new problem's domain.
    fn predict(&self, params: &Parameters, problem: &UavProblem) -> Guess {
        let plain = match self.cx.model.resolving_mesh(&self.current, &params.sigma) {
            Some(mesh) => Guess::from_fn(self.current.n, mesh, |s, y| self.current.eval(s, y)),
            None => Guess::from_solution(&self.current),
        };
        let Some((prev, prev_params)) = &self.previous else {
            return plain;
        };
        let (p0, p1, p2) = (
            prev_params.coordinates(),
            self.current_params.coordinates(),
            params.coordinates(),
        );
        let d1: Vec<f64> = p1.iter().zip(&p0).map(|(a, b)| a - b).collect();
        let d2: Vec<f64> = p2.iter().zip(&p1).map(|(a, b)| a - b).collect();
        let dot: f64 = d1.iter().zip(&d2).map(|(a, b)| a * b).sum();
        let (n1, n2) = (
            d1.iter().map(|v| v * v).sum::<f64>().sqrt(),
            d2.iter().map(|v| v * v).sum::<f64>().sqrt(),
        );
        if n1 == 0.0 || n2 == 0.0 || dot < 0.95 * n1 * n2 {
            return plain;
        }
        let theta = (n2 / n1).min(2.0);
        let n = self.current.n;
        let mut values = plain.values.clone();
        let mut old = vec![0.0; n];
        for (j, &s) in plain.mesh.iter().enumerate() {
            prev.eval(s, &mut old);
            let y = &mut values[j * n..(j + 1) * n];
            for (v, o) in y.iter_mut().zip(&old) {
                *v += theta * (*v - o);
            }
            if !problem.in_domain(s, y) {
                return plain;
            }
        }
        Guess {
            mesh: plain.mesh,
            values,
        }
    }

    /// `min g_i^(n+1)` over the discrete trajectory of the current solution: the exact minimum
    /// over each chord between consecutive mesh points that is longer than the obstacle's
    /// smallest semi-axis (such a chord can pass over it between its ends), the values at the
    /// mesh points elsewhere (the paper's check, where the mesh resolves the obstacle).
    fn check(&self, i: usize, n: u32) -> f64 {
        let sigma_next = (f64::from(n + 1) / f64::from(self.n_steps[i])).min(1.0);
        let (q, l, sol) = (
            &self.cx.model.obstacles[i],
            self.cx.model.layout(),
            &self.current,
        );
        let radius2 = q.smallest_axis().powi(2);
        (0..sol.mesh.len() - 1)
            .map(|j| {
                let (a, b) = (l.pos(sol.at_mesh(j)), l.pos(sol.at_mesh(j + 1)));
                let chord2: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
                if chord2 > radius2 {
                    q.chord_min(a, b).0
                } else {
                    q.q(a).min(q.q(b))
                }
            })
            .fold(f64::INFINITY, f64::min)
            - sigma_next
    }

    /// The dynamic N_i / k_i rule for obstacle `i` after problem `n` was solved; `params` is
    /// updated in place and problem `n` re-solved whenever `k_i` changes.
    fn adapt(
        &mut self,
        i: usize,
        n: u32,
        params: &mut Parameters,
        sigma_of: &SigmaRule,
        obstacle: Option<usize>,
    ) -> Result<(), Failure> {
        let settings = self.cx.settings;
        while n < self.n_steps[i] && self.check(i, n) < settings.clearance_threshold {
            self.n_steps[i] += 1;
            if self.n_steps[i] > settings.max_steps {
                return Err(Failure {
                    kind: FailureKind::StepLimit,
                    step: n,
                    obstacle: Some(i),
                });
            }
            if self.n_steps[i].is_multiple_of(settings.n_multiple) {
                params.k[i] += settings.k_increment;
                for (j, s) in params.sigma.iter_mut().enumerate() {
                    if s.is_some() {
                        *s = sigma_of(&self.n_steps, j, n);
                    }
                }
                self.solve(&params.clone(), n, obstacle)?;
            }
        }
        Ok(())
    }
}

/// Run the paper's continuation on `cx.model`, its obstacles growing as `growth` says.
pub fn run(cx: &mut Context, growth: Growth) -> Outcome {
    let (model, settings) = (cx.model, cx.settings);
    let p = model.obstacles.len();
    let guess = model.straight_line_guess(settings.initial_mesh_points);
    let start_params = Parameters {
        sigma: vec![None; p],
        k: vec![settings.initial_k; p],
    };
    let current = solution_from_guess(&start_params.problem(model), guess);
    let mut runner = Runner::new(cx.reborrow(), Some(growth), current, start_params, false);
    let result = match growth {
        Growth::Simultaneous => simultaneous(&mut runner),
        Growth::Sequential => sequential(&mut runner),
    };
    Outcome {
        failure: result.err(),
        solution: runner.solved_any.then(|| runner.current.clone()),
        parameters: runner.current_params.clone(),
        n_steps: runner.n_steps.clone(),
        last: runner.last.clone(),
        totals: runner.totals.clone(),
    }
}

/// A "solution" holding a guess (derivatives from the problem's right-hand side), so that
/// every solve starts from `Runner::current`.
fn solution_from_guess(problem: &UavProblem, g: Guess) -> Solution {
    let n = problem.dimension();
    let mut derivatives = vec![0.0; g.mesh.len() * n];
    for (j, &s) in g.mesh.iter().enumerate() {
        problem.rhs(
            s,
            &g.values[j * n..(j + 1) * n],
            &mut derivatives[j * n..(j + 1) * n],
        );
    }
    Solution {
        n,
        mesh: g.mesh,
        values: g.values,
        derivatives,
        max_error_estimate: f64::INFINITY,
        midpoint_values: Vec::new(),
    }
}

fn simultaneous(r: &mut Runner) -> Result<(), Failure> {
    let p = r.cx.model.obstacles.len();
    let sigma_of = |ns: &[u32], i: usize, n: u32| Some((f64::from(n) / f64::from(ns[i])).min(1.0));
    let mut k = vec![r.cx.settings.initial_k; p];
    let mut n: u32 = 0;
    loop {
        let mut params = Parameters {
            sigma: (0..p).map(|i| sigma_of(&r.n_steps, i, n)).collect(),
            k: k.clone(),
        };
        r.solve(&params, n, None)?;
        for i in 0..p {
            r.adapt(i, n, &mut params, &sigma_of, None)?;
        }
        k = params.k;
        let big_n = r.n_steps.iter().copied().max().unwrap_or(0);
        if n >= big_n {
            return Ok(());
        }
        n += 1;
    }
}

fn sequential(r: &mut Runner) -> Result<(), Failure> {
    let p = r.cx.model.obstacles.len();
    let order = sequential_order(r.cx.model);
    if p == 0 {
        let params = r.current_params.clone();
        return r.solve(&params, 0, None);
    }
    let mut k = vec![r.cx.settings.initial_k; p];
    for (pos, &i) in order.iter().enumerate() {
        let done: Vec<usize> = order[..pos].to_vec();
        let sigma_of = move |ns: &[u32], j: usize, n: u32| {
            if j == i {
                Some((f64::from(n) / f64::from(ns[j])).min(1.0))
            } else if done.contains(&j) {
                Some(1.0)
            } else {
                None
            }
        };
        let mut n: u32 = 0;
        while n <= r.n_steps[i] {
            let mut params = Parameters {
                sigma: (0..p).map(|j| sigma_of(&r.n_steps, j, n)).collect(),
                k: k.clone(),
            };
            r.solve(&params, n, Some(i))?;
            r.adapt(i, n, &mut params, &sigma_of, Some(i))?;
            k = params.k;
            n += 1;
        }
    }
    Ok(())
}

/// Certified lower bound of `min_i min g_i` of the obstacles as given over the continuous
/// dense output of `sol` (see [`crate::model::clearance`]).
pub fn certified_clearance(model: &Model, sol: &Solution) -> f64 {
    let path = PathPolynomials::new(sol, model.d);
    model
        .original
        .iter()
        .map(|q| q.certified_clearance(&path).lower)
        .fold(f64::INFINITY, f64::min)
}

/// k-refinement (beyond the paper): from a converged solution of the full-size problem, lower
/// every `k_i` toward [`Settings::k_floor`] (dividing by 4 each time, by less when a step
/// fails) while the BVP converges and the dense clearance against the obstacles as given stays
/// `≥ 0`, so that the flight time approaches the true minimum. Returns the best solution found
/// (possibly the input), its parameters, the work totals and the statistics of the last solve.
pub fn refine_k(
    cx: &mut Context,
    solution: Solution,
    parameters: Parameters,
) -> (Solution, Parameters, Totals, Statistics) {
    let (model, floor) = (cx.model, cx.settings.k_floor);
    let mut runner = Runner::new(cx.reborrow(), None, solution, parameters, true);
    let mut factor: f64 = 0.25;
    while factor < 0.99 && !runner.cx.cancelled() {
        let current = runner.current_params.clone();
        if current.k.iter().all(|&k| k <= floor * (1.0 + 1e-12)) {
            break;
        }
        let target = Parameters {
            sigma: current.sigma.clone(),
            k: current.k.iter().map(|&k| (k * factor).max(floor)).collect(),
        };
        let before = (runner.current.clone(), current);
        let ok = runner.solve_once(&target, 0, None, runner.cx.bvp) == Status::Converged
            && certified_clearance(model, &runner.current) >= 0.0;
        if !ok {
            // Back to the last feasible solution and take a gentler step.
            runner.current = before.0;
            runner.current_params = before.1;
            factor = factor.sqrt();
        }
    }
    (
        runner.current,
        runner.current_params,
        runner.totals,
        runner.last,
    )
}

/// Solve the problem with `parameters` from an arbitrary guess (e.g. a geometric path), then,
/// if it converged, apply the same bisection safety net as the continuation from there on.
/// Returns the converged solution with the statistics of its last solve and the totals.
pub fn solve_from_guess(
    cx: &mut Context,
    guess: Guess,
    parameters: &Parameters,
) -> Option<(Solution, Statistics, Totals)> {
    let current = solution_from_guess(&parameters.problem(cx.model), guess);
    let mut runner = Runner::new(cx.reborrow(), None, current, parameters.clone(), false);
    if runner.solve_once(parameters, 0, None, runner.cx.bvp) == Status::Converged {
        Some((runner.current, runner.last, runner.totals))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::obstacle::Quadric;

    fn model(obstacles: &[(f64, f64, f64, f64)]) -> Model {
        let quadrics: Vec<Quadric> = obstacles
            .iter()
            .map(|&(x, y, a, b)| Quadric::new(2, [x, y, 0.0], [a, b, f64::INFINITY], 0.0, false))
            .collect();
        Model::new(&[0.0, 0.0], &[10.0, 10.0], 1.0, &quadrics, 0.05)
    }

    /// `run` with simultaneous growth, the default BVP settings and no observer.
    fn run_on(m: &Model, settings: &Settings, cancel: &AtomicBool) -> Outcome {
        let cx = &mut Context {
            model: m,
            settings,
            bvp: &bvp::Settings::default(),
            cancel,
            observer: &mut |_| {},
        };
        run(cx, Growth::Simultaneous)
    }

    #[test]
    fn sequential_order_is_a_selection_sort_by_largest_axis() {
        // Example 1: three unit circles, then the 2.25 × 1.5 ellipse. The selection sort swaps
        // the ellipse into place 0, which moves circle 0 to the end: (3, 1, 2, 0).
        let m = model(&[
            (2.2, 1.8, 1.0, 1.0),
            (3.8, 4.2, 1.0, 1.0),
            (6.2, 3.8, 1.0, 1.0),
            (7.4, 7.8, 2.25, 1.5),
        ]);
        assert_eq!(sequential_order(&m), vec![3, 1, 2, 0]);
        let m = model(&[
            (2.0, 1.0, 0.5, 0.5),
            (5.0, 6.0, 1.0, 2.0),
            (8.0, 7.0, 1.5, 1.0),
        ]);
        assert_eq!(sequential_order(&m), vec![1, 2, 0]);
    }

    #[test]
    fn lerp_fades_new_obstacles_in() {
        let a = Parameters {
            sigma: vec![Some(0.5), None, None],
            k: vec![0.01, 0.01, 0.01],
        };
        let b = Parameters {
            sigma: vec![Some(1.0), Some(0.0), None],
            k: vec![0.02, 0.01, 0.01],
        };
        let m = Parameters::lerp(&a, &b, 0.5);
        assert_eq!(m.sigma, vec![Some(0.75), Some(0.0), None]);
        assert!((m.k[0] - 0.015).abs() < 1e-15 && (m.k[1] - 0.005).abs() < 1e-15);
    }

    #[test]
    fn the_dynamic_rule_grows_n_until_the_next_problem_clears_the_threshold() {
        // One circle near the line: after problem 0 the path passes close to where the circle
        // will be at step 1, so N must grow until min g^(1) ≥ 0.02 on the mesh.
        let m = model(&[(5.0, 4.2, 1.5, 1.5)]);
        let out = run_on(&m, &Settings::default(), &AtomicBool::new(false));
        assert!(out.failure.is_none(), "{:?}", out.failure);
        let n = out.n_steps[0];
        assert!(n > 1, "N = {n}");
        let sol = out.solution.unwrap();
        // The final path clears the full-size circle at every mesh point.
        for j in 0..sol.mesh.len() {
            assert!(m.obstacles[0].g(&sol.at_mesh(j)[..2]) > 0.0);
        }
    }

    #[test]
    fn cancellation_is_reported_as_such() {
        let m = model(&[(5.0, 4.2, 1.5, 1.5)]);
        let cancel = AtomicBool::new(true);
        let out = run_on(&m, &Settings::default(), &cancel);
        assert_eq!(out.failure.unwrap().kind, FailureKind::Cancelled);
    }

    #[test]
    fn the_step_limit_is_a_failure_naming_the_obstacle() {
        let m = model(&[(5.0, 4.2, 1.5, 1.5)]);
        let s = Settings {
            max_steps: 1,
            ..Settings::default()
        };
        let out = run_on(&m, &s, &AtomicBool::new(false));
        let f = out.failure.unwrap();
        assert_eq!((f.kind, f.obstacle), (FailureKind::StepLimit, Some(0)));
    }
}
