//! The RateLimit fields of a key's share ([`crate::http::workers::quota`]) on every answer of
//! the job routes, and the wait they announce.
use std::time::Duration;

use axum::extract::{Request, State};
use axum::middleware::Next;
use axum::response::Response;

use crate::http::config::keys::Caller;
use crate::http::state::AppState;

/// The estimated wait for one of a key's slots: one solve, spread over the workers.
pub(crate) fn slot_wait(st: &AppState) -> Duration {
    st.pool.retry_after(0)
}

/// Middleware of the job routes: the RateLimit fields on every answer to a keyed caller.
pub async fn fields(State(st): State<AppState>, req: Request, next: Next) -> Response {
    let caller = req.extensions().get::<Caller>().cloned();
    let mut resp = next.run(req).await;
    if let (Some(share), Some(Caller(Some(key)))) = (&st.key_share, caller) {
        let h = resp.headers_mut();
        for (name, v) in share.fields(&key, slot_wait(&st)) {
            h.insert(name, v);
        }
    }
    resp
}
