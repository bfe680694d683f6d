//! The connection layer: accept loop, HTTP/1.1 and HTTP/2 (h2c, prior knowledge) on one port
//! through hyper-util's auto builder, and the limits at the edge.
//!
//! * Header read timeout: hyper's HTTP/1 `header_read_timeout` (a slow header is closed); the
//!   checker below also closes a connection with no request in flight whose next request has
//!   not arrived within idle + header timeout (an HTTP/2 or protocol-detection trickle).
//! * Keep-alive idle timeout: no request in flight and no byte either way for that long:
//!   graceful close (HTTP/2: GOAWAY and a PING). (HTTP/1: hyper's header timer runs while idle
//!   too, so the shorter wins.) A connection still open [`CLOSE_GRACE`] after its graceful
//!   close began, with no request in flight (an HTTP/2 client that ignores GOAWAY and never
//!   answers the PING), is dropped: whatever a client does, an idle connection is gone by the
//!   idle timeout + [`CLOSE_GRACE`].
//! * HTTP/2 keep-alive: a connection that has received nothing for idle + header timeout, a
//!   request in flight or not, gets a PING; unanswered within the idle timeout, the connection
//!   is closed (a vanished client, or one that opened a stream and fell silent, flow control
//!   stalling it with nothing blocked at the socket).
//! * Connection cap: beyond it a new connection gets a canned 503 (its request, if any, read
//!   and discarded for up to [`REFUSAL_LINGER`] and 2 MiB after the answer, so that the close does not
//!   reset the answer away) and is closed; accept errors (EMFILE, ENFILE, …) back off instead
//!   of spinning.
//! * Shutdown: [`Edge::close`] asks every connection to close gracefully; past its deadline
//!   the rest are dropped (a half-sent header cannot hold the process).
//! * Request smuggling: the raw HTTP/1 heads are scanned for `Content-Length` together with
//!   `Transfer-Encoding` (hyper drops one of them before the router sees the request); such a
//!   request is answered 400 by `reject_ambiguous_framing` (in `http`).
use std::io;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use axum::body::Body;
use axum::extract::Request;
use axum::Router;
use hyper::body::Incoming;
use hyper_util::rt::{TokioExecutor, TokioIo, TokioTimer};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{watch, Semaphore};

/// The edge settings (see [`crate::http::Config`]).
#[derive(Clone, Copy, Debug)]
pub struct EdgeLimits {
    /// Time a client has to send a complete request head.
    pub header_read_timeout: Duration,
    /// Time a keep-alive connection may stay open with no request in flight and no traffic.
    pub idle_timeout: Duration,
    /// Most open client connections; beyond it a new one gets 503 and is closed.
    pub max_connections: usize,
    /// Time a connection may make no progress writing to a client before it is dropped.
    pub write_timeout: Duration,
}

/// What a connection shares with its requests (a request extension).
#[derive(Debug)]
pub struct ConnInfo {
    start: Instant,
    /// Milliseconds since `start` of the last byte read or written.
    last_io_ms: AtomicU64,
    /// Milliseconds since `start` when the last request ended (0: none yet).
    idle_since_ms: AtomicU64,
    in_flight: AtomicUsize,
    /// Milliseconds since `start` + 1 when a write first found the socket full (0: none
    /// pending): a client that stops reading.
    write_blocked_ms: AtomicU64,
    /// The client's address.
    pub peer: Option<std::net::SocketAddr>,
    /// An HTTP/1 head carried both `Content-Length` and `Transfer-Encoding`.
    pub ambiguous_framing: AtomicBool,
}

impl ConnInfo {
    fn new(peer: Option<std::net::SocketAddr>) -> Self {
        Self {
            peer,
            start: Instant::now(),
            last_io_ms: AtomicU64::new(0),
            idle_since_ms: AtomicU64::new(0),
            in_flight: AtomicUsize::new(0),
            write_blocked_ms: AtomicU64::new(0),
            ambiguous_framing: AtomicBool::new(false),
        }
    }
    fn now_ms(&self) -> u64 {
        self.start.elapsed().as_millis() as u64
    }
    fn touch(&self) {
        self.last_io_ms.store(self.now_ms(), Ordering::Relaxed);
    }
    fn wrote(&self, r: &Poll<io::Result<usize>>) {
        match r {
            Poll::Ready(Ok(n)) if *n > 0 => {
                self.touch();
                self.write_blocked_ms.store(0, Ordering::Relaxed);
            }
            Poll::Pending if self.write_blocked_ms.load(Ordering::Relaxed) == 0 => {
                self.write_blocked_ms
                    .store(self.now_ms() + 1, Ordering::Relaxed);
            }
            _ => {}
        }
    }
    /// How long writes have been blocked (the client does not read), if they are.
    fn write_blocked_for(&self) -> Option<Duration> {
        let since = self.write_blocked_ms.load(Ordering::Relaxed);
        (since > 0).then(|| Duration::from_millis((self.now_ms() + 1).saturating_sub(since)))
    }
}

/// Counts a request in flight until its response body is done or dropped.
struct InFlight(Arc<ConnInfo>);

impl InFlight {
    fn new(c: Arc<ConnInfo>) -> Self {
        c.in_flight.fetch_add(1, Ordering::SeqCst);
        Self(c)
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        self.0
            .idle_since_ms
            .store(self.0.now_ms(), Ordering::Relaxed);
        self.0.in_flight.fetch_sub(1, Ordering::SeqCst);
    }
}

/// A response body that holds its request's [`InFlight`].
struct TrackedBody {
    inner: Body,
    _in_flight: InFlight,
}

impl hyper::body::Body for TrackedBody {
    type Data = axum::body::Bytes;
    type Error = axum::Error;
    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<hyper::body::Frame<Self::Data>, Self::Error>>> {
        Pin::new(&mut self.inner).poll_frame(cx)
    }
    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }
    fn size_hint(&self) -> hyper::body::SizeHint {
        self.inner.size_hint()
    }
}

/// A TCP stream that records activity and scans HTTP/1 request heads.
struct Tracked {
    io: TcpStream,
    info: Arc<ConnInfo>,
    scan: HeadScanner,
}

impl AsyncRead for Tracked {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let before = buf.filled().len();
        let this = &mut *self;
        let r = Pin::new(&mut this.io).poll_read(cx, buf);
        let new = &buf.filled()[before..];
        if !new.is_empty() {
            this.info.touch();
            if this.scan.feed(new) {
                this.info.ambiguous_framing.store(true, Ordering::SeqCst);
            }
        }
        r
    }
}

impl AsyncWrite for Tracked {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let r = Pin::new(&mut self.io).poll_write(cx, buf);
        self.info.wrote(&r);
        r
    }
    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let r = Pin::new(&mut self.io).poll_write_vectored(cx, bufs);
        self.info.wrote(&r);
        r
    }
    fn is_write_vectored(&self) -> bool {
        self.io.is_write_vectored()
    }
    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.io).poll_flush(cx)
    }
    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.io).poll_shutdown(cx)
    }
}

/// Largest HTTP/1 head the scanner looks at (hyper refuses far smaller heads than this anyway).
const MAX_SCANNED_HEAD: usize = 64 << 10;

/// Follows the HTTP/1 framing of the bytes a client sends (heads, `Content-Length` and chunked
/// bodies) to look at every request head. Stops on HTTP/2, on anything it cannot follow, and
/// after a head with both framing headers (hyper closes that connection after its response).
#[derive(Debug, Default)]
struct HeadScanner {
    state: Scan,
    head: Vec<u8>,
}

#[derive(Debug, Default, PartialEq)]
enum Scan {
    #[default]
    Head,
    /// Body bytes left to skip.
    Body(u64),
    /// A chunk-size line (collected in `head`), then its data, CRLF; trailers after 0.
    ChunkSize,
    ChunkData(u64),
    Trailers,
    Off,
}

impl HeadScanner {
    /// Feed bytes read from the client; true when a head with both framing headers was seen.
    fn feed(&mut self, mut bytes: &[u8]) -> bool {
        while !bytes.is_empty() {
            match self.state {
                Scan::Off => return false,
                Scan::Body(n) => {
                    let k = (n as usize).min(bytes.len());
                    bytes = &bytes[k..];
                    self.state = if n as usize == k {
                        Scan::Head
                    } else {
                        Scan::Body(n - k as u64)
                    };
                }
                Scan::ChunkData(n) => {
                    let k = (n as usize).min(bytes.len());
                    bytes = &bytes[k..];
                    self.state = if n as usize == k {
                        Scan::ChunkSize
                    } else {
                        Scan::ChunkData(n - k as u64)
                    };
                }
                Scan::Head | Scan::ChunkSize | Scan::Trailers => {
                    // Collect up to the end of the head / line.
                    let end: &[u8] = if self.state == Scan::Head {
                        b"\r\n\r\n"
                    } else {
                        b"\n"
                    };
                    let start = self.head.len().saturating_sub(end.len() - 1);
                    self.head.extend_from_slice(bytes);
                    let found = self.head[start..]
                        .windows(end.len())
                        .position(|w| w == end)
                        .map(|p| start + p + end.len());
                    let Some(at) = found else {
                        if self.head.len() > MAX_SCANNED_HEAD {
                            self.state = Scan::Off;
                        }
                        return false;
                    };
                    let rest_from = bytes.len() - (self.head.len() - at);
                    let chunk: Vec<u8> = self.head.drain(..).take(at).collect();
                    bytes = &bytes[rest_from..];
                    match self.state {
                        Scan::Head => {
                            if self.on_head(&chunk) {
                                self.state = Scan::Off;
                                return true;
                            }
                        }
                        Scan::ChunkSize => {
                            let line = String::from_utf8_lossy(&chunk);
                            let size = line.trim().split(';').next().unwrap_or("").trim();
                            match u64::from_str_radix(size, 16) {
                                Ok(0) => self.state = Scan::Trailers,
                                // The data, then its CRLF (skipped as part of the next line).
                                Ok(n) => self.state = Scan::ChunkData(n),
                                Err(_) if size.is_empty() => {} // the CRLF after a chunk
                                Err(_) => self.state = Scan::Off,
                            }
                        }
                        _ => {
                            if chunk == b"\r\n" || chunk == b"\n" {
                                self.state = Scan::Head;
                            }
                        }
                    }
                }
            }
        }
        false
    }

    /// Parse one head; sets the body state. True for `Content-Length` + `Transfer-Encoding`.
    fn on_head(&mut self, head: &[u8]) -> bool {
        if head.starts_with(b"PRI * HTTP/2.0") {
            self.state = Scan::Off;
            return false;
        }
        let mut headers = [httparse::EMPTY_HEADER; 128];
        let mut req = httparse::Request::new(&mut headers);
        if !matches!(req.parse(head), Ok(httparse::Status::Complete(_))) {
            self.state = Scan::Off; // hyper answers it (400 or 431) and closes
            return false;
        }
        let mut cl = None;
        let mut te = false;
        for h in req.headers.iter() {
            if h.name.eq_ignore_ascii_case("content-length") {
                cl = std::str::from_utf8(h.value)
                    .ok()
                    .and_then(|v| v.trim().parse::<u64>().ok())
                    .or(Some(0));
            } else if h.name.eq_ignore_ascii_case("transfer-encoding") {
                te = true;
            }
        }
        if te && cl.is_some() {
            return true;
        }
        self.state = match (te, cl) {
            (true, _) => Scan::ChunkSize,
            (false, Some(n)) if n > 0 => Scan::Body(n),
            _ => Scan::Head,
        };
        false
    }
}

/// The running accept loop and its connections.
pub struct Edge {
    graceful: watch::Sender<bool>,
    force: watch::Sender<bool>,
    open: Arc<Semaphore>,
    max: usize,
    task: tokio::task::JoinHandle<()>,
}

/// The body of the answer to a connection over the cap: the API's problem document (`type`
/// is [`crate::http::error::PROBLEM_TYPE_BASE`] + code), with the legacy `error` member.
const OVER_CAP_BODY: &str = r#"{"code":"too_many_connections","detail":"too many open connections; retry","error":{"code":"too_many_connections","message":"too many open connections; retry","retry_after_s":1},"retry_after_s":1,"status":503,"title":"Too many connections","type":"urn:uavplan:problem:too_many_connections"}"#;

/// The answer to a connection over the cap, written without parsing the request.
fn over_cap_response() -> Vec<u8> {
    format!(
        "HTTP/1.1 503 Service Unavailable\r\nRetry-After: 1\r\nConnection: close\r\nContent-Type: application/problem+json\r\nContent-Length: {}\r\n\r\n{OVER_CAP_BODY}",
        OVER_CAP_BODY.len()
    )
    .into_bytes()
}

/// How long a connection closed for idleness may take to finish closing (an HTTP/2 client's
/// answer to the GOAWAY's PING) before it is dropped.
pub const CLOSE_GRACE: Duration = Duration::from_secs(1);

/// How long a refused connection (over the cap) is read from and discarded after its 503,
/// at most, so that its unread request does not turn the close into a reset.
pub const REFUSAL_LINGER: Duration = Duration::from_secs(1);

/// Most refused connections lingering at once (each holds a descriptor that long); beyond it
/// the 503 is written and the connection closed at once.
pub const MAX_LINGERING_REFUSALS: usize = 64;

/// Bytes of a refused connection's request read and discarded at most: a request at the
/// default body limit (1 MiB) with room to spare (a client blocked sending a body that is cut
/// off gets a reset instead of the answer).
const REFUSAL_DRAIN_BYTES: usize = 2 << 20;

impl Edge {
    /// Start accepting on `listener`, serving `router`.
    pub fn start(listener: TcpListener, router: Router, limits: EdgeLimits) -> Self {
        let (graceful, graceful_rx) = watch::channel(false);
        let (force, force_rx) = watch::channel(false);
        let open = Arc::new(Semaphore::new(limits.max_connections));
        let closing = Closing {
            graceful: graceful_rx,
            force: force_rx,
        };
        let task = tokio::spawn(accept_loop(listener, router, limits, open.clone(), closing));
        Self {
            graceful,
            force,
            open,
            max: limits.max_connections,
            task,
        }
    }

    /// Open connections.
    pub fn open_connections(&self) -> usize {
        self.max - self.open.available_permits()
    }

    /// Stop accepting, close every connection gracefully, and drop those still open at
    /// `deadline`.
    pub async fn close(self, deadline: tokio::time::Instant) {
        self.graceful.send_replace(true);
        let all = u32::try_from(self.max).unwrap_or(u32::MAX);
        let closed = tokio::time::timeout_at(deadline, self.open.acquire_many(all)).await;
        if closed.is_err() {
            tracing::warn!(
                open = self.max - self.open.available_permits(),
                "connections still open at the shutdown deadline: closing them"
            );
            self.force.send_replace(true);
            // Dropping a connection is immediate; give the tasks a moment to run.
            let _ =
                tokio::time::timeout(Duration::from_millis(100), self.open.acquire_many(all)).await;
        }
        self.task.abort();
    }
}

fn is_resource_exhaustion(e: &io::Error) -> bool {
    // EMFILE, ENFILE, ENOBUFS, ENOMEM.
    matches!(e.raw_os_error(), Some(24 | 23 | 105 | 12))
}

/// The shutdown's two signals, as every connection sees them.
#[derive(Clone)]
struct Closing {
    /// Close gracefully (finish the requests in flight).
    graceful: watch::Receiver<bool>,
    /// Drop the connection now.
    force: watch::Receiver<bool>,
}

async fn accept_loop(
    listener: TcpListener,
    router: Router,
    limits: EdgeLimits,
    open: Arc<Semaphore>,
    mut closing: Closing,
) {
    let mut last_warning: Option<Instant> = None;
    let over_cap: Arc<[u8]> = over_cap_response().into();
    let lingering = Arc::new(Semaphore::new(MAX_LINGERING_REFUSALS));
    loop {
        let accepted = tokio::select! {
            _ = closing.graceful.wait_for(|g| *g) => return,
            r = listener.accept() => r,
        };
        let (tcp, peer) = match accepted {
            Ok(c) => c,
            Err(e) => {
                // Out of descriptors (or memory): wait for some to close instead of spinning.
                if is_resource_exhaustion(&e) {
                    if last_warning.is_none_or(|t| t.elapsed() > Duration::from_secs(10)) {
                        tracing::warn!(error = %e, "accept failed: backing off");
                        last_warning = Some(Instant::now());
                    }
                    tokio::time::sleep(Duration::from_millis(100)).await;
                }
                continue;
            }
        };
        let Ok(permit) = open.clone().try_acquire_owned() else {
            refuse(tcp, &lingering, &over_cap);
            continue;
        };
        // TCP_NODELAY: SSE events and small responses must not wait for Nagle's algorithm
        // (with delayed ACKs that added ~40 ms to every streamed job).
        let _ = tcp.set_nodelay(true);
        let router = router.clone();
        let closing = closing.clone();
        tokio::spawn(async move {
            serve_one(tcp, peer, router, limits, closing).await;
            drop(permit);
        });
    }
}

/// Answer a connection over the cap with the canned 503 and close it. With a lingering slot
/// free, in a task that then reads and discards what the client sends (up to
/// [`REFUSAL_LINGER`]), so that closing with its request unread does not reset the connection
/// before the client has read the answer; else at once (best effort, never blocking).
fn refuse(tcp: TcpStream, lingering: &Arc<Semaphore>, answer: &Arc<[u8]>) {
    let Ok(slot) = lingering.clone().try_acquire_owned() else {
        let _ = tcp.try_write(answer);
        return;
    };
    let answer = answer.clone();
    tokio::spawn(async move {
        let _ = tokio::time::timeout(REFUSAL_LINGER, answer_and_drain(tcp, &answer)).await;
        drop(slot);
    });
}

/// Write `answer`, end the sending side, then read until the client closes (or
/// [`REFUSAL_DRAIN_BYTES`] have come).
async fn answer_and_drain(mut tcp: TcpStream, answer: &[u8]) {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    if tcp.write_all(answer).await.is_err() {
        return;
    }
    let _ = tcp.shutdown().await;
    let mut buf = [0u8; 4096];
    let mut drained = 0;
    while drained < REFUSAL_DRAIN_BYTES {
        match tcp.read(&mut buf).await {
            Ok(0) | Err(_) => return,
            Ok(n) => drained += n,
        }
    }
}

/// A response whose body counts its request in flight.
type TrackedResponse = axum::http::Response<TrackedBody>;

/// The router as a hyper service whose requests carry the connection's [`ConnInfo`] and
/// count as in flight until their response body is done.
fn tracked_service(
    router: Router,
    info: Arc<ConnInfo>,
) -> impl hyper::service::Service<
    Request<Incoming>,
    Response = TrackedResponse,
    Error = std::convert::Infallible,
    Future = impl std::future::Future<Output = Result<TrackedResponse, std::convert::Infallible>> + Send,
> {
    hyper::service::service_fn(move |mut req: Request<Incoming>| {
        let router = router.clone();
        let guard = InFlight::new(info.clone());
        req.extensions_mut().insert(info.clone());
        async move {
            let resp = tower::ServiceExt::oneshot(router, req.map(Body::new)).await;
            let resp = match resp {
                Ok(r) => r,
                Err(never) => match never {},
            };
            Ok::<_, std::convert::Infallible>(resp.map(|inner| TrackedBody {
                inner,
                _in_flight: guard,
            }))
        }
    })
}

/// What the periodic check of a connection decides.
#[derive(Debug, PartialEq)]
enum Check {
    /// The client has stopped reading: drop the connection.
    Drop,
    /// Idle past its limit: close it gracefully.
    Close,
    /// Nothing to do before the next check, this long from now.
    Keep(Duration),
}

/// Drop a client that has not read for the write timeout; close a connection with no request
/// in flight that has been quiet for the idle timeout, or waiting for its next request for
/// idle + header timeout. Otherwise the time until one of those can next be due, at most
/// `period` (a write may block, a request end, meanwhile).
fn check(info: &ConnInfo, limits: &EdgeLimits, closing: bool, period: Duration) -> Check {
    if info
        .write_blocked_for()
        .is_some_and(|d| d >= limits.write_timeout)
    {
        return Check::Drop;
    }
    if closing || info.in_flight.load(Ordering::SeqCst) > 0 {
        return Check::Keep(period);
    }
    let idle = limits.idle_timeout.as_millis() as u64;
    let waiting_limit = (limits.idle_timeout + limits.header_read_timeout).as_millis() as u64;
    let now = info.now_ms();
    let quiet = now.saturating_sub(info.last_io_ms.load(Ordering::Relaxed));
    let waiting = now.saturating_sub(info.idle_since_ms.load(Ordering::Relaxed));
    if quiet >= idle || waiting >= waiting_limit {
        return Check::Close;
    }
    // Both clocks only move later with traffic, so neither limit is due before this.
    let due = (idle - quiet).min(waiting_limit - waiting);
    Check::Keep(period.min(Duration::from_millis(due.max(1))))
}

async fn serve_one(
    tcp: TcpStream,
    peer: std::net::SocketAddr,
    router: Router,
    limits: EdgeLimits,
    mut signals: Closing,
) {
    let info = Arc::new(ConnInfo::new(Some(peer)));
    let io = TokioIo::new(Tracked {
        io: tcp,
        info: info.clone(),
        scan: HeadScanner::default(),
    });
    let mut builder = hyper_util::server::conn::auto::Builder::new(TokioExecutor::new());
    builder
        .http1()
        .timer(TokioTimer::new())
        .header_read_timeout(limits.header_read_timeout);
    // A PING once nothing has come from the client for idle + header timeout (with a request
    // in flight: an idle connection is closed before), unanswered for the idle timeout: closed.
    builder
        .http2()
        .timer(TokioTimer::new())
        .keep_alive_interval(Some(limits.idle_timeout + limits.header_read_timeout))
        .keep_alive_timeout(limits.idle_timeout);
    let conn = builder.serve_connection(io, tracked_service(router, info.clone()));
    tokio::pin!(conn);
    // How often the connection is checked: often enough for the shortest limit.
    let period = limits
        .idle_timeout
        .min(limits.header_read_timeout)
        .min(limits.write_timeout)
        .min(Duration::from_secs(1));
    let mut closing = false;
    let mut wait = period;
    // When a connection closed for idleness is dropped if it has not closed by itself.
    let mut hard_close: Option<tokio::time::Instant> = None;
    loop {
        tokio::select! {
            _ = conn.as_mut() => return,
            _ = signals.force.wait_for(|f| *f) => return,
            _ = signals.graceful.wait_for(|g| *g), if !closing => {
                closing = true;
                conn.as_mut().graceful_shutdown();
            }
            _ = tokio::time::sleep_until(hard_close.unwrap_or_else(tokio::time::Instant::now)), if hard_close.is_some() => {
                if info.in_flight.load(Ordering::SeqCst) == 0 {
                    tracing::debug!("idle connection not closed within the grace: dropping it");
                    return;
                }
                // A request that came in meanwhile ends first (its own limits bound it).
                hard_close = Some(tokio::time::Instant::now() + CLOSE_GRACE);
            }
            _ = tokio::time::sleep(wait) => match check(&info, &limits, closing, period) {
                // A client that has stopped reading (an SSE subscriber resumes with
                // Last-Event-ID).
                Check::Drop => {
                    tracing::info!("client not reading for the write timeout: dropping the connection");
                    return;
                }
                Check::Close => {
                    closing = true;
                    hard_close = Some(tokio::time::Instant::now() + CLOSE_GRACE);
                    conn.as_mut().graceful_shutdown();
                    wait = period;
                }
                Check::Keep(next) => wait = next,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scanner_finds_both_framing_headers_and_follows_bodies() {
        let mut s = HeadScanner::default();
        // A normal request with a body, then a chunked one, then a smuggling attempt.
        let a = b"POST /a HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\n\r\nhello";
        let b = b"POST /b HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n3\r\nabc\r\n0\r\n\r\n";
        let c = b"POST /c HTTP/1.1\r\nHost: x\r\nContent-Length: 4\r\nTransfer-Encoding: chunked\r\n\r\n";
        assert!(!s.feed(a));
        // Byte by byte: the same answer whatever the read boundaries.
        for byte in b.iter() {
            assert!(!s.feed(std::slice::from_ref(byte)));
        }
        assert_eq!(s.state, Scan::Head);
        assert!(s.feed(c));
        // A body that looks like a head is skipped, not scanned.
        let mut s = HeadScanner::default();
        let body = b"Content-Length: 1\r\nTransfer-Encoding: chunked\r\n\r\n";
        let head = format!("POST / HTTP/1.1\r\nContent-Length: {}\r\n\r\n", body.len());
        assert!(!s.feed(head.as_bytes()));
        assert!(!s.feed(body));
        assert_eq!(s.state, Scan::Head);
        // HTTP/2 prior knowledge: not scanned.
        let mut s = HeadScanner::default();
        assert!(!s.feed(b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n"));
        assert_eq!(s.state, Scan::Off);
    }
}
