//! Server-sent events that cannot exhaust memory: shared event bytes, caps per job and in all,
//! a stalled subscriber dropped by the write timeout (and resuming with Last-Event-ID), the
//! `retry:` field.

use std::time::{Duration, Instant};

use crate::helpers::*;
use serde_json::Value;
use tokio::io::{AsyncReadExt, AsyncWriteExt};

async fn open_stream(app: &TestApp, id: &str) -> reqwest::Response {
    app.client
        .get(app.at(&format!("/v1/plans/{id}/events")))
        .send()
        .await
        .unwrap()
}

async fn gauge(app: &TestApp, name: &str) -> u64 {
    let m = app.metrics().await;
    m.lines()
        .find_map(|l| l.strip_prefix(&format!("{name} ")))
        .unwrap_or_else(|| panic!("no {name} in\n{m}"))
        .trim()
        .parse()
        .unwrap()
}

#[tokio::test]
async fn streams_are_capped_per_job_and_in_all() {
    bounded(async {
        let app = spawn_fake(|a| {
            a.sse_max_per_job = 2;
            a.sse_max_streams = 3;
        })
        .await;
        let a = app.submit(&fake("slow")).await;
        let b = app.submit(&fake("slow")).await;
        let c = app.submit(&fake("slow")).await;
        let a1 = open_stream(&app, &a).await;
        let a2 = open_stream(&app, &a).await;
        assert_eq!((a1.status().as_u16(), a2.status().as_u16()), (200, 200));
        let r = open_stream(&app, &a).await;
        assert_eq!(r.status(), 429, "a third stream of one job");
        assert!(r.headers().contains_key("retry-after"));
        let e: Value = r.json().await.unwrap();
        assert_eq!(e["error"]["code"], "too_many_streams");
        let b1 = open_stream(&app, &b).await;
        assert_eq!(b1.status(), 200);
        let r = open_stream(&app, &c).await;
        assert_eq!(r.status(), 503, "a fourth stream in all");
        assert!(r.headers().contains_key("retry-after"));
        assert_eq!(gauge(&app, "uavplan_sse_streams").await, 3);
        // Closing one frees its place (the server sees the connection close).
        drop(a1);
        let t0 = Instant::now();
        loop {
            let r = open_stream(&app, &c).await;
            if r.status() == 200 {
                break;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(5),
                "the place was not freed"
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        for id in [&a, &b, &c] {
            app.cancel(id).await;
        }
        drop((a2, b1));
    })
    .await
}

#[tokio::test]
async fn the_first_event_carries_the_retry_field() {
    bounded(async {
        let app = spawn_fake(|_| {}).await;
        let id = app.submit(&fake("fast")).await;
        app.wait_status(&id, &["succeeded"]).await;
        let text = open_stream(&app, &id).await.text().await.unwrap();
        assert!(
            text.starts_with("retry: 2000\nid: 1\nevent: queued\n"),
            "{text}"
        );
        assert_eq!(text.matches("retry:").count(), 1);
        // Resumed: the first event sent carries it.
        let r = app
            .client
            .get(app.at(&format!("/v1/plans/{id}/events")))
            .header("last-event-id", "2")
            .send()
            .await
            .unwrap();
        assert!(r.text().await.unwrap().starts_with("retry: 2000\nid: 3\n"));
    })
    .await
}

#[tokio::test]
async fn a_stalled_subscriber_is_dropped_and_resumes_with_last_event_id() {
    bounded(async {
        let app = spawn_fake(|a| a.write_timeout = 0.3).await;
        let id = app.submit(&fake("big")).await;
        app.wait_status(&id, &["succeeded"]).await;
        // ~10 MB of history; a client with a small receive buffer that reads nothing.
        let sock = tokio::net::TcpSocket::new_v4().unwrap();
        sock.set_recv_buffer_size(4096).unwrap();
        let mut s = sock.connect(app.server.addr).await.unwrap();
        let req = format!("GET /v1/plans/{id}/events HTTP/1.1\r\nHost: x\r\n\r\n");
        s.write_all(req.as_bytes()).await.unwrap();
        tokio::time::sleep(Duration::from_millis(200)).await;
        assert_eq!(gauge(&app, "uavplan_sse_streams").await, 1);
        let t0 = Instant::now();
        while gauge(&app, "uavplan_sse_streams").await > 0 {
            assert!(
                t0.elapsed() < Duration::from_secs(5),
                "the stalled subscriber was not dropped"
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        println!(
            "stalled subscriber dropped {:?} after the check began",
            t0.elapsed()
        );
        // What it got before the drop, then the rest from a resumed stream.
        let mut got = vec![];
        let _ = tokio::time::timeout(Duration::from_secs(5), s.read_to_end(&mut got)).await;
        let text = String::from_utf8_lossy(&got);
        // Resume after the last complete event (a block cut off mid-data does not count).
        let complete = text.rfind("\n\n").map(|i| &text[..i]).unwrap_or("");
        let last = complete
            .split("\n\n")
            .filter_map(|b| b.lines().find_map(|l| l.strip_prefix("id: ")))
            .filter_map(|v| v.parse::<u64>().ok())
            .last()
            .unwrap_or(0);
        let full_len = app.events(&id, None).await.until_final().await.len() as u64;
        assert!(
            last < full_len,
            "it was stalled before the end ({last} of {full_len})"
        );
        let rest = app.events(&id, Some(last)).await.until_final().await;
        assert_eq!(rest[0].id, Some(last + 1));
        assert_eq!(rest.last().unwrap().event, "succeeded");
    })
    .await
}
