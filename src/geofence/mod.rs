//! Keep-out geofences given as a GeoJSON FeatureCollection (RFC 7946, lon/lat in degrees),
//! turned into the paper's obstacles in the scenario's local east-north-up frame (metres at
//! the scenario's `origin`).
//!
//! * `Polygon`: the minimum-area ellipse ([`fit::enclosing_ellipse`]) of the convex hull of
//!   its outer ring (holes are covered: a keep-out area with a hole stays keep-out), edges
//!   densified before projection so that the curved image of a lon/lat edge is covered.
//! * `MultiPolygon`: one ellipse per polygon (no merging, no splitting of concave polygons:
//!   `area_inflation` says how conservative each one is).
//! * `Point` with `properties.radius_m`: a circle.
//! * `properties.buffer_m` (≥ 0): every vertex is replaced by a 32-gon circumscribing the
//!   buffer's disk before the fit, so the ellipse contains the buffered shape.
//!
//! Longitudes are unwrapped around the origin's (a ring from lon 179.9995 to −179.9995 is the
//! 111 m across the antimeridian, not the 359.999° the other way), and a keep-out larger than
//! the planning radius [`MAX_DISTANCE_M`] is refused, naming the feature.
//!
//! In a 3D scenario each fitted ellipse becomes an infinite vertical cylinder.
pub mod fit;
mod geojson;

use serde::{Deserialize, Serialize};

use crate::geodesy::{geodetic_to_enu, Geodetic};
use crate::scenario::GeoOrigin;
use crate::scenario::{ObstacleSpec, ScenarioError};
pub use geojson::{Feature, FeatureCollection, Geometry, MAX_POLYGON_VERTICES, MAX_VERTICES};

/// Largest distance (m) of a geofence vertex from the origin: beyond it the local tangent
/// frame's distortion is no longer negligible against metre-scale obstacles.
pub const MAX_DISTANCE_M: f64 = 100_000.0;
/// Edges are split into pieces of at most this length (m) before projection.
const DENSIFY_M: f64 = 50.0;
/// Longest outline (m) of one polygon (its outer ring, before buffers): at most 40 000
/// densified points per polygon.
pub const MAX_PERIMETER_M: f64 = 2_000_000.0;
/// Longest outline (m) of all the polygons of a collection together.
pub const MAX_TOTAL_PERIMETER_M: f64 = 10_000_000.0;
/// Sides of the polygon circumscribing each vertex's buffer disk.
const BUFFER_SIDES: usize = 32;

/// How one geofence was turned into an obstacle (reported in the result).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FittedGeofence {
    /// Index of the feature in the collection.
    pub feature: usize,
    /// Index of the polygon within a `MultiPolygon` (0 otherwise).
    pub part: usize,
    /// Index of the obstacle it became in the result's `obstacles` (after the given ones).
    pub obstacle: usize,
    /// Centre of the fitted ellipse, `[lon, lat]` degrees.
    pub center: [f64; 2],
    /// Semi-axes, metres (first along `rotation`).
    pub semi_axes: [f64; 2],
    /// Counterclockwise angle of the first axis from east, radians.
    pub rotation: f64,
    /// Ellipse area / the feature's own area (≥ 1; buffers included in the ellipse).
    pub area_inflation: f64,
}

/// The obstacles (local frame, appended after `first_index - 1`) and their reports.
pub fn obstacles(
    fences: &FeatureCollection,
    origin: &GeoOrigin,
    dim: usize,
    first_index: usize,
) -> Result<(Vec<ObstacleSpec>, Vec<FittedGeofence>), ScenarioError> {
    let mut specs = Vec::new();
    let mut reports = Vec::new();
    let mut outline = 0.0;
    for (i, feature) in fences.features.iter().enumerate() {
        for (part, shape) in feature.shapes(i)?.into_iter().enumerate() {
            let field = format!("geofences.features[{i}]");
            outline += shape.perimeter(origin, &field)?;
            if outline > MAX_TOTAL_PERIMETER_M {
                return Err(ScenarioError::new(
                    field,
                    format!(
                        "the polygons' outlines are longer than {MAX_TOTAL_PERIMETER_M} m in \
                         total"
                    ),
                ));
            }
            let (ellipse, area) = shape.fit(origin, &field)?;
            let obstacle = first_index + specs.len();
            specs.push(spec_of(&ellipse, dim));
            let g = crate::geodesy::enu_to_geodetic(
                origin,
                [ellipse.center[0], ellipse.center[1], 0.0],
            );
            reports.push(FittedGeofence {
                feature: i,
                part,
                obstacle,
                center: [g.lon, g.lat],
                semi_axes: ellipse.semi_axes,
                rotation: ellipse.rotation,
                area_inflation: ellipse.area() / area,
            });
        }
    }
    Ok((specs, reports))
}

/// `e`, an error about obstacle `i`, naming the feature when `i` is a fitted geofence: the
/// field `geofences.features[f]` for the obstacle's own fields, the feature in the message
/// for a start or goal inside it.
pub fn named_by_feature(e: ScenarioError, i: usize, fitted: &[FittedGeofence]) -> ScenarioError {
    let Some(r) = fitted.iter().find(|r| r.obstacle == i) else {
        return e;
    };
    let feature = format!("geofences.features[{}]", r.feature);
    let own = format!("obstacles[{i}]");
    match e.field.strip_prefix(&own) {
        Some(rest) => ScenarioError::new(
            feature,
            format!("its fitted ellipse (obstacle {i}){rest}: {}", e.message),
        ),
        None => ScenarioError::new(
            e.field,
            e.message.replace(
                &format!("obstacle {i} "),
                &format!("{feature} (obstacle {i}) "),
            ),
        ),
    }
}

fn spec_of(e: &fit::Ellipse, dim: usize) -> ObstacleSpec {
    let (center, semi_axes, rotation) = (e.center.to_vec(), e.semi_axes.to_vec(), e.rotation);
    if dim == 2 {
        ObstacleSpec::Ellipse {
            center,
            semi_axes,
            rotation,
        }
    } else {
        ObstacleSpec::Cylinder {
            center,
            semi_axes,
            rotation,
        }
    }
}

/// One keep-out shape in lon/lat.
pub(crate) enum Shape {
    /// Outer ring (closed, lon/lat), buffer (m).
    Ring(Vec<[f64; 2]>, f64),
    /// Centre (lon/lat), radius (m), buffer (m).
    Circle([f64; 2], f64, f64),
}

impl Shape {
    /// The length (m) of a ring's outline in the local frame (0 for a circle); an error
    /// beyond [`MAX_PERIMETER_M`].
    fn perimeter(&self, origin: &GeoOrigin, field: &str) -> Result<f64, ScenarioError> {
        let Shape::Ring(ring, _) = self else {
            return Ok(0.0);
        };
        let local: Vec<[f64; 2]> = ring.iter().map(|p| enu(origin, *p)).collect();
        let l: f64 = local
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum();
        if l.is_nan() || l > MAX_PERIMETER_M {
            return Err(ScenarioError::new(
                field,
                format!("the polygon's outline is longer than {MAX_PERIMETER_M} m"),
            ));
        }
        Ok(l)
    }

    /// The fitted ellipse (local metres) and the shape's own area (m²).
    fn fit(&self, origin: &GeoOrigin, field: &str) -> Result<(fit::Ellipse, f64), ScenarioError> {
        let far = |p: [f64; 2]| {
            ScenarioError::new(
                field,
                format!(
                    "position {p:?} is more than {MAX_DISTANCE_M} m from the scenario's origin \
                     (the local frame's limit)"
                ),
            )
        };
        match self {
            Shape::Circle(c, r, b) => {
                let e = enu(origin, *c);
                if e[0].hypot(e[1]) > MAX_DISTANCE_M {
                    return Err(far(*c));
                }
                if *r > MAX_DISTANCE_M {
                    return Err(too_large(&format!("{field}.properties.radius_m"), *r));
                }
                if r + b > MAX_DISTANCE_M {
                    return Err(too_large(&format!("{field}.properties.buffer_m"), r + b));
                }
                let ellipse = fit::Ellipse {
                    center: e,
                    semi_axes: [r + b, r + b],
                    rotation: 0.0,
                };
                Ok((ellipse, std::f64::consts::PI * r * r))
            }
            Shape::Ring(ring, b) => {
                if *b > MAX_DISTANCE_M {
                    return Err(too_large(&format!("{field}.properties.buffer_m"), *b));
                }
                let ring: Vec<[f64; 2]> = ring.iter().map(|p| unwrapped(origin, *p)).collect();
                let mut local = Vec::new();
                for w in ring.windows(2) {
                    let (a, z) = (enu(origin, w[0]), enu(origin, w[1]));
                    if a[0].hypot(a[1]) > MAX_DISTANCE_M {
                        return Err(far(w[0]));
                    }
                    let pieces = ((a[0] - z[0]).hypot(a[1] - z[1]) / DENSIFY_M)
                        .ceil()
                        .max(1.0);
                    for k in 0..pieces as usize {
                        let t = k as f64 / pieces;
                        let p = [
                            w[0][0] + t * (w[1][0] - w[0][0]),
                            w[0][1] + t * (w[1][1] - w[0][1]),
                        ];
                        local.push(enu(origin, p));
                    }
                }
                let area = ring_area(&ring.iter().map(|p| enu(origin, *p)).collect::<Vec<_>>());
                let hull = convex_hull(&local);
                let points = if *b > 0.0 { buffered(&hull, *b) } else { hull };
                let ellipse = fit::enclosing_ellipse(&points).ok_or_else(|| {
                    ScenarioError::new(field, "the polygon is degenerate (no area)")
                })?;
                let largest = ellipse.semi_axes[0].max(ellipse.semi_axes[1]);
                if largest.is_nan() || largest > MAX_DISTANCE_M {
                    return Err(too_large(field, largest));
                }
                Ok((ellipse, area))
            }
        }
    }
}

/// A keep-out of semi-axis (or radius) `size` m beyond the planning radius.
fn too_large(field: &str, size: f64) -> ScenarioError {
    ScenarioError::new(
        field,
        format!(
            "the keep-out is larger than the planning radius: {size} m against \
             {MAX_DISTANCE_M} m around the origin"
        ),
    )
}

/// `p` with its longitude within 180° of the origin's (it may leave [−180, 180]), so that
/// the straight lon/lat edges between vertices take the short way across the antimeridian.
fn unwrapped(origin: &GeoOrigin, p: [f64; 2]) -> [f64; 2] {
    let d = (p[0] - origin.lon + 180.0).rem_euclid(360.0) - 180.0;
    [origin.lon + d, p[1]]
}

/// East, north (m) of a lon/lat position, at the origin's height.
fn enu(origin: &GeoOrigin, p: [f64; 2]) -> [f64; 2] {
    let e = geodetic_to_enu(
        origin,
        Geodetic {
            lat: p[1],
            lon: p[0],
            alt: origin.alt,
        },
    );
    [e[0], e[1]]
}

/// Unsigned area of a closed ring (shoelace, through `geo`).
fn ring_area(ring: &[[f64; 2]]) -> f64 {
    use geo::Area;
    let ls: geo::LineString<f64> = ring.iter().map(|p| (p[0], p[1])).collect();
    geo::Polygon::new(ls, vec![]).unsigned_area()
}

/// Vertices of the convex hull (through `geo`).
fn convex_hull(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    use geo::ConvexHull;
    let mp: geo::MultiPoint<f64> = points.iter().map(|p| (p[0], p[1])).collect();
    mp.convex_hull()
        .exterior()
        .points()
        .map(|p| [p.x(), p.y()])
        .collect()
}

/// Each vertex replaced by a polygon circumscribing its disk of radius `b`: the convex hull of
/// the result contains the hull buffered by `b`.
fn buffered(hull: &[[f64; 2]], b: f64) -> Vec<[f64; 2]> {
    let step = std::f64::consts::TAU / BUFFER_SIDES as f64;
    let r = b / (0.5 * step).cos();
    hull.iter()
        .flat_map(|v| {
            (0..BUFFER_SIDES).map(move |k| {
                let a = k as f64 * step;
                [v[0] + r * a.cos(), v[1] + r * a.sin()]
            })
        })
        .collect()
}
