//! The HTTP service (axum). The only module that sees axum or tokio.
//!
//! Its rooms, each importing only the ones listed before it (ARCHITECTURE.md, "The service"):
//!
//! * [`telemetry`] and [`trace`]: the metrics, the spans and the log subscriber;
//! * [`jobs`]: the job model, its states and events (plain std; it wakes the async side through
//!   a `tokio::sync::watch` per job);
//! * [`workers`]: the fixed pool of worker OS threads that run the jobs;
//! * [`store`]: the [`JobStore`] seam, with the embedded memory store and the Redis store;
//! * [`webhooks`]: the completion callbacks;
//! * [`error`]: the API's problem documents; [`config`]: the settings; [`state`]: what the
//!   handlers share;
//! * [`edge`]: the listener, connection limits, framing, API keys, each key's share, caching
//!   and the middleware;
//! * [`api`]: the routes, declared once in [`ROUTES`], and their handlers, one file per
//!   resource;
//! * [`server`]: [`Server`] binds and runs it with graceful shutdown; [`serve_main`] is
//!   `uavplan serve`.
pub mod api;
pub mod config;
pub mod edge;
pub mod error;
pub mod jobs;
pub mod server;
pub mod state;
pub mod store;
pub mod telemetry;
pub mod trace;
pub mod webhooks;
pub mod workers;

pub use api::routes::{admin_app, app, Route, ROUTES};
pub use config::{Config, ConfigError, LogFormat, ServeArgs, ServeError};
pub use error::ApiError;
pub use jobs::{Job, JobStatus};
pub use server::{init_tracing, serve_main, Server};
pub use state::{AppState, ShutdownHandle};
pub use store::JobStore;
pub use telemetry::Metrics;
pub use workers::pool::{default_planner, PlanFn, Pool};
