//! Which destinations a `callback_url` may name: `--webhook-allow HOST[:PORT]` entries, matched
//! on the URL's normalized host (and port, when the entry gives one). Nothing else is reached:
//! no server-side request forgery towards hosts the operator did not list.
use reqwest::Url;

/// Longest accepted `callback_url`, bytes.
pub const MAX_URL_LEN: usize = 2048;

/// Whether this build can deliver over https (the `webhooks-tls` feature).
pub const HTTPS: bool = cfg!(feature = "webhooks-tls");

/// One allowed destination: a host as the URL parser normalizes it, and a port or any.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Allowed {
    /// Lowercased name, dotted IPv4, or `[IPv6]`.
    pub host: String,
    /// `None`: any port of the host.
    pub port: Option<u16>,
}

impl Allowed {
    /// Parse `HOST[:PORT]` (no scheme, path or user).
    pub fn parse(entry: &str) -> Result<Self, String> {
        let e = entry.trim();
        let bad = || format!("not HOST[:PORT]: {e:?}");
        if e.is_empty() || e.contains(['/', '@', '?', '#', ' ']) {
            return Err(bad());
        }
        // Parsed as the host of a URL, so that it is normalized as a callback's host is.
        let http = Url::parse(&format!("http://{e}/")).map_err(|_| bad())?;
        let host = http.host_str().ok_or_else(bad)?.to_string();
        // `http://h:80/` forgets its port (the default); `https://h:80/` keeps it.
        let port = match http.port() {
            Some(p) => Some(p),
            None => Url::parse(&format!("https://{e}/"))
                .ok()
                .and_then(|u| u.port()),
        };
        Ok(Self { host, port })
    }

    fn matches(&self, url: &Url) -> bool {
        url.host_str() == Some(self.host.as_str())
            && self
                .port
                .is_none_or(|p| url.port_or_known_default() == Some(p))
    }
}

/// Check a `callback_url` against the allow list; the error says why it is refused.
pub fn check(url: &str, allow: &[Allowed]) -> Result<Url, String> {
    if url.len() > MAX_URL_LEN {
        return Err(format!("must be at most {MAX_URL_LEN} bytes"));
    }
    let u = Url::parse(url).map_err(|e| format!("not an absolute URL: {e}"))?;
    match u.scheme() {
        "http" => {}
        "https" if HTTPS => {}
        "https" => {
            return Err(
                "https is not available in this build (feature `webhooks-tls`); use http".into(),
            )
        }
        s => return Err(format!("the scheme must be http or https, got {s:?}")),
    }
    if !u.username().is_empty() || u.password().is_some() {
        return Err("must not carry user information (user:password@)".into());
    }
    let host = u.host_str().unwrap_or("");
    if allow.is_empty() {
        return Err("no webhook destination is allowed on this server (the operator allows hosts with --webhook-allow HOST[:PORT])".into());
    }
    if !allow.iter().any(|a| a.matches(&u)) {
        let port = u.port_or_known_default().unwrap_or(0);
        return Err(format!(
            "the host {host}:{port} is not an allowed webhook destination (--webhook-allow)"
        ));
    }
    Ok(u)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn allow(v: &[&str]) -> Vec<Allowed> {
        v.iter().map(|e| Allowed::parse(e).unwrap()).collect()
    }

    #[test]
    fn entries_parse_and_normalize() {
        assert_eq!(
            Allowed::parse("Hooks.Example.COM").unwrap(),
            Allowed {
                host: "hooks.example.com".into(),
                port: None
            }
        );
        assert_eq!(Allowed::parse("127.0.0.1:80").unwrap().port, Some(80));
        assert_eq!(Allowed::parse("[::1]:9000").unwrap().host, "[::1]");
        for bad in ["", "http://x", "u@x", "x/y", "x:notaport"] {
            assert!(Allowed::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn urls_match_host_and_port() {
        let a = allow(&["hooks.example.com", "127.0.0.1:8443"]);
        assert!(check("http://HOOKS.example.com:81/x?y=1", &a).is_ok());
        assert!(check("http://127.0.0.1:8443/", &a).is_ok());
        assert!(check("http://127.0.0.1:8444/", &a).is_err());
        // Another spelling of 127.0.0.1 is the same host.
        assert!(check("http://2130706433:8443/", &a).is_ok());
        assert!(check("http://evil.example.com/", &a).is_err());
        assert!(check("http://hooks.example.com.evil.net/", &a).is_err());
        assert!(check("ftp://hooks.example.com/", &a).is_err());
        assert!(check("http://u:p@hooks.example.com/", &a)
            .unwrap_err()
            .contains("user"));
        assert!(check("/relative", &a).is_err());
        assert!(check("http://hooks.example.com/", &[])
            .unwrap_err()
            .contains("--webhook-allow"));
    }
}
