//! SVG plot: well-formed XML, one shape per obstacle, y axis up, escaped text, 3D panels.
mod render_helpers;

use render_helpers::*;
use uavplan::render::{fmt_sig, svg::plot};

fn points(e: &Element) -> Vec<(f64, f64)> {
    e.attr("points")
        .unwrap()
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

fn num(e: &Element, k: &str) -> f64 {
    e.attr(k).unwrap().parse().unwrap()
}

#[test]
fn svg_2d_is_well_formed_and_complete() {
    let sc = scenario_2d(None);
    let res = result_2d(120);
    let svg = plot(&sc, &res);
    let root = parse_xml(&svg).expect("well-formed XML");
    assert_eq!(root.name, "svg");
    assert_eq!(root.attr("xmlns"), Some("http://www.w3.org/2000/svg"));
    // Deterministic.
    assert_eq!(svg, plot(&sc, &res));
    assert!(!svg.contains("NaN") && !svg.contains("inf"));

    // One shape per obstacle, with its kind.
    let obstacles: Vec<_> = root
        .all()
        .into_iter()
        .filter(|e| e.name == "ellipse" && e.has_class("obstacle"))
        .collect();
    assert_eq!(obstacles.len(), sc.obstacles.len());
    // True shapes: a circle has rx == ry; the rotated one has rx/ry = 2 and rotate(-45 ...)
    // (counterclockwise in data = clockwise on screen once y is flipped).
    assert_eq!(num(obstacles[0], "rx"), num(obstacles[0], "ry"));
    let ratio = num(obstacles[1], "rx") / num(obstacles[1], "ry");
    assert!((ratio - 2.0).abs() < 0.01, "{ratio}");
    let tr = obstacles[1].attr("transform").unwrap();
    assert!(tr.starts_with("rotate(-45.0000 "), "{tr}");
    // Equal scale: the circle's radius in px equals 2 × (px per unit along x).
    let start = root.find_id("start").unwrap();
    let goal = root.find_id("goal").unwrap();
    let (sx, sy) = (num(start, "cx"), num(start, "cy"));
    let gx = num(goal, "x") + 6.0;
    let px_per_unit = (gx - sx) / 10.0;
    assert!((num(obstacles[0], "rx") - 2.0 * px_per_unit).abs() < 0.02);

    // y up: the obstacle at y = 5 is above (smaller SVG y) the one at y = 0, and start/goal
    // (both y = 0) share the circle's SVG y.
    assert!(num(obstacles[1], "cy") < num(obstacles[0], "cy"));
    assert!((num(obstacles[0], "cy") - sy).abs() < 0.01);
    assert!((num(goal, "y") + 6.0 - sy).abs() < 0.01);

    // Trajectory: the sample with the largest data y (the middle one) has the smallest SVG y.
    let traj = root.find_id("trajectory").unwrap();
    let pts = points(traj);
    assert_eq!(pts.len(), res.trajectory.len());
    let (imin, _) = pts
        .iter()
        .enumerate()
        .min_by(|a, b| a.1 .1.partial_cmp(&b.1 .1).unwrap())
        .unwrap();
    let (imax, _) = res
        .trajectory
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.position[1].partial_cmp(&b.1.position[1]).unwrap())
        .unwrap();
    assert!(imin.abs_diff(imax) <= 1, "{imin} vs {imax}");
    assert!((pts[0].0 - sx).abs() < 0.01 && (pts[0].1 - sy).abs() < 0.01);

    // Title: escaped name (round-trips through the parser) and the flight time.
    let title = root.children.iter().find(|e| e.name == "title").unwrap();
    assert_eq!(title.text, sc.name.clone().unwrap());
    assert!(svg.contains("ex &lt;1&gt; &amp; &quot;friends&quot; &apos;quoted&apos;"));
    let ft = root.find_id("plot-flight-time").unwrap();
    assert_eq!(ft.text, "7.12346");
    assert_eq!(ft.text, fmt_sig(res.flight_time.unwrap(), 6));

    // Axes labels and panels.
    let texts: Vec<String> = root
        .all()
        .into_iter()
        .filter(|e| e.name == "text")
        .map(|e| e.deep_text())
        .collect();
    assert!(texts.iter().any(|t| t.starts_with("x [")));
    assert!(texts.iter().any(|t| t.starts_with("y [")));
    assert!(texts.iter().any(|t| t.starts_with("t [")));
    assert!(root.find_id("panel-angles").is_some());
    assert!(root.find_id("panel-profile").is_none());
    let yaw_lines = root
        .all()
        .into_iter()
        .filter(|e| e.name == "polyline" && e.has_class("yaw"))
        .count();
    assert!(yaw_lines >= 1);
    // Statistics.
    assert!(texts.iter().any(|t| t == "mesh points: 321"));
    assert!(texts.iter().any(|t| t == "optimality gap: 0.03240"));
}

#[test]
fn svg_with_origin_labels_metres() {
    let sc = scenario_2d(Some(uavplan::scenario::GeoOrigin {
        lat: 45.0,
        lon: 7.0,
        alt: 0.0,
    }));
    let svg = plot(&sc, &result_2d(20));
    let root = parse_xml(&svg).unwrap();
    assert!(root
        .all()
        .iter()
        .any(|e| e.name == "text" && e.deep_text() == "x [m]"));
}

#[test]
fn svg_3d_has_top_view_profile_and_angles() {
    let sc = scenario_3d(None);
    let res = result_3d(200);
    let svg = plot(&sc, &res);
    let root = parse_xml(&svg).expect("well-formed XML");
    for id in ["panel-top", "panel-profile", "panel-angles", "panel-stats"] {
        assert!(root.find_id(id).is_some(), "missing {id}");
    }
    let top = root.find_id("panel-top").unwrap();
    let obstacles: Vec<_> = top
        .all()
        .into_iter()
        .filter(|e| e.name == "ellipse" && e.has_class("obstacle"))
        .collect();
    assert_eq!(obstacles.len(), 3);
    assert!(obstacles[0].has_class("ellipsoid"));
    assert!(obstacles[1].has_class("cylinder"));
    // The ellipsoid's largest cross-section: semi-axes 1.5 × 1.5.
    assert_eq!(num(obstacles[0], "rx"), num(obstacles[0], "ry"));

    // The side profile shades the ellipsoid's vertical extent under the path.
    let prof = root.find_id("panel-profile").unwrap();
    let bands: Vec<_> = prof
        .all()
        .into_iter()
        .filter(|e| e.name == "polygon" && e.has_class("extent"))
        .collect();
    assert_eq!(bands.len(), 1);
    assert_eq!(bands[0].attr("data-index"), Some("0"));
    // The path climbs (z up): the profile's middle point is above its ends.
    let pp = points(root.find_id("profile-path").unwrap());
    assert!(pp[100].1 < pp[0].1 && pp[100].1 < pp[199].1);
    // The band lies below the path at the middle (ellipsoid top at z = 1.5 < 2).
    let band_top = points(bands[0])
        .iter()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min);
    assert!(band_top > pp[100].1);
    // Yaw and pitch.
    let angles = root.find_id("panel-angles").unwrap();
    let classes: Vec<_> = angles
        .all()
        .into_iter()
        .filter(|e| e.name == "polyline")
        .filter_map(|e| e.attr("class").map(str::to_string))
        .collect();
    assert!(classes.iter().any(|c| c == "yaw"));
    assert!(classes.iter().any(|c| c == "pitch"));
    assert_eq!(root.find_id("plot-flight-time").unwrap().text, "9.87654");
}

#[test]
fn svg_failed_result_says_why() {
    let sc = scenario_2d(None);
    let res = failed_result();
    let svg = plot(&sc, &res);
    let root = parse_xml(&svg).expect("well-formed XML");
    let texts: Vec<String> = root
        .all()
        .into_iter()
        .filter(|e| e.name == "text")
        .map(|e| e.deep_text())
        .collect();
    let failure = root
        .all()
        .into_iter()
        .find(|e| e.name == "tspan" && e.has_class("failure"))
        .expect("failure text");
    assert_eq!(
        failure.text,
        "failed: BVP did not converge at step 7 <n=7> & k=0.01"
    );
    assert!(texts.iter().any(|t| t == "no trajectory"));
    assert!(root.find_id("trajectory").is_none());
    // Obstacles are still drawn.
    let n = root
        .all()
        .into_iter()
        .filter(|e| e.name == "ellipse" && e.has_class("obstacle"))
        .count();
    assert_eq!(n, 2);
    assert_eq!(root.find_id("plot-flight-time").unwrap().text, "n/a");
}

#[test]
fn svg_escapes_control_characters() {
    let mut sc = scenario_2d(None);
    sc.name = Some("bad\u{1}name]]>".into());
    let svg = plot(&sc, &result_2d(10));
    parse_xml(&svg).expect("well-formed XML");
}

#[test]
fn fmt_sig_examples() {
    assert_eq!(fmt_sig(14.511234, 6), "14.5112");
    assert_eq!(fmt_sig(0.0123456789, 6), "0.0123457");
    assert_eq!(fmt_sig(123456.7, 6), "123457");
    assert_eq!(fmt_sig(-0.0, 6), "0");
    assert_eq!(fmt_sig(2.0, 6), "2.00000");
}

#[test]
fn svg_3d_marks_cylinder_collisions_and_draws_alternatives() {
    let mut sc = scenario_3d(None);
    // A cylinder right on the diagonal: the profile marks the interval as a collision.
    sc.obstacles
        .push(uavplan::scenario::ObstacleSpec::Cylinder {
            center: vec![4.5, 4.5],
            semi_axes: vec![0.3, 0.3],
            rotation: 0.0,
        });
    let mut res = result_3d(100);
    res.alternatives = Some(vec![uavplan::planner::Alternative {
        flight_time: 10.5,
        path_length: 10.5,
        sides: vec![1, -1, 1, 1],
        trajectory: result_3d(30).trajectory,
    }]);
    let root = parse_xml(&plot(&sc, &res)).unwrap();
    let prof = root.find_id("panel-profile").unwrap();
    let cyl: Vec<_> = prof
        .all()
        .into_iter()
        .filter(|e| e.name == "rect" && e.has_class("cylinder"))
        .collect();
    assert_eq!(cyl.len(), 1);
    assert_eq!(cyl[0].attr("data-index"), Some("3"));
    // Its width ≈ the chord 0.6 (3D distance along the path: the path also climbs there).
    let alts = root
        .all()
        .into_iter()
        .filter(|e| e.name == "polyline" && e.has_class("alternative"))
        .count();
    assert_eq!(alts, 1);
}

#[test]
fn svg_caps_the_view_for_huge_obstacles() {
    let mut sc = scenario_2d(None);
    sc.obstacles.push(uavplan::scenario::ObstacleSpec::Ellipse {
        center: vec![5.0, -1e6],
        semi_axes: vec![1e5, 999_990.0],
        rotation: 0.0,
    });
    let root = parse_xml(&plot(&sc, &result_2d(50))).unwrap();
    let start = root.find_id("start").unwrap();
    let goal = root.find_id("goal").unwrap();
    let dx = goal.attr("x").unwrap().parse::<f64>().unwrap() + 6.0
        - start.attr("cx").unwrap().parse::<f64>().unwrap();
    // start–goal (10 units) still spans a good part of the 470 px panel.
    assert!(dx > 80.0, "{dx}");
    let n = root
        .all()
        .into_iter()
        .filter(|e| e.name == "ellipse" && e.has_class("obstacle"))
        .count();
    assert_eq!(n, 3);
}

/// Tail and tip (pixels) of a `wind-arrow` path `M tail L tip M … L … L …`.
fn arrow_ends(e: &Element) -> ((f64, f64), (f64, f64)) {
    let pts: Vec<(f64, f64)> = e
        .attr("d")
        .unwrap()
        .split_whitespace()
        .map(|t| {
            let (x, y) = t[1..].split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect();
    (pts[0], pts[1])
}

fn wind_arrows(root: &Element) -> Vec<&Element> {
    let layer = root.find_id("wind").expect("a wind layer");
    let mut all = Vec::new();
    layer.walk(&mut all);
    all.into_iter()
        .filter(|e| e.name == "path" && e.has_class("wind-arrow"))
        .collect()
}

fn with_wind(mut sc: uavplan::scenario::Scenario, json: &str) -> uavplan::scenario::Scenario {
    sc.wind = Some(serde_json::from_str(json).unwrap());
    sc
}

#[test]
fn svg_without_wind_has_no_wind_layer_and_zero_wind_is_still_air() {
    let res = result_2d(40);
    let still = plot(&scenario_2d(None), &res);
    assert!(!still.contains("wind"), "no wind elements without a wind");
    let zero = with_wind(scenario_2d(None), r#"{"velocity": [0, 0]}"#);
    assert_eq!(plot(&zero, &res), still);
}

#[test]
fn svg_ex1_wind_draws_a_bounded_lattice_of_east_pointing_arrows() {
    let text = std::fs::read_to_string("scenarios/ex1-wind.json").unwrap();
    let sc: uavplan::scenario::Scenario = serde_json::from_str(&text).unwrap();
    sc.validate().unwrap();
    let res = uavplan::planner::PlanResult::unsolved(&sc);
    let svg = plot(&sc, &res);
    let root = parse_xml(&svg).expect("well-formed XML");
    assert_eq!(svg, plot(&sc, &res));
    let arrows = wind_arrows(&root);
    // A uniform wind: an arrow at every lattice point, no more.
    assert!((64..=196).contains(&arrows.len()), "{}", arrows.len());
    let mut lens = Vec::new();
    for a in &arrows {
        // From 270° (west) at 4.5 with V = 15: towards +x, 0.3 V.
        assert!(
            (num(a, "data-wx") - 0.3).abs() < 1e-9,
            "{:?}",
            a.attr("data-wx")
        );
        assert!(num(a, "data-wy").abs() < 1e-9);
        let (tail, tip) = arrow_ends(a);
        assert!(tip.0 - tail.0 > 5.0, "points east: {tail:?} → {tip:?}");
        assert!((tip.1 - tail.1).abs() < 0.011);
        lens.push(tip.0 - tail.0);
    }
    assert!(
        lens.iter().all(|l| (l - lens[0]).abs() < 0.02),
        "same arrow everywhere"
    );
    // Under the route: the wind layer comes before the obstacles in document order.
    assert!(svg.find(r#"id="wind""#).unwrap() < svg.find(r#"class="obstacle"#).unwrap());
    let scale = root.find_id("wind-scale").unwrap().deep_text();
    assert!(scale.contains("wind 4.50 (30.0 % of V)"), "{scale}");
}

#[test]
fn svg_wind_follows_the_sign_of_the_wind_and_the_units() {
    let res = result_2d(30);
    // From the north (0°): blows towards −y, so on screen (y down) the tip is below the tail.
    let sc = with_wind(
        scenario_2d(Some(uavplan::scenario::GeoOrigin {
            lat: 45.0,
            lon: 7.0,
            alt: 0.0,
        })),
        r#"{"speed": 1, "from_deg": 0}"#,
    );
    let root = parse_xml(&plot(&sc, &res)).unwrap();
    for a in wind_arrows(&root) {
        let (tail, tip) = arrow_ends(a);
        assert!(tip.1 - tail.1 > 3.0 && (tip.0 - tail.0).abs() < 0.011);
    }
    let scale = root.find_id("wind-scale").unwrap().deep_text();
    assert!(scale.contains("wind 1.00 m/s (50.0 % of V)"), "{scale}");
}

#[test]
fn svg_grid_wind_is_sampled_from_the_interpolant_and_not_drawn_outside() {
    // u = 0.2 (x − 5) on x ∈ [−1, 11], y ∈ [−2, 2]: linear, which the interpolant reproduces.
    let u: Vec<Vec<f64>> = (0..5)
        .map(|_| (0..13).map(|i| 0.2 * (i as f64 - 1.0 - 5.0)).collect())
        .collect();
    let v = vec![vec![0.0; 13]; 5];
    let grid = serde_json::json!({"grid": {"origin": [-1.0, -2.0], "spacing": [1.0, 1.0], "u": u, "v": v}});
    let sc = with_wind(scenario_2d(None), &grid.to_string());
    sc.validate().unwrap();
    let svg = plot(&sc, &result_2d(30));
    let root = parse_xml(&svg).unwrap();
    let rect = root
        .all()
        .into_iter()
        .find(|e| e.has_class("wind-grid"))
        .unwrap();
    let (rx, ry) = (num(rect, "x"), num(rect, "y"));
    let (rw, rh) = (num(rect, "width"), num(rect, "height"));
    // The plot's x pixel of data x, from start (0, 0) and goal (10, 0).
    let start = root.find_id("start").unwrap();
    let goal = root.find_id("goal").unwrap();
    let (sx, gx) = (num(start, "cx"), num(goal, "x") + 6.0);
    let data_x = |p: f64| (p - sx) / (gx - sx) * 10.0;
    assert!((data_x(rx) + 1.0).abs() < 0.01 && (data_x(rx + rw) - 11.0).abs() < 0.01);
    let arrows = wind_arrows(&root);
    assert!(!arrows.is_empty() && arrows.len() < 144, "{}", arrows.len());
    let (mut east, mut west) = (0, 0);
    for a in &arrows {
        let (tail, tip) = arrow_ends(a);
        let (mx, my) = ((tail.0 + tip.0) / 2.0, (tail.1 + tip.1) / 2.0);
        assert!(
            mx >= rx && mx <= rx + rw && my >= ry && my <= ry + rh,
            "inside the grid"
        );
        // Fractions of V = 2: 0.1 (x − 5).
        let expect = 0.1 * (data_x(mx) - 5.0);
        assert!((num(a, "data-wx") - expect).abs() < 2e-3, "{expect}");
        if tip.0 > tail.0 {
            east += 1;
            assert!(data_x(mx) > 5.0);
        } else {
            west += 1;
            assert!(data_x(mx) < 5.0);
        }
    }
    assert!(east > 0 && west > 0);
    let scale = root.find_id("wind-scale").unwrap().deep_text();
    assert!(
        scale.contains("60.0 % of V") && scale.contains("grid"),
        "{scale}"
    );
}

#[test]
fn svg_3d_wind_draws_the_horizontal_component() {
    // V = 1: [0.2, −0.1, 0.05] draws (0.2, −0.1) at every lattice point; the scale says so.
    let sc = with_wind(scenario_3d(None), r#"{"velocity": [0.2, -0.1, 0.05]}"#);
    sc.validate().unwrap();
    let root = parse_xml(&plot(&sc, &result_3d(40))).unwrap();
    let arrows = wind_arrows(&root);
    assert_eq!(arrows.len(), 144);
    for a in &arrows {
        let (tail, tip) = arrow_ends(a);
        // East and south: right and down on screen, twice as far right as down.
        let (dx, dy) = (tip.0 - tail.0, tip.1 - tail.1);
        assert!(
            dx > 0.0 && dy > 0.0 && (dx / dy - 2.0).abs() < 0.01,
            "{dx} {dy}"
        );
    }
    let scale = root.find_id("wind-scale").unwrap().deep_text();
    assert!(
        scale.contains("(22.4 % of V)") && scale.contains("horizontal"),
        "{scale}"
    );
}
