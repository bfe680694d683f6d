//! Requests whose framing is ambiguous are refused before anything reads them.
use std::sync::Arc;

use axum::extract::Request;
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::serve::ConnInfo;
use crate::http::error::ApiError;

/// Refuse a request whose framing is ambiguous (RFC 9112 §6.3): `Content-Length` together with
/// `Transfer-Encoding` (hyper keeps only one of them; the raw head is scanned by
/// [`ConnInfo`]): 400. An HTTP/1 `Transfer-Encoding` other than exactly `chunked`
/// (`gzip, chunked`: hyper would read it as plain chunked): 501 (RFC 9112 §6.1). Either way
/// the connection closes.
pub async fn reject_ambiguous_framing(req: Request, next: Next) -> Response {
    let h = req.headers();
    let both = h.contains_key(header::CONTENT_LENGTH) && h.contains_key(header::TRANSFER_ENCODING);
    let scanned = req.extensions().get::<Arc<ConnInfo>>().is_some_and(|c| {
        c.ambiguous_framing
            .load(std::sync::atomic::Ordering::SeqCst)
    });
    if both || scanned {
        let mut resp = ApiError::BadRequest {
            field: "Transfer-Encoding".into(),
            message: "a request must not carry both Content-Length and Transfer-Encoding (RFC 9112 section 6.3)".into(),
        }
        .into_response();
        resp.headers_mut().insert(
            header::CONNECTION,
            axum::http::HeaderValue::from_static("close"),
        );
        return resp;
    }
    if let Some(coding) = unsupported_transfer_coding(&req) {
        let mut resp = ApiError::UnsupportedTransferEncoding(coding).into_response();
        resp.headers_mut().insert(
            header::CONNECTION,
            axum::http::HeaderValue::from_static("close"),
        );
        return resp;
    }
    next.run(req).await
}

/// The `Transfer-Encoding` of an HTTP/1 request unless it is absent or exactly `chunked` (the
/// only coding served). HTTP/2 has no transfer codings (the h2 layer refuses the header).
fn unsupported_transfer_coding(req: &Request) -> Option<String> {
    if req.version() >= axum::http::Version::HTTP_2 {
        return None;
    }
    let values: Vec<&[u8]> = req
        .headers()
        .get_all(header::TRANSFER_ENCODING)
        .iter()
        .map(|v| v.as_bytes())
        .collect();
    let only_chunked = match values.as_slice() {
        [] => return None,
        [one] => String::from_utf8_lossy(one)
            .trim()
            .eq_ignore_ascii_case("chunked"),
        _ => false,
    };
    (!only_chunked).then(|| {
        values
            .iter()
            .map(|v| String::from_utf8_lossy(v).into_owned())
            .collect::<Vec<_>>()
            .join(", ")
    })
}
