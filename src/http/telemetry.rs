//! The service's counters, gauges and histograms, rendered as Prometheus text.
//! Plain std (no axum): the worker pool and the HTTP layer both write here.
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Duration;

/// Upper bounds (seconds) of the solve-duration histogram buckets.
pub const SOLVE_BUCKETS: [f64; 14] = [
    0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 5.0, 30.0, 120.0, 600.0,
];

/// Upper bounds (seconds) of the request-duration and queue-wait histogram buckets.
pub const LATENCY_BUCKETS: [f64; 12] = [
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.5, 1.0, 10.0, 60.0,
];

#[derive(Default)]
struct Histogram {
    counts: [u64; SOLVE_BUCKETS.len()],
    count: u64,
    sum: f64,
}

/// A histogram over [`LATENCY_BUCKETS`].
#[derive(Clone, Default)]
struct Latency {
    counts: [u64; LATENCY_BUCKETS.len()],
    count: u64,
    sum: f64,
}

impl Latency {
    fn observe(&mut self, s: f64) {
        for (i, b) in LATENCY_BUCKETS.iter().enumerate() {
            if s <= *b {
                self.counts[i] += 1;
            }
        }
        self.count += 1;
        self.sum += s;
    }
    /// Prometheus lines of `name` with `labels` (`k="v",…` or empty).
    fn render(&self, o: &mut String, name: &str, labels: &str) {
        let sep = if labels.is_empty() { "" } else { "," };
        for (i, b) in LATENCY_BUCKETS.iter().enumerate() {
            let _ = writeln!(
                o,
                "{name}_bucket{{{labels}{sep}le=\"{b}\"}} {}",
                self.counts[i]
            );
        }
        let braces = if labels.is_empty() {
            String::new()
        } else {
            format!("{{{labels}}}")
        };
        let _ = writeln!(
            o,
            "{name}_bucket{{{labels}{sep}le=\"+Inf\"}} {}\n{name}_sum{braces} {}\n{name}_count{braces} {}",
            self.count, self.sum, self.count
        );
    }
}

/// The method label: GET, POST, DELETE or `other` (any method name would be a new series).
pub fn method_label(m: &str) -> &'static str {
    match m {
        "GET" => "GET",
        "POST" => "POST",
        "DELETE" => "DELETE",
        _ => "other",
    }
}

/// Gauges read at render time.
#[derive(Clone, Copy, Debug, Default)]
pub struct Gauges {
    /// Jobs waiting for a worker (`uavplan_queue_depth`).
    pub queue_depth: usize,
    /// Jobs that may wait for a worker (`uavplan_queue_capacity`).
    pub queue_capacity: usize,
    /// Solver threads (`uavplan_workers`).
    pub workers: usize,
    /// Solver threads running a job (`uavplan_workers_busy`).
    pub workers_busy: usize,
    /// Jobs held in memory, active and finished (`uavplan_jobs_stored`).
    pub jobs_stored: usize,
    /// Open server-sent-event streams (`uavplan_sse_streams`).
    pub sse_streams: usize,
    /// Requests holding one of the `--max-in-flight` permits (`uavplan_http_requests_in_flight`).
    pub http_in_flight: usize,
}

/// All metrics of one server.
#[derive(Default)]
pub struct Metrics {
    accepted: AtomicU64,
    rejected: Mutex<BTreeMap<&'static str, u64>>,
    outcomes: Mutex<BTreeMap<(&'static str, String), u64>>,
    solve: Mutex<Histogram>,
    http: Mutex<BTreeMap<(String, &'static str, u16), u64>>,
    http_duration: Mutex<BTreeMap<(String, &'static str), Latency>>,
    queue_wait: Mutex<Latency>,
    solves: Mutex<BTreeMap<(&'static str, &'static str), u64>>,
    /// Requests by API key NAME (bounded by the keys file).
    by_key: Mutex<BTreeMap<String, u64>>,
    pub(crate) sse_streams: AtomicU64,
    shed: AtomicU64,
    webhooks: Mutex<BTreeMap<&'static str, u64>>,
}

impl Metrics {
    /// Counts one accepted job (`uavplan_jobs_accepted_total`).
    pub fn job_accepted(&self) {
        self.accepted.fetch_add(1, Ordering::Relaxed);
    }
    /// `reason`: `queue_full` or `shutting_down`.
    pub fn job_rejected(&self, reason: &'static str) {
        *self.rejected.lock().unwrap().entry(reason).or_default() += 1;
    }
    /// `status`: succeeded / failed / cancelled; `code`: the failure code or "" on success.
    pub fn job_finished(&self, status: &'static str, code: &str) {
        *self
            .outcomes
            .lock()
            .unwrap()
            .entry((status, code.to_string()))
            .or_default() += 1;
    }
    /// Records one solve's wall time on its worker in the `uavplan_solve_duration_seconds`
    /// histogram.
    pub fn observe_solve(&self, d: Duration) {
        let s = d.as_secs_f64();
        let mut h = self.solve.lock().unwrap();
        for (i, b) in SOLVE_BUCKETS.iter().enumerate() {
            if s <= *b {
                h.counts[i] += 1;
            }
        }
        h.count += 1;
        h.sum += s;
    }
    /// Mean solve duration so far (None before the first solve).
    pub fn mean_solve(&self) -> Option<Duration> {
        let h = self.solve.lock().unwrap();
        (h.count > 0).then(|| Duration::from_secs_f64(h.sum / h.count as f64))
    }
    /// `route`: a path of the route table or `unmatched`; `method` is bucketed by
    /// [`method_label`].
    pub fn http_request(&self, route: &str, method: &str, status: u16, took: Duration) {
        let method = method_label(method);
        *self
            .http
            .lock()
            .unwrap()
            .entry((route.to_string(), method, status))
            .or_default() += 1;
        self.http_duration
            .lock()
            .unwrap()
            .entry((route.to_string(), method))
            .or_default()
            .observe(took.as_secs_f64());
    }
    /// An authenticated request of this API key (its NAME).
    pub fn key_request(&self, key: &str) {
        let mut m = self.by_key.lock().unwrap();
        match m.get_mut(key) {
            Some(n) => *n += 1,
            None => {
                m.insert(key.to_string(), 1);
            }
        }
    }
    /// Time a job waited in the queue before a worker took it.
    pub fn observe_queue_wait(&self, d: Duration) {
        self.queue_wait.lock().unwrap().observe(d.as_secs_f64());
    }
    /// A finished solve, by strategy (`simultaneous`, `sequential`, `global`) and outcome.
    pub fn solve_finished(&self, strategy: &'static str, outcome: &'static str) {
        *self
            .solves
            .lock()
            .unwrap()
            .entry((strategy, outcome))
            .or_default() += 1;
    }

    /// A request refused with 503 `overloaded`: every `--max-in-flight` permit was taken.
    pub fn request_shed(&self) {
        self.shed.fetch_add(1, Ordering::Relaxed);
    }

    /// A webhook delivery ended (`delivered`, `failed`, `gone`, `abandoned`) or was
    /// `refused` (too many pending).
    pub fn webhook_delivery(&self, outcome: &'static str) {
        *self.webhooks.lock().unwrap().entry(outcome).or_default() += 1;
    }

    /// Prometheus text exposition format 0.0.4.
    pub fn render(&self, g: Gauges) -> String {
        let mut o = String::new();
        let _ = writeln!(
            o,
            "# HELP uavplan_build_info The running build (value 1).\n# TYPE uavplan_build_info gauge\nuavplan_build_info{{version=\"{}\"}} 1",
            env!("CARGO_PKG_VERSION")
        );
        self.render_jobs(&mut o);
        render_gauges(&mut o, g);
        self.render_solves(&mut o);
        self.render_requests(&mut o);
        o
    }

    /// Jobs accepted, refused (every reason, 0 included) and finished.
    fn render_jobs(&self, o: &mut String) {
        let _ = writeln!(
            o,
            "# HELP uavplan_jobs_accepted_total Jobs accepted (POST /v1/plans and /v1/solve).\n# TYPE uavplan_jobs_accepted_total counter\nuavplan_jobs_accepted_total {}",
            self.accepted.load(Ordering::Relaxed)
        );
        let _ = writeln!(o, "# HELP uavplan_jobs_rejected_total Jobs refused, by reason.\n# TYPE uavplan_jobs_rejected_total counter");
        let rej = self.rejected.lock().unwrap().clone();
        for reason in ["queue_full", "shutting_down"] {
            let _ = writeln!(
                o,
                "uavplan_jobs_rejected_total{{reason=\"{reason}\"}} {}",
                rej.get(reason).copied().unwrap_or(0)
            );
        }
        let _ = writeln!(o, "# HELP uavplan_jobs_finished_total Jobs finished, by outcome (status) and failure code.\n# TYPE uavplan_jobs_finished_total counter");
        let out = self.outcomes.lock().unwrap().clone();
        for s in ["succeeded", "failed", "cancelled"] {
            if !out.keys().any(|(st, _)| *st == s) {
                let _ = writeln!(
                    o,
                    "uavplan_jobs_finished_total{{outcome=\"{s}\",code=\"\"}} 0"
                );
            }
        }
        for ((s, c), n) in &out {
            let _ = writeln!(
                o,
                "uavplan_jobs_finished_total{{outcome=\"{s}\",code=\"{}\"}} {n}",
                esc(c)
            );
        }
    }

    /// The solve-duration histogram, solves by strategy and outcome, the queue-wait histogram.
    fn render_solves(&self, o: &mut String) {
        let _ = writeln!(o, "# HELP uavplan_solve_duration_seconds Wall time of a job on its worker.\n# TYPE uavplan_solve_duration_seconds histogram");
        {
            let h = self.solve.lock().unwrap();
            for (i, b) in SOLVE_BUCKETS.iter().enumerate() {
                let _ = writeln!(
                    o,
                    "uavplan_solve_duration_seconds_bucket{{le=\"{b}\"}} {}",
                    h.counts[i]
                );
            }
            let _ = writeln!(
                o,
                "uavplan_solve_duration_seconds_bucket{{le=\"+Inf\"}} {}\nuavplan_solve_duration_seconds_sum {}\nuavplan_solve_duration_seconds_count {}",
                h.count, h.sum, h.count
            );
        }
        let _ = writeln!(o, "# HELP uavplan_solves_total Solves that ran on a worker, by strategy and outcome (job status).\n# TYPE uavplan_solves_total counter");
        for ((st, out), n) in self.solves.lock().unwrap().iter() {
            let _ = writeln!(
                o,
                "uavplan_solves_total{{strategy=\"{st}\",outcome=\"{out}\"}} {n}"
            );
        }
        let _ = writeln!(o, "# HELP uavplan_queue_wait_seconds Time from acceptance until a worker took the job.\n# TYPE uavplan_queue_wait_seconds histogram");
        self.queue_wait
            .lock()
            .unwrap()
            .render(o, "uavplan_queue_wait_seconds", "");
    }

    /// Request durations, requests by API key, webhook deliveries, shed requests, requests by
    /// route, method and status.
    fn render_requests(&self, o: &mut String) {
        let _ = writeln!(o, "# HELP uavplan_http_request_duration_seconds Time to the response head, by route and method.\n# TYPE uavplan_http_request_duration_seconds histogram");
        for ((r, m), h) in self.http_duration.lock().unwrap().iter() {
            h.render(
                o,
                "uavplan_http_request_duration_seconds",
                &format!("route=\"{}\",method=\"{m}\"", esc(r)),
            );
        }
        let _ = writeln!(o, "# HELP uavplan_requests_by_key_total Authenticated requests, by API key name.\n# TYPE uavplan_requests_by_key_total counter");
        for (k, n) in self.by_key.lock().unwrap().iter() {
            let _ = writeln!(o, "uavplan_requests_by_key_total{{key=\"{}\"}} {n}", esc(k));
        }
        let _ = writeln!(o, "# HELP uavplan_webhook_deliveries_total Webhook deliveries ended, by outcome.\n# TYPE uavplan_webhook_deliveries_total counter");
        let hooks = self.webhooks.lock().unwrap().clone();
        for outcome in ["delivered", "failed", "gone", "abandoned", "refused"] {
            let n = hooks.get(outcome).copied().unwrap_or(0);
            let _ = writeln!(
                o,
                "uavplan_webhook_deliveries_total{{outcome=\"{outcome}\"}} {n}"
            );
        }
        let _ = writeln!(
            o,
            "# HELP uavplan_http_requests_shed_total Requests refused with 503 overloaded (--max-in-flight reached).\n# TYPE uavplan_http_requests_shed_total counter\nuavplan_http_requests_shed_total {}",
            self.shed.load(Ordering::Relaxed)
        );
        let _ = writeln!(o, "# HELP uavplan_http_requests_total HTTP requests, by route, method and status.\n# TYPE uavplan_http_requests_total counter");
        for ((r, m, s), n) in self.http.lock().unwrap().iter() {
            let _ = writeln!(
                o,
                "uavplan_http_requests_total{{route=\"{}\",method=\"{m}\",status=\"{s}\"}} {n}",
                esc(r),
            );
        }
    }
}

/// The gauges read at render time.
fn render_gauges(o: &mut String, g: Gauges) {
    let gauge = |o: &mut String, name: &str, help: &str, v: usize| {
        let _ = writeln!(o, "# HELP {name} {help}\n# TYPE {name} gauge\n{name} {v}");
    };
    gauge(
        o,
        "uavplan_queue_depth",
        "Jobs waiting for a worker.",
        g.queue_depth,
    );
    gauge(
        o,
        "uavplan_queue_capacity",
        "Jobs that may wait for a worker.",
        g.queue_capacity,
    );
    gauge(o, "uavplan_workers", "Solver threads.", g.workers);
    gauge(
        o,
        "uavplan_workers_busy",
        "Solver threads running a job.",
        g.workers_busy,
    );
    gauge(
        o,
        "uavplan_jobs_stored",
        "Jobs held in memory (active and finished).",
        g.jobs_stored,
    );
    gauge(
        o,
        "uavplan_sse_streams",
        "Open server-sent-event streams.",
        g.sse_streams,
    );
    gauge(
        o,
        "uavplan_http_requests_in_flight",
        "Requests being handled that count against --max-in-flight.",
        g.http_in_flight,
    );
}

fn esc(s: &str) -> String {
    s.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}
