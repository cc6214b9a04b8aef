//! Sweeps as their users rely on them: byte-identical diagrams whatever --jobs or the shard split,
//! kill -9 then rerun equals never interrupted, bad sweep files refused before any cell runs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn slipmap(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_slipmap")).args(args).output().expect("the binary runs")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slipmap-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A tiny sweep: 60 grains, short runs; 2 K_c × 3 rates = 6 cells.
fn tiny(dir: &Path, name: &str) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(
        &p,
        format!(
            r#"name = "{name}"
title = "tiny test sweep"
[scene]
preset = "paper"
[scene.cell]
mobile_disks = 60
disks_per_row = 10
[scene.packing]
settle_s = 0.3
relax_s = 0.05
cover_settle_s = 0.1
[grid]
kc_g_s2 = [10.0, "inf"]
rate_d_s = [5.0, 20.0, 50.0]
[fidelity.quick]
dt_fraction = 50.0
cycles = 4.0
min_duration_s = 0.6
max_duration_s = 1.2
seeds = 1
early_stop = true
"#
        ),
    )
    .unwrap();
    p
}

fn run_sweep(sweep: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    slipmap(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Adaptive ensembles: 2 seeds per cell, up to 4 while undecided.
const ENSEMBLE: [&str; 4] = ["--seeds", "2", "--max-seeds", "4"];

#[test]
fn diagram_bytes_do_not_depend_on_jobs_or_shards() {
    let dir = tmp("jobs");
    let sweep = tiny(&dir, "tiny");
    let one = dir.join("one");
    let two = dir.join("two");
    let o = run_sweep(&sweep, &one, &[&ENSEMBLE[..], &["--jobs", "1"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run_sweep(&sweep, &two, &[&ENSEMBLE[..], &["--jobs", "2"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let a = std::fs::read(one.join("diagram.json")).unwrap();
    assert_eq!(a, std::fs::read(two.join("diagram.json")).unwrap());
    let d: serde_json::Value = serde_json::from_slice(&a).unwrap();
    let cells = d["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 6);
    assert!(cells.iter().any(|c| c["kc"] == "inf"));
    let mut grown = 0;
    for c in cells {
        let r = c["region"].as_str().unwrap();
        assert!(["I", "II", "III", "IV", "V", "steady", "undetermined", "mixed"].contains(&r));
        assert!(c["agreement"].is_number() && c["region_spring"].is_string() && c["region_grains"].is_string());
        // Seeds 1, 2, … in order; more than 2 only when the first two disagreed or 2 of 2 did
        // not decide (they never do at z = 1.645), never more than 4.
        let seeds: Vec<u64> = c["seeds"].as_array().unwrap().iter().map(|s| s["seed"].as_u64().unwrap()).collect();
        assert_eq!(seeds, (1..=seeds.len() as u64).collect::<Vec<_>>());
        assert!((3..=4).contains(&seeds.len()), "{c}");
        assert_eq!(c["seeds_run"].as_u64().unwrap() as usize, seeds.len());
        let labels: Vec<&str> = c["seeds"].as_array().unwrap().iter().map(|s| s["region"].as_str().unwrap()).collect();
        // 4 seeds exactly when the first 3 were not unanimous (2 of 3 does not decide).
        assert_eq!(seeds.len() == 4, !(labels[0] == labels[1] && labels[1] == labels[2]), "{c}");
        grown += usize::from(seeds.len() == 4);
    }
    eprintln!("{grown} of 6 cells grew to 4 seeds");
    // Three shards, merged: the same bytes.
    let mut shard_dirs = Vec::new();
    for k in 0..3 {
        let s = dir.join(format!("shard{k}"));
        let o = run_sweep(&sweep, &s, &[&ENSEMBLE[..], &["--shard", &format!("{k}/3"), "--jobs", "1"]].concat());
        assert!(o.status.success(), "{}", stderr(&o));
        shard_dirs.push(s.display().to_string());
    }
    let merged = dir.join("merged");
    let mut args = vec!["merge", "--out", merged.to_str().unwrap(), "--sweep", sweep.to_str().unwrap()];
    args.extend(ENSEMBLE);
    args.extend(shard_dirs.iter().map(String::as_str));
    let o = slipmap(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(a, std::fs::read(merged.join("diagram.json")).unwrap());
    // Without --sweep: the cell list recorded by the shards.
    let merged2 = dir.join("merged2");
    let mut args = vec!["merge", "--out", merged2.to_str().unwrap()];
    args.extend(shard_dirs.iter().map(String::as_str));
    let o = slipmap(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(a, std::fs::read(merged2.join("diagram.json")).unwrap());
    // A missing shard is an error, not a partial diagram.
    let merged3 = dir.join("merged3");
    let o = slipmap(&["merge", "--out", merged3.to_str().unwrap(), &shard_dirs[0], &shard_dirs[1]]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("missing from the shards"), "{}", stderr(&o));
    // A rerun skips every finished cell and changes nothing.
    let t = Instant::now();
    let o = run_sweep(&sweep, &two, &[&ENSEMBLE[..], &["--jobs", "2"]].concat());
    assert!(o.status.success());
    assert!(t.elapsed() < Duration::from_secs(10));
    assert_eq!(a, std::fs::read(two.join("diagram.json")).unwrap());
}

#[test]
fn kill_9_at_any_moment_then_rerun_equals_an_uninterrupted_run() {
    let dir = tmp("kill");
    let sweep = tiny(&dir, "tiny");
    let clean = dir.join("clean");
    assert!(run_sweep(&sweep, &clean, &["--jobs", "2"]).status.success());
    let want = std::fs::read(clean.join("diagram.json")).unwrap();
    // Kill at several moments: during packing, mid-cells, late.
    for (round, delay_ms) in [150u64, 700, 1500].into_iter().enumerate() {
        let out = dir.join(format!("killed{round}"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_slipmap"))
            .args(["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet", "--jobs", "2"])
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        let _ = child.kill(); // SIGKILL
        let _ = child.wait();
        // Plant a corrupt cell too: it must be detected and recomputed.
        if round == 1 {
            std::fs::create_dir_all(out.join("cells")).unwrap();
            let d: serde_json::Value = serde_json::from_slice(&want).unwrap();
            let h = d["cells"][0]["seeds"][0]["hash"].as_str().unwrap();
            std::fs::write(out.join("cells").join(format!("{h}.json")), b"{\"hash\": \"trunc").unwrap();
        }
        let o = run_sweep(&sweep, &out, &["--jobs", "2"]);
        assert!(o.status.success(), "round {round}: {}", stderr(&o));
        assert_eq!(want, std::fs::read(out.join("diagram.json")).unwrap(), "round {round}");
    }
}

#[test]
fn bad_sweeps_are_refused_before_any_cell_runs() {
    let dir = tmp("bad");
    let good = std::fs::read_to_string(tiny(&dir, "tiny")).unwrap();
    let cases: Vec<(&str, String, Vec<&str>, &str)> = vec![
        ("unknown", format!("colour = 1\n{good}"), vec![], "unknown field `colour`"),
        ("empty", good.replace("rate_d_s = [5.0, 20.0, 50.0]", "rate_d_s = []"), vec![], "grid.rate_d_s is empty"),
        ("negative", good.replace("rate_d_s = [5.0, 20.0, 50.0]", "rate_d_s = [5.0, -2.0]"), vec![], "grid.rate_d_s = -2"),
        ("kc0", good.replace("kc_g_s2 = [10.0, \"inf\"]", "kc_g_s2 = [0.0]"), vec![], "grid.kc_g_s2 = 0"),
        ("scene", good.replace("mobile_disks = 60", "mobile_disks = 60\nfoo = 2"), vec![], "unknown field `cell.foo`"),
        ("shard", good.clone(), vec!["--shard", "3/2"], "0 <= K < N"),
        ("fid", good.clone(), vec!["--fidelity", "slow"], "fidelity `slow` is not defined"),
    ];
    for (name, text, extra, needle) in cases {
        let p = dir.join(format!("{name}.toml"));
        std::fs::write(&p, text).unwrap();
        let out = dir.join(format!("out-{name}"));
        let o = run_sweep(&p, &out, &extra);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{name}: expected {needle:?} in {}", stderr(&o));
        assert!(!out.join("cells").exists() || std::fs::read_dir(out.join("cells")).unwrap().count() == 0, "{name}: a cell ran");
    }
    // A folder holding another sweep's cells.
    let other = tiny(&dir, "other");
    let out = dir.join("shared-out");
    assert!(run_sweep(&tiny(&dir, "tiny"), &out, &["--rates", "50"]).status.success());
    let o = run_sweep(&other, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("holds the cells of sweep"), "{}", stderr(&o));
}

#[test]
fn diff_reports_changed_regions_and_exits_3() {
    let dir = tmp("diff");
    let sweep = tiny(&dir, "tiny");
    let a = dir.join("a");
    assert!(run_sweep(&sweep, &a, &["--rates", "50"]).status.success());
    let o = slipmap(&["diff", a.to_str().unwrap(), a.to_str().unwrap(), "--out", dir.join("r0").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Change one region by hand in a copy.
    let b = dir.join("b");
    std::fs::create_dir_all(&b).unwrap();
    let mut d: serde_json::Value = serde_json::from_slice(&std::fs::read(a.join("diagram.json")).unwrap()).unwrap();
    let old = d["cells"][0]["region"].as_str().unwrap().to_string();
    d["cells"][0]["region"] = serde_json::json!(if old == "V" { "II" } else { "V" });
    d["cells"][0]["region_grains"] = d["cells"][0]["region"].clone();
    // …and its first seed stopped by the guard: the report says so beside the changed cell.
    d["cells"][0]["seeds"][0]["status"] = serde_json::json!("failed");
    std::fs::write(b.join("diagram.json"), serde_json::to_vec(&d).unwrap()).unwrap();
    let r = dir.join("r1");
    let o = slipmap(&["diff", a.to_str().unwrap(), b.to_str().unwrap(), "--out", r.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(3));
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(r.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["changed"].as_array().unwrap().len(), 1);
    assert_eq!((report["changed"][0]["old_stopped"].as_u64(), report["changed"][0]["new_stopped"].as_u64()), (Some(0), Some(1)));
    assert!(std::fs::read_to_string(r.join("report.md")).unwrap().contains(", 1 stopped by the guard) |"));
    assert_eq!((report["compared"].as_u64(), report["agree"].as_u64()), (Some(2), Some(1)));
    assert!(std::fs::read_to_string(r.join("report.md")).unwrap().contains("1 cell(s) changed region"));
    assert!(std::fs::read_to_string(r.join("report.md")).unwrap().contains("majorities agree in 1 of 2 cells (50 %"));
    // Each signal's majorities are compared too: only the grains' one was changed.
    let by = &report["by_signal"];
    assert_eq!((by["grains"]["agree"].as_u64(), by["grains-lowpass"]["agree"].as_u64(), by["spring"]["agree"].as_u64()), (Some(1), Some(2), Some(2)));
    assert!(by["grains"]["either_decisive"].as_u64().unwrap() >= 1, "the changed cell says V or II: {by}");

    // Disjoint seed sets: seeds 1…3 against 11…13, on the same grid.
    let s1 = dir.join("s1");
    let s2 = dir.join("s2");
    assert!(run_sweep(&sweep, &s1, &["--rates", "50", "--seeds", "3"]).status.success());
    assert!(run_sweep(&sweep, &s2, &["--rates", "50", "--seeds", "3", "--seed-base", "10"]).status.success());
    let d2: serde_json::Value = serde_json::from_slice(&std::fs::read(s2.join("diagram.json")).unwrap()).unwrap();
    let seeds: Vec<u64> = d2["cells"][0]["seeds"].as_array().unwrap().iter().map(|s| s["seed"].as_u64().unwrap()).collect();
    assert_eq!(seeds, vec![11, 12, 13]);
    let r = dir.join("r2");
    let o = slipmap(&["diff", s1.to_str().unwrap(), s2.to_str().unwrap(), "--out", r.to_str().unwrap()]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(r.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["seeds_disjoint"], true);
    let (agree, changed) = (report["agree"].as_u64().unwrap(), report["changed"].as_array().unwrap().len() as u64);
    assert_eq!(agree + changed, 2);
    assert_eq!(o.status.code() == Some(3), changed > 0);
    // Another grid: refused, naming the points only one of them has.
    let g = dir.join("g");
    assert!(run_sweep(&sweep, &g, &["--rates", "20"]).status.success());
    let o = slipmap(&["diff", a.to_str().unwrap(), g.to_str().unwrap(), "--out", dir.join("r3").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("different grids") && stderr(&o).contains("K_c 10 / 50 d/s") && stderr(&o).contains("K_c inf / 20 d/s"), "{}", stderr(&o));
}

#[test]
fn plot_draws_png_and_svg() {
    let dir = tmp("plot");
    let sweep = tiny(&dir, "tiny");
    let a = dir.join("a");
    assert!(run_sweep(&sweep, &a, &["--rates", "50"]).status.success());
    let o = slipmap(&["plot", a.to_str().unwrap(), "--overlay", "0.407"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::metadata(a.join("tiny.png")).unwrap().len() > 5000);
    let svg = std::fs::read_to_string(a.join("tiny.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("∞"));
    // The same cells under the sensor's view of the grains' force: another file, its own title.
    let o = slipmap(&["plot", a.to_str().unwrap(), "--signal", "grains-lowpass"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(a.join("tiny-grains-lowpass.svg")).unwrap().contains("through the sensor"));
    let o = slipmap(&["plot", a.to_str().unwrap(), "--signal", "cover"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("expected grains, grains-lowpass or spring"), "{}", stderr(&o));
}

#[test]
fn a_folder_in_use_refuses_a_second_run_naming_the_pid_and_the_first_completes_untouched() {
    let dir = tmp("lock");
    let sweep = tiny(&dir, "locked");
    let out = dir.join("out");
    let o_str = out.to_str().unwrap();
    // Two seeds (12 cells) on one job: long enough for the second run to meet the first.
    let mut first = Command::new(env!("CARGO_BIN_EXE_slipmap"))
        .args(["sweep", sweep.to_str().unwrap(), "--out", o_str, "--quiet", "--jobs", "1", "--seeds", "2"])
        .spawn()
        .unwrap();
    let pid = first.id().to_string();
    let lock = out.join(".slipmap.lock");
    let t = Instant::now();
    while !std::fs::read_to_string(&lock).is_ok_and(|s| s.starts_with(&format!("{pid}\n"))) {
        assert!(t.elapsed() < Duration::from_secs(60), "the first sweep never locked {}", out.display());
        std::thread::sleep(Duration::from_millis(20));
    }
    let second: Vec<Vec<&str>> = vec![
        vec!["sweep", sweep.to_str().unwrap(), "--out", o_str, "--quiet", "--seeds", "2"],
        vec!["merge", "--out", o_str, o_str],
        vec!["run", "--out", o_str, "--steps", "0"],
    ];
    for args in second {
        let o = slipmap(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(&format!("--out {o_str} is in use")) && e.contains(&format!("pid {pid}")), "{args:?}: {e}");
    }
    assert!(first.try_wait().unwrap().is_none(), "the first sweep ended before the second met it: the test proves nothing");
    assert!(first.wait().unwrap().success());
    assert_eq!(std::fs::read_to_string(&lock).unwrap(), "", "a released lock is emptied");

    // The same sweep alone, into a folder with a stale lock (its pid is a process that is gone):
    // taken over with a note, and the same diagram, byte for byte.
    let alone = dir.join("alone");
    std::fs::create_dir_all(&alone).unwrap();
    let mut gone = Command::new("true").spawn().unwrap();
    let gone_pid = gone.id();
    gone.wait().unwrap();
    std::fs::write(alone.join(".slipmap.lock"), format!("{gone_pid}\nslipmap sweep nightly\n")).unwrap();
    let o = slipmap(&["sweep", sweep.to_str().unwrap(), "--out", alone.to_str().unwrap(), "--seeds", "2", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("taking over a stale lock left by process {gone_pid}")), "{}", stderr(&o));
    assert_eq!(std::fs::read(out.join("diagram.json")).unwrap(), std::fs::read(alone.join("diagram.json")).unwrap());
}

#[test]
fn relabel_rewrites_the_same_diagram_with_the_same_classifier_and_refuses_a_non_sweep_folder() {
    let dir = tmp("relabel");
    let sweep = tiny(&dir, "tiny");
    let a = dir.join("a");
    assert!(run_sweep(&sweep, &a, &["--rates", "50"]).status.success());
    let before = std::fs::read(a.join("diagram.json")).unwrap();
    let d: serde_json::Value = serde_json::from_slice(&before).unwrap();
    assert!(d["classifier"]["version"].is_string() && d["classifier"]["thresholds_digest"].is_string());
    let o = slipmap(&["relabel", a.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("relabelled 2 cell(s)"), "{}", stderr(&o));
    assert_eq!(std::fs::read(a.join("diagram.json")).unwrap(), before);
    let o = slipmap(&["relabel", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no plan.json"), "{}", stderr(&o));
}

#[test]
fn refinement_is_deterministic_and_adds_cells_only_between_differing_neighbours() {
    let dir = tmp("refine");
    let sweep = tiny(&dir, "tiny");
    let (one, two) = (dir.join("one"), dir.join("two"));
    for (out, jobs) in [(&one, "1"), (&two, "2")] {
        let o = run_sweep(&sweep, out, &["--rates", "5,50", "--refine", "2", "--jobs", jobs]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let a = std::fs::read(one.join("diagram.json")).unwrap();
    assert_eq!(a, std::fs::read(two.join("diagram.json")).unwrap());
    let d: serde_json::Value = serde_json::from_slice(&a).unwrap();
    let cells = d["cells"].as_array().unwrap();
    for kc in [serde_json::json!(10.0), serde_json::json!("inf")] {
        let row: Vec<&serde_json::Value> = cells.iter().filter(|c| c["kc"] == kc).collect();
        let grid: Vec<&&serde_json::Value> = row.iter().filter(|c| c["refined"] != true).collect();
        assert_eq!(grid.len(), 2, "{row:?}");
        let refined = row.len() - 2;
        // Round 1 adds √(5·50) = 15.8 only where the two grid cells differ; round 2 at most two more.
        if grid[0]["region"] == grid[1]["region"] {
            assert_eq!(refined, 0, "{row:?}");
        } else {
            assert!(row.iter().any(|c| c["rate"] == 15.8 && c["refined"] == true), "{row:?}");
            assert!(refined <= 3);
        }
        // Rates ascend along the row (canonical order).
        let rates: Vec<f64> = row.iter().map(|c| c["rate"].as_f64().unwrap()).collect();
        assert!(rates.windows(2).all(|w| w[0] < w[1]), "{rates:?}");
    }
    // Refinement needs every cell's majority: refused with --shard.
    let o = run_sweep(&sweep, &dir.join("shard"), &["--refine", "1", "--shard", "0/2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--refine 1 with --shard"), "{}", stderr(&o));
}

/// A sweep logged to a file (stderr not a terminal, as under nohup, cron or Slurm) says how far it
/// is in plain lines; `--quiet` says nothing; a rerun with nothing to run announces no round.
#[test]
fn a_log_gets_progress_lines_and_quiet_gets_none() {
    let dir = tmp("log");
    let sweep = tiny(&dir, "tiny");
    let out = dir.join("out");
    let o = slipmap(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("tiny: 6 of 6 seed cells to run in this round (0 already stored)"), "{e}");
    assert!(e.contains("tiny: 6/6 seed cells of the round, 0 running, "), "{e}");
    assert!(e.contains(" so far, ETA 0s"), "{e}");
    let again = slipmap(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(again.status.success(), "{}", stderr(&again));
    assert!(!stderr(&again).contains("cells to run"), "{}", stderr(&again));
    let quiet = run_sweep(&sweep, &dir.join("quiet"), &["--jobs", "2"]);
    assert!(quiet.status.success(), "{}", stderr(&quiet));
    assert!(!stderr(&quiet).contains("cells"), "{}", stderr(&quiet));
}

#[test]
fn dry_run_prints_the_adaptive_seeds_worst_case() {
    let dir = tmp("dry");
    let sweep = tiny(&dir, "tiny");
    let out = dir.join("out");
    let o = run_sweep(&sweep, &out, &["--dry-run", "--seeds", "2", "--max-seeds", "4"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(text.contains("6 points × 2 seed(s) (seeds 1…2, up to 4 while undecided)"), "{text}");
    // 12 cell lines, then the total: the worst case (4 seeds a cell) is twice the first seeds'.
    let number_before = |needle: &str| -> f64 {
        let i = text.find(needle).unwrap_or_else(|| panic!("{needle:?} in {text}"));
        text[..i].split_whitespace().last().unwrap().parse().unwrap()
    };
    let first = number_before("core-seconds for the first seeds");
    let worst = number_before("core-seconds (");
    assert!(first > 0.0 && (worst - 2.0 * first).abs() <= 1.5, "first {first}, worst {worst}");
    assert!(!out.exists(), "a dry run writes nothing");
}
