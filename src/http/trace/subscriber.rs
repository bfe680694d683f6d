//! The process's tracing subscriber: the log lines (text or JSON, filtered by `RUST_LOG`,
//! default `info`) and, with the `otlp` feature and `--otlp-endpoint`, the OTLP export of the
//! service's spans with the continuation steps (its own filter: `RUST_LOG` does not thin it).
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::util::SubscriberInitExt;
use tracing_subscriber::{EnvFilter, Layer};

/// Output format of the logs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines (default).
    #[default]
    Text,
    /// One JSON object per line.
    Json,
}

/// Install the subscriber; `Ok` and no change if one is installed already. An error only when
/// the OTLP exporter cannot start.
pub fn init(format: LogFormat, otlp_endpoint: Option<&str>) -> Result<(), String> {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stdout());
    let fmt = tracing_subscriber::fmt::layer().with_ansi(ansi);
    let fmt = match format {
        LogFormat::Json => fmt.json().with_current_span(true).boxed(),
        LogFormat::Text => fmt.boxed(),
    };
    let registry = tracing_subscriber::registry().with(fmt.with_filter(filter));
    #[cfg(feature = "otlp")]
    let export = match otlp_endpoint {
        Some(url) => {
            use tracing::Level;
            let tracer = super::otel::tracer(url).map_err(|e| e.to_string())?;
            let only_ours = tracing_subscriber::filter::Targets::new()
                .with_target("uavplan", Level::INFO)
                .with_target("uavplan::steps", Level::DEBUG);
            Some(
                tracing_opentelemetry::layer()
                    .with_tracer(tracer)
                    .with_filter(only_ours),
            )
        }
        None => None,
    };
    #[cfg(not(feature = "otlp"))]
    let export: Option<tracing_subscriber::layer::Identity> = {
        debug_assert!(otlp_endpoint.is_none(), "refused by the settings' check");
        None
    };
    let _ = registry.with(export).try_init();
    Ok(())
}
