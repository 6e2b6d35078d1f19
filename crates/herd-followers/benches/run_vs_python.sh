#!/usr/bin/env bash
# Runs the Python baseline and the Rust benchmark back to back (same machine state) and
# prints medians and the two target ratios. Usage, from the workspace root:
#   crates/herd-followers/benches/run_vs_python.sh            # all sizes
#   HERD_BENCH_SIZES=1000,10000 crates/herd-followers/benches/run_vs_python.sh
# Needs the venv: python3 -m venv /work/bench-venv && /work/bench-venv/bin/pip install numpy scipy shapely
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../../.." && pwd)"
PY="${BENCH_PYTHON:-/work/bench-venv/bin/python}"
BASELINE="${BENCH_BASELINE:-/work/shared/bench/py_coverage_step.py}"
OUT="$ROOT/target/herd-followers-bench"
mkdir -p "$OUT"
cd "$ROOT"
: > "$OUT/python.txt"
for n in 1000 10000 100000; do
  "$PY" "$BASELINE" --n "$n" --variant geos | tee -a "$OUT/python.txt"
done
"$PY" "$BASELINE" --n 10000 --variant gauss7 | tee -a "$OUT/python.txt"
cargo bench -p herd-followers --bench coverage_step 2>&1 | tee "$OUT/cargo.txt" | grep -E "^n[0-9]+/|time:"
"$PY" - "$ROOT/target/criterion" "$OUT/python.txt" <<'PYEOF'
import json, os, re, sys
crit, pyfile = sys.argv[1], sys.argv[2]
med = {}
for group in sorted(os.listdir(crit)):
    if not re.fullmatch(r"n\d+", group):
        continue
    gdir = os.path.join(crit, group)
    for fn in os.listdir(gdir):
        p = os.path.join(gdir, fn, group[1:], "new", "estimates.json")
        if os.path.exists(p):
            med[(fn, int(group[1:]))] = json.load(open(p))["median"]["point_estimate"] / 1e6
py = {}
for line in open(pyfile):
    kv = dict(x.split("=", 1) for x in line.split())
    py[(kv["variant"], int(kv["n"]))] = float(kv["median_ms"])
print("\nmedians (ms):")
for (fn, n), v in sorted(med.items(), key=lambda t: (t[0][1], t[0][0])):
    print(f"  {fn:24s} N={n:6d} {v:10.3f}")
for (var, n), v in sorted(py.items()):
    print(f"  python {var:17s} N={n:6d} {v:10.3f}")
print("\ntargets:")
for n in (10000, 100000):
    s, d = med.get(("step_tvd_d1_uniform", n)), med.get(("delaunay_bulk_load", n))
    if s and d:
        print(f"  N={n}: full tvd-d1 step / Delaunay bulk load = {s / d:.2f}  (target <= 2.5)")
s, p = med.get(("step_tvd_d1_uniform", 10000)), py.get(("geos", 10000))
if s and p:
    print(f"  N=10000: python geos / rust full step = {p / s:.1f}x  (target >= 50)")
s, p = med.get(("step_tvd_d1_gaussian", 10000)), py.get(("gauss7", 10000))
if s and p:
    print(f"  N=10000: python gauss7 / rust gaussian step = {p / s:.1f}x  (info)")
PYEOF
