//! What the HTTP layer costs beside the solve, without the solver's own sensitivity to sharing
//! its cores: the service with a stand-in planner that spins (wall clock) for the library's
//! mean ex1 solve time and returns the library's ex1 result, driven by `uavplan loadgen` at
//! concurrency 2, 4 and 16. With 2 workers the ideal is 2 / T solves/s; the shortfall is the
//! HTTP path, the queue, the wake-ups and the load generator (on the same cores).
//!
//! `cargo bench --bench http_overhead [-- SECONDS]` (default 5 s per point; the service reads
//! the `UAVPLAN_*` variables of `uavplan serve`, e.g. `UAVPLAN_HTTP_SCHED=normal`). Loopback.
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use uavplan::http::workers::pool::PlanFn;
use uavplan::http::{Config, Server};
use uavplan::planner;
use uavplan::scenario::Scenario;

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let secs: f64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(5.0);
    let root = env!("CARGO_MANIFEST_DIR");
    let path = format!("{root}/scenarios/ex1.json");
    let sc = Scenario::from_json(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let cancel = AtomicBool::new(false);
    // The library's mean solve time, sustained on this thread.
    let (t0, mut n) = (Instant::now(), 0u32);
    let mut result = None;
    while t0.elapsed() < Duration::from_secs(2) || n < 20 {
        result = Some(planner::plan(&sc, &mut |_| {}, &cancel).unwrap());
        n += 1;
    }
    let solve = t0.elapsed() / n;
    let result = result.unwrap();
    println!(
        "library ex1: {:.3} ms per solve sustained ({n} solves, {:.1} solves/s)",
        solve.as_secs_f64() * 1e3,
        1.0 / solve.as_secs_f64()
    );

    let stand_in: PlanFn = Arc::new(move |_, _, _| {
        let t = Instant::now();
        while t.elapsed() < solve {
            std::hint::spin_loop();
        }
        Ok(result.clone())
    });
    // The service's settings, from the same environment variables as `uavplan serve`
    // (UAVPLAN_WORKERS, UAVPLAN_HTTP_SCHED, UAVPLAN_WORKER_SPIN_US, …), on a free port.
    #[derive(clap::Parser)]
    struct Env {
        #[command(flatten)]
        serve: uavplan::http::ServeArgs,
    }
    let mut args = <Env as clap::Parser>::parse_from(["http_overhead"]).serve;
    args.addr = "127.0.0.1:0".parse().unwrap();
    let cfg: Config = args.validate().expect("valid UAVPLAN_* settings");
    let workers = cfg.workers;
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("uavplan-http".into())
        .spawn(move || {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .unwrap();
            rt.block_on(async move {
                let server = Server::bind(cfg, stand_in).await.unwrap();
                tx.send(server.url()).unwrap();
                server.wait().await;
            });
        })
        .unwrap();
    let url = rx.recv().unwrap();
    let ideal = workers as f64 / solve.as_secs_f64();
    println!(
        "stand-in planner spinning {:.3} ms, {workers} workers: ideal {ideal:.1} solves/s",
        solve.as_secs_f64() * 1e3
    );
    println!(
        "{:<14} {:>10} {:>8} {:>8} {:>8}",
        "concurrency", "solves/s", "p50 ms", "p99 ms", "of ideal"
    );
    for c in [2, 4, 16] {
        let out = Command::new(env!("CARGO_BIN_EXE_uavplan"))
            .args(["loadgen", "--url", &url, "--scenario", &path, "--json"])
            .args([
                "--concurrency",
                &c.to_string(),
                "--duration",
                &secs.to_string(),
            ])
            .output()
            .expect("run uavplan loadgen");
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("loadgen --json");
        let sps = v["solves_per_second"].as_f64().unwrap();
        println!(
            "{:<14} {:>10.1} {:>8.2} {:>8.2} {:>7.1} %",
            c,
            sps,
            v["latency_ms"]["p50"].as_f64().unwrap(),
            v["latency_ms"]["p99"].as_f64().unwrap(),
            100.0 * sps / ideal
        );
    }
}
