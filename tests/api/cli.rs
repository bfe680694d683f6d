//! `uavplan serve` as a process: settings from flags and environment, a real solve, SIGTERM.
//! Needs `src/main.rs` to dispatch `serve` to `uavplan::http::serve_main`.
#![cfg(unix)]

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// Kills the child if the test fails before it exits.
struct Guard(Child);

impl Drop for Guard {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

/// Start `uavplan serve --log-format json ARGS` (RUST_LOG=info, these environment variables);
/// the child and the fields of its `listening` log line.
fn start_serve(args: &[&str], env: &[(&str, &str)]) -> (Guard, Value) {
    let child = Command::new(env!("CARGO_BIN_EXE_uavplan"))
        .args(["serve", "--log-format", "json"])
        .args(args)
        .envs(env.iter().copied())
        .env("RUST_LOG", "info")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("run uavplan serve");
    let mut guard = Guard(child);
    let stdout = guard.0.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let fields = loop {
        let line = rx
            .recv_timeout(Duration::from_secs(20))
            .expect("a 'listening' log line");
        let Ok(v) = serde_json::from_str::<Value>(&line) else {
            continue;
        };
        if v["fields"]["message"] == "listening" {
            break v["fields"].clone();
        }
    };
    (guard, fields)
}

#[tokio::test]
async fn serve_process_solves_and_stops_on_sigterm() {
    crate::helpers::bounded(async {
        let (mut guard, listening) = start_serve(
            &["--addr", "127.0.0.1:0", "--workers", "1"],
            &[("UAVPLAN_QUEUE", "3")],
        );
        // The startup line says how the service is set up.
        assert_eq!(listening["workers"], 1, "{listening}");
        assert_eq!(listening["store"], "memory", "{listening}");
        assert_eq!(listening["auth"], "open", "{listening}");
        assert_eq!(listening["api_keys"], 0, "{listening}");
        assert_eq!(listening["protected_mode"], "on", "{listening}");
        assert_eq!(listening["admin_addr"], "none", "{listening}");
        let addr = listening["addr"].as_str().unwrap().to_string();
        let url = format!("http://{addr}");
        let client = reqwest::Client::new();
        let ready: Value = client
            .get(format!("{url}/readyz"))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        assert_eq!(ready["queue_capacity"], 3, "UAVPLAN_QUEUE is read");
        assert_eq!(ready["workers"], 1);
        let ex1 =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/ex1.json"))
                .unwrap();
        let r = client
            .post(format!("{url}/v1/solve"))
            .header("content-type", "application/json")
            .body(ex1)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["status"], "succeeded");

        let pid = guard.0.id().to_string();
        let t0 = Instant::now();
        assert!(Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success());
        let status = loop {
            if let Some(s) = guard.0.try_wait().unwrap() {
                break s;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(15),
                "no exit after SIGTERM"
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        };
        assert!(status.success(), "exit status {status}");
    })
    .await
}

#[tokio::test]
async fn the_startup_line_states_auth_protected_mode_and_the_admin_listener() {
    crate::helpers::bounded(async {
        let keys =
            std::env::temp_dir().join(format!("uavplan-startup-keys-{}", std::process::id()));
        std::fs::write(&keys, "alpha 0123456789abcdef\nbeta fedcba9876543210\n").unwrap();
        let (_guard, listening) = start_serve(
            &[
                "--addr",
                "127.0.0.1:0",
                "--admin-addr",
                "127.0.0.1:0",
                "--workers",
                "2",
                "--protected-mode",
                "off",
            ],
            &[("UAVPLAN_API_KEYS_FILE", keys.to_str().unwrap())],
        );
        let _ = std::fs::remove_file(&keys);
        assert_eq!(listening["workers"], 2, "{listening}");
        assert_eq!(listening["auth"], "api_keys", "{listening}");
        assert_eq!(listening["api_keys"], 2, "{listening}");
        assert_eq!(listening["protected_mode"], "off", "{listening}");
        assert_eq!(listening["store"], "memory", "{listening}");
        let line = listening.to_string();
        assert!(
            !line.contains("0123456789abcdef"),
            "no token in the log: {line}"
        );
        // The admin listener it names serves the probes.
        let admin = listening["admin_addr"].as_str().unwrap();
        assert_ne!(admin, listening["addr"].as_str().unwrap());
        let r = reqwest::get(format!("http://{admin}/healthz"))
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
    })
    .await
}

#[test]
fn serve_rejects_a_bad_setting() {
    let out = Command::new(env!("CARGO_BIN_EXE_uavplan"))
        .args(["serve", "--workers", "0", "--addr", "127.0.0.1:0"])
        .output()
        .expect("run uavplan serve");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--workers"), "{err}");
}

/// Run `uavplan loadgen ARGS --json` (blocking, off the runtime) and parse its one JSON line.
async fn loadgen(args: Vec<String>) -> Value {
    tokio::task::spawn_blocking(move || {
        let out = Command::new(env!("CARGO_BIN_EXE_uavplan"))
            .arg("loadgen")
            .args(&args)
            .arg("--json")
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("run uavplan loadgen");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).expect("one JSON line")
    })
    .await
    .unwrap()
}

#[tokio::test]
async fn loadgen_counts_outcomes_and_reports_latencies() {
    crate::helpers::bounded(async {
        let app = crate::helpers::spawn_real().await;
        let dir = std::env::temp_dir().join(format!("uavplan-loadgen-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("bad.json");
        std::fs::write(&bad, r#"{"start":[0,0],"goal":[10,10],"speed":-1}"#).unwrap();
        let run = |mode: &str, scenario: &str| {
            let args = ["--url", &app.url, "--scenario", scenario, "--mode", mode]
                .into_iter()
                .map(String::from)
                .chain(["--concurrency", "3", "--requests", "12"].map(String::from))
                .collect::<Vec<_>>();
            loadgen(args)
        };
        for mode in ["sync", "async"] {
            let v = run(mode, "scenarios/ex1.json").await;
            assert_eq!(v["mode"], mode);
            assert_eq!(v["concurrency"], 3);
            let o = &v["outcomes"];
            assert_eq!(o["succeeded"], 12, "{mode}: {v}");
            for k in ["failed", "cancelled", "429", "other_errors"] {
                assert_eq!(o[k], 0, "{mode} {k}: {v}");
            }
            let l = &v["latency_ms"];
            let q = |k: &str| l[k].as_f64().unwrap();
            assert!(
                0.0 < q("min") && q("min") <= q("p10") && q("p10") <= q("p50"),
                "{v}"
            );
            assert!(q("p50") <= q("p95"), "{v}");
            assert!(q("p95") <= q("p99") && q("p99") <= q("max"), "{v}");
            let sps = v["solves_per_second"].as_f64().unwrap();
            let d = v["duration_s"].as_f64().unwrap();
            assert!(
                (sps * d - 12.0).abs() < 1e-6,
                "solves/s × duration = solves: {v}"
            );
        }
        // An invalid scenario: every request is a 422, counted as an error, none as solved.
        let v = run("sync", bad.to_str().unwrap()).await;
        assert_eq!(v["outcomes"]["other_errors"], 12, "{v}");
        assert_eq!(v["outcomes"]["succeeded"], 0);
        assert_eq!(v["solves_per_second"], 0.0);
        let _ = std::fs::remove_dir_all(&dir);
    })
    .await
}

/// Resident memory of a process (`VmRSS` in `/proc/PID/status`), bytes; `None` without `/proc`.
fn resident_bytes(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// `--keep-bytes` bounds what the finished jobs really hold: after many more bytes of results
/// than it allows (12 results of 100 000 samples, ≈ 10 MB each, through 24 MiB), the
/// process's resident memory is at most 1.3 × `--keep-bytes` above its idle baseline.
#[tokio::test]
async fn resident_memory_stays_within_keep_bytes() {
    if resident_bytes(std::process::id()).is_none() {
        eprintln!("skipped: no /proc/PID/status to read resident memory from");
        return;
    }
    crate::helpers::bounded(async {
        const KEEP: u64 = 24 << 20;
        const JOBS: usize = 12;
        let keep = KEEP.to_string();
        let (guard, listening) = start_serve(
            &[
                "--addr",
                "127.0.0.1:0",
                "--workers",
                "2",
                "--keep-bytes",
                &keep,
            ],
            &[],
        );
        let pid = guard.0.id();
        let url = format!("http://{}", listening["addr"].as_str().unwrap());
        let client = reqwest::Client::new();
        assert_eq!(
            client
                .get(format!("{url}/readyz"))
                .send()
                .await
                .unwrap()
                .status(),
            200
        );
        let idle = resident_bytes(pid).unwrap();
        let body = r#"{"start":[0,0],"goal":[1000,300],"speed":10,"samples":100000}"#;
        // Two clients, one per worker, each solving half the jobs one after the other.
        let clients = (0..2).map(|_| {
            let (client, url) = (client.clone(), url.clone());
            tokio::spawn(async move {
                let mut total = 0;
                for _ in 0..JOBS / 2 {
                    let r = client
                        .post(format!("{url}/v1/solve"))
                        .header("content-type", "application/json")
                        .body(body)
                        .send()
                        .await
                        .unwrap();
                    assert_eq!(r.status(), 200);
                    total += r.bytes().await.unwrap().len() as u64;
                }
                total
            })
        });
        let mut results = 0;
        for c in clients.collect::<Vec<_>>() {
            results += c.await.unwrap();
        }
        assert!(
            results > 4 * KEEP,
            "the results ({results} B) exceed --keep-bytes 4×"
        );
        // Resident memory once the allocator has handed back what it freed (at once after a
        // large job; whatever a purge skipped, within its 10 s purge delay): read until it is
        // within the bound, for at most 15 s.
        let bound = idle + KEEP * 13 / 10;
        let t0 = Instant::now();
        let mut rss = resident_bytes(pid).unwrap();
        while rss > bound && t0.elapsed() < Duration::from_secs(15) {
            tokio::time::sleep(Duration::from_millis(200)).await;
            let _ = client.get(format!("{url}/healthz")).send().await;
            rss = resident_bytes(pid).unwrap();
        }
        eprintln!(
            "idle {} MiB, after {JOBS} jobs ({} MiB of results) {} MiB after {} ms, bound {} MiB",
            idle >> 20,
            results >> 20,
            rss >> 20,
            t0.elapsed().as_millis(),
            bound >> 20
        );
        assert!(
            rss <= bound,
            "resident {} MiB > idle {} MiB + 1.3 × --keep-bytes {} MiB",
            rss >> 20,
            idle >> 20,
            KEEP >> 20
        );
        drop(guard);
    })
    .await
}
