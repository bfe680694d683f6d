//! RFC 9457 problem details: every error is `application/problem+json` with `type`, `title`,
//! `status`, `detail`, the extension members `code`/`field`, and the legacy `error` object;
//! a JSON endpoint asked for a type it cannot serve answers 406.

use crate::helpers::*;
use serde_json::Value;

/// Status, content type and parsed body of a response.
async fn parts(r: reqwest::Response) -> (u16, String, Value) {
    let status = r.status().as_u16();
    let ct = r.headers()["content-type"].to_str().unwrap().to_string();
    let text = r.text().await.unwrap();
    let v = serde_json::from_str(&text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"));
    (status, ct, v)
}

#[tokio::test]
async fn a_422_is_a_problem_document_with_the_legacy_error() {
    bounded(async {
        let app = spawn_fake(|_| {}).await;
        let body = r#"{"start": [0, 0], "goal": [10, 10], "speed": 0}"#;
        let (status, ct, v) = parts(app.post_json("/v1/plans", body).await).await;
        assert_eq!(status, 422, "{v}");
        assert_eq!(ct, "application/problem+json");
        assert_eq!(v["type"], "urn:uavplan:problem:invalid_scenario");
        assert_eq!(v["title"], "Invalid scenario");
        assert_eq!(v["status"], 422);
        assert!(v["detail"].as_str().unwrap().contains("> 0"), "{v}");
        assert_eq!(v["code"], "invalid_scenario");
        assert_eq!(v["field"], "speed");
        // The deprecated legacy member, for clients written against the old shape.
        assert_eq!(v["error"]["code"], "invalid_scenario");
        assert_eq!(v["error"]["field"], "speed");
        assert_eq!(v["error"]["message"], v["detail"]);
    })
    .await
}

#[tokio::test]
async fn accept_xml_gets_406_and_json_or_wildcards_are_served() {
    bounded(async {
        let app = spawn_fake(|_| {}).await;
        let id = app.submit(&fake("fast")).await;
        let path = format!("/v1/plans/{id}");
        let get = |accept: Option<&'static str>| {
            let mut req = app.client.get(app.at(&path));
            if let Some(a) = accept {
                req = req.header("accept", a);
            }
            req.send()
        };
        let (status, ct, v) = parts(get(Some("application/xml")).await.unwrap()).await;
        assert_eq!(status, 406, "{v}");
        assert_eq!(ct, "application/problem+json");
        assert_eq!(v["status"], 406);
        assert_eq!(v["code"], "not_acceptable");
        assert_eq!(v["field"], "Accept");
        assert_eq!(v["error"]["code"], "not_acceptable");
        for accept in [
            None,
            Some("*/*"),
            Some("application/*"),
            Some("application/json"),
            Some("application/problem+json"),
            Some("text/html, application/json;q=0.1"),
        ] {
            let r = get(accept).await.unwrap();
            assert_eq!(r.status(), 200, "{accept:?}");
        }
        // Errors of a JSON route under `Accept: application/problem+json` are still problems.
        let r = app
            .client
            .get(app.at("/v1/plans/nope"))
            .header("accept", "application/problem+json")
            .send()
            .await
            .unwrap();
        let (status, ct, v) = parts(r).await;
        assert_eq!((status, ct.as_str()), (404, "application/problem+json"));
        assert_eq!(v["code"], "job_not_found");
        // The SSE stream and the exports keep their own types.
        app.wait_status(&id, &["succeeded"]).await;
        let r = app
            .client
            .get(app.at(&format!("/v1/plans/{id}/plot.svg")))
            .header("accept", "image/svg+xml")
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
    })
    .await
}

#[tokio::test]
async fn errors_from_outside_the_handlers_are_problems() {
    bounded(async {
        let app = spawn_fake(|_| {}).await;
        // 405 from the router and 404 from the fallback.
        let r = app.client.put(app.at("/v1/plans")).send().await.unwrap();
        let (status, ct, v) = parts(r).await;
        assert_eq!((status, ct.as_str()), (405, "application/problem+json"));
        assert_eq!(v["status"], 405);
        assert_eq!(v["title"], "Method Not Allowed");
        assert_eq!(v["type"], "urn:uavplan:problem:method_not_allowed");
        let r = app.client.get(app.at("/v2/nothing")).send().await.unwrap();
        let (status, ct, v) = parts(r).await;
        assert_eq!((status, ct.as_str()), (404, "application/problem+json"));
        assert_eq!(v["code"], "route_not_found");
        assert_eq!(v["detail"], "no route for /v2/nothing");
    })
    .await
}
