//! 3D roadmap (`geometry::roadmap3d`) and its use as seeds of strategy `global` for 3D
//! scenarios with ellipsoids.
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use uavplan::geometry::roadmap3d::{self, pass, Obstacle3, Route3};
use uavplan::geometry::{self, Ellipse};
use uavplan::planner::{self, PlanStatus, Strategy};
use uavplan::scenario::ObstacleSpec;
use uavplan::scenario::Scenario;

fn load(name: &str) -> Scenario {
    let path = format!("{}/scenarios/{name}.json", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_json(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn p3(v: &[f64]) -> [f64; 3] {
    [v[0], v[1], v.get(2).copied().unwrap_or(0.0)]
}

/// The scenario's obstacles in its own (world) frame.
fn obstacles(sc: &Scenario) -> Vec<Obstacle3> {
    sc.obstacles
        .iter()
        .map(|o| {
            let (c, a) = (o.center(), o.semi_axes());
            match o {
                ObstacleSpec::Cylinder { .. } => {
                    Obstacle3::cylinder([c[0], c[1]], [a[0], a[1]], o.rotation())
                }
                _ => Obstacle3::ellipsoid(p3(c), p3(a), o.rotation()),
            }
        })
        .collect()
}

fn assert_free(r: &Route3, start: [f64; 3], goal: [f64; 3], obs: &[Obstacle3]) {
    assert_eq!(r.points.first(), Some(&start));
    assert_eq!(r.points.last(), Some(&goal));
    for s in r.points.windows(2) {
        assert!(roadmap3d::segment_free(&s[0], &s[1], obs, 0.0), "{s:?}");
    }
    let l = roadmap3d::polyline_length(&r.points);
    assert!((l - r.length).abs() <= 1e-12 * l.max(1.0));
    assert_eq!(r.passes.len(), obs.len());
}

#[test]
fn no_obstacles_gives_the_straight_segment() {
    let (a, b) = ([0.0, 0.0, 0.0], [3.0, -1.0, 2.0]);
    let routes = roadmap3d::best_routes(a, b, &[], 4);
    assert_eq!(routes.len(), 1);
    assert_eq!(routes[0].points, vec![a, b]);
    assert!((routes[0].length - 14f64.sqrt()).abs() < 1e-12);
    assert!(roadmap3d::best_routes(a, b, &[], 0).is_empty());
}

#[test]
fn an_obstacle_off_the_segment_changes_nothing() {
    let (a, b) = ([0.0, 0.0, 0.0], [4.0, 0.0, 0.0]);
    let obs = [Obstacle3::sphere([2.0, 3.0, 0.0], 1.0)];
    let r = &roadmap3d::best_routes(a, b, &obs, 3)[0];
    assert_eq!(r.points, vec![a, b]);
    assert_eq!(r.passes, vec![pass::CLEAR]);
}

/// Exact shortest detour round a sphere of radius `r` centred on the segment, the endpoints
/// at distance `d` from the centre: two tangents and a great-circle arc.
fn sphere_detour(d: f64, r: f64) -> f64 {
    let tangent = (d * d - r * r).sqrt();
    let arc = r * (std::f64::consts::PI - 2.0 * (r / d).acos());
    2.0 * tangent + arc
}

#[test]
fn a_sphere_centred_on_the_segment_is_passed_at_nearly_the_geodesic_length() {
    let (a, b) = ([-2.0, 0.0, 0.0], [2.0, 0.0, 0.0]);
    let obs = [Obstacle3::sphere([0.0, 0.0, 0.0], 1.0)];
    let exact = sphere_detour(2.0, 1.0);
    let t = Instant::now();
    let routes = roadmap3d::best_routes(a, b, &obs, 4);
    let ms = t.elapsed().as_secs_f64() * 1e3;
    eprintln!(
        "sphere: exact {exact:.6}, routes {:?} in {ms:.2} ms",
        routes
            .iter()
            .map(|r| (r.length, r.passes.clone()))
            .collect::<Vec<_>>()
    );
    assert!(!routes.is_empty());
    for r in &routes {
        assert_free(r, a, b, &obs);
        assert!(r.length >= exact - 1e-9, "{} < exact {exact}", r.length);
        assert!(r.length <= exact * 1.03, "{} vs exact {exact}", r.length);
        assert_ne!(r.passes, vec![pass::CLEAR]);
    }
}

#[test]
fn routes_are_distinct_and_sorted_by_length() {
    // A sphere and a tall ellipsoid beside the segment: around either way, over, between.
    let (a, b) = ([0.0, 0.0, 0.0], [6.0, 0.0, 0.5]);
    let obs = [
        Obstacle3::sphere([2.0, 0.1, 0.0], 1.0),
        Obstacle3::ellipsoid([4.2, -0.8, 0.0], [0.7, 0.9, 3.0], 0.4),
    ];
    let routes = roadmap3d::best_routes(a, b, &obs, 5);
    eprintln!(
        "{:?}",
        routes
            .iter()
            .map(|r| (r.length, r.passes.clone()))
            .collect::<Vec<_>>()
    );
    assert!(routes.len() >= 3, "{} routes", routes.len());
    for (i, r) in routes.iter().enumerate() {
        assert_free(r, a, b, &obs);
        for s in &routes[..i] {
            assert_ne!(s.passes, r.passes, "two routes in one class");
            assert!(s.length <= r.length);
        }
    }
}

#[test]
fn cylinders_only_match_the_exact_planar_shortest_path() {
    let (a, b) = ([0.0, 0.0, 0.0], [10.0, 8.0, 2.0]);
    let obs = [
        Obstacle3::cylinder([3.0, 2.2], [1.0, 0.7], 0.5),
        Obstacle3::cylinder([6.0, 5.0], [1.2, 1.0], 0.0),
        Obstacle3::cylinder([8.2, 7.5], [0.6, 0.6], 0.0),
    ];
    let ells: Vec<Ellipse> = obs
        .iter()
        .map(|o| {
            Ellipse::new(
                [o.center[0], o.center[1]],
                [o.semi_axes[0], o.semi_axes[1]],
                o.rotation,
            )
        })
        .collect();
    let planar = geometry::shortest_path([a[0], a[1]], [b[0], b[1]], &ells).unwrap();
    let exact = geometry::path_length_3d_cylinders(planar.length, b[2] - a[2]);
    let routes = roadmap3d::best_routes(a, b, &obs, 3);
    eprintln!("cylinders: exact {exact:.6}, best {:.6}", routes[0].length);
    for r in &routes {
        assert_free(r, a, b, &obs);
        assert!(r.length >= exact - 1e-9);
        assert!(r
            .passes
            .iter()
            .all(|&s| s != pass::OVER && s != pass::UNDER));
    }
    assert!(routes[0].length <= exact * 1.03);
}

#[test]
fn paper_example_4_best_route_is_within_3_percent_of_the_optimum() {
    let sc = load("ex4");
    let (a, b) = (p3(&sc.start), p3(&sc.goal));
    let obs = obstacles(&sc);
    let optimum = 8.96194; // × V = 1
    let t = Instant::now();
    let routes = roadmap3d::best_routes(a, b, &obs, 4);
    let ms = t.elapsed().as_secs_f64() * 1e3;
    eprintln!(
        "ex4: {:?} in {ms:.2} ms",
        routes
            .iter()
            .map(|r| (r.length, r.passes.clone()))
            .collect::<Vec<_>>()
    );
    assert!(routes.len() >= 2);
    for r in &routes {
        assert_free(r, a, b, &obs);
        // A free polyline can never beat the optimum (the path-length optimum at V = 1).
        assert!(r.length >= optimum - 1e-4, "{}", r.length);
    }
    assert!(routes[0].length <= optimum * 1.03, "{}", routes[0].length);
    // Cheap: a few ms in release builds (the bound is loose for debug builds / busy CI).
    assert!(ms < 500.0, "{ms} ms");
}

#[test]
fn a_start_inside_an_obstacle_gives_no_route() {
    let obs = [Obstacle3::sphere([0.0, 0.0, 0.0], 1.0)];
    assert!(roadmap3d::best_routes([0.1, 0.0, 0.0], [3.0, 0.0, 0.0], &obs, 2).is_empty());
    let nan = [f64::NAN, 0.0, 0.0];
    assert!(roadmap3d::best_routes(nan, [3.0, 0.0, 0.0], &[], 2).is_empty());
}

#[test]
fn resampling_is_uniform_in_arc_length_with_unit_directions() {
    let r = Route3 {
        length: 3.0,
        points: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 2.0]],
        passes: vec![],
    };
    let s = r.resample_with_directions(7);
    assert_eq!(s.len(), 7);
    assert_eq!(s[0].0, [0.0, 0.0, 0.0]);
    assert_eq!(s[6].0, [1.0, 0.0, 2.0]);
    assert!((s[1].0[0] - 0.5).abs() < 1e-12);
    assert_eq!(s[1].1, [1.0, 0.0, 0.0]);
    assert!((s[4].0[2] - 1.0).abs() < 1e-12);
    assert_eq!(s[4].1, [0.0, 0.0, 1.0]);
}

#[test]
fn global_on_mixed_3d_beats_the_paper_strategies() {
    let mut sc = load("mixed-3d");
    sc.solver.strategy = Strategy::Global;
    let r = planner::plan(&sc, &mut |_| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(r.status, PlanStatus::Succeeded, "{:?}", r.failure);
    for o in &r.obstacles {
        assert!(o.clearance.unwrap() >= 0.0);
    }
    let t = r.flight_time.unwrap();
    eprintln!(
        "mixed-3d global: t = {t:.6}, {} BVP solves, {:.1} ms",
        r.stats.bvp_solves, r.stats.wall_time_ms
    );
    assert!(t <= 13.2114, "{t}");
}
