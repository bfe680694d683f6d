//! Content negotiation of the JSON endpoints: a request whose `Accept` header admits neither
//! `application/json` nor `application/problem+json` (nor a wildcard covering them) gets 406.
//! The exports, the event stream, the probes and the document keep their own media types.
use axum::extract::{MatchedPath, Request};
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::http::error::ApiError;

/// Whether the route (its path pattern in [`crate::http::ROUTES`]) answers with JSON only.
fn serves_json(route: &str) -> bool {
    matches!(
        route,
        "/v1/plans" | "/v1/plans/{id}" | "/v1/scenarios" | "/v1/solve"
    )
}

/// Whether an `Accept` value admits JSON: some media range with q > 0 is `*/*`,
/// `application/*`, `application/json` or `application/problem+json`. Empty: no preference.
pub fn admits_json(accept: &str) -> bool {
    if accept.trim().is_empty() {
        return true;
    }
    accept.split(',').any(|range| {
        let mut parts = range.split(';');
        let essence = parts.next().unwrap_or("").trim().to_ascii_lowercase();
        let refused = parts.any(|p| {
            p.split_once('=').is_some_and(|(k, v)| {
                k.trim().eq_ignore_ascii_case("q")
                    && v.trim().parse::<f64>().is_ok_and(|q| q <= 0.0)
            })
        });
        !refused
            && matches!(
                essence.as_str(),
                "*/*" | "application/*" | "application/json" | "application/problem+json"
            )
    })
}

/// 406 `not_acceptable` (field `Accept`) for a JSON route whose `Accept` excludes JSON.
pub async fn negotiate(req: Request, next: Next) -> Response {
    let json_route = req
        .extensions()
        .get::<MatchedPath>()
        .is_some_and(|m| serves_json(m.as_str()));
    if json_route {
        let accept: Vec<&str> = req
            .headers()
            .get_all(header::ACCEPT)
            .iter()
            .filter_map(|v| v.to_str().ok())
            .collect();
        let accept = accept.join(",");
        if !admits_json(&accept) {
            return ApiError::NotAcceptable(accept).into_response();
        }
    }
    next.run(req).await
}

#[cfg(test)]
mod tests {
    use super::admits_json;

    #[test]
    fn json_wildcards_and_q_zero() {
        for ok in [
            "",
            "*/*",
            "application/*",
            "application/json",
            "application/problem+json",
            "text/html, application/json;q=0.5",
            "Application/JSON; charset=utf-8",
        ] {
            assert!(admits_json(ok), "{ok}");
        }
        for no in [
            "application/xml",
            "text/html, image/svg+xml",
            "application/json;q=0",
            "text/csv, */*; q=0.0",
        ] {
            assert!(!admits_json(no), "{no}");
        }
    }
}
