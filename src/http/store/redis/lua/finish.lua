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
redis.call('ZADD', KEYS[5], tonumber(ARGV[9]), ARGV[2] .. '|' .. #KEYS[8] .. '|' .. KEYS[8] .. KEYS[7])
local due = redis.call('ZRANGEBYSCORE', KEYS[5], '-inf', tonumber(ARGV[9]) - keep, 'LIMIT', 0, 100)
local over = redis.call('ZCARD', KEYS[5]) - tonumber(ARGV[10])
if over > #due then due = redis.call('ZRANGE', KEYS[5], 0, math.min(over, 100) - 1) end
redis.call('PUBLISH', 'uavplan:notify', 'e ' .. ARGV[2])
return {'ok', unpack(due)}
