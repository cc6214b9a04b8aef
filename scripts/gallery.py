#!/usr/bin/env python3
"""The simulated gallery of issue 11 item 8: run the cases, store each signal, write the manifest
and neutral plots. Called by scripts/gallery.sh (read its header for usage); this file holds the
case table and every rule, each with its reason.

Stages (each can be rerun alone: `run`, `pack`, `plot`, or `all`):
  run   slipmap and LAMMPS runs into WORK (packings first, then the shear runs, longest first,
        JOBS at a time, each under `nice -n 10` and /usr/bin/time for its CPU time)
  pack  signals/gNN.csv.gz (t_s,force_dyn: the tools' own decimals, start discarded, thinned
        only above MAX_SAMPLES) and manifest.csv; ids are a seeded shuffle of the entries
  plot  plots/gNN.png: whole record and a zoom on the last ZOOM_CYCLES expected cycles; the
        title is the id and nothing else (the plots are for labelling by eye, blind)
"""
import csv
import gzip
import io
import json
import math
import os
import random
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GALLERY = os.path.join(TOP, "crates", "classify", "tests", "gallery")
WORK = os.environ.get("WORK", os.path.join(TOP, "target", "gallery-runs"))
SLIPMAP = os.environ.get("SLIPMAP", os.path.join(TOP, "target", "release", "slipmap"))
LMP = os.environ.get("LMP", "lmp")
JOBS = int(os.environ.get("JOBS", "2"))
REUSE = os.environ.get("REUSE", "0") == "1"

D_CM = 0.02             # cm, disk diameter (both presets)
COVER_MASS_G = 0.552    # g, whole cover (both presets)
CYCLE_DROP_DYN = 0.4    # dyn, the stick-slip drop the sweeps' run-length rule assumes (plan.rs, PHYSICS.md §5)
LAMMPS_DT_S = 9.7073339814023e-05  # s, t_c/50 of shearcell.in (= the anchor preset's dt), as compare-lammps.sh
CYCLES = 10             # expected cycles kept after the discarded start ...
CYCLES_SLOW = 8         # ... 8 when one cycle lasts SLOW_CYCLE_S or more (CPU budget on a shared machine)
SLOW_CYCLE_S = 10.0
MIN_KEPT_S = 3.0        # s kept at least: at 20-200 d/s ten washboard cycles are 0.1-1 s only
MAX_SAMPLES = 5000      # rows per stored signal; beyond, every k-th row (k recorded) to keep the folder small, ...
MIN_PER_ZOOM = 40       # ... but never fewer than this many rows per zoom period (the fast washboard stays visible) ...
HARD_MAX_SAMPLES = 10000  # ... unless the signal would keep more rows than this (K_c springs at 200 d/s)
ZOOM_CYCLES = 10        # cycles of the zoom period (see zoom_period) in the plots' zoom panel
SHUFFLE_SEED = 20261215 # seed of the id shuffle: the id says nothing about the parameters
MARKER_BELOW = 25       # samples per expected cycle under which the zoom marks every sample

# slipmap cases: (preset, K_c in g/s^2 or "inf", rate in d/s, blades, cohesion, seed)
SLIPMAP_CASES = [
    ("paper", "inf", 0.2, False, False, 1), ("paper", "inf", 0.5, False, False, 1),
    ("paper", "inf", 2, False, False, 1), ("paper", "inf", 20, False, False, 1),
    ("paper", "inf", 200, False, False, 1),
    ("paper", 10, 0.2, False, False, 1), ("paper", 10, 2, False, False, 1),
    ("paper", 10, 20, False, False, 1), ("paper", 10, 200, False, False, 1),
    ("paper", 1, 0.5, False, False, 1),
    ("paper", 1, 2, False, False, 1), ("paper", 1, 20, False, False, 1),
    ("paper", 1, 200, False, False, 1),
    # blades (figure 3's cell)
    ("paper", "inf", 1, True, False, 1), ("paper", "inf", 50, True, False, 1),
    ("paper", 10, 5, True, False, 1), ("paper", 1, 10, True, False, 1),
    # cohesion (figure 2's cell)
    ("paper", "inf", 5, False, True, 1), ("paper", "inf", 20, False, True, 1),
    ("paper", 10, 1, False, True, 1), ("paper", 1, 5, False, True, 1),
    # blades and cohesion (figure 4's cell; the quick figure's guard stops begin at 10-20 d/s)
    ("paper", "inf", 0.5, True, True, 1), ("paper", "inf", 10, True, True, 1),
    ("paper", 10, 2, True, True, 1),
    # the LAMMPS twin's preset and packing seed
    ("anchor", "inf", 2, False, False, 12345), ("anchor", 10, 2, False, False, 12345),
    ("anchor", 1, 20, False, False, 12345),
]
# LAMMPS cases through scripts/lammps/shearcell.in (dense packing, muprep 0, its seed 12345):
# (K_c in g/s^2, 0 = constant V as the input file has it; rate in d/s)
LAMMPS_CASES = [(0, 2), (0, 10), (0, 50), (10, 0.5), (10, 2), (10, 20), (1, 20)]


def fmt(x):
    """Shortest decimal of a number for a command line (12.0 -> 12)."""
    return repr(int(x)) if float(x).is_integer() else repr(x)


def zoom_period(column, cycle, rate):
    """The period the plots' zoom panel shows ZOOM_CYCLES of: the expected cycle, except that the
    grains' force on a spring also carries the washboard 2d/V of the grains under the cover (PHYSICS.md
    §2.8), so its zoom is on the shorter of the two (for the spring force and at K_c = inf, the cycle)."""
    return min(cycle, 2.0 / rate) if column == "f_res_dyn" else cycle


def run_length(kc, rate, ramped):
    """The sweeps' rule (crates/sweep/src/sweep_plan.rs run_length), with the gallery's cycle counts.

    Expected cycle: the washboard 2d/V at K_c = inf; max(dF/(K_c V), 2 pi sqrt(M_c/K_c)) on a spring.
    The drive ramps over min(T_spring, 10 s) (min(2d/V, 2 s) at inf) where the preset ramps (paper;
    anchor and LAMMPS start impulsively); the ramp plus two relaxation times are discarded.
    Returns (duration, ramp, discard, cycle), seconds; duration rounded up to 0.1 s.
    """
    v = rate * D_CM
    if kc == "inf":
        cycle = 2 * D_CM / v
        ramp, relax = min(cycle, 2.0), cycle
    else:
        t_spring = 2 * math.pi * math.sqrt(COVER_MASS_G / kc)
        cycle = max(CYCLE_DROP_DYN / (kc * v), t_spring)
        ramp, relax = min(t_spring, 10.0), t_spring
    ramp = float(f"{ramp:.4g}") if ramped else 0.0
    discard = ramp + 2 * relax
    n = CYCLES_SLOW if cycle >= SLOW_CYCLE_S else CYCLES
    duration = math.ceil((discard + max(n * cycle, MIN_KEPT_S)) * 10 - 1e-9) / 10
    return duration, ramp, discard, cycle


def lammps_nave(rate):
    """Rows every min(50, 10 per d/V) steps: slipmap's own output rule (engine plan.rs sample_every)."""
    return max(1, min(50, math.floor(D_CM / (rate * D_CM) / 10 / LAMMPS_DT_S)))


def slipmap_tag(c):
    preset, kc, rate, blades, coh, seed = c
    return f"sm_{preset}_kc{kc}_v{fmt(rate)}{'_blades' if blades else ''}{'_coh' if coh else ''}_s{seed}"


def lammps_tag(c):
    kc, rate = c
    return f"lmp_kc{'inf' if kc == 0 else kc}_v{fmt(rate)}"


def slipmap_command(c, steps0=False):
    preset, kc, rate, blades, coh, seed = c
    duration, ramp, _, _ = run_length(kc, rate, preset == "paper")
    cmd = ["slipmap", "run", "--preset", preset, "--kc", str(kc), "--rate", fmt(rate)]
    if ramp > 0:
        cmd += ["--ramp", fmt(ramp)]
    cmd += ["--steps", "0"] if steps0 else ["--duration", fmt(duration)]
    cmd += (["--blades"] if blades else []) + (["--cohesion"] if coh else []) + ["--seed", str(seed)]
    return cmd


def lammps_command(c):
    kc, rate = c
    duration, _, _, _ = run_length("inf" if kc == 0 else kc, rate, False)
    return ["lmp", "-in", "scripts/lammps/shearcell.in", "-var", "Kc", str(kc), "-var", "Vd", fmt(rate),
            "-var", "tshear", fmt(duration), "-var", "muprep", "0.0", "-var", "nave", str(lammps_nave(rate)),
            "-var", "tag", lammps_tag(c), "-log", "log.lammps", "-screen", "none"]


def timed(cmd, cwd, cpu_file):
    """Run cmd under nice and /usr/bin/time (user and system CPU seconds into cpu_file)."""
    full = ["nice", "-n", "10", "/usr/bin/time", "-f", "%U %S", "-o", cpu_file] + cmd
    env = dict(os.environ, OMP_NUM_THREADS="1", RAYON_NUM_THREADS="1")
    return subprocess.run(full, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def slipmap_done(d):
    try:
        return json.load(open(os.path.join(d, "run.json")))["status"] in ("complete", "failed")
    except (OSError, ValueError, KeyError):
        return False


def run_slipmap(c, steps0=False):
    tag = slipmap_tag(c)
    d = os.path.join(WORK, "prep_" + tag if steps0 else tag)
    if not steps0 and REUSE and slipmap_done(d):
        return tag, "reused"
    os.makedirs(d, exist_ok=True)
    cmd = [SLIPMAP] + slipmap_command(c, steps0)[1:] + ["--packing-cache", os.path.join(WORK, "packings"),
                                                       "--out", d, "--quiet"]
    r = timed(cmd, d, os.path.join(d, "cpu.txt"))
    open(os.path.join(d, "stderr.txt"), "w").write(r.stderr)
    return tag, f"exit {r.returncode}"


def lammps_done(d):
    try:
        return "DONE:" in open(os.path.join(d, "log.lammps")).read()
    except OSError:
        return False


def run_lammps(c):
    tag = lammps_tag(c)
    d = os.path.join(WORK, tag)
    if REUSE and lammps_done(d):
        return tag, "reused"
    os.makedirs(d, exist_ok=True)
    cmd = [LMP] + lammps_command(c)[1:]
    cmd[cmd.index("scripts/lammps/shearcell.in")] = os.path.join(TOP, "scripts", "lammps", "shearcell.in")
    r = timed(cmd, d, os.path.join(d, "cpu.txt"))
    open(os.path.join(d, "stderr.txt"), "w").write(r.stderr)
    return tag, f"exit {r.returncode}"


def stage_run():
    os.makedirs(WORK, exist_ok=True)
    # Packings first, one per (preset, blades, cohesion, seed): the shear runs then all read them from
    # the cache, so no two runs prepare the same packing and every run starts from the same bytes.
    groups = {}
    for c in SLIPMAP_CASES:
        groups.setdefault((c[0], c[3], c[4], c[5]), c)
    with ThreadPoolExecutor(JOBS) as pool:
        for tag, st in pool.map(lambda c: run_slipmap(c, steps0=True), groups.values()):
            print(f"packing {tag}: {st}", flush=True)
    # Longest first (simulated seconds, x1.6 for LAMMPS whose steps cost more), so two lanes end together.
    jobs = [(run_length(c[1], c[2], c[0] == "paper")[0], run_slipmap, c) for c in SLIPMAP_CASES]
    jobs += [(1.6 * run_length("inf" if c[0] == 0 else c[0], c[1], False)[0], run_lammps, c) for c in LAMMPS_CASES]
    jobs.sort(key=lambda j: -j[0])
    with ThreadPoolExecutor(JOBS) as pool:
        for tag, st in pool.map(lambda j: j[1](j[2]), jobs):
            print(f"{tag}: {st}", flush=True)
    print(f"CPU time of the runs: {cpu_total():.0f} s (user + system, all runs in {WORK})")


def cpu_total():
    tot = 0.0
    for name in os.listdir(WORK):
        p = os.path.join(WORK, name, "cpu.txt")
        if os.path.exists(p):
            for line in open(p):
                parts = line.split()
                if len(parts) == 2:
                    try:
                        tot += float(parts[0]) + float(parts[1])
                    except ValueError:
                        pass
    return tot


def entries():
    """Every gallery entry (a run and a force column) and every failed run, in case-table order."""
    out, failed = [], []
    for c in SLIPMAP_CASES:
        preset, kc, rate, blades, coh, seed = c
        tag = slipmap_tag(c)
        d = os.path.join(WORK, tag)
        duration, ramp, discard, cycle = run_length(kc, rate, preset == "paper")
        base = dict(source="slipmap", command=" ".join(slipmap_command(c)), preset=preset, kc=str(kc),
                    rate=fmt(rate), blades=str(blades).lower(), cohesion=str(coh).lower(), seed=seed,
                    sim_s=duration, discard=discard, cycle=cycle, dir=d, tag=tag)
        rec = json.load(open(os.path.join(d, "run.json")))
        if rec["status"] != "complete" or not os.path.exists(os.path.join(d, "signal.csv")):
            failed.append(dict(base, engine=rec["engine_version"],
                               notes=f"not an entry: run {rec['status']}: {rec.get('error')}"))
            continue
        base["engine"] = rec["engine_version"]
        cols = ["f_res_dyn"] + ([] if kc == "inf" else ["f_spring_dyn"])
        out += [dict(base, column=col) for col in cols]
    for c in LAMMPS_CASES:
        kc, rate = c
        tag = lammps_tag(c)
        d = os.path.join(WORK, tag)
        kcs = "inf" if kc == 0 else kc
        duration, _, discard, cycle = run_length(kcs, rate, False)
        log = open(os.path.join(d, "log.lammps")).read() if os.path.exists(os.path.join(d, "log.lammps")) else ""
        version = log.splitlines()[0].strip() if log else "LAMMPS (unknown)"
        base = dict(source="lammps", command=" ".join(lammps_command(c)), preset="shearcell.in (anchor twin)",
                    kc=str(kcs), rate=fmt(rate), blades="false", cohesion="false", seed=12345, sim_s=duration,
                    discard=discard, cycle=cycle, dir=d, tag=tag, engine=version)
        if "DONE:" not in log:
            failed.append(dict(base, notes="not an entry: LAMMPS did not reach DONE (see its log)"))
            continue
        # f_res = -<Fx of the grains on the cover> (column 2), as `slipmap stats --lammps-dt` reads it;
        # F_spring (column 4) only on a spring.
        cols = ["f_res_dyn"] + ([] if kc == 0 else ["f_spring_dyn"])
        out += [dict(base, column=col) for col in cols]
    return out, failed


def read_rows(e):
    """(t token, force token) pairs of one entry, in the tools' own decimals, start discarded."""
    rows = []
    if e["source"] == "slipmap":
        with open(os.path.join(e["dir"], "signal.csv")) as f:
            head = f.readline().strip().split(",")
            j = head.index(e["column"])
            for line in f:
                v = line.strip().split(",")
                if len(v) == len(head) and float(v[0]) > e["discard"]:
                    rows.append((v[0], v[j]))
    else:
        with open(os.path.join(e["dir"], f"force_{e['tag']}.dat")) as f:
            for line in f:
                v = line.split()
                if not v or v[0].startswith("#") or len(v) < 8:
                    continue
                t = int(v[0]) * LAMMPS_DT_S
                if t > e["discard"]:
                    # -Fx: the grains' force as slipmap signs it; F_spring as written
                    rows.append((repr(t), repr(-float(v[1])) if e["column"] == "f_res_dyn" else v[3]))
    return rows


def stage_pack():
    es, failed = entries()
    order = list(range(len(es)))
    random.Random(SHUFFLE_SEED).shuffle(order)
    os.makedirs(os.path.join(GALLERY, "signals"), exist_ok=True)
    manifest = []
    for n, i in enumerate(order, start=1):
        e = es[i]
        gid = f"g{n:02d}"
        rows = read_rows(e)
        zoom = zoom_period(e["column"], e["cycle"], float(e["rate"]))
        dt0 = (float(rows[-1][0]) - float(rows[0][0])) / (len(rows) - 1)
        k = max(1, min(math.ceil(len(rows) / MAX_SAMPLES), math.floor(zoom / dt0 / MIN_PER_ZOOM)),
                math.ceil(len(rows) / HARD_MAX_SAMPLES))
        rows = rows[::k]
        buf = io.BytesIO()
        # mtime 0 and no file name inside: the same signal gives the same bytes
        with gzip.GzipFile(filename="", mode="wb", fileobj=buf, compresslevel=9, mtime=0) as z:
            z.write(("t_s,force_dyn\n" + "".join(f"{t},{f}\n" for t, f in rows)).encode())
        open(os.path.join(GALLERY, "signals", f"{gid}.csv.gz"), "wb").write(buf.getvalue())
        t0, t1 = float(rows[0][0]), float(rows[-1][0])
        dt = (t1 - t0) / (len(rows) - 1)
        notes = [f"first {e['discard']:.4g} s of {fmt(e['sim_s'])} s discarded (ramp + 2 relaxation times)"]
        if k > 1:
            notes.append(f"thinned: every k-th sample kept, k = {k} (tool's sample interval {dt0:.6g} s)")
        manifest.append(dict(id=gid, source=e["source"], command=e["command"], preset=e["preset"],
                             kc_g_s2=e["kc"], rate_d_s=e["rate"], blades=e["blades"], cohesion=e["cohesion"],
                             force_column=e["column"], seed=e["seed"], engine_version=e["engine"],
                             samples=len(rows), duration_s=f"{t1 - t0:.6g}", sample_interval_s=f"{dt:.6g}",
                             thin_k=k, expected_period_s=f"{e['cycle']:.6g}",
                             samples_per_expected_cycle=f"{e['cycle'] / dt:.4g}", washboard_period_s=f"{2 / float(e['rate']):.6g}",
                             zoom_period_s=f"{zoom:.6g}", samples_per_zoom_period=f"{zoom / dt:.4g}",
                             notes="; ".join(notes)))
    manifest.sort(key=lambda m: m["id"])
    for e in failed:
        manifest.append(dict(id="", source=e["source"], command=e["command"], preset=e["preset"], kc_g_s2=e["kc"],
                             rate_d_s=e["rate"], blades=e["blades"], cohesion=e["cohesion"], force_column="",
                             seed=e["seed"], engine_version=e["engine"], samples=0, duration_s="",
                             sample_interval_s="", thin_k="", expected_period_s=f"{e['cycle']:.6g}",
                             samples_per_expected_cycle="", washboard_period_s=f"{2 / float(e['rate']):.6g}",
                             zoom_period_s="", samples_per_zoom_period="", notes=e["notes"]))
    with open(os.path.join(GALLERY, "manifest.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(manifest[0].keys()), lineterminator="\n")
        w.writeheader()
        w.writerows(manifest)
    print(f"{len(es)} entries ({sum(e['source'] == 'slipmap' for e in es)} slipmap, "
          f"{sum(e['source'] == 'lammps' for e in es)} LAMMPS), {len(failed)} failed runs")


def neutral_plot(t, y, title, period, per_cycle, path):
    """The labeller's plot of one signal: the whole record and a zoom on its last ZOOM_CYCLES periods,
    axes "time (s)" and "force (dyn)", the title alone naming it (the labels are given blind); every
    sample marked where a cycle holds fewer than MARKER_BELOW of them."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image
    lo = max(t[0], t[-1] - ZOOM_CYCLES * period)
    i0 = next(i for i, x in enumerate(t) if x >= lo)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(11, 6.5), dpi=100)
    whole_marks = len(t) < 1500 and per_cycle < MARKER_BELOW
    a1.plot(t, y, lw=0.5, color="k", marker="." if whole_marks else None, ms=2)
    a2.plot(t[i0:], y[i0:], lw=0.7, color="k", marker="." if per_cycle < MARKER_BELOW else None, ms=3)
    for a in (a1, a2):
        a.set_xlabel("time (s)")
        a.set_ylabel("force (dyn)")
        a.margins(x=0.01)
    a1.set_title(title)
    fig.tight_layout()
    png = io.BytesIO()
    fig.savefig(png, format="png")
    plt.close(fig)
    # black lines on white: 16 grey levels keep the anti-aliasing and make the file 4x smaller
    Image.open(png).convert("L").quantize(16).save(path, optimize=True)


def stage_plot():
    os.makedirs(os.path.join(GALLERY, "plots"), exist_ok=True)
    for m in csv.DictReader(open(os.path.join(GALLERY, "manifest.csv"))):
        if not m["id"]:
            continue
        with gzip.open(os.path.join(GALLERY, "signals", f"{m['id']}.csv.gz"), "rt") as f:
            next(f)
            t, y = zip(*((float(a), float(b)) for a, b in (line.split(",") for line in f)))
        neutral_plot(t, y, m["id"], float(m["zoom_period_s"]), float(m["samples_per_zoom_period"]),
                     os.path.join(GALLERY, "plots", f"{m['id']}.png"))
    print(f"plots in {os.path.join(GALLERY, 'plots')}")


if __name__ == "__main__":
    stage = sys.argv[1] if len(sys.argv) > 1 else "all"
    if stage not in ("run", "pack", "plot", "all"):
        sys.exit(f"stage {stage!r}: expected run, pack, plot or all")
    if stage in ("run", "all"):
        stage_run()
    if stage in ("pack", "all"):
        stage_pack()
    if stage in ("plot", "all"):
        stage_plot()
