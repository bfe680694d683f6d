//! Why the service cannot start: a refused setting, a socket, the job store.

/// An invalid setting: which flag and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("--{flag}: {message}")]
pub struct ConfigError {
    /// The flag's name, without the leading `--`.
    pub flag: &'static str,
    /// Why the value is refused.
    pub message: String,
}

/// Errors of [`crate::http::serve_main`]: the service cannot start.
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
