//! The Lua scripts that make each change of a shared job atomic, one `.lua` file each in
//! `lua/`. Every key a script touches comes in `KEYS` (none is built in a script or read from
//! a field), and every key carries the hash tag `{uavplan}` (prefix `{uavplan}:`), so a Redis
//! Cluster runs each script on the one node that holds the store's slot. Keys: `job:ID` (hash:
//! `meta`, `seq`, `status`, `entry`, `runner`, `attempts`, `cancel`, `fin`: the final write's
//! holder), `events:ID` (stream; entry id `0-n` is the SSE id n), `queue` (stream, group
//! `workers`; its entries carry job ids), `idem:KEY`, `owner:NAME` (zset by seq), `finished`
//! (zset by finish time; members `ID|LEN|OWNER-INDEX-KEY IDEM-KEY`, LEN the owner index key's
//! length, the two keys without a space between), `active`, `seq`, `hooks` (zset
//! of the webhooks to deliver, by the time a replica may take one: `+inf` while the job runs,
//! then the end of the delivering replica's lease; the job hash keeps `hook`, the delivery's
//! record, and `hook_token`, its holder), `replicas` (zset of the live replicas by the end of
//! their heartbeat's lease) and `capacities` (hash: replica → `workers:queue`); channel
//! `uavplan:notify` (`e ID`: new events, `c ID CAUSE`: cancel requested).
//! Every script returns an array of strings, its first the verdict.
use std::sync::OnceLock;

use redis::Script;

/// KEYS: job, events, queue, idem, owner index, active, seq, hooks, capacities.
/// ARGV: id, meta, queued event data, this replica's `workers:queue`, use idem (1/0), has a
/// webhook (1/0), most webhooks pending, consumer ('' none), run token, not after (ms since
/// the epoch, Redis's clock), replica name. With a consumer (the submitting
/// replica has a free worker) the script also reads the queue's next entry for it: its own
/// job's, claimed at once (`new`, seq, `run`, entry), or an older one's (`new`, seq, `other`,
/// entry, job id) for the replica to claim as its feeder would.
///
/// Idempotent: a retry of a submit whose reply was lost finds its job (the id is made by the
/// replica) and answers as the first run did (`new`, and `run` if it claimed it). Past "not
/// after" a first run stores nothing (`expired`): a replica that got no answer by then knows
/// the job was not stored. The active jobs are limited by the sum of `workers + queue` over the
/// live replicas (the capacities hash, kept by [`HEARTBEAT`]; this replica's own if missing).
pub const SUBMIT: &str = include_str!("lua/submit.lua");

/// A replica's heartbeat: it is live for one more lease, with its capacity; replicas whose
/// heartbeat lapsed are dropped. KEYS: replicas (zset by the end of their lease), capacities
/// (hash replica → `workers:queue`). ARGV: replica, `workers:queue`, lease ms ('0': leave).
pub const HEARTBEAT: &str = include_str!("lua/heartbeat.lua");

/// The cluster's queue: jobs waiting (queue entries not delivered to a replica), the
/// workers and queue limits summed over the live replicas. KEYS: queue, capacities.
pub const DEPTH: &str = include_str!("lua/depth.lua");

/// Take a queue entry for a run. KEYS: job, queue, events. ARGV: runner token, entry id,
/// mode (`fresh`: only a job no run holds; `lapsed`: take it over from a run whose lease
/// lapsed). Returns `run`, the run's number, the cancel asked for ('' none), the last event's
/// id and the runner it took over from ('' none); `busy` (a run holds it) or `skip`.
/// Idempotent: a retry with the same token returns the same run.
pub const CLAIM: &str = include_str!("lua/claim.lua");

/// Put back a queue entry read when no worker was free any more (a submission took it), at
/// the queue's end for any replica. KEYS: job, queue. ARGV: entry id, job id.
pub const RELEASE: &str = include_str!("lua/release.lua");

/// Append events of the run. KEYS: job, events. ARGV: token, job id, then (id, kind, data)*.
/// Idempotent: events already in the stream (ids below the next one: a write whose reply was
/// lost, then retried) are skipped. Returns `ok`; `final` (status); `superseded` and the
/// runner now holding the job; `gap` and the last id written (the run must resend from it).
pub const APPEND: &str = include_str!("lua/append.lua");

/// Write the final event: the first final status wins. KEYS: job, events, queue, active,
/// finished, hooks, the job's idempotency key (a key never set if it has none), its owner
/// index. ARGV: token ('' for a queued job's cancel), job id, event id, kind, data,
/// settled against a cancel (1/0), expected status ('' any), keep ms, now ms, keep jobs,
/// webhook lease end ms, webhook holder: the writer takes the job's webhook, if it has one;
/// then the run's events not yet written, (id, kind, data)*, appended before the final one.
/// Idempotent: the holder is kept as `fin`, so a retry of a write whose reply was lost finds
/// it done (`ok`); events already in the stream are skipped. `superseded` comes with the
/// runner now holding the job, `gap` with the last id written (resend from it). `ok` comes
/// with the `finished` members past retention (finished more than keep ms ago, or beyond the
/// keep jobs; 100 at most): the replica then runs [`RETAIN`] on them. No key gets a TTL: a
/// key that expired by itself would leave its sorted-set entries behind until a sweep.
pub const FINISH: &str = include_str!("lua/finish.lua");

/// Ask for a cancel. KEYS: job. ARGV: cause, job id.
pub const CANCEL: &str = include_str!("lua/cancel.lua");

/// Keep a run's lease. KEYS: job, queue. ARGV: token, entry, consumer. Returns `ok`,
/// `final` (the job has ended) or `lost` and the runner now holding it.
pub const RENEW: &str = include_str!("lua/renew.lua");

/// Forget finished jobs: their hash, events and idempotency key, and their entries in the
/// `finished`, owner and `hooks` sorted sets. KEYS: finished, hooks, then per job: its hash,
/// events, owner index, idempotency key. ARGV: per job, its `finished` member and its id.
/// Returns `ok` and how many were forgotten.
pub const RETAIN: &str = include_str!("lua/retain.lua");

/// Give a job back to the queue (shutdown). KEYS: job, queue, events. ARGV: token, job id,
/// queued event data.
pub const HAND_BACK: &str = include_str!("lua/hand_back.lua");

/// Take over a webhook whose holder is gone (its lease ended). KEYS: hooks, job. ARGV: job id,
/// now ms, lease end ms, new holder. Returns `ok` and the delivery's record ('' before any
/// attempt), or `busy`, `none`, `gone`.
pub const HOOK_CLAIM: &str = include_str!("lua/hook_claim.lua");

/// Save a delivery's record, if still its holder. KEYS: hooks, job. ARGV: job id, holder,
/// record JSON, ended (1/0), lease end ms (when not ended). Returns `ok`, `lost` or `gone`.
pub const HOOK_SAVE: &str = include_str!("lua/hook_save.lua");

/// The one list of the scripts: each field of [`Scripts`] with its code; `NAMED` gives every
/// script's name (its round trips' spans are `store.NAME`). A new script is one line here.
macro_rules! scripts {
    ($($field:ident: $code:ident),* $(,)?) => {
        /// The scripts, loaded once.
        pub struct Scripts {
            $(
                #[doc = concat!("[`", stringify!($code), "`].")]
                pub $field: Script,
            )*
        }

        impl Default for Scripts {
            fn default() -> Self {
                Self {
                    $($field: Script::new($code),)*
                }
            }
        }

        /// Every script by name.
        const NAMED: &[(&str, &str)] = &[$((stringify!($field), $code),)*];
    };
}

scripts! {
    submit: SUBMIT,
    claim: CLAIM,
    release: RELEASE,
    append: APPEND,
    finish: FINISH,
    cancel: CANCEL,
    renew: RENEW,
    hand_back: HAND_BACK,
    hook_claim: HOOK_CLAIM,
    hook_save: HOOK_SAVE,
    heartbeat: HEARTBEAT,
    depth: DEPTH,
    retain: RETAIN,
}

/// The name of the script whose SHA1 (hex) is `sha`, the first argument of its `EVALSHA`.
pub fn name_of(sha: &[u8]) -> Option<&'static str> {
    static BY_SHA: OnceLock<Vec<(String, &'static str)>> = OnceLock::new();
    let all = BY_SHA.get_or_init(|| {
        let hash = |code| Script::new(code).get_hash().to_string();
        NAMED.iter().map(|&(n, code)| (hash(code), n)).collect()
    });
    all.iter()
        .find(|(h, _)| h.as_bytes() == sha)
        .map(|&(_, n)| n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_are_named_by_their_hash() {
        let s = Scripts::default();
        assert_eq!(name_of(s.submit.get_hash().as_bytes()), Some("submit"));
        assert_eq!(
            name_of(s.hook_save.get_hash().as_bytes()),
            Some("hook_save")
        );
        assert_eq!(name_of(b"0123"), None);
        let hashes: std::collections::HashSet<String> = NAMED
            .iter()
            .map(|(_, c)| Script::new(c).get_hash().to_string())
            .collect();
        assert_eq!(hashes.len(), NAMED.len(), "one name per script");
    }
}
