#!/usr/bin/env bash
# Nightly regression sweep: runs sweeps/nightly.toml into results/nightly/<date>/ (reusing the
# packings and cells of earlier nights through a shared cache), then compares with the previous
# night: `slipmap diff` writes report.md and report.json there and exits 3 when a region changed.
#
#   scripts/nightly.sh [RESULTS_DIR]        (default: results/nightly)
#   FIDELITY=full JOBS=8 scripts/nightly.sh
#   SWEEP=path/to/other.toml DATE=2026-12-11 scripts/nightly.sh   (another sweep; a given date)
#
# cron (02:00 every night):
#   0 2 * * * cd /path/to/slipmap && scripts/nightly.sh >> results/nightly/cron.log 2>&1
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
base=${1:-$top/results/nightly}
today=${DATE:-$(date +%Y-%m-%d)}
out=$base/$today
mkdir -p "$base"
cargo build --release --quiet --manifest-path "$top/Cargo.toml"
slipmap=$top/target/release/slipmap
# Cells are content-addressed: start from the previous night's cells so unchanged cells are reused.
prev=$(ls -1d "$base"/20??-??-?? 2>/dev/null | grep -v "/$today\$" | tail -n 1 || true)
if [ -n "$prev" ] && [ ! -d "$out/cells" ]; then
  mkdir -p "$out"
  cp -r "$prev/cells" "$prev/packings" "$prev/sweep.json" "$out/" 2>/dev/null || true
fi
"$slipmap" sweep "${SWEEP:-$top/sweeps/nightly.toml}" --out "$out" --fidelity "${FIDELITY:-quick}" --jobs "${JOBS:-$(nproc)}" --plot
if [ -n "$prev" ]; then
  "$slipmap" diff "$prev" "$out" --out "$out"
else
  echo "first night: nothing to compare with"
fi
