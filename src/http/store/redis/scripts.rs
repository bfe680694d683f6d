//! The Lua scripts that make each change of a shared job atomic. Keys (prefix `uavplan:`):
//! `job:{id}` (hash: `meta`, `seq`, `status`, `entry`, `runner`, `attempts`, `cancel`, `idem`,
//! `oidx`), `events:{id}` (stream; entry id `0-n` is the SSE id n), `queue` (stream, group
//! `workers`; its entries carry job ids), `idem:{key}`, `owner:{name}` (zset by seq),
//! `finished` (zset by finish time; members `id|owner-index`), `active`, `seq`, `hooks` (zset
//! of the webhooks to deliver, by the time a replica may take one: `+inf` while the job runs,
//! then the end of the delivering replica's lease; the job hash keeps `hook`, the delivery's
//! record, and `hook_token`, its holder); channel
//! `notify` (`e {id}`: new events, `c {id} {cause}`: cancel requested).
//! Every script returns an array of strings, its first the verdict.
use redis::Script;

/// KEYS: job, events, queue, idem, owner index, active, seq, hooks.
/// ARGV: id, meta, queued event data, capacity, use idem (1/0), has a webhook (1/0),
/// most webhooks pending, consumer ('' none), run token. With a consumer (the submitting
/// replica has a free worker) the script also reads the queue's next entry for it: its own
/// job's, claimed at once (`new`, seq, `run`, entry), or an older one's (`new`, seq, `other`,
/// entry, job id) for the replica to claim as its feeder would.
pub const SUBMIT: &str = r#"
if ARGV[5] == '1' then
  local existing = redis.call('GET', KEYS[4])
  if existing then return {'existing', existing} end
end
local active = tonumber(redis.call('GET', KEYS[6]) or '0')
if active >= tonumber(ARGV[4]) then return {'full', tostring(active)} end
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

/// Take a queue entry for a run. KEYS: job, queue, events. ARGV: runner token, entry id.
/// Returns `run`, the run's number, the cancel asked for ('' none) and the last event's id.
pub const CLAIM: &str = r#"
local st = redis.call('HGET', KEYS[1], 'status')
local entry = redis.call('HGET', KEYS[1], 'entry')
if (not st) or st == 'succeeded' or st == 'failed' or st == 'cancelled' or entry ~= ARGV[2] then
  redis.call('XACK', KEYS[2], 'workers', ARGV[2])
  redis.call('XDEL', KEYS[2], ARGV[2])
  return {'skip'}
end
local a = redis.call('HINCRBY', KEYS[1], 'attempts', 1)
redis.call('HSET', KEYS[1], 'runner', ARGV[1])
local last = redis.call('XREVRANGE', KEYS[3], '+', '-', 'COUNT', 1)
local seq = '0'
if #last > 0 then seq = string.match(last[1][1], '-(%d+)$') end
return {'run', tostring(a), redis.call('HGET', KEYS[1], 'cancel') or '', seq}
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
pub const APPEND: &str = r#"
local st = redis.call('HGET', KEYS[1], 'status')
if (not st) or st == 'succeeded' or st == 'failed' or st == 'cancelled' then return {'final'} end
if redis.call('HGET', KEYS[1], 'runner') ~= ARGV[1] then return {'superseded'} end
local last = redis.call('XREVRANGE', KEYS[2], '+', '-', 'COUNT', 1)
local next = 1
if #last > 0 then next = tonumber(string.match(last[1][1], '-(%d+)$')) + 1 end
for i = 3, #ARGV, 3 do
  local id = tonumber(ARGV[i])
  if id ~= next then return {'superseded'} end
  redis.call('XADD', KEYS[2], '0-' .. id, 'kind', ARGV[i + 1], 'data', ARGV[i + 2])
  if ARGV[i + 1] == 'started' then redis.call('HSET', KEYS[1], 'status', 'running') end
  next = next + 1
end
redis.call('PUBLISH', 'uavplan:notify', 'e ' .. ARGV[2])
return {'ok'}
"#;

/// Write the final event: the first final status wins. KEYS: job, events, queue, active,
/// finished, hooks. ARGV: token ('' for a queued job's cancel), job id, event id, kind, data,
/// settled against a cancel (1/0), expected status ('' any), keep ms, now ms, keep jobs,
/// webhook lease end ms, webhook holder: the writer takes the job's webhook, if it has one;
/// then the run's events not yet written, (id, kind, data)*, appended before the final one.
pub const FINISH: &str = r#"
local st = redis.call('HGET', KEYS[1], 'status')
if not st then return {'gone'} end
if st == 'succeeded' or st == 'failed' or st == 'cancelled' then return {'final', st} end
if ARGV[7] ~= '' and st ~= ARGV[7] then return {'moved', st} end
if ARGV[1] ~= '' and redis.call('HGET', KEYS[1], 'runner') ~= ARGV[1] then return {'superseded'} end
local c = redis.call('HGET', KEYS[1], 'cancel')
if c and c ~= '' and ARGV[6] ~= '1' then return {'cancel', c} end
local last = redis.call('XREVRANGE', KEYS[2], '+', '-', 'COUNT', 1)
local next = 1
if #last > 0 then next = tonumber(string.match(last[1][1], '-(%d+)$')) + 1 end
for i = 13, #ARGV, 3 do
  if tonumber(ARGV[i]) ~= next + (i - 13) / 3 then return {'superseded'} end
end
if tonumber(ARGV[3]) ~= next + (#ARGV - 12) / 3 then return {'superseded'} end
for i = 13, #ARGV, 3 do
  redis.call('XADD', KEYS[2], '0-' .. next, 'kind', ARGV[i + 1], 'data', ARGV[i + 2])
  next = next + 1
end
redis.call('XADD', KEYS[2], '0-' .. next, 'kind', ARGV[4], 'data', ARGV[5])
redis.call('HSET', KEYS[1], 'status', ARGV[4], 'runner', '')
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

/// Keep a run's lease. KEYS: job, queue. ARGV: token, entry, consumer.
pub const RENEW: &str = r#"
if redis.call('HGET', KEYS[1], 'runner') ~= ARGV[1] then return {'lost'} end
redis.call('XCLAIM', KEYS[2], 'workers', ARGV[3], 0, ARGV[2], 'JUSTID')
return {'ok'}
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
        }
    }
}
