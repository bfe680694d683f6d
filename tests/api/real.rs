//! With the real planner (`uavplan::planner::plan`): the service's answers equal the
//! library's (the real solver, not a test double).

use std::sync::atomic::AtomicBool;

use crate::helpers::*;
use serde_json::Value;
use uavplan::planner::{self, PlanResult, PlanStatus};
use uavplan::scenario::Scenario;

/// The library's own answer for ex1, and its progress reports.
fn library_ex1() -> (PlanResult, usize) {
    let s = Scenario::from_json(&scenario_text("ex1")).unwrap();
    let mut n = 0;
    let r = planner::plan(&s, &mut |_| n += 1, &AtomicBool::new(false)).expect("ex1 is valid");
    assert_eq!(
        r.status,
        PlanStatus::Succeeded,
        "the library solves ex1: {r:?}"
    );
    (r, n)
}

fn same_plan(a: &PlanResult, b: &PlanResult) {
    assert_eq!(a.status, b.status);
    let (fa, fb) = (a.flight_time.unwrap(), b.flight_time.unwrap());
    assert!(
        (fa - fb).abs() <= 1e-9 * fa.abs().max(1.0),
        "flight time {fa} vs {fb}"
    );
    assert_eq!(a.trajectory.len(), b.trajectory.len());
    assert_eq!(a.obstacles.len(), b.obstacles.len());
    assert_eq!(a.stats.bvp_solves, b.stats.bvp_solves);
}

#[tokio::test]
async fn ex1_over_sse_then_get_matches_the_library() {
    bounded(async {
        let (lib, lib_progress) = library_ex1();
        let app = spawn_real().await;
        let id = app.submit(&scenario_text("ex1")).await;
        let evs = app.events(&id, None).await.until_final().await;
        let kinds: Vec<_> = evs.iter().map(|e| e.event.as_str()).collect();
        assert_eq!(kinds[0], "queued");
        assert_eq!(kinds[1], "started");
        assert_eq!(*kinds.last().unwrap(), "succeeded", "{kinds:?}");
        let progress: Vec<_> = evs.iter().filter(|e| e.event == "progress").collect();
        assert!(!progress.is_empty());
        assert_eq!(
            progress.len(),
            lib_progress,
            "one progress event per BVP solve"
        );
        assert_eq!(kinds.len(), progress.len() + 3);
        for p in &progress {
            let v = p.json();
            let _: planner::Progress = serde_json::from_value(v).expect("a Progress");
        }
        let fin: PlanResult =
            serde_json::from_value(evs.last().unwrap().json()["result"].clone()).unwrap();
        same_plan(&fin, &lib);

        let job = app.get_job(&id).await;
        assert_eq!(job["status"], "succeeded");
        let got: PlanResult = serde_json::from_value(job["result"].clone()).unwrap();
        same_plan(&got, &lib);
        assert_eq!(job["progress"]["bvp_solves"], lib_progress);
    })
    .await
}

#[tokio::test]
async fn solve_matches_the_library() {
    bounded(async {
        let (lib, lib_progress) = library_ex1();
        let app = spawn_real().await;
        let r = app.post_json("/v1/solve", &scenario_text("ex1")).await;
        assert_eq!(r.status(), 200);
        assert_eq!(r.headers()["content-type"], "application/json");
        assert_eq!(r.headers()["x-plan-status"], "succeeded");
        let id = r.headers()["x-job-id"].to_str().unwrap().to_string();
        let body = r.text().await.unwrap();
        let v: Value = serde_json::from_str(&body).unwrap();
        let got: PlanResult = serde_json::from_value(v.clone()).unwrap();
        same_plan(&got, &lib);
        // The same object as the CLI's --json output: the serialized PlanResult, same keys.
        let lib_v = serde_json::to_value(&lib).unwrap();
        let keys = |v: &Value| {
            let mut k: Vec<_> = v.as_object().unwrap().keys().cloned().collect();
            k.sort();
            k
        };
        assert_eq!(keys(&v), keys(&lib_v));
        // A /v1/solve job counts its progress but keeps no per-step events.
        let evs = app.events(&id, None).await.until_final().await;
        let kinds: Vec<_> = evs.iter().map(|e| e.event.as_str()).collect();
        assert_eq!(kinds, ["queued", "started", "succeeded"]);
        let fin = evs.last().unwrap().json();
        assert_eq!(fin["result"], v);
        // The body is the result exactly as serialized once for the final event.
        let raw = &evs.last().unwrap().data;
        assert!(
            raw.ends_with(&format!(",\"result\":{body}}}")),
            "{raw:.200}"
        );
        assert_eq!(fin["progress_dropped"], lib_progress);
        let job = app.get_job(&id).await;
        assert_eq!(job["progress"]["bvp_solves"], lib_progress);
        assert_eq!(job["progress"]["last"], Value::Null);
        assert_eq!(job["result"], v);
    })
    .await
}

#[tokio::test]
async fn the_four_paper_examples_over_http_match_the_library() {
    bounded(async {
        let app = spawn_real().await;
        let mut ids = vec![];
        for ex in ["ex1", "ex2", "ex3", "ex4"] {
            let path = format!("{}/scenarios/{ex}.json", env!("CARGO_MANIFEST_DIR"));
            let text = std::fs::read_to_string(path).unwrap();
            ids.push((ex, text.clone(), app.submit(&text).await));
        }
        for (ex, text, id) in ids {
            let t0 = std::time::Instant::now();
            let job = app.wait_status(&id, &["succeeded", "failed"]).await;
            let s = Scenario::from_json(&text).unwrap();
            let lib = planner::plan(&s, &mut |_| {}, &AtomicBool::new(false)).unwrap();
            let status = serde_json::to_value(lib.status).unwrap();
            assert_eq!(job["status"], status, "{ex}: {job}");
            if lib.status == PlanStatus::Succeeded {
                let got: PlanResult = serde_json::from_value(job["result"].clone()).unwrap();
                same_plan(&got, &lib);
            }
            eprintln!(
                "{ex}: {} flight_time {:?}, server wall {:?} ms (waited {:?})",
                job["status"],
                lib.flight_time,
                job["result"]["stats"]["wall_time_ms"],
                t0.elapsed()
            );
        }
    })
    .await
}
