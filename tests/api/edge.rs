//! The HTTP edge over real loopback sockets: header, body and idle timeouts, the connection cap,
//! the limit of requests in flight, HTTP/2 prior knowledge, ambiguous framing refused, bounded
//! shutdown. The timeouts are set small here; the bounds checked are generous multiples of them.

use std::time::{Duration, Instant};

use crate::helpers::*;
use serde_json::Value;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// Read until the server closes (EOF or reset) or `limit` passes; the bytes and when it closed.
async fn read_until_closed(s: &mut TcpStream, limit: Duration) -> (Vec<u8>, Option<Duration>) {
    let t0 = Instant::now();
    let mut out = vec![];
    let mut buf = [0u8; 4096];
    loop {
        let left = limit.saturating_sub(t0.elapsed());
        match tokio::time::timeout(left, s.read(&mut buf)).await {
            Err(_) => return (out, None),
            Ok(Ok(0)) | Ok(Err(_)) => return (out, Some(t0.elapsed())),
            Ok(Ok(n)) => out.extend_from_slice(&buf[..n]),
        }
    }
}

async fn connect(app: &TestApp) -> TcpStream {
    TcpStream::connect(app.server.addr).await.unwrap()
}

#[tokio::test]
async fn a_header_sent_a_byte_at_a_time_is_cut_off() {
    bounded(async {
        let app = spawn_fake(|a| {
            a.header_read_timeout = 0.5;
            a.idle_timeout = 30.0;
        })
        .await;
        let mut s = connect(&app).await;
        let t0 = Instant::now();
        let head =
            b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-Slow: aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa";
        let mut closed = None;
        for b in head {
            if s.write_all(std::slice::from_ref(b)).await.is_err() {
                closed = Some(t0.elapsed());
                break;
            }
            let mut buf = [0u8; 256];
            match tokio::time::timeout(Duration::from_millis(100), s.read(&mut buf)).await {
                Ok(Ok(0)) | Ok(Err(_)) => {
                    closed = Some(t0.elapsed());
                    break;
                }
                _ => {}
            }
        }
        let closed = closed.expect("the slow header was not cut off");
        println!("slowloris header closed after {closed:?} (header timeout 0.5 s)");
        assert!(closed >= Duration::from_millis(400), "{closed:?}");
        assert!(closed < Duration::from_secs(3), "{closed:?}");
    })
    .await
}

#[tokio::test]
async fn an_idle_keep_alive_connection_is_closed() {
    bounded(async {
        let app = spawn_fake(|a| {
            a.idle_timeout = 0.3;
            a.header_read_timeout = 5.0;
        })
        .await;
        let mut s = connect(&app).await;
        s.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
            .await
            .unwrap();
        let mut buf = [0u8; 1024];
        let n = s.read(&mut buf).await.unwrap();
        assert!(
            buf[..n].starts_with(b"HTTP/1.1 200"),
            "the request is served"
        );
        let (_, closed) = read_until_closed(&mut s, Duration::from_secs(5)).await;
        let closed = closed.expect("the idle connection stays open");
        println!("idle keep-alive connection closed after {closed:?} (idle timeout 0.3 s)");
        assert!(closed >= Duration::from_millis(250), "{closed:?}");
        assert!(closed < Duration::from_secs(3), "{closed:?}");
        // A connection that never sends a byte is closed the same way.
        let mut s = connect(&app).await;
        let (_, closed) = read_until_closed(&mut s, Duration::from_secs(5)).await;
        assert!(closed.is_some(), "a silent connection stays open");
    })
    .await
}

#[tokio::test]
async fn a_body_that_never_comes_gets_408() {
    bounded(async {
        let app = spawn_fake(|a| a.body_read_timeout = 0.3).await;
        for path in ["/v1/solve", "/v1/plans"] {
            let mut s = connect(&app).await;
            let head = format!(
                "POST {path} HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{{\"start\""
            );
            s.write_all(head.as_bytes()).await.unwrap();
            let t0 = Instant::now();
            let (bytes, _) = read_until_closed(&mut s, Duration::from_secs(5)).await;
            let text = String::from_utf8_lossy(&bytes);
            assert!(text.starts_with("HTTP/1.1 408"), "{path}: {text}");
            assert!(text.contains("\"request_timeout\""), "{text}");
            assert!(t0.elapsed() < Duration::from_secs(3));
        }
        assert!(app.server.state.store.local().is_empty(), "no job was created");
    })
    .await
}

#[tokio::test]
async fn connections_over_the_cap_are_refused_at_once() {
    bounded(async {
        let app = spawn_fake(|a| {
            a.max_connections = 2;
            a.idle_timeout = 30.0;
            a.header_read_timeout = 30.0;
        })
        .await;
        let held = [connect(&app).await, connect(&app).await];
        // Let the server accept both.
        tokio::time::sleep(Duration::from_millis(100)).await;
        let mut third = connect(&app).await;
        let _ = third
            .write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
            .await;
        let (bytes, closed) = read_until_closed(&mut third, Duration::from_secs(5)).await;
        assert!(closed.is_some(), "refused quickly, not left hanging");
        let text = String::from_utf8_lossy(&bytes);
        assert!(
            text.is_empty() || text.starts_with("HTTP/1.1 503"),
            "{text}"
        );
        assert!(!text.contains("\"ok\""), "not served: {text}");
        drop(held);
        // Room again once they are gone.
        let t0 = Instant::now();
        loop {
            if let Ok(r) = app.client.get(app.at("/healthz")).send().await {
                if r.status() == 200 {
                    break;
                }
            }
            assert!(
                t0.elapsed() < Duration::from_secs(5),
                "no room after closing"
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    })
    .await
}

/// A `/v1/solve` on a [`held_planner`], in flight until the hold is released.
fn held_solve(app: &TestApp) -> tokio::task::JoinHandle<reqwest::Response> {
    let req = app
        .client
        .post(app.at("/v1/solve"))
        .header("content-type", "application/json")
        .body(fake("held"));
    tokio::spawn(async move { req.send().await.expect("the held solve") })
}

/// The value of an unlabelled metric in Prometheus text.
fn metric(text: &str, name: &str) -> f64 {
    text.lines()
        .find_map(|l| l.strip_prefix(name)?.strip_prefix(' ')?.parse().ok())
        .unwrap_or_else(|| panic!("no {name} in /metrics"))
}

#[tokio::test]
async fn requests_over_the_in_flight_limit_are_shed_at_once() {
    bounded(async {
        let (planner, hold) = held_planner();
        let app = spawn_app_with(|a| a.max_in_flight = 1, planner).await;
        let solve = held_solve(&app);
        hold.wait_entered(1).await;
        // The solve holds the one permit: others get 503 while it is still held (a request that
        // waited for the permit instead would hang here until the client's timeout).
        let list = app.client.get(app.at("/v1/plans")).send().await.unwrap();
        let submit = app.post_json("/v1/plans", &fake("job")).await;
        for r in [list, submit] {
            assert_eq!(r.status(), 503);
            assert_eq!(r.headers()["retry-after"], "1");
            let v: Value = r.json().await.unwrap();
            assert_eq!(v["error"]["code"], "overloaded", "{v}");
            assert_eq!(v["error"]["retry_after_s"], 1, "{v}");
            let message = v["error"]["message"].as_str().unwrap();
            assert!(message.contains("limit of 1 requests"), "{message}");
        }
        // Probes and metrics stay answerable.
        for path in ["/healthz", "/readyz"] {
            let r = app.client.get(app.at(path)).send().await.unwrap();
            assert_eq!(r.status(), 200, "{path}");
        }
        let m = app.metrics().await;
        assert_eq!(metric(&m, "uavplan_http_requests_in_flight"), 1.0, "{m}");
        assert_eq!(metric(&m, "uavplan_http_requests_shed_total"), 2.0, "{m}");
        assert_eq!(
            app.server.state.store.local().len(),
            1,
            "the shed submission created no job"
        );
        hold.release();
        let r = solve.await.unwrap();
        assert_eq!(r.status(), 200);
        assert_eq!(r.headers()["x-plan-status"], "succeeded");
        // The permit went back with the solve's response.
        let r = app.client.get(app.at("/v1/plans")).send().await.unwrap();
        assert_eq!(r.status(), 200);
        let m = app.metrics().await;
        assert_eq!(metric(&m, "uavplan_http_requests_in_flight"), 0.0, "{m}");
    })
    .await
}

#[tokio::test]
async fn event_streams_are_served_over_the_in_flight_limit() {
    bounded(async {
        let (planner, hold) = held_planner();
        let app = spawn_app_with(|a| a.max_in_flight = 1, planner).await;
        let id = app.submit(&fake("job")).await;
        let solve = held_solve(&app);
        hold.wait_entered(2).await;
        let r = app.client.get(app.at("/v1/plans")).send().await.unwrap();
        assert_eq!(r.status(), 503, "the solve holds the one permit");
        // The event stream has its own limits and is not counted against this one.
        let mut events = app.events(&id, None).await;
        assert_eq!(events.next().await.expect("an event").event, "queued");
        hold.release();
        assert_eq!(
            events.until_final().await.last().unwrap().event,
            "succeeded"
        );
        assert_eq!(solve.await.unwrap().status(), 200);
    })
    .await
}

#[tokio::test]
async fn http2_with_prior_knowledge_is_served() {
    bounded(async {
        let app = spawn_fake(|_| {}).await;
        let h2 = reqwest::Client::builder()
            .http2_prior_knowledge()
            .build()
            .unwrap();
        let r = h2.get(app.at("/healthz")).send().await.unwrap();
        assert_eq!(r.version(), reqwest::Version::HTTP_2);
        assert_eq!(r.status(), 200);
        let r = h2
            .post(app.at("/v1/solve"))
            .header("content-type", "application/json")
            .body(fake("fast"))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["status"], "succeeded");
    })
    .await
}

#[tokio::test]
async fn content_length_with_transfer_encoding_is_refused() {
    bounded(async {
        let app = spawn_fake(|_| {}).await;
        for head in [
            "Content-Length: 5\r\nTransfer-Encoding: chunked",
            "Transfer-Encoding: chunked\r\nContent-Length: 5",
        ] {
            let mut s = connect(&app).await;
            let req = format!(
                "POST /v1/plans HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n{head}\r\n\r\n0\r\n\r\n"
            );
            s.write_all(req.as_bytes()).await.unwrap();
            let (bytes, closed) = read_until_closed(&mut s, Duration::from_secs(5)).await;
            let text = String::from_utf8_lossy(&bytes);
            assert!(text.starts_with("HTTP/1.1 400"), "{head}: {text}");
            assert!(text.contains("Transfer-Encoding"), "{text}");
            assert!(closed.is_some(), "the connection is closed after it");
        }
        assert!(app.server.state.store.local().is_empty(), "no job was created");
        // A plain chunked request still works, and so does the next one on its connection.
        let mut s = connect(&app).await;
        let body = fake("fast");
        let req = format!(
            "POST /v1/plans HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n{:x}\r\n{body}\r\n0\r\n\r\nGET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n",
            body.len()
        );
        s.write_all(req.as_bytes()).await.unwrap();
        let (bytes, _) = read_until_closed(&mut s, Duration::from_secs(5)).await;
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.starts_with("HTTP/1.1 202"), "{text}");
        assert!(text.contains("\"status\":\"ok\""), "{text}");
    })
    .await
}

#[tokio::test]
async fn shutdown_is_bounded_whatever_clients_do() {
    bounded(async {
        let app = spawn_fake(|a| {
            a.shutdown_grace = 0.5;
            a.header_read_timeout = 30.0;
            a.idle_timeout = 30.0;
            a.body_read_timeout = 30.0;
        })
        .await;
        // A half-sent header, a body that never comes, a silent connection, a stuck job
        // followed over SSE.
        let mut half = connect(&app).await;
        half.write_all(b"GET /healthz HTTP/1.1\r\nHost:").await.unwrap();
        let mut nobody = connect(&app).await;
        nobody
            .write_all(b"POST /v1/solve HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 50\r\n\r\n{")
            .await
            .unwrap();
        let _silent = connect(&app).await;
        let id = app.submit(&fake("slow")).await;
        let mut sse = app.events(&id, None).await;
        tokio::time::sleep(Duration::from_millis(100)).await;
        let t0 = Instant::now();
        app.server.shutdown_handle().trigger();
        let url = app.url.clone();
        app.server.wait().await;
        let took = t0.elapsed();
        println!("shutdown took {took:?} (grace 0.5 s)");
        assert!(took < Duration::from_millis(1500), "grace + 1 s: {took:?}");
        let fin = sse.until_final().await.pop().unwrap();
        assert_eq!(fin.event, "cancelled");
        for s in [&mut half, &mut nobody] {
            let (_, closed) = read_until_closed(s, Duration::from_secs(2)).await;
            assert!(closed.is_some(), "a client connection outlived the shutdown");
        }
        assert!(reqwest::get(format!("{url}/healthz")).await.is_err());
    })
    .await
}

/// The HTTP/2 connection preface and an empty SETTINGS frame: all a silent HTTP/2 client sends.
const H2_PREFACE_AND_SETTINGS: &[u8] =
    b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n\x00\x00\x00\x04\x00\x00\x00\x00\x00";

/// The types of the HTTP/2 frames in `bytes` (a server's side of a connection).
fn h2_frame_types(bytes: &[u8]) -> Vec<u8> {
    let mut types = vec![];
    let mut at = 0;
    while at + 9 <= bytes.len() {
        let len = u32::from_be_bytes([0, bytes[at], bytes[at + 1], bytes[at + 2]]) as usize;
        types.push(bytes[at + 3]);
        at += 9 + len;
    }
    types
}

/// A fresh connection's `GET /healthz`: its status line (empty if refused without one).
async fn healthz_status_line(app: &TestApp) -> String {
    let Ok(mut s) = TcpStream::connect(app.server.addr).await else {
        return String::new();
    };
    let _ = s
        .write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
        .await;
    let (bytes, _) = read_until_closed(&mut s, Duration::from_secs(5)).await;
    let text = String::from_utf8_lossy(&bytes);
    text.lines().next().unwrap_or("").to_string()
}

#[tokio::test]
async fn silent_clients_holding_the_cap_are_dropped_and_a_new_client_is_served() {
    bounded(async {
        let (idle, cap) = (0.5, 4);
        let app = spawn_fake(|a| {
            a.max_connections = cap;
            a.idle_timeout = idle;
            // Long, so that only the idle timeout and its grace can free the connections.
            a.header_read_timeout = 30.0;
        })
        .await;
        // Three HTTP/2 clients that send the preface and SETTINGS, then nothing (they never
        // answer the PING of the server's GOAWAY), and an HTTP/1 client stuck mid-head.
        let mut silent = vec![];
        for _ in 0..cap - 1 {
            let mut s = connect(&app).await;
            s.write_all(H2_PREFACE_AND_SETTINGS).await.unwrap();
            // The server's SETTINGS: the connection is accepted and served.
            let mut head = [0u8; 9];
            s.read_exact(&mut head).await.unwrap();
            assert_eq!(head[3], 4, "a SETTINGS frame first");
            let mut payload =
                vec![0u8; u32::from_be_bytes([0, head[0], head[1], head[2]]) as usize];
            s.read_exact(&mut payload).await.unwrap();
            silent.push(s);
        }
        let mut half = connect(&app).await;
        half.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-Half:")
            .await
            .unwrap();
        tokio::time::sleep(Duration::from_millis(50)).await;
        let t0 = Instant::now();
        assert!(
            healthz_status_line(&app).await.contains("503"),
            "the cap is held"
        );
        let mut watchers = vec![];
        for mut s in silent.into_iter().chain([half]) {
            watchers.push(tokio::spawn(async move {
                read_until_closed(&mut s, Duration::from_secs(20)).await
            }));
        }
        // A new client, retried until served.
        let bound = Duration::from_secs_f64(idle + 2.0);
        let served = loop {
            if healthz_status_line(&app).await.starts_with("HTTP/1.1 200") {
                break t0.elapsed();
            }
            assert!(
                t0.elapsed() < bound + Duration::from_secs(3),
                "no new client served in {:?}",
                t0.elapsed()
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        };
        println!("a new client served {served:?} after the cap was held (idle timeout {idle} s)");
        assert!(served < bound, "served after {served:?}, bound {bound:?}");
        for (i, w) in watchers.into_iter().enumerate() {
            let (bytes, closed) = w.await.unwrap();
            let closed = closed.expect("a silent client's connection is never closed");
            println!("silent client {i} dropped after {closed:?}");
            assert!(closed < bound, "client {i} held its connection {closed:?}");
            if i < cap - 1 {
                // HTTP/2: GOAWAY and its PING were sent before the drop.
                let types = h2_frame_types(&bytes);
                assert!(types.contains(&7) && types.contains(&6), "frames {types:?}");
            }
        }
    })
    .await
}

/// Check the answer to a connection over the cap byte for byte: the canned 503, its
/// `Content-Length` the body's length, the body the API's error shape, then the close.
fn assert_over_cap_answer(bytes: &[u8], what: &str) {
    let text = String::from_utf8_lossy(bytes);
    let (head, body) = text
        .split_once("\r\n\r\n")
        .unwrap_or_else(|| panic!("{what}: no complete answer: {text:?}"));
    let expected_body = r#"{"code":"too_many_connections","detail":"too many open connections; retry","error":{"code":"too_many_connections","message":"too many open connections; retry","retry_after_s":1},"retry_after_s":1,"status":503,"title":"Too many connections","type":"urn:uavplan:problem:too_many_connections"}"#;
    let expected = format!(
        "HTTP/1.1 503 Service Unavailable\r\nRetry-After: 1\r\nConnection: close\r\nContent-Type: application/problem+json\r\nContent-Length: {}\r\n\r\n{expected_body}",
        expected_body.len()
    );
    assert_eq!(text, expected, "{what}");
    let length: usize = head
        .lines()
        .find_map(|l| l.strip_prefix("Content-Length: "))
        .expect("Content-Length")
        .parse()
        .unwrap();
    assert_eq!(length, body.len(), "{what}: Content-Length vs the body");
    let v: Value = serde_json::from_str(body).expect("a JSON body");
    assert_eq!(v["error"]["code"], "too_many_connections");
    assert_eq!(v["error"]["retry_after_s"], 1);
}

#[tokio::test]
async fn the_503_over_the_cap_is_well_formed_with_or_without_a_request_body() {
    bounded(async {
        let app = spawn_fake(|a| {
            a.max_connections = 1;
            a.idle_timeout = 30.0;
            a.header_read_timeout = 30.0;
        })
        .await;
        let _held = connect(&app).await;
        tokio::time::sleep(Duration::from_millis(50)).await;
        // Nothing sent, a GET, and POSTs whose body the server never reads (a close with
        // unread input would reset the connection and lose the answer).
        // Near the default body limit (1 MiB): more than the sockets buffer, so the client is
        // still sending when the answer comes.
        let big = format!(
            r#"{{"name":"fast","start":[0,0],"goal":[10,10],"speed":1,"pad":"{}"}}"#,
            "x".repeat(1_000_000)
        );
        let post = |body: &str| {
            format!(
                "POST /v1/plans HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
                body.len()
            )
        };
        let mut requests = vec![
            ("nothing sent".to_string(), String::new()),
            (
                "GET".into(),
                "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n".into(),
            ),
        ];
        for i in 0..4 {
            requests.push((format!("POST with a 1 MB body #{i}"), post(&big)));
        }
        for (what, request) in requests {
            let mut s = connect(&app).await;
            s.write_all(request.as_bytes())
                .await
                .unwrap_or_else(|e| panic!("{what}: sending: {e}"));
            let (bytes, closed) = read_until_closed(&mut s, Duration::from_secs(5)).await;
            assert!(closed.is_some(), "{what}: closed");
            assert_over_cap_answer(&bytes, &what);
        }
        assert!(app.server.state.store.local().is_empty(), "no job was created");
    })
    .await
}

#[tokio::test]
async fn probes_and_metrics_answer_on_the_admin_listener_while_the_cap_is_held() {
    bounded(async {
        let app = spawn_fake(|a| {
            a.max_connections = 2;
            a.idle_timeout = 30.0;
            a.header_read_timeout = 30.0;
            a.admin_addr = Some("127.0.0.1:0".parse().unwrap());
        })
        .await;
        let admin = app.server.admin_addr.expect("an admin listener");
        let _held = [connect(&app).await, connect(&app).await];
        tokio::time::sleep(Duration::from_millis(50)).await;
        // The API's port is full: its own probes are refused...
        assert!(healthz_status_line(&app).await.contains("503"));
        // ...and the admin listener answers them, and only them.
        let client = reqwest::Client::new();
        for path in ["/healthz", "/readyz", "/metrics"] {
            let r = client
                .get(format!("http://{admin}{path}"))
                .send()
                .await
                .unwrap();
            assert_eq!(r.status(), 200, "{path}");
            let text = r.text().await.unwrap();
            if path == "/metrics" {
                assert!(text.contains("uavplan_http_requests_in_flight"), "{text}");
            }
        }
        let r = client
            .get(format!("http://{admin}/v1/plans"))
            .send()
            .await
            .unwrap();
        assert_eq!(
            r.status(),
            404,
            "the API is not served on the admin listener"
        );
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["error"]["code"], "route_not_found");
    })
    .await
}

#[tokio::test]
async fn a_transfer_encoding_other_than_chunked_is_refused_with_501() {
    bounded(async {
        let app = spawn_fake(|_| {}).await;
        let body = fake("fast");
        for te in [
            "Transfer-Encoding: gzip, chunked",
            "Transfer-Encoding: gzip\r\nTransfer-Encoding: chunked",
            "Transfer-Encoding: chunked, chunked",
        ] {
            let mut s = connect(&app).await;
            let req = format!(
                "POST /v1/plans HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n{te}\r\n\r\n{:x}\r\n{body}\r\n0\r\n\r\n",
                body.len()
            );
            s.write_all(req.as_bytes()).await.unwrap();
            let (bytes, closed) = read_until_closed(&mut s, Duration::from_secs(5)).await;
            let text = String::from_utf8_lossy(&bytes);
            assert!(text.starts_with("HTTP/1.1 501"), "{te}: {text}");
            assert!(closed.is_some(), "{te}: the connection is closed after it");
            let json = text.split_once("\r\n\r\n").map(|p| p.1).unwrap_or("");
            let v: Value = serde_json::from_str(json).unwrap_or_else(|e| panic!("{e}: {text}"));
            assert_eq!(v["error"]["code"], "unsupported_transfer_encoding", "{v}");
            assert_eq!(v["error"]["field"], "Transfer-Encoding", "{v}");
            let message = v["error"]["message"].as_str().unwrap();
            assert!(message.contains("Transfer-Encoding"), "{v}");
        }
        // A last coding other than chunked: the body's end is unknown, the HTTP layer (hyper)
        // refuses it before the router, with a bare 400, and closes.
        for te in ["gzip", "chunked, gzip", "identity"] {
            let mut s = connect(&app).await;
            let req = format!(
                "POST /v1/plans HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nTransfer-Encoding: {te}\r\n\r\n{body}"
            );
            s.write_all(req.as_bytes()).await.unwrap();
            let (bytes, closed) = read_until_closed(&mut s, Duration::from_secs(5)).await;
            let text = String::from_utf8_lossy(&bytes);
            assert!(text.starts_with("HTTP/1.1 400"), "{te}: {text}");
            assert!(closed.is_some(), "{te}: the connection is closed after it");
        }
        assert!(app.server.state.store.local().is_empty(), "no job was created");
    })
    .await
}

/// An HTTP/2 `GET path` on stream 1 (HPACK literals, no Huffman): a HEADERS frame.
fn h2_get(path: &str, authority: &str) -> Vec<u8> {
    let mut block = vec![0x82, 0x86]; // :method GET, :scheme http
    for (index, value) in [(4u8, path), (1u8, authority)] {
        // Literal without indexing, indexed name (:path 4, :authority 1).
        assert!(value.len() < 127);
        block.extend_from_slice(&[index, value.len() as u8]);
        block.extend_from_slice(value.as_bytes());
    }
    let len = (block.len() as u32).to_be_bytes();
    // HEADERS, END_STREAM | END_HEADERS, stream 1.
    let mut frame = vec![len[1], len[2], len[3], 0x01, 0x05, 0, 0, 0, 1];
    frame.extend_from_slice(&block);
    frame
}

#[tokio::test]
async fn a_silent_http2_client_with_a_stream_open_is_dropped_after_the_keep_alive_ping() {
    bounded(async {
        let (idle, head) = (0.3, 0.3);
        let app = spawn_fake(|a| {
            a.idle_timeout = idle;
            a.header_read_timeout = head;
            a.write_timeout = 30.0;
        })
        .await;
        let id = app.submit(&fake("slow")).await;
        // Open the job's event stream, then send nothing more: no WINDOW_UPDATE (the stream
        // stalls once the window is full, with nothing blocked at the socket), no PING answer.
        let mut s = connect(&app).await;
        let mut hello = H2_PREFACE_AND_SETTINGS.to_vec();
        hello.extend(h2_get(&format!("/v1/plans/{id}/events"), "127.0.0.1"));
        s.write_all(&hello).await.unwrap();
        let (bytes, closed) = read_until_closed(&mut s, Duration::from_secs(10)).await;
        let types = h2_frame_types(&bytes);
        assert!(types.contains(&1), "the stream was answered: {types:?}");
        let closed = closed.expect("a silent client with a stream open is never dropped");
        println!("silent HTTP/2 client with a stream open dropped after {closed:?}");
        // PING after idle + header timeout without a byte from the client, then the idle
        // timeout to answer it.
        assert!(types.contains(&6), "a PING before the drop: {types:?}");
        assert!(closed < Duration::from_secs(5), "{closed:?}");
        app.cancel(&id).await;
    })
    .await
}
