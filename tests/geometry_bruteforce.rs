//! Geometry: the exact tangent-graph length against a brute-force visibility graph over
//! finely sampled boundaries, on seeded random scenes of rotated, overlapping ellipses.

mod geometry_helpers;

use geometry_helpers::*;
use std::f64::consts::{PI, TAU};
use uavplan::geometry::{best_paths_by_homotopy, shortest_path, Ellipse};

/// Samples per ellipse of the brute force.
const N: usize = 360;

/// Brute force ([`brute_force_graph`]) with each edge weighted by its length.
fn brute_force(start: [f64; 2], goal: [f64; 2], obs: &[Ellipse]) -> f64 {
    brute_force_graph((start, goal), obs, N, |p, q| {
        (q[0] - p[0]).hypot(q[1] - p[1])
    })
}

fn scene(seed: u64, size: f64) -> ([f64; 2], [f64; 2], Vec<Ellipse>) {
    let mut rng = Rng(seed);
    let n = 3 + (rng.next_u64() % 6) as usize;
    let start = [0.0, rng.uniform(0.0, 3.0)];
    let goal = [10.0, rng.uniform(7.0, 10.0)];
    let mut obs = Vec::new();
    while obs.len() < n {
        let e = Ellipse::new(
            [rng.uniform(1.5, 8.5), rng.uniform(1.0, 9.0)],
            [size * rng.uniform(0.4, 2.0), size * rng.uniform(0.3, 1.5)],
            rng.uniform(-PI, PI),
        );
        if e.g(start) > 0.05 && e.g(goal) > 0.05 {
            obs.push(e);
        }
    }
    (start, goal, obs)
}

fn overlapping_pairs(obs: &[Ellipse]) -> usize {
    let mut c = 0;
    for i in 0..obs.len() {
        for j in 0..i {
            if (0..720).any(|k| obs[j].g(obs[i].point(k as f64 * TAU / 720.0)) < 0.0) {
                c += 1;
            }
        }
    }
    c
}

#[test]
fn exact_vs_brute_force_random_scenes() {
    run(0x5eed_0000, 1.0, 5);
}

#[test]
fn exact_vs_brute_force_random_sparse_scenes() {
    run(0xabcd_0000, 0.5, 0);
}

fn run(base: u64, size: f64, min_overlap: usize) {
    let mut with_overlap = 0;
    let mut worst: f64 = 0.0;
    let mut none = 0;
    for seed in 0..20u64 {
        let (s, g, obs) = scene(base + seed, size);
        if overlapping_pairs(&obs) > 0 {
            with_overlap += 1;
        }
        let bf = brute_force(s, g, &obs);
        let ex = shortest_path(s, g, &obs);
        match ex {
            None => {
                none += 1;
                assert!(bf.is_infinite(), "seed {seed}: exact None, brute {bf}")
            }
            Some(p) => {
                check_path(&p, s, g, &obs);
                let rel = (bf - p.length) / p.length;
                worst = worst.max(rel);
                assert!(
                    p.length <= bf * (1.0 + 1e-12),
                    "seed {seed}: exact {} > brute {bf}",
                    p.length
                );
                assert!(
                    rel < 1e-3,
                    "seed {seed}: exact {} brute {bf} rel {rel:e}",
                    p.length
                );
                // homotopy classes: distinct, sorted, first = shortest, all feasible
                let ks = best_paths_by_homotopy(s, g, &obs, 4);
                assert_eq!(ks[0], p);
                for i in 0..ks.len() {
                    check_path(&ks[i], s, g, &obs);
                    if i > 0 {
                        assert!(ks[i].length >= ks[i - 1].length * (1.0 - 1e-12));
                    }
                    for j in 0..i {
                        assert_ne!(ks[i].sides, ks[j].sides);
                    }
                }
            }
        }
    }
    println!(
        "size {size}: scenes with overlapping ellipses {with_overlap}/20, unreachable {none}, \
         worst brute/exact − 1 = {worst:e}"
    );
    assert!(
        with_overlap >= min_overlap,
        "only {with_overlap} scenes with overlaps"
    );
    assert!(none <= 2);
}

#[test]
fn exact_vs_brute_force_slivers_and_nesting() {
    // a small ellipse barely sticking out of a large one (outer common tangents with
    // nearly equal normals), ellipses nested and crossing
    let a = Ellipse::new([0.0, 0.0], [3.0, 1.0], 0.0);
    let cases = [
        vec![a, Ellipse::new([0.0, 0.93], [0.5, 0.1], 0.0)],
        vec![a, Ellipse::new([0.0, 0.95], [0.5, 0.051], 0.0)],
        vec![a, Ellipse::new([0.2, 0.0], [2.81, 0.999], 0.0)],
        vec![a, Ellipse::new([0.3, 0.0], [2.6, 1.02], 0.0)],
        vec![a, Ellipse::new([1.0, 0.0], [2.0, 0.7], 0.3)],
        vec![a, Ellipse::new([0.0, 0.0], [0.99, 2.0], 0.05)],
        vec![
            a,
            Ellipse::new([2.9, 0.1], [0.2, 0.15], 0.0),
            Ellipse::new([-2.0, -0.9], [0.6, 0.2], -0.3),
        ],
    ];
    for (s, g) in [
        ([-5.0, 0.2], [5.0, 0.3]),
        ([-4.0, -2.0], [4.5, 1.4]),
        ([0.5, 3.0], [0.3, -3.0]),
    ] {
        for obs in &cases {
            let bf = brute_force(s, g, obs);
            let p = shortest_path(s, g, obs).unwrap();
            check_path(&p, s, g, obs);
            let rel = (bf - p.length) / p.length;
            assert!(
                p.length <= bf * (1.0 + 1e-12) && rel < 1e-3,
                "{obs:?}: {} vs {bf}",
                p.length
            );
        }
    }
}
