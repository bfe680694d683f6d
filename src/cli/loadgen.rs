//! `uavplan loadgen`: a closed-loop load generator for the service.
//!
//! `concurrency` clients each submit a scenario, wait for its final result, and submit again,
//! until the duration or the request count is reached. `sync` mode posts to `/v1/solve`;
//! `async` mode posts to `/v1/plans` and follows the job's server-sent events to its final
//! event. Latency is from submit to final result. 429s are counted (and the client backs off
//! for the server's `Retry-After`, capped at 1 s), as are other errors.
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures_util::StreamExt;

/// Load generator options.
#[derive(clap::Args, Debug, Clone)]
pub struct LoadgenArgs {
    /// Base URL of the service.
    #[arg(long, default_value = "http://127.0.0.1:8080")]
    pub url: String,
    /// Scenario JSON file to submit.
    #[arg(long)]
    pub scenario: std::path::PathBuf,
    /// Concurrent clients.
    #[arg(long, default_value_t = 2)]
    pub concurrency: usize,
    /// Run for this many seconds (default 10 when --requests is not given).
    #[arg(long, conflicts_with = "requests")]
    pub duration: Option<f64>,
    /// Stop after this many completed requests.
    #[arg(long)]
    pub requests: Option<u64>,
    /// `sync` (POST /v1/solve) or `async` (POST /v1/plans + SSE).
    #[arg(long, value_enum, default_value_t = Mode::Sync)]
    pub mode: Mode,
    /// Print one JSON line with the figures on stdout at the end.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Sync,
    Async,
}

/// How one request ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    Succeeded,
    Failed,
    Cancelled,
    TooMany,
    Error,
}

#[derive(Default)]
struct Tally {
    latencies_ms: Vec<f64>,
    succeeded: u64,
    failed: u64,
    cancelled: u64,
    too_many: u64,
    errors: u64,
}

impl Tally {
    fn record(&mut self, o: Outcome, ms: f64) {
        match o {
            Outcome::Succeeded => {
                self.succeeded += 1;
                self.latencies_ms.push(ms);
            }
            Outcome::Failed => {
                self.failed += 1;
                self.latencies_ms.push(ms);
            }
            Outcome::Cancelled => self.cancelled += 1,
            Outcome::TooMany => self.too_many += 1,
            Outcome::Error => self.errors += 1,
        }
    }
}

/// Run the load generator (blocking: builds its own runtime).
pub fn run(args: LoadgenArgs) -> Result<(), String> {
    let body = std::fs::read_to_string(&args.scenario)
        .map_err(|e| format!("{}: {e}", args.scenario.display()))?;
    serde_json::from_str::<serde_json::Value>(&body)
        .map_err(|e| format!("{}: not JSON: {e}", args.scenario.display()))?;
    if args.concurrency == 0 {
        return Err("--concurrency must be ≥ 1".into());
    }
    // One thread: the generator is light, and on a small machine every extra thread steals
    // time from the server it measures.
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| e.to_string())?;
    rt.block_on(drive(args, body))
}

/// What the clients share: where and what they send, and their tallies.
struct Load {
    client: reqwest::Client,
    base: String,
    body: String,
    mode: Mode,
    /// Stop after this many requests (`--requests`).
    limit: Option<u64>,
    tally: Mutex<Tally>,
    done: AtomicBool,
    issued: AtomicU64,
}

impl Load {
    /// One closed-loop client: a request, its outcome, the server's back-off, again.
    async fn client_loop(&self) {
        while !self.done.load(Ordering::Relaxed) {
            if let Some(l) = self.limit {
                if self.issued.fetch_add(1, Ordering::Relaxed) >= l {
                    break;
                }
            }
            let t0 = Instant::now();
            let (outcome, retry) = match self.mode {
                Mode::Sync => one_sync(&self.client, &self.base, &self.body).await,
                Mode::Async => one_async(&self.client, &self.base, &self.body).await,
            };
            let ms = t0.elapsed().as_secs_f64() * 1e3;
            self.tally.lock().expect("tally").record(outcome, ms);
            if let Some(r) = retry {
                tokio::time::sleep(r).await;
            }
        }
    }

    /// A progress line on stderr every second; ends the run when `duration` has passed.
    async fn report(&self, started: Instant, duration: Option<Duration>) {
        let mut tick = tokio::time::interval(Duration::from_secs(1));
        tick.tick().await;
        loop {
            tick.tick().await;
            if self.done.load(Ordering::Relaxed) {
                break;
            }
            let t = self.tally.lock().expect("tally");
            let el = started.elapsed().as_secs_f64();
            eprint!(
                "\r{el:6.1} s  {} ok  {} failed  {} 429  {} errors  {:.1} solves/s   ",
                t.succeeded,
                t.failed,
                t.too_many,
                t.errors,
                t.succeeded as f64 / el
            );
            if duration.is_some_and(|d| started.elapsed() >= d) {
                self.done.store(true, Ordering::Relaxed);
                break;
            }
        }
    }
}

async fn drive(args: LoadgenArgs, body: String) -> Result<(), String> {
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(args.concurrency)
        .build()
        .map_err(|e| e.to_string())?;
    let load = Arc::new(Load {
        client,
        base: args.url.trim_end_matches('/').to_string(),
        body,
        mode: args.mode,
        limit: args.requests,
        tally: Mutex::new(Tally::default()),
        done: AtomicBool::new(false),
        issued: AtomicU64::new(0),
    });
    let duration = match (args.duration, args.requests) {
        (Some(d), _) => Some(Duration::from_secs_f64(d.max(0.0))),
        (None, None) => Some(Duration::from_secs(10)),
        (None, Some(_)) => None,
    };
    let started = Instant::now();
    let tasks: Vec<_> = (0..args.concurrency)
        .map(|_| {
            let load = load.clone();
            tokio::spawn(async move { load.client_loop().await })
        })
        .collect();
    // Progress line on stderr, and the duration limit.
    let reporter = {
        let load = load.clone();
        tokio::spawn(async move { load.report(started, duration).await })
    };
    if let Some(d) = duration {
        tokio::time::sleep(d).await;
        load.done.store(true, Ordering::Relaxed);
    }
    for t in tasks {
        let _ = t.await;
    }
    load.done.store(true, Ordering::Relaxed);
    let _ = reporter.await;
    eprintln!();
    let elapsed = started.elapsed().as_secs_f64();
    let tally = std::mem::take(&mut *load.tally.lock().expect("tally"));
    let summary = Summary::of(tally, elapsed);
    if args.json {
        summary.print_json(&args);
    } else {
        summary.print_text(&args);
    }
    Ok(())
}

/// The figures of a run: the tally, solves per second and the latency quantiles.
struct Summary {
    t: Tally,
    elapsed: f64,
    sps: f64,
    min: f64,
    p10: f64,
    p50: f64,
    p95: f64,
    p99: f64,
    max: f64,
}

impl Summary {
    fn of(mut t: Tally, elapsed: f64) -> Self {
        t.latencies_ms.sort_by(f64::total_cmp);
        let pct = |q: f64| -> f64 {
            if t.latencies_ms.is_empty() {
                return 0.0;
            }
            let i =
                ((q * t.latencies_ms.len() as f64).ceil() as usize).clamp(1, t.latencies_ms.len());
            t.latencies_ms[i - 1]
        };
        let (p10, p50, p95, p99) = (pct(0.10), pct(0.50), pct(0.95), pct(0.99));
        Self {
            sps: t.succeeded as f64 / elapsed,
            min: t.latencies_ms.first().copied().unwrap_or(0.0),
            max: t.latencies_ms.last().copied().unwrap_or(0.0),
            p10,
            p50,
            p95,
            p99,
            elapsed,
            t,
        }
    }

    /// One JSON line on stdout (`--json`).
    fn print_json(&self, args: &LoadgenArgs) {
        let (t, elapsed) = (&self.t, self.elapsed);
        println!(
            "{}",
            serde_json::json!({
                "solves_per_second": self.sps,
                "latency_ms": {"min": self.min, "p10": self.p10, "p50": self.p50, "p95": self.p95, "p99": self.p99, "max": self.max},
                "outcomes": {"succeeded": t.succeeded, "failed": t.failed, "cancelled": t.cancelled,
                             "429": t.too_many, "other_errors": t.errors},
                "duration_s": elapsed,
                "concurrency": args.concurrency,
                "mode": if args.mode == Mode::Sync { "sync" } else { "async" },
            })
        );
    }

    /// The human-readable summary on stdout.
    fn print_text(&self, args: &LoadgenArgs) {
        let (t, elapsed) = (&self.t, self.elapsed);
        let (sps, p50, p95, p99, max) = (self.sps, self.p50, self.p95, self.p99, self.max);
        println!(
            "{} requests in {elapsed:.2} s at concurrency {} ({:?} mode)",
            t.succeeded + t.failed + t.cancelled + t.too_many + t.errors,
            args.concurrency,
            args.mode
        );
        println!("  solves/s      {sps:.1}");
        println!("  latency ms    p50 {p50:.2}  p95 {p95:.2}  p99 {p99:.2}  max {max:.2}");
        println!(
            "  outcomes      succeeded {}  failed {}  cancelled {}  429 {}  other errors {}",
            t.succeeded, t.failed, t.cancelled, t.too_many, t.errors
        );
    }
}

fn retry_after(resp: &reqwest::Response) -> Duration {
    let secs = resp
        .headers()
        .get("retry-after")
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(1.0);
    Duration::from_secs_f64(secs.clamp(0.01, 1.0))
}

/// The fields of a reply the generator reads (`/v1/solve`: `status`; `/v1/plans`: `id`,
/// `links.events`). Everything else, the trajectory above all, is skipped without building a
/// tree: the generator shares the machine with the server it measures.
#[derive(serde::Deserialize)]
struct Reply {
    status: Option<String>,
    id: Option<String>,
    links: Option<Links>,
}

#[derive(serde::Deserialize)]
struct Links {
    events: Option<String>,
}

/// POST the scenario to `url`; `Err` with the outcome (and back-off) for a transport error,
/// 429 or 503, else the response.
async fn post(
    client: &reqwest::Client,
    url: String,
    body: &str,
) -> Result<reqwest::Response, (Outcome, Option<Duration>)> {
    let resp = client
        .post(url)
        .header("content-type", "application/json")
        .body(body.to_string())
        .send()
        .await
        .map_err(|_| (Outcome::Error, Some(Duration::from_millis(100))))?;
    let status = resp.status().as_u16();
    if status == 429 || status == 503 {
        return Err((Outcome::TooMany, Some(retry_after(&resp))));
    }
    Ok(resp)
}

async fn one_sync(client: &reqwest::Client, base: &str, body: &str) -> (Outcome, Option<Duration>) {
    let resp = match post(client, format!("{base}/v1/solve"), body).await {
        Ok(r) => r,
        Err(e) => return e,
    };
    let status = resp.status().as_u16();
    // The outcome from the `X-Plan-Status` header when the server sends it (the body, the
    // whole trajectory, is then read but not parsed), else from the body's `status`.
    let header = resp
        .headers()
        .get("x-plan-status")
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    let Ok(bytes) = resp.bytes().await else {
        return (Outcome::Error, None);
    };
    let plan_status = header.or_else(|| {
        serde_json::from_slice::<Reply>(&bytes)
            .ok()
            .and_then(|r| r.status)
    });
    match (status, plan_status.as_deref()) {
        (200, Some("succeeded")) => (Outcome::Succeeded, None),
        (200, Some("failed")) => (Outcome::Failed, None),
        (200, Some("cancelled")) => (Outcome::Cancelled, None),
        _ => (Outcome::Error, None),
    }
}

async fn one_async(
    client: &reqwest::Client,
    base: &str,
    body: &str,
) -> (Outcome, Option<Duration>) {
    let resp = match post(client, format!("{base}/v1/plans"), body).await {
        Ok(r) => r,
        Err(e) => return e,
    };
    if resp.status().as_u16() != 202 {
        return (Outcome::Error, None);
    }
    let Ok(bytes) = resp.bytes().await else {
        return (Outcome::Error, None);
    };
    let Ok(v) = serde_json::from_slice::<Reply>(&bytes) else {
        return (Outcome::Error, None);
    };
    let Some(id) = v.id.as_deref() else {
        return (Outcome::Error, None);
    };
    let events = v
        .links
        .and_then(|l| l.events)
        .map(|s| {
            if s.starts_with("http") {
                s.to_string()
            } else {
                format!("{base}{s}")
            }
        })
        .unwrap_or_else(|| format!("{base}/v1/plans/{id}/events"));
    let Ok(resp) = client
        .get(events)
        .header("accept", "text/event-stream")
        .send()
        .await
    else {
        return (Outcome::Error, None);
    };
    let mut stream = resp.bytes_stream();
    let mut buf = String::new();
    while let Some(chunk) = stream.next().await {
        let Ok(chunk) = chunk else {
            return (Outcome::Error, None);
        };
        buf.push_str(&String::from_utf8_lossy(&chunk));
        while let Some(end) = buf.find("\n\n") {
            let block: String = buf.drain(..end + 2).collect();
            for line in block.lines() {
                match line.strip_prefix("event:").map(str::trim) {
                    Some("succeeded") => return (Outcome::Succeeded, None),
                    Some("failed") => return (Outcome::Failed, None),
                    Some("cancelled") => return (Outcome::Cancelled, None),
                    _ => {}
                }
            }
        }
    }
    (Outcome::Error, None)
}
