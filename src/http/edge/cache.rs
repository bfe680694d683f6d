//! Caching of finished jobs' answers: their `Cache-Control`, weak ETags and `If-None-Match`.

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
pub fn none_match(if_none_match: &str, tag: &str) -> bool {
    let tag = tag.trim_start_matches("W/");
    if_none_match
        .split(',')
        .map(|t| t.trim())
        .any(|t| t == "*" || t.trim_start_matches("W/") == tag)
}
