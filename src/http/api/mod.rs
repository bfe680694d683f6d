//! The API: one file per resource (plans, their events and exports, the synchronous solve, the
//! probes, the metrics and the scenarios), with what their handlers share.
pub mod events;
pub mod exports;
pub mod health;
pub mod metrics;
pub mod plans;
pub mod routes;
pub mod scenarios;
pub mod solve;
