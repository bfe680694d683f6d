//! Completion webhooks over loopback: the signature checked with an HMAC computed here from
//! SHA-256 alone (not the service's `hmac` crate), retries with one `webhook-id`, 410 and
//! exhausted attempts, the 422s of `callback_url`, and shutdown with a receiver that hangs;
//! with the Redis store, delivery from the replica that ends the job, the record seen on every
//! replica, a delivery taken over after its replica's death, and the shared pending bound.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use crate::helpers::redis;
use crate::helpers::*;
use axum::http::{HeaderMap, StatusCode};
use base64::engine::general_purpose::STANDARD;
use base64::Engine as _;
use serde_json::Value;
use sha2::{Digest, Sha256};
use uavplan::http::ServeArgs;

/// The test secret: `whsec_` + base64 of 32 bytes.
const KEY: [u8; 32] = *b"0123456789abcdef0123456789ABCDEF";

fn secret() -> String {
    format!("whsec_{}", STANDARD.encode(KEY))
}

/// HMAC-SHA256 from its definition (RFC 2104), independent of the service's code.
fn hmac_sha256(key: &[u8], msg: &[u8]) -> [u8; 32] {
    let mut k = [0u8; 64];
    if key.len() > 64 {
        k[..32].copy_from_slice(&Sha256::digest(key));
    } else {
        k[..key.len()].copy_from_slice(key);
    }
    let pad = |b: u8| k.iter().map(|x| x ^ b).collect::<Vec<u8>>();
    let inner = Sha256::new()
        .chain_update(pad(0x36))
        .chain_update(msg)
        .finalize();
    Sha256::new()
        .chain_update(pad(0x5c))
        .chain_update(inner)
        .finalize()
        .into()
}

#[test]
fn the_test_hmac_matches_rfc_4231() {
    let mac = hmac_sha256(b"Jefe", b"what do ya want for nothing?");
    let hex: String = mac.iter().map(|b| format!("{b:02x}")).collect();
    assert_eq!(
        hex,
        "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843"
    );
}

/// One request the receiver got.
#[derive(Clone, Debug)]
struct Hit {
    headers: HeaderMap,
    body: Vec<u8>,
}

impl Hit {
    fn header(&self, name: &str) -> String {
        self.headers[name].to_str().unwrap().to_string()
    }
    /// Check the Standard Webhooks signature and timestamp; returns the body as JSON.
    fn verify(&self) -> Value {
        let (id, ts) = (self.header("webhook-id"), self.header("webhook-timestamp"));
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap()
            .as_secs();
        let t: u64 = ts.parse().expect("webhook-timestamp is unix seconds");
        assert!(t.abs_diff(now) < 300, "timestamp {t}, now {now}");
        let mut signed = format!("{id}.{ts}.").into_bytes();
        signed.extend_from_slice(&self.body);
        let want = format!("v1,{}", STANDARD.encode(hmac_sha256(&KEY, &signed)));
        let sig = self.header("webhook-signature");
        assert!(
            sig.split(' ').any(|s| s == want),
            "signature {sig}, expected {want}"
        );
        assert!(self.header("content-type").starts_with("application/json"));
        serde_json::from_slice(&self.body).expect("the body is JSON")
    }
}

/// A webhook receiver on loopback: answers the statuses of `script` in turn (0: hangs for
/// 30 s), then 200 (or hangs for 30 s when `hang`).
struct Receiver {
    url: String,
    port: u16,
    hits: Arc<Mutex<Vec<Hit>>>,
}

impl Receiver {
    async fn start(script: Vec<u16>, hang: bool) -> Self {
        let hits: Arc<Mutex<Vec<Hit>>> = Arc::default();
        let n = Arc::new(AtomicUsize::new(0));
        let (h, s) = (hits.clone(), Arc::new(script));
        let app = axum::Router::new().route(
            "/hook",
            axum::routing::post(move |headers: HeaderMap, body: axum::body::Bytes| {
                let (h, s, n) = (h.clone(), s.clone(), n.clone());
                async move {
                    h.lock().unwrap().push(Hit {
                        headers,
                        body: body.to_vec(),
                    });
                    let i = n.fetch_add(1, Ordering::SeqCst);
                    let code = s.get(i).copied().unwrap_or(200);
                    if (hang && i >= s.len()) || code == 0 {
                        tokio::time::sleep(Duration::from_secs(30)).await;
                    }
                    StatusCode::from_u16(code.max(200)).unwrap()
                }
            }),
        );
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let port = listener.local_addr().unwrap().port();
        tokio::spawn(async move { axum::serve(listener, app).await.unwrap() });
        Self {
            url: format!("http://127.0.0.1:{port}/hook"),
            port,
            hits,
        }
    }
    fn hits(&self) -> Vec<Hit> {
        self.hits.lock().unwrap().clone()
    }
}

/// A secret file of its own for each test.
fn secret_file(text: &str) -> std::path::PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let p = std::env::temp_dir().join(format!(
        "uavplan-whsec-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    std::fs::write(&p, text).unwrap();
    p
}

/// The fake-planner service with webhooks to 127.0.0.1:`port` and fast retries.
async fn spawn_hooks(port: u16, tweak: impl FnOnce(&mut ServeArgs)) -> TestApp {
    let file = secret_file(&format!("{}\n", secret()));
    spawn_fake(move |a| {
        a.webhooks.webhook_secret_file = Some(file);
        a.webhooks.webhook_allow = vec![format!("127.0.0.1:{port}")];
        a.webhooks.webhook_base_delay = 0.02;
        a.webhooks.webhook_max_delay = 0.1;
        a.webhooks.webhook_timeout = 2.0;
        tweak(a);
    })
    .await
}

fn with_callback(name: &str, url: &str) -> String {
    format!(
        r#"{{"name":"{name}","start":[0,0],"goal":[10,10],"speed":1,"callback_url":"{url}","metadata":{{"order":"A-17"}}}}"#
    )
}

/// Poll the job until its webhook is delivered or failed.
async fn webhook_done(app: &TestApp, id: &str) -> Value {
    let t0 = Instant::now();
    loop {
        let v = app.get_job(id).await;
        if matches!(v["webhook"]["state"].as_str(), Some("delivered" | "failed")) {
            return v;
        }
        assert!(t0.elapsed() < Duration::from_secs(20), "webhook stuck: {v}");
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

#[tokio::test]
async fn a_finished_job_is_posted_signed_with_its_final_event() {
    bounded(async {
        let rx = Receiver::start(vec![], false).await;
        let app = spawn_hooks(rx.port, |_| {}).await;
        let id = app.submit(&with_callback("fast", &rx.url)).await;
        let v = webhook_done(&app, &id).await;
        let w = &v["webhook"];
        assert_eq!(w["state"], "delivered", "{v}");
        assert_eq!(
            (w["attempts"].as_u64(), w["last_status"].as_u64()),
            (Some(1), Some(200))
        );
        assert_eq!(w["url"], rx.url.as_str());
        assert_eq!(w["webhook_id"], format!("msg_{id}"));
        assert!(w["last_error"].is_null());
        let hits = rx.hits();
        assert_eq!(hits.len(), 1);
        assert_eq!(hits[0].header("webhook-id"), format!("msg_{id}"));
        let body = hits[0].verify();
        assert_eq!(
            (body["id"].as_str(), body["status"].as_str()),
            (Some(id.as_str()), Some("succeeded"))
        );
        assert_eq!(body["metadata"]["order"], "A-17");
        assert!(body["result"].is_object() && body["finished_at"].is_string());
        // The body is the final SSE event's data, byte for byte.
        let evs = app.events(&id, None).await.until_final().await;
        assert_eq!(evs.last().unwrap().data.as_bytes(), hits[0].body.as_slice());
        // The scenario the job ran has no trace of the callback.
        assert!(v.get("callback_url").is_none());
        let m = app.metrics().await;
        assert!(
            m.contains("uavplan_webhook_deliveries_total{outcome=\"delivered\"} 1"),
            "{m}"
        );
    })
    .await;
}

#[tokio::test]
async fn two_failures_then_success_is_three_attempts_with_one_webhook_id() {
    bounded(async {
        let rx = Receiver::start(vec![500, 500], false).await;
        let app = spawn_hooks(rx.port, |_| {}).await;
        let id = app.submit(&with_callback("fast", &rx.url)).await;
        let v = webhook_done(&app, &id).await;
        let w = &v["webhook"];
        assert_eq!(w["state"], "delivered", "{v}");
        assert_eq!(
            (w["attempts"].as_u64(), w["last_status"].as_u64()),
            (Some(3), Some(200))
        );
        let hits = rx.hits();
        assert_eq!(hits.len(), 3);
        for h in &hits {
            assert_eq!(h.header("webhook-id"), format!("msg_{id}"));
            assert_eq!(h.verify()["id"], id.as_str());
            assert_eq!(h.body, hits[0].body, "every attempt carries the same body");
        }
    })
    .await;
}

#[tokio::test]
async fn gone_stops_at_once_and_attempts_are_bounded() {
    bounded(async {
        // 410 Gone: one attempt, failed.
        let rx = Receiver::start(vec![410, 500, 500], false).await;
        let app = spawn_hooks(rx.port, |a| a.webhooks.webhook_max_attempts = 3).await;
        let id = app.submit(&with_callback("fast", &rx.url)).await;
        let w = webhook_done(&app, &id).await["webhook"].clone();
        assert_eq!(w["state"], "failed");
        assert_eq!(
            (w["attempts"].as_u64(), w["last_status"].as_u64()),
            (Some(1), Some(410))
        );
        tokio::time::sleep(Duration::from_millis(300)).await;
        assert_eq!(rx.hits().len(), 1, "no attempt after 410");

        // Always 503, two attempts allowed: failed after two.
        let rx = Receiver::start(vec![503; 5], false).await;
        let app = spawn_hooks(rx.port, |a| a.webhooks.webhook_max_attempts = 2).await;
        let id = app.submit(&with_callback("reject", &rx.url)).await;
        let v = webhook_done(&app, &id).await;
        let w = &v["webhook"];
        assert_eq!(w["state"], "failed");
        assert_eq!(
            (w["attempts"].as_u64(), w["last_status"].as_u64()),
            (Some(2), Some(503))
        );
        // A failed job is delivered too.
        assert_eq!(rx.hits()[0].verify()["status"], "failed");
        assert!(m_has(&app, "failed", 1).await);

        // Nobody listening: the error, no status.
        let closed = {
            let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
            l.local_addr().unwrap().port()
        };
        let app = spawn_hooks(closed, |a| a.webhooks.webhook_max_attempts = 2).await;
        let url = format!("http://127.0.0.1:{closed}/hook");
        let id = app.submit(&with_callback("fast", &url)).await;
        let w = webhook_done(&app, &id).await["webhook"].clone();
        assert_eq!(w["state"], "failed");
        assert!(
            w["last_status"].is_null() && w["last_error"].is_string(),
            "{w}"
        );
    })
    .await;
}

async fn m_has(app: &TestApp, outcome: &str, n: u64) -> bool {
    app.metrics().await.contains(&format!(
        "uavplan_webhook_deliveries_total{{outcome=\"{outcome}\"}} {n}"
    ))
}

/// POST and expect 422 naming `callback_url`; returns the message.
async fn refused(app: &TestApp, body: &str) -> String {
    let r = app.post_json("/v1/plans", body).await;
    assert_eq!(r.status(), 422);
    let v: Value = r.json().await.unwrap();
    assert_eq!(v["error"]["field"], "callback_url", "{v}");
    v["error"]["message"].as_str().unwrap().to_string()
}

#[tokio::test]
async fn destinations_outside_the_allow_list_are_refused_at_submission() {
    bounded(async {
        let rx = Receiver::start(vec![], false).await;
        let app = spawn_hooks(rx.port, |_| {}).await;
        let p = rx.port;
        for (url, why) in [
            (format!("http://127.0.0.2:{p}/hook"), "not an allowed"),
            (format!("http://127.0.0.1:{}/hook", p ^ 1), "not an allowed"),
            (
                "http://169.254.169.254/latest/meta-data".into(),
                "not an allowed",
            ),
            (format!("ftp://127.0.0.1:{p}/hook"), "scheme"),
            (format!("http://u:p@127.0.0.1:{p}/hook"), "user"),
            ("not a url".into(), "URL"),
        ] {
            let m = refused(&app, &with_callback("fast", &url)).await;
            assert!(m.contains(why), "{url}: {m}");
        }
        let m = refused(
            &app,
            r#"{"start":[0,0],"goal":[1,1],"speed":1,"callback_url":7}"#,
        )
        .await;
        assert!(m.contains("string"), "{m}");
        // Nothing was accepted, and nothing was sent.
        let list: Value = app
            .client
            .get(app.at("/v1/plans"))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        assert_eq!(list["items"].as_array().unwrap().len(), 0, "{list}");
        assert!(rx.hits().is_empty());
        // `null` is no webhook.
        let id = app
            .submit(r#"{"name":"fast","start":[0,0],"goal":[1,1],"speed":1,"callback_url":null}"#)
            .await;
        assert!(app
            .wait_status(&id, &["succeeded"])
            .await
            .get("webhook")
            .is_none());
        // Only POST /v1/plans takes one.
        let r = app
            .post_json("/v1/solve", &with_callback("fast", &rx.url))
            .await;
        assert_eq!(r.status(), 422);
        assert_eq!(
            r.json::<Value>().await.unwrap()["error"]["field"],
            "callback_url"
        );
        // The same Idempotency-Key with another callback_url is another request.
        let post = |url: String| {
            app.client
                .post(app.at("/v1/plans"))
                .header("content-type", "application/json")
                .header("idempotency-key", "k1")
                .body(with_callback("fast", &url))
                .send()
        };
        assert_eq!(post(rx.url.clone()).await.unwrap().status(), 202);
        assert_eq!(post(rx.url.clone()).await.unwrap().status(), 202);
        assert_eq!(
            post(format!("{}?other", rx.url)).await.unwrap().status(),
            422
        );
    })
    .await;
}

#[tokio::test]
async fn without_a_secret_or_an_allow_list_webhooks_are_off() {
    bounded(async {
        let rx = Receiver::start(vec![], false).await;
        // The defaults: no secret, no host.
        let app = spawn_fake(|_| {}).await;
        let m = refused(&app, &with_callback("fast", &rx.url)).await;
        assert!(m.contains("--webhook-secret-file"), "{m}");
        // Hosts allowed but no secret.
        let app =
            spawn_fake(|a| a.webhooks.webhook_allow = vec![format!("127.0.0.1:{}", rx.port)]).await;
        let m = refused(&app, &with_callback("fast", &rx.url)).await;
        assert!(m.contains("--webhook-secret-file"), "{m}");
        // A secret but no host.
        let file = secret_file(&secret());
        let app = spawn_fake(|a| a.webhooks.webhook_secret_file = Some(file)).await;
        let m = refused(&app, &with_callback("fast", &rx.url)).await;
        assert!(m.contains("--webhook-allow"), "{m}");
        assert!(rx.hits().is_empty());
    })
    .await;
}

#[tokio::test]
async fn pending_webhooks_are_bounded() {
    bounded(async {
        // One pending slot, held by a job that runs until cancelled.
        let rx = Receiver::start(vec![], false).await;
        let app = spawn_hooks(rx.port, |a| a.webhooks.webhook_max_pending = 1).await;
        let slow = app.submit(&with_callback("slow", &rx.url)).await;
        let r = app
            .post_json("/v1/plans", &with_callback("fast", &rx.url))
            .await;
        assert_eq!(r.status(), 429);
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["error"]["code"], "webhooks_busy", "{v}");
        // A job without a callback_url is not affected.
        app.submit(&fake("fast")).await;
        // Once the first delivery is over, its slot is free again.
        let d = app.cancel(&slow).await;
        assert!(d.status().is_success());
        assert_eq!(
            webhook_done(&app, &slow).await["webhook"]["state"],
            "delivered"
        );
        assert_eq!(rx.hits()[0].verify()["status"], "cancelled");
        let t0 = Instant::now();
        while app.server.state.webhooks.pending() > 0 {
            assert!(t0.elapsed() < Duration::from_secs(5));
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        app.submit(&with_callback("fast", &rx.url)).await;
        assert!(m_has(&app, "refused", 1).await);
    })
    .await;
}

#[test]
fn a_bad_secret_file_is_refused_naming_the_flag_not_the_secret() {
    for text in [
        "MDEyMzQ1Njc4OWFiY2RlZjAxMjM0NTY3ODlBQkNERUY=",
        "whsec_c2hvcnQ=",
        "whsec_???",
    ] {
        let args = ServeArgs {
            webhooks: uavplan::http::config::WebhookArgs {
                webhook_secret_file: Some(secret_file(text)),
                ..Default::default()
            },
            ..Default::default()
        };
        let e = args.validate().unwrap_err();
        assert_eq!(e.flag, "webhook-secret-file");
        assert!(!e.message.contains(text), "{e}");
    }
    let args = ServeArgs {
        webhooks: uavplan::http::config::WebhookArgs {
            webhook_allow: vec!["http://x/".into()],
            ..Default::default()
        },
        ..Default::default()
    };
    assert_eq!(args.validate().unwrap_err().flag, "webhook-allow");
}

#[tokio::test]
async fn shutdown_abandons_a_hanging_delivery_within_the_grace() {
    bounded(async {
        let rx = Receiver::start(vec![], true).await;
        let app = spawn_hooks(rx.port, |a| {
            a.webhooks.webhook_timeout = 20.0;
            a.shutdown_grace = 0.5;
        })
        .await;
        let id = app.submit(&with_callback("fast", &rx.url)).await;
        let t0 = Instant::now();
        while app.get_job(&id).await["webhook"]["state"] != "delivering" {
            assert!(t0.elapsed() < Duration::from_secs(10));
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        assert_eq!(app.server.state.webhooks.pending(), 1);
        let state = app.server.state.clone();
        let t0 = Instant::now();
        app.server.shutdown_handle().trigger();
        app.server.wait().await;
        let took = t0.elapsed();
        assert!(took < Duration::from_millis(1500), "shutdown took {took:?}");
        assert!(
            took >= Duration::from_millis(400),
            "the delivery got the grace: {took:?}"
        );
        // The task noticed and gave its slot back.
        tokio::time::sleep(Duration::from_millis(50)).await;
        assert_eq!(state.webhooks.pending(), 0);
    })
    .await;
}

/// The webhook flags of a Redis replica sending to 127.0.0.1:`port` (fast retries).
fn replica_hook_flags(port: u16, secret: &std::path::Path) -> Vec<String> {
    let mut f: Vec<String> = ["--lease-timeout", "1", "--webhook-base-delay", "0.02"]
        .map(String::from)
        .into();
    f.extend(["--webhook-max-delay", "0.1", "--webhook-timeout", "2"].map(String::from));
    f.push("--webhook-secret-file".into());
    f.push(secret.display().to_string());
    f.push("--webhook-allow".into());
    f.push(format!("127.0.0.1:{port}"));
    f
}

fn start_replica(redis: &redis::RedisServer, flags: &[String]) -> redis::Replica {
    let flags: Vec<&str> = flags.iter().map(String::as_str).collect();
    redis::Replica::start(&redis.url(), &flags)
}

/// Poll a replica until the job's webhook is delivered or failed.
async fn webhook_done_at(url: &str, id: &str, within: Duration) -> Value {
    let t0 = Instant::now();
    loop {
        let r = reqwest::get(format!("{url}/v1/plans/{id}")).await.unwrap();
        let v: Value = r.json().await.unwrap();
        if matches!(v["webhook"]["state"].as_str(), Some("delivered" | "failed")) {
            return v;
        }
        assert!(t0.elapsed() < within, "webhook stuck: {v}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_redis_the_webhook_is_sent_once_and_seen_on_every_replica() {
    bounded(async {
        let rx = Receiver::start(vec![], false).await;
        let Some(server) = redis::RedisServer::start(false) else {
            return;
        };
        let flags = replica_hook_flags(rx.port, &secret_file(&secret()));
        let (a, b) = (
            start_replica(&server, &flags),
            start_replica(&server, &flags),
        );
        let id = redis::submit_to(&a.url, &with_callback("shared", &rx.url)).await;
        let v = webhook_done_at(&b.url, &id, Duration::from_secs(20)).await;
        let w = &v["webhook"];
        assert_eq!(w["state"], "delivered", "{v}");
        assert_eq!(
            (w["attempts"].as_u64(), w["last_status"].as_u64()),
            (Some(1), Some(200))
        );
        assert_eq!(w["webhook_id"], format!("msg_{id}"));
        let on_a = webhook_done_at(&a.url, &id, Duration::from_secs(5)).await;
        assert_eq!(on_a["webhook"], v["webhook"]);
        // Every replica sweeps; none sends it again.
        tokio::time::sleep(Duration::from_millis(1500)).await;
        let hits = rx.hits();
        assert_eq!(hits.len(), 1);
        let body = hits[0].verify();
        assert_eq!(
            (body["id"].as_str(), body["status"].as_str()),
            (Some(id.as_str()), Some("succeeded"))
        );
        assert_eq!(server.int(&["ZCARD", "{uavplan}:hooks"]), 0);
    })
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_redis_a_delivery_outlives_the_replica_that_began_it() {
    bounded(async {
        // The first attempt hangs; its replica is killed while it waits.
        let rx = Receiver::start(vec![0], false).await;
        let Some(server) = redis::RedisServer::start(false) else {
            return;
        };
        let flags = replica_hook_flags(rx.port, &secret_file(&secret()));
        let mut a = start_replica(&server, &flags);
        let id = redis::submit_to(&a.url, &with_callback("orphan", &rx.url)).await;
        let t0 = Instant::now();
        while rx.hits().is_empty() {
            assert!(t0.elapsed() < Duration::from_secs(20), "no first attempt");
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        a.kill();
        let b = start_replica(&server, &flags);
        let v = webhook_done_at(&b.url, &id, Duration::from_secs(20)).await;
        let w = &v["webhook"];
        assert_eq!(w["state"], "delivered", "{v}");
        assert_eq!(
            (w["attempts"].as_u64(), w["last_status"].as_u64()),
            (Some(2), Some(200))
        );
        let hits = rx.hits();
        assert_eq!(hits.len(), 2);
        for h in &hits {
            assert_eq!(h.header("webhook-id"), format!("msg_{id}"));
            assert_eq!(h.verify()["status"], "succeeded");
        }
    })
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_redis_pending_webhooks_are_bounded_over_all_replicas() {
    bounded(async {
        let rx = Receiver::start(vec![], true).await;
        let Some(server) = redis::RedisServer::start(false) else {
            return;
        };
        let mut flags = replica_hook_flags(rx.port, &secret_file(&secret()));
        flags.extend(["--webhook-max-pending", "1"].map(String::from));
        let (a, b) = (
            start_replica(&server, &flags),
            start_replica(&server, &flags),
        );
        assert_eq!(
            redis::post_plan(&a.url, &with_callback("one", &rx.url))
                .await
                .status(),
            202
        );
        let r = redis::post_plan(&b.url, &with_callback("two", &rx.url)).await;
        assert_eq!(r.status(), 429);
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["error"]["code"], "webhooks_busy", "{v}");
        // Without a callback the queue still takes jobs.
        let plain = r#"{"start":[0,0],"goal":[10,10],"speed":1}"#;
        assert_eq!(redis::post_plan(&b.url, plain).await.status(), 202);
    })
    .await
}
