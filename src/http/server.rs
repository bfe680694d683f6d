//! The server: [`Server`] binds the listeners and runs the router with graceful shutdown;
//! [`serve_main`] is `uavplan serve`.
use std::net::SocketAddr;
use std::time::Duration;

use crate::http::api::routes::{admin_app, app};
use crate::http::config::{self, Config, ConfigError, LogFormat, ServeArgs, ServeError};
use crate::http::edge::serve::{Edge, EdgeLimits};
use crate::http::state::{AppState, ShutdownHandle};
use crate::http::trace;
use crate::http::workers::pool::{default_planner, PlanFn};
use crate::http::workers::sched;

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
        let limits = EdgeLimits {
            header_read_timeout: st.config.header_read_timeout,
            idle_timeout: st.config.idle_timeout,
            max_connections: st.config.max_connections,
            write_timeout: st.config.write_timeout,
        };
        let edge = Edge::start(listener, router, limits);
        let admin_edge = admin_listener.map(|l| {
            let limits = EdgeLimits {
                max_connections: config::ADMIN_MAX_CONNECTIONS,
                ..limits
            };
            Edge::start(l, admin_app(state.clone()), limits)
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
