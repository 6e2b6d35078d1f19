#!/usr/bin/env bash
# Parallel efficiency of `herd batch` on this machine (docs/PERFORMANCE.md, "Batch runs").
# For each round, back to back:
#   T1 = the 60-run sweep with -j 1, T2 = the same with -j 2, and, as a control,
#   TS = the two halves (--shard 0/2 and 1/2, -j 1 each) as two independent processes at once.
# T1 / (2·T2) is the batch's efficiency; T1 / (2·TS) is what two fully independent processes
# reach on the same cores, i.e. the machine's ceiling for any 2-way parallel run.
# Usage, from the workspace root: benches/batch_efficiency.sh [ROUNDS]   (default 3)
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
cd "$ROOT"
ROUNDS="${1:-3}"
BATCH=scenarios/batches/bench-60.toml
cargo build --release --quiet
HERD=target/release/herd
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
now() { date +%s.%N; }
echo "round  T1(-j1)  T2(-j2)  efficiency  TS(2 shards)  ceiling   load"
for r in $(seq 1 "$ROUNDS"); do
  rm -rf "$TMP"/*
  a=$(now); "$HERD" batch "$BATCH" -j 1 -o "$TMP/j1" >/dev/null 2>&1
  b=$(now); "$HERD" batch "$BATCH" -j 2 -o "$TMP/j2" >/dev/null 2>&1
  c=$(now)
  "$HERD" batch "$BATCH" -j 1 --shard 0/2 -o "$TMP/s" >/dev/null 2>&1 &
  "$HERD" batch "$BATCH" -j 1 --shard 1/2 -o "$TMP/s" >/dev/null 2>&1
  wait
  d=$(now)
  python3 - "$r" "$a" "$b" "$c" "$d" "$(cut -d' ' -f1 /proc/loadavg)" <<'PY'
import sys
r, a, b, c, d, load = sys.argv[1], *map(float, sys.argv[2:6]), sys.argv[6]
t1, t2, ts = b - a, c - b, d - c
print(f"{r:>5}  {t1:7.2f}  {t2:7.2f}  {100*t1/(2*t2):9.1f}%  {ts:12.2f}  {100*t1/(2*ts):6.1f}%  {load}")
PY
done
