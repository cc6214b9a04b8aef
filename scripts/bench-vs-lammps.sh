#!/usr/bin/env bash
# Throughput of slipmap against the LAMMPS twin on identical work, measured side by side:
# 800 disks, dense packing, dt = t_c/50, skin 0.2 d, 200,000 shear steps, for three cases, run in
# alternation (LAMMPS, slipmap, LAMMPS, slipmap, ...) on one core each.
#
#   scripts/bench-vs-lammps.sh [OUT_DIR]     PAIRS=3 STEPS=200000 by default
#   SLIPMAP=/path/to/slipmap scripts/bench-vs-lammps.sh   times that binary instead of building this tree
#
# Only the shear phase counts for both: LAMMPS prints the loop time of its shear run; slipmap times
# the shear phase inside the run (run.json: shear_wall_s, after the packing is prepared).
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$top/target/bench-vs-lammps}
pairs=${PAIRS:-3}
steps=${STEPS:-200000}
mkdir -p "$out"
if [ -n "${SLIPMAP:-}" ]; then
  slipmap=$SLIPMAP
else
  cargo build --release --quiet --manifest-path "$top/Cargo.toml"
  slipmap=$top/target/release/slipmap
fi
pin=""
command -v taskset >/dev/null && pin="taskset -c 0"
export OMP_NUM_THREADS=1
: > "$out/timings.tsv"
for p in $(seq 1 "$pairs"); do
  for case in "cv_v2 0 2" "kc10_v2 10 2" "cv_v50 0 50"; do
    set -- $case
    tag=$1 kc=$2 vd=$3
    (cd "$out" && $pin lmp -in "$top/scripts/lammps/shearcell.in" -var Kc "$kc" -var Vd "$vd" -var nshear "$steps" \
        -var nrep 1 -var muprep 0.0 -var tag "bench_$tag" -log "log.$tag.$p" -screen none)
    loop=$(grep -E "^Loop time of .* for $steps steps" "$out/log.$tag.$p" | tail -n 1 | awk '{print $4}')
    echo -e "$tag\tlammps\t$p\t$loop" >> "$out/timings.tsv"
    kcs=$kc; [ "$kc" = 0 ] && kcs=inf
    $pin "$slipmap" run --preset anchor --kc "$kcs" --rate "$vd" --steps "$steps" --sample-every 50 --out "$out/slipmap_$tag.$p" --quiet
    wall=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['shear_wall_s'])" "$out/slipmap_$tag.$p/run.json")
    echo -e "$tag\tslipmap\t$p\t$wall" >> "$out/timings.tsv"
  done
done
python3 - "$out/timings.tsv" "$steps" <<'PY'
import sys, statistics as st
rows = [l.split("\t") for l in open(sys.argv[1]).read().split("\n") if l.strip()]
steps = int(sys.argv[2]); atoms = 800
cases = ["cv_v2", "kc10_v2", "cv_v50"]
names = {"cv_v2": "constant V = 2 d/s", "kc10_v2": "K_c = 10, V = 2 d/s", "cv_v50": "constant V = 50 d/s"}
print(f"| case | LAMMPS particle-steps/s | slipmap particle-steps/s | ratio (median of {len(rows)//6} pairs) |")
print("|---|---|---|---|")
allr = []
for c in cases:
    t = {tool: {int(r[2]): float(r[3]) for r in rows if r[0] == c and r[1] == tool} for tool in ("lammps", "slipmap")}
    ratios = [t["lammps"][p] / t["slipmap"][p] for p in t["lammps"] if p in t["slipmap"]]
    allr += ratios
    lm = st.median(steps * atoms / v for v in t["lammps"].values())
    sm = st.median(steps * atoms / v for v in t["slipmap"].values())
    print(f"| {names[c]} | {lm:.3e} | {sm:.3e} | {st.median(ratios):.2f}x |")
print(f"\nmedian ratio over all pairs: {st.median(allr):.2f}x")
PY
