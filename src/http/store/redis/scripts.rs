//! The Lua scripts that make each change of a shared job atomic. Keys (prefix `uavplan:`):
//! `job:{id}` (hash: `meta`, `seq`, `status`, `entry`, `runner`, `attempts`, `cancel`, `idem`,
//! `oidx`, `fin`: the final write's holder), `events:{id}` (stream; entry id `0-n` is the SSE id n), `queue` (stream, group
//! `workers`; its entries carry job ids), `idem:{key}`, `owner:{name}` (zset by seq),
//! `finished` (zset by finish time; members `id|owner-index`), `active`, `seq`, `hooks` (zset
//! of the webhooks to deliver, by the time a replica may take one: `+inf` while the job runs,
//! then the end of the delivering replica's lease; the job hash keeps `hook`, the delivery's
//! record, and `hook_token`, its holder), `replicas` (zset of the live replicas by the end of
//! their heartbeat's lease) and `capacities` (hash: replica → `workers:queue`); channel
//! `notify` (`e {id}`: new events, `c {id} {cause}`: cancel requested).
//! Every script returns an array of strings, its first the verdict.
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
pub const SUBMIT: &str = r#"
if redis.call('EXISTS', KEYS[1]) == 1 then
  local seq = redis.call('HGET', KEYS[1], 'seq') or '0'
  if ARGV[9] ~= '' and redis.call('HGET', KEYS[1], 'runner') == ARGV[9] then
    return {'new', seq, 'run', redis.call('HGET', KEYS[1], 'entry')}
  end
  return {'new', seq}
end
local t = redis.call('TIME')
if tonumber(t[1]) * 1000 + math.floor(tonumber(t[2]) / 1000) > tonumber(ARGV[10]) then
  return {'expired'}
end
if ARGV[5] == '1' then
  local existing = redis.call('GET', KEYS[4])
  if existing then return {'existing', existing} end
end
local cap = 0
local mine = false
local caps = redis.call('HGETALL', KEYS[9])
for i = 1, #caps, 2 do
  local w, q = string.match(caps[i + 1], '^(%d+):(%d+)$')
  cap = cap + tonumber(w) + tonumber(q)
  if caps[i] == ARGV[11] then mine = true end
end
if not mine then
  local w, q = string.match(ARGV[4], '^(%d+):(%d+)$')
  cap = cap + tonumber(w) + tonumber(q)
end
local active = tonumber(redis.call('GET', KEYS[6]) or '0')
if active >= cap then return {'full', tostring(active), tostring(cap)} end
if ARGV[6] == '1' then
  local hooks = redis.call('ZCARD', KEYS[8])
  if hooks >= tonumber(ARGV[7]) then return {'hooks_full', tostring(hooks)} end
  redis.call('ZADD', KEYS[8], '+inf', ARGV[1])
end
local seq = redis.call('INCR', KEYS[7])
local entry = redis.call('XADD', KEYS[3], '*', 'id', ARGV[1])
local idem = ''
if ARGV[5] == '1' then idem = KEYS[4]; redis.call('SET', KEYS[4], ARGV[1]) end
redis.call('HSET', KEYS[1], 'meta', ARGV[2], 'seq', seq, 'status', 'queued', 'entry', entry,
  'attempts', 0, 'idem', idem, 'oidx', KEYS[5], 'runner', '')
redis.call('XADD', KEYS[2], '0-1', 'kind', 'queued', 'data', ARGV[3])
redis.call('ZADD', KEYS[5], seq, ARGV[1])
redis.call('INCR', KEYS[6])
if ARGV[8] ~= '' then
  local r = redis.call('XREADGROUP', 'GROUP', 'workers', ARGV[8], 'COUNT', 1, 'STREAMS', KEYS[3], '>')
  local e = r and r[1][2][1]
  if e and e[1] == entry then
    redis.call('HINCRBY', KEYS[1], 'attempts', 1)
    redis.call('HSET', KEYS[1], 'runner', ARGV[9])
    return {'new', tostring(seq), 'run', entry}
  end
  if e and e[2][2] then return {'new', tostring(seq), 'other', e[1], e[2][2]} end
end
return {'new', tostring(seq)}
"#;

/// A replica's heartbeat: it is live for one more lease, with its capacity; replicas whose
/// heartbeat lapsed are dropped. KEYS: replicas (zset by the end of their lease), capacities
/// (hash replica → `workers:queue`). ARGV: replica, `workers:queue`, lease ms ('0': leave).
pub const HEARTBEAT: &str = r#"
local t = redis.call('TIME')
local now = tonumber(t[1]) * 1000 + math.floor(tonumber(t[2]) / 1000)
for _, r in ipairs(redis.call('ZRANGEBYSCORE', KEYS[1], '-inf', now)) do
  redis.call('HDEL', KEYS[2], r)
  redis.call('ZREM', KEYS[1], r)
end
if ARGV[3] == '0' then
  redis.call('HDEL', KEYS[2], ARGV[1])
  redis.call('ZREM', KEYS[1], ARGV[1])
else
  redis.call('ZADD', KEYS[1], now + tonumber(ARGV[3]), ARGV[1])
  redis.call('HSET', KEYS[2], ARGV[1], ARGV[2])
end
return {'ok'}
"#;

/// The cluster's queue: jobs waiting (queue entries not delivered to a replica), the
/// workers and queue limits summed over the live replicas. KEYS: queue, capacities.
pub const DEPTH: &str = r#"
local len = redis.call('XLEN', KEYS[1])
local pending = redis.call('XPENDING', KEYS[1], 'workers')[1]
local w, q = 0, 0
local caps = redis.call('HVALS', KEYS[2])
for i = 1, #caps do
  local a, b = string.match(caps[i], '^(%d+):(%d+)$')
  w = w + tonumber(a)
  q = q + tonumber(b)
end
return {tostring(len - pending), tostring(w), tostring(q)}
"#;

/// Take a queue entry for a run. KEYS: job, queue, events. ARGV: runner token, entry id,
/// mode (`fresh`: only a job no run holds; `lapsed`: take it over from a run whose lease
/// lapsed). Returns `run`, the run's number, the cancel asked for ('' none), the last event's
/// id and the runner it took over from ('' none); `busy` (a run holds it) or `skip`.
/// Idempotent: a retry with the same token returns the same run.
pub const CLAIM: &str = r#"
local st = redis.call('HGET', KEYS[1], 'status')
local entry = redis.call('HGET', KEYS[1], 'entry')
if (not st) or st == 'succeeded' or st == 'failed' or st == 'cancelled' or entry ~= ARGV[2] then
  redis.call('XACK', KEYS[2], 'workers', ARGV[2])
  redis.call('XDEL', KEYS[2], ARGV[2])
  return {'skip'}
end
local runner = redis.call('HGET', KEYS[1], 'runner') or ''
local last = redis.call('XREVRANGE', KEYS[3], '+', '-', 'COUNT', 1)
local seq = '0'
if #last > 0 then seq = string.match(last[1][1], '-(%d+)$') end
local cancel = redis.call('HGET', KEYS[1], 'cancel') or ''
if runner == ARGV[1] then
  return {'run', redis.call('HGET', KEYS[1], 'attempts'), cancel, seq, ''}
end
if ARGV[3] == 'fresh' and runner ~= '' then return {'busy'} end
local a = redis.call('HINCRBY', KEYS[1], 'attempts', 1)
redis.call('HSET', KEYS[1], 'runner', ARGV[1])
return {'run', tostring(a), cancel, seq, runner}
"#;

/// Put back a queue entry read when no worker was free any more (a submission took it), at
/// the queue's end for any replica. KEYS: job, queue. ARGV: entry id, job id.
pub const RELEASE: &str = r#"
local st = redis.call('HGET', KEYS[1], 'status')
local entry = redis.call('HGET', KEYS[1], 'entry')
if (not st) or st == 'succeeded' or st == 'failed' or st == 'cancelled' or entry ~= ARGV[1] then
  redis.call('XACK', KEYS[2], 'workers', ARGV[1])
  redis.call('XDEL', KEYS[2], ARGV[1])
  return {'skip'}
end
if st ~= 'queued' or redis.call('HGET', KEYS[1], 'runner') ~= '' then return {'busy'} end
redis.call('XACK', KEYS[2], 'workers', ARGV[1])
redis.call('XDEL', KEYS[2], ARGV[1])
redis.call('HSET', KEYS[1], 'entry', redis.call('XADD', KEYS[2], '*', 'id', ARGV[2]))
return {'ok'}
"#;

/// Append events of the run. KEYS: job, events. ARGV: token, job id, then (id, kind, data)*.
/// Idempotent: events already in the stream (ids below the next one: a write whose reply was
/// lost, then retried) are skipped. Returns `ok`; `final` (status); `superseded` and the
/// runner now holding the job; `gap` and the last id written (the run must resend from it).
pub const APPEND: &str = r#"
local st = redis.call('HGET', KEYS[1], 'status')
if (not st) or st == 'succeeded' or st == 'failed' or st == 'cancelled' then return {'final', st or ''} end
local runner = redis.call('HGET', KEYS[1], 'runner') or ''
if runner ~= ARGV[1] then return {'superseded', runner} end
local last = redis.call('XREVRANGE', KEYS[2], '+', '-', 'COUNT', 1)
local next = 1
if #last > 0 then next = tonumber(string.match(last[1][1], '-(%d+)$')) + 1 end
local wrote = false
for i = 3, #ARGV, 3 do
  local id = tonumber(ARGV[i])
  if id >= next then
    if id ~= next then return {'gap', tostring(next - 1)} end
    redis.call('XADD', KEYS[2], '0-' .. id, 'kind', ARGV[i + 1], 'data', ARGV[i + 2])
    if ARGV[i + 1] == 'started' then redis.call('HSET', KEYS[1], 'status', 'running') end
    next = next + 1
    wrote = true
  end
end
if wrote then redis.call('PUBLISH', 'uavplan:notify', 'e ' .. ARGV[2]) end
return {'ok'}
"#;

/// Write the final event: the first final status wins. KEYS: job, events, queue, active,
/// finished, hooks. ARGV: token ('' for a queued job's cancel), job id, event id, kind, data,
/// settled against a cancel (1/0), expected status ('' any), keep ms, now ms, keep jobs,
/// webhook lease end ms, webhook holder: the writer takes the job's webhook, if it has one;
/// then the run's events not yet written, (id, kind, data)*, appended before the final one.
/// Idempotent: the holder is kept as `fin`, so a retry of a write whose reply was lost finds
/// it done (`ok`); events already in the stream are skipped. `superseded` comes with the
/// runner now holding the job, `gap` with the last id written (resend from it).
pub const FINISH: &str = r#"
local st = redis.call('HGET', KEYS[1], 'status')
if not st then return {'gone'} end
if st == 'succeeded' or st == 'failed' or st == 'cancelled' then
  if redis.call('HGET', KEYS[1], 'fin') == ARGV[12] then return {'ok'} end
  return {'final', st}
end
if ARGV[7] ~= '' and st ~= ARGV[7] then return {'moved', st} end
local runner = redis.call('HGET', KEYS[1], 'runner') or ''
if ARGV[1] ~= '' and runner ~= ARGV[1] then return {'superseded', runner} end
local c = redis.call('HGET', KEYS[1], 'cancel')
if c and c ~= '' and ARGV[6] ~= '1' then return {'cancel', c} end
local last = redis.call('XREVRANGE', KEYS[2], '+', '-', 'COUNT', 1)
local next = 1
if #last > 0 then next = tonumber(string.match(last[1][1], '-(%d+)$')) + 1 end
local expect = next
for i = 13, #ARGV, 3 do
  local id = tonumber(ARGV[i])
  if id >= expect then
    if id ~= expect then return {'gap', tostring(next - 1)} end
    expect = expect + 1
  end
end
if tonumber(ARGV[3]) ~= expect then return {'gap', tostring(next - 1)} end
for i = 13, #ARGV, 3 do
  if tonumber(ARGV[i]) >= next then
    redis.call('XADD', KEYS[2], '0-' .. next, 'kind', ARGV[i + 1], 'data', ARGV[i + 2])
    next = next + 1
  end
end
redis.call('XADD', KEYS[2], '0-' .. next, 'kind', ARGV[4], 'data', ARGV[5])
redis.call('HSET', KEYS[1], 'status', ARGV[4], 'runner', '', 'fin', ARGV[12])
if redis.call('ZSCORE', KEYS[6], ARGV[2]) then
  redis.call('ZADD', KEYS[6], tonumber(ARGV[11]), ARGV[2])
  redis.call('HSET', KEYS[1], 'hook_token', ARGV[12])
end
local entry = redis.call('HGET', KEYS[1], 'entry')
if entry then
  redis.call('XACK', KEYS[3], 'workers', entry)
  redis.call('XDEL', KEYS[3], entry)
end
redis.call('DECR', KEYS[4])
local keep = tonumber(ARGV[8])
local idem = redis.call('HGET', KEYS[1], 'idem')
local oidx = redis.call('HGET', KEYS[1], 'oidx') or ''
redis.call('PEXPIRE', KEYS[1], keep)
redis.call('PEXPIRE', KEYS[2], keep)
if idem and idem ~= '' then redis.call('PEXPIRE', idem, keep) end
redis.call('ZADD', KEYS[5], tonumber(ARGV[9]), ARGV[2] .. '|' .. oidx)
local function forget(member)
  local id, idx = string.match(member, '^([^|]*)|(.*)$')
  local k = 'uavplan:job:' .. id
  local ik = redis.call('HGET', k, 'idem')
  if ik and ik ~= '' then redis.call('DEL', ik) end
  redis.call('DEL', k, 'uavplan:events:' .. id)
  if idx ~= '' then redis.call('ZREM', idx, id) end
  redis.call('ZREM', KEYS[5], member)
  redis.call('ZREM', KEYS[6], id)
end
for _, m in ipairs(redis.call('ZRANGEBYSCORE', KEYS[5], '-inf', tonumber(ARGV[9]) - keep, 'LIMIT', 0, 100)) do
  forget(m)
end
local over = redis.call('ZCARD', KEYS[5]) - tonumber(ARGV[10])
if over > 0 then
  for _, m in ipairs(redis.call('ZRANGE', KEYS[5], 0, math.min(over, 100) - 1)) do forget(m) end
end
redis.call('PUBLISH', 'uavplan:notify', 'e ' .. ARGV[2])
return {'ok'}
"#;

/// Ask for a cancel. KEYS: job. ARGV: cause, job id.
pub const CANCEL: &str = r#"
local st = redis.call('HGET', KEYS[1], 'status')
if not st then return {'gone'} end
if st == 'succeeded' or st == 'failed' or st == 'cancelled' then return {'final', st} end
if st == 'queued' and redis.call('HGET', KEYS[1], 'runner') == '' then return {'queued'} end
local c = redis.call('HGET', KEYS[1], 'cancel')
if (not c) or c == '' then
  redis.call('HSET', KEYS[1], 'cancel', ARGV[1])
  c = ARGV[1]
end
redis.call('PUBLISH', 'uavplan:notify', 'c ' .. ARGV[2] .. ' ' .. c)
return {'requested'}
"#;

/// Keep a run's lease. KEYS: job, queue. ARGV: token, entry, consumer. Returns `ok`,
/// `final` (the job has ended) or `lost` and the runner now holding it.
pub const RENEW: &str = r#"
local st = redis.call('HGET', KEYS[1], 'status')
if (not st) or st == 'succeeded' or st == 'failed' or st == 'cancelled' then return {'final'} end
local runner = redis.call('HGET', KEYS[1], 'runner') or ''
if runner ~= ARGV[1] then return {'lost', runner} end
redis.call('XCLAIM', KEYS[2], 'workers', ARGV[3], 0, ARGV[2], 'JUSTID')
return {'ok'}
"#;

/// Retention of what the finish script keeps: forget every job finished more than keep ms
/// ago (its keys expire then) from the `finished`, owner and `hooks` sorted sets, and its
/// idempotency key, at most 100 per call. KEYS: finished, hooks. ARGV: keep ms. Returns
/// `ok` and how many were forgotten.
pub const RETAIN: &str = r#"
local t = redis.call('TIME')
local now = tonumber(t[1]) * 1000 + math.floor(tonumber(t[2]) / 1000)
local old = redis.call('ZRANGEBYSCORE', KEYS[1], '-inf', now - tonumber(ARGV[1]), 'LIMIT', 0, 100)
for _, m in ipairs(old) do
  local id, idx = string.match(m, '^([^|]*)|(.*)$')
  local k = 'uavplan:job:' .. id
  local ik = redis.call('HGET', k, 'idem')
  if ik and ik ~= '' then redis.call('DEL', ik) end
  redis.call('DEL', k, 'uavplan:events:' .. id)
  if idx ~= '' then redis.call('ZREM', idx, id) end
  redis.call('ZREM', KEYS[1], m)
  redis.call('ZREM', KEYS[2], id)
end
return {'ok', tostring(#old)}
"#;

/// Give a job back to the queue (shutdown). KEYS: job, queue, events. ARGV: token, job id,
/// queued event data.
pub const HAND_BACK: &str = r#"
local st = redis.call('HGET', KEYS[1], 'status')
if (not st) or st == 'succeeded' or st == 'failed' or st == 'cancelled' then return {'final'} end
if redis.call('HGET', KEYS[1], 'runner') ~= ARGV[1] then return {'superseded'} end
local old = redis.call('HGET', KEYS[1], 'entry')
if old then
  redis.call('XACK', KEYS[2], 'workers', old)
  redis.call('XDEL', KEYS[2], old)
end
local entry = redis.call('XADD', KEYS[2], '*', 'id', ARGV[2])
redis.call('HSET', KEYS[1], 'entry', entry, 'runner', '', 'status', 'queued')
redis.call('HINCRBY', KEYS[1], 'attempts', -1)
if st == 'running' then
  local last = redis.call('XREVRANGE', KEYS[3], '+', '-', 'COUNT', 1)
  local next = 1
  if #last > 0 then next = tonumber(string.match(last[1][1], '-(%d+)$')) + 1 end
  redis.call('XADD', KEYS[3], '0-' .. next, 'kind', 'queued', 'data', ARGV[3])
end
redis.call('PUBLISH', 'uavplan:notify', 'e ' .. ARGV[2])
return {'ok'}
"#;

/// Take over a webhook whose holder is gone (its lease ended). KEYS: hooks, job. ARGV: job id,
/// now ms, lease end ms, new holder. Returns `ok` and the delivery's record ('' before any
/// attempt), or `busy`, `none`, `gone`.
pub const HOOK_CLAIM: &str = r#"
local due = redis.call('ZSCORE', KEYS[1], ARGV[1])
if not due then return {'none'} end
if tonumber(due) > tonumber(ARGV[2]) then return {'busy'} end
if redis.call('EXISTS', KEYS[2]) == 0 then
  redis.call('ZREM', KEYS[1], ARGV[1])
  return {'gone'}
end
redis.call('ZADD', KEYS[1], tonumber(ARGV[3]), ARGV[1])
redis.call('HSET', KEYS[2], 'hook_token', ARGV[4])
return {'ok', redis.call('HGET', KEYS[2], 'hook') or ''}
"#;

/// Save a delivery's record, if still its holder. KEYS: hooks, job. ARGV: job id, holder,
/// record JSON, ended (1/0), lease end ms (when not ended). Returns `ok`, `lost` or `gone`.
pub const HOOK_SAVE: &str = r#"
if redis.call('EXISTS', KEYS[2]) == 0 then
  redis.call('ZREM', KEYS[1], ARGV[1])
  return {'gone'}
end
if redis.call('HGET', KEYS[2], 'hook_token') ~= ARGV[2] then return {'lost'} end
redis.call('HSET', KEYS[2], 'hook', ARGV[3])
if ARGV[4] == '1' then
  redis.call('ZREM', KEYS[1], ARGV[1])
else
  redis.call('ZADD', KEYS[1], tonumber(ARGV[5]), ARGV[1])
end
return {'ok'}
"#;

/// The scripts, loaded once.
pub struct Scripts {
    /// [`SUBMIT`].
    pub submit: Script,
    /// [`CLAIM`].
    pub claim: Script,
    /// [`RELEASE`].
    pub release: Script,
    /// [`APPEND`].
    pub append: Script,
    /// [`FINISH`].
    pub finish: Script,
    /// [`CANCEL`].
    pub cancel: Script,
    /// [`RENEW`].
    pub renew: Script,
    /// [`HAND_BACK`].
    pub hand_back: Script,
    /// [`HOOK_CLAIM`].
    pub hook_claim: Script,
    /// [`HOOK_SAVE`].
    pub hook_save: Script,
    /// [`HEARTBEAT`].
    pub heartbeat: Script,
    /// [`DEPTH`].
    pub depth: Script,
    /// [`RETAIN`].
    pub retain: Script,
}

impl Default for Scripts {
    fn default() -> Self {
        Self {
            submit: Script::new(SUBMIT),
            claim: Script::new(CLAIM),
            release: Script::new(RELEASE),
            append: Script::new(APPEND),
            finish: Script::new(FINISH),
            cancel: Script::new(CANCEL),
            renew: Script::new(RENEW),
            hand_back: Script::new(HAND_BACK),
            hook_claim: Script::new(HOOK_CLAIM),
            hook_save: Script::new(HOOK_SAVE),
            heartbeat: Script::new(HEARTBEAT),
            depth: Script::new(DEPTH),
            retain: Script::new(RETAIN),
        }
    }
}
