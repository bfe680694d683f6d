//! Test helpers for the Redis store: a real `redis-server` on a free loopback port with its
//! own data directory (stopped and removed on drop), and `uavplan serve` replicas as processes.
#![allow(dead_code)]
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A free loopback port (bound, then released).
pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A `redis-server` of its own.
pub struct RedisServer {
    child: Option<Child>,
    pub port: u16,
    dir: PathBuf,
    aof: bool,
    /// More arguments of `redis-server` (a Cluster node, a replica, TLS).
    extra: Vec<String>,
}

/// Whether `redis-server` can be run here.
fn installed() -> bool {
    Command::new("redis-server")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Whether the servers can be started: `false` (the calling test returns, skipped, saying so)
/// when `redis-server` is not installed and `CI` is not set; under `CI` it fails instead.
pub fn usable() -> bool {
    if installed() {
        return true;
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "CI is set but redis-server is missing: .ci/run installs Debian's redis-server with apt-get; see its output for why that failed"
    );
    eprintln!("SKIPPED: redis-server is not installed (Debian: apt-get install redis-server); this test never skips when CI is set");
    false
}

impl RedisServer {
    /// Start one (`aof`: append-only persistence, fsync every write). `None` when
    /// `redis-server` is not installed and `CI` is not set: the calling test is skipped, saying
    /// so (under `CI`, which `.ci/run` sets up with Debian's package, it fails instead).
    pub fn start(aof: bool) -> Option<Self> {
        usable().then(|| Self::start_installed(aof, |_| Vec::new()))
    }

    /// Start one with more arguments, made from its data directory (no AOF); `None` as
    /// [`RedisServer::start`].
    pub fn start_with(extra: impl FnOnce(&std::path::Path) -> Vec<String>) -> Option<Self> {
        usable().then(|| Self::start_installed(false, extra))
    }

    fn start_installed(aof: bool, extra: impl FnOnce(&std::path::Path) -> Vec<String>) -> Self {
        let port = free_port();
        let dir = std::env::temp_dir().join(format!("uavplan-redis-{}-{port}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let extra = extra(&dir);
        let mut s = Self {
            child: None,
            port,
            dir,
            aof,
            extra,
        };
        s.spawn();
        s
    }

    fn spawn(&mut self) {
        let child = Command::new("redis-server")
            .args(["--port", &self.port.to_string(), "--bind", "127.0.0.1"])
            .args(["--protected-mode", "yes", "--save", ""])
            .args(["--appendonly", if self.aof { "yes" } else { "no" }])
            .args(["--appendfsync", "always"])
            // `DEBUG SLEEP` stalls it in the tests (Redis 7 refuses DEBUG otherwise).
            .args(["--enable-debug-command", "local"])
            .args(&self.extra)
            .arg("--dir")
            .arg(&self.dir)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("redis-server must be installed (Debian: apt-get install redis-server; .ci/run does it)");
        self.child = Some(child);
        let t0 = Instant::now();
        while self.cmd(&["PING"]).as_deref() != Some("+PONG") {
            assert!(
                t0.elapsed() < Duration::from_secs(10),
                "redis-server did not start"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Its data directory.
    pub fn dir(&self) -> &std::path::Path {
        &self.dir
    }

    /// `redis://127.0.0.1:PORT`.
    pub fn url(&self) -> String {
        format!("redis://127.0.0.1:{}", self.port)
    }

    /// Stop it (SIGKILL: what AOF with fsync always must survive).
    pub fn stop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    /// Start it again on the same port and data directory.
    pub fn restart(&mut self) {
        self.stop();
        self.spawn();
    }

    /// Stall it: `args` (`DEBUG SLEEP 3`, `CLIENT PAUSE 5000`) sent from a connection of its
    /// own on a thread (the reply of `DEBUG SLEEP` comes after the stall); the thread's
    /// handle.
    pub fn stall(&self, args: &[&str]) -> std::thread::JoinHandle<Option<String>> {
        let port = self.port;
        let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        std::thread::spawn(move || {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            send_to(port, &args, Duration::from_secs(30))
        })
    }

    /// SIGSTOP the server (`false`: SIGCONT).
    pub fn freeze(&self, stop: bool) {
        let pid = self.child.as_ref().expect("running").id().to_string();
        let sig = if stop { "-STOP" } else { "-CONT" };
        assert!(Command::new("kill")
            .args([sig, &pid])
            .status()
            .is_ok_and(|s| s.success()));
    }

    /// Send one command; the reply's text.
    fn send(&self, args: &[&str]) -> Option<String> {
        send_to(self.port, args, Duration::from_secs(2))
    }
}

/// Send one command to the server on `port`; the reply's text (waited for up to `wait`).
fn send_to(port: u16, args: &[&str], wait: Duration) -> Option<String> {
    let mut s = TcpStream::connect(("127.0.0.1", port)).ok()?;
    s.set_read_timeout(Some(wait)).ok()?;
    let mut req = format!("*{}\r\n", args.len());
    for a in args {
        req.push_str(&format!("${}\r\n{a}\r\n", a.len()));
    }
    s.write_all(req.as_bytes()).ok()?;
    let mut buf = [0u8; 4096];
    let n = s.read(&mut buf).ok()?;
    Some(String::from_utf8_lossy(&buf[..n]).to_string())
}

impl RedisServer {
    /// Send one command; the first reply line.
    pub fn cmd(&self, args: &[&str]) -> Option<String> {
        self.send(args)?.lines().next().map(str::to_string)
    }

    /// A bulk-string reply (`HGET …`), `None` for nil.
    pub fn string(&self, args: &[&str]) -> Option<String> {
        let text = self.send(args)?;
        let mut lines = text.lines();
        match lines.next()? {
            "$-1" => None,
            l if l.starts_with('$') => lines.next().map(str::to_string),
            l => Some(l.to_string()),
        }
    }

    /// An integer reply (`DBSIZE`, `XLEN …`).
    pub fn int(&self, args: &[&str]) -> i64 {
        let r = self.cmd(args).unwrap_or_default();
        r.trim_start_matches(':').parse().unwrap_or(-1)
    }
}

impl Drop for RedisServer {
    fn drop(&mut self) {
        self.stop();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// `uavplan serve` as a process, on the Redis store.
pub struct Replica {
    child: Option<Child>,
    pub url: String,
}

impl Replica {
    /// Start a replica with one worker on `redis` (extra flags after), wait until it is up.
    pub fn start(redis: &str, extra: &[&str]) -> Self {
        Self::start_to(redis, extra, Stdio::null())
    }

    /// [`Replica::start`], its WARN and ERROR lines written to `log` as JSON (one object a
    /// line; see [`log_lines`]).
    pub fn start_logged(redis: &str, extra: &[&str], log: &std::path::Path) -> Self {
        let file = std::fs::File::create(log).expect("create the replica's log");
        let mut args = vec!["--log-format", "json"];
        args.extend_from_slice(extra);
        Self::start_to(redis, &args, Stdio::from(file))
    }

    fn start_to(redis: &str, extra: &[&str], logs: Stdio) -> Self {
        let port = free_port();
        let child = Command::new(env!("CARGO_BIN_EXE_uavplan"))
            .args([
                "serve",
                "--addr",
                &format!("127.0.0.1:{port}"),
                "--store",
                redis,
            ])
            .args(["--workers", "1", "--web-dir", "/nonexistent"])
            .args(extra)
            .env("RUST_LOG", "warn")
            .stdout(logs)
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn uavplan serve");
        let r = Self {
            child: Some(child),
            url: format!("http://127.0.0.1:{port}"),
        };
        let t0 = Instant::now();
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "the replica did not start"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        r
    }

    /// `kill -9`.
    pub fn kill(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    /// SIGTERM, and wait for the process to exit (at most `within`); whether it did.
    pub fn terminate(&mut self, within: Duration) -> bool {
        let Some(mut c) = self.child.take() else {
            return true;
        };
        let _ = Command::new("kill")
            .args(["-TERM", &c.id().to_string()])
            .status();
        let t0 = Instant::now();
        while t0.elapsed() < within {
            if let Ok(Some(_)) = c.try_wait() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = c.kill();
        let _ = c.wait();
        false
    }
}

impl Drop for Replica {
    fn drop(&mut self) {
        self.kill();
    }
}

/// The lines of a [`Replica::start_logged`] log, each a JSON object (`level`, `fields` with
/// `message` and the line's fields).
pub fn log_lines(log: &std::path::Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(log)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

/// The messages of the WARN lines of `log` that start with `prefix`, with their fields.
pub fn warnings(log: &std::path::Path, prefix: &str) -> Vec<serde_json::Value> {
    log_lines(log)
        .into_iter()
        .filter(|l| l["level"] == "WARN")
        .filter(|l| {
            l["fields"]["message"]
                .as_str()
                .is_some_and(|m| m.starts_with(prefix))
        })
        .map(|l| l["fields"].clone())
        .collect()
}

/// `POST /v1/plans` with `body` to the replica at `url`.
pub async fn post_plan(url: &str, body: &str) -> reqwest::Response {
    reqwest::Client::new()
        .post(format!("{url}/v1/plans"))
        .header("content-type", "application/json")
        .body(body.to_string())
        .send()
        .await
        .unwrap()
}

/// [`post_plan`], asserting 202; the job's id.
pub async fn submit_to(url: &str, body: &str) -> String {
    let r = post_plan(url, body).await;
    assert_eq!(r.status(), 202);
    let v: serde_json::Value = r.json().await.unwrap();
    v["id"].as_str().unwrap().to_string()
}

/// A Redis Cluster of three masters (no replicas) on loopback, made by `redis-cli --cluster
/// create`; its nodes stop on drop.
pub struct RedisCluster {
    pub nodes: Vec<RedisServer>,
}

impl RedisCluster {
    /// Start the three nodes and join them (all 16384 slots served); `None` as
    /// [`RedisServer::start`].
    pub fn start() -> Option<Self> {
        if !usable() {
            return None;
        }
        let nodes: Vec<RedisServer> = (0..3)
            .map(|_| {
                RedisServer::start_installed(false, |dir| {
                    let conf = dir.join("nodes.conf").display().to_string();
                    ["--cluster-enabled", "yes", "--cluster-config-file", &conf]
                        .into_iter()
                        .map(str::to_string)
                        .chain(["--cluster-port".into(), free_port().to_string()])
                        .chain(["--cluster-node-timeout".into(), "3000".into()])
                        .collect()
                })
            })
            .collect();
        let out = Command::new("redis-cli")
            .arg("--cluster")
            .arg("create")
            .args(nodes.iter().map(|n| format!("127.0.0.1:{}", n.port)))
            .arg("--cluster-yes")
            .output()
            .expect("redis-cli comes with redis-server (Debian's redis-tools)");
        assert!(
            out.status.success(),
            "redis-cli --cluster create: {}",
            String::from_utf8_lossy(&out.stdout)
        );
        let t0 = Instant::now();
        for n in &nodes {
            while !n
                .send(&["CLUSTER", "INFO"])
                .is_some_and(|i| i.contains("cluster_state:ok"))
            {
                assert!(
                    t0.elapsed() < Duration::from_secs(20),
                    "the cluster is not ok"
                );
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        Some(Self { nodes })
    }

    /// `redis+cluster://127.0.0.1:P1,127.0.0.1:P2,127.0.0.1:P3`.
    pub fn url(&self) -> String {
        let hosts: Vec<String> = self
            .nodes
            .iter()
            .map(|n| format!("127.0.0.1:{}", n.port))
            .collect();
        format!("redis+cluster://{}", hosts.join(","))
    }
}

/// A Sentinel (`redis-server --sentinel`) on loopback watching one master; stopped on drop.
pub struct Sentinel {
    child: Option<Child>,
    pub port: u16,
    dir: PathBuf,
}

impl Sentinel {
    /// Watch the master on `master_port` as `name` (quorum 1, down after 1 s).
    pub fn start(master_port: u16, name: &str) -> Self {
        let port = free_port();
        let dir =
            std::env::temp_dir().join(format!("uavplan-sentinel-{}-{port}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let conf = dir.join("sentinel.conf");
        std::fs::write(
            &conf,
            format!(
                "port {port}\nbind 127.0.0.1\ndir {}\n\
                 sentinel monitor {name} 127.0.0.1 {master_port} 1\n\
                 sentinel down-after-milliseconds {name} 1000\n\
                 sentinel failover-timeout {name} 10000\n",
                dir.display()
            ),
        )
        .unwrap();
        let child = Command::new("redis-server")
            .arg(&conf)
            .arg("--sentinel")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("redis-server --sentinel");
        let s = Self {
            child: Some(child),
            port,
            dir,
        };
        let t0 = Instant::now();
        while s.send(&["PING"]).as_deref() != Some("+PONG\r\n") {
            assert!(t0.elapsed() < Duration::from_secs(10), "no Sentinel");
            std::thread::sleep(Duration::from_millis(20));
        }
        s
    }

    /// Send one command; the reply's text.
    pub fn send(&self, args: &[&str]) -> Option<String> {
        send_to(self.port, args, Duration::from_secs(2))
    }
}

impl Drop for Sentinel {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

impl RedisServer {
    /// The reply's text of one command (all of it).
    pub fn text(&self, args: &[&str]) -> Option<String> {
        self.send(args)
    }
}

/// A certificate authority and a certificate for 127.0.0.1 it signed, made with `openssl` in
/// `dir`: `ca.crt`, `server.crt`, `server.key`.
pub fn make_certs(dir: &std::path::Path) {
    let have = Command::new("openssl")
        .arg("version")
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        have,
        "openssl is missing (Debian: apt-get install openssl; .ci/run does it)"
    );
    let run = |args: &[&str]| {
        let out = Command::new("openssl")
            .args(args)
            .current_dir(dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "openssl {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    std::fs::write(dir.join("ext.cnf"), "subjectAltName=IP:127.0.0.1\n").unwrap();
    run(&[
        "req",
        "-x509",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-keyout",
        "ca.key",
        "-out",
        "ca.crt",
        "-days",
        "1",
        "-subj",
        "/CN=uavplan test CA",
    ]);
    run(&[
        "req",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-keyout",
        "server.key",
        "-out",
        "server.csr",
        "-subj",
        "/CN=127.0.0.1",
    ]);
    run(&[
        "x509",
        "-req",
        "-in",
        "server.csr",
        "-CA",
        "ca.crt",
        "-CAkey",
        "ca.key",
        "-CAcreateserial",
        "-out",
        "server.crt",
        "-days",
        "1",
        "-extfile",
        "ext.cnf",
    ]);
}
