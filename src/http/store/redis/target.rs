//! Where the Redis store connects, from `--store`: one server (`redis://`, `rediss://` over
//! TLS), a Redis Cluster (`redis+cluster://`, `rediss+cluster://`: a list of seed nodes) or
//! the master a Sentinel names (`redis+sentinel://`), and the connection every part of the
//! store uses whichever it is ([`Conn`]).
use std::time::Duration;

use redis::aio::{ConnectionLike, ConnectionManager, ConnectionManagerConfig};
use redis::cluster::ClusterClient;
use redis::cluster_async::ClusterConnection;
use redis::sentinel::{SentinelClient, SentinelNodeConnectionInfo, SentinelServerType};
use redis::{IntoConnectionInfo, RedisResult, TlsCertificates};

/// A `--store` URL taken apart (syntax only: nothing is connected).
#[derive(Clone, Debug, PartialEq)]
pub enum Spec {
    /// `redis://[USER:PASSWORD@]HOST[:PORT][/DB]` or `rediss://…` (TLS), as given.
    Single(String),
    /// `redis+cluster://[USER:PASSWORD@]HOST:PORT[,HOST:PORT…]` (or `rediss+cluster://`):
    /// each seed node's `redis://` (`rediss://`) URL, with the credentials.
    Cluster(Vec<String>),
    /// `redis+sentinel://[USER:PASSWORD@]HOST[:PORT][,HOST[:PORT]…]/MASTER[/DB]`: the
    /// Sentinels (port 26379 unless given; no credentials), the master's name, and a
    /// `redis://` URL that carries the credentials and database for the master.
    Sentinel {
        /// `redis://HOST:PORT` of each Sentinel.
        sentinels: Vec<String>,
        /// The name the Sentinels monitor the master by.
        master: String,
        /// `redis://[USER:PASSWORD@]localhost/DB`: the master's credentials and database.
        node: String,
    },
}

/// The forms `--store` accepts, for messages.
pub const FORMS: &str = "memory, redis://HOST[:PORT][/DB], rediss://…, \
redis+cluster://HOST:PORT[,HOST:PORT…], rediss+cluster://… or \
redis+sentinel://HOST[:PORT][,HOST[:PORT]…]/MASTER[/DB]";

impl Spec {
    /// Take `url` apart; `Err` says what is wrong with it.
    pub fn parse(url: &str) -> Result<Spec, String> {
        let (scheme, rest) = url
            .split_once("://")
            .ok_or_else(|| format!("no scheme in {url:?}"))?;
        match scheme {
            "redis" | "rediss" => {
                url.into_connection_info()
                    .map_err(|e| format!("not a Redis URL ({e})"))?;
                Ok(Spec::Single(url.to_string()))
            }
            "redis+cluster" | "rediss+cluster" => {
                let (auth, hosts, path) = authority(rest)?;
                if !path.is_empty() && path != "/" {
                    return Err("a Cluster URL has no path (a Cluster has database 0 only)".into());
                }
                let node = scheme.trim_end_matches("+cluster");
                let nodes: Vec<String> = hosts
                    .iter()
                    .map(|h| format!("{node}://{auth}{h}"))
                    .collect();
                for n in &nodes {
                    n.as_str()
                        .into_connection_info()
                        .map_err(|e| format!("a Cluster node is not HOST:PORT ({e})"))?;
                }
                Ok(Spec::Cluster(nodes))
            }
            "redis+sentinel" => {
                let (auth, hosts, path) = authority(rest)?;
                let mut parts = path.trim_start_matches('/').splitn(2, '/');
                let master = parts.next().unwrap_or("").to_string();
                if master.is_empty() {
                    return Err("a Sentinel URL names its master: …/MASTER[/DB]".into());
                }
                let db = parts.next().unwrap_or("0");
                let node = format!("redis://{auth}localhost/{db}");
                node.as_str()
                    .into_connection_info()
                    .map_err(|e| format!("bad credentials or database ({e})"))?;
                let sentinels: Vec<String> = hosts
                    .iter()
                    .map(|h| match h.contains(':') {
                        true => format!("redis://{h}"),
                        false => format!("redis://{h}:26379"),
                    })
                    .collect();
                for s in &sentinels {
                    s.as_str()
                        .into_connection_info()
                        .map_err(|e| format!("a Sentinel is not HOST[:PORT] ({e})"))?;
                }
                Ok(Spec::Sentinel {
                    sentinels,
                    master,
                    node,
                })
            }
            other => Err(format!("unknown scheme {other:?}")),
        }
    }
}

/// `[USERINFO@]HOST,HOST…[/PATH]`: the user info with its `@` ('' none), the hosts, the path.
fn authority(rest: &str) -> Result<(&str, Vec<&str>, &str), String> {
    let (auth_hosts, path) = match rest.find('/') {
        Some(i) => rest.split_at(i),
        None => (rest, ""),
    };
    let (auth, hosts) = match auth_hosts.rfind('@') {
        Some(i) => (&auth_hosts[..=i], &auth_hosts[i + 1..]),
        None => ("", auth_hosts),
    };
    let hosts: Vec<&str> = hosts.split(',').map(str::trim).collect();
    if hosts.iter().any(|h| h.is_empty()) {
        return Err("an empty host in the list".into());
    }
    Ok((auth, hosts, path))
}

/// What a connection is for: its response timeout.
#[derive(Clone, Copy)]
pub enum Purpose {
    /// Scripts and reads: 2 s, then the reply is taken as lost (the scripts are idempotent).
    Commands,
    /// The feeder's blocking queue reads (0.4 s): 3 s.
    Feeder,
}

impl Purpose {
    fn response_timeout(self) -> Duration {
        match self {
            Purpose::Commands => Duration::from_secs(2),
            Purpose::Feeder => Duration::from_secs(3),
        }
    }
}

/// The clients of a [`Spec`] (built once at start; connecting is [`Target::connect`]'s).
pub enum Target {
    /// One server.
    Single(redis::Client),
    /// A Cluster, and a plain client per seed node (pub/sub: a Cluster forwards every
    /// `PUBLISH` to all its nodes).
    Cluster(ClusterClient, Vec<redis::Client>),
    /// The Sentinels, asked for the master at each (re)connection.
    Sentinel(tokio::sync::Mutex<SentinelClient>),
}

impl Target {
    /// The clients for `spec`; `ca`: the PEM of the certificate authority TLS connections
    /// trust (`--redis-ca-file`; `None`: the system's roots).
    pub fn open(spec: &Spec, ca: Option<&[u8]>) -> RedisResult<Target> {
        let certs = || TlsCertificates {
            client_tls: None,
            root_cert: ca.map(<[u8]>::to_vec),
        };
        let single = |url: &str| match (url.starts_with("rediss://"), ca) {
            (true, Some(_)) => redis::Client::build_with_tls(url, certs()),
            _ => redis::Client::open(url),
        };
        match spec {
            Spec::Single(url) => Ok(Target::Single(single(url)?)),
            Spec::Cluster(nodes) => {
                let mut b = ClusterClient::builder(nodes.iter().map(String::as_str))
                    .connection_timeout(Duration::from_secs(1))
                    .response_timeout(Purpose::Commands.response_timeout())
                    .retries(2);
                if ca.is_some() {
                    b = b.certs(certs());
                }
                let plain = nodes
                    .iter()
                    .map(|n| single(n))
                    .collect::<RedisResult<_>>()?;
                Ok(Target::Cluster(b.build()?, plain))
            }
            Spec::Sentinel {
                sentinels,
                master,
                node,
            } => {
                let info = node.as_str().into_connection_info()?;
                let node = SentinelNodeConnectionInfo {
                    tls_mode: None,
                    redis_connection_info: Some(info.redis),
                };
                let c = SentinelClient::build(
                    sentinels.iter().map(String::as_str).collect(),
                    master.clone(),
                    Some(node),
                    SentinelServerType::Master,
                )?;
                Ok(Target::Sentinel(tokio::sync::Mutex::new(c)))
            }
        }
    }

    /// A client of one server: the server itself, a Cluster's first seed node that answers,
    /// the Sentinels' master now.
    pub async fn server(&self) -> RedisResult<redis::Client> {
        match self {
            Target::Single(c) => Ok(c.clone()),
            Target::Cluster(_, nodes) => {
                let mut last = None;
                for n in nodes {
                    let ping = async {
                        let mut c = n.get_multiplexed_async_connection().await?;
                        redis::cmd("PING").query_async::<String>(&mut c).await
                    };
                    match tokio::time::timeout(Duration::from_secs(1), ping).await {
                        Ok(Ok(_)) => return Ok(n.clone()),
                        Ok(Err(e)) => last = Some(e),
                        Err(_) => {}
                    }
                }
                Err(last.unwrap_or_else(|| {
                    (redis::ErrorKind::IoError, "no Cluster node answered").into()
                }))
            }
            Target::Sentinel(s) => s.lock().await.async_get_client().await,
        }
    }

    /// The address of the server [`Target::server`] gives (a Sentinel's master moves on a
    /// failover); `None` when it cannot be told now.
    pub async fn master_addr(&self) -> Option<String> {
        match self {
            Target::Sentinel(_) => Some(
                self.server()
                    .await
                    .ok()?
                    .get_connection_info()
                    .addr
                    .to_string(),
            ),
            Target::Single(_) | Target::Cluster(..) => None,
        }
    }

    /// A new connection for `purpose` (it reconnects by itself after a loss: a Sentinel's
    /// master that moved is followed by the store's watcher).
    pub async fn connect(&self, purpose: Purpose) -> RedisResult<Conn> {
        match self {
            Target::Cluster(c, _) => {
                let cfg = redis::cluster::ClusterConfig::new()
                    .set_connection_timeout(Duration::from_secs(1))
                    .set_response_timeout(purpose.response_timeout());
                Ok(Conn::Cluster(
                    c.get_async_connection_with_config(cfg).await?,
                ))
            }
            Target::Single(_) | Target::Sentinel(_) => {
                let cfg = ConnectionManagerConfig::new()
                    .set_connection_timeout(Duration::from_secs(1))
                    .set_response_timeout(purpose.response_timeout())
                    .set_number_of_retries(2)
                    .set_max_delay(1000);
                let client = self.server().await?;
                Ok(Conn::Single(
                    client.get_connection_manager_with_config(cfg).await?,
                ))
            }
        }
    }
}

/// A connection of the store: to one server (reconnecting) or to a Cluster (routing each
/// command to the node of its keys' slot).
#[derive(Clone)]
pub enum Conn {
    /// One server (or a Sentinel's master).
    Single(ConnectionManager),
    /// A Cluster.
    Cluster(ClusterConnection),
}

/// The span of a round trip made for a request, a job or a webhook (`None` outside of one:
/// the store's own loops are not traced): `store.NAME` for a script's `EVALSHA`, else
/// `store.COMMAND` (`store.pipeline` for a pipeline).
fn round_trip(cmd: Option<&redis::Cmd>) -> Option<tracing::Span> {
    if tracing::Span::current().is_none() {
        return None;
    }
    let mut args = cmd.into_iter().flat_map(|c| c.args_iter());
    let op = match args.next() {
        Some(redis::Arg::Simple(name)) => {
            let script = match args.next() {
                Some(redis::Arg::Simple(sha)) if name.eq_ignore_ascii_case(b"EVALSHA") => {
                    super::scripts::name_of(sha)
                }
                _ => None,
            };
            script.map_or_else(|| String::from_utf8_lossy(name).to_lowercase(), Into::into)
        }
        _ => "pipeline".into(),
    };
    Some(crate::http::trace::store_span("redis", &op))
}

/// The error a reply is (Redis answers an error as a value: `NOSCRIPT …`, `ERR …`).
fn server_error(v: &redis::Value) -> Option<String> {
    match v {
        redis::Value::ServerError(e) => Some(match e.details() {
            Some(d) => format!("{} {d}", e.code()),
            None => e.code().to_string(),
        }),
        _ => None,
    }
}

/// `fut` in `span` (if any), its error recorded there: the connection's, or the reply's
/// (`failed`).
fn traced<'a, T: Send + 'a>(
    span: Option<tracing::Span>,
    fut: redis::RedisFuture<'a, T>,
    failed: fn(&T) -> Option<String>,
) -> redis::RedisFuture<'a, T> {
    let Some(span) = span else { return fut };
    Box::pin(async move {
        let r = tracing::Instrument::instrument(fut, span.clone()).await;
        let error = match &r {
            Ok(v) => failed(v),
            Err(e) => Some(e.to_string()),
        };
        if let Some(e) = error {
            span.record("error", e);
        }
        r
    })
}

/// Each round trip in a span of its own (`round_trip`).
impl ConnectionLike for Conn {
    fn req_packed_command<'a>(
        &'a mut self,
        cmd: &'a redis::Cmd,
    ) -> redis::RedisFuture<'a, redis::Value> {
        let span = round_trip(Some(cmd));
        traced(
            span,
            match self {
                Conn::Single(c) => c.req_packed_command(cmd),
                Conn::Cluster(c) => c.req_packed_command(cmd),
            },
            server_error,
        )
    }

    fn req_packed_commands<'a>(
        &'a mut self,
        cmd: &'a redis::Pipeline,
        offset: usize,
        count: usize,
    ) -> redis::RedisFuture<'a, Vec<redis::Value>> {
        let span = round_trip(None);
        traced(
            span,
            match self {
                Conn::Single(c) => c.req_packed_commands(cmd, offset, count),
                Conn::Cluster(c) => c.req_packed_commands(cmd, offset, count),
            },
            |replies| replies.iter().find_map(server_error),
        )
    }

    fn get_db(&self) -> i64 {
        match self {
            Conn::Single(c) => c.get_db(),
            Conn::Cluster(c) => c.get_db(),
        }
    }
}
