//! Hostile input over HTTP: random and mutated bodies never get a 5xx, a hang or a dead worker.
//!
//! CI runs a bounded number of cases; `UAVPLAN_FUZZ_CASES=100000 cargo test --release --test
//! api fuzz::` runs a long campaign (not in CI).

use std::time::Duration;

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, TestRunner};
use serde_json::Value;

fn cases(default: u32) -> u32 {
    std::env::var("UAVPLAN_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// A body: ex1 with a slice cut, a slice duplicated, a character replaced, or a hostile
/// fragment spliced in.
fn body() -> impl Strategy<Value = String> {
    let fragments = prop_oneof![
        Just("NaN"),
        Just("Infinity"),
        Just("-1e999"),
        Just("1e308"),
        Just("[[[[[[[[[[[["),
        Just("\"\\u0000\""),
        Just("null"),
        Just("{}"),
        Just("\"type\":\"ellipsoid\""),
        Just("1e-320"),
    ];
    (0usize..2000, 0usize..2000, any::<char>(), fragments, 0u8..4).prop_map(
        |(a, b, ch, frag, kind)| {
            let text: Vec<char> = crate::helpers::scenario_text("ex1").chars().collect();
            let n = text.len();
            let (a, b) = (a % n, b % n);
            let (lo, hi) = (a.min(b), a.max(b));
            let out: Vec<char> = match kind {
                0 => text[..a].to_vec(),
                1 => [&text[..hi], &text[lo..]].concat(),
                2 => {
                    let mut t = text.clone();
                    t[a] = ch;
                    t
                }
                _ => [
                    &text[..a],
                    &frag.chars().collect::<Vec<_>>()[..],
                    &text[a..],
                ]
                .concat(),
            };
            out.into_iter().collect()
        },
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn mutated_bodies_get_a_4xx_or_an_accepted_job_and_the_service_survives() {
    // Keep every finished job, so that each accepted one can be checked at the end.
    let app = crate::helpers::spawn_app_with(
        |a| a.keep_jobs = 1_000_000,
        uavplan::http::default_planner(),
    )
    .await;
    let mut runner = TestRunner::new(Config {
        cases: cases(300),
        ..Config::default()
    });
    let mut bodies = Vec::new();
    for _ in 0..cases(300) {
        bodies.push(body().new_tree(&mut runner).unwrap().current());
    }
    let mut accepted = Vec::new();
    for b in &bodies {
        let resp = app.post_json("/v1/plans", b).await;
        let status = resp.status().as_u16();
        let v: Value = resp.json().await.expect("every answer is JSON");
        match status {
            202 => accepted.push(v["id"].as_str().unwrap().to_string()),
            400 | 413 | 415 | 422 | 429 => {
                let e = &v["error"];
                assert!(
                    e["code"].is_string() && e["message"].is_string(),
                    "{status}: {v}"
                );
                if status == 422 {
                    assert!(e["field"].is_string(), "422 without a field: {v}");
                }
            }
            other => panic!("status {other} for body {b:?}: {v}"),
        }
    }
    eprintln!("{} bodies, {} accepted", bodies.len(), accepted.len());
    assert!(
        !accepted.is_empty() && accepted.len() < bodies.len(),
        "the mutations hit both sides"
    );
    // Every accepted job reaches a final status within its time limit.
    for id in &accepted {
        let job = tokio::time::timeout(
            Duration::from_secs(120),
            app.wait_status(id, &["succeeded", "failed", "cancelled"]),
        )
        .await
        .expect("accepted job finished");
        if job["status"] == "succeeded" {
            for o in job["result"]["obstacles"].as_array().unwrap() {
                assert!(o["clearance"].as_f64().unwrap() >= 0.0);
            }
        }
    }
    // The workers are alive: a normal job still succeeds.
    let id = app.submit(&crate::helpers::scenario_text("ex1")).await;
    let job = app
        .wait_status(&id, &["succeeded", "failed", "cancelled"])
        .await;
    assert_eq!(job["status"], "succeeded");
}
