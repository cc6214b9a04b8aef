#!/usr/bin/env bash
# The simulated gallery of issue 11 item 8: signals of the engine and of its LAMMPS twin, stored for a
# by-eye labeller, with neutral plots. Regenerates everything under crates/classify/tests/gallery/:
#   signals/gNN.csv.gz  two columns `t_s,force_dyn` (s, dyn): the tools' own samples and decimals, the
#                       start the sweeps discard dropped (the ramp plus two relaxation times: plan.rs
#                       run_length), thinned to every k-th row only above 5,000 rows while 40 rows per zoom period
#                       remain, or above 10,000 rows (k in the manifest)
#   manifest.csv        per id: source, exact command, preset, K_c (g/s², inf), rate (d/s), blades,
#                       cohesion, force column, seed, engine version, samples, duration (s), sample interval
#                       (s), thinning k, expected period (s), samples per expected cycle, washboard period
#                       2d/V (s), zoom period (s), samples per zoom period, notes. Rows with an
#                       empty id are runs that failed (guard stop, error): not gallery entries.
#   plots/gNN.png       the whole record and a zoom on its last 10 zoom periods (the expected cycle; for the
#                       grains' force on a spring the shorter of it and the washboard 2d/V); axes "time (s)" and
#                       "force (dyn)", the title is the id only (no parameters: the labels are given blind)
# Ids are assigned in a seeded shuffle of the entries (scripts/gallery.py SHUFFLE_SEED), so an id says
# nothing about the parameters. The case table, durations (10 expected cycles after the discarded start,
# 8 for cycles of 10 s or more, at least 3 s kept) and every rule live in scripts/gallery.py.
#
# usage: scripts/gallery.sh [run|pack|plot|all]        (default: all)
#   SLIPMAP=path   the binary (default target/release/slipmap, built here if missing)
#   WORK=dir       where the runs go (default target/gallery-runs)
#   JOBS=2         runs at a time (each under nice -n 10, one thread)
#   REUSE=1        keep finished runs already in WORK (a complete run.json / a LAMMPS log with DONE)
# Needs: lmp (Debian package lammps), python3 with matplotlib (pip install matplotlib) for the plots.
# Cost: 1,225 s simulated by slipmap and 153 s by LAMMPS: 760 s of CPU measured (2 jobs, on a shared
# 2-core machine: 30 min wall), plus ~1 min for pack and plot.
# Deterministic: the same binary, LAMMPS and inputs give the same bytes of signals/ and manifest.csv
# (gzip written with mtime 0 and no name); the PNGs depend on the matplotlib version.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
export SLIPMAP=${SLIPMAP:-$top/target/release/slipmap}
if [ ! -x "$SLIPMAP" ]; then
  cargo build --release --quiet --manifest-path "$top/Cargo.toml"
fi
command -v "${LMP:-lmp}" >/dev/null || { echo "gallery.sh: lmp not found (apt-get install lammps)" >&2; exit 2; }
python3 -c "import matplotlib" 2>/dev/null || { echo "gallery.sh: python3 needs matplotlib (pip install matplotlib)" >&2; exit 2; }
exec python3 "$top/scripts/gallery.py" "${1:-all}"
