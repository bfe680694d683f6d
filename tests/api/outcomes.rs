//! Job outcomes mean what they say: after a 202 cancel the job ends `cancelled`, an expired time
//! limit ends `failed` / `timeout`, shutdown and a `/v1/solve` client gone end `cancelled`; a
//! route found before the stop comes as `best_so_far`, never as a success. The real planner is
//! paused at a known phase of its search (see [`crate::helpers::gated_planner`]) while the
//! test cancels.

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use crate::helpers::*;
use serde_json::Value;

/// The final SSE event and the job view of a finished job; checks they agree and that a
/// job that did not succeed has no `result` in its view.
async fn final_state(app: &TestApp, id: &str) -> (Value, Value) {
    let evs = app.events(id, None).await.until_final().await;
    let fin = evs.last().unwrap().json();
    let job = app.get_job(id).await;
    assert_eq!(fin["status"], job["status"]);
    assert_eq!(fin["failure"], job["failure"]);
    if job["status"] != "succeeded" {
        assert!(job.get("result").is_none(), "{job}");
        if let Some(r) = fin.get("result") {
            assert_eq!(r["status"], "failed", "a stopped search is never a success");
            assert!(r["trajectory"].as_array().unwrap().is_empty());
            assert!(r["flight_time"].is_null());
            assert_eq!(r.get("best_so_far"), job.get("best_so_far"));
        }
    }
    (fin, job)
}

/// Cancel a job paused at its gate: 202, then `cancelled`, code `cancelled`, reason naming
/// the client.
async fn cancel_at_gate(app: &TestApp, gate: &Gate, body: &str) -> (Value, Value) {
    let id = app.submit(body).await;
    gate.wait_paused(1).await;
    assert_eq!(app.get_job(&id).await["status"], "running");
    assert_eq!(app.cancel(&id).await.status(), 202);
    let (fin, job) = final_state(app, &id).await;
    assert_eq!(job["status"], "cancelled", "{job}");
    assert_eq!(job["failure"]["code"], "cancelled");
    assert!(job["failure"]["reason"]
        .as_str()
        .unwrap()
        .contains("client (DELETE)"));
    (fin, job)
}

#[tokio::test]
async fn global_cancelled_after_a_route_was_found_is_cancelled_with_best_so_far() {
    bounded(async {
        let (planner, gate) = gated_planner(refining);
        let app = spawn_app_with(|_| {}, planner).await;
        let (fin, job) = cancel_at_gate(&app, &gate, &ex1_with(r#""strategy":"global""#)).await;
        let lb = fin["result"]["lower_bound"].as_f64();
        assert!(lb.is_some(), "2D: a lower bound");
        check_best_so_far(&job["best_so_far"], 4, lb);
        assert!(job["failure"]["reason"]
            .as_str()
            .unwrap()
            .contains("best_so_far"));
        let m = app.metrics().await;
        assert!(
            m.contains("uavplan_jobs_finished_total{outcome=\"cancelled\",code=\"cancelled\"} 1"),
            "{m}"
        );
        assert!(!m.contains("outcome=\"succeeded\",code=\"\"} 1"), "{m}");
    })
    .await
}

#[tokio::test]
async fn sequential_cancelled_while_running_is_cancelled_without_a_route() {
    bounded(async {
        let (planner, gate) = gated_planner(first_report);
        let app = spawn_app_with(|_| {}, planner).await;
        let (_, job) = cancel_at_gate(&app, &gate, &ex1_with(r#""strategy":"sequential""#)).await;
        assert!(job.get("best_so_far").is_none(), "{job}");
    })
    .await
}

#[tokio::test]
async fn sequential_cancelled_in_post_processing_is_cancelled_with_best_so_far() {
    bounded(async {
        let (planner, gate) = gated_planner(refining);
        let app = spawn_app_with(|_| {}, planner).await;
        let body = ex1_with(r#""strategy":"sequential","k_refinement":true"#);
        let (fin, job) = cancel_at_gate(&app, &gate, &body).await;
        check_best_so_far(
            &job["best_so_far"],
            4,
            fin["result"]["lower_bound"].as_f64(),
        );
    })
    .await
}

#[tokio::test]
async fn simultaneous_cancelled_while_running_is_cancelled() {
    bounded(async {
        let (planner, gate) = gated_planner(first_report);
        let app = spawn_app_with(|_| {}, planner).await;
        let body = ex1_with(r#""strategy":"simultaneous""#);
        let (_, job) = cancel_at_gate(&app, &gate, &body).await;
        assert!(job.get("best_so_far").is_none(), "{job}");
    })
    .await
}

#[tokio::test]
async fn a_queued_real_job_cancelled_is_cancelled_and_never_runs() {
    bounded(async {
        let (planner, gate) = gated_planner(first_report);
        let app = spawn_app_with(|a| a.workers = Some(1), planner).await;
        let blocker = app.submit(&ex1_with(r#""strategy":"sequential""#)).await;
        gate.wait_paused(1).await;
        let queued = app.submit(&ex1_with(r#""strategy":"global""#)).await;
        let r = app.cancel(&queued).await;
        assert_eq!(r.status(), 200);
        let (fin, job) = final_state(&app, &queued).await;
        assert_eq!(job["status"], "cancelled");
        assert!(job["started_at"].is_null(), "never ran");
        assert!(fin.get("result").is_none());
        assert_eq!(app.cancel(&blocker).await.status(), 202);
        app.wait_status(&blocker, &["cancelled"]).await;
    })
    .await
}

#[tokio::test]
async fn a_time_limit_expiring_inside_global_is_a_timeout_with_best_so_far() {
    bounded(async {
        // The gate waits for the watchdog, which raises the flag at the time limit.
        let (planner, gate) = gated_planner(refining);
        let app = spawn_app_with(|_| {}, planner).await;
        let id = app
            .submit(&ex1_with(r#""strategy":"global","time_limit_s":0.3"#))
            .await;
        gate.wait_paused(1).await;
        let (fin, job) = final_state(&app, &id).await;
        assert_eq!(job["status"], "failed", "{job}");
        assert_eq!(job["failure"]["code"], "timeout");
        assert!(job["failure"]["reason"]
            .as_str()
            .unwrap()
            .starts_with("timeout"));
        check_best_so_far(
            &job["best_so_far"],
            4,
            fin["result"]["lower_bound"].as_f64(),
        );
    })
    .await
}

#[tokio::test]
async fn shutdown_cancels_running_jobs_with_best_so_far_never_succeeded() {
    bounded(async {
        let (planner, gate) = gated_planner(refining);
        let app = spawn_app_with(
            |a| {
                a.workers = Some(2);
                a.shutdown_grace = 0.2;
            },
            planner,
        )
        .await;
        let id = app.submit(&ex1_with(r#""strategy":"global""#)).await;
        // A /v1/solve job at the gate too: its client gets the cancelled result.
        let solve = {
            let c = app.client.clone();
            let url = app.at("/v1/solve");
            let body = ex1_with(r#""strategy":"sequential","k_refinement":true"#);
            tokio::spawn(async move {
                c.post(url)
                    .header("content-type", "application/json")
                    .body(body)
                    .send()
                    .await
                    .unwrap()
            })
        };
        gate.wait_paused(2).await;
        let mut sse = app.events(&id, None).await;
        app.server.shutdown_handle().trigger();
        let fin = sse.until_final().await.pop().unwrap();
        assert_eq!(fin.event, "cancelled");
        let fin = fin.json();
        assert_eq!(fin["failure"]["code"], "cancelled");
        assert!(fin["failure"]["reason"]
            .as_str()
            .unwrap()
            .contains("shut down"));
        let r = solve.await.unwrap();
        assert_eq!(r.status(), 200);
        assert_eq!(r.headers()["x-plan-status"], "cancelled");
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["status"], "failed");
        assert_eq!(v["failure"]["code"], "cancelled");
        check_best_so_far(&v["best_so_far"], 4, v["lower_bound"].as_f64());
        check_best_so_far(
            &fin["result"]["best_so_far"],
            4,
            fin["result"]["lower_bound"].as_f64(),
        );
        let store = app.server.state.store.local().clone();
        app.server.wait().await;
        assert_eq!(store.get(&id).unwrap().status().as_str(), "cancelled");
    })
    .await
}

#[tokio::test]
async fn a_solve_client_gone_during_global_is_cancelled_with_best_so_far() {
    bounded(async {
        let (planner, gate) = gated_planner(refining);
        let app = spawn_app_with(|_| {}, planner).await;
        let req = {
            let c = app.client.clone();
            let url = app.at("/v1/solve");
            let body = ex1_with(r#""strategy":"global""#);
            tokio::spawn(async move {
                let _ = c
                    .post(url)
                    .header("content-type", "application/json")
                    .body(body)
                    .send()
                    .await;
            })
        };
        gate.wait_paused(1).await;
        let job = app
            .server
            .state
            .store
            .local()
            .active()
            .pop()
            .expect("the solve job");
        req.abort(); // the client goes away: its connection closes
        let t0 = Instant::now();
        while !job.status().is_final() {
            assert!(t0.elapsed() < Duration::from_secs(10), "not cancelled");
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        let v = app.get_job(&job.id).await;
        assert_eq!(v["status"], "cancelled", "{v}");
        assert!(v["failure"]["reason"]
            .as_str()
            .unwrap()
            .contains("disconnected"));
        check_best_so_far(&v["best_so_far"], 4, None);
    })
    .await
}

#[tokio::test]
async fn a_planner_that_returns_success_after_a_cancel_still_ends_cancelled() {
    bounded(async {
        // The job layer decides: whatever the planner returns once the flag is up.
        let app = spawn_fake(|_| {}).await;
        let id = app.submit(&fake("stubborn")).await;
        app.wait_status(&id, &["running"]).await;
        assert_eq!(app.cancel(&id).await.status(), 202);
        let (fin, job) = final_state(&app, &id).await;
        assert_eq!(job["status"], "cancelled");
        assert_eq!(fin["result"]["status"], "failed");
        // The fake's route (serde_json's default float parsing may differ in the last bit).
        let ft = job["best_so_far"]["flight_time"].as_f64().unwrap();
        assert!((ft - 200f64.sqrt()).abs() < 1e-12, "{ft}");
        // Same with the time limit: failed / timeout.
        let id = app.submit(&fake_limited("stubborn", 0.2)).await;
        let (_, job) = final_state(&app, &id).await;
        assert_eq!(job["status"], "failed");
        assert_eq!(job["failure"]["code"], "timeout");
        assert!(job["best_so_far"].is_object());
    })
    .await
}

#[test]
fn plan_stopped_during_refinement_is_failed_with_best_so_far() {
    // The library itself: a cancel flag raised once a route exists gives a failed result.
    let sc = uavplan::scenario::Scenario::from_json(&ex1_with(r#""strategy":"global""#)).unwrap();
    let cancel = AtomicBool::new(false);
    let mut report = |p: &uavplan::planner::Progress| {
        if refining(p) {
            cancel.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    };
    let r = uavplan::planner::plan(&sc, &mut report, &cancel).unwrap();
    assert_eq!(r.status, uavplan::planner::PlanStatus::Failed);
    assert_eq!(
        r.failure.as_ref().unwrap().code,
        uavplan::planner::FailureCode::Cancelled
    );
    assert!(r.trajectory.is_empty() && r.flight_time.is_none() && r.alternatives.is_none());
    let b = serde_json::to_value(r.best_so_far.as_ref().expect("best_so_far")).unwrap();
    check_best_so_far(&b, 4, r.lower_bound);
    // Uncancelled, the same search succeeds and is at least as fast.
    let full = uavplan::planner::plan(&sc, &mut |_| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(full.status, uavplan::planner::PlanStatus::Succeeded);
    assert!(full.best_so_far.is_none());
    assert!(full.flight_time.unwrap() <= b["flight_time"].as_f64().unwrap() + 1e-9);
}
