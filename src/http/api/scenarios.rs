//! `GET /v1/scenarios`: the bundled example scenarios (`scenarios/*.json`, embedded in the
//! binary at compile time), as `[{"name": file stem, "scenario": {...}}]`.
use std::sync::OnceLock;

use axum::http::header;
use axum::response::{IntoResponse, Response};

macro_rules! bundled {
    ($($name:literal),* $(,)?) => {
        &[$(($name, include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/", $name, ".json")))),*]
    };
}

/// Every file of `scenarios/` as (file stem, JSON text), the paper's examples first. A test
/// checks that this is the whole directory.
pub const BUNDLED: &[(&str, &str)] = bundled![
    "ex1",
    "ex2",
    "ex3",
    "ex4",
    "ex1-metres",
    "ex1-wind",
    "mixed-3d",
    "centred-obstacle",
    "no-obstacles",
    "poles",
    "city-geofences",
    "mission",
];

/// The response body, built once: the files' own text (their key order and layout, which
/// the web page shows), each checked to be JSON.
pub fn body() -> &'static str {
    static BODY: OnceLock<String> = OnceLock::new();
    BODY.get_or_init(|| {
        let mut out = String::from("[");
        for (name, text) in BUNDLED {
            if let Err(e) = serde_json::from_str::<serde::de::IgnoredAny>(text) {
                tracing::error!(scenario = name, error = %e, "bundled scenario is not JSON");
                continue;
            }
            if out.len() > 1 {
                out.push(',');
            }
            out.push_str(&format!(
                "\n{{\"name\":{},\"scenario\":{}}}",
                serde_json::Value::from(*name),
                text.trim()
            ));
        }
        out.push_str("\n]\n");
        out
    })
}

/// `GET /v1/scenarios`.
pub async fn list_scenarios() -> Response {
    ([(header::CONTENT_TYPE, "application/json")], body()).into_response()
}
