//! Fleet exports of a plan: CSV, GeoJSON (RFC 7946) and QGroundControl `.plan`.
//!
//! Geo-referencing: when `scenario.origin` is set, scenario coordinates are local
//! east-north-up **metres** around that origin (x = east, y = north, z = up), and the speed is
//! in metres per second; they are converted exactly to WGS84 (see [`crate::geo::geodesy`]).
//!
//! * [`geojson`] without an origin cannot produce WGS84 coordinates: it exports the local
//!   coordinates unchanged and says so, visibly, in a top-level foreign member
//!   `"uavplan": {"frame": "local", "warning": …}` and in every feature's
//!   `properties.frame = "local"` (RFC 7946 forbids `crs` and a top-level `properties`, so
//!   these are the places a reader can look). Such a file is *not* valid RFC 7946 geography;
//!   use [`geojson_strict`] to get an [`ExportError`] naming `origin` instead.
//! * [`qgc_plan`] requires an origin (error on the field `origin`).
use serde::Serialize;
use serde_json::{json, Map, Value};

use super::{outline_polygon, xy_ellipse, OUTLINE_VERTICES};
use crate::geo::geodesy::{enu_to_geodetic, Geodetic};
use crate::planner::{PlanResult, PlanStatus};
use crate::scenario::{GeoOrigin, ObstacleSpec, Scenario};

/// An export that cannot be produced: which input field is responsible, and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, Serialize)]
#[error("{field}: {message}")]
pub struct ExportError {
    /// The offending field, e.g. `origin`, `waypoint_count`, `trajectory`, `status`.
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

impl ExportError {
    /// An error on `field` saying `message`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }
}

fn dimension(result: &PlanResult) -> usize {
    if result.dimension == 2 || result.dimension == 3 {
        result.dimension
    } else {
        result
            .trajectory
            .first()
            .map(|p| p.local().len())
            .unwrap_or(2)
    }
}

fn num(v: f64) -> String {
    // Shortest representation that round-trips; no exponent surprises for CSV readers that
    // accept them anyway ("1e-7" is valid in every mainstream CSV number parser).
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// The trajectory as CSV: header `t,x,y,yaw` (2D) or `t,x,y,z,yaw,pitch` (3D), one row per
/// sample, `\n` line endings, numbers in shortest round-trip form (a missing or non-finite value
/// is an empty field). With a wind the columns `heading,course,ground_speed,wind_x,wind_y`
/// (`,wind_z` in 3D) follow.
pub fn csv(result: &PlanResult) -> String {
    let three = dimension(result) == 3;
    let windy = result.trajectory.iter().any(|p| p.heading.is_some());
    let mut out = String::with_capacity(64 * (result.trajectory.len() + 1));
    out.push_str(if three {
        "t,x,y,z,yaw,pitch"
    } else {
        "t,x,y,yaw"
    });
    if windy {
        out.push_str(",heading,course,ground_speed,wind_x,wind_y");
        if three {
            out.push_str(",wind_z");
        }
    }
    out.push('\n');
    let get = |p: &[f64], i: usize| p.get(i).copied().unwrap_or(f64::NAN);
    for p in &result.trajectory {
        let mut row = vec![num(p.t), num(get(p.local(), 0)), num(get(p.local(), 1))];
        if three {
            row.push(num(get(p.local(), 2)));
        }
        row.push(num(p.yaw));
        if three {
            row.push(p.pitch.map(num).unwrap_or_default());
        }
        if windy {
            for v in [p.heading, p.course, p.ground_speed] {
                row.push(v.map(num).unwrap_or_default());
            }
            let w = p.wind.as_deref().unwrap_or(&[]);
            for i in 0..2 + three as usize {
                row.push(w.get(i).copied().map(num).unwrap_or_default());
            }
        }
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// A GeoJSON position: `[lon, lat(, alt)]` with an origin, the local coordinates without.
fn position(origin: Option<&GeoOrigin>, p: &[f64], with_alt: bool) -> Value {
    let x = p.first().copied().unwrap_or(0.0);
    let y = p.get(1).copied().unwrap_or(0.0);
    let z = p.get(2).copied();
    match origin {
        Some(o) => {
            let g = enu_to_geodetic(o, [x, y, z.unwrap_or(0.0)]);
            if with_alt {
                json!([g.lon, g.lat, g.alt])
            } else {
                json!([g.lon, g.lat])
            }
        }
        None => match (with_alt, z) {
            (true, Some(z)) => json!([x, y, z]),
            _ => json!([x, y]),
        },
    }
}

fn status_str(s: PlanStatus) -> &'static str {
    match s {
        PlanStatus::Succeeded => "succeeded",
        PlanStatus::Failed => "failed",
    }
}

/// The plan as an RFC 7946 FeatureCollection: one `LineString` feature for the trajectory
/// (`properties`: `kind = "trajectory"`, `flight_time`, `strategy`, `status`, `path_length`,
/// `name`, `failure`, `frame`, with a wind `ground_speed` per vertex; geometry `null` when fewer
/// than 2 samples exist) and one
/// `Polygon` feature per obstacle, in input order (`properties`: `kind = "obstacle"`, `index`,
/// `type`, `center`, `semi_axes`, `rotation`, the solver's `N`, `k`, `clearance` when reported;
/// ellipsoids add `z_min`/`z_max` (local) and, with an origin, `alt_min`/`alt_max`
/// (ellipsoidal metres); cylinders have `vertical_extent = "unbounded"`); then, for a mission,
/// one `Point` feature per waypoint (`properties`: `kind = "waypoint"`, `index`, `t` the time
/// the trajectory passes it, `frame`). The trajectory is the whole mission's.
///
/// Obstacle rings are the horizontal outline (ellipsoids: the largest cross-section), sampled
/// with [`OUTLINE_VERTICES`] vertices on a polygon that circumscribes the true ellipse, closed,
/// counterclockwise (right-hand rule). With an origin, positions are `[lon, lat]` (`[lon, lat,
/// alt]` for the 3D trajectory, alt = WGS84 ellipsoidal height); without, see the module docs.
///
/// Known limitation: geometry crossing the antimeridian is not split.
pub fn geojson(scenario: &Scenario, result: &PlanResult) -> Value {
    let origin = scenario.origin.as_ref();
    let three = dimension(result) == 3;
    let frame = if origin.is_some() { "wgs84" } else { "local" };
    let mut features = Vec::with_capacity(1 + scenario.obstacles.len());

    features.push(trajectory_feature(scenario, result, origin, three, frame));
    for (i, ob) in scenario.obstacles.iter().enumerate() {
        features.push(obstacle_feature(ob, i, result, origin, frame));
    }
    for (i, w) in scenario.waypoints.iter().enumerate() {
        let t = result
            .legs
            .as_ref()
            .and_then(|l| l.get(i + 1))
            .map(|l| l.t_start);
        features.push(json!({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": position(origin, w, three)},
            "properties": {"kind": "waypoint", "index": i, "t": t, "frame": frame},
        }));
    }

    let meta = match origin {
        Some(o) => json!({
            "frame": "wgs84",
            "origin": {"lat": o.lat, "lon": o.lon, "alt": o.alt},
            "note": "positions converted from local east-north-up metres around origin; altitudes are WGS84 ellipsoidal heights",
        }),
        None => json!({
            "frame": "local",
            "warning": "scenario has no origin: coordinates are the scenario's local x, y(, z), NOT WGS84 longitude/latitude; set scenario.origin for a geo-referenced export",
        }),
    };
    json!({"type": "FeatureCollection", "uavplan": meta, "features": features})
}

/// The trajectory as a `LineString` feature (geometry `null` with fewer than 2 samples).
fn trajectory_feature(
    scenario: &Scenario,
    result: &PlanResult,
    origin: Option<&GeoOrigin>,
    three: bool,
    frame: &str,
) -> Value {
    let coords: Vec<Value> = result
        .trajectory
        .iter()
        .map(|p| position(origin, p.local(), three))
        .collect();
    let geometry = if coords.len() >= 2 {
        json!({"type": "LineString", "coordinates": coords})
    } else {
        Value::Null
    };
    let mut props = Map::new();
    props.insert("kind".into(), json!("trajectory"));
    props.insert(
        "name".into(),
        json!(result.name.as_ref().or(scenario.name.as_ref())),
    );
    props.insert("status".into(), json!(status_str(result.status)));
    props.insert("strategy".into(), json!(result.strategy.as_str()));
    props.insert("flight_time".into(), json!(result.flight_time));
    props.insert("path_length".into(), json!(result.path_length));
    props.insert("dimension".into(), json!(three as usize + 2));
    props.insert("samples".into(), json!(result.trajectory.len()));
    if let Some(f) = &result.failure {
        props.insert("failure".into(), json!(f.reason));
    }
    if let Some(lb) = result.lower_bound {
        props.insert("lower_bound".into(), json!(lb));
    }
    if result.trajectory.iter().any(|p| p.ground_speed.is_some()) {
        let gs: Vec<Option<f64>> = result.trajectory.iter().map(|p| p.ground_speed).collect();
        props.insert("ground_speed".into(), json!(gs));
    }
    props.insert("frame".into(), json!(frame));
    json!({"type": "Feature", "geometry": geometry, "properties": props})
}

/// Obstacle `i` as a `Polygon` feature of its horizontal outline.
fn obstacle_feature(
    ob: &ObstacleSpec,
    i: usize,
    result: &PlanResult,
    origin: Option<&GeoOrigin>,
    frame: &str,
) -> Value {
    let zc = match ob {
        ObstacleSpec::Ellipsoid { center, .. } => center[2],
        ObstacleSpec::Ellipse { .. } | ObstacleSpec::Cylinder { .. } => 0.0,
    };
    let mut ring: Vec<Value> = outline_polygon(ob, OUTLINE_VERTICES)
        .iter()
        .map(|v| position(origin, &[v[0], v[1], zc], false))
        .collect();
    ring.push(ring[0].clone());
    let (c, _, rot) = xy_ellipse(ob);
    let mut props = Map::new();
    props.insert("kind".into(), json!("obstacle"));
    props.insert("index".into(), json!(i));
    props.insert("type".into(), json!(ob.kind()));
    props.insert("center".into(), json!(ob.center()));
    props.insert("semi_axes".into(), json!(ob.semi_axes()));
    props.insert("rotation".into(), json!(rot));
    match ob {
        ObstacleSpec::Ellipsoid { semi_axes, .. } => {
            let (lo, hi) = (zc - semi_axes[2], zc + semi_axes[2]);
            props.insert("z_min".into(), json!(lo));
            props.insert("z_max".into(), json!(hi));
            if let Some(o) = origin {
                let g = |z: f64| enu_to_geodetic(o, [c[0], c[1], z]).alt;
                props.insert("alt_min".into(), json!(g(lo)));
                props.insert("alt_max".into(), json!(g(hi)));
            }
        }
        ObstacleSpec::Cylinder { .. } => {
            props.insert("vertical_extent".into(), json!("unbounded"));
        }
        ObstacleSpec::Ellipse { .. } => {}
    }
    if let Some(r) = result.obstacles.get(i) {
        props.insert("N".into(), json!(r.n));
        props.insert("k".into(), json!(r.k));
        props.insert("clearance".into(), json!(r.clearance));
    }
    props.insert("frame".into(), json!(frame));
    json!({
        "type": "Feature",
        "geometry": {"type": "Polygon", "coordinates": [ring]},
        "properties": props,
    })
}

/// [`geojson`], but refuses (error on the field `origin`) to produce a local-frame file.
pub fn geojson_strict(scenario: &Scenario, result: &PlanResult) -> Result<Value, ExportError> {
    if scenario.origin.is_none() {
        return Err(ExportError::new(
            "origin",
            "GeoJSON (RFC 7946) coordinates are WGS84: the scenario needs an origin {lat, lon, alt} to geo-reference its local east-north-up metres",
        ));
    }
    Ok(geojson(scenario, result))
}

/// Options of the QGroundControl export.
#[derive(Clone, Debug, PartialEq)]
pub struct QgcOptions {
    /// `MAV_AUTOPILOT` of the mission. Default 12 (PX4); 3 = ArduPilot.
    pub firmware_type: u32,
    /// `MAV_TYPE` of the mission. Default 2 (quadrotor).
    pub vehicle_type: u32,
    /// Altitude above home (m) of every waypoint of a 2D plan. Default 30.
    pub altitude_2d: f64,
    /// Prepend a `MAV_CMD_NAV_TAKEOFF` (22) at the start to this altitude above home (m).
    /// Default `None`: no takeoff item (the mission is the planned path only; the vehicle is
    /// assumed airborne at the start, or the autopilot inserts its own takeoff).
    pub takeoff_altitude: Option<f64>,
    /// Waypoint acceptance radius (m), `param2`. Default 0 (the autopilot's default).
    pub acceptance_radius: f64,
    /// Hover speed (m/s). Default `None`: the scenario speed.
    pub hover_speed: Option<f64>,
}

impl Default for QgcOptions {
    fn default() -> Self {
        Self {
            firmware_type: 12,
            vehicle_type: 2,
            altitude_2d: 30.0,
            takeoff_altitude: None,
            acceptance_radius: 0.0,
            hover_speed: None,
        }
    }
}

/// `MAV_CMD_NAV_WAYPOINT`.
pub const MAV_CMD_NAV_WAYPOINT: u32 = 16;
/// `MAV_CMD_NAV_TAKEOFF`.
pub const MAV_CMD_NAV_TAKEOFF: u32 = 22;
/// `MAV_FRAME_GLOBAL_RELATIVE_ALT`.
pub const MAV_FRAME_GLOBAL_RELATIVE_ALT: u32 = 3;

/// Indices of `count` samples out of `n`, evenly spread, first and last included, increasing.
pub fn thin_indices(n: usize, count: usize) -> Vec<usize> {
    if n == 0 {
        return vec![];
    }
    let count = count.clamp(2.min(n), n);
    if count == 1 {
        return vec![0];
    }
    let mut idx: Vec<usize> = (0..count)
        .map(|i| ((i as f64) * (n - 1) as f64 / (count - 1) as f64).round() as usize)
        .collect();
    idx.dedup();
    idx
}

/// Compass heading (deg, clockwise from north, in [0, 360)) of a math yaw (rad, from east,
/// counterclockwise); `None` when not finite.
pub fn heading_deg(yaw: f64) -> Option<f64> {
    if !yaw.is_finite() {
        return None;
    }
    let h = (90.0 - yaw.to_degrees()).rem_euclid(360.0);
    Some(if h >= 360.0 { 0.0 } else { h })
}

fn nullable(v: Option<f64>) -> Value {
    match v {
        Some(x) if x.is_finite() => json!(x),
        _ => Value::Null,
    }
}

/// [`qgc_plan_with`] with [`QgcOptions::default`].
pub fn qgc_plan(
    scenario: &Scenario,
    result: &PlanResult,
    waypoint_count: usize,
) -> Result<Value, ExportError> {
    qgc_plan_with(scenario, result, waypoint_count, &QgcOptions::default())
}

/// A QGroundControl `.plan` (file version 1, mission version 2) flying the trajectory.
///
/// * Requires `scenario.origin` (error on `origin`), a succeeded result (error on `status`),
///   ≥ 2 trajectory samples (`trajectory`) and `waypoint_count ≥ 2` (`waypoint_count`).
/// * Mission items: optional takeoff ([`QgcOptions::takeoff_altitude`]), then
///   `min(waypoint_count, samples)` `SimpleItem` waypoints (command 16, frame 3 =
///   relative to home) at trajectory samples evenly spread in time; the first is exactly the
///   scenario's start and the last its goal. A mission (`waypoints`, a result with `legs`)
///   adds an item at exactly each of its waypoints, in time order among the others (the
///   waypoints' samples already picked are not repeated). `params` = `[hold 0, acceptance radius, pass
///   radius 0, yaw, lat, lon, alt]`, yaw = the trajectory's heading at that sample in compass
///   degrees. Altitude: 3D: WGS84 ellipsoidal height of the point minus the origin's; 2D:
///   [`QgcOptions::altitude_2d`]. `doJumpId` counts from 1.
/// * `plannedHomePosition` = the origin `[lat, lon, alt]`; `cruiseSpeed` = the scenario speed.
/// * Geofence: every obstacle is an exclusion zone (`inclusion: false`): circular ellipses and
///   cylinders (`a == b`) as `circles` (exact radius, metres); other ellipses, cylinders and
///   every ellipsoid (its largest horizontal cross-section; QGC fences have no altitude
///   bounds, so this is conservative) as `polygons` of [`OUTLINE_VERTICES`] `[lat, lon]`
///   vertices circumscribing the outline, clockwise, not closed (QGC's convention).
/// * No rally points.
pub fn qgc_plan_with(
    scenario: &Scenario,
    result: &PlanResult,
    waypoint_count: usize,
    opts: &QgcOptions,
) -> Result<Value, ExportError> {
    let origin = exportable(scenario, result, waypoint_count, opts)?;
    let items = mission_items(scenario, result, origin, waypoint_count, opts);
    let (circles, polygons) = geofence(scenario, origin);
    Ok(json!({
        "fileType": "Plan",
        "version": 1,
        "groundStation": "QGroundControl",
        "mission": {
            "version": 2,
            "firmwareType": opts.firmware_type,
            "vehicleType": opts.vehicle_type,
            "globalPlanAltitudeMode": 1,
            "cruiseSpeed": scenario.speed,
            "hoverSpeed": opts.hover_speed.unwrap_or(scenario.speed),
            "plannedHomePosition": [origin.lat, origin.lon, origin.alt],
            "items": items,
        },
        "geoFence": {"version": 2, "circles": circles, "polygons": polygons},
        "rallyPoints": {"version": 2, "points": []},
    }))
}

/// The origin of a plan that can be exported as a mission, or the field that prevents it.
fn exportable<'a>(
    scenario: &'a Scenario,
    result: &PlanResult,
    waypoint_count: usize,
    opts: &QgcOptions,
) -> Result<&'a GeoOrigin, ExportError> {
    let origin = scenario.origin.as_ref().ok_or_else(|| {
        ExportError::new(
            "origin",
            "a QGroundControl plan needs a geodetic origin {lat, lon, alt} for the scenario's local east-north-up metres",
        )
    })?;
    if result.status != PlanStatus::Succeeded {
        return Err(ExportError::new(
            "status",
            "only a succeeded plan can be exported as a mission",
        ));
    }
    if result.trajectory.len() < 2 {
        return Err(ExportError::new(
            "trajectory",
            format!("needs at least 2 samples, got {}", result.trajectory.len()),
        ));
    }
    if waypoint_count < 2 {
        return Err(ExportError::new(
            "waypoint_count",
            format!("must be at least 2 (start and goal), got {waypoint_count}"),
        ));
    }
    if !opts.altitude_2d.is_finite() {
        return Err(ExportError::new("altitude_2d", "must be finite"));
    }
    Ok(origin)
}

/// The mission's `SimpleItem`s: the optional takeoff, then the waypoints.
fn mission_items(
    scenario: &Scenario,
    result: &PlanResult,
    origin: &GeoOrigin,
    waypoint_count: usize,
    opts: &QgcOptions,
) -> Vec<Value> {
    let three = dimension(result) == 3;
    let traj = &result.trajectory;
    let stops = mission_stops(scenario, result);
    let mut idx = thin_indices(traj.len(), waypoint_count);
    if !stops.is_empty() {
        idx.extend(stops.iter().map(|&(i, _)| i));
        idx.sort_unstable();
        idx.dedup();
    }
    let home_alt = origin.alt;
    // The geodetic point and its altitude above home (3D) or the fixed 2D altitude.
    let locate = |p: &[f64]| -> (Geodetic, f64) {
        let z = if three {
            p.get(2).copied().unwrap_or(0.0)
        } else {
            0.0
        };
        let g = enu_to_geodetic(origin, [p[0], p[1], z]);
        let rel = if three {
            g.alt - home_alt
        } else {
            opts.altitude_2d
        };
        (g, rel)
    };

    let mut items = Vec::with_capacity(idx.len() + 1);
    let mut jump = 1;
    if let Some(h) = opts.takeoff_altitude {
        let (g, _) = locate(&scenario.start);
        items.push(json!({
            "type": "SimpleItem",
            "autoContinue": true,
            "command": MAV_CMD_NAV_TAKEOFF,
            "doJumpId": jump,
            "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
            "params": [0.0, 0.0, 0.0, Value::Null, g.lat, g.lon, h],
        }));
        jump += 1;
    }
    let last = idx.len() - 1;
    for (k, &i) in idx.iter().enumerate() {
        let stop = stops.iter().find(|&&(j, _)| j == i).map(|&(_, w)| w);
        let p: &[f64] = if k == 0 {
            &scenario.start
        } else if k == last {
            &scenario.goal
        } else {
            stop.unwrap_or(traj[i].local())
        };
        let (g, rel) = locate(p);
        items.push(json!({
            "type": "SimpleItem",
            "autoContinue": true,
            "command": MAV_CMD_NAV_WAYPOINT,
            "doJumpId": jump,
            "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
            "params": [
                0.0,
                opts.acceptance_radius,
                0.0,
                nullable(heading_deg(traj[i].yaw)),
                g.lat,
                g.lon,
                rel
            ],
        }));
        jump += 1;
    }
    items
}

/// A mission's waypoints with the trajectory sample at each (the first of its outgoing leg,
/// at that leg's `t_start`); empty without `legs`.
fn mission_stops<'a>(scenario: &'a Scenario, result: &PlanResult) -> Vec<(usize, &'a [f64])> {
    let legs = result.legs.as_deref().unwrap_or_default();
    let traj = &result.trajectory;
    legs.iter()
        .skip(1)
        .zip(&scenario.waypoints)
        .map(|(leg, w)| (traj.partition_point(|p| p.t < leg.t_start), w.as_slice()))
        .filter(|&(i, _)| i < traj.len())
        .collect()
}

/// The geofence's exclusion `circles` (round ellipses and cylinders) and `polygons` (the rest).
fn geofence(scenario: &Scenario, origin: &GeoOrigin) -> (Vec<Value>, Vec<Value>) {
    let mut circles = Vec::new();
    let mut polygons = Vec::new();
    for ob in &scenario.obstacles {
        let (c, ax, _) = xy_ellipse(ob);
        let round = matches!(
            ob,
            ObstacleSpec::Ellipse { .. } | ObstacleSpec::Cylinder { .. }
        ) && (ax[0] - ax[1]).abs() <= 1e-12 * ax[0].max(ax[1]);
        if round {
            let g = enu_to_geodetic(origin, [c[0], c[1], 0.0]);
            circles.push(json!({
                "circle": {"center": [g.lat, g.lon], "radius": ax[0]},
                "inclusion": false,
                "version": 1,
            }));
        } else {
            let zc = match ob {
                ObstacleSpec::Ellipsoid { center, .. } => center[2],
                ObstacleSpec::Ellipse { .. } | ObstacleSpec::Cylinder { .. } => 0.0,
            };
            let pts: Vec<Value> = outline_polygon(ob, OUTLINE_VERTICES)
                .iter()
                .rev()
                .map(|v| {
                    let g = enu_to_geodetic(origin, [v[0], v[1], zc]);
                    json!([g.lat, g.lon])
                })
                .collect();
            polygons.push(json!({"polygon": pts, "inclusion": false, "version": 1}));
        }
    }
    (circles, polygons)
}
