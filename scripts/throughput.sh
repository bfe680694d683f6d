#!/usr/bin/env bash
# Library vs service throughput, interleaved so that both see the same machine (figures on a
# shared VM drift by up to 30 % within minutes; runs made at different times compare badly).
# Each round: the library on one thread and on two (`uavplan bench --sustained`), then the
# service (a release `uavplan serve` on loopback, 2 workers by default) under `uavplan loadgen` at
# concurrency 2, 4 and 16 (sync, /v1/solve) and 16 (async, POST + SSE). Prints one line per
# measurement and, per round, service / (2 × library) — the issue's 90 % criterion — and
# service / (library on 2 threads), what the machine gives two solvers at that moment.
#   scripts/throughput.sh [ROUNDS] [SECONDS] [SCENARIO]
# Bounded: ROUNDS × 6 × SECONDS plus start-up (3 × 6 × 8 s ≈ 2.5 min by default).
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS=${1:-3}
SECS=${2:-8}
SCENARIO=${3:-scenarios/ex1.json}
PORT=${PORT:-18091}
B=./target/release/uavplan
cargo build --release --quiet
$B serve --addr "127.0.0.1:$PORT" >/tmp/uavplan-throughput-server.log 2>&1 &
PID=$!
trap 'kill $PID 2>/dev/null || true' EXIT
for _ in $(seq 50); do curl -sf "127.0.0.1:$PORT/healthz" >/dev/null && break; sleep 0.1; done
field() { grep -o "\"$1\":[0-9.e+-]*" | head -1 | cut -d: -f2; }
# Involuntary context switches of the solver threads so far (a solver preempted by another
# thread: what the service costs the solve beyond its own work).
preempted() {
  local n=0 t
  for t in /proc/$PID/task/*; do
    case "$(cat "$t/comm" 2>/dev/null)" in
      uavplan-worker*) n=$((n + $(awk '/^nonvoluntary_ctxt_switches/ {print $2}' "$t/status"))) ;;
    esac
  done
  echo $n
}
# Warm-up (page cache, allocator, connection pools).
$B loadgen --url "http://127.0.0.1:$PORT" --scenario "$SCENARIO" --concurrency 4 --duration 2 \
  --json >/dev/null 2>&1
RATIOS=$(mktemp)
trap 'kill $PID 2>/dev/null || true; rm -f "$RATIOS"' EXIT
printf '%-6s %-28s %10s %8s %8s %9s %9s %10s\n' round measurement solves/s p50_ms p99_ms 'vs 2×lib' \
  'vs lib×2t' preempt/solve
for r in $(seq "$ROUNDS"); do
  lib=$($B bench --sustained "$SECS" --scenario "$SCENARIO" --json | field solves_per_second)
  printf '%-6s %-28s %10.1f\n' "$r" "library, 1 thread" "$lib"
  lib2=$($B bench --sustained "$SECS" --scenario "$SCENARIO" --threads 2 --json | field solves_per_second)
  printf '%-6s %-28s %10.1f %8s %8s %9s\n' "$r" "library, 2 threads" "$lib2" "" "" \
    "$(awk -v s="$lib2" -v l="$lib" 'BEGIN { printf "%.1f %%", 100 * s / (2 * l) }')"
  for spec in "sync 2" "sync 4" "sync 16" "async 16"; do
    set -- $spec
    c0=$(preempted)
    out=$($B loadgen --url "http://127.0.0.1:$PORT" --scenario "$SCENARIO" --mode "$1" \
      --concurrency "$2" --duration "$SECS" --json 2>/dev/null)
    c1=$(preempted)
    sps=$(echo "$out" | field solves_per_second)
    n=$(echo "$out" | field succeeded)
    p50=$(echo "$out" | field p50)
    p99=$(echo "$out" | field p99)
    ratio=$(awk -v s="$sps" -v l="$lib" 'BEGIN { printf "%.1f %%", 100 * s / (2 * l) }')
    ratio2=$(awk -v s="$sps" -v l="$lib2" 'BEGIN { printf "%.1f %%", 100 * s / l }')
    echo "$1 $2 ${ratio% %} ${ratio2% %}" >>"$RATIOS"
    printf '%-6s %-28s %10.1f %8.1f %8.1f %9s %9s %10.2f\n' "$r" "service, $1, concurrency $2" \
      "$sps" "$p50" "$p99" "$ratio" "$ratio2" "$(awk -v a="$c0" -v b="$c1" -v n="$n" 'BEGIN { print (b - a) / (n > 0 ? n : 1) }')"
  done
done
echo
echo "median over the rounds (range), service / (2 × library on 1 thread) and service / (library"
echo "on 2 threads), both from the same round:"
med() { sort -g | awk '{ v[NR] = $1 } END {
  printf "%5.1f %% (%.1f–%.1f)", (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2, v[1], v[NR] }'; }
for spec in "sync 2" "sync 4" "sync 16" "async 16"; do
  set -- $spec
  a=$(awk -v m="$1" -v c="$2" '$1 == m && $2 == c { print $3 }' "$RATIOS" | med)
  b=$(awk -v m="$1" -v c="$2" '$1 == m && $2 == c { print $4 }' "$RATIOS" | med)
  printf '  %-5s concurrency %-3s  vs 2×lib %s   vs lib×2t %s\n' "$1" "$2" "$a" "$b"
done
