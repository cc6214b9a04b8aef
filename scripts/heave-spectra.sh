#!/usr/bin/env bash
# Issue 12 item 6: the 50 d/s spectra of both tools over several packings. For each seed, the LAMMPS
# twin and `slipmap run --preset anchor` at constant 50 d/s for 30 s (first 5 s dropped), and from
# each file: mu_eff, std F_res, the variance of F_res in the 1-5 Hz band (the cover's heave), of the
# cover height there, of F_res in the 48-52 Hz band (the d/V washboard), the share of the 1-5 Hz F_res
# that the cover's height and vertical speed explain (least squares), and the largest periodogram line.
#
# usage: scripts/heave-spectra.sh [OUT_DIR]   (default: target/heave-spectra)
#   SEEDS="1 2 3 12345"   packings (each tool draws its own from the seed; compare statistics)
# Needs: lmp (Debian package lammps), python3 with numpy, cargo. ~8 min per seed on one core.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$top/target/heave-spectra}
mkdir -p "$out"
cargo build --release --quiet --manifest-path "$top/Cargo.toml"
slipmap=$top/target/release/slipmap
seeds=${SEEDS:-1 2 3 12345}
for s in $seeds; do
  [ -s "$out/force_v50_s$s.dat" ] || (cd "$out" && OMP_NUM_THREADS=1 lmp -in "$top/scripts/lammps/shearcell.in" \
      -var Kc 0 -var Vd 50 -var tshear 30 -var muprep 0.0 -var seed "$s" -var tag "v50_s$s" -log "log.v50_s$s" -screen none)
  [ -s "$out/slipmap_s$s/signal.csv" ] || "$slipmap" run --preset anchor --kc inf --rate 50 --duration 30 \
      --sample-every 50 --seed "$s" --out "$out/slipmap_s$s" --quiet
done
python3 - "$out" $seeds <<'PY'
import sys, numpy as np
out, seeds = sys.argv[1], sys.argv[2:]
DT = 9.7073339814023e-05            # t_c/50 of the anchor preset, as shearcell.in computes it
def load(path, lammps):
    if lammps:                      # step <Fx> <Fy> F_spring x_cover y_cover vx_cover x_tether; F_res = -Fx
        a = np.loadtxt(path, comments='#'); t, f, fy, y = a[:, 0] * DT, -a[:, 1], a[:, 2], a[:, 5]
    else:
        a = np.loadtxt(path, delimiter=',', skiprows=1); t, f, fy, y = a[:, 0], a[:, 1], a[:, 2], a[:, 5]
    k = t - t[0] >= 5.0             # the start is dropped
    return t[k], f[k], fy[k], y[k]
def band(x, dt, lo, hi):            # variance of x in [lo, hi] Hz, and x filtered to that band
    X = np.fft.rfft(x - x.mean()); fr = np.fft.rfftfreq(len(x), dt); m = (fr >= lo) & (fr <= hi)
    return 2 * np.sum(np.abs(X[m]) ** 2) / len(x) ** 2, np.fft.irfft(np.where(m, X, 0), len(x)), fr, X
print("| tool | seed | mu_eff | std F_res (dyn) | F_res 1-5 Hz (dyn²) | cover height 1-5 Hz (1e-6 cm²) "
      "| F_res 48-52 Hz (dyn²) | 1-5 Hz F_res explained by the cover | largest line (s) |")
print("|---|---|---|---|---|---|---|---|---|")
for tool, lammps in (("LAMMPS", True), ("slipmap", False)):
    for s in seeds:
        t, f, fy, y = load(f"{out}/force_v50_s{s}.dat" if lammps else f"{out}/slipmap_s{s}/signal.csv", lammps)
        dt = np.median(np.diff(t))
        pf, fb, fr, X = band(f, dt, 1, 5); py, yb, _, _ = band(y, dt, 1, 5); pw = band(f, dt, 48, 52)[0]
        A = np.c_[yb, np.gradient(yb, dt)]; c = np.linalg.lstsq(A, fb, rcond=None)[0]
        r2 = 1 - np.sum((fb - A @ c) ** 2) / np.sum(fb ** 2)
        P = np.abs(X) ** 2; P[0] = 0
        print(f"| {tool} | {s} | {f.mean() / fy.mean():.3f} | {f.std():.3f} | {pf:.4f} | {py * 1e6:.2f} | {pw:.5f} "
              f"| {r2:.2f} | {1 / fr[np.argmax(P)]:.3f} |")
PY
