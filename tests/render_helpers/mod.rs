//! Shared fixtures and checkers of the `render_*` tests.
#![allow(dead_code)]

use uavplan::planner::{
    Failure, FailureCode, ObstacleReport, PlanResult, PlanStats, PlanStatus, SolverSettings,
    Strategy, TrajectoryPoint,
};
use uavplan::scenario::{GeoOrigin, ObstacleSpec, Scenario};

pub fn scenario_2d(origin: Option<GeoOrigin>) -> Scenario {
    Scenario {
        name: Some("ex <1> & \"friends\" 'quoted'".into()),
        start: vec![0.0, 0.0],
        goal: vec![10.0, 0.0],
        speed: 2.0,
        obstacles: vec![
            ObstacleSpec::Ellipse {
                center: vec![5.0, 0.0],
                semi_axes: vec![2.0, 2.0],
                rotation: 0.0,
            },
            ObstacleSpec::Ellipse {
                center: vec![7.0, 5.0],
                semi_axes: vec![1.5, 0.75],
                rotation: std::f64::consts::FRAC_PI_4,
            },
        ],
        solver: SolverSettings::default(),
        samples: None,
        origin,
        metadata: None,
        geofences: None,
        frame: Default::default(),
        wind: None,
        waypoints: Vec::new(),
    }
}

/// A path over the top of the circle: y = 3 sin(π x / 10), uniform in the parameter.
pub fn result_2d(samples: usize) -> PlanResult {
    let tf = 7.123456789;
    let trajectory = (0..samples)
        .map(|i| {
            let s = i as f64 / (samples - 1) as f64;
            let x = 10.0 * s;
            let y = 3.0 * (std::f64::consts::PI * s).sin();
            let dy = 3.0 * std::f64::consts::PI * (std::f64::consts::PI * s).cos() / 10.0;
            TrajectoryPoint {
                t: tf * s,
                position: vec![x, y],
                yaw: dy.atan2(1.0),
                pitch: None,
                heading: None,
                course: None,
                ground_speed: None,
                wind: None,
                local_position: None,
            }
        })
        .collect();
    PlanResult {
        name: None,
        status: PlanStatus::Succeeded,
        flight_time: Some(tf),
        path_length: Some(12.3456),
        strategy: Strategy::Sequential,
        dimension: 2,
        trajectory,
        obstacles: vec![
            ObstacleReport {
                n: 12,
                k: 0.0145,
                clearance: Some(0.05),
            },
            ObstacleReport {
                n: 3,
                k: 0.01,
                clearance: Some(1.7),
            },
        ],
        stats: PlanStats {
            mesh_points: 321,
            ode_evals: 4567,
            bc_evals: 89,
            newton_iterations: 42,
            bvp_solves: 15,
            wall_time_ms: 123.4,
            ..Default::default()
        },
        failure: None,
        lower_bound: Some(6.9),
        optimality_gap: Some(0.0324),
        lower_bound_kind: None,
        geofences: None,
        alternatives: None,
        best_so_far: None,
        metadata: None,
        candidate: None,
        legs: None,
        left_wind_grid: None,
    }
}

pub fn scenario_3d(origin: Option<GeoOrigin>) -> Scenario {
    Scenario {
        name: Some("three-d".into()),
        start: vec![0.0, 0.0, 0.0],
        goal: vec![6.0, 6.0, 0.0],
        speed: 1.0,
        obstacles: vec![
            ObstacleSpec::Ellipsoid {
                center: vec![3.0, 3.0, -0.5],
                semi_axes: vec![1.5, 1.5, 2.0],
            },
            ObstacleSpec::Cylinder {
                center: vec![1.0, 4.5],
                semi_axes: vec![0.8, 0.8],
                rotation: 0.0,
            },
            ObstacleSpec::Cylinder {
                center: vec![5.0, 1.5],
                semi_axes: vec![1.0, 0.5],
                rotation: 0.3,
            },
        ],
        solver: SolverSettings::default(),
        samples: None,
        origin,
        metadata: None,
        geofences: None,
        frame: Default::default(),
        wind: None,
        waypoints: Vec::new(),
    }
}

/// A straight xy diagonal that climbs over the ellipsoid: z = 2 sin(π s).
pub fn result_3d(samples: usize) -> PlanResult {
    let tf = 9.87654321;
    let trajectory = (0..samples)
        .map(|i| {
            let s = i as f64 / (samples - 1) as f64;
            let z = 2.0 * (std::f64::consts::PI * s).sin();
            let dz = 2.0 * std::f64::consts::PI * (std::f64::consts::PI * s).cos();
            TrajectoryPoint {
                t: tf * s,
                position: vec![6.0 * s, 6.0 * s, z],
                yaw: std::f64::consts::FRAC_PI_4,
                pitch: Some(dz.atan2(6.0 * 2f64.sqrt())),
                heading: None,
                course: None,
                ground_speed: None,
                wind: None,
                local_position: None,
            }
        })
        .collect();
    PlanResult {
        name: Some("three-d".into()),
        status: PlanStatus::Succeeded,
        flight_time: Some(tf),
        path_length: Some(9.5),
        strategy: Strategy::Simultaneous,
        dimension: 3,
        trajectory,
        obstacles: vec![
            ObstacleReport {
                n: 5,
                k: 0.01,
                clearance: Some(0.1),
            };
            3
        ],
        stats: PlanStats::default(),
        failure: None,
        lower_bound: None,
        optimality_gap: None,
        lower_bound_kind: None,
        geofences: None,
        alternatives: None,
        best_so_far: None,
        metadata: None,
        candidate: None,
        legs: None,
        left_wind_grid: None,
    }
}

pub fn failed_result() -> PlanResult {
    PlanResult {
        name: None,
        status: PlanStatus::Failed,
        flight_time: None,
        path_length: None,
        strategy: Strategy::Global,
        dimension: 2,
        trajectory: vec![],
        obstacles: vec![],
        stats: PlanStats::default(),
        failure: Some(Failure {
            code: FailureCode::BvpFailed,
            reason: "BVP did not converge at step 7 <n=7> & k=0.01".into(),
            continuation_step: Some(7),
            obstacle: Some(1),
            leg: None,
        }),
        lower_bound: None,
        optimality_gap: None,
        lower_bound_kind: None,
        geofences: None,
        alternatives: None,
        best_so_far: None,
        metadata: None,
        candidate: None,
        legs: None,
        left_wind_grid: None,
    }
}

// ---------------------------------------------------------------- a tiny XML parser

#[derive(Debug, Clone)]
pub struct Element {
    pub name: String,
    pub attrs: Vec<(String, String)>,
    pub children: Vec<Element>,
    /// Concatenated, unescaped character data directly inside this element.
    pub text: String,
}

impl Element {
    pub fn attr(&self, k: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.as_str())
    }
    pub fn walk<'a>(&'a self, out: &mut Vec<&'a Element>) {
        out.push(self);
        for c in &self.children {
            c.walk(out);
        }
    }
    pub fn all(&self) -> Vec<&Element> {
        let mut v = Vec::new();
        self.walk(&mut v);
        v
    }
    pub fn find_id(&self, id: &str) -> Option<&Element> {
        self.all().into_iter().find(|e| e.attr("id") == Some(id))
    }
    /// All text inside, recursively.
    pub fn deep_text(&self) -> String {
        let mut s = self.text.clone();
        for c in &self.children {
            s.push_str(&c.deep_text());
        }
        s
    }
    pub fn has_class(&self, c: &str) -> bool {
        self.attr("class")
            .map(|v| v.split_whitespace().any(|x| x == c))
            .unwrap_or(false)
    }
}

fn unescape(s: &str) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = s;
    while let Some(i) = rest.find('&') {
        out.push_str(&rest[..i]);
        let end = rest[i..]
            .find(';')
            .ok_or_else(|| format!("unterminated entity in {s:?}"))?;
        let ent = &rest[i + 1..i + end];
        let ch = match ent {
            "amp" => '&',
            "lt" => '<',
            "gt" => '>',
            "quot" => '"',
            "apos" => '\'',
            e if e.starts_with("#x") => char::from_u32(
                u32::from_str_radix(&e[2..], 16).map_err(|_| format!("bad entity &{e};"))?,
            )
            .ok_or("bad char ref")?,
            e if e.starts_with('#') => {
                char::from_u32(e[1..].parse().map_err(|_| format!("bad entity &{e};"))?)
                    .ok_or("bad char ref")?
            }
            e => return Err(format!("unknown entity &{e};")),
        };
        out.push(ch);
        rest = &rest[i + end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

fn is_name_char(c: char) -> bool {
    c.is_alphanumeric() || matches!(c, '-' | '_' | ':' | '.')
}

/// Parse a well-formed XML document (prolog, comments, elements, attributes, text, entity
/// references). Errors on anything malformed: unbalanced tags, raw `<` or bad `&` in text or
/// attributes, duplicate attributes, text outside the root, several roots, forbidden control
/// characters.
pub fn parse_xml(doc: &str) -> Result<Element, String> {
    for c in doc.chars() {
        if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') {
            return Err(format!("forbidden control character U+{:04X}", c as u32));
        }
    }
    let mut s = doc;
    if let Some(r) = s.strip_prefix("<?xml") {
        let end = r.find("?>").ok_or("unterminated prolog")?;
        s = &r[end + 2..];
    }
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    while !s.is_empty() {
        if let Some(r) = s.strip_prefix("<!--") {
            let end = r.find("-->").ok_or("unterminated comment")?;
            s = &r[end + 3..];
        } else if let Some(r) = s.strip_prefix("</") {
            let end = r.find('>').ok_or("unterminated end tag")?;
            let name = r[..end].trim();
            let el = stack
                .pop()
                .ok_or(format!("end tag </{name}> without start"))?;
            if el.name != name {
                return Err(format!("mismatched </{name}>, open <{}>", el.name));
            }
            s = &r[end + 1..];
            match stack.last_mut() {
                Some(p) => p.children.push(el),
                None => {
                    if root.is_some() {
                        return Err("several root elements".into());
                    }
                    root = Some(el);
                }
            }
        } else if let Some(r) = s.strip_prefix('<') {
            let name_len = r.find(|c: char| !is_name_char(c)).unwrap_or(r.len());
            if name_len == 0 {
                return Err(format!("bad tag start near {:?}", &r[..r.len().min(20)]));
            }
            let name = r[..name_len].to_string();
            let mut r = &r[name_len..];
            let mut attrs: Vec<(String, String)> = Vec::new();
            let self_closing;
            loop {
                r = r.trim_start();
                if let Some(rr) = r.strip_prefix("/>") {
                    self_closing = true;
                    r = rr;
                    break;
                }
                if let Some(rr) = r.strip_prefix('>') {
                    self_closing = false;
                    r = rr;
                    break;
                }
                let an = r.find(|c: char| !is_name_char(c)).unwrap_or(r.len());
                if an == 0 {
                    return Err(format!(
                        "bad attribute in <{name}> near {:?}",
                        &r[..r.len().min(20)]
                    ));
                }
                let aname = r[..an].to_string();
                r = r[an..].trim_start();
                r = r
                    .strip_prefix('=')
                    .ok_or(format!("attribute {aname} without ="))?;
                r = r.trim_start();
                let q = r.chars().next().ok_or("eof in attribute")?;
                if q != '"' && q != '\'' {
                    return Err(format!("unquoted attribute {aname}"));
                }
                let rr = &r[1..];
                let end = rr.find(q).ok_or("unterminated attribute")?;
                let raw = &rr[..end];
                if raw.contains('<') {
                    return Err(format!("raw < in attribute {aname}"));
                }
                if attrs.iter().any(|(n, _)| *n == aname) {
                    return Err(format!("duplicate attribute {aname}"));
                }
                attrs.push((aname, unescape(raw)?));
                r = &rr[end + 1..];
            }
            s = r;
            let el = Element {
                name,
                attrs,
                children: vec![],
                text: String::new(),
            };
            if self_closing {
                match stack.last_mut() {
                    Some(p) => p.children.push(el),
                    None => {
                        if root.is_some() {
                            return Err("several root elements".into());
                        }
                        root = Some(el)
                    }
                }
            } else {
                stack.push(el);
            }
        } else {
            let end = s.find('<').unwrap_or(s.len());
            let raw = &s[..end];
            if raw.contains("]]>") {
                return Err("]]> in text".into());
            }
            let text = unescape(raw)?;
            match stack.last_mut() {
                Some(p) => p.text.push_str(&text),
                None => {
                    if !text.trim().is_empty() {
                        return Err(format!("text outside the root: {text:?}"));
                    }
                }
            }
            s = &s[end..];
        }
    }
    if let Some(e) = stack.last() {
        return Err(format!("unclosed <{}>", e.name));
    }
    root.ok_or_else(|| "no root element".into())
}
