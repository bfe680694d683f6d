//! Trace context and structured logs, on `uavplan serve` as a process: a request's
//! `traceparent` continued into its access-log line, its job's log lines and its webhook's
//! POST; `X-Request-Id` bounded; with the `otlp` feature, the spans received by an OTLP/HTTP
//! receiver in the test, one trace from the request to the webhook, the store's round trips
//! in it (the memory store's, and the Redis store's on a real `redis-server`).
#![cfg(unix)]

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use axum::http::HeaderMap;
use serde_json::Value;

/// The W3C specification's example.
const TRACE: &str = "4bf92f3577b34da6a3ce929d0e0e4736";
const PARENT: &str = "00f067aa0ba902b7";
const STATE: &str = "congo=t61rcWkgMzE";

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

/// What the receiver got: webhook POSTs (headers) and OTLP export bodies.
#[derive(Default)]
struct Got {
    hooks: Mutex<Vec<HeaderMap>>,
    exports: Mutex<Vec<Value>>,
}

/// A receiver on loopback: `POST /hook` (a webhook) and `POST /v1/traces` (OTLP/HTTP JSON).
async fn receiver() -> (u16, Arc<Got>) {
    let got = Arc::new(Got::default());
    let (g1, g2) = (got.clone(), got.clone());
    let app = axum::Router::new()
        .route(
            "/hook",
            axum::routing::post(move |h: HeaderMap| {
                g1.hooks.lock().unwrap().push(h);
                async { "ok" }
            }),
        )
        .route(
            "/v1/traces",
            axum::routing::post(move |body: axum::body::Bytes| {
                let v: Value = serde_json::from_slice(&body).expect("an OTLP JSON export");
                g2.exports.lock().unwrap().push(v);
                async { ([("content-type", "application/json")], "{}") }
            }),
        );
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let port = listener.local_addr().unwrap().port();
    tokio::spawn(async move { axum::serve(listener, app).await.unwrap() });
    (port, got)
}

/// `uavplan serve --log-format json` with webhooks to the receiver (and, with the `otlp`
/// feature, the export to it), on `store` (`None`: memory); the child, its address and its
/// log lines.
fn serve(port: u16, store: Option<&str>) -> (Guard, String, std::sync::mpsc::Receiver<Value>) {
    static N: AtomicUsize = AtomicUsize::new(0);
    let secret = std::env::temp_dir().join(format!(
        "uavplan-trace-whsec-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    std::fs::write(
        &secret,
        "whsec_MDEyMzQ1Njc4OWFiY2RlZjAxMjM0NTY3ODlBQkNERUY=\n",
    )
    .unwrap();
    let allow = format!("127.0.0.1:{port}");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_uavplan"));
    cmd.args(["serve", "--log-format", "json", "--addr", "127.0.0.1:0"])
        .args(["--workers", "1", "--webhook-allow", &allow])
        .arg("--webhook-secret-file")
        .arg(&secret)
        .env("RUST_LOG", "info")
        // The exporter's batch every 100 ms (the SDK's variable).
        .env("OTEL_BSP_SCHEDULE_DELAY", "100")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit());
    if cfg!(feature = "otlp") {
        cmd.args(["--otlp-endpoint", &format!("http://127.0.0.1:{port}")]);
    }
    if let Some(url) = store {
        cmd.args(["--store", url]);
    }
    let mut guard = Guard(cmd.spawn().expect("run uavplan serve"));
    let stdout = guard.0.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel::<Value>();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if let Ok(v) = serde_json::from_str::<Value>(&line) {
                let _ = tx.send(v);
            }
        }
    });
    let addr = loop {
        let v = rx
            .recv_timeout(Duration::from_secs(20))
            .expect("a 'listening' line");
        if v["fields"]["message"] == "listening" {
            break v["fields"]["addr"].as_str().unwrap().to_string();
        }
    };
    (guard, format!("http://{addr}"), rx)
}

/// The lines logged so far, and more until `until` holds for one (at most 20 s).
fn lines_until(
    rx: &std::sync::mpsc::Receiver<Value>,
    seen: &mut Vec<Value>,
    until: impl Fn(&Value) -> bool,
) {
    let t0 = Instant::now();
    while !seen.iter().any(&until) {
        let left = Duration::from_secs(20).saturating_sub(t0.elapsed());
        seen.push(rx.recv_timeout(left).expect("the awaited log line"));
    }
}

/// A scenario with one obstacle (so the continuation takes steps) and the webhook.
fn plan(port: u16) -> String {
    format!(
        r#"{{"start":[0,0],"goal":[10,0],"speed":2,"obstacles":[{{"type":"ellipse","center":[5,0.3],"semi_axes":[2,1],"rotation":0.2}}],"callback_url":"http://127.0.0.1:{port}/hook"}}"#
    )
}

fn access<'a>(lines: &'a [Value], request_id: &str) -> Option<&'a Value> {
    lines
        .iter()
        .find(|v| v["target"] == "uavplan::access" && v["fields"]["request_id"] == request_id)
        .map(|v| &v["fields"])
}

#[tokio::test]
async fn a_traceparent_is_continued_into_the_logs_and_the_webhook() {
    crate::helpers::bounded(async {
        let (port, got) = receiver().await;
        let (mut guard, url, rx) = serve(port, None);
        let client = reqwest::Client::new();
        let r = client
            .post(format!("{url}/v1/plans"))
            .header("content-type", "application/json")
            .header("traceparent", format!("00-{TRACE}-{PARENT}-01"))
            .header("tracestate", STATE)
            .header("x-request-id", "order-17")
            .body(plan(port))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 202);
        assert_eq!(r.headers()["x-request-id"], "order-17");
        let id = r.json::<Value>().await.unwrap()["id"]
            .as_str()
            .unwrap()
            .to_string();
        // X-Request-Id: 128 visible ASCII characters are kept, 129 are replaced.
        let mut echoed = vec![];
        for n in [128, 129] {
            let sent = "r".repeat(n);
            let r = client
                .get(format!("{url}/healthz"))
                .header("x-request-id", &sent)
                .send()
                .await
                .unwrap();
            let back = r.headers()["x-request-id"].to_str().unwrap().to_string();
            echoed.push((sent == back, back.len()));
        }
        assert_eq!(
            echoed,
            [(true, 128), (false, 36)],
            "a UUID replaces a long id"
        );
        // The webhook's POST continues the trace, from a span of its own.
        let t0 = Instant::now();
        let hook = loop {
            if let Some(h) = got.hooks.lock().unwrap().first().cloned() {
                break h;
            }
            assert!(t0.elapsed() < Duration::from_secs(30), "no webhook");
            tokio::time::sleep(Duration::from_millis(20)).await;
        };
        let tp = hook["traceparent"].to_str().unwrap().to_string();
        let parts: Vec<&str> = tp.split('-').collect();
        assert_eq!(parts.len(), 4, "{tp}");
        assert_eq!((parts[0], parts[1], parts[3]), ("00", TRACE, "01"), "{tp}");
        assert!(parts[2].len() == 16 && parts[2] != PARENT, "{tp}");
        assert_eq!(hook["tracestate"], STATE);
        // One access line per request, JSON, with the trace; the job's lines carry both ids.
        let mut lines = vec![];
        lines_until(&rx, &mut lines, |v| {
            v["fields"]["message"] == "job finished" && v["fields"]["job_id"] == id.as_str()
        });
        let probe = "r".repeat(128);
        lines_until(&rx, &mut lines, |v| {
            access(std::slice::from_ref(v), &probe).is_some()
        });
        let a = access(&lines, "order-17").expect("the plan's access line");
        assert_eq!(
            (&a["method"], &a["route"], &a["status"]),
            (&"POST".into(), &"/v1/plans".into(), &202.into()),
            "{a}"
        );
        assert!(a["latency_s"].as_f64().is_some_and(|l| l >= 0.0), "{a}");
        assert_eq!(
            (&a["trace_id"], &a["key"]),
            (&TRACE.into(), &"-".into()),
            "{a}"
        );
        let n = lines
            .iter()
            .filter(|v| v["fields"]["request_id"] == "order-17")
            .count();
        assert_eq!(n, 1, "one access line per request");
        let long = access(&lines, &probe).expect("the probe's access line");
        assert_eq!(
            (&long["route"], &long["status"]),
            (&"/healthz".into(), &200.into())
        );
        assert_ne!(
            long["trace_id"], TRACE,
            "a request without traceparent starts a trace"
        );
        let done = lines
            .iter()
            .find(|v| v["fields"]["message"] == "job finished")
            .unwrap();
        assert_eq!(done["span"]["request_id"], "order-17", "{done}");
        assert_eq!(done["span"]["trace_id"], TRACE, "{done}");
        if cfg!(feature = "otlp") {
            check_exported_trace(&mut guard, &got, parts[2]).await;
        }
    })
    .await
}

/// The spans of one trace (hex trace id) the receiver got, by name.
fn spans_of(exports: &[Value], trace: &str) -> Vec<Value> {
    let mut out = vec![];
    for e in exports {
        for rs in e["resourceSpans"].as_array().into_iter().flatten() {
            for ss in rs["scopeSpans"].as_array().into_iter().flatten() {
                for s in ss["spans"].as_array().into_iter().flatten() {
                    if s["traceId"] == trace {
                        out.push(s.clone());
                    }
                }
            }
        }
    }
    out
}

/// SIGTERM (the exporter flushes as the process ends), then the spans of `trace` received.
async fn exported(guard: &mut Guard, got: &Got, trace: &str) -> Vec<Value> {
    let pid = guard.0.id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    let t0 = Instant::now();
    while guard.0.try_wait().unwrap().is_none() {
        assert!(
            t0.elapsed() < Duration::from_secs(15),
            "no exit after SIGTERM"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    spans_of(&got.exports.lock().unwrap(), trace)
}

/// The one span named `name` in `spans`.
fn one(spans: &[Value], name: &str) -> Value {
    let found: Vec<&Value> = spans.iter().filter(|s| s["name"] == name).collect();
    assert_eq!(found.len(), 1, "one {name} span in {spans:#?}");
    found[0].clone()
}

/// A span's string attributes (OTLP JSON), `key=value`.
fn attrs(span: &Value) -> Vec<String> {
    let pair = |a: &Value| {
        Some(format!(
            "{}={}",
            a["key"].as_str()?,
            a["value"]["stringValue"].as_str()?
        ))
    };
    let all = span["attributes"].as_array().into_iter().flatten();
    all.filter_map(pair).collect()
}

/// After SIGTERM (the exporter flushes): request → store round trip (the memory store's
/// submit), queue wait, job (with its continuation steps as events) and webhook, all in the
/// caller's trace, the webhook span the one whose id the POST's `traceparent` carried.
async fn check_exported_trace(guard: &mut Guard, got: &Got, hook_span: &str) {
    let spans = exported(guard, got, TRACE).await;
    let one = |name: &str| one(&spans, name);
    let request = one("POST /v1/plans");
    assert_eq!(request["parentSpanId"], PARENT, "{request}");
    let rid = request["spanId"].as_str().unwrap().to_string();
    let (queue, job, hook) = (one("queue"), one("job"), one("webhook"));
    let store = one("store.submit");
    for s in [&store, &queue, &job, &hook] {
        assert_eq!(s["parentSpanId"], rid.as_str(), "{s}");
    }
    let a = attrs(&store);
    assert!(
        a.contains(&"store=memory".into()) && a.contains(&"op=submit".into()),
        "{a:?}"
    );
    assert!(!a.iter().any(|a| a.starts_with("error=")), "{a:?}");
    assert_eq!(hook["spanId"], hook_span, "{hook}");
    let steps = job["events"].as_array().map_or(0, |e| {
        e.iter()
            .filter(|e| e["name"] == "continuation step")
            .count()
    });
    assert!(steps >= 1, "the continuation steps as events: {job}");
    // The queue wait ends before the job starts.
    let t = |s: &Value, k: &str| {
        s[k].as_str()
            .and_then(|v| v.parse::<u64>().ok())
            .or(s[k].as_u64())
            .unwrap()
    };
    assert!(t(&queue, "endTimeUnixNano") <= t(&job, "startTimeUnixNano"));
}

/// With the Redis store: the round trips of the request (its `submit` script), of its job
/// (the final write, `finish`) and of its webhook (`hook_save`) are spans of the request's
/// trace, named by the script, children of the request's, the job's and the webhook's span.
#[cfg(feature = "otlp")]
#[tokio::test]
async fn with_redis_the_round_trips_of_a_request_and_its_job_are_in_its_trace() {
    crate::helpers::bounded(async {
        let Some(redis) = crate::helpers::redis::RedisServer::start(false) else {
            return;
        };
        let (port, got) = receiver().await;
        let (mut guard, url, rx) = serve(port, Some(&redis.url()));
        const FIRST: &str = "5bde6334c23a19f397bd3303f3791e69";
        const OTHER: &str = "0af7651916cd43dd8448eb211c80319c";
        let client = reqwest::Client::new();
        let mut lines = vec![];
        // A first job loads the scripts (the first EVALSHA of each is answered NOSCRIPT),
        // then the one checked.
        for trace in [FIRST, OTHER] {
            let r = client
                .post(format!("{url}/v1/plans"))
                .header("traceparent", format!("00-{trace}-b7ad6b7169203331-01"))
                .header("content-type", "application/json")
                .body(plan(port))
                .send()
                .await
                .unwrap();
            assert_eq!(r.status(), 202);
            let id = r.json::<Value>().await.unwrap()["id"].clone();
            lines_until(&rx, &mut lines, |v| {
                v["fields"]["message"] == "job finished" && v["fields"]["job_id"] == id
            });
        }
        // Both webhooks delivered.
        let t0 = Instant::now();
        while got.hooks.lock().unwrap().len() < 2 {
            assert!(t0.elapsed() < Duration::from_secs(30), "no webhook");
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        let first = exported(&mut guard, &got, FIRST).await;
        // Its submit: refused NOSCRIPT (the error recorded), loaded, sent again.
        let names = |name: &str| -> Vec<Vec<String>> {
            let of = first.iter().filter(|s| s["name"] == name);
            of.map(attrs).collect()
        };
        let submits = names("store.submit");
        assert_eq!(submits.len(), 2, "{submits:?}");
        let refused = |a: &Vec<String>| a.iter().any(|a| a.starts_with("error=NOSCRIPT"));
        assert_eq!(
            submits.iter().filter(|a| refused(a)).count(),
            1,
            "{submits:?}"
        );
        assert!(!names("store.script").is_empty(), "{first:#?}");
        let spans = spans_of(&got.exports.lock().unwrap(), OTHER);
        let request = one(&spans, "POST /v1/plans");
        let submit = one(&spans, "store.submit");
        assert_eq!(submit["parentSpanId"], request["spanId"], "{submit}");
        let a = attrs(&submit);
        assert!(
            a.contains(&"store=redis".into()) && a.contains(&"op=submit".into()),
            "{a:?}"
        );
        assert!(!a.iter().any(|a| a.starts_with("error=")), "{a:?}");
        for (parent, script) in [("job", "store.finish"), ("webhook", "store.hook_save")] {
            let p = one(&spans, parent);
            let of: Vec<&Value> = spans.iter().filter(|s| s["name"] == script).collect();
            assert!(!of.is_empty(), "no {script} span in {spans:#?}");
            for s in of {
                assert_eq!(s["parentSpanId"], p["spanId"], "{s}");
            }
        }
    })
    .await
}
