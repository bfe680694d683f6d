//! The request schema (`api/openapi.yaml`, `SolverSettings`) and the README's settings table
//! against the one definition of each solver setting, `uavplan::setting::SOLVER`: the same
//! names, types, ranges and defaults, and the same strategy names.
use serde_json::Value;
use uavplan::scenario::Strategy;
use uavplan::setting::{SettingDef, SOLVER};

fn read(path: &str) -> String {
    std::fs::read_to_string(format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))).expect(path)
}

fn solver_schema() -> Value {
    let spec: Value = serde_norway::from_str(&read("api/openapi.yaml")).expect("YAML");
    spec["components"]["schemas"]["SolverSettings"]["properties"].clone()
}

fn def(name: &str) -> Option<&'static SettingDef> {
    SOLVER.iter().find(|d| d.name == name)
}

fn has_type(p: &Value, t: &str) -> bool {
    match &p["type"] {
        Value::String(s) => s == t,
        Value::Array(a) => a.iter().any(|x| x == t),
        _ => false,
    }
}

#[test]
fn the_request_schema_gives_each_setting_its_one_range_and_default() {
    let props = solver_schema();
    let props = props.as_object().expect("SolverSettings.properties");
    for d in SOLVER {
        let p = props
            .get(d.name)
            .unwrap_or_else(|| panic!("{} not in the schema", d.name));
        let r = &d.range;
        let kind = if r.integer { "integer" } else { "number" };
        assert!(has_type(p, kind), "{}: type {kind}", d.name);
        let (bound, other) = if r.min_open {
            ("exclusiveMinimum", "minimum")
        } else {
            ("minimum", "exclusiveMinimum")
        };
        assert_eq!(p[bound].as_f64(), Some(r.min), "{}: {bound}", d.name);
        assert!(p.get(other).is_none(), "{}: {other}", d.name);
        assert_eq!(p["maximum"].as_f64(), Some(r.max), "{}: maximum", d.name);
        assert_eq!(
            p.get("default").and_then(Value::as_f64),
            d.default,
            "{}",
            d.name
        );
        if let Some(at_most) = r.at_most {
            let text = p["description"].as_str().unwrap_or_default();
            assert!(text.contains(&format!("At most `{at_most}`")), "{}", d.name);
        }
    }
    // Every number of the schema is defined.
    for (name, p) in props {
        if has_type(p, "number") || has_type(p, "integer") {
            assert!(
                def(name).is_some(),
                "{name} has no definition in setting::SOLVER"
            );
        }
    }
    let names: Vec<&str> = Strategy::ALL.iter().map(|s| s.as_str()).collect();
    let listed: Vec<&str> = props["strategy"]["enum"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(listed, names);
    assert_eq!(props["strategy"]["default"], Strategy::default().as_str());
}

/// The numbers inside the first `` `[a, b]` `` or `` `(a, b]` `` of `text`.
fn range_in(text: &str) -> Option<(bool, f64, f64)> {
    let start = 1 + text.find("`[").or_else(|| text.find("`("))?;
    let open = text[start..].starts_with('(');
    let end = start + text[start..].find(']')?;
    let (a, b) = text[start + 1..end].split_once(',')?;
    Some((open, a.trim().parse().ok()?, b.trim().parse().ok()?))
}

#[test]
fn the_readme_table_gives_each_setting_its_one_default_and_range() {
    let readme = read("README.md");
    let table = readme
        .split("| field | default | meaning |")
        .nth(1)
        .expect("the settings table");
    let mut seen = Vec::new();
    for row in table.lines().skip(2).take_while(|l| l.starts_with('|')) {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let (names, defaults, meaning) = (cells[1], cells[2], cells[3]);
        let names: Vec<&str> = names.split(", ").map(|n| n.trim_matches('`')).collect();
        let defaults: Vec<&str> = defaults.split(", ").collect();
        for (name, default) in names.iter().zip(&defaults) {
            let Some(d) = def(name) else { continue };
            seen.push(d.name);
            if let Some(v) = d.default {
                let given: f64 = default.trim_matches('`').parse().unwrap_or(f64::NAN);
                assert_eq!(given, v, "README default of {name}");
            }
        }
        if let ([name], Some((open, lo, hi))) = (names.as_slice(), range_in(meaning)) {
            if let Some(d) = def(name) {
                assert_eq!((open, lo, hi), (d.range.min_open, d.range.min, d.range.max));
            }
        }
    }
    for d in SOLVER {
        assert!(
            seen.contains(&d.name),
            "{} is not in the README's table",
            d.name
        );
    }
}
