//! `uavplan soak`: a bounded soak-and-chaos run against a service on loopback.
//!
//! `jobs` operations in all, `concurrency` at a time, mixed:
//! * 55 % valid submissions (fast scenarios, and the paper's ex1 one time in five), followed to
//!   their final status by polling `GET /v1/plans/{id}`;
//! * 15 % invalid submissions (must get a 4xx JSON error, never a 5xx);
//! * 15 % submit-then-cancel (`DELETE`; the job must end `cancelled`, or `succeeded`/`failed`
//!   when it finished first);
//! * 15 % SSE clients that disconnect after the first event or two and reconnect with
//!   `Last-Event-ID`, checking that the ids continue exactly (no gap, no duplicate) up to the
//!   final event.
//!
//! At the end it checks that every accepted job has a final status and that `/healthz` still
//! answers, and prints the server's resident memory (read from `/proc/PID/status` when `--pid`
//! is given) at the start, every 10 % of the run, and at the end.
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use serde_json::{json, Value};

/// Soak options.
#[derive(clap::Args, Debug, Clone)]
pub struct SoakArgs {
    /// Base URL of the service.
    #[arg(long, default_value = "http://127.0.0.1:8080")]
    pub url: String,
    /// Operations in all.
    #[arg(long, default_value_t = 10_000)]
    pub jobs: u64,
    /// Concurrent clients.
    #[arg(long, default_value_t = 16)]
    pub concurrency: usize,
    /// The server's process id, to report its resident memory.
    #[arg(long)]
    pub pid: Option<u32>,
    /// Stop after this many seconds even if not all operations ran.
    #[arg(long, default_value_t = 900.0)]
    pub max_seconds: f64,
}

#[derive(Default, Debug)]
struct Counts {
    accepted: u64,
    finals: u64,
    succeeded: u64,
    failed: u64,
    cancelled: u64,
    rejected_4xx: u64,
    too_many: u64,
    server_errors: u64,
    transport_errors: u64,
    resumes: u64,
    resume_violations: u64,
    lost: Vec<String>,
}

fn rss_kib(pid: Option<u32>) -> Option<u64> {
    let text = std::fs::read_to_string(format!("/proc/{}/status", pid?)).ok()?;
    text.lines()
        .find(|l| l.starts_with("VmRSS:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// A small deterministic generator (splitmix64), so a run is reproducible.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn valid_scenario(r: u64) -> Value {
    match r % 5 {
        0 => serde_json::from_str(include_str!("../../scenarios/ex1.json")).expect("ex1"),
        1 => json!({"start": [0, 0], "goal": [10, 5], "speed": 2}),
        2 => json!({"start": [0, 0], "goal": [10, 0], "speed": 1,
                    "obstacles": [{"type": "ellipse", "center": [5, 0.6], "semi_axes": [1.5, 1.0], "rotation": 0.3}]}),
        3 => json!({"start": [0, 0, 0], "goal": [10, 8, 2], "speed": 1,
                    "obstacles": [{"type": "cylinder", "center": [5, 3.5], "semi_axes": [1.0, 1.0]}]}),
        _ => json!({"start": [0, 0], "goal": [8, 8], "speed": 3, "samples": 50,
                    "obstacles": [{"type": "ellipse", "center": [3, 3.4], "semi_axes": [1, 1]},
                                  {"type": "ellipse", "center": [6, 5.5], "semi_axes": [0.8, 0.5], "rotation": 1.0}],
                    "solver": {"strategy": "simultaneous"}}),
    }
}

fn invalid_body(r: u64) -> (String, &'static str) {
    match r % 6 {
        0 => (r#"{"start":[0,0],"goal":[1,1],"speed":-1}"#.into(), "application/json"),
        1 => (r#"{"start":[0,0],"goal":[1,1],"speed":1,"bogus":1}"#.into(), "application/json"),
        2 => (r#"{"start":[0,0],"goal":[1,1],"speed":1"#.into(), "application/json"),
        3 => (r#"{"start":[0,0],"goal":[1,1],"speed":1}"#.into(), "text/plain"),
        4 => (r#"{"start":[0,0],"goal":[0,0],"speed":1}"#.into(), "application/json"),
        _ => (
            r#"{"start":[0,0],"goal":[9,9],"speed":1,"obstacles":[{"type":"ellipsoid","center":[1,1,1],"semi_axes":[1,1,1]}]}"#.into(),
            "application/json",
        ),
    }
}

/// Run the soak (blocking: builds its own runtime). `Err` when an invariant was violated.
pub fn run(args: SoakArgs) -> Result<(), String> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| e.to_string())?;
    rt.block_on(drive(args))
}

/// What the soak's clients share: the server, the operations' counter and the counts.
struct Soak {
    client: reqwest::Client,
    base: String,
    counts: Mutex<Counts>,
    /// The next operation's number.
    next: AtomicU64,
    /// Operations in all (`--jobs`).
    total: u64,
    deadline: Instant,
}

async fn drive(args: SoakArgs) -> Result<(), String> {
    let client = reqwest::Client::builder()
        .timeout(Duration::from_secs(120))
        .build()
        .map_err(|e| e.to_string())?;
    let started = Instant::now();
    let soak = Arc::new(Soak {
        client,
        base: args.url.trim_end_matches('/').to_string(),
        counts: Mutex::new(Counts::default()),
        next: AtomicU64::new(0),
        total: args.jobs,
        deadline: started + Duration::from_secs_f64(args.max_seconds),
    });
    let mut rss = vec![(0u64, rss_kib(args.pid))];
    let tasks: Vec<_> = (0..args.concurrency.max(1))
        .map(|_| {
            let soak = soak.clone();
            tokio::spawn(async move { soak.client_loop().await })
        })
        .collect();
    // Memory samples every 10 % of the operations.
    let mut mark = 1;
    while tasks.iter().any(|t| !t.is_finished()) {
        tokio::time::sleep(Duration::from_millis(200)).await;
        let done = soak.next.load(Ordering::Relaxed).min(args.jobs);
        if done * 10 >= mark * args.jobs {
            rss.push((done, rss_kib(args.pid)));
            mark += 1;
        }
    }
    for t in tasks {
        t.await.map_err(|e| e.to_string())?;
    }
    rss.push((args.jobs, rss_kib(args.pid)));
    let health = soak
        .client
        .get(format!("{}/healthz", soak.base))
        .send()
        .await
        .map(|r| r.status().as_u16())
        .unwrap_or(0);
    let c = soak.counts.lock().expect("counts");
    let el = started.elapsed().as_secs_f64();
    println!(
        "soak: {} operations in {el:.1} s",
        soak.next.load(Ordering::Relaxed).min(args.jobs)
    );
    print_report(&c, health, &rss);
    let problems = problems(&c, health);
    if problems.is_empty() {
        println!("  all invariants held");
        Ok(())
    } else {
        Err(problems.join("; "))
    }
}

/// The counts, `/healthz` after the run and the server's memory samples, on stdout.
fn print_report(c: &Counts, health: u16, rss: &[(u64, Option<u64>)]) {
    println!(
        "  accepted {}  final statuses seen {}  (succeeded {} failed {} cancelled {})",
        c.accepted, c.finals, c.succeeded, c.failed, c.cancelled
    );
    println!(
        "  rejected 4xx {}  429/503 {}  5xx {}  transport errors {}",
        c.rejected_4xx, c.too_many, c.server_errors, c.transport_errors
    );
    println!(
        "  SSE resumes {}  resume violations {}",
        c.resumes, c.resume_violations
    );
    println!("  /healthz after the run: {health}");
    for (done, kib) in rss {
        match kib {
            Some(k) => println!(
                "  server RSS after {done:>6} ops: {:.1} MiB",
                *k as f64 / 1024.0
            ),
            None => println!("  server RSS after {done:>6} ops: (give --pid)"),
        }
    }
}

/// The invariants the run broke (none: it passed).
fn problems(c: &Counts, health: u16) -> Vec<String> {
    let mut problems = Vec::new();
    if c.finals != c.accepted {
        problems.push(format!(
            "{} accepted jobs without a final status: {:?}",
            c.accepted - c.finals,
            &c.lost[..c.lost.len().min(10)]
        ));
    }
    if c.server_errors > 0 {
        problems.push(format!("{} 5xx responses", c.server_errors));
    }
    if c.resume_violations > 0 {
        problems.push(format!(
            "{} Last-Event-ID resumes with a gap or duplicate",
            c.resume_violations
        ));
    }
    if health != 200 {
        problems.push(format!("/healthz answered {health}"));
    }
    problems
}

impl Soak {
    fn counts(&self) -> std::sync::MutexGuard<'_, Counts> {
        self.counts.lock().expect("counts")
    }

    /// One client: the next operation until all ran or the deadline passed.
    async fn client_loop(&self) {
        loop {
            let i = self.next.fetch_add(1, Ordering::Relaxed);
            if i >= self.total || Instant::now() > self.deadline {
                break;
            }
            self.op(i).await;
        }
    }

    /// Submit a valid scenario; `Some(id)` when accepted.
    async fn submit(&self, body: &Value) -> Option<String> {
        let base = &self.base;
        for _ in 0..200 {
            let resp = match self
                .client
                .post(format!("{base}/v1/plans"))
                .json(body)
                .send()
                .await
            {
                Ok(r) => r,
                Err(_) => {
                    self.counts().transport_errors += 1;
                    return None;
                }
            };
            match resp.status().as_u16() {
                202 => {
                    let v: Value = resp.json().await.ok()?;
                    self.counts().accepted += 1;
                    return v.get("id").and_then(|s| s.as_str()).map(str::to_owned);
                }
                429 | 503 => {
                    self.counts().too_many += 1;
                    tokio::time::sleep(Duration::from_millis(50)).await;
                }
                s if s >= 500 => {
                    self.counts().server_errors += 1;
                    return None;
                }
                _ => {
                    self.counts().rejected_4xx += 1;
                    return None;
                }
            }
        }
        None
    }

    /// Poll the job until it has a final status; records it.
    async fn await_final(&self, id: &str) {
        let base = &self.base;
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(300) {
            if let Ok(r) = self
                .client
                .get(format!("{base}/v1/plans/{id}"))
                .send()
                .await
            {
                match r.status().as_u16() {
                    // Overload (503 with Retry-After, e.g. `overloaded`): poll again later.
                    503 if r.headers().contains_key("retry-after") => {
                        self.counts().too_many += 1;
                    }
                    s if s >= 500 => self.counts().server_errors += 1,
                    _ => {}
                }
                if let Ok(v) = r.json::<Value>().await {
                    let st = v.get("status").and_then(|s| s.as_str()).unwrap_or("");
                    if matches!(st, "succeeded" | "failed" | "cancelled") {
                        let mut c = self.counts();
                        c.finals += 1;
                        match st {
                            "succeeded" => c.succeeded += 1,
                            "failed" => c.failed += 1,
                            _ => c.cancelled += 1,
                        }
                        return;
                    }
                }
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        self.counts().lost.push(id.to_string());
    }

    /// Operation `i`, of the kind its random number picks (see the module's mix).
    async fn op(&self, i: u64) {
        let r = mix(i);
        match r % 100 {
            0..=54 => {
                if let Some(id) = self.submit(&valid_scenario(r >> 8)).await {
                    self.await_final(&id).await;
                }
            }
            55..=69 => self.invalid_submission(r >> 8).await,
            70..=84 => {
                if let Some(id) = self.submit(&valid_scenario(0)).await {
                    let base = &self.base;
                    let _ = self
                        .client
                        .delete(format!("{base}/v1/plans/{id}"))
                        .send()
                        .await;
                    self.await_final(&id).await;
                }
            }
            _ => self.resuming_subscriber(r).await,
        }
    }

    /// An invalid body: a 4xx JSON error (or 429/503), never another answer.
    async fn invalid_submission(&self, r: u64) {
        let (body, ct) = invalid_body(r);
        let sent = self
            .client
            .post(format!("{}/v1/plans", self.base))
            .header("content-type", ct)
            .body(body)
            .send()
            .await;
        let Ok(resp) = sent else {
            self.counts().transport_errors += 1;
            return;
        };
        let s = resp.status().as_u16();
        let json_error = resp
            .json::<Value>()
            .await
            .ok()
            .and_then(|v| v.pointer("/error/code").cloned())
            .is_some();
        let mut c = self.counts();
        if (400..500).contains(&s) && json_error {
            c.rejected_4xx += 1;
        } else if s == 429 || s == 503 {
            c.too_many += 1;
        } else {
            c.server_errors += 1;
        }
    }

    /// An SSE client that disconnects after 1–2 events and resumes with `Last-Event-ID` up to
    /// the final event; the ids must run on without a gap or a duplicate.
    async fn resuming_subscriber(&self, r: u64) {
        let Some(id) = self.submit(&valid_scenario(0)).await else {
            return;
        };
        let url = format!("{}/v1/plans/{id}/events", self.base);
        let mut seen: Vec<(u64, String)> = Vec::new();
        let first = 1 + (r >> 20) as usize % 2;
        if let Ok(resp) = self.client.get(&url).send().await {
            seen.extend(read_events(resp, first).await);
        }
        let mut tries = 0;
        while !seen
            .last()
            .is_some_and(|(_, e)| matches!(e.as_str(), "succeeded" | "failed" | "cancelled"))
            && tries < 5
        {
            tries += 1;
            let last = seen.last().map_or(0, |(id, _)| *id);
            if let Ok(resp) = self
                .client
                .get(&url)
                .header("last-event-id", last.to_string())
                .send()
                .await
            {
                self.counts().resumes += 1;
                seen.extend(read_events(resp, usize::MAX).await);
            }
        }
        let contiguous = seen.windows(2).all(|w| w[1].0 == w[0].0 + 1)
            && seen.first().is_some_and(|(id, _)| *id == 1);
        if !contiguous {
            self.counts().resume_violations += 1;
        }
        self.await_final(&id).await;
    }
}

/// Read SSE events from a response: (id, event name) pairs, stopping after `max` events.
async fn read_events(resp: reqwest::Response, max: usize) -> Vec<(u64, String)> {
    let mut out = Vec::new();
    let mut stream = resp.bytes_stream();
    let mut buf = String::new();
    while let Some(Ok(chunk)) = stream.next().await {
        buf.push_str(&String::from_utf8_lossy(&chunk));
        while let Some(end) = buf.find("\n\n") {
            let block: String = buf.drain(..end + 2).collect();
            let (mut id, mut ev) = (None, None);
            for line in block.lines() {
                if let Some(v) = line.strip_prefix("id:") {
                    id = v.trim().parse().ok();
                } else if let Some(v) = line.strip_prefix("event:") {
                    ev = Some(v.trim().to_string());
                }
            }
            if let (Some(id), Some(ev)) = (id, ev) {
                out.push((id, ev));
                if out.len() >= max {
                    return out;
                }
            }
        }
    }
    out
}
