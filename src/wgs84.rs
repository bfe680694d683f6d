//! Scenarios in WGS84 (`"frame": "wgs84"`): positions `[lon, lat]` or `[lon, lat, alt_m]` in
//! GeoJSON order, semi-axes in metres, rotations counterclockwise from east. The plan is made
//! in the local east-north-up frame at `origin` (default: the start) with the exact
//! conversions of [`crate::geodesy`], and its positions are given back in lon/lat.
use serde::{Deserialize, Serialize};

use crate::geodesy::{enu_to_geodetic, geodetic_to_enu, Geodetic};
use crate::planner::{PlanResult, TrajectoryPoint};
use crate::scenario::{GeoOrigin, Scenario};
use crate::scenario::{ObstacleSpec, ScenarioError, WindGrid};

/// Largest distance (m) of any position from the origin: beyond it the tangent frame drifts
/// from the ellipsoid by more than 0.8 km in height (d²/2R), too far to plan in honestly.
pub const MAX_DISTANCE_M: f64 = 100_000.0;

/// The frame of a scenario's positions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InputFrame {
    /// Local Cartesian coordinates, any consistent unit (the default).
    #[default]
    Local,
    /// WGS84 `[lon, lat(, alt_m)]`; lengths in metres.
    Wgs84,
}

/// Checks `p` as `[lon, lat(, alt)]` and gives its geodetic position (`alt` default `alt0`).
pub(crate) fn geodetic(p: &[f64], field: &str, alt0: f64) -> Result<Geodetic, ScenarioError> {
    if !(2..=3).contains(&p.len()) {
        return Err(ScenarioError::new(
            field,
            "a WGS84 position is [lon, lat] or [lon, lat, alt_m]",
        ));
    }
    let (lon, lat) = (p[0], p[1]);
    if !(lon.is_finite() && (-180.0..=180.0).contains(&lon)) {
        return Err(ScenarioError::new(
            format!("{field}[0]"),
            format!("longitude {lon} is not in [-180, 180]"),
        ));
    }
    if !(lat.is_finite() && (-90.0..=90.0).contains(&lat)) {
        return Err(ScenarioError::new(
            format!("{field}[1]"),
            format!("latitude {lat} is not in [-90, 90]"),
        ));
    }
    let alt = p.get(2).copied().unwrap_or(alt0);
    if !alt.is_finite() || alt.abs() > 1e5 {
        return Err(ScenarioError::new(
            format!("{field}[2]"),
            "altitude must be finite, |alt| ≤ 1e5 m",
        ));
    }
    Ok(Geodetic { lat, lon, alt })
}

/// A WGS84 position in the local frame: `[e, n]` for a 2D one, `[e, n, u]` for a 3D one.
fn local(origin: &GeoOrigin, p: &[f64], field: &str) -> Result<Vec<f64>, ScenarioError> {
    let g = geodetic(p, field, origin.alt)?;
    let enu = geodetic_to_enu(origin, g);
    if enu[0].hypot(enu[1]) > MAX_DISTANCE_M {
        return Err(ScenarioError::new(
            field,
            format!("is more than {MAX_DISTANCE_M} m from the origin (the local frame's limit)"),
        ));
    }
    Ok(enu[..p.len()].to_vec())
}

/// The scenario in its local frame (origin set, default the start).
pub fn to_local(s: &Scenario) -> Result<Scenario, ScenarioError> {
    let origin = match s.origin {
        Some(o) => o,
        None => {
            let g = geodetic(&s.start, "start", 0.0)?;
            GeoOrigin {
                lat: g.lat,
                lon: g.lon,
                alt: g.alt,
            }
        }
    };
    let mut out = s.clone();
    out.frame = InputFrame::Local;
    out.origin = Some(origin);
    out.start = local(&origin, &s.start, "start")?;
    out.goal = local(&origin, &s.goal, "goal")?;
    for (i, w) in out.waypoints.iter_mut().enumerate() {
        *w = local(&origin, w, &format!("waypoints[{i}]"))?;
    }
    for (i, ob) in out.obstacles.iter_mut().enumerate() {
        let field = format!("obstacles[{i}].center");
        let c = match ob {
            ObstacleSpec::Ellipse { center, .. }
            | ObstacleSpec::Cylinder { center, .. }
            | ObstacleSpec::Ellipsoid { center, .. } => center,
        };
        *c = local(&origin, c, &field)?;
    }
    if let Some(g) = out.wind.as_mut().and_then(|w| w.grid.as_mut()) {
        local_grid(&origin, g)?;
    }
    Ok(out)
}

/// A lon/lat wind grid in the local frame: its origin node mapped exactly, its spacing in
/// metres by the local scale (east metres per degree of longitude, north metres per degree of
/// latitude) at the grid's centre. A regular grid in degrees is regular in the tangent plane
/// only to first order; across a 0.1° grid at 45° the east scale varies by about 0.2 %.
/// Malformed grids are left as they are for the validation to name.
fn local_grid(origin: &GeoOrigin, g: &mut WindGrid) -> Result<(), ScenarioError> {
    let (nx, ny) = (g.u.first().map_or(0, Vec::len), g.u.len());
    let ok = g.origin.len() == 2
        && g.spacing.len() == 2
        && g.origin.iter().chain(&g.spacing).all(|v| v.is_finite())
        && g.spacing.iter().all(|h| *h > 0.0)
        && nx >= 2
        && ny >= 2;
    if !ok {
        return Ok(());
    }
    let corner = geodetic(&g.origin, "wind.grid.origin", origin.alt)?;
    let centre = [
        g.origin[0] + 0.5 * (nx - 1) as f64 * g.spacing[0],
        g.origin[1] + 0.5 * (ny - 1) as f64 * g.spacing[1],
    ];
    let centre = geodetic(&centre, "wind.grid", origin.alt)?;
    let delta = 1e-4;
    let at = |dlon: f64, dlat: f64| {
        let p = Geodetic {
            lat: (centre.lat + dlat).clamp(-90.0, 90.0),
            lon: centre.lon + dlon,
            alt: origin.alt,
        };
        geodetic_to_enu(origin, p)
    };
    let (e1, e0) = (at(delta, 0.0), at(-delta, 0.0));
    let (n1, n0) = (at(0.0, delta), at(0.0, -delta));
    let per_lon = (e1[0] - e0[0]) / (2.0 * delta);
    let per_lat = (n1[1] - n0[1]) / (2.0 * delta);
    let c = geodetic_to_enu(origin, corner);
    g.origin = vec![c[0], c[1]];
    g.spacing = vec![g.spacing[0] * per_lon, g.spacing[1] * per_lat];
    Ok(())
}

/// Gives a local-frame result's positions back in WGS84 (each keeps its local position).
pub fn to_wgs84(origin: &GeoOrigin, r: &mut PlanResult) {
    let convert = |t: &mut Vec<TrajectoryPoint>| {
        for p in t.iter_mut() {
            let l = p.position.clone();
            p.position = if l.len() == 3 {
                let g = enu_to_geodetic(origin, [l[0], l[1], l[2]]);
                vec![g.lon, g.lat, g.alt]
            } else {
                let g = on_surface(origin, l[0], l[1]);
                vec![g.lon, g.lat]
            };
            p.local_position = Some(l);
        }
    };
    convert(&mut r.trajectory);
    for a in r.alternatives.iter_mut().flatten() {
        convert(&mut a.trajectory);
    }
    if let Some(b) = r.best_so_far.as_mut() {
        convert(&mut b.trajectory);
    }
}

/// The point at the origin's height whose east and north are `(e, n)`: the inverse of the
/// 2D input mapping (which drops the up component of a surface point).
fn on_surface(origin: &GeoOrigin, e: f64, n: f64) -> Geodetic {
    let mut up = 0.0;
    for _ in 0..6 {
        let g = enu_to_geodetic(origin, [e, n, up]);
        let on = Geodetic {
            alt: origin.alt,
            ..g
        };
        up = geodetic_to_enu(origin, on)[2];
    }
    enu_to_geodetic(origin, [e, n, up])
}
