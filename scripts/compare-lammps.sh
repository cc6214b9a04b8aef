#!/usr/bin/env bash
# Side-by-side statistics of the LAMMPS twin and `slipmap run --preset anchor` on the same cases
# (dense packing, dt = t_c/50, skin 0.2 d). Compares statistics, not trajectories.
#
# usage: scripts/compare-lammps.sh [OUT_DIR]      (default: target/compare-lammps)
#   SHORT=1   runs a tenth of each case (a smoke test of the script)
#   REUSE=1   keeps LAMMPS and slipmap outputs already in OUT_DIR
#   SEEDS="12345 1 2"  slipmap packing seeds (LAMMPS runs its own seed 12345; the two tools'
#             random streams differ, so each seed is just another packing of the same protocol)
# Needs: lmp (Debian package lammps), cargo.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$top/target/compare-lammps}
mkdir -p "$out"
cargo build --release --quiet --manifest-path "$top/Cargo.toml"
slipmap=$top/target/release/slipmap
dt=9.7073339814023e-05   # t_c/50 of the anchor preset, as shearcell.in computes it
scale=1; [ "${SHORT:-0}" = 1 ] && scale=10

# tag  Kc(0 = constant V)  V(d/s)  T(s)
cases="cv_v2_dense 0 2 120
cv_v50_dense 0 50 60
kc10_v2_dense 10 2 120
kc1_v2_dense 1 2 240"

echo "$cases" | while read -r tag kc vd T; do
  T=$(python3 -c "print($T/$scale)")
  if [ "${REUSE:-0}" != 1 ] || [ ! -s "$out/force_$tag.dat" ]; then
    (cd "$out" && OMP_NUM_THREADS=1 lmp -in "$top/scripts/lammps/shearcell.in" -var Kc "$kc" -var Vd "$vd" \
        -var tshear "$T" -var muprep 0.0 -var tag "$tag" -log "log.$tag" -screen none)
  fi
  kcs=$kc; [ "$kc" = 0 ] && kcs=inf
  for seed in ${SEEDS:-12345 1 2}; do
    dir="$out/slipmap_${tag}_s$seed"
    if [ "${REUSE:-0}" != 1 ] || [ ! -s "$dir/signal.csv" ]; then
      "$slipmap" run --preset anchor --kc "$kcs" --rate "$vd" --duration "$T" --sample-every 50 --seed "$seed" --out "$dir" --quiet
    fi
  done
done

python3 - "$out" "$slipmap" "$dt" "${SEEDS:-12345 1 2}" <<'PY'
import json, subprocess, sys
out, slipmap, dt, seeds = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4].split()
tags = ["cv_v2_dense", "cv_v50_dense", "kc10_v2_dense", "kc1_v2_dense"]
def stats(args):
    return json.loads(subprocess.check_output([slipmap, "stats", "--json", *args]))
keys = [("mean_f_res_dyn", "<F_res> (dyn)", 3), ("std_f_res_dyn", "std F_res (dyn)", 3),
        ("mean_f_y_dyn", "<F_y> (dyn)", 3), ("mu_eff", "mu_eff", 3), ("cover_dy_d", "cover dy (d)", 2),
        ("psd_peak_period_s", "PSD peak period (s)", 3), ("events", "slip events", 0),
        ("median_interval_s", "median interval (s)", 3), ("interval_cv", "interval CV", 2),
        ("median_drop_dyn", "median drop (dyn)", 3)]
def fmt(v, nd):
    return f"{v:.{nd}f}" if isinstance(v, float) else str(v)
print("| case | statistic | LAMMPS (seed 12345) | " + " | ".join(f"slipmap seed {s}" for s in seeds) + " |")
print("|---|---|---|" + "---|" * len(seeds))
for tag in tags:
    a = stats([f"{out}/force_{tag}.dat", "--lammps-dt", dt])
    bs = [stats([f"{out}/slipmap_{tag}_s{s}/signal.csv"]) for s in seeds]
    for k, name, nd in keys:
        print(f"| {tag} | {name} | {fmt(a[k], nd)} | " + " | ".join(fmt(b[k], nd) for b in bs) + " |")
PY
