//! API keys: the keys file (`--api-keys-file`, one `NAME TOKEN` per line), the caller a request
//! authenticated as, and the constant-time lookup of a token. Tokens are never logged; the
//! key's NAME identifies the caller in the logs and owns the jobs it creates.
use std::convert::Infallible;
use std::path::Path;
use std::sync::Arc;

use axum::extract::FromRequestParts;
use axum::http::request::Parts;

/// Who is calling: the API key's NAME, or `None` when no keys are configured.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Caller(pub Option<Arc<str>>);

impl<S: Send + Sync> FromRequestParts<S> for Caller {
    type Rejection = Infallible;
    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, Self::Rejection> {
        Ok(parts
            .extensions
            .get::<Caller>()
            .cloned()
            .unwrap_or_default())
    }
}

/// One API key.
#[derive(Clone)]
pub struct ApiKey {
    /// The key's NAME: identifies the caller in the logs and owns its jobs.
    pub name: Arc<str>,
    token: Vec<u8>,
}

impl std::fmt::Debug for ApiKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Never the token.
        write!(f, "ApiKey({})", self.name)
    }
}

/// Shortest accepted token, bytes.
pub const MIN_TOKEN_LEN: usize = 16;

/// Why a keys file was refused (the line, never the token).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeysFileError {
    /// The file cannot be read: its path and the I/O error.
    #[error("cannot read {0}: {1}")]
    Read(String, String),
    /// The line (1-based) is not two whitespace-separated words.
    #[error("line {0}: expected `NAME TOKEN`")]
    Syntax(usize),
    /// The line's token is shorter than [`MIN_TOKEN_LEN`].
    #[error("line {0}: the token is shorter than {MIN_TOKEN_LEN} characters")]
    ShortToken(usize),
    /// The line repeats the name or the token of an earlier line.
    #[error("line {0}: the name or the token is used twice")]
    Duplicate(usize),
    /// The file has no key, only blank lines and comments.
    #[error("no key in the file")]
    Empty,
}

/// Parse a keys file: `NAME TOKEN` per line; blank lines and `#` comments are skipped.
pub fn parse_keys(text: &str) -> Result<Vec<ApiKey>, KeysFileError> {
    let mut keys: Vec<ApiKey> = vec![];
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut parts = line.split_whitespace();
        let (Some(name), Some(token), None) = (parts.next(), parts.next(), parts.next()) else {
            return Err(KeysFileError::Syntax(i + 1));
        };
        if token.len() < MIN_TOKEN_LEN {
            return Err(KeysFileError::ShortToken(i + 1));
        }
        if keys
            .iter()
            .any(|k| &*k.name == name || k.token == token.as_bytes())
        {
            return Err(KeysFileError::Duplicate(i + 1));
        }
        keys.push(ApiKey {
            name: name.into(),
            token: token.as_bytes().to_vec(),
        });
    }
    if keys.is_empty() {
        return Err(KeysFileError::Empty);
    }
    Ok(keys)
}

/// Read and parse a keys file.
pub fn load_keys(path: &Path) -> Result<Vec<ApiKey>, KeysFileError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| KeysFileError::Read(path.display().to_string(), e.to_string()))?;
    parse_keys(&text)
}

/// Equality whose time depends only on the lengths (no early exit on a differing byte).
fn ct_eq(a: &[u8], b: &[u8]) -> bool {
    let mut diff = (a.len() ^ b.len()) as u8 | u8::from(a.len() != b.len());
    for i in 0..a.len().max(b.len()) {
        diff |= a.get(i).copied().unwrap_or(0) ^ b.get(i).copied().unwrap_or(0);
    }
    std::hint::black_box(diff) == 0
}

/// The key whose token this is (every key is compared, whichever matches).
pub fn find_key<'a>(keys: &'a [ApiKey], token: &[u8]) -> Option<&'a ApiKey> {
    let mut found = None;
    for k in keys {
        if ct_eq(&k.token, token) {
            found = Some(k);
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_file_parses_and_refuses_bad_lines() {
        let keys = parse_keys("# fleet\nalpha 0123456789abcdef\n\n  beta   fedcba9876543210xyz \n")
            .unwrap();
        assert_eq!(keys.len(), 2);
        assert_eq!(&*keys[1].name, "beta");
        assert_eq!(parse_keys("alpha").unwrap_err(), KeysFileError::Syntax(1));
        assert_eq!(parse_keys("a b c").unwrap_err(), KeysFileError::Syntax(1));
        assert_eq!(
            parse_keys("a short").unwrap_err(),
            KeysFileError::ShortToken(1)
        );
        assert_eq!(
            parse_keys("a 0123456789abcdef\na 0123456789abcdeX").unwrap_err(),
            KeysFileError::Duplicate(2)
        );
        assert_eq!(parse_keys("# none\n").unwrap_err(), KeysFileError::Empty);
        // The token never appears in a key's debug output.
        assert!(!format!("{:?}", keys[0]).contains("0123"));
    }

    #[test]
    fn constant_time_compare_is_equality() {
        assert!(ct_eq(b"abc", b"abc"));
        assert!(!ct_eq(b"abc", b"abd"));
        assert!(!ct_eq(b"abc", b"abcd"));
        assert!(!ct_eq(b"", b"a"));
        assert!(ct_eq(b"", b""));
        let keys = parse_keys("a 0123456789abcdef\nb 0123456789abcdeg").unwrap();
        assert_eq!(&*find_key(&keys, b"0123456789abcdeg").unwrap().name, "b");
        assert!(find_key(&keys, b"0123456789abcde").is_none());
    }
}
