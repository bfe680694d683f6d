//! The wire JSON of a job: its line in the listing, its view and its links.
use serde_json::{json, Value};

use super::{rfc3339, Job, JobStatus};

impl Job {
    /// The job's line in `GET /v1/plans`.
    pub fn summary(&self) -> Value {
        let st = self.lock();
        let mut v = json!({
            "id": self.id,
            "status": st.status.as_str(),
            "created_at": rfc3339(self.created_at),
            "finished_at": st.finished_at.map(rfc3339),
            "links": links(&self.id, st.status, self.scenario.origin.is_some()),
        });
        if let Some(name) = &self.scenario.name {
            v["name"] = json!(name);
        }
        if let Some(m) = &self.scenario.metadata {
            v["metadata"] = json!(m);
        }
        v
    }

    /// The JSON of `GET /v1/plans/{id}`.
    pub fn view(&self) -> Value {
        let st = self.lock();
        let mut v = json!({
            "id": self.id,
            "status": st.status.as_str(),
            "created_at": rfc3339(self.created_at),
            "started_at": st.started_at.map(rfc3339),
            "finished_at": st.finished_at.map(rfc3339),
            "time_limit_s": self.time_limit.as_secs_f64(),
            "progress": {
                "bvp_solves": st.progress_count,
                "last": st.last_progress.as_deref().and_then(|t| serde_json::from_str::<Value>(t).ok()),
            },
            "links": links(&self.id, st.status, self.scenario.origin.is_some()),
        });
        if let Some(name) = &self.scenario.name {
            v["name"] = json!(name);
        }
        if let Some(m) = &self.scenario.metadata {
            v["metadata"] = json!(m);
        }
        if let Some(f) = &st.failure {
            v["failure"] = json!(f);
        }
        let (status, bytes) = (st.status, st.result_bytes());
        drop(st);
        // The result is kept as its bytes only: parsed back into the same JSON values, off
        // the job's lock (a large result takes tens of milliseconds).
        let result = bytes.and_then(|b| serde_json::from_slice::<Value>(&b).ok());
        // A stopped search's route: beside the failure, never as `result`.
        if let Some(b) = result.as_ref().and_then(|r| r.get("best_so_far")) {
            v["best_so_far"] = b.clone();
        }
        if status == JobStatus::Succeeded {
            v["result"] = result.unwrap_or(Value::Null);
        }
        if let Some(w) = self.webhook.get() {
            v["webhook"] = w.view();
        }
        v
    }
}

/// The `links` object of a job: itself, its events, and the downloads that exist for it now
/// (see [`crate::http::api::exports`]): the plot once it has finished; the trajectory exports once it
/// has succeeded; the mission only with the scenario's `origin`.
pub fn links(id: &str, status: JobStatus, has_origin: bool) -> Value {
    let base = format!("/v1/plans/{id}");
    let mut v = json!({
        "self": base,
        "events": format!("{base}/events"),
    });
    if status.is_final() {
        v["plot"] = json!(format!("{base}/plot.svg"));
    }
    if status == JobStatus::Succeeded {
        v["trajectory_csv"] = json!(format!("{base}/trajectory.csv"));
        v["trajectory_geojson"] = json!(format!("{base}/trajectory.geojson"));
        if has_origin {
            v["mission_plan"] = json!(format!("{base}/mission.plan"));
        }
    }
    v
}
