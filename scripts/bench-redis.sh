#!/usr/bin/env bash
# The Redis store against the memory store, interleaved rounds on loopback (a release build).
# Per round, `uavplan loadgen --mode async` (POST /v1/plans + SSE to the final event) on ex1:
#   memory, 1 replica × 2 workers, concurrency 1 and 2
#   redis,  1 replica × 2 workers, concurrency 1 and 2
#   redis,  2 replicas × 1 worker (clients on replica a; both take from the shared queue), c 2
# The per-job overhead of the store is the difference of the median latencies at concurrency 1.
# Then a 10 000-job soak through Redis (keep-jobs 1000) reporting Redis's memory and key count.
#   scripts/bench-redis.sh [ROUNDS] [SECONDS]     (bounded: ROUNDS × 5 × SECONDS + the soak)
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS=${1:-3}
SECS=${2:-8}
B=./target/release/uavplan
S=scenarios/ex1.json
[ -n "${SKIP_BUILD:-}" ] || cargo build --release --quiet --bin uavplan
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
for r in $(seq "$ROUNDS"); do
  echo "# round $r"
  serve 18191 2; run "memory 1x2" 18191 1; run "memory 1x2" 18191 2; stop
  redis-cli -p "$RPORT" flushall >/dev/null
  serve 18192 2 "$R"; run "redis  1x2" 18192 1; run "redis  1x2" 18192 2; stop
  redis-cli -p "$RPORT" flushall >/dev/null
  serve 18193 1 "$R"; serve 18194 1 "$R"; run "redis  2x1" 18193 2; stop
done
echo "# soak: 10000 jobs through Redis, keep-jobs 1000"
redis-cli -p "$RPORT" flushall >/dev/null
serve 18195 2 "$R"
$B loadgen --url "http://127.0.0.1:18195" --scenario $S --concurrency 4 --requests 10000 --mode async --json \
  | grep -oE '"(solves_per_second|succeeded|failed|other_errors|429)":[0-9.]+' | tr '\n' ' '; echo
echo "redis keys: $(redis-cli -p "$RPORT" dbsize), used_memory: $(redis-cli -p "$RPORT" info memory | grep '^used_memory_human' | cut -d: -f2 | tr -d '\r')"
stop
