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
