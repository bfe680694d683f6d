//! Test helpers: spawn the service on 127.0.0.1:0, a controllable fake planner, an SSE reader;
//! [`redis`]: a real `redis-server` and `uavplan serve` replicas.
#![allow(dead_code)]
pub mod logs;
pub mod redis;

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use serde_json::Value;
use uavplan::http::{PlanFn, ServeArgs, Server};
use uavplan::planner::{Failure, FailureCode, PlanResult, PlanStatus, Progress, Strategy};
use uavplan::scenario::{Scenario, ScenarioError};

/// Every test is bounded by this.
pub const TEST_TIMEOUT: Duration = Duration::from_secs(60);

pub struct TestApp {
    pub server: Server,
    pub url: String,
    pub client: reqwest::Client,
}

impl TestApp {
    pub fn at(&self, path: &str) -> String {
        format!("{}{}", self.url, path)
    }

    /// GET a path and return its body as text.
    pub async fn get_text(&self, path: &str) -> String {
        let r = self
            .client
            .get(self.at(path))
            .send()
            .await
            .expect("request");
        r.text().await.expect("body")
    }

    /// POST a JSON text to a path.
    pub async fn post_json(&self, path: &str, body: &str) -> reqwest::Response {
        self.client
            .post(self.at(path))
            .header("content-type", "application/json")
            .body(body.to_string())
            .send()
            .await
            .expect("request")
    }

    /// POST /v1/plans, expect 202, return the id.
    pub async fn submit(&self, body: &str) -> String {
        let r = self.post_json("/v1/plans", body).await;
        assert_eq!(r.status(), 202, "submit: {:?}", r.text().await);
        let v: Value = r.json().await.unwrap();
        v["id"].as_str().unwrap().to_string()
    }

    /// DELETE a job (cancel it).
    pub async fn cancel(&self, id: &str) -> reqwest::Response {
        self.client
            .delete(self.at(&format!("/v1/plans/{id}")))
            .send()
            .await
            .unwrap()
    }

    /// The Prometheus text of `/metrics`.
    pub async fn metrics(&self) -> String {
        self.client
            .get(self.at("/metrics"))
            .send()
            .await
            .unwrap()
            .text()
            .await
            .unwrap()
    }

    pub async fn get_job(&self, id: &str) -> Value {
        let r = self
            .client
            .get(self.at(&format!("/v1/plans/{id}")))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        r.json().await.unwrap()
    }

    /// GET a job with an API key.
    pub async fn get_job_with(&self, id: &str, token: &str) -> Value {
        let r = self
            .client
            .get(self.at(&format!("/v1/plans/{id}")))
            .bearer_auth(token)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        r.json().await.unwrap()
    }

    /// Poll GET (with an API key) until the job's status is one of `statuses`.
    pub async fn wait_status_with(&self, id: &str, token: &str, statuses: &[&str]) -> Value {
        let t0 = Instant::now();
        loop {
            let v = self.get_job_with(id, token).await;
            if statuses.contains(&v["status"].as_str().unwrap_or("")) {
                return v;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "job {id} stuck in {v}"
            );
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
    }

    /// Poll GET until the job's status is one of `statuses`.
    pub async fn wait_status(&self, id: &str, statuses: &[&str]) -> Value {
        let t0 = Instant::now();
        loop {
            let v = self.get_job(id).await;
            if statuses.contains(&v["status"].as_str().unwrap_or("")) {
                return v;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "job {id} stuck in {v}"
            );
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
    }

    /// Open the SSE stream of a job.
    pub async fn events(&self, id: &str, last_event_id: Option<u64>) -> SseReader {
        let mut req = self.client.get(self.at(&format!("/v1/plans/{id}/events")));
        if let Some(l) = last_event_id {
            req = req.header("last-event-id", l.to_string());
        }
        let r = req.send().await.unwrap();
        assert_eq!(r.status(), 200);
        assert!(r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/event-stream"));
        SseReader {
            stream: Box::pin(r.bytes_stream()),
            buf: String::new(),
        }
    }
}

/// Spawn the fake-planner service on this address.
pub async fn spawn_fake_on(
    addr: std::net::SocketAddr,
    tweak: impl FnOnce(&mut ServeArgs),
) -> TestApp {
    spawn_at(addr, tweak, fake_planner()).await
}

/// Spawn the service with these settings (address forced to 127.0.0.1:0) and planner.
pub async fn spawn_app_with(tweak: impl FnOnce(&mut ServeArgs), planner: PlanFn) -> TestApp {
    spawn_at("127.0.0.1:0".parse().unwrap(), tweak, planner).await
}

async fn spawn_at(
    addr: std::net::SocketAddr,
    tweak: impl FnOnce(&mut ServeArgs),
    planner: PlanFn,
) -> TestApp {
    let mut args = ServeArgs {
        workers: Some(2),
        queue: 8,
        shutdown_grace: 1.0,
        sse_keepalive: 1.0,
        ..ServeArgs::default()
    };
    tweak(&mut args);
    args.addr = addr;
    let cfg = args.validate().expect("valid test settings");
    let server = Server::bind(cfg, planner).await.expect("bind");
    let url = format!("http://127.0.0.1:{}", server.addr.port());
    TestApp {
        server,
        url,
        client: reqwest::Client::builder()
            .timeout(Duration::from_secs(30))
            .build()
            .unwrap(),
    }
}

/// Spawn with the fake planner.
pub async fn spawn_fake(tweak: impl FnOnce(&mut ServeArgs)) -> TestApp {
    spawn_app_with(tweak, fake_planner()).await
}

/// Spawn with the real planner.
pub async fn spawn_real() -> TestApp {
    spawn_app_with(|_| {}, uavplan::http::default_planner()).await
}

/// A scenario whose `name` drives [`fake_planner`].
pub fn fake(name: &str) -> String {
    format!(r#"{{"name":"{name}","start":[0,0],"goal":[10,10],"speed":1}}"#)
}

/// Same, with a time limit.
pub fn fake_limited(name: &str, limit_s: f64) -> String {
    format!(
        r#"{{"name":"{name}","start":[0,0],"goal":[10,10],"speed":1,"solver":{{"time_limit_s":{limit_s}}}}}"#
    )
}

fn progress(step: u32, t0: Instant) -> Progress {
    Progress {
        strategy: Strategy::Sequential,
        obstacle: None,
        step,
        n: vec![],
        k: vec![],
        scale: vec![],
        bvp_solve: step as usize,
        converged: true,
        mesh_points: 10,
        newton_iterations: 1,
        min_clearance: 1.0,
        flight_time: 14.0 + step as f64,
        elapsed_ms: t0.elapsed().as_secs_f64() * 1e3,
        path: vec![vec![0.0, 0.0], vec![10.0, 10.0]],
        leg: None,
    }
}

fn result(s: &Scenario, status: PlanStatus, failure: Option<Failure>) -> PlanResult {
    PlanResult {
        status,
        flight_time: Some(14.142135623730951),
        path_length: Some(14.142135623730951),
        failure,
        ..PlanResult::unsolved(s)
    }
}

/// A planner driven by the scenario's name:
/// * `fast`: 3 progress reports, then success;
/// * `slow`: a progress report every 5 ms until cancelled (at most 30 s);
/// * `sleep-<ms>`: like slow, but succeeds after `<ms>` milliseconds;
/// * `big`: 16 progress reports of ~0.6 MB each, then success;
/// * `stubborn`: a progress report every 5 ms until cancelled, then success all the same;
/// * `panic`: panics;
/// * `reject`: returns `Err`.
pub fn fake_planner() -> PlanFn {
    Arc::new(
        |s: &Scenario,
         progress: &mut dyn FnMut(&Progress),
         cancel: &AtomicBool|
         -> Result<PlanResult, ScenarioError> {
            let t0 = Instant::now();
            let name = s.name.clone().unwrap_or_default();
            let cancelled = |step| {
                Ok(result(
                    s,
                    PlanStatus::Failed,
                    Some(Failure {
                        code: FailureCode::Cancelled,
                        reason: "cancelled".into(),
                        continuation_step: Some(step),
                        obstacle: None,
                        leg: None,
                    }),
                ))
            };
            match name.as_str() {
                "fast" => {
                    for i in 1..=3 {
                        progress(&progress_of(i, t0));
                    }
                    Ok(result(s, PlanStatus::Succeeded, None))
                }
                "panic" => panic!("fake solver bug"),
                "big" => {
                    // 16 progress reports of ~0.6 MB each (a 20000-point path), then success.
                    for i in 1..=16 {
                        let mut p = progress_of(i, t0);
                        p.path = (0..20_000)
                            .map(|j| vec![j as f64 * 1.000_000_1, i as f64 + 0.123_456_789])
                            .collect();
                        progress(&p);
                    }
                    Ok(result(s, PlanStatus::Succeeded, None))
                }
                "stubborn" => {
                    // Runs until cancelled, then returns a success anyway (as a search that
                    // stops early with the best route so far would).
                    while !cancel.load(Ordering::SeqCst) && t0.elapsed() < Duration::from_secs(30) {
                        progress(&progress_of(1, t0));
                        std::thread::sleep(Duration::from_millis(5));
                    }
                    Ok(result(s, PlanStatus::Succeeded, None))
                }
                "reject" => Err(ScenarioError::new("obstacles", "rejected by the fake")),
                other => {
                    let until = other
                        .strip_prefix("sleep-")
                        .and_then(|ms| ms.parse::<u64>().ok())
                        .map(Duration::from_millis)
                        .unwrap_or(Duration::from_secs(30));
                    let mut step = 0;
                    while t0.elapsed() < until {
                        if cancel.load(Ordering::SeqCst) {
                            return cancelled(step);
                        }
                        step += 1;
                        progress(&progress_of(step, t0));
                        std::thread::sleep(Duration::from_millis(5));
                    }
                    if other.starts_with("sleep-") {
                        Ok(result(s, PlanStatus::Succeeded, None))
                    } else {
                        cancelled(step)
                    }
                }
            }
        },
    )
}

fn progress_of(step: u32, t0: Instant) -> Progress {
    progress(step, t0)
}

/// One server-sent event.
#[derive(Clone, Debug, PartialEq)]
pub struct Sse {
    pub id: Option<u64>,
    pub event: String,
    pub data: String,
}

impl Sse {
    pub fn json(&self) -> Value {
        serde_json::from_str(&self.data).expect("event data is JSON")
    }
    pub fn is_final(&self) -> bool {
        matches!(self.event.as_str(), "succeeded" | "failed" | "cancelled")
    }
}

type ByteStream =
    std::pin::Pin<Box<dyn futures_util::Stream<Item = reqwest::Result<axum::body::Bytes>> + Send>>;

pub struct SseReader {
    stream: ByteStream,
    buf: String,
}

impl SseReader {
    /// The next event (keep-alive comments skipped); None when the stream ends.
    pub async fn next(&mut self) -> Option<Sse> {
        loop {
            if let Some(pos) = self.buf.find("\n\n") {
                let block: String = self.buf.drain(..pos + 2).collect();
                let mut ev = Sse {
                    id: None,
                    event: "message".into(),
                    data: String::new(),
                };
                let mut data = vec![];
                let mut any = false;
                for line in block.lines() {
                    if line.starts_with(':') || line.is_empty() {
                        continue;
                    }
                    let (k, v) = line.split_once(':').unwrap_or((line, ""));
                    let v = v.strip_prefix(' ').unwrap_or(v);
                    any = true;
                    match k {
                        "id" => ev.id = v.parse().ok(),
                        "event" => ev.event = v.to_string(),
                        "data" => data.push(v.to_string()),
                        _ => {}
                    }
                }
                if !any {
                    continue;
                }
                ev.data = data.join("\n");
                return Some(ev);
            }
            match tokio::time::timeout(Duration::from_secs(20), self.stream.next()).await {
                Ok(Some(Ok(chunk))) => self
                    .buf
                    .push_str(&String::from_utf8_lossy(&chunk).replace("\r\n", "\n")),
                Ok(_) => return None,
                Err(_) => panic!("no SSE data for 20 s"),
            }
        }
    }

    /// Read up to and including the final event, then check that the stream ends.
    pub async fn until_final(&mut self) -> Vec<Sse> {
        let mut out = vec![];
        while let Some(ev) = self.next().await {
            let fin = ev.is_final();
            out.push(ev);
            if fin {
                assert!(
                    self.next().await.is_none(),
                    "the stream ends after the final event"
                );
                return out;
            }
        }
        panic!("the stream ended without a final event: {out:?}");
    }

    /// Read `n` events.
    pub async fn take(&mut self, n: usize) -> Vec<Sse> {
        let mut out = vec![];
        for _ in 0..n {
            out.push(self.next().await.expect("an event"));
        }
        out
    }
}

/// Run a test body under [`TEST_TIMEOUT`].
pub async fn bounded<F: std::future::Future<Output = ()>>(f: F) {
    tokio::time::timeout(TEST_TIMEOUT, f)
        .await
        .expect("test took longer than its time limit");
}

/// Where a [`gated_planner`] pauses: how many solves reached their gate.
#[derive(Default)]
pub struct Gate {
    pub paused: AtomicUsize,
}

impl Gate {
    /// Wait until `n` solves have paused at the gate.
    pub async fn wait_paused(&self, n: usize) {
        let t0 = Instant::now();
        while self.paused.load(Ordering::SeqCst) < n {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "no solve reached the gate"
            );
            tokio::time::sleep(Duration::from_millis(2)).await;
        }
    }
}

/// The real planner, paused at the first progress report that `at` accepts: there it waits
/// (at most 20 s) for its cancel flag (DELETE, the watchdog, shutdown, a client gone), then
/// goes on. So a test cancels at a known phase of the real search.
pub fn gated_planner(at: fn(&Progress) -> bool) -> (PlanFn, Arc<Gate>) {
    let gate = Arc::new(Gate::default());
    let g = gate.clone();
    let planner: PlanFn = Arc::new(
        move |s: &Scenario, progress: &mut dyn FnMut(&Progress), cancel: &AtomicBool| {
            let mut hit = false;
            let mut report = |p: &Progress| {
                progress(p);
                if !hit && at(p) {
                    hit = true;
                    g.paused.fetch_add(1, Ordering::SeqCst);
                    let t0 = Instant::now();
                    while !cancel.load(Ordering::SeqCst) && t0.elapsed() < Duration::from_secs(20) {
                        std::thread::sleep(Duration::from_millis(2));
                    }
                }
            };
            uavplan::planner::plan(s, &mut report, cancel)
        },
    );
    (planner, gate)
}

/// Where a [`held_planner`] holds its solves: how many arrived there, and their release.
#[derive(Default)]
pub struct Hold {
    pub entered: AtomicUsize,
    released: AtomicBool,
}

impl Hold {
    /// Wait until `n` solves are held.
    pub async fn wait_entered(&self, n: usize) {
        let t0 = Instant::now();
        while self.entered.load(Ordering::SeqCst) < n {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "no solve reached the hold"
            );
            tokio::time::sleep(Duration::from_millis(2)).await;
        }
    }

    /// Let every held solve (and every later one) go on and succeed.
    pub fn release(&self) {
        self.released.store(true, Ordering::SeqCst);
    }
}

/// A planner whose solves wait until [`Hold::release`] (at most 20 s, or until cancelled),
/// then succeed: a `/v1/solve` request in flight for exactly as long as a test needs.
pub fn held_planner() -> (PlanFn, Arc<Hold>) {
    let hold = Arc::new(Hold::default());
    let h = hold.clone();
    let planner: PlanFn = Arc::new(
        move |s: &Scenario, _: &mut dyn FnMut(&Progress), cancel: &AtomicBool| {
            h.entered.fetch_add(1, Ordering::SeqCst);
            let t0 = Instant::now();
            while !h.released.load(Ordering::SeqCst)
                && !cancel.load(Ordering::SeqCst)
                && t0.elapsed() < Duration::from_secs(20)
            {
                std::thread::sleep(Duration::from_millis(2));
            }
            Ok(result(s, PlanStatus::Succeeded, None))
        },
    );
    (planner, hold)
}

/// A progress report of the k-refinement (post-processing): every obstacle full size, every
/// `k` below the default initial 0.01. Reached only once a feasible route exists.
pub fn refining(p: &Progress) -> bool {
    p.converged && !p.k.is_empty() && p.k.iter().all(|&k| k < 0.0099)
}

/// Any progress report (the continuation is running; nothing feasible yet).
pub fn first_report(_: &Progress) -> bool {
    true
}

/// The text of a bundled scenario, `scenarios/NAME.json`.
pub fn scenario_text(name: &str) -> String {
    let path = format!("{}/scenarios/{name}.json", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).expect(&path)
}

/// Paper example 1 (2D, four ellipses) with these solver settings (a JSON object's inside).
pub fn ex1_with(solver: &str) -> String {
    let mut v: Value = serde_json::from_str(&scenario_text("ex1")).expect("ex1 parses");
    v["solver"] = serde_json::from_str(&format!("{{{solver}}}")).expect("solver settings");
    v.to_string()
}

/// Check a `best_so_far` object: a route that avoids every obstacle, not slower than
/// the lower bound (when one is given).
pub fn check_best_so_far(b: &Value, obstacles: usize, lower_bound: Option<f64>) {
    let ft = b["flight_time"].as_f64().expect("best_so_far.flight_time");
    assert!(ft > 0.0 && b["path_length"].as_f64().unwrap() > 0.0, "{b}");
    if let Some(lb) = lower_bound {
        assert!(
            ft >= lb * (1.0 - 1e-9),
            "flight time {ft} below the bound {lb}"
        );
    }
    assert!(!b["trajectory"].as_array().unwrap().is_empty());
    let obs = b["obstacles"].as_array().unwrap();
    assert_eq!(obs.len(), obstacles);
    for o in obs {
        assert!(o["clearance"].as_f64().unwrap() >= 0.0, "{b}");
    }
}
