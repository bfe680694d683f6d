//! Geofences from GeoJSON (issue 13): a plan around the city example's geozones stays outside
//! every polygon and circle as the user sent them (point-in-polygon on the original lon/lat
//! rings, not the fitted ellipses), and invalid GeoJSON is refused naming the feature.
use std::sync::atomic::AtomicBool;

use geo::Contains;
use uavplan::geodesy::{enu_to_geodetic, Geodetic};
use uavplan::planner::{self, PlanStatus, Strategy};
use uavplan::scenario::{GeoOrigin, Scenario};

const CITY: &str = include_str!("../scenarios/city-geofences.json");

/// A circle as sent: centre `[lon, lat]`, radius in metres.
type Circle = ([f64; 2], f64);

/// The keep-out shapes of the collection as sent: lon/lat polygons and circles.
fn shapes(fc: &serde_json::Value) -> (Vec<geo::Polygon<f64>>, Vec<Circle>) {
    let ring = |r: &serde_json::Value| -> geo::LineString<f64> {
        r.as_array()
            .unwrap()
            .iter()
            .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect()
    };
    let (mut polygons, mut circles) = (Vec::new(), Vec::new());
    for f in fc["features"].as_array().unwrap() {
        let g = &f["geometry"];
        match g["type"].as_str().unwrap() {
            "Polygon" => polygons.push(geo::Polygon::new(ring(&g["coordinates"][0]), vec![])),
            "MultiPolygon" => {
                for p in g["coordinates"].as_array().unwrap() {
                    polygons.push(geo::Polygon::new(ring(&p[0]), vec![]));
                }
            }
            "Point" => {
                let c = &g["coordinates"];
                circles.push((
                    [c[0].as_f64().unwrap(), c[1].as_f64().unwrap()],
                    f["properties"]["radius_m"].as_f64().unwrap(),
                ));
            }
            other => panic!("{other}"),
        }
    }
    (polygons, circles)
}

#[test]
fn a_plan_around_the_city_geozones_stays_outside_every_one() {
    let json: serde_json::Value = serde_json::from_str(CITY).unwrap();
    let (polygons, circles) = shapes(&json["geofences"]);
    let origin: GeoOrigin = serde_json::from_value(json["origin"].clone()).unwrap();
    for strategy in [Strategy::Global, Strategy::Sequential] {
        let mut sc = Scenario::from_json(CITY).unwrap();
        sc.solver.strategy = strategy;
        let (r, path) =
            planner::plan_continuous(&sc, &mut |_| {}, &AtomicBool::new(false)).unwrap();
        assert_eq!(
            r.status,
            PlanStatus::Succeeded,
            "{strategy:?}: {:?}",
            r.failure
        );
        let fitted = r.geofences.as_ref().expect("the fits are reported");
        assert_eq!(fitted.len(), polygons.len() + circles.len());
        assert_eq!(r.obstacles.len(), fitted.len());
        assert!(fitted.iter().all(|f| f.area_inflation >= 1.0 - 1e-9));
        let path = path.unwrap();
        let m = 200_000;
        for j in 0..m {
            let p = path.position(j as f64 / (m - 1) as f64);
            let g = enu_to_geodetic(&origin, [p[0], p[1], 0.0]);
            let pt = geo::Point::new(g.lon, g.lat);
            for (k, poly) in polygons.iter().enumerate() {
                assert!(
                    !poly.contains(&pt),
                    "{strategy:?}: point {j} inside polygon {k}"
                );
            }
            for (c, radius) in &circles {
                let centre = uavplan::geodesy::geodetic_to_enu(
                    &origin,
                    Geodetic {
                        lat: c[1],
                        lon: c[0],
                        alt: origin.alt,
                    },
                );
                let d = (p[0] - centre[0]).hypot(p[1] - centre[1]);
                assert!(
                    d > *radius,
                    "{strategy:?}: point {j} {d} m from a circle's centre"
                );
            }
        }
    }
}

/// The city scenario with feature `i` replaced by `feature`.
fn with_feature(i: usize, feature: serde_json::Value) -> String {
    let mut json: serde_json::Value = serde_json::from_str(CITY).unwrap();
    json["geofences"]["features"][i] = feature;
    json.to_string()
}

#[test]
fn invalid_geofences_are_refused_naming_the_feature() {
    let poly = |ring: serde_json::Value| {
        serde_json::json!({"type": "Feature", "properties": {},
            "geometry": {"type": "Polygon", "coordinates": [ring]}})
    };
    let cases = [
        (
            poly(serde_json::json!([
                [4.9, 52.37],
                [4.91, 52.37],
                [4.91, 52.38],
                [4.9, 52.38]
            ])),
            "geofences.features[1].geometry.coordinates[0]",
            "not closed",
        ),
        (
            poly(serde_json::json!([
                [4.9, 52.37],
                [4.91, 52.38],
                [4.91, 52.37],
                [4.9, 52.38],
                [4.9, 52.37]
            ])),
            "geofences.features[1].geometry.coordinates",
            "invalid polygon",
        ),
        (
            poly(serde_json::json!([
                [4.9, 52.37],
                [4.91, 95.0],
                [4.91, 52.37],
                [4.9, 52.37]
            ])),
            "geofences.features[1].geometry.coordinates[0][1]",
            "latitude",
        ),
        (
            serde_json::json!({"type": "Feature", "properties": {"buffer_m": 5},
                "geometry": {"type": "Point", "coordinates": [4.9, 52.37]}}),
            "geofences.features[1].properties.radius_m",
            "radius_m",
        ),
        (
            serde_json::json!({"type": "Feature", "properties": {"radius_m": 5, "buffer_m": -1},
                "geometry": {"type": "Point", "coordinates": [4.9, 52.37]}}),
            "geofences.features[1].properties.buffer_m",
            "≥ 0",
        ),
    ];
    for (feature, field, words) in cases {
        let text = with_feature(1, feature);
        let e = Scenario::from_json(&text)
            .and_then(|s| s.validate().map(|_| s))
            .expect_err(field);
        assert_eq!(e.field, field, "{e:?}");
        assert!(e.message.contains(words), "{e:?}");
    }
    // Geofences without an origin have no local frame.
    let mut json: serde_json::Value = serde_json::from_str(CITY).unwrap();
    json.as_object_mut().unwrap().remove("origin");
    let e = Scenario::from_json(&json.to_string())
        .unwrap()
        .validate()
        .unwrap_err();
    assert_eq!(e.field, "geofences");
}

#[test]
fn either_winding_gives_the_same_fit() {
    let mut json: serde_json::Value = serde_json::from_str(CITY).unwrap();
    let forward = Scenario::from_json(&json.to_string())
        .unwrap()
        .expanded()
        .unwrap()
        .1;
    let ring = json["geofences"]["features"][2]["geometry"]["coordinates"][0]
        .as_array_mut()
        .unwrap();
    ring.reverse();
    let reversed = Scenario::from_json(&json.to_string())
        .unwrap()
        .expanded()
        .unwrap()
        .1;
    let (a, b) = (&forward[2], &reversed[2]);
    for k in 0..2 {
        assert!((a.semi_axes[k] - b.semi_axes[k]).abs() < 1e-6 * a.semi_axes[k]);
    }
    assert!((a.area_inflation - b.area_inflation).abs() < 1e-9);
}

/// The city scenario with every position in WGS84 (`"frame": "wgs84"`).
fn city_in_wgs84() -> serde_json::Value {
    let mut json: serde_json::Value = serde_json::from_str(CITY).unwrap();
    let origin: GeoOrigin = serde_json::from_value(json["origin"].clone()).unwrap();
    let lonlat = |p: &serde_json::Value| {
        let g = enu_to_geodetic(
            &origin,
            [p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), 0.0],
        );
        serde_json::json!([g.lon, g.lat])
    };
    json["start"] = lonlat(&json["start"]);
    json["goal"] = lonlat(&json["goal"]);
    json["frame"] = "wgs84".into();
    json
}

#[test]
fn a_wgs84_scenario_plans_as_its_local_twin_and_answers_in_lon_lat() {
    let json = city_in_wgs84();
    let (polygons, _) = shapes(&json["geofences"]);
    let sc = Scenario::from_json(&json.to_string()).unwrap();
    let r = planner::plan(&sc, &mut |_| {}, &AtomicBool::new(false)).unwrap();
    let local = Scenario::from_json(CITY).unwrap();
    let twin = planner::plan(&local, &mut |_| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(r.status, PlanStatus::Succeeded, "{:?}", r.failure);
    let (t, t2) = (r.flight_time.unwrap(), twin.flight_time.unwrap());
    assert!((t - t2).abs() <= 1e-6 * t2, "{t} vs {t2}");
    let (first, last) = (&r.trajectory[0], r.trajectory.last().unwrap());
    for (p, want) in [(first, &json["start"]), (last, &json["goal"])] {
        for k in 0..2 {
            assert!(
                (p.position[k] - want[k].as_f64().unwrap()).abs() < 1e-9,
                "{p:?}"
            );
        }
        assert!(p.local_position.is_some());
    }
    // The returned lon/lat positions themselves are outside every polygon as sent.
    for p in &r.trajectory {
        let pt = geo::Point::new(p.position[0], p.position[1]);
        assert!(polygons.iter().all(|poly| !poly.contains(&pt)), "{p:?}");
    }
}

#[test]
fn wgs84_positions_out_of_range_or_too_far_are_refused() {
    let mut json = city_in_wgs84();
    json["goal"][1] = 95.0.into();
    let e = Scenario::from_json(&json.to_string())
        .unwrap()
        .validate()
        .unwrap_err();
    assert_eq!(e.field, "goal[1]", "{e:?}");
    let mut json = city_in_wgs84();
    json["goal"][0] = (json["goal"][0].as_f64().unwrap() + 2.0).into();
    let e = Scenario::from_json(&json.to_string())
        .unwrap()
        .validate()
        .unwrap_err();
    assert_eq!(e.field, "goal", "{e:?}");
    assert!(e.message.contains("100000"), "{e:?}");
}
