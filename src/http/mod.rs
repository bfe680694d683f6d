//! The HTTP service (axum). The only module that sees axum or tokio.
//!
//! * [`app`] builds the router from an [`AppState`]; [`Server`] binds it to a socket and runs it
//!   with graceful shutdown; [`serve_main`] is `uavplan serve`.
//! * [`pool`] and [`jobs`] (worker threads, queue, job store) are plain std and know nothing of
//!   axum; they wake the async side through a `tokio::sync::watch` per job.
//!
//! Routes are listed once, in [`ROUTES`]; the router is built from that table and
//! `api/openapi.yaml` is checked against it by the tests.
pub mod accept;
pub mod auth;
pub mod blocking;
pub mod config;
pub mod error;
pub mod events;
pub mod exports;
pub mod health;
pub mod jobs;
pub mod metrics;
pub mod plans;
pub mod pool;
pub mod quota;
pub mod release;
pub mod scenarios;
pub mod sched;
pub mod serve;
pub mod solve;
pub mod state;
pub mod store;
pub mod telemetry;
pub mod trace;
pub mod webhooks;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use axum::error_handling::HandleErrorLayer;
use axum::extract::{MatchedPath, Request, State};
use axum::http::{header, HeaderName, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::routing::{delete, get, post, MethodRouter};
use axum::{BoxError, Router};
use tower::limit::GlobalConcurrencyLimitLayer;
use tower::load_shed::LoadShedLayer;
use tower::ServiceBuilder;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::compression::CompressionLayer;
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::timeout::TimeoutLayer;

pub use config::{Config, ConfigError, LogFormat, ServeArgs};
pub use error::ApiError;
pub use jobs::{Job, JobStatus};
pub use pool::{default_planner, PlanFn, Pool};
pub use state::{AppState, ShutdownHandle};
pub use store::JobStore;
pub use telemetry::Metrics;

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
struct RouteLayers {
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

    /// The RateLimit fields of the caller's key share ([`quota`]) on every answer.
    fn paced(&self, route: MethodRouter<AppState>) -> MethodRouter<AppState> {
        route.layer(axum::middleware::from_fn_with_state(
            self.state.clone(),
            quota::fields,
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
    with_middleware(state, false, web_dir)
}

/// The router of the `--admin-addr` listener: the [`ROUTES`] marked `admin`, with the API's
/// middleware.
pub fn admin_app(state: AppState) -> Router {
    with_middleware(state, true, None)
}

/// The [`ROUTES`] (only the `admin` ones with `admin_only`), the static files of `web_dir` if
/// any, and the middleware.
fn with_middleware(
    state: AppState,
    admin_only: bool,
    web_dir: Option<std::path::PathBuf>,
) -> Router {
    let cfg = state.config.clone();
    let layers = RouteLayers::of(&state);
    let mut router: Router<AppState> = Router::new();
    for r in ROUTES.iter().filter(|r| r.admin || !admin_only) {
        router = router.route(r.path, (r.handler)(&layers));
    }
    let router = match web_dir {
        Some(dir) => router.fallback_service(tower_http::services::ServeDir::new(dir).fallback(
            axum::handler::HandlerWithoutStateExt::into_service(not_found),
        )),
        None => router.fallback(not_found),
    };
    // CORS only for the configured origins (off by default: the viewer is same-origin).
    let cors = (!cfg.cors_allow_origins.is_empty()).then(|| {
        CorsLayer::new()
            .allow_origin(AllowOrigin::list(cfg.cors_allow_origins.clone()))
            .allow_methods([Method::GET, Method::POST, Method::DELETE])
            .allow_headers([
                header::CONTENT_TYPE,
                header::AUTHORIZATION,
                HeaderName::from_static("idempotency-key"),
                HeaderName::from_static("last-event-id"),
            ])
            .expose_headers([
                header::LOCATION,
                header::RETRY_AFTER,
                trace::X_REQUEST_ID.clone(),
                HeaderName::from_static("x-job-id"),
                header::CONTENT_DISPOSITION,
                HeaderName::from_static("x-plan-status"),
                HeaderName::from_static("idempotent-replayed"),
                header::ETAG,
            ])
    });
    router
        .layer(axum::extract::DefaultBodyLimit::disable())
        .layer(RequestBodyLimitLayer::new(cfg.body_limit))
        .layer(axum::middleware::from_fn(accept::negotiate))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            auth::authenticate,
        ))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            finish_response,
        ))
        // gzip / br when the client asks; not for SSE (it would buffer the stream), images or
        // tiny bodies (the default predicate). Fastest level: one async thread compresses.
        .layer(
            CompressionLayer::new()
                .gzip(true)
                .br(true)
                .quality(tower_http::CompressionLevel::Fastest),
        )
        .layer(tower::util::option_layer(cors))
        .layer(CatchPanicLayer::custom(
            |_: Box<dyn std::any::Any + Send>| {
                ApiError::Internal("a request handler panicked".into()).into_response()
            },
        ))
        .layer(axum::middleware::from_fn(reject_ambiguous_framing))
        // Outermost: every answer gets its request id, span and access-log line.
        .layer(axum::middleware::from_fn(trace::observe))
        .with_state(state)
}

async fn not_found(uri: axum::http::Uri) -> ApiError {
    ApiError::RouteNotFound(uri.path().to_string())
}

/// `Cache-Control` of a finished job's view and exports (they no longer change; private: they
/// may be a key's own).
pub const CACHE_FINISHED: &str = "private, max-age=300";

/// A weak ETag of a response body (weak: the compressed and identity forms share it).
pub fn etag(body: &[u8]) -> axum::http::HeaderValue {
    use std::hash::{Hash, Hasher};
    let mut h = std::hash::DefaultHasher::new();
    body.hash(&mut h);
    axum::http::HeaderValue::from_str(&format!("W/\"{:016x}-{:x}\"", h.finish(), body.len()))
        .expect("an ETag is ASCII")
}

/// Whether `If-None-Match` (a list, `*`, weak or strong tags) matches `tag` (weak comparison).
fn none_match(if_none_match: &str, tag: &str) -> bool {
    let tag = tag.trim_start_matches("W/");
    if_none_match
        .split(',')
        .map(|t| t.trim())
        .any(|t| t == "*" || t.trim_start_matches("W/") == tag)
}

/// Refuse a request whose framing is ambiguous (RFC 9112 §6.3): `Content-Length` together with
/// `Transfer-Encoding` (hyper keeps only one of them; the raw head is scanned by
/// [`serve::ConnInfo`]): 400. An HTTP/1 `Transfer-Encoding` other than exactly `chunked`
/// (`gzip, chunked`: hyper would read it as plain chunked): 501 (RFC 9112 §6.1). Either way
/// the connection closes.
async fn reject_ambiguous_framing(req: Request, next: Next) -> Response {
    let h = req.headers();
    let both = h.contains_key(header::CONTENT_LENGTH) && h.contains_key(header::TRANSFER_ENCODING);
    let scanned = req
        .extensions()
        .get::<Arc<serve::ConnInfo>>()
        .is_some_and(|c| {
            c.ambiguous_framing
                .load(std::sync::atomic::Ordering::SeqCst)
        });
    if both || scanned {
        let mut resp = ApiError::BadRequest {
            field: "Transfer-Encoding".into(),
            message: "a request must not carry both Content-Length and Transfer-Encoding (RFC 9112 section 6.3)".into(),
        }
        .into_response();
        resp.headers_mut().insert(
            header::CONNECTION,
            axum::http::HeaderValue::from_static("close"),
        );
        return resp;
    }
    if let Some(coding) = unsupported_transfer_coding(&req) {
        let mut resp = ApiError::UnsupportedTransferEncoding(coding).into_response();
        resp.headers_mut().insert(
            header::CONNECTION,
            axum::http::HeaderValue::from_static("close"),
        );
        return resp;
    }
    next.run(req).await
}

/// The `Transfer-Encoding` of an HTTP/1 request unless it is absent or exactly `chunked` (the
/// only coding served). HTTP/2 has no transfer codings (the h2 layer refuses the header).
fn unsupported_transfer_coding(req: &Request) -> Option<String> {
    if req.version() >= axum::http::Version::HTTP_2 {
        return None;
    }
    let values: Vec<&[u8]> = req
        .headers()
        .get_all(header::TRANSFER_ENCODING)
        .iter()
        .map(|v| v.as_bytes())
        .collect();
    let only_chunked = match values.as_slice() {
        [] => return None,
        [one] => String::from_utf8_lossy(one)
            .trim()
            .eq_ignore_ascii_case("chunked"),
        _ => false,
    };
    (!only_chunked).then(|| {
        values
            .iter()
            .map(|v| String::from_utf8_lossy(v).into_owned())
            .collect::<Vec<_>>()
            .join(", ")
    })
}

/// Count the request by route and status, and turn any non-JSON error response (from axum or
/// a middleware: 404, 405, 408, 413, …) into the API's problem document.
async fn finish_response(State(st): State<AppState>, req: Request, next: Next) -> Response {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map(|m| m.as_str().to_string())
        .unwrap_or_else(|| "unmatched".into());
    let method = req.method().to_string();
    let if_none_match = req
        .headers()
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    let t0 = std::time::Instant::now();
    let mut resp = next.run(req).await;
    // A GET whose ETag the client already has: 304, no body.
    if let (Some(inm), Some(tag)) = (&if_none_match, resp.headers().get(header::ETAG)) {
        if method == "GET"
            && resp.status() == StatusCode::OK
            && tag.to_str().is_ok_and(|t| none_match(inm, t))
        {
            let mut not_modified = StatusCode::NOT_MODIFIED.into_response();
            for h in [header::ETAG, header::CACHE_CONTROL] {
                if let Some(v) = resp.headers().get(&h) {
                    not_modified.headers_mut().insert(h, v.clone());
                }
            }
            resp = not_modified;
        }
    }
    let status = resp.status();
    let is_json = resp
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("application/json") || v.starts_with(error::PROBLEM_JSON));
    if (status.is_client_error() || status.is_server_error()) && !is_json {
        let mut new = ApiError::from_status(status).into_response();
        for h in [header::ALLOW, header::RETRY_AFTER] {
            if let Some(v) = resp.headers().get(&h) {
                new.headers_mut().insert(h, v.clone());
            }
        }
        resp = new;
    }
    st.metrics
        .http_request(&route, &method, resp.status().as_u16(), t0.elapsed());
    if let Some(auth::Caller(Some(key))) = resp.extensions().get::<auth::Caller>() {
        st.metrics.key_request(key);
    }
    resp
}

/// A running server.
pub struct Server {
    /// The address it listens on (with the real port when bound to port 0).
    pub addr: SocketAddr,
    /// The address of the probes' and metrics' own listener (`--admin-addr`), if any.
    pub admin_addr: Option<SocketAddr>,
    /// The state shared by the server's handlers.
    pub state: AppState,
    task: tokio::task::JoinHandle<()>,
}

impl Server {
    /// Bind `config.addr` (and `config.admin_addr`), start the worker pool and serve (in a
    /// spawned task).
    pub async fn bind(config: Config, planner: PlanFn) -> std::io::Result<Self> {
        let listener = tokio::net::TcpListener::bind(config.addr).await?;
        let addr = listener.local_addr()?;
        let admin_listener = match config.admin_addr {
            Some(a) => Some(tokio::net::TcpListener::bind(a).await?),
            None => None,
        };
        let admin_addr = admin_listener
            .as_ref()
            .map(|l| l.local_addr())
            .transpose()?;
        let state = AppState::connect(config, planner)
            .await
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        let router = app(state.clone());
        let st = state.clone();
        let limits = serve::EdgeLimits {
            header_read_timeout: st.config.header_read_timeout,
            idle_timeout: st.config.idle_timeout,
            max_connections: st.config.max_connections,
            write_timeout: st.config.write_timeout,
        };
        let edge = serve::Edge::start(listener, router, limits);
        let admin_edge = admin_listener.map(|l| {
            let limits = serve::EdgeLimits {
                max_connections: config::ADMIN_MAX_CONNECTIONS,
                ..limits
            };
            serve::Edge::start(l, admin_app(state.clone()), limits)
        });
        let task = tokio::spawn(async move {
            let sweeper = {
                let store = st.store.clone();
                tokio::spawn(async move {
                    let mut tick = tokio::time::interval(Duration::from_secs(10));
                    loop {
                        tick.tick().await;
                        store.local().evict();
                    }
                })
            };
            st.shutdown.triggered().await;
            // Everything, connections included, is over by grace + 1 s.
            let t0 = tokio::time::Instant::now();
            // (Margin left for the runtime's own stop, 0.2 s, within the 1 s.)
            let hard = t0 + st.config.shutdown_grace + Duration::from_millis(500);
            drain(&st).await;
            // Webhooks of the jobs just ended get what is left of the grace (at least 0.2 s).
            let grace_end = t0 + st.config.shutdown_grace;
            let now = tokio::time::Instant::now();
            st.webhooks
                .drain(grace_end.max(now + Duration::from_millis(200)).min(hard))
                .await;
            sweeper.abort();
            let deadline = (tokio::time::Instant::now() + Duration::from_millis(300)).min(hard);
            match admin_edge {
                Some(admin) => {
                    tokio::join!(edge.close(deadline), admin.close(deadline));
                }
                None => edge.close(deadline).await,
            }
            tracing::info!(elapsed_s = t0.elapsed().as_secs_f64(), "shut down");
        });
        log_listening(addr, admin_addr, &state.config);
        Ok(Self {
            addr,
            admin_addr,
            state,
            task,
        })
    }

    /// The handle that triggers a graceful shutdown.
    pub fn shutdown_handle(&self) -> ShutdownHandle {
        self.state.shutdown.clone()
    }

    /// Base URL, e.g. `http://127.0.0.1:40123`.
    pub fn url(&self) -> String {
        format!("http://{}", self.addr)
    }

    /// Wait until the server has shut down (after [`ShutdownHandle::trigger`]).
    pub async fn wait(self) {
        let _ = self.task.await;
    }
}

/// The startup line: where the service listens and how it is set up (store without its
/// password; auth `open` or `api_keys` with their number; protected mode).
fn log_listening(addr: SocketAddr, admin_addr: Option<SocketAddr>, cfg: &Config) {
    let auth = if cfg.api_keys.is_empty() {
        "open"
    } else {
        "api_keys"
    };
    let admin = admin_addr.map_or_else(|| "none".to_string(), |a| a.to_string());
    tracing::info!(
        %addr,
        admin_addr = %admin,
        workers = cfg.workers,
        store = %cfg.store_label(),
        auth,
        api_keys = cfg.api_keys.len(),
        protected_mode = if cfg.protected_mode { "on" } else { "off" },
        max_connections = cfg.max_connections,
        "listening"
    );
}

/// Graceful shutdown of the jobs: refuse new jobs (503), cancel the queued ones, let running
/// ones finish within the grace period, then cancel them; every job ends with a final status.
async fn drain(st: &AppState) {
    let queued = st.store.close().await;
    tracing::info!(
        queued_ended_or_handed_back = queued,
        running = st.pool.busy(),
        grace_s = st.config.shutdown_grace.as_secs_f64(),
        "shutting down"
    );
    let wait_idle = |d: Duration| async move {
        let end = tokio::time::Instant::now() + d;
        while st.pool.busy() > 0 && tokio::time::Instant::now() < end {
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    };
    wait_idle(st.config.shutdown_grace).await;
    if st.pool.busy() > 0 {
        let n = st.pool.cancel_running(st.store.shutdown_cause());
        tracing::warn!(jobs = n, "grace period over: cancelling running jobs");
        // A solve stops within a Newton iteration; one that does not is ended by `stop`.
        wait_idle(Duration::from_millis(300)).await;
    }
    st.pool.stop();
}

/// Errors of [`serve_main`].
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// A setting is invalid.
    #[error("invalid setting {0}")]
    Config(#[from] ConfigError),
    /// The socket cannot be bound, or the HTTP thread or runtime cannot start.
    #[error("cannot listen: {0}")]
    Io(#[from] std::io::Error),
    /// The job store cannot be set up (Redis: a bad URL or the consumer group).
    #[error("cannot use the job store: {0}")]
    Store(String),
}

/// Install the tracing subscriber (`RUST_LOG`, default `info`); no-op if one is installed.
pub fn init_tracing(format: LogFormat) {
    let _ = trace::subscriber::init(format, None);
}

/// `uavplan serve`: run the service until SIGTERM / Ctrl-C, then shut down gracefully.
pub fn serve_main(args: ServeArgs) -> Result<(), ServeError> {
    let config = args.validate()?;
    trace::subscriber::init(config.log_format, config.otlp_endpoint.as_deref()).map_err(
        |message| ConfigError {
            flag: "otlp-endpoint",
            message,
        },
    )?;
    // One async thread (the default): a current-thread runtime on a thread of that name, the
    // cheapest scheduler (no work-stealing queues, no cross-thread unparking between runtime
    // threads); more: the multi-threaded runtime.
    // Every runtime thread (and the thread driving a current-thread runtime) gets the
    // `--http-sched` class; see [`sched`].
    let threads = config.http_threads;
    let class = config.http_sched;
    let on_start = move || {
        if let Err(e) = sched::apply_to_current_thread(sched::initial(class)) {
            tracing::warn!(error = %e, ?class, "cannot set the async threads' scheduling class");
        }
    };
    let build = move || {
        on_start();
        if threads == 1 {
            tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .thread_name("uavplan-http")
                .on_thread_start(on_start)
                .build()
        } else {
            tokio::runtime::Builder::new_multi_thread()
                .worker_threads(threads)
                .enable_all()
                .thread_name("uavplan-http")
                .on_thread_start(on_start)
                .build()
        }
    };
    let main = async move {
        tracing::info!(
            workers = config.workers,
            queue = config.queue,
            job_timeout_s = config.job_timeout.as_secs_f64(),
            "starting uavplan serve"
        );
        let server = Server::bind(config, default_planner()).await?;
        let handle = server.shutdown_handle();
        tokio::spawn(async move {
            shutdown_signal().await;
            tracing::info!("signal received: graceful shutdown");
            handle.trigger();
        });
        server.wait().await;
        Ok::<(), ServeError>(())
    };
    std::thread::Builder::new()
        .name("uavplan-http".into())
        .spawn(move || {
            let rt = build()?;
            let r = rt.block_on(main);
            // Don't wait for idle blocking-pool threads.
            rt.shutdown_timeout(Duration::from_millis(200));
            // The spans not yet exported, within the exporter's own time limit.
            #[cfg(feature = "otlp")]
            trace::otel::shutdown();
            r
        })?
        .join()
        .unwrap_or_else(|_| {
            Err(ServeError::Io(std::io::Error::other(
                "the HTTP thread panicked",
            )))
        })
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
}
