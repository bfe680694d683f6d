//! A job's event log: one server-sent event per transition or progress report, kept as its
//! wire bytes, and the bounds of a job's history.
use bytes::Bytes;

/// Most events kept per job; progress reports beyond it are counted but not kept.
pub const MAX_EVENTS_PER_JOB: usize = 10_000;
/// Most bytes of event data kept per job; progress reports beyond it are counted but not kept.
pub const MAX_HISTORY_BYTES_PER_JOB: usize = 16 << 20;

/// One server-sent event of a job: `queued`, `started`, `progress`, `succeeded`, `failed`,
/// `cancelled`. Kept as its bytes on the wire (`id: …\nevent: …\ndata: <JSON>\n\n`), made
/// once and shared by every subscriber (a stalled one pins a reference, not a copy).
#[derive(Clone, Debug)]
pub struct JobEvent {
    /// The event's id within its job (1, 2, …), sent as the SSE `id:`.
    pub id: u64,
    /// The event's type, sent as the SSE `event:` (`queued`, `started`, `progress`, …).
    pub kind: &'static str,
    /// The whole event as sent on the wire, blank line included.
    pub wire: Bytes,
    /// Where the JSON data sits in `wire`.
    pub(super) data: std::ops::Range<usize>,
}

impl JobEvent {
    pub(super) fn new(id: u64, kind: &'static str, data: &str) -> Self {
        // serde_json's compact output has no raw newline, so the data is one `data:` line.
        debug_assert!(!data.contains('\n'));
        let mut w = Vec::with_capacity(data.len() + kind.len() + 40);
        w.extend_from_slice(format!("id: {id}\nevent: {kind}\ndata: ").as_bytes());
        let start = w.len();
        w.extend_from_slice(data.as_bytes());
        let end = w.len();
        w.extend_from_slice(b"\n\n");
        Self {
            id,
            kind,
            wire: Bytes::from(w),
            data: start..end,
        }
    }
    /// The event's JSON data.
    pub fn data(&self) -> &str {
        std::str::from_utf8(&self.wire[self.data.clone()]).unwrap_or("")
    }
    /// Whether this is the job's final event (`succeeded`, `failed` or `cancelled`).
    pub fn is_final(&self) -> bool {
        matches!(self.kind, "succeeded" | "failed" | "cancelled")
    }
}
