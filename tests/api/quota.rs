//! Per-key share of the queue (`--key-queue-share`): a key that floods is refused beyond its
//! share with 429 and the RateLimit fields, and another key's job starts next, not after the
//! flood's backlog.

use crate::helpers::*;
use serde_json::Value;

const ALPHA: &str = "alpha-token-0123456789";
const BETA: &str = "beta-token-9876543210";

fn keys_file() -> std::path::PathBuf {
    let p = std::env::temp_dir().join(format!(
        "uavplan-quota-keys-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::write(&p, format!("alpha {ALPHA}\nbeta {BETA}\n")).unwrap();
    p
}

fn header(r: &reqwest::Response, name: &str) -> String {
    r.headers()
        .get(name)
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default()
}

async fn post(app: &TestApp, path: &str, token: &str, body: String) -> reqwest::Response {
    app.client
        .post(app.at(path))
        .bearer_auth(token)
        .header("content-type", "application/json")
        .body(body)
        .send()
        .await
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_key_flooding_gets_429_and_another_keys_job_starts_next() {
    bounded(async {
        let path = keys_file();
        let p = path.clone();
        // One worker, 1 + 8 jobs in all: a key may hold floor(0.5 · 9) = 4.
        let app = spawn_fake(move |a| {
            a.api_keys_file = Some(p);
            a.workers = Some(1);
            a.queue = 8;
            a.key_queue_share = 0.5;
        })
        .await;
        // Alpha floods with 12 submissions at once: exactly its share is accepted.
        let posts = (0..12).map(|_| post(&app, "/v1/plans", ALPHA, fake("sleep-700")));
        let answers = futures_util::future::join_all(posts).await;
        let mut accepted = vec![];
        let mut available = vec![];
        let mut refused = 0;
        for r in answers {
            assert_eq!(
                header(&r, "ratelimit-policy"),
                r#""queue";q=4;qu="concurrent-requests""#
            );
            let rl = header(&r, "ratelimit");
            match r.status().as_u16() {
                202 => {
                    available.push(rl);
                    accepted.push(
                        r.json::<Value>().await.unwrap()["id"]
                            .as_str()
                            .unwrap()
                            .to_string(),
                    );
                }
                429 => {
                    refused += 1;
                    let retry: u64 = header(&r, "retry-after").parse().unwrap();
                    assert!((1..=60).contains(&retry));
                    // The effective window is the Retry-After (draft-12 `a`/`w`, draft-11 `r`/`t`).
                    assert_eq!(rl, format!(r#""queue";a=0;w={retry};r=0;t={retry}"#));
                    assert_eq!(header(&r, "content-type"), "application/problem+json");
                    let e: Value = r.json().await.unwrap();
                    assert_eq!(e["status"], 429, "{e}");
                    assert_eq!(e["code"], "key_queue_full", "{e}");
                    assert_eq!(e["violated-policies"], serde_json::json!(["queue"]), "{e}");
                }
                s => panic!("unexpected status {s}"),
            }
        }
        assert_eq!((accepted.len(), refused), (4, 8));
        // Each accepted answer tells how many slots are left.
        for a in &available {
            let n: usize = a
                .trim_start_matches(r#""queue";a="#)
                .split(';')
                .next()
                .unwrap()
                .parse()
                .unwrap();
            assert!(n <= 3, "{available:?}");
        }
        // `/v1/solve` counts against the same share.
        let r = post(&app, "/v1/solve", ALPHA, fake("fast")).await;
        assert_eq!(r.status(), 429);
        assert!(header(&r, "ratelimit").starts_with(r#""queue";a=0;"#));
        // Beta is not affected: accepted, with its own share announced.
        let r = post(&app, "/v1/plans", BETA, fake("sleep-50")).await;
        assert_eq!(r.status(), 202);
        assert_eq!(header(&r, "ratelimit"), r#""queue";a=3;r=3"#);
        let beta = r.json::<Value>().await.unwrap()["id"]
            .as_str()
            .unwrap()
            .to_string();
        let done = app.wait_status_with(&beta, BETA, &["succeeded"]).await;
        let at = |v: &Value, k: &str| v[k].as_str().unwrap().to_string();
        let (created, started) = (at(&done, "created_at"), at(&done, "started_at"));
        // On the one worker, beta's job is the next to start after it arrived: no alpha job
        // started in between, though alpha's backlog (3 queued ahead of beta, in arrival
        // order) was still waiting: at least 2 of them start after beta's.
        let mut after = 0;
        for id in &accepted {
            let s = at(
                &app.wait_status_with(id, ALPHA, &["succeeded"]).await,
                "started_at",
            );
            assert!(
                !(created < s && s < started),
                "alpha {s} between beta {created}..{started}"
            );
            after += usize::from(s > started);
        }
        assert!(
            after >= 2,
            "only {after} of alpha's jobs started after beta's"
        );
        // Alpha's slots are free again once its jobs have ended.
        let r = post(&app, "/v1/solve", ALPHA, fake("fast")).await;
        assert_eq!(r.status(), 200);
        assert_eq!(header(&r, "ratelimit"), r#""queue";a=4;r=4"#);
        let _ = std::fs::remove_file(&path);
    })
    .await
}

#[tokio::test]
async fn a_key_at_its_share_still_gets_the_job_of_a_repeated_submission() {
    bounded(async {
        let path = keys_file();
        let p = path.clone();
        // One worker and a queue of 1: a key may hold floor(0.5 · 2) = 1 job.
        let app = spawn_fake(move |a| {
            a.api_keys_file = Some(p);
            a.workers = Some(1);
            a.queue = 1;
            a.key_queue_share = 0.5;
        })
        .await;
        let send = |body: String, key: Option<&'static str>| {
            let mut rq = app.client.post(app.at("/v1/plans")).bearer_auth(ALPHA);
            if let Some(k) = key {
                rq = rq.header("idempotency-key", k);
            }
            let rq = rq.header("content-type", "application/json").body(body);
            async move { rq.send().await.unwrap() }
        };
        // A job that runs until cancelled holds alpha's one slot.
        let r = send(fake("stubborn"), Some("mission-1")).await;
        assert_eq!(r.status(), 202);
        let id = r.json::<Value>().await.unwrap()["id"].clone();
        let code = |r: reqwest::Response| async move {
            let status = r.status().as_u16();
            (status, r.json::<Value>().await.unwrap()["code"].clone())
        };
        // A new submission is refused, with or without an Idempotency-Key of its own.
        for key in [None, Some("mission-2")] {
            let r = send(fake("fast"), key).await;
            assert_eq!(code(r).await, (429, "key_queue_full".into()), "{key:?}");
        }
        // The repeat of the first gets its job, as without the share.
        let r = send(fake("stubborn"), Some("mission-1")).await;
        assert_eq!(r.status(), 202);
        assert_eq!(header(&r, "idempotent-replayed"), "true");
        assert_eq!(r.json::<Value>().await.unwrap()["id"], id);
        // The same key with another body: 422, as without the share.
        let r = send(fake("fast"), Some("mission-1")).await;
        assert_eq!(code(r).await, (422, "idempotency_key_reused".into()));
        // The replay took no slot: a new job is still refused.
        let r = send(fake("fast"), None).await;
        assert_eq!(r.status(), 429);
        let url = app.at(&format!("/v1/plans/{}", id.as_str().unwrap()));
        let r = app.client.delete(url).bearer_auth(ALPHA).send().await;
        assert!(r.unwrap().status().is_success());
        let _ = std::fs::remove_file(&path);
    })
    .await
}

#[tokio::test]
async fn without_keys_there_is_no_key_share_and_no_ratelimit_fields() {
    bounded(async {
        let app = spawn_fake(|a| a.key_queue_share = 0.1).await;
        // Ten jobs of the one anonymous caller, beyond a tenth of 2 + 8.
        for _ in 0..10 {
            let r = app.post_json("/v1/plans", &fake("fast")).await;
            assert_eq!(r.status(), 202);
            assert!(r.headers().get("ratelimit").is_none());
            assert!(r.headers().get("ratelimit-policy").is_none());
        }
    })
    .await
}
