//! The connection edge: the listener and its connection limits, API keys and each key's share
//! of the jobs.
pub mod accept;
pub mod auth;
pub mod cache;
pub mod framing;
pub mod layers;
pub mod observe;
pub mod ratelimit;
pub mod serve;
