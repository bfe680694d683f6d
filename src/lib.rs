//! # uavplan
//!
//! Minimum-time, obstacle-avoiding UAV trajectories by the indirect optimal-control
//! method of *A minimum-time obstacle-avoidance path planning algorithm for unmanned
//! aerial vehicles* (Hamiltonian BVP, penalty `P = Σ k_i / g_i`, homotopy continuation),
//! served over HTTP.
//!
//! Layers (each depends only on the ones below it):
//!
//! ```text
//! http ──► planner ──► continuation ──► model ──► bvp
//!   │         ├──────► geometry (exact shortest paths, lower bounds)
//!   │         ├──────► scenario ──► model, geo
//!   │         └──────► geo (geodesy, WGS84 frames, geofences)
//!   └────────► render (SVG plots, CSV / GeoJSON / QGroundControl exports)
//! setting (each solver setting's meaning, default, range): below all, read by every layer
//! ```
//!
//! * [`bvp`] — a general two-point BVP solver (Lobatto IIIA / MIRK collocation with
//!   deferred corrections, adaptive mesh, damped Newton on the almost-block-diagonal
//!   system). Knows nothing about UAVs.
//! * [`model`] — obstacles as quadrics, the optimal-control problem of the paper (eqs. 10–12
//!   and the 3D analogue of section 4) as a [`bvp::Problem`].
//! * [`scenario`] — the request JSON and its validation (one input module); its obstacles
//!   become the model's quadrics.
//! * [`geo`] — geodesy, the local frame of WGS84 scenarios, GeoJSON geofences fitted as
//!   ellipses; below the scenario, which only calls it.
//! * [`geometry`] — exact shortest and fastest paths among ellipses, homotopy classes, the 3D
//!   roadmap: the lower bound and the seeds of strategy `global`.
//! * [`continuation`] — the paper's continuation (section 3.3), both strategies.
//! * [`planner`] — scenario in, [`planner::PlanResult`] out.
//! * [`render`] — SVG figures and fleet exports of a result.
//! * [`setting`] — every numeric setting of the request's `solver` object defined once
//!   (meaning, default, valid range); the scenario validates against it, the layers' defaults
//!   are its defaults.
//! * `http` — the axum service (the only module that sees axum or tokio); built with the
//!   default `service` feature. Without it (`--no-default-features`) the crate is the planner
//!   alone, with no async runtime, HTTP stack or allocator.
pub mod bvp;
pub mod continuation;
pub mod geo;
pub mod geometry;
#[cfg(feature = "service")]
pub mod http;
pub mod model;
pub mod planner;
pub mod render;
pub mod scenario;
pub mod setting;
