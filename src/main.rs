//! `uavplan`: a thin command line over the library (solve, serve, bench, loadgen).
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;

use clap::{Parser, Subcommand};

mod cli;

/// mimalloc: the solver allocates per solve on the worker threads and results are freed on the
/// async threads; glibc malloc's arenas made that cross-thread traffic a measurable share of a
/// solve under load (see docs/benchmarks.md).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// `mi_option_purge_delay` in mimalloc v3's `mi_option_t` (`mimalloc.h`; the Rust binding has
/// no constant for it). Pinned by the test below: its default is v3's 1000 ms.
const MI_OPTION_PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;

/// How long (ms) memory unused by the allocator stays committed before it goes back to the OS.
/// mimalloc's default, 1 s, let steady load re-fault 0.6–6 pages per ex1 solve on a service
/// worker (pages freed by the async thread idle past the delay), each a 2 MiB transparent huge
/// page zeroed in the kernel (`clear_page_erms`, 1.4 % of a worker's time in a profile); at 10 s,
/// 0.02 per solve. Freed memory still goes back to the OS, when the allocator next collects
/// at least ten seconds later (the soak's resident memory plateaus ≈ 25 MiB higher: docs/benchmarks.md).
const PURGE_DELAY_MS: std::ffi::c_long = 10_000;

fn tune_allocator() {
    // SAFETY: mi_option_set only stores an integer in mimalloc's option table (atomic, any time).
    unsafe { libmimalloc_sys::mi_option_set(MI_OPTION_PURGE_DELAY, PURGE_DELAY_MS) }
    // After a job with a large result, its worker hands what it freed back to the OS at once,
    // whatever the purge delay: resident memory stays within `--keep-bytes` of the idle
    // baseline (docs/benchmarks.md). SAFETY: mi_collect only walks mimalloc's own heaps.
    uavplan::http::workers::release::set(|| unsafe { libmimalloc_sys::mi_collect(true) });
}
use uavplan::planner::{self, PlanResult, PlanStatus, Strategy};
use uavplan::scenario::Scenario;

#[derive(Parser)]
#[command(
    name = "uavplan",
    version,
    about = "Minimum-time obstacle-avoiding UAV trajectories"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve a scenario file and print a summary (or the JSON result).
    Solve {
        /// Scenario JSON file.
        file: std::path::PathBuf,
        /// Strategy (overrides the file's `solver.strategy`; default `global`).
        #[arg(long, value_parser = strategy_parser())]
        strategy: Option<Strategy>,
        /// Print the JSON result instead of the summary.
        #[arg(long)]
        json: bool,
        /// Print one line per BVP solve of the continuation on stderr.
        #[arg(long)]
        progress: bool,
        /// Also write an SVG plot (trajectory, obstacles, controls) to this file.
        #[arg(long, value_name = "OUT.svg")]
        svg: Option<std::path::PathBuf>,
    },
    /// Run the HTTP planning service.
    Serve(Box<uavplan::http::ServeArgs>),
    /// Load-test a running service (closed loop; prints solves/s and latency percentiles).
    Loadgen(cli::loadgen::LoadgenArgs),
    /// Soak-and-chaos run against a service (mixed valid/invalid jobs, cancels, SSE resumes).
    Soak(cli::soak::SoakArgs),
    /// Time the whole continuation of the paper's examples (single thread).
    Bench {
        /// Directory holding ex1.json … ex4.json.
        #[arg(long, default_value = "scenarios")]
        scenarios: std::path::PathBuf,
        /// Runs per case (the median is reported).
        #[arg(long, default_value_t = 50)]
        repeats: usize,
        /// Only this example (ex1, ex2, ex3, ex4).
        #[arg(long)]
        only: Option<String>,
        /// One JSON line per case.
        #[arg(long)]
        json: bool,
        /// Instead of the table: solve `--scenario` back to back for this many seconds and
        /// print the sustained solves per second (solves / elapsed).
        #[arg(long, value_name = "SECS")]
        sustained: Option<f64>,
        /// Scenario for `--sustained`.
        #[arg(long, default_value = "scenarios/ex1.json")]
        scenario: std::path::PathBuf,
        /// Threads for `--sustained` (each solves its own copy).
        #[arg(long, default_value_t = 1)]
        threads: usize,
    },
}

/// `--strategy`: one of the names of [`Strategy::ALL`] (the scenario's own names).
fn strategy_parser() -> impl clap::builder::TypedValueParser<Value = Strategy> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(Strategy::ALL.map(Strategy::as_str)).map(|name| {
        Strategy::ALL
            .into_iter()
            .find(|s| s.as_str() == name)
            .expect("clap accepted only these names")
    })
}

fn main() -> ExitCode {
    tune_allocator();
    let cli = Cli::parse();
    match cli.command {
        Command::Solve {
            file,
            strategy,
            json,
            progress,
            svg,
        } => solve(&file, strategy, json, progress, svg.as_deref()),
        Command::Serve(args) => match uavplan::http::serve_main(*args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("uavplan serve: {e}");
                ExitCode::from(2)
            }
        },
        Command::Soak(args) => match cli::soak::run(args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("soak: invariant violated: {e}");
                ExitCode::from(1)
            }
        },
        Command::Loadgen(args) => match cli::loadgen::run(args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Command::Bench {
            scenarios,
            repeats,
            only,
            json,
            sustained,
            scenario,
            threads,
        } => match match sustained {
            Some(secs) => cli::bench::run_sustained(&scenario, secs, threads, json),
            None => cli::bench::run(&scenarios, repeats, only.as_deref(), json),
        } {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
    }
}

fn solve(
    file: &std::path::Path,
    strategy: Option<Strategy>,
    json: bool,
    show_progress: bool,
    svg: Option<&std::path::Path>,
) -> ExitCode {
    let text = match std::fs::read_to_string(file) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read {}: {e}", file.display());
            return ExitCode::from(2);
        }
    };
    let mut scenario = match Scenario::from_json(&text) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: invalid scenario: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some(s) = strategy {
        scenario.solver.strategy = s;
    }
    let cancel = AtomicBool::new(false);
    let mut report = |p: &planner::Progress| {
        if show_progress {
            eprintln!(
                "{}solve {:>3} step {:>3} obstacle {:>4} {} mesh {:>5} newton {:>3} tf {:.6} min g {:.4} N {:?} k {:?} {:.1} ms",
                p.leg.map_or_else(String::new, |l| format!("leg {l} ")),
                p.bvp_solve,
                p.step,
                p.obstacle.map_or("-".to_string(), |o| o.to_string()),
                if p.converged { "ok  " } else { "FAIL" },
                p.mesh_points,
                p.newton_iterations,
                p.flight_time,
                p.min_clearance,
                p.n,
                p.k,
                p.elapsed_ms
            );
        }
    };
    let result = match planner::plan(&scenario, &mut report, &cancel) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: invalid scenario: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some(path) = svg {
        // Drawn in the planning frame: geofences as their fitted obstacles, WGS84 as local metres.
        let drawn = scenario.expanded().map(|(s, _)| s.into_owned());
        let drawn = drawn.as_ref().unwrap_or(&scenario);
        if let Err(e) = std::fs::write(path, uavplan::render::svg::plot(drawn, &result)) {
            eprintln!("error: cannot write {}: {e}", path.display());
            return ExitCode::from(2);
        }
    }
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&result).expect("results serialize")
        );
    } else {
        print!("{}", summary(&result));
    }
    if result.status == PlanStatus::Succeeded {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// The human summary: flight time, the paper's Table-1 parameters, Table-2 statistics, clearances.
fn summary(r: &PlanResult) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let name = r.name.as_deref().unwrap_or("scenario");
    let _ = writeln!(s, "{name}: {} ({})", status_word(r), r.strategy.as_str());
    if let Some(c) = &r.candidate {
        let source = serde_json::to_value(c.source).expect("serializes");
        let _ = writeln!(
            s,
            "  candidate     {} {}",
            source.as_str().unwrap_or_default(),
            c.index
        );
    }
    if let Some(t) = r.flight_time {
        let _ = writeln!(s, "  flight time   {t:.6}");
    }
    if let Some(l) = r.path_length {
        let _ = writeln!(s, "  path length   {l:.6}");
    }
    if let (Some(lb), Some(gap)) = (r.lower_bound, r.optimality_gap) {
        let _ = writeln!(s, "  lower bound   {lb:.6}  (gap {:.3}%)", gap * 100.0);
    }
    if let Some(f) = &r.failure {
        let _ = writeln!(s, "  failure       {}", f.reason);
    }
    for l in r.legs.iter().flatten() {
        let _ = writeln!(
            s,
            "  leg {:>3}       t {:.6} + {:.6}  {:?} → {:?}",
            l.index, l.t_start, l.flight_time, l.from, l.to
        );
    }
    let _ = writeln!(s, "  obstacle      N        k   clearance");
    for (i, o) in r.obstacles.iter().enumerate() {
        let c = o
            .clearance
            .map_or_else(|| "-".to_string(), |c| format!("{c:.4}"));
        let _ = writeln!(s, "  {i:>8} {:>6} {:>8.4} {:>11}", o.n, o.k, c);
    }
    let st = &r.stats;
    let _ = writeln!(
        s,
        "  last BVP: {} mesh points, {} ODE evals, {} BC evals",
        st.mesh_points, st.ode_evals, st.bc_evals
    );
    let _ = writeln!(
        s,
        "  continuation: {} BVP solves, {} Newton iterations, {:.2} ms",
        st.bvp_solves, st.newton_iterations, st.wall_time_ms
    );
    s
}

fn status_word(r: &PlanResult) -> &'static str {
    match r.status {
        PlanStatus::Succeeded => "succeeded",
        PlanStatus::Failed => "failed",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The option index is mimalloc's purge delay: v3's default for it is 1000 ms (the options
    /// either side default to 1 and 0), and setting it reads back.
    #[test]
    fn purge_delay_option_index() {
        if std::env::var_os("MIMALLOC_PURGE_DELAY").is_none() {
            // SAFETY: option getter of the linked mimalloc.
            let default = unsafe { libmimalloc_sys::mi_option_get(MI_OPTION_PURGE_DELAY) };
            assert_eq!(default, 1000);
        }
        tune_allocator();
        // SAFETY: as above.
        let now = unsafe { libmimalloc_sys::mi_option_get(MI_OPTION_PURGE_DELAY) };
        assert_eq!(now, PURGE_DELAY_MS);
    }
}
