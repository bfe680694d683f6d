//! Geometry: analytic cases, the paper's examples, feasibility, resampling, homotopy classes.

mod geometry_helpers;

use geometry_helpers::*;
use std::f64::consts::PI;
use uavplan::geometry::{best_paths_by_homotopy, path_length_3d_cylinders, shortest_path, Ellipse};

#[test]
fn no_obstacles_straight_line() {
    let p = shortest_path([1.0, 2.0], [4.0, 6.0], &[]).unwrap();
    assert!((p.length - 5.0).abs() < 1e-14);
    assert_eq!(p.points, vec![[1.0, 2.0], [4.0, 6.0]]);
    assert!(p.sides.is_empty());
    // an obstacle off the segment does not matter
    let obs = [Ellipse::new([2.0, 6.0], [1.0, 0.5], 0.3)];
    let p = shortest_path([1.0, 2.0], [4.0, 6.0], &obs).unwrap();
    assert!((p.length - 5.0).abs() < 1e-14);
    assert_eq!(p.sides, vec![1]); // the obstacle is on the left of the path
}

#[test]
fn unit_circle_on_the_segment_analytic() {
    // unit circle at the origin, start (−d, 0), goal (d, 0): each tangent has length
    // sqrt(d² − 1); the tangent points are at angle acos(1/d) from the axis seen from
    // the centre, so the arc spans π − 2 acos(1/d):  L = 2 sqrt(d² − 1) + π − 2 acos(1/d).
    for d in [1.05, 1.5, 2.0, 5.0, 40.0] {
        let obs = [Ellipse::circle([0.0, 0.0], 1.0)];
        let p = shortest_path([-d, 0.0], [d, 0.0], &obs).unwrap();
        let exact = 2.0 * (d * d - 1.0f64).sqrt() + PI - 2.0 * (1.0 / d).acos();
        assert!(
            (p.length - exact).abs() < 1e-12 * exact,
            "d = {d}: {} vs {exact}",
            p.length
        );
        check_path(&p, [-d, 0.0], [d, 0.0], &obs);
        assert!(p.sides[0] == 1 || p.sides[0] == -1);
        // both classes have the same length
        let ks = best_paths_by_homotopy([-d, 0.0], [d, 0.0], &obs, 5);
        assert!(ks.len() >= 2);
        assert_eq!(ks[0], p);
        assert_eq!(ks[0].sides[0], -ks[1].sides[0]);
        assert!((ks[1].length - exact).abs() < 1e-12 * exact);
    }
}

#[test]
fn rotated_ellipse_symmetry() {
    // an ellipse rotated by θ with start/goal rotated by θ gives the same length
    let base = shortest_path(
        [-4.0, 0.3],
        [5.0, -0.2],
        &[Ellipse::new([0.0, 0.0], [2.0, 0.7], 0.0)],
    )
    .unwrap()
    .length;
    for th in [0.4f64, 1.3, 2.9, -2.0] {
        let r = |p: [f64; 2]| {
            [
                p[0] * th.cos() - p[1] * th.sin(),
                p[0] * th.sin() + p[1] * th.cos(),
            ]
        };
        let c = r([0.0, 0.0]);
        let obs = [Ellipse::new([c[0] + 1.0, c[1] - 2.0], [2.0, 0.7], th)];
        let s = r([-4.0, 0.3]);
        let g = r([5.0, -0.2]);
        let (s, g) = ([s[0] + 1.0, s[1] - 2.0], [g[0] + 1.0, g[1] - 2.0]);
        let p = shortest_path(s, g, &obs).unwrap();
        assert!(
            (p.length - base).abs() < 1e-11 * base,
            "{th}: {} vs {base}",
            p.length
        );
        check_path(&p, s, g, &obs);
    }
}

#[test]
fn paper_examples_exact_optima() {
    let p1 = shortest_path([0.0, 0.0], [10.0, 10.0], &ex1()).unwrap();
    let p2 = shortest_path([0.0, 0.0], [10.0, 10.0], &ex2()).unwrap();
    let p3 = shortest_path([0.0, 0.0], [10.0, 10.0], &ex3()).unwrap();
    let l3 = path_length_3d_cylinders(p3.length, 1.5);
    println!(
        "ex1 {:.9} ex2 {:.9} ex3 xy {:.9} 3d {:.9}",
        p1.length, p2.length, p3.length, l3
    );
    assert!((p1.length - 14.75515).abs() < 1e-5, "ex1 {}", p1.length);
    assert!((p2.length - 15.91715).abs() < 1e-5, "ex2 {}", p2.length);
    assert!((l3 - 15.02136).abs() < 1e-5, "ex3 {l3}");
    check_path(&p1, [0.0, 0.0], [10.0, 10.0], &ex1());
    check_path(&p2, [0.0, 0.0], [10.0, 10.0], &ex2());
    check_path(&p3, [0.0, 0.0], [10.0, 10.0], &ex3());
}

#[test]
fn path_length_3d_formula() {
    assert_eq!(path_length_3d_cylinders(3.0, 4.0), 5.0);
    assert_eq!(path_length_3d_cylinders(2.0, 0.0), 2.0);
}

#[test]
fn homotopy_classes_example_1() {
    let obs = ex1();
    let sp = shortest_path([0.0, 0.0], [10.0, 10.0], &obs).unwrap();
    let ks = best_paths_by_homotopy([0.0, 0.0], [10.0, 10.0], &obs, 6);
    for p in &ks {
        println!("{:.6} {:?}", p.length, p.sides);
        check_path(p, [0.0, 0.0], [10.0, 10.0], &obs);
    }
    assert!(ks.len() >= 3, "only {} classes", ks.len());
    assert_eq!(ks[0], sp);
    for w in ks.windows(2) {
        assert!(w[1].length >= w[0].length * (1.0 - 1e-12));
    }
    for i in 0..ks.len() {
        for j in 0..i {
            assert_ne!(ks[i].sides, ks[j].sides);
        }
    }
}

#[test]
fn homotopy_classes_examples_2_3() {
    for obs in [ex2(), ex3()] {
        let ks = best_paths_by_homotopy([0.0, 0.0], [10.0, 10.0], &obs, 8);
        assert!(ks.len() >= 3);
        assert_eq!(
            ks[0],
            shortest_path([0.0, 0.0], [10.0, 10.0], &obs).unwrap()
        );
        for w in ks.windows(2) {
            assert!(w[1].length >= w[0].length * (1.0 - 1e-12));
        }
        for i in 0..ks.len() {
            check_path(&ks[i], [0.0, 0.0], [10.0, 10.0], &obs);
            for j in 0..i {
                assert_ne!(ks[i].sides, ks[j].sides);
            }
        }
    }
}

#[test]
fn resample_and_headings() {
    let p = shortest_path([0.0, 0.0], [10.0, 10.0], &ex1()).unwrap();
    let m = 101;
    let pts = p.resample_uniform(m);
    let hs = p.headings(m);
    assert_eq!(pts.len(), m);
    assert_eq!(hs.len(), m);
    assert_eq!(pts[0], [0.0, 0.0]);
    assert!((pts[m - 1][0] - 10.0).abs() < 1e-9 && (pts[m - 1][1] - 10.0).abs() < 1e-9);
    let step = p.polyline_length() / (m - 1) as f64;
    for w in pts.windows(2) {
        let d = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        // chord ≤ arc step, and close to it (the path is smooth)
        assert!(
            d <= step * (1.0 + 1e-9) && d >= step * 0.98,
            "{d} vs {step}"
        );
    }
    // headings: consistent with the displacement between neighbouring samples
    for i in 0..m - 1 {
        let d = [pts[i + 1][0] - pts[i][0], pts[i + 1][1] - pts[i][1]];
        let a = d[1].atan2(d[0]);
        let diff = (a - hs[i] + PI).rem_euclid(2.0 * PI) - PI;
        assert!(diff.abs() < 0.2, "heading {i}: {} vs {a}", hs[i]);
    }
    assert!(p.resample_uniform(0).is_empty());
    assert_eq!(p.resample_uniform(1), vec![[0.0, 0.0]]);
}

#[test]
fn start_inside_or_enclosed() {
    let obs = [Ellipse::circle([0.0, 0.0], 1.0)];
    assert!(shortest_path([0.2, 0.1], [5.0, 0.0], &obs).is_none());
    assert!(shortest_path([5.0, 0.0], [0.2, 0.1], &obs).is_none());
    assert!(best_paths_by_homotopy([0.2, 0.1], [5.0, 0.0], &obs, 3).is_empty());
    // goal enclosed by a ring of overlapping ellipses
    let ring: Vec<Ellipse> = (0..8)
        .map(|k| {
            let a = k as f64 * PI / 4.0;
            Ellipse::new([3.0 * a.cos(), 3.0 * a.sin()], [1.6, 0.5], a + PI / 2.0)
        })
        .collect();
    assert!(shortest_path([0.0, 0.0], [10.0, 0.0], &ring).is_none());
}

#[test]
fn start_on_boundary_and_touching() {
    // start on the boundary of a circle (closed free space)
    let obs = [Ellipse::circle([0.0, 0.0], 1.0)];
    let p = shortest_path([-1.0, 0.0], [3.0, 0.0], &obs).unwrap();
    // arc from angle π to acos(1/3), then the tangent: π − acos(1/3) + sqrt(8)
    let exact = PI - (1.0f64 / 3.0).acos() + 8.0f64.sqrt();
    assert!((p.length - exact).abs() < 1e-10, "{} vs {exact}", p.length);
    // a segment tangent to a circle is allowed
    let obs = [Ellipse::circle([0.0, 1.0], 1.0)];
    let p = shortest_path([-3.0, 0.0], [3.0, 0.0], &obs).unwrap();
    assert!((p.length - 6.0).abs() < 1e-12);
}

#[test]
fn overlapping_and_nested() {
    // two overlapping ellipses forming a cross, plus one nested inside
    let obs = [
        Ellipse::new([0.0, 0.0], [3.0, 0.6], 0.0),
        Ellipse::new([0.0, 0.0], [3.0, 0.6], PI / 2.0),
        Ellipse::new([0.3, 0.1], [0.3, 0.2], 0.5),
    ];
    let (s, g) = ([-4.0, -1.0], [4.0, 1.5]);
    let p = shortest_path(s, g, &obs).unwrap();
    check_path(&p, s, g, &obs);
    // the cross is passed by the bridge between the arm tips: it is a convex-hull path
    // the nested ellipse and the cross centre lie on the same side
    assert_eq!(p.sides[0], p.sides[1]);
    let ks = best_paths_by_homotopy(s, g, &obs, 4);
    for q in &ks {
        check_path(q, s, g, &obs);
        assert_eq!(q.sides[0], q.sides[1]);
    }
}

#[test]
#[ignore]
fn timing_example_1() {
    let obs = ex1();
    let n = 2000;
    let t = std::time::Instant::now();
    let mut l = 0.0;
    for _ in 0..n {
        l += shortest_path([0.0, 0.0], [10.0, 10.0], &obs)
            .unwrap()
            .length;
    }
    let dt = t.elapsed().as_secs_f64() / n as f64;
    println!("ex1 shortest_path: {:.1} µs ({l})", dt * 1e6);
    let t = std::time::Instant::now();
    let ks = best_paths_by_homotopy([0.0, 0.0], [10.0, 10.0], &obs, 5);
    println!(
        "ex1 5 classes: {:.2} ms ({})",
        t.elapsed().as_secs_f64() * 1e3,
        ks.len()
    );
    let mut rng = Rng(7);
    let many: Vec<Ellipse> = (0..64)
        .map(|_| {
            Ellipse::new(
                [rng.uniform(1.0, 29.0), rng.uniform(1.0, 29.0)],
                [rng.uniform(0.3, 1.2), rng.uniform(0.3, 1.2)],
                rng.uniform(0.0, PI),
            )
        })
        .filter(|e| e.g([0.0, 0.0]) > 0.0 && e.g([30.0, 30.0]) > 0.0)
        .collect();
    let t = std::time::Instant::now();
    let p = shortest_path([0.0, 0.0], [30.0, 30.0], &many).unwrap();
    println!(
        "{} ellipses shortest_path: {:.2} ms ({})",
        many.len(),
        t.elapsed().as_secs_f64() * 1e3,
        p.length
    );
    let t = std::time::Instant::now();
    let ks = best_paths_by_homotopy([0.0, 0.0], [30.0, 30.0], &many, 5);
    let t2 = std::time::Instant::now();
    let ks40 = best_paths_by_homotopy([0.0, 0.0], [30.0, 30.0], &many, 40);
    println!(
        "{} ellipses 40 classes: {:.2} ms ({}, longest {:.4} vs shortest {:.4})",
        many.len(),
        t2.elapsed().as_secs_f64() * 1e3,
        ks40.len(),
        ks40.last().unwrap().length,
        ks40[0].length
    );
    println!(
        "{} ellipses 5 classes: {:.2} ms ({})",
        many.len(),
        t.elapsed().as_secs_f64() * 1e3,
        ks.len()
    );
}

/// Largest turning angle between consecutive non-degenerate pieces of the polyline.
fn max_turn(p: &uavplan::geometry::GeoPath) -> f64 {
    let mut dirs = Vec::new();
    for w in p.points.windows(2) {
        let d = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
        if d[0].hypot(d[1]) > 1e-12 {
            dirs.push(d[1].atan2(d[0]));
        }
    }
    dirs.windows(2)
        .map(|w| ((w[1] - w[0] + PI).rem_euclid(2.0 * PI) - PI).abs())
        .fold(0.0, f64::max)
}

#[test]
fn paths_are_g1_smooth() {
    // at tangent points the path continues along the boundary in the direction of travel:
    // no corner larger than one arc piece (≤ 2π/64) anywhere
    for obs in [ex1(), ex2(), ex3()] {
        for p in best_paths_by_homotopy([0.0, 0.0], [10.0, 10.0], &obs, 6) {
            let t = max_turn(&p);
            assert!(t <= 2.0 * PI / 64.0 + 1e-9, "turn {t}");
        }
    }
}

#[test]
fn nearly_nested_sliver() {
    // B barely sticks out of A: the outer common tangents are very close in direction
    // (their roots in the normal angle are < 1 grid cell apart); the path must wrap the
    // union A ∪ B, with the short bridge A–B, not be blocked.
    let a = Ellipse::new([0.0, 0.0], [3.0, 1.0], 0.0);
    let b = Ellipse::new([0.0, 0.93], [0.5, 0.1], 0.0);
    let obs = [a, b];
    let (s, g) = ([-5.0, 0.2], [5.0, 0.3]);
    let p = shortest_path(s, g, &obs).unwrap();
    check_path(&p, s, g, &obs);
    let ks = best_paths_by_homotopy(s, g, &obs, 3);
    assert!(ks.len() >= 2);
    for q in &ks {
        check_path(q, s, g, &obs);
    }
    // compare with the path around A alone, which the sliver may only lengthen
    let pa = shortest_path(s, g, &[a]).unwrap();
    assert!(p.length >= pa.length - 1e-12);
}

#[test]
fn eccentric_ellipse_arc_length() {
    // arc length quadrature on a very flat ellipse: half perimeter around a needle
    let e = Ellipse::new([0.0, 0.0], [4.0, 0.05], 0.2);
    let per = e.perimeter();
    assert!((e.arc_length(0.0, PI) - 0.5 * per).abs() < 1e-12 * per);
    // exact perimeter by the arithmetic–geometric mean:
    // P = 2πa (1 − Σ_{n≥0} 2^{n−1} c_n²) / M(1, b/a), c_0² = 1 − (b/a)², c_{n+1} = (a_n − g_n)/2
    let (a, b) = (4.0f64, 0.05f64);
    let (mut an, mut gn) = (1.0f64, b / a);
    let mut sum = 0.5 * (1.0 - (b / a).powi(2));
    let mut w = 1.0;
    for _ in 0..30 {
        let c = 0.5 * (an - gn);
        (an, gn) = (0.5 * (an + gn), (an * gn).sqrt());
        sum += w * c * c;
        w *= 2.0;
    }
    let exact = 2.0 * PI * a * (1.0 - sum) / an;
    assert!((per - exact).abs() < 1e-11 * exact, "{per} vs {exact}");
    // and a moderately eccentric one
    let e = Ellipse::new([1.0, 2.0], [2.25, 1.5], 0.7);
    let (mut an, mut gn) = (1.0f64, 1.5 / 2.25);
    let mut sum = 0.5 * (1.0 - (1.5f64 / 2.25).powi(2));
    let mut w = 1.0;
    for _ in 0..30 {
        let c = 0.5 * (an - gn);
        (an, gn) = (0.5 * (an + gn), (an * gn).sqrt());
        sum += w * c * c;
        w *= 2.0;
    }
    let exact = 2.0 * PI * 2.25 * (1.0 - sum) / an;
    assert!((e.perimeter() - exact).abs() < 1e-13 * exact);
}

#[test]
fn degenerate_inputs() {
    let obs = [Ellipse::circle([0.0, 0.0], 1.0)];
    let p = shortest_path([2.0, 2.0], [2.0, 2.0], &obs).unwrap();
    assert_eq!(p.length, 0.0);
    assert_eq!(p.points, vec![[2.0, 2.0], [2.0, 2.0]]);
    assert_eq!(p.resample_uniform(3), vec![[2.0, 2.0]; 3]);
    assert!(shortest_path([f64::NAN, 0.0], [3.0, 0.0], &obs).is_none());
    assert!(shortest_path([-3.0, 0.0], [3.0, 0.0], &[Ellipse::circle([0.0, 0.0], 0.0)]).is_none());
    assert!(best_paths_by_homotopy([-3.0, 0.0], [3.0, 0.0], &obs, 0).is_empty());
    // identical duplicated obstacles behave like one
    let one = shortest_path([-3.0, 0.1], [3.0, 0.0], &obs).unwrap();
    let two = shortest_path([-3.0, 0.1], [3.0, 0.0], &[obs[0], obs[0]]).unwrap();
    assert!(
        (one.length - two.length).abs() < 1e-12,
        "{} vs {}",
        one.length,
        two.length
    );
}

/// A 2 × 1e-6 needle across the segment: the path wraps 1.85 rad of its boundary, which at
/// 0.1 % of the minor semi-axis per point asked for ~4·10⁹ points (an OOM found by the fuzz run)
/// before the per-revolution cap.
#[test]
fn extreme_aspect_ratio_has_a_bounded_polyline() {
    let needle = Ellipse::new([0.0, 0.0], [2.0, 1e-6], 0.0);
    let p = shortest_path([2.5, 0.0], [-2.5, 0.0], &[needle]).expect("reachable");
    assert!(p.points.len() < 100_000, "{} points", p.points.len());
    assert!(p.points.iter().all(|q| needle.g(*q) >= -1e-9));
    // Over the top: two tangent segments of ≈ 0.9 (touching at x = ±2·0.8) and ≈ 3.2 of boundary.
    assert!((p.length - 5.0).abs() < 0.01, "length {}", p.length);
}
