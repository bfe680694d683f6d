//! The Redis store: replicas sharing one queue, jobs and events on a real `redis-server`.
//! In-process replicas with the fake planner for the job mechanics; `uavplan serve` processes
//! with the real planner for `kill -9`, SIGTERM and restarts.

use std::time::{Duration, Instant};

use crate::helpers::redis::{log_lines, submit_to, warnings, RedisServer, Replica};
use crate::helpers::*;
use serde_json::Value;
use uavplan::http::ServeArgs;

/// One worker per replica, a 2 s lease (also the settings of `redis_ha.rs`'s replicas).
pub(crate) fn on(url: &str) -> impl FnOnce(&mut ServeArgs) {
    let url = url.to_string();
    move |a| {
        a.store = url;
        a.workers = Some(1);
        a.queue = 8;
        a.lease_timeout = 2.0;
    }
}

async fn replicas_on(url: &str, n: usize) -> Vec<TestApp> {
    let mut v = Vec::new();
    for _ in 0..n {
        v.push(spawn_fake(on(url)).await);
    }
    v
}

/// `DELETE /v1/plans/{id}` on `app`.
fn finals(events: &[Sse]) -> usize {
    events.iter().filter(|e| e.is_final()).count()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn any_replica_reads_streams_and_resumes_any_job() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        any_replica_reads_streams_and_resumes_any_job_on(&redis.url()).await;
    })
    .await
}

/// [`any_replica_reads_streams_and_resumes_any_job`] on the store at `url` (also on a Cluster: `redis_ha.rs`).
pub(crate) async fn any_replica_reads_streams_and_resumes_any_job_on(url: &str) {
    let r = replicas_on(url, 3).await;
    let id = r[0].submit(&fake("sleep-300")).await;
    let all = r[2].events(&id, None).await.until_final().await;
    let ids: Vec<u64> = all.iter().map(|e| e.id.unwrap()).collect();
    assert_eq!(
        ids,
        (1..=ids.len() as u64).collect::<Vec<_>>(),
        "ids 1, 2, …"
    );
    assert_eq!(all.last().unwrap().event, "succeeded");
    assert_eq!(finals(&all), 1);
    assert!(
        all.len() > 5,
        "progress events crossed replicas: {}",
        all.len()
    );
    // Resume on another replica after event 3: exactly the rest.
    let rest = r[1].events(&id, Some(3)).await.until_final().await;
    assert_eq!(rest, all[3..].to_vec());
    let v = r[1].get_job(&id).await;
    assert_eq!(v["status"], "succeeded", "{v}");
    assert!(v["result"]["flight_time"].is_number());
    // Listed on the third.
    let list: Value = r[2]
        .client
        .get(r[2].at("/v1/plans"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(list["items"][0]["id"], id.as_str(), "{list}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn streams_opened_at_once_on_the_running_replica_reach_the_final_event() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        streams_opened_at_once_on_the_running_replica_reach_the_final_event_on(&redis.url()).await;
    })
    .await
}

/// [`streams_opened_at_once_on_the_running_replica_reach_the_final_event`] on the store at `url` (also on a Cluster: `redis_ha.rs`).
pub(crate) async fn streams_opened_at_once_on_the_running_replica_reach_the_final_event_on(
    url: &str,
) {
    // A stream opened while the same replica takes the job follows the copy it runs (a
    // copy replaced under the stream would leave it waiting forever).
    let a = spawn_fake(on(url)).await;
    for _ in 0..60 {
        let id = a.submit(&fake("fast")).await;
        let ev = tokio::time::timeout(
            Duration::from_secs(5),
            a.events(&id, None).await.until_final(),
        )
        .await
        .expect("the stream reached its final event");
        assert_eq!(ev.last().unwrap().event, "succeeded");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancel_on_one_replica_stops_the_job_on_another() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        a_cancel_on_one_replica_stops_the_job_on_another_on(&redis.url()).await;
    })
    .await
}

/// [`a_cancel_on_one_replica_stops_the_job_on_another`] on the store at `url` (also on a Cluster: `redis_ha.rs`).
pub(crate) async fn a_cancel_on_one_replica_stops_the_job_on_another_on(url: &str) {
    let r = replicas_on(url, 2).await;
    // Two long jobs: one runs on each replica (one worker each).
    let a = r[0].submit(&fake("slow")).await;
    let b = r[0].submit(&fake("slow")).await;
    for id in [&a, &b] {
        r[1].wait_status(id, &["running"]).await;
    }
    for id in [&a, &b] {
        let t0 = Instant::now();
        assert_eq!(r[1].cancel(id).await.status(), 202);
        let v = r[0]
            .wait_status(id, &["cancelled", "failed", "succeeded"])
            .await;
        assert_eq!(v["status"], "cancelled", "{v}");
        assert_eq!(v["failure"]["code"], "cancelled");
        println!(
            "cancel on another replica → cancelled, seen: {:?}",
            t0.elapsed()
        );
    }
    let ev = r[1].events(&a, None).await.until_final().await;
    assert_eq!(finals(&ev), 1);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_queued_job_cancelled_anywhere_never_runs() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        a_queued_job_cancelled_anywhere_never_runs_on(&redis.url()).await;
    })
    .await
}

/// [`a_queued_job_cancelled_anywhere_never_runs`] on the store at `url` (also on a Cluster: `redis_ha.rs`).
pub(crate) async fn a_queued_job_cancelled_anywhere_never_runs_on(url: &str) {
    let r = replicas_on(url, 2).await;
    let busy: Vec<String> = vec![
        r[0].submit(&fake("slow")).await,
        r[0].submit(&fake("slow")).await,
    ];
    // Both workers busy (one per replica) before the third job comes.
    for id in &busy {
        r[1].wait_status(id, &["running"]).await;
    }
    let queued = r[0].submit(&fake("fast")).await;
    assert_eq!(r[1].get_job(&queued).await["status"], "queued");
    assert_eq!(r[1].cancel(&queued).await.status(), 200);
    let v = r[0].wait_status(&queued, &["cancelled", "succeeded"]).await;
    assert_eq!(v["status"], "cancelled");
    assert!(v["started_at"].is_null(), "it never ran: {v}");
    for id in &busy {
        r[0].cancel(id).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idempotency_keys_and_the_queue_limit_hold_across_replicas() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        idempotency_keys_and_the_queue_limit_hold_across_replicas_on(&redis.url()).await;
    })
    .await
}

/// [`idempotency_keys_and_the_queue_limit_hold_across_replicas`] on the store at `url` (also on a Cluster: `redis_ha.rs`).
pub(crate) async fn idempotency_keys_and_the_queue_limit_hold_across_replicas_on(url: &str) {
    let url = url.to_string();
    let tweak = |u: String| {
        move |a: &mut ServeArgs| {
            on(&u)(a);
            a.queue = 1;
        }
    };
    let a = spawn_fake(tweak(url.clone())).await;
    let b = spawn_fake(tweak(url.clone())).await;
    let post = |app: &TestApp, key: &str, body: String| {
        app.client
            .post(app.at("/v1/plans"))
            .header("content-type", "application/json")
            .header("idempotency-key", key)
            .body(body)
            .send()
    };
    let r1 = post(&a, "k1", fake("slow")).await.unwrap();
    assert_eq!(r1.status(), 202);
    let id: Value = r1.json().await.unwrap();
    let r2 = post(&b, "k1", fake("slow")).await.unwrap();
    assert_eq!(r2.status(), 202);
    assert_eq!(r2.headers()["idempotent-replayed"], "true");
    let id2: Value = r2.json().await.unwrap();
    assert_eq!(id["id"], id2["id"]);
    let r3 = post(&b, "k1", fake("fast")).await.unwrap();
    assert_eq!(r3.status(), 422);
    // Capacity: workers (1) + queue (1) of each live replica, over all replicas.
    cluster_of(&a, 2).await;
    let mut more = Vec::new();
    for _ in 0..3 {
        more.push(b.submit(&fake("slow")).await);
    }
    let r4 = a.post_json("/v1/plans", &fake("slow")).await;
    assert_eq!(r4.status(), 429);
    assert!(r4.headers().contains_key("retry-after"));
    a.cancel(id["id"].as_str().unwrap()).await;
    for id in &more {
        b.cancel(id).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn jobs_belong_to_their_key_on_every_replica_and_solve_stays_local() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        let keys = std::env::temp_dir().join(format!("uavplan-redis-keys-{}", std::process::id()));
        std::fs::write(
            &keys,
            "alpha tok-alpha-0123456789\nbeta tok-beta-0123456789\n",
        )
        .unwrap();
        let mut r = Vec::new();
        for _ in 0..2 {
            let (u, k) = (redis.url(), keys.clone());
            r.push(
                spawn_fake(move |a: &mut ServeArgs| {
                    on(&u)(a);
                    a.api_keys_file = Some(k);
                })
                .await,
            );
        }
        let post = r[0]
            .client
            .post(r[0].at("/v1/plans"))
            .bearer_auth("tok-alpha-0123456789")
            .header("content-type", "application/json")
            .body(fake("fast"))
            .send()
            .await
            .unwrap();
        assert_eq!(post.status(), 202);
        let id = post.json::<Value>().await.unwrap()["id"]
            .as_str()
            .unwrap()
            .to_string();
        let get = |tok: &'static str| {
            r[1].client
                .get(r[1].at(&format!("/v1/plans/{id}")))
                .bearer_auth(tok)
                .send()
        };
        assert_eq!(get("tok-alpha-0123456789").await.unwrap().status(), 200);
        assert_eq!(get("tok-beta-0123456789").await.unwrap().status(), 404);
        // `/v1/solve` is solved by the replica that receives it, never queued in Redis.
        let queued_before = redis.string(&["GET", "{uavplan}:seq"]);
        let solve = r[1]
            .client
            .post(r[1].at("/v1/solve"))
            .bearer_auth("tok-beta-0123456789")
            .header("content-type", "application/json")
            .body(fake("fast"))
            .send()
            .await
            .unwrap();
        assert_eq!(solve.status(), 200);
        assert_eq!(redis.string(&["GET", "{uavplan}:seq"]), queued_before);
        let _ = std::fs::remove_file(&keys);
    })
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_running_while_redis_restarts_still_ends_once() {
    bounded(async {
        let Some(mut redis) = RedisServer::start(true) else {
            return;
        };
        let a = spawn_fake(on(&redis.url())).await;
        let id = a.submit(&fake("sleep-1500")).await;
        a.wait_status(&id, &["running"]).await;
        redis.stop();
        tokio::time::sleep(Duration::from_millis(700)).await;
        redis.restart();
        let v = a
            .wait_status(&id, &["succeeded", "failed", "cancelled"])
            .await;
        assert_eq!(v["status"], "succeeded", "{v}");
        let b = spawn_fake(on(&redis.url())).await;
        let ev = b.events(&id, None).await.until_final().await;
        assert_eq!(finals(&ev), 1);
        assert_eq!(ev.last().unwrap().event, "succeeded");
    })
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn redis_down_answers_503_and_recovers_by_itself() {
    bounded(async {
        let Some(mut redis) = RedisServer::start(true) else {
            return;
        };
        let a = spawn_fake(on(&redis.url())).await;
        let before = a.submit(&fake("fast")).await;
        a.wait_status(&before, &["succeeded"]).await;
        redis.stop();
        let r = a.client.get(a.at("/readyz")).send().await.unwrap();
        assert_eq!(r.status(), 503);
        let r = a.post_json("/v1/plans", &fake("fast")).await;
        assert_eq!(r.status(), 503);
        assert!(r.headers().contains_key("retry-after"));
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["error"]["code"], "store_unavailable", "{v}");
        let r = a
            .client
            .get(a.at("/v1/plans/0123456789abcdef0123456789abcdef"))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 503);
        redis.restart();
        let t0 = Instant::now();
        loop {
            let r = a.client.get(a.at("/readyz")).send().await.unwrap();
            if r.status() == 200 {
                break;
            }
            assert!(t0.elapsed() < Duration::from_secs(15), "not ready again");
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        let after = a.submit(&fake("fast")).await;
        assert_eq!(
            a.wait_status(&after, &["succeeded"]).await["status"],
            "succeeded"
        );
        // The job accepted before the outage is still there (AOF).
        let b = spawn_fake(on(&redis.url())).await;
        assert_eq!(b.get_job(&before).await["status"], "succeeded");
    })
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn retention_bounds_what_redis_holds() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        let url = redis.url();
        let a = spawn_fake(move |s: &mut ServeArgs| {
            on(&url)(s);
            s.keep_jobs = 20;
        })
        .await;
        let mut last = String::new();
        for _ in 0..200 {
            last = a.submit(&fake("fast")).await;
            a.wait_status(&last, &["succeeded"]).await;
        }
        // Per job: its hash and its event stream; plus a few shared keys.
        let keys = redis.int(&["DBSIZE"]);
        assert!(keys <= 2 * 20 + 8, "{keys} keys for 20 kept jobs");
        assert_eq!(redis.int(&["ZCARD", "{uavplan}:finished"]), 20);
        assert_eq!(redis.int(&["XLEN", "{uavplan}:queue"]), 0);
        assert_eq!(a.get_job(&last).await["status"], "succeeded");
    })
    .await
}

/// A real job of about a second on one worker (ex4, `global` with many candidates).
/// A real job of about a second: a row of 50 small ellipsoids along a 64-unit leg (no exact
/// bound with ellipsoids, so `global` runs the paper's strategies over all of them too).
fn long_real_job() -> String {
    let obstacles: Vec<Value> = (0..50)
        .map(|i| {
            let (y, z) = (
                if i % 2 == 1 { 0.6 } else { -0.6 },
                if i % 3 == 0 { -0.4 } else { 0.4 },
            );
            serde_json::json!({
                "type": "ellipsoid",
                "center": [2.0 + 1.2 * f64::from(i), y, z],
                "semi_axes": [0.5, 0.5, 0.5],
            })
        })
        .collect();
    serde_json::json!({
        "name": "long", "start": [0, 0, 0], "goal": [64, 0, 0], "speed": 1,
        "obstacles": obstacles, "solver": {"strategy": "global", "tolerance": 1e-10},
    })
    .to_string()
}

async fn wait_at(url: &str, id: &str, statuses: &[&str], within: Duration) -> Value {
    let t0 = Instant::now();
    loop {
        if let Ok(r) = reqwest::get(format!("{url}/v1/plans/{id}")).await {
            if let Ok(v) = r.json::<Value>().await {
                if statuses.contains(&v["status"].as_str().unwrap_or("")) {
                    return v;
                }
            }
        }
        assert!(
            t0.elapsed() < within,
            "{id} not {statuses:?} within {within:?}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

async fn sse_all(url: &str, id: &str) -> Vec<(u64, String)> {
    let text = reqwest::Client::new()
        .get(format!("{url}/v1/plans/{id}/events"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    text.split("\n\n")
        .filter_map(|b| {
            let id = b
                .lines()
                .find_map(|l| l.strip_prefix("id: "))?
                .parse()
                .ok()?;
            let ev = b
                .lines()
                .find_map(|l| l.strip_prefix("event: "))?
                .to_string();
            Some((id, ev))
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_killed_replicas_job_is_run_by_another_with_one_final_event() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        let mut a = Replica::start(&redis.url(), &["--lease-timeout", "1"]);
        let t0 = Instant::now();
        let id = submit_to(&a.url, &long_real_job()).await;
        wait_at(&a.url, &id, &["running"], Duration::from_secs(10)).await;
        println!("running after {:?}", t0.elapsed());
        // Killed before the second replica starts: the run on A cannot finish first.
        a.kill();
        let log = redis.dir().join("b.log");
        let b = Replica::start_logged(&redis.url(), &["--lease-timeout", "1"], &log);
        let v = wait_at(
            &b.url,
            &id,
            &["succeeded", "failed", "cancelled"],
            Duration::from_secs(40),
        )
        .await;
        assert_eq!(v["status"], "succeeded", "{v}");
        println!("succeeded on the other replica after {:?}", t0.elapsed());
        // Two claims; A's `started` is in the stream only if A flushed it before dying.
        let attempts = redis.string(&["HGET", &format!("{{uavplan}}:job:{id}"), "attempts"]);
        assert_eq!(attempts.as_deref(), Some("2"));
        let ev = sse_all(&b.url, &id).await;
        let kinds: Vec<&str> = ev.iter().map(|(_, k)| k.as_str()).collect();
        let started = kinds.iter().filter(|k| **k == "started").count();
        assert!((1..=2).contains(&started), "{kinds:?}");
        assert_eq!(
            kinds
                .iter()
                .filter(|k| matches!(**k, "succeeded" | "failed" | "cancelled"))
                .count(),
            1
        );
        let ids: Vec<u64> = ev.iter().map(|(i, _)| *i).collect();
        assert_eq!(ids, (1..=ids.len() as u64).collect::<Vec<_>>());
        // The rerun says so.
        let attempts = started_attempts(&b.url, &id).await;
        assert_eq!(attempts.last(), Some(&2), "{attempts:?}");
        // And its replica logs it at WARN, with the reason and the replica it follows.
        let reruns = warnings(&log, "running the job again");
        assert_eq!(reruns.len(), 1, "{:?}", log_lines(&log));
        assert_eq!(reruns[0]["job_id"], id.as_str());
        assert_eq!(reruns[0]["attempt"], 2);
        assert!(
            reruns[0]["message"]
                .as_str()
                .is_some_and(|m| m.contains("without a final status")),
            "{}",
            reruns[0]
        );
        assert_ne!(reruns[0]["previous_replica"], "");
    })
    .await
}

/// The `attempt` of each `started` event of `id`.
async fn started_attempts(url: &str, id: &str) -> Vec<u64> {
    let text = reqwest::get(format!("{url}/v1/plans/{id}/events"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    text.split("\n\n")
        .filter(|b| b.lines().any(|l| l == "event: started"))
        .filter_map(|b| b.lines().find_map(|l| l.strip_prefix("data: ")))
        .filter_map(|d| serde_json::from_str::<Value>(d).ok()?["attempt"].as_u64())
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_whose_replicas_keep_dying_fails_worker_lost() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        let flags = ["--lease-timeout", "1", "--max-attempts", "1"];
        let mut a = Replica::start(&redis.url(), &flags);
        let id = submit_to(&a.url, &long_real_job()).await;
        wait_at(&a.url, &id, &["running"], Duration::from_secs(10)).await;
        a.kill();
        let b = Replica::start(&redis.url(), &flags);
        let v = wait_at(
            &b.url,
            &id,
            &["succeeded", "failed", "cancelled"],
            Duration::from_secs(20),
        )
        .await;
        assert_eq!(v["status"], "failed", "{v}");
        assert_eq!(v["failure"]["code"], "worker_lost", "{v}");
    })
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_leaves_queued_jobs_to_the_other_replicas() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        let mut a = Replica::start(&redis.url(), &["--shutdown-grace", "0.2"]);
        let mut ids = Vec::new();
        for _ in 0..3 {
            ids.push(submit_to(&a.url, &long_real_job()).await);
        }
        wait_at(&a.url, &ids[0], &["running"], Duration::from_secs(10)).await;
        // A's copy runs before its `started` reaches Redis (events are written in batches):
        // wait for Redis, or the hand-back rightly shows no run of A's.
        let key = format!("{{uavplan}}:job:{}", ids[0]);
        let deadline = std::time::Instant::now() + Duration::from_secs(10);
        while redis.string(&["HGET", &key, "status"]).as_deref() != Some("running") {
            assert!(
                std::time::Instant::now() < deadline,
                "`started` never reached Redis"
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        assert!(
            a.terminate(Duration::from_secs(10)),
            "SIGTERM did not stop the replica"
        );
        let b = Replica::start(&redis.url(), &["--shutdown-grace", "1"]);
        for id in &ids {
            let v = wait_at(
                &b.url,
                id,
                &["succeeded", "failed", "cancelled"],
                Duration::from_secs(40),
            )
            .await;
            assert_eq!(v["status"], "succeeded", "{v}");
        }
        let kinds: Vec<String> = sse_all(&b.url, &ids[0])
            .await
            .into_iter()
            .map(|(_, k)| k)
            .collect();
        let handed: Vec<&str> = kinds
            .iter()
            .map(String::as_str)
            .filter(|k| *k != "progress")
            .collect();
        assert_eq!(
            handed,
            ["queued", "started", "queued", "started", "succeeded"]
        );
    })
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_aof_a_restart_of_redis_and_every_replica_loses_no_job() {
    bounded(async {
        let Some(mut redis) = RedisServer::start(true) else {
            return;
        };
        let mut a = Replica::start(&redis.url(), &["--lease-timeout", "1"]);
        let mut ids = Vec::new();
        for _ in 0..4 {
            ids.push(submit_to(&a.url, &long_real_job()).await);
        }
        a.kill();
        redis.restart();
        let b = Replica::start(&redis.url(), &["--lease-timeout", "1"]);
        for id in &ids {
            let v = wait_at(
                &b.url,
                id,
                &["succeeded", "failed", "cancelled"],
                Duration::from_secs(40),
            )
            .await;
            assert_eq!(v["status"], "succeeded", "{v}");
        }
    })
    .await
}

/// How the stall tests stop Redis.
#[derive(Clone, Copy, Debug)]
enum Stall {
    /// `DEBUG SLEEP <s>`: the server blocks.
    DebugSleep(u64),
    /// `CLIENT PAUSE <ms>`: every client's commands wait.
    ClientPause(u64),
    /// SIGSTOP, then SIGCONT after this many seconds.
    Sigstop(u64),
}

impl Stall {
    fn length(self) -> Duration {
        match self {
            Self::DebugSleep(s) | Self::Sigstop(s) => Duration::from_secs(s),
            Self::ClientPause(ms) => Duration::from_millis(ms),
        }
    }

    /// Stall `redis`; returns once the stall is over.
    async fn run(self, redis: &RedisServer) {
        match self {
            Self::DebugSleep(s) => {
                let h = redis.stall(&["DEBUG", "SLEEP", &s.to_string()]);
                tokio::task::spawn_blocking(move || h.join().unwrap())
                    .await
                    .unwrap();
            }
            Self::ClientPause(ms) => {
                let h = redis.stall(&["CLIENT", "PAUSE", &ms.to_string()]);
                let r = tokio::task::spawn_blocking(move || h.join().unwrap())
                    .await
                    .unwrap();
                assert_eq!(r.as_deref().map(str::trim), Some("+OK"));
                tokio::time::sleep(self.length()).await;
            }
            Self::Sigstop(s) => {
                redis.freeze(true);
                tokio::time::sleep(Duration::from_secs(s)).await;
                redis.freeze(false);
            }
        }
    }
}

/// Replicas for the stall tests: one worker each, a lease longer than the stall (a lease
/// shorter than a stall rightly lapses).
fn stall_proof(url: &str) -> impl FnOnce(&mut ServeArgs) {
    let url = url.to_string();
    move |a| {
        on(&url)(a);
        a.lease_timeout = 10.0;
    }
}

/// Wait until Redis has the `started` event of `id` (events reach it in batches).
async fn started_in_redis(redis: &RedisServer, id: &str) {
    let key = format!("{{uavplan}}:job:{id}");
    let t0 = Instant::now();
    while redis.string(&["HGET", &key, "status"]).as_deref() != Some("running") {
        assert!(t0.elapsed() < Duration::from_secs(10), "{id} never ran");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Two jobs running on two replicas while Redis stalls: each finishes once, on its first
/// run, with contiguous events; a third replica follows them through Redis.
async fn a_stall_costs_no_run(stall: Stall) {
    let Some(redis) = RedisServer::start(false) else {
        return;
    };
    let r = [
        spawn_fake(stall_proof(&redis.url())).await,
        spawn_fake(stall_proof(&redis.url())).await,
    ];
    // Longer than the stall: they run through it and end after it.
    let job = fake(&format!(
        "sleep-{}",
        (stall.length() + Duration::from_millis(2500)).as_millis()
    ));
    let ids = [r[0].submit(&job).await, r[1].submit(&job).await];
    for id in &ids {
        started_in_redis(&redis, id).await;
    }
    // Follow both from a replica that runs neither (its copies come from Redis).
    let watcher = spawn_fake(stall_proof(&redis.url())).await;
    let mut follows = Vec::new();
    for id in &ids {
        let mut sse = watcher.events(id, None).await;
        follows.push(tokio::spawn(async move {
            let (mut events, mut widest) = (Vec::new(), Duration::ZERO);
            let mut last = Instant::now();
            while let Some(e) = sse.next().await {
                widest = widest.max(last.elapsed());
                last = Instant::now();
                let end = e.is_final();
                events.push(e);
                if end {
                    break;
                }
            }
            (events, widest)
        }));
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    let t0 = Instant::now();
    stall.run(&redis).await;
    println!("{stall:?}: Redis answered again after {:?}", t0.elapsed());
    for (id, follow) in ids.iter().zip(follows) {
        let v = r[0]
            .wait_status(id, &["succeeded", "failed", "cancelled"])
            .await;
        assert_eq!(v["status"], "succeeded", "{v}");
        let (seen, widest) = follow.await.unwrap();
        println!("{stall:?}: {id}: widest gap between events seen elsewhere {widest:?}");
        assert_eq!(seen.last().map(|e| e.event.as_str()), Some("succeeded"));
        // The whole stream, as Redis holds it.
        let all = watcher.events(id, None).await.until_final().await;
        assert_eq!(all, seen, "the follower saw the stream as stored");
        let ids: Vec<u64> = all.iter().map(|e| e.id.unwrap()).collect();
        assert_eq!(
            ids,
            (1..=ids.len() as u64).collect::<Vec<_>>(),
            "contiguous"
        );
        let started: Vec<&Sse> = all.iter().filter(|e| e.event == "started").collect();
        assert_eq!(started.len(), 1, "one run: {:?}", started);
        assert_eq!(started[0].json()["attempt"], 1);
        assert_eq!(finals(&all), 1);
        let attempts = redis.string(&["HGET", &format!("{{uavplan}}:job:{id}"), "attempts"]);
        assert_eq!(attempts.as_deref(), Some("1"), "claimed once");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn debug_sleep_of_redis_costs_no_run() {
    bounded(a_stall_costs_no_run(Stall::DebugSleep(3))).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn client_pause_of_redis_costs_no_run() {
    bounded(a_stall_costs_no_run(Stall::ClientPause(5000))).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigstop_of_redis_costs_no_run() {
    bounded(a_stall_costs_no_run(Stall::Sigstop(3))).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_submit_under_client_pause_is_202_and_stored_or_503_and_not() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        let a = spawn_fake(on(&redis.url())).await;
        let pause = redis.stall(&["CLIENT", "PAUSE", "5000"]);
        let paused = tokio::task::spawn_blocking(move || pause.join().unwrap());
        assert_eq!(paused.await.unwrap().as_deref().map(str::trim), Some("+OK"));
        // Submissions at 0.2 s, 1.7 s and 3.2 s into the pause: each outlives the client's
        // response timeout (2 s) before Redis runs it.
        let mut posts = Vec::new();
        for i in 0..3u64 {
            let (client, at) = (a.client.clone(), a.at("/v1/plans"));
            posts.push(tokio::spawn(async move {
                tokio::time::sleep(Duration::from_millis(200 + 1500 * i)).await;
                client
                    .post(at)
                    .header("content-type", "application/json")
                    .body(fake("fast"))
                    .send()
                    .await
                    .unwrap()
            }));
        }
        let mut accepted = Vec::new();
        for p in posts {
            let r = p.await.unwrap();
            let status = r.status().as_u16();
            let v: Value = r.json().await.unwrap();
            match status {
                202 => accepted.push(v["id"].as_str().unwrap().to_string()),
                503 => assert_eq!(v["error"]["code"], "store_unavailable", "{v}"),
                other => panic!("{other}: {v}"),
            }
        }
        println!("under CLIENT PAUSE 5000: {} of 3 accepted", accepted.len());
        for id in &accepted {
            let v = a
                .wait_status(id, &["succeeded", "failed", "cancelled"])
                .await;
            assert_eq!(v["status"], "succeeded", "{v}");
            let ev = a.events(id, None).await.until_final().await;
            assert_eq!(ev.iter().filter(|e| e.event == "started").count(), 1);
        }
        // Every stored job was answered 202: nothing extra in Redis or in the listing.
        assert_eq!(
            redis.int(&["ZCARD", "{uavplan}:owner:-"]),
            accepted.len() as i64
        );
        let list: Value = a
            .client
            .get(a.at("/v1/plans"))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        let listed = list["items"].as_array().unwrap().len();
        assert_eq!(listed, accepted.len(), "{list}");
    })
    .await
}

/// `/readyz` of `app` (with a shared store, the cluster's queue).
async fn readyz(app: &TestApp) -> Value {
    app.client
        .get(app.at("/readyz"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap()
}

/// Wait until `app` sees `n` live replicas' workers.
async fn cluster_of(app: &TestApp, n: u64) {
    let t0 = Instant::now();
    while readyz(app).await["cluster_workers"] != n {
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "{}",
            readyz(app).await
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_queue_limit_is_the_sum_over_the_live_replicas() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        let url = redis.url();
        let mut r = Vec::new();
        for _ in 0..2 {
            let u = url.clone();
            r.push(
                spawn_fake(move |a: &mut ServeArgs| {
                    on(&u)(a);
                    a.queue = 1;
                })
                .await,
            );
        }
        cluster_of(&r[0], 2).await;
        // 2 replicas × (1 worker + 1 queued): 4 jobs, all sent to one replica.
        let mut ids = Vec::new();
        for _ in 0..4 {
            ids.push(r[0].submit(&fake("slow")).await);
        }
        let full = r[0].post_json("/v1/plans", &fake("slow")).await;
        assert_eq!(full.status(), 429);
        // Both workers run at once; the other two wait in the shared queue.
        let t0 = Instant::now();
        loop {
            let mut running = 0;
            for id in &ids {
                running += usize::from(r[1].get_job(id).await["status"] == "running");
            }
            if running == 2 {
                break;
            }
            assert!(t0.elapsed() < Duration::from_secs(10), "{running} running");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        for app in &r {
            let v = readyz(app).await;
            assert_eq!(v["queue_depth"], 2, "{v}");
            assert_eq!(v["queue_capacity"], 2, "{v}");
            assert!(app.metrics().await.contains("uavplan_queue_depth 2"));
        }
        for id in &ids {
            r[1].cancel(id).await;
        }
    })
    .await
}

/// Quick jobs on two replicas with a 1 s lease: renewals every third of a second, sent for
/// every run the replica holds at that moment, while its runs end every few milliseconds. A
/// renewal that reaches Redis after its run's final status is no lost lease: no WARN.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn renewals_racing_the_final_status_warn_of_no_lost_lease() {
    crate::helpers::logs::capture();
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        let url = redis.url();
        let replica = || {
            let url = url.clone();
            move |s: &mut ServeArgs| {
                on(&url)(s);
                s.workers = Some(2);
                s.lease_timeout = 1.0;
            }
        };
        let r = [spawn_fake(replica()).await, spawn_fake(replica()).await];
        // 8 clients, half on each replica, each submitting and waiting in turn.
        let clients = (0..8).map(|c| {
            let app = &r[c % 2];
            async move {
                let mut ids = Vec::new();
                let t0 = Instant::now();
                while t0.elapsed() < Duration::from_secs(4) {
                    let id = app.submit(&fake("fast")).await;
                    app.wait_status(&id, &["succeeded"]).await;
                    ids.push(id);
                }
                ids
            }
        });
        let ids = futures_util::future::join_all(clients).await.concat();
        println!("{} jobs", ids.len());
        // Renewals of the last runs are answered within a tick.
        tokio::time::sleep(Duration::from_millis(500)).await;
        let ours = |prefix: &str| -> Vec<String> {
            crate::helpers::logs::lines_starting(prefix)
                .into_iter()
                .filter_map(|l| l.field("job_id").filter(|j| ids.contains(j)))
                .collect()
        };
        assert_eq!(
            ours("lease lost"),
            Vec::<String>::new(),
            "of {} jobs",
            ids.len()
        );
        assert_eq!(
            ours("the job ended on another replica"),
            Vec::<String>::new()
        );
        assert_eq!(ours("final status not written"), Vec::<String>::new());
    })
    .await
}

/// Entries of the `finished` and anonymous owner sorted sets whose job hash is gone.
const STALE_ENTRIES: &str = "local n = 0
for _, m in ipairs(redis.call('ZRANGE', '{uavplan}:finished', 0, -1)) do
  if redis.call('EXISTS', '{uavplan}:job:' .. string.match(m, '^[^|]+')) == 0 then n = n + 1 end
end
for _, id in ipairs(redis.call('ZRANGE', '{uavplan}:owner:-', 0, -1)) do
  if redis.call('EXISTS', '{uavplan}:job:' .. id) == 0 then n = n + 1 end
end
return n";

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn retention_clears_the_sorted_sets_with_the_keys() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        let url = redis.url();
        let a = spawn_fake(move |s: &mut ServeArgs| {
            on(&url)(s);
            s.keep_secs = 1.0;
        })
        .await;
        for _ in 0..5 {
            let id = a.submit(&fake("fast")).await;
            a.wait_status(&id, &["succeeded"]).await;
        }
        assert_eq!(redis.int(&["ZCARD", "{uavplan}:owner:-"]), 5);
        // Jobs are kept 1 s; the sweep runs every third of the lease (2 s). At no time does a
        // sorted set name a job whose hash is gone (read in one script: atomically).
        let t0 = Instant::now();
        while redis.int(&["ZCARD", "{uavplan}:finished"])
            + redis.int(&["ZCARD", "{uavplan}:owner:-"])
            > 0
        {
            assert_eq!(redis.int(&["EVAL", STALE_ENTRIES, "0"]), 0, "stale entries");
            assert!(
                t0.elapsed() < Duration::from_secs(10),
                "finished: {}, owner: {}",
                redis.int(&["ZCARD", "{uavplan}:finished"]),
                redis.int(&["ZCARD", "{uavplan}:owner:-"])
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        // Left: the queue, the counters and the live replicas, no job.
        let keys = redis.int(&["DBSIZE"]);
        assert!(keys <= 6, "{keys} keys");
    })
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wrong_password_stops_the_start_with_a_clear_error() {
    bounded(async {
        let Some(redis) = RedisServer::start(false) else {
            return;
        };
        assert_eq!(
            redis
                .cmd(&["CONFIG", "SET", "requirepass", "s3cret-0123"])
                .as_deref(),
            Some("+OK")
        );
        let port = crate::helpers::redis::free_port();
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_uavplan"))
            .args(["serve", "--addr", &format!("127.0.0.1:{port}")])
            .args([
                "--store",
                &format!("redis://:wrong@127.0.0.1:{}", redis.port),
            ])
            .args(["--workers", "1", "--web-dir", "/nonexistent"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break Some(s);
            }
            if t0.elapsed() > Duration::from_secs(10) {
                let _ = child.kill();
                let _ = child.wait();
                break None;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        };
        let mut stderr = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
        assert!(
            status.is_some_and(|s| !s.success()),
            "still running, or exit 0: {stderr}"
        );
        assert!(
            stderr.contains("refused this replica's credentials"),
            "{stderr}"
        );
        assert!(
            !stderr.contains("wrong@"),
            "the password is not logged: {stderr}"
        );
    })
    .await
}
