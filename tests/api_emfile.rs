//! Out of file descriptors: the accept loop backs off instead of spinning, and the service
//! answers again once descriptors are free. Its own test binary: it lowers the process's
//! descriptor limit.
#![cfg(target_os = "linux")]
#[path = "api/helpers/mod.rs"]
mod helpers;

use std::time::{Duration, Instant};

use helpers::*;

fn open_fds() -> u64 {
    std::fs::read_dir("/proc/self/fd").unwrap().count() as u64
}

fn cpu_time() -> Duration {
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: getrusage writes into the struct it is given.
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let tv = |t: libc::timeval| Duration::new(t.tv_sec as u64, t.tv_usec as u32 * 1000);
    tv(u.ru_utime) + tv(u.ru_stime)
}

#[tokio::test]
async fn out_of_descriptors_the_server_backs_off_and_recovers() {
    bounded(async {
        let app = spawn_fake(|a| {
            a.idle_timeout = 60.0;
            a.header_read_timeout = 60.0;
        })
        .await;
        // A warm client connection for the final check is opened later; first lower the limit.
        let mut old = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: plain getrlimit/setrlimit on this process.
        unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut old) };
        let low = libc::rlimit {
            rlim_cur: open_fds() + 16,
            rlim_max: old.rlim_max,
        };
        assert_eq!(unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &low) }, 0);
        // Use up every descriptor but one, connect with it: the connection waits in the
        // listen backlog and every accept of the server fails with EMFILE.
        let mut files = vec![];
        while let Ok(f) = std::fs::File::open("/dev/null") {
            files.push(f);
            assert!(files.len() < 1000, "the limit did not apply");
        }
        files.pop();
        let mut pending = tokio::net::TcpStream::connect(app.server.addr)
            .await
            .expect("connect with the last descriptor");
        tokio::time::sleep(Duration::from_millis(200)).await;
        // The accept loop must not spin on the pending connection (that burns a whole core).
        let (c0, t0) = (cpu_time(), Instant::now());
        tokio::time::sleep(Duration::from_millis(600)).await;
        let (cpu, wall) = (cpu_time() - c0, t0.elapsed());
        println!("CPU {cpu:?} over {wall:?} while out of descriptors");
        assert!(
            cpu < wall / 2,
            "the accept loop spins: {cpu:?} of CPU in {wall:?}"
        );
        drop(files);
        assert_eq!(unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &old) }, 0);
        // The waiting connection is served once descriptors are free.
        use tokio::io::{AsyncReadExt, AsyncWriteExt};
        pending
            .write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
            .await
            .unwrap();
        let mut text = String::new();
        tokio::time::timeout(Duration::from_secs(5), pending.read_to_string(&mut text))
            .await
            .expect("served within 5 s")
            .unwrap();
        assert!(text.starts_with("HTTP/1.1 200"), "{text}");
        let t0 = Instant::now();
        loop {
            if let Ok(r) = reqwest::get(app.at("/healthz")).await {
                if r.status() == 200 {
                    break;
                }
            }
            assert!(t0.elapsed() < Duration::from_secs(5), "no recovery");
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    })
    .await
}
