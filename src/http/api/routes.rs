//! The routes of the API, declared once: [`ROUTES`] (method, path, handler and its layers).
//! The router is built from that table and the OpenAPI test reads it.
use std::sync::Arc;
use std::time::Duration;

use axum::error_handling::HandleErrorLayer;
use axum::http::StatusCode;
use axum::routing::{delete, get, post, MethodRouter};
use axum::{BoxError, Router};
use tower::limit::GlobalConcurrencyLimitLayer;
use tower::load_shed::LoadShedLayer;
use tower::ServiceBuilder;
use tower_http::timeout::TimeoutLayer;

use super::{events, exports, health, metrics, plans, scenarios, solve};
use crate::http::edge;
use crate::http::error::ApiError;
use crate::http::state::AppState;
use crate::http::telemetry::Metrics;

/// One route: its method and path pattern, whether the `--admin-addr` listener serves it too,
/// and its handler with its layers. [`ROUTES`] is the only list of routes.
pub struct Route {
    /// The HTTP method.
    pub method: &'static str,
    /// The path pattern (axum's `{param}` syntax, as in `api/openapi.yaml`).
    pub path: &'static str,
    /// Served by the admin listener as well (the probes and the metrics).
    pub admin: bool,
    handler: fn(&RouteLayers) -> MethodRouter<AppState>,
}

/// Every route of the API. The router is built from this table and the OpenAPI test reads it.
/// The `/v1` routes share the limit of requests in flight, except the event stream (it has its
/// own limits, `--sse-max-*`); the probes, `/metrics` and the document stay answerable under
/// overload.
pub static ROUTES: &[Route] = &[
    route("POST", "/v1/plans", |l| l.api(l.paced(post(plans::create)))),
    route("GET", "/v1/plans", |l| l.api(get(plans::list))),
    route("GET", "/v1/plans/{id}", |l| l.api(get(plans::get_one))),
    route("DELETE", "/v1/plans/{id}", |l| l.api(delete(plans::cancel))),
    route("GET", "/v1/plans/{id}/events", |_| get(events::stream)),
    route("GET", "/v1/plans/{id}/plot.svg", |l| {
        l.api(get(exports::plot_svg))
    }),
    route("GET", "/v1/plans/{id}/trajectory.csv", |l| {
        l.api(get(exports::trajectory_csv))
    }),
    route("GET", "/v1/plans/{id}/trajectory.geojson", |l| {
        l.api(get(exports::trajectory_geojson))
    }),
    route("GET", "/v1/plans/{id}/mission.plan", |l| {
        l.api(get(exports::mission_plan))
    }),
    route("GET", "/v1/scenarios", |l| {
        l.api(get(scenarios::list_scenarios))
    }),
    // No request timeout: it is bounded by the solve time limit.
    route("POST", "/v1/solve", |l| {
        l.limited(l.paced(post(solve::solve)))
    }),
    admin("GET", "/healthz", |l| l.timed(get(health::healthz))),
    admin("GET", "/readyz", |l| l.timed(get(health::readyz))),
    admin("GET", "/metrics", |l| l.timed(get(metrics::metrics))),
    route("GET", "/openapi.yaml", |l| l.timed(get(health::openapi))),
];

/// A route of the API listener only.
const fn route(
    method: &'static str,
    path: &'static str,
    handler: fn(&RouteLayers) -> MethodRouter<AppState>,
) -> Route {
    Route {
        method,
        path,
        admin: false,
        handler,
    }
}

/// A route of both listeners.
const fn admin(
    method: &'static str,
    path: &'static str,
    handler: fn(&RouteLayers) -> MethodRouter<AppState>,
) -> Route {
    Route {
        admin: true,
        ..route(method, path, handler)
    }
}

/// The layers a route may get: the request time limit and the limit of requests in flight.
#[derive(Clone)]
pub struct RouteLayers {
    request_timeout: Duration,
    in_flight: GlobalConcurrencyLimitLayer,
    max_in_flight: usize,
    metrics: Arc<Metrics>,
    state: AppState,
}

impl RouteLayers {
    fn of(state: &AppState) -> Self {
        Self {
            request_timeout: state.config.request_timeout,
            in_flight: GlobalConcurrencyLimitLayer::with_semaphore(state.in_flight.clone()),
            max_in_flight: state.config.max_in_flight,
            metrics: state.metrics.clone(),
            state: state.clone(),
        }
    }

    /// The RateLimit fields of the caller's key share ([`edge::ratelimit`]) on every answer.
    fn paced(&self, route: MethodRouter<AppState>) -> MethodRouter<AppState> {
        route.layer(axum::middleware::from_fn_with_state(
            self.state.clone(),
            edge::ratelimit::fields,
        ))
    }

    /// The request time limit (408).
    fn timed(&self, route: MethodRouter<AppState>) -> MethodRouter<AppState> {
        route.layer(TimeoutLayer::with_status_code(
            StatusCode::REQUEST_TIMEOUT,
            self.request_timeout,
        ))
    }

    /// One of the shared `--max-in-flight` permits while the request is handled (up to its
    /// response head); with none free, 503 `overloaded` at once instead of a wait.
    fn limited(&self, route: MethodRouter<AppState>) -> MethodRouter<AppState> {
        let (max, metrics) = (self.max_in_flight, self.metrics.clone());
        let shed = move |e: BoxError| {
            let metrics = metrics.clone();
            async move {
                if e.is::<tower::load_shed::error::Overloaded>() {
                    metrics.request_shed();
                    ApiError::Overloaded(max)
                } else {
                    ApiError::Internal(format!("request limit: {e}"))
                }
            }
        };
        route.layer(
            ServiceBuilder::new()
                .layer(HandleErrorLayer::new(shed))
                .layer(LoadShedLayer::new())
                .layer(self.in_flight.clone()),
        )
    }

    /// Both; the time limit inside the permit, so a request that times out gives its permit
    /// back with its 408.
    fn api(&self, route: MethodRouter<AppState>) -> MethodRouter<AppState> {
        self.limited(self.timed(route))
    }
}

/// The router of the API, with its middleware.
pub fn app(state: AppState) -> Router {
    let web_dir = state.config.web_dir.clone();
    let router = router(&state, false, web_dir);
    edge::layers::with_middleware(state, router)
}

/// The router of the `--admin-addr` listener: the [`ROUTES`] marked `admin`, with the API's
/// middleware.
pub fn admin_app(state: AppState) -> Router {
    let router = router(&state, true, None);
    edge::layers::with_middleware(state, router)
}

/// The [`ROUTES`] (only the `admin` ones with `admin_only`), with the static files of
/// `web_dir` if any.
fn router(
    state: &AppState,
    admin_only: bool,
    web_dir: Option<std::path::PathBuf>,
) -> Router<AppState> {
    let layers = RouteLayers::of(state);
    let mut router: Router<AppState> = Router::new();
    for r in ROUTES.iter().filter(|r| r.admin || !admin_only) {
        router = router.route(r.path, (r.handler)(&layers));
    }
    match web_dir {
        Some(dir) => router.fallback_service(tower_http::services::ServeDir::new(dir).fallback(
            axum::handler::HandlerWithoutStateExt::into_service(not_found),
        )),
        None => router.fallback(not_found),
    }
}

async fn not_found(uri: axum::http::Uri) -> ApiError {
    ApiError::RouteNotFound(uri.path().to_string())
}
