#!/usr/bin/env bash
# The Redis store against the memory store, interleaved rounds on loopback (a release build).
# Per round, `uavplan loadgen --mode async` (POST /v1/plans + SSE to the final event) on ex1:
#   memory, 1 replica × 2 workers, concurrency 1 and C (2 unless set)
#   redis,  1 replica × 2 workers, concurrency 1 and C
#   redis,  2 replicas × 1 worker (clients on replica a; both take from the shared queue), c C
# The per-job overhead of the store is the difference of the median latencies at concurrency 1.
# Then a 10 000-job soak through Redis (keep-jobs 1000) reporting Redis's memory and key count.
# Last, Redis's own cost per ex1 job over COST_JOBS jobs (1 replica × 2 workers, concurrency C):
# CPU (`INFO cpu`; the scripts' share from `INFO commandstats`) and bytes stored (`MEMORY USAGE`
# of a job's hash and event stream, averaged over the jobs kept).
#   scripts/bench-redis.sh [ROUNDS] [SECONDS]     (bounded: ROUNDS × 5 × SECONDS + the soak)
#   C=8 scripts/bench-redis.sh ...   (the higher concurrency, 2 by default; also the cost's)
#   NO_SOAK=1 scripts/bench-redis.sh ...          (the rounds and the cost, no soak)
#   ONLY_COST=1 [B=target/debug/uavplan] scripts/bench-redis.sh   (the cost only)
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS=${1:-3}
SECS=${2:-8}
B=${B:-./target/release/uavplan}
S=scenarios/ex1.json
COST_JOBS=${COST_JOBS:-1000}
C=${C:-2}
[ -n "${SKIP_BUILD:-}" ] || [ -n "${ONLY_COST:-}" ] || cargo build --release --quiet --bin uavplan
RPORT=${RPORT:-18190}
DIR=$(mktemp -d)
redis-server --port "$RPORT" --bind 127.0.0.1 --save "" --appendonly no --dir "$DIR" >/dev/null &
RPID=$!
PIDS=()
trap 'kill "${PIDS[@]}" $RPID 2>/dev/null || true; rm -rf "$DIR"' EXIT
for _ in $(seq 50); do redis-cli -p "$RPORT" ping >/dev/null 2>&1 && break; sleep 0.1; done
serve() { # PORT WORKERS [STORE]
  $B serve --addr "127.0.0.1:$1" --workers "$2" ${3:+--store "$3"} --keep-jobs 1000 \
    >/dev/null 2>&1 &
  PIDS+=($!)
  for _ in $(seq 100); do curl -sf "127.0.0.1:$1/readyz" >/dev/null && break; sleep 0.05; done
}
stop() { kill "${PIDS[@]}" 2>/dev/null || true; wait "${PIDS[@]}" 2>/dev/null || true; PIDS=(); }
field() { grep -o "\"$1\":[0-9.e+-]*" | head -1 | cut -d: -f2; }
run() { # LABEL PORT CONCURRENCY
  local out
  out=$($B loadgen --url "http://127.0.0.1:$2" --scenario $S --concurrency "$3" --duration "$SECS" --mode async --json)
  echo "$1 c=$3: $(echo "$out" | field solves_per_second) jobs/s, p50 $(echo "$out" | field p50) ms, p99 $(echo "$out" | field p99) ms"
}
R=redis://127.0.0.1:$RPORT
redis_cpu() { redis-cli -p "$RPORT" info cpu | tr -d '\r' | grep -E '^used_cpu_(user|sys):' | cut -d: -f2 | paste -sd+ | bc; }
cost() { # Redis CPU and bytes per job
  redis-cli -p "$RPORT" flushall >/dev/null
  serve 18196 2 "$R"
  redis-cli -p "$RPORT" config resetstat >/dev/null
  local cpu0
  cpu0=$(redis_cpu)
  $B loadgen --url "http://127.0.0.1:18196" --scenario $S --concurrency "$C" --requests "$COST_JOBS" \
    --mode async --json | grep -oE '"(succeeded|failed)":[0-9]+' | tr '\n' ' '
  echo "redis CPU (INFO cpu, user + sys): $(echo "($(redis_cpu) - $cpu0) * 1000000 / $COST_JOBS" | bc) us/job"
  # A command a script calls counts in its own line too: the scripts' line holds them.
  local usec
  usec=$(redis-cli -p "$RPORT" info commandstats | tr -d '\r' | grep -E '^cmdstat_evalsha:' \
    | grep -oE 'usec=[0-9]+' | cut -d= -f2)
  echo "redis scripts (INFO commandstats, evalsha): $((usec / COST_JOBS)) us/job"
  redis-cli -p "$RPORT" info commandstats | tr -d '\r' | sort -t= -k3 -n -r | head -12
  local bytes=0 n=0 id
  for id in $(redis-cli -p "$RPORT" --scan --pattern '{uavplan}:job:*' | head -200 | sed 's/.*job://'); do
    bytes=$((bytes + $(redis-cli -p "$RPORT" memory usage "{uavplan}:job:$id" samples 0) \
      + $(redis-cli -p "$RPORT" memory usage "{uavplan}:events:$id" samples 0)))
    n=$((n + 1))
  done
  [ "$n" -gt 0 ] && echo "stored per job: $((bytes / n)) bytes (hash + events, $n jobs)"
  stop
}
if [ -n "${ONLY_COST:-}" ]; then cost; exit 0; fi
for r in $(seq "$ROUNDS"); do
  echo "# round $r"
  serve 18191 2; run "memory 1x2" 18191 1; run "memory 1x2" 18191 "$C"; stop
  redis-cli -p "$RPORT" flushall >/dev/null
  serve 18192 2 "$R"; run "redis  1x2" 18192 1; run "redis  1x2" 18192 "$C"; stop
  redis-cli -p "$RPORT" flushall >/dev/null
  serve 18193 1 "$R"; serve 18194 1 "$R"; run "redis  2x1" 18193 "$C"; stop
done
if [ -z "${NO_SOAK:-}" ]; then
echo "# soak: 10000 jobs through Redis, keep-jobs 1000"
redis-cli -p "$RPORT" flushall >/dev/null
serve 18195 2 "$R"
$B loadgen --url "http://127.0.0.1:18195" --scenario $S --concurrency 4 --requests 10000 --mode async --json \
  | grep -oE '"(solves_per_second|succeeded|failed|other_errors|429)":[0-9.]+' | tr '\n' ' '; echo
echo "redis keys: $(redis-cli -p "$RPORT" dbsize), used_memory: $(redis-cli -p "$RPORT" info memory | grep '^used_memory_human' | cut -d: -f2 | tr -d '\r')"
stop
fi
echo "# Redis cost per job"
cost
