#!/usr/bin/env python3
"""A held-out gallery of the figures' own cells, labelled by eye blind (issues 11 item 8, 14 item 8).

The first gallery (crates/classify/tests/gallery) was run on while the classifier was built, so it
is no longer a blind test. This one is drawn from the cells the committed quick figures classify —
short records, the sweeps' discard, the sweeps' sensor — and is scored only after its labels are
written down. For each sampled cell it stores the three signals a cell is labelled on: the grains'
force raw, the grains' force through the sweeps' sensor (crates/sweep/src/cell.rs `sensor_lowpass`,
the same biquad, applied over the whole record and cut at the discard, as the sweep does), and the
spring force (not at K_c = inf, where there is no spring).

usage: scripts/cell-gallery.py pack RESULTS OUT [--seeds LO-HI] [--sample-seed S]
                                                  sample cells of RESULTS/fig1..4/cells into OUT
       scripts/cell-gallery.py plot OUT           neutral plots OUT/plots/cNN.png (title = id only)

--seeds LO-HI      the seeds sampled among (default 1-3: the held-out gallery crates/classify/tests/cells);
--sample-seed S    the seed of the sample and of the id shuffle (default 20261215). The calibration
                   gallery crates/classify/tests/simcal is `--seeds 11-13 --sample-seed 20261216` over a
                   folder regenerated with `slipmap figures --fidelity quick --seed-base 10`: other seeds,
                   other cells, so the classifier can be calibrated on it and still scored on the first.

OUT/signals/cNN.csv.gz  `t_s,force_dyn`: the cell's own rows after its discard (no thinning, so the
                        stored series is exactly what the cell's label was computed on)
OUT/manifest.csv        id, figure, K_c (g/s^2 or inf), rate (d/s), seed, signal, cell hash, expected
                        cycle (s), discard (s), samples, the cell's stored label and confidence (the
                        classifier that wrote the cell: engine and classifier versions in the cell JSON)
Ids are a seeded shuffle over all entries, so an id says nothing about cell or signal.
"""
import csv
import gzip
import io
import json
import math
import os
import random
import sys

CELLS_PER_FIGURE = 8      # cells sampled from each figure's ok cells, 32 in all ...
SEEDS = (1, 3)            # ... among seeds 1-3 by default (the adaptive ensemble adds 4-5 to a folder)
SAMPLE_SEED = 20261215    # seed of the cell sample and of the id shuffle, by default
SENSOR_PER_CYCLE = 10.0   # the sweeps' sensor: cutoff = 10 / expected cycle (key.rs SENSOR_BANDWIDTH)


def sensor_lowpass(x, dt_s, cutoff_hz):
    """crates/sweep/src/cell.rs sensor_lowpass, operation for operation (the same bytes): a 2nd-order
    Butterworth low-pass by the bilinear transform, started at rest on the first sample."""
    fs = 1.0 / dt_s
    if not x or not (cutoff_hz > 0.0 and cutoff_hz < 0.5 * fs):
        return list(x)
    k = math.tan(math.pi * cutoff_hz / fs)
    q = math.sqrt(0.5)
    norm = 1.0 / (1.0 + k / q + k * k)
    b0 = k * k * norm
    b1, b2 = 2.0 * b0, b0
    a1 = 2.0 * (k * k - 1.0) * norm
    a2 = (1.0 - k / q + k * k) * norm
    x1 = x2 = y1 = y2 = x[0]
    out = []
    for x0 in x:
        y0 = b0 * x0 + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2
        x2, x1, y2, y1 = x1, x0, y1, y0
        out.append(y0)
    return out


def read_rows(path):
    """The cell CSV's text fields per row (t_s, f_res_dyn, ..., f_spring_dyn at index 3)."""
    with open(path) as f:
        next(f)
        return [line.rstrip("\n").split(",") for line in f if line.strip()]


def fmt_kc(kc):
    """A cell JSON's K_c (g/s^2): a number, or the string "inf" (constant velocity)."""
    return "inf" if kc == "inf" else repr(float(kc))


def pack(results, out, seeds=SEEDS, sample_seed=SAMPLE_SEED):
    rng = random.Random(sample_seed)
    entries = []
    for fig in ("fig1", "fig2", "fig3", "fig4"):
        cells_dir = os.path.join(results, fig, "cells")
        cells = []
        for name in sorted(os.listdir(cells_dir)):
            if not name.endswith(".json"):
                continue
            j = json.load(open(os.path.join(cells_dir, name)))
            if j.get("status") != "ok" or not seeds[0] <= j["seed"] <= seeds[1] or not os.path.exists(os.path.join(cells_dir, j["hash"] + ".csv")):
                continue
            cells.append(j)
        # the newest engine only (a folder may hold cells of an older engine beside the current ones)
        newest = max(c["engine_version"] for c in cells)
        cells = [c for c in cells if c["engine_version"] == newest]
        for j in rng.sample(cells, CELLS_PER_FIGURE):
            rows = read_rows(os.path.join(cells_dir, j["hash"] + ".csv"))
            t_all = [float(r[0]) for r in rows]
            row_dt = (t_all[-1] - t_all[0]) / (len(t_all) - 1)
            cycle = j["key"]["simulation"]["run_length"]["cycle_s"]
            seen = sensor_lowpass([float(r[1]) for r in rows], row_dt, SENSOR_PER_CYCLE / cycle)
            keep = [i for i, t in enumerate(t_all) if t > j["discarded_s"]]
            kc = fmt_kc(j["kc"])
            signals = {"grains": [rows[i][1] for i in keep], "grains-lowpass": [repr(seen[i]) for i in keep]}
            if kc != "inf":
                signals["spring"] = [rows[i][3] for i in keep]
            labels = {"grains": "grains", "grains-lowpass": "lowpass", "spring": "spring"}
            for sig, values in signals.items():
                entries.append(dict(figure=fig, kc_g_s2=kc, rate_d_s=repr(float(j["rate"])), seed=j["seed"],
                                    signal=sig, cell_hash=j["hash"], engine_version=j["engine_version"],
                                    expected_cycle_s=repr(cycle), discard_s=repr(j["discarded_s"]),
                                    samples=len(values), cell_region=j["region_" + labels[sig]],
                                    cell_confidence=f"{j['confidence_' + labels[sig]]:.3f}",
                                    t=[rows[i][0] for i in keep], f=values))
    order = list(range(len(entries)))
    rng.shuffle(order)
    os.makedirs(os.path.join(out, "signals"), exist_ok=True)
    manifest = []
    for n, i in enumerate(order, start=1):
        e = dict(entries[i])
        cid = f"c{n:02d}"
        buf = io.BytesIO()
        # mtime 0 and no file name inside: the same cells give the same bytes
        with gzip.GzipFile(filename="", mode="wb", fileobj=buf, compresslevel=9, mtime=0) as z:
            z.write(("t_s,force_dyn\n" + "".join(f"{t},{f}\n" for t, f in zip(e.pop("t"), e.pop("f")))).encode())
        open(os.path.join(out, "signals", f"{cid}.csv.gz"), "wb").write(buf.getvalue())
        manifest.append(dict(id=cid, **e))
    manifest.sort(key=lambda m: m["id"])
    with open(os.path.join(out, "manifest.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(manifest[0].keys()), lineterminator="\n")
        w.writeheader()
        w.writerows(manifest)
    print(f"{len(manifest)} signals from {4 * CELLS_PER_FIGURE} cells into {out}")


def zoom_period(m):
    """As scripts/gallery.py: the expected cycle, but the grains' force on a spring also carries the
    washboard 2d/V (PHYSICS.md §2.8), so its zoom is on the shorter of the two."""
    cycle, rate = float(m["expected_cycle_s"]), float(m["rate_d_s"])
    return min(cycle, 2.0 / rate) if m["signal"] != "spring" else cycle


def plot(out):
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from gallery import neutral_plot  # the same neutral plot as the first gallery
    os.makedirs(os.path.join(out, "plots"), exist_ok=True)
    for m in csv.DictReader(open(os.path.join(out, "manifest.csv"))):
        with gzip.open(os.path.join(out, "signals", f"{m['id']}.csv.gz"), "rt") as f:
            next(f)
            t, y = zip(*((float(a), float(b)) for a, b in (line.split(",") for line in f)))
        period = zoom_period(m)
        per_cycle = period / ((t[-1] - t[0]) / (len(t) - 1))
        neutral_plot(t, y, m["id"], period, per_cycle, os.path.join(out, "plots", f"{m['id']}.png"))
    print(f"plots in {os.path.join(out, 'plots')}")


if __name__ == "__main__":
    if len(sys.argv) >= 4 and sys.argv[1] == "pack":
        opts, rest = {"--seeds": None, "--sample-seed": None}, sys.argv[4:]
        while rest:
            if rest[0] not in opts or len(rest) < 2:
                sys.exit(f"cell-gallery.py pack: unknown option or missing value at {rest[0]!r} (accepted: --seeds LO-HI, --sample-seed S)")
            opts[rest[0]], rest = rest[1], rest[2:]
        seeds, sample_seed = SEEDS, SAMPLE_SEED
        try:
            if opts["--seeds"] is not None:
                lo, hi = (int(v) for v in opts["--seeds"].split("-"))
                seeds = (lo, hi)
            if opts["--sample-seed"] is not None:
                sample_seed = int(opts["--sample-seed"])
        except ValueError:
            sys.exit(f"cell-gallery.py pack: --seeds wants LO-HI (e.g. 11-13), --sample-seed an integer; got {opts}")
        pack(sys.argv[2], sys.argv[3], seeds, sample_seed)
    elif len(sys.argv) == 3 and sys.argv[1] == "plot":
        plot(sys.argv[2])
    else:
        sys.exit("usage: scripts/cell-gallery.py pack RESULTS OUT | plot OUT")
