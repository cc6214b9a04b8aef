#!/usr/bin/env bash
# What `slipmap run --profile` costs: N alternating pairs (plain, profiled) of the same 20,000-step
# `paper` run from one cached packing; prints each pair's shear_wall_s (s) and the ratio, then the
# median ratio. Usage: scripts/profile-overhead.sh [BINARY] [N]   (default target/debug/slipmap, 7)
set -euo pipefail
bin=${1:-target/debug/slipmap}
n=${2:-7}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin" run --preset paper --steps 0 --packing-cache "$work/cache" --out "$work/warm" --quiet
wall() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['shear_wall_s'])" "$1/run.json"; }
for _ in $(seq "$n"); do
  "$bin" run --preset paper --steps 20000 --packing-cache "$work/cache" --out "$work/plain" --quiet
  "$bin" run --preset paper --steps 20000 --packing-cache "$work/cache" --out "$work/profiled" --quiet --profile
  a=$(wall "$work/plain"); b=$(wall "$work/profiled")
  python3 -c "import sys; a, b = map(float, sys.argv[1:]); print(f'{a:.3f} {b:.3f} {b / a:.3f}')" "$a" "$b"
done | tee "$work/pairs"
sort -n -k3 "$work/pairs" | awk '{r[NR] = $3} END {print "median profiled/plain:", r[int((NR + 1) / 2)]}'
