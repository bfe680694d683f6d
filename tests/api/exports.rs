//! The download routes of a job (`plot.svg`, `trajectory.csv`, `trajectory.geojson`,
//! `mission.plan`) and `GET /v1/scenarios`, over a real socket: the real planner on
//! `scenarios/ex1.json` and a 3D scenario, the fake one for the 404/409 states.
#[path = "../render_helpers/mod.rs"]
mod render_helpers;

use std::collections::BTreeSet;

use crate::helpers::*;
use serde_json::{json, Value};
use uavplan::scenario::Scenario;

fn scenario_file(name: &str) -> Value {
    serde_json::from_str(&scenario_text(name)).unwrap()
}

struct Got {
    status: u16,
    content_type: String,
    disposition: String,
    body: String,
}

impl Got {
    fn json(&self) -> Value {
        serde_json::from_str(&self.body).unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.body))
    }
    /// An API error: (code, field).
    fn error(&self) -> (String, Option<String>) {
        assert!(
            self.content_type == "application/problem+json",
            "error content type {}",
            self.content_type
        );
        let v = self.json();
        (
            v["error"]["code"].as_str().unwrap_or("").to_string(),
            v["error"]["field"].as_str().map(str::to_string),
        )
    }
}

async fn get(app: &TestApp, path: &str) -> Got {
    let r = app.client.get(app.at(path)).send().await.unwrap();
    let h = |k: &str| {
        r.headers()
            .get(k)
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
            .to_string()
    };
    let (content_type, disposition) = (h("content-type"), h("content-disposition"));
    Got {
        status: r.status().as_u16(),
        content_type,
        disposition,
        body: r.text().await.unwrap(),
    }
}

const EXPORTS: [&str; 4] = [
    "plot.svg",
    "trajectory.csv",
    "trajectory.geojson",
    "mission.plan",
];

/// Submit, wait for the final status, return (id, job).
async fn run(app: &TestApp, scenario: &Value) -> (String, Value) {
    let id = app.submit(&scenario.to_string()).await;
    let job = app
        .wait_status(&id, &["succeeded", "failed", "cancelled"])
        .await;
    (id, job)
}

#[tokio::test]
async fn exports_of_ex1() {
    bounded(async {
        let app = spawn_real().await;
        let mut sc = scenario_file("ex1");
        sc["samples"] = json!(50);
        let (id, job) = run(&app, &sc).await;
        assert_eq!(job["status"], "succeeded", "{job}");
        let ft = job["result"]["flight_time"].as_f64().unwrap();
        for (k, e) in [
            ("plot", "plot.svg"),
            ("trajectory_csv", "trajectory.csv"),
            ("trajectory_geojson", "trajectory.geojson"),
        ] {
            assert_eq!(job["links"][k], format!("/v1/plans/{id}/{e}"), "links.{k}");
        }
        // Only the exports that exist: ex1 has no origin, so no mission.
        assert!(job["links"].get("mission_plan").is_none(), "{job}");

        // SVG: well-formed, with the flight time, inline.
        let g = get(&app, &format!("/v1/plans/{id}/plot.svg")).await;
        assert_eq!(g.status, 200, "{}", g.body);
        assert_eq!(g.content_type, "image/svg+xml");
        let short = &id[..8];
        assert_eq!(
            g.disposition,
            format!("inline; filename=\"paper-example-1-{short}.svg\"")
        );
        let doc = render_helpers::parse_xml(&g.body).expect("well-formed SVG");
        assert_eq!(doc.name, "svg");
        let shown = doc
            .find_id("plot-flight-time")
            .expect("flight time")
            .deep_text();
        assert_eq!(shown, uavplan::render::fmt_sig(ft, 6));
        assert!(doc.find_id("trajectory").is_some());

        // CSV: header + one row per sample.
        let g = get(&app, &format!("/v1/plans/{id}/trajectory.csv")).await;
        assert_eq!(g.status, 200, "{}", g.body);
        assert!(g.content_type.starts_with("text/csv"), "{}", g.content_type);
        assert_eq!(
            g.disposition,
            format!("attachment; filename=\"paper-example-1-{short}.csv\"")
        );
        let lines: Vec<&str> = g.body.lines().collect();
        assert_eq!(lines[0], "t,x,y,yaw");
        assert_eq!(lines.len(), 1 + 50, "rows = samples");
        let last: Vec<f64> = lines[50].split(',').map(|x| x.parse().unwrap()).collect();
        assert!((last[0] - ft).abs() < 1e-9 * ft, "last t = flight time");
        assert!((last[1] - 10.0).abs() < 1e-6 && (last[2] - 10.0).abs() < 1e-6);

        // GeoJSON: a FeatureCollection with a LineString (local frame, flagged).
        let g = get(&app, &format!("/v1/plans/{id}/trajectory.geojson")).await;
        assert_eq!(g.status, 200, "{}", g.body);
        assert_eq!(g.content_type, "application/geo+json");
        assert!(g.disposition.ends_with(".geojson\""), "{}", g.disposition);
        let v = g.json();
        assert_eq!(v["type"], "FeatureCollection");
        let feats = v["features"].as_array().unwrap();
        let line = feats
            .iter()
            .find(|f| f["geometry"]["type"] == "LineString")
            .expect("a LineString feature");
        assert_eq!(
            line["geometry"]["coordinates"].as_array().unwrap().len(),
            50
        );
        assert_eq!(v["uavplan"]["frame"], "local");

        // .plan: no origin → 422 on `origin`; a bad ?waypoints → 422 on `waypoints` first.
        let g = get(&app, &format!("/v1/plans/{id}/mission.plan")).await;
        assert_eq!(g.status, 422, "{}", g.body);
        assert_eq!(
            g.error(),
            ("export_unavailable".into(), Some("origin".into()))
        );
        for bad in ["abc", "1", "0", "-3", "10001", "2.5", ""] {
            let g = get(
                &app,
                &format!("/v1/plans/{id}/mission.plan?waypoints={bad}"),
            )
            .await;
            assert_eq!(g.status, 422, "waypoints={bad}: {}", g.body);
            assert_eq!(
                g.error(),
                ("invalid_parameter".into(), Some("waypoints".into())),
                "waypoints={bad}"
            );
        }
    })
    .await
}

#[tokio::test]
async fn exports_of_a_3d_plan_with_an_origin() {
    bounded(async {
        let app = spawn_real().await;
        let mut sc = scenario_file("ex3");
        sc["samples"] = json!(40);
        sc["origin"] = json!({"lat": 45.0703, "lon": 7.6869, "alt": 240.0});
        let (id, job) = run(&app, &sc).await;
        assert_eq!(job["status"], "succeeded", "{job}");
        assert_eq!(
            job["links"]["mission_plan"],
            format!("/v1/plans/{id}/mission.plan")
        );

        let g = get(&app, &format!("/v1/plans/{id}/plot.svg")).await;
        assert_eq!(g.status, 200);
        let doc = render_helpers::parse_xml(&g.body).expect("well-formed SVG");
        assert!(doc.find_id("panel-profile").is_some(), "3D profile panel");

        let g = get(&app, &format!("/v1/plans/{id}/trajectory.csv")).await;
        assert_eq!(g.status, 200);
        let lines: Vec<&str> = g.body.lines().collect();
        assert_eq!(lines[0], "t,x,y,z,yaw,pitch");
        assert_eq!(lines.len(), 41);
        assert!(lines[1..].iter().all(|l| l.split(',').count() == 6));

        let g = get(&app, &format!("/v1/plans/{id}/trajectory.geojson")).await;
        assert_eq!(g.status, 200);
        let v = g.json();
        assert_eq!(v["type"], "FeatureCollection");
        assert_ne!(v["uavplan"]["frame"], "local", "geo-referenced");
        let line = v["features"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["geometry"]["type"] == "LineString")
            .expect("LineString");
        let c0 = &line["geometry"]["coordinates"][0];
        assert!(
            (c0[0].as_f64().unwrap() - 7.6869).abs() < 1e-9,
            "lon first: {c0}"
        );
        assert!(
            (c0[1].as_f64().unwrap() - 45.0703).abs() < 1e-9,
            "then lat: {c0}"
        );

        // Default 20 waypoints; ?waypoints=7 gives 7.
        for (q, n) in [("", 20), ("?waypoints=7", 7), ("?waypoints=40", 40)] {
            let g = get(&app, &format!("/v1/plans/{id}/mission.plan{q}")).await;
            assert_eq!(g.status, 200, "{q}: {}", g.body);
            assert_eq!(g.content_type, "application/json");
            assert!(g.disposition.ends_with(".plan\""), "{}", g.disposition);
            let v = g.json();
            assert_eq!(v["fileType"], "Plan");
            assert_eq!(v["mission"]["version"], 2);
            let home = &v["mission"]["plannedHomePosition"];
            assert!(
                (home[0].as_f64().unwrap() - 45.0703).abs() < 1e-12,
                "{home}"
            );
            let items = v["mission"]["items"].as_array().unwrap();
            assert_eq!(items.len(), n, "{q}");
            assert!(items.iter().all(|i| i["command"] == 16));
            let fence = v["geoFence"]["circles"].as_array().unwrap();
            assert_eq!(fence.len(), 5, "the five cylinders are exclusion circles");
        }
        let g = get(&app, &format!("/v1/plans/{id}/mission.plan?waypoints=1")).await;
        assert_eq!(g.status, 422);
        assert_eq!(g.error().1.as_deref(), Some("waypoints"));
    })
    .await
}

#[tokio::test]
async fn unknown_job_is_404_on_every_export() {
    bounded(async {
        let app = spawn_fake(|_| {}).await;
        for e in EXPORTS {
            let g = get(&app, &format!("/v1/plans/nope/{e}")).await;
            assert_eq!(g.status, 404, "{e}");
            assert_eq!(g.error().0, "job_not_found", "{e}");
        }
    })
    .await
}

#[tokio::test]
async fn running_is_409_then_a_cancelled_job_plots_but_has_no_trajectory() {
    bounded(async {
        let app = spawn_fake(|_| {}).await;
        let mut sc: Value = serde_json::from_str(&fake("slow")).unwrap();
        sc["origin"] = json!({"lat": 45.0, "lon": 7.0});
        let id = app.submit(&sc.to_string()).await;
        app.wait_status(&id, &["running"]).await;
        for e in EXPORTS {
            let g = get(&app, &format!("/v1/plans/{id}/{e}")).await;
            assert_eq!(g.status, 409, "{e}: {}", g.body);
            assert_eq!(g.error().0, "job_not_finished", "{e}");
        }
        let r = app.cancel(&id).await;
        assert!(r.status().is_success());
        app.wait_status(&id, &["cancelled"]).await;
        let g = get(&app, &format!("/v1/plans/{id}/plot.svg")).await;
        assert_eq!(g.status, 200, "{}", g.body);
        let doc = render_helpers::parse_xml(&g.body).expect("well-formed SVG");
        assert!(doc.deep_text().contains("failed: cancelled"), "{}", g.body);
        for e in &EXPORTS[1..] {
            let g = get(&app, &format!("/v1/plans/{id}/{e}")).await;
            assert_eq!(g.status, 409, "{e}: {}", g.body);
            assert_eq!(g.error().0, "no_trajectory", "{e}");
        }
    })
    .await
}

#[tokio::test]
async fn a_job_that_failed_without_a_result_still_plots() {
    bounded(async {
        let app = spawn_fake(|_| {}).await;
        let id = app.submit(&fake("panic")).await;
        let job = app.wait_status(&id, &["failed"]).await;
        assert!(job.get("result").is_none());
        let g = get(&app, &format!("/v1/plans/{id}/plot.svg")).await;
        assert_eq!(g.status, 200, "{}", g.body);
        let doc = render_helpers::parse_xml(&g.body).expect("well-formed SVG");
        assert_eq!(doc.find_id("plot-flight-time").unwrap().deep_text(), "n/a");
        assert!(doc.deep_text().contains("solver panicked"));
        assert!(
            g.disposition.contains("filename=\"panic-"),
            "{}",
            g.disposition
        );
        let g = get(&app, &format!("/v1/plans/{id}/trajectory.csv")).await;
        assert_eq!((g.status, g.error().0.as_str()), (409, "no_trajectory"));
    })
    .await
}

#[tokio::test]
async fn the_filename_is_the_sanitised_scenario_name() {
    bounded(async {
        let app = spawn_fake(|_| {}).await;
        // Any name the fake planner does not know runs until cancelled.
        let sc = json!({"name": "we\"ird/ name é", "start": [0, 0], "goal": [10, 10], "speed": 1});
        let id = app.submit(&sc.to_string()).await;
        app.wait_status(&id, &["running"]).await;
        app.cancel(&id).await;
        app.wait_status(&id, &["cancelled"]).await;
        let g = get(&app, &format!("/v1/plans/{id}/plot.svg")).await;
        assert_eq!(g.status, 200);
        assert_eq!(
            g.disposition,
            format!("inline; filename=\"we-ird--name-{}.svg\"", &id[..8])
        );
    })
    .await
}

#[tokio::test]
async fn scenarios_lists_the_bundled_files() {
    bounded(async {
        let app = spawn_fake(|_| {}).await;
        let g = get(&app, "/v1/scenarios").await;
        assert_eq!(g.status, 200);
        assert!(g.content_type.starts_with("application/json"));
        let list = g.json();
        let list = list.as_array().expect("an array");
        let names: Vec<&str> = list.iter().map(|e| e["name"].as_str().unwrap()).collect();
        assert_eq!(&names[..4], ["ex1", "ex2", "ex3", "ex4"]);
        // Exactly the files of scenarios/ (embedded at compile time).
        let dir: BTreeSet<String> =
            std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios"))
                .unwrap()
                .filter_map(|e| {
                    let p = e.unwrap().path();
                    (p.extension()? == "json").then(|| p.file_stem()?.to_str().map(String::from))?
                })
                .collect();
        let served: BTreeSet<String> = names.iter().map(|s| s.to_string()).collect();
        assert_eq!(served, dir, "GET /v1/scenarios = the files of scenarios/");
        for e in list {
            let name = e["name"].as_str().unwrap();
            assert_eq!(e["scenario"], scenario_file(name), "{name}");
            let sc = Scenario::from_json(&e["scenario"].to_string()).expect(name);
            sc.validate().unwrap_or_else(|err| panic!("{name}: {err}"));
        }
    })
    .await
}
