//! `api/openapi.yaml` against the router and the types: the same routes, request examples that
//! are valid scenarios, resolvable references.

use std::collections::BTreeSet;

use crate::helpers::*;
use serde_json::Value;
use uavplan::http::ROUTES;
use uavplan::scenario::Scenario;

fn spec() -> Value {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/api/openapi.yaml"))
        .expect("api/openapi.yaml");
    serde_norway::from_str(&text).expect("the spec is YAML")
}

const METHODS: [&str; 5] = ["get", "post", "put", "patch", "delete"];

fn spec_routes(spec: &Value) -> BTreeSet<(String, String)> {
    let mut out = BTreeSet::new();
    for (path, item) in spec["paths"].as_object().unwrap() {
        for m in METHODS {
            if item.get(m).is_some() {
                out.insert((m.to_uppercase(), path.clone()));
            }
        }
    }
    out
}

fn resolve<'a>(spec: &'a Value, v: &'a Value) -> &'a Value {
    match v.get("$ref").and_then(Value::as_str) {
        Some(r) => {
            let p = r.strip_prefix('#').expect("local $ref");
            spec.pointer(p)
                .unwrap_or_else(|| panic!("dangling $ref {r}"))
        }
        None => v,
    }
}

#[test]
fn spec_routes_equal_router_routes() {
    let s = spec();
    assert_eq!(s["openapi"].as_str().unwrap(), "3.1.0");
    let ours: BTreeSet<_> = ROUTES
        .iter()
        .map(|r| (r.method.to_string(), r.path.to_string()))
        .collect();
    let theirs = spec_routes(&s);
    let missing: Vec<_> = ours.difference(&theirs).collect();
    let extra: Vec<_> = theirs.difference(&ours).collect();
    assert!(
        missing.is_empty(),
        "routes missing from the spec: {missing:?}"
    );
    assert!(extra.is_empty(), "spec routes the router lacks: {extra:?}");
}

#[test]
fn every_ref_resolves_and_body_routes_document_their_errors() {
    let s = spec();
    fn walk(spec: &Value, v: &Value) {
        match v {
            Value::Object(m) => {
                if let Some(r) = m.get("$ref").and_then(Value::as_str) {
                    assert!(
                        spec.pointer(r.strip_prefix('#').unwrap()).is_some(),
                        "dangling {r}"
                    );
                }
                m.values().for_each(|x| walk(spec, x));
            }
            Value::Array(a) => a.iter().for_each(|x| walk(spec, x)),
            _ => {}
        }
    }
    walk(&s, &s);
    for (path, item) in s["paths"].as_object().unwrap() {
        for m in METHODS {
            let Some(op) = item.get(m) else { continue };
            let responses = op["responses"].as_object().expect("responses");
            assert!(!responses.is_empty(), "{m} {path}");
            if op.get("requestBody").is_some() {
                for code in ["400", "413", "415", "422", "429", "503"] {
                    assert!(responses.contains_key(code), "{m} {path} lacks {code}");
                }
            }
            for (code, r) in responses {
                if code.starts_with('4') || code.starts_with('5') {
                    let r = resolve(&s, r);
                    let schema = &r["content"]["application/problem+json"]["schema"]["$ref"];
                    assert_eq!(schema, "#/components/schemas/Problem", "{m} {path} {code}");
                }
            }
        }
    }
}

#[test]
fn solver_settings_schema_matches_the_type_and_its_defaults() {
    let s = spec();
    let props = s["components"]["schemas"]["SolverSettings"]["properties"]
        .as_object()
        .unwrap();
    let defaults = serde_json::to_value(uavplan::planner::SolverSettings::default()).unwrap();
    let defaults = defaults.as_object().unwrap();
    let a: BTreeSet<_> = props.keys().collect();
    let b: BTreeSet<_> = defaults.keys().collect();
    assert_eq!(a, b, "solver settings: spec vs type");
    for (k, p) in props {
        if let Some(d) = p.get("default") {
            let (x, y) = (d.as_f64(), defaults[k].as_f64());
            if let (Some(x), Some(y)) = (x, y) {
                assert!(
                    (x - y).abs() <= 1e-12 * y.abs(),
                    "default of solver.{k}: {x} vs {y}"
                );
            } else {
                assert_eq!(d, &defaults[k], "default of solver.{k}");
            }
        }
    }
    let sc: Scenario = Scenario::from_json(
        r#"{"name":"n","start":[0,0],"goal":[1,1],"speed":1,"samples":10,
            "origin":{"lat":0,"lon":0},"metadata":{"vehicle":"v1"},
            "geofences":{"type":"FeatureCollection","features":[]},"frame":"wgs84",
            "wind":{"velocity":[0.1,0]},
            "waypoints":[[0.5,0.2]]}"#,
    )
    .unwrap();
    let keys: BTreeSet<String> = serde_json::to_value(&sc)
        .unwrap()
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    let spec_keys: BTreeSet<String> = s["components"]["schemas"]["ScenarioFields"]["properties"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    assert_eq!(keys, spec_keys, "scenario: spec vs type");
}

#[test]
fn error_examples_use_documented_codes() {
    let s = spec();
    let codes: Vec<Value> = s["components"]["schemas"]["Problem"]["properties"]["code"]["enum"]
        .as_array()
        .unwrap()
        .clone();
    fn walk(v: &Value, codes: &[Value], n: &mut usize) {
        match v {
            Value::Object(m) => {
                // A problem document: its code documented, its type the code's URI, the
                // legacy `error` member repeating code and detail.
                if let (Some(c), Some(detail)) = (m.get("code"), m.get("detail")) {
                    assert!(codes.contains(c), "undocumented error code {c}");
                    let ty = format!("urn:uavplan:problem:{}", c.as_str().unwrap());
                    assert_eq!(m["type"], ty.as_str());
                    assert_eq!(m["error"]["code"], *c);
                    assert_eq!(m["error"]["message"], *detail);
                    *n += 1;
                }
                m.values().for_each(|x| walk(x, codes, n));
            }
            Value::Array(a) => a.iter().for_each(|x| walk(x, codes, n)),
            _ => {}
        }
    }
    let mut n = 0;
    walk(&s["components"]["responses"], &codes, &mut n);
    walk(&s["paths"], &codes, &mut n);
    assert!(n >= 10, "error examples: {n}");
}

#[test]
fn request_examples_are_valid_scenarios_and_ex1_is_the_main_one() {
    let s = spec();
    let mut n = 0;
    for (path, item) in s["paths"].as_object().unwrap() {
        for m in METHODS {
            let Some(body) = item.get(m).and_then(|op| op.get("requestBody")) else {
                continue;
            };
            let media = &resolve(&s, body)["content"]["application/json"];
            let examples = media["examples"].as_object().expect("request examples");
            for (name, ex) in examples {
                let text = resolve(&s, ex)["value"].to_string();
                let sc = Scenario::from_json(&text)
                    .unwrap_or_else(|e| panic!("{m} {path} example {name}: {e}"));
                sc.validate()
                    .unwrap_or_else(|e| panic!("{m} {path} example {name}: {e}"));
                n += 1;
            }
            let ex1 = &resolve(&s, &examples["ex1"])["value"];
            let file: Value = serde_json::from_str(
                &std::fs::read_to_string(concat!(
                    env!("CARGO_MANIFEST_DIR"),
                    "/scenarios/ex1.json"
                ))
                .unwrap(),
            )
            .unwrap();
            assert_eq!(ex1, &file, "the ex1 example is scenarios/ex1.json");
        }
    }
    assert!(n >= 2);
}

#[tokio::test]
async fn every_spec_route_is_served() {
    bounded(async {
        let app = spawn_fake(|_| {}).await;
        let s = spec();
        for (m, path) in spec_routes(&s) {
            let url = app.at(&path.replace("{id}", "nope"));
            let req = match m.as_str() {
                "GET" => app.client.get(url),
                "POST" => app
                    .client
                    .post(url)
                    .header("content-type", "application/json")
                    .body("{}"),
                "DELETE" => app.client.delete(url),
                other => panic!("unexpected method {other}"),
            };
            let r = req.send().await.unwrap();
            let status = r.status().as_u16();
            let body = r.text().await.unwrap();
            let code = serde_json::from_str::<Value>(&body)
                .map(|v| v["error"]["code"].clone())
                .unwrap_or(Value::Null);
            assert!(
                code != "route_not_found" && status != 405,
                "{m} {path}: {status} {body}"
            );
        }
        let served = app.get_text("/openapi.yaml").await;
        assert_eq!(served, uavplan::http::api::health::OPENAPI_YAML);
    })
    .await
}

/// Every `description` (and `summary`) is a whole sentence: a string ending with a full stop
/// (or a closing bracket or code span after one), and no mapping holds a key with a space and
/// no value, which is what an unquoted comma in a `{…}` flow mapping leaves of a description
/// cut off (`{description: A, b.}` is `description: A` plus a key `b.`).
#[test]
fn descriptions_are_whole_sentences() {
    let s = spec();
    fn walk(v: &Value, path: &str, bad: &mut Vec<String>) {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    let p = format!("{path}/{k}");
                    if k.contains(' ') && x.is_null() {
                        bad.push(format!(
                            "{p}: a key with a space and no value (a cut-off text?)"
                        ));
                    }
                    if k == "description" && !path.ends_with("/properties") {
                        match x.as_str().map(str::trim_end) {
                            Some(t)
                                if t.ends_with('.') || t.ends_with(".)") || t.ends_with(".`") => {}
                            Some(t) if t.ends_with(':') || t.ends_with('`') => {}
                            _ => bad.push(format!("{p}: {x}")),
                        }
                    }
                    walk(x, &p, bad);
                }
            }
            Value::Array(a) => a
                .iter()
                .enumerate()
                .for_each(|(i, x)| walk(x, &format!("{path}/{i}"), bad)),
            _ => {}
        }
    }
    let mut bad = vec![];
    walk(&s, "", &mut bad);
    assert!(
        bad.is_empty(),
        "descriptions that are not whole sentences:\n{}",
        bad.join("\n")
    );
}

/// JSON type name of a value, as in a schema's `type`.
fn json_type(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "boolean",
        Value::Number(n) if n.is_i64() || n.is_u64() => "integer",
        Value::Number(_) => "number",
        Value::String(_) => "string",
        Value::Array(_) => "array",
        Value::Object(_) => "object",
    }
}

/// Whether a value's type is allowed by a schema `type` (a name or a list; integer is a number).
fn type_allows(schema_type: &Value, v: &Value) -> bool {
    let t = json_type(v);
    let names: Vec<&str> = match schema_type {
        Value::String(s) => vec![s.as_str()],
        Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
        _ => return true,
    };
    names.contains(&t) || (t == "integer" && names.contains(&"number"))
}

#[tokio::test]
async fn zero_obstacle_responses_match_the_schema_types() {
    bounded(async {
        let s = spec();
        let app = spawn_real().await;
        // `null` for optional fields is accepted alike (origin, solver, obstacles).
        let body = r#"{"start":[0,0],"goal":[10,10],"speed":1,"obstacles":null,"solver":null,"origin":null}"#;
        let id = app.submit(body).await;
        let job = app.wait_status(&id, &["succeeded"]).await;
        let check = |schema: &str, v: &Value| {
            let props = s["components"]["schemas"][schema]["properties"]
                .as_object()
                .unwrap();
            for (k, x) in v.as_object().unwrap() {
                if let Some(t) = props.get(k).and_then(|p| p.get("type")) {
                    assert!(type_allows(t, x), "{schema}.{k} = {x} but the schema says {t}");
                }
            }
        };
        let last = &job["progress"]["last"];
        assert!(last["min_clearance"].is_null(), "no obstacle: {last}");
        check("Progress", last);
        check("Job", &job);
        check("PlanResult", &job["result"]);
        let evs = app.events(&id, None).await.until_final().await;
        for e in evs.iter().filter(|e| e.event == "progress") {
            check("Progress", &e.json());
        }
    })
    .await
}

/// A mission's progress events say their leg, and its result's legs and failure fields are the
/// schema's (every key documented, every type allowed).
#[tokio::test]
async fn mission_progress_and_legs_match_the_schema() {
    bounded(async {
        let s = spec();
        let app = spawn_real().await;
        let id = app.submit(&scenario_text("mission")).await;
        let job = app.wait_status(&id, &["succeeded"]).await;
        let check = |schema: &str, v: &Value| {
            let props = s["components"]["schemas"][schema]["properties"]
                .as_object()
                .unwrap();
            for (k, x) in v.as_object().unwrap() {
                let p = props
                    .get(k)
                    .unwrap_or_else(|| panic!("{schema}.{k} is not in the spec"));
                if let Some(t) = p.get("type") {
                    assert!(
                        type_allows(t, x),
                        "{schema}.{k} = {x} but the schema says {t}"
                    );
                }
            }
        };
        let legs = job["result"]["legs"].as_array().expect("legs");
        assert_eq!(legs.len(), 3);
        for leg in legs {
            check("Leg", leg);
        }
        check("PlanResult", &job["result"]);
        let evs = app.events(&id, None).await.until_final().await;
        let mut seen = vec![];
        for e in evs.iter().filter(|e| e.event == "progress") {
            let p = e.json();
            check("Progress", &p);
            seen.push(
                p["leg"]
                    .as_u64()
                    .expect("a mission's progress says its leg"),
            );
        }
        assert!(
            seen.windows(2).all(|w| w[0] <= w[1]),
            "legs in order: {seen:?}"
        );
        assert_eq!(seen.first(), Some(&0));
        assert_eq!(seen.last(), Some(&2));
    })
    .await
}
