//! The `slipmap` binary as a user meets it: outputs, exit codes and error messages.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn slipmap(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_slipmap")).args(args).output().expect("the binary runs")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slipmap-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small, quick scene file.
fn small_scene(dir: &Path) -> PathBuf {
    let p = dir.join("small.toml");
    std::fs::write(
        &p,
        "preset = \"anchor\"\n[cell]\nmobile_disks = 60\ndisks_per_row = 10\n\
         [packing]\nsettle_s = 0.3\nrelax_s = 0.05\ncover_settle_s = 0.1\n[run]\nduration_s = 0.2\n",
    )
    .unwrap();
    p
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn run_writes_the_signal_with_its_exact_header_and_a_run_record() {
    let dir = tmp("run");
    let scene = small_scene(&dir);
    let out = dir.join("out");
    let o = slipmap(&["run", "--scene", scene.to_str().unwrap(), "--kc", "10", "--rate", "5", "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("signal.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), "t_s,f_res_dyn,f_y_dyn,f_spring_dyn,x_cover_cm,y_cover_cm,vx_cover_cm_s");
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert!(rows.len() > 20);
    assert!(rows.iter().all(|r| r.len() == 7 && r.iter().all(|v| v.is_finite())));
    // t_s counts from the start of shearing, one row per output interval.
    let dt = rows[1][0] - rows[0][0];
    assert!((rows[0][0] - dt).abs() < 1e-12);
    let record: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(record["status"], "complete");
    for key in ["scene", "preflight", "engine_version", "seed", "shear_steps", "shear_wall_s", "steps_per_s", "max_overlap_shear_d"] {
        assert!(!record[key].is_null(), "run.json lacks {key}");
    }
    assert_eq!(record["scene"]["drive"]["kc_g_s2"], 10.0);
    assert!(!out.join("signal.csv.partial").exists());

    // Same scene and seed: the same bytes.
    let out2 = dir.join("out2");
    let o = slipmap(&["run", "--scene", scene.to_str().unwrap(), "--kc", "10", "--rate", "5", "--out", out2.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success());
    assert_eq!(std::fs::read(out.join("signal.csv")).unwrap(), std::fs::read(out2.join("signal.csv")).unwrap());
}

#[test]
fn threads_change_no_byte_of_the_signal_and_zero_threads_is_refused() {
    let dir = tmp("threads");
    let scene = small_scene(&dir);
    let run = |threads: &str| {
        let out = dir.join(format!("t{threads}"));
        let o = slipmap(&["run", "--scene", scene.to_str().unwrap(), "--kc", "10", "--rate", "5", "--threads", threads, "--out", out.to_str().unwrap(), "--quiet"]);
        (o, out)
    };
    let (o, one) = run("1");
    assert!(o.status.success(), "{}", stderr(&o));
    let (o, two) = run("2");
    assert!(o.status.success(), "{}", stderr(&o));
    let signal = |d: &Path| std::fs::read(d.join("signal.csv")).unwrap();
    assert!(signal(&one).len() > 1000);
    assert!(signal(&one) == signal(&two), "--threads 2 changed the signal");
    let record: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(two.join("run.json")).unwrap()).unwrap();
    assert_eq!(record["threads"], 2);
    let (o, _) = run("0");
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--threads 0") && stderr(&o).contains(">= 1"), "{}", stderr(&o));
}

#[test]
fn steps_zero_prepares_and_stops_and_the_packing_cache_is_reused() {
    let dir = tmp("steps0");
    let scene = small_scene(&dir);
    let out = dir.join("out");
    let cache = dir.join("cache");
    let args = |o: &Path| {
        vec![
            "run".to_string(), "--scene".into(), scene.display().to_string(), "--steps".into(), "0".into(),
            "--packing-cache".into(), cache.display().to_string(), "--out".into(), o.display().to_string(), "--quiet".into(),
        ]
    };
    let a: Vec<String> = args(&out);
    let o = slipmap(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(out.join("signal.csv")).unwrap().lines().count(), 1);
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 1);
    let o = slipmap(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success());
    let record: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(record["packing_from_cache"], true);
}

#[test]
fn paper_literal_is_refused_by_the_preflight_with_exit_code_2() {
    let t = std::time::Instant::now();
    let o = slipmap(&["run", "--preset", "paper-literal", "--out", tmp("literal").join("o").to_str().unwrap()]);
    assert!(t.elapsed().as_secs_f64() < 1.0);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("d/4") && e.contains("3.07 d") && e.contains("fix:"), "{e}");
    let o = slipmap(&["preflight", "--preset", "paper-literal", "--json"]);
    assert_eq!(o.status.code(), Some(2));
    let pf: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(pf["overlap_hexagonal_d"].as_f64().unwrap() > 3.0);
    assert!(!pf["refusal"].is_null());
}

#[test]
fn bad_input_gets_a_clear_error_and_exit_code_2() {
    let dir = tmp("bad");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[contact]\nfrction = 0.5\n").unwrap();
    let out = dir.join("o");
    let o_str = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["run", "--scene", bad.to_str().unwrap(), "--out", o_str], vec!["bad.toml", "contact.frction", "friction"]),
        (vec!["run", "--scene", "/nonexistent/x.toml", "--out", o_str], vec!["/nonexistent/x.toml"]),
        (vec!["run", "--kc", "0", "--out", o_str], vec!["drive.kc_g_s2", "> 0"]),
        (vec!["run", "--kc", "soft", "--out", o_str], vec!["--kc soft"]),
        (vec!["run", "--rate", "-1", "--out", o_str], vec!["--rate -1:", "drive.rate_d_s", "-1"]),
        (vec!["run", "--duration", "-3", "--out", o_str], vec!["--duration -3:", "run.duration_s"]),
        // Counts of workers must be >= 1 (0 would run nothing, or write --cpus-per-task=0).
        (vec!["sweep", "fig1", "--jobs", "0", "--out", o_str], vec!["--jobs", ">= 1"]),
        (vec!["figures", "--jobs", "0", "--out", o_str], vec!["--jobs", ">= 1"]),
        (vec!["slurm", "fig1", "--cpus", "0", "--dry-run", "--out", o_str], vec!["--cpus", ">= 1"]),
        (vec!["slurm", "fig1", "--tasks", "0", "--dry-run", "--out", o_str], vec!["--tasks", ">= 1"]),
        (vec!["sweep", "nosuch", "--out", o_str], vec!["nosuch", "built-in: fig1, fig2, fig3, fig4, nightly"]),
        (vec!["export-lammps", "--preset", "paper", "--out", o_str], vec!["no counterpart in the LAMMPS twin", "--preset anchor"]),
        // K_c = 1e300 makes dt 1e-152 s: the step count is refused with its cost, not wrapped.
        (vec!["preflight", "--kc", "1e300"], vec!["2.142e152 shear steps", "years", "lower drive.kc_g_s2"]),
        (vec!["run", "--set", "contact.friction=-0.2", "--out", o_str], vec!["contact.friction", ">= 0"]),
        (vec!["run", "--set", "cell.disk_mass_g=nan", "--out", o_str], vec!["cell.disk_mass_g", "NaN"]),
        (vec!["run", "--set", "nope.x=1", "--out", o_str], vec!["unknown field `nope`"]),
        (vec!["run", "--packing", "tight", "--out", o_str], vec!["protocol", "tight"]),
        (vec!["run", "--preset", "papr", "--out", o_str], vec!["papr", "paper-literal"]),
        // The studies refuse settings they cannot calibrate or score with, before running anything.
        (vec!["stopping", "--seeds", "1", "--out", o_str], vec!["--seeds ≥ 2", "got 1 seeds"]),
        (vec!["stopping", "--min-duration", "30", "--max-duration", "10", "--out", o_str], vec!["--min-duration ≤ --max-duration", "30…10 s"]),
        (vec!["accuracy", "--duration", "0", "--out", o_str], vec!["--duration must be > 0 s"]),
    ];
    for (args, needles) in cases {
        let o = slipmap(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        for n in needles {
            assert!(e.contains(n), "{args:?}: expected {n:?} in {e}");
        }
        assert!(!e.contains("panicked"), "{args:?}: {e}");
    }
}

#[test]
fn export_lammps_writes_the_twin_with_the_scene_numbers() {
    let dir = tmp("export");
    let f = dir.join("cell.in");
    let o = slipmap(&["export-lammps", "--preset", "anchor", "--kc", "10", "--rate", "2", "--duration", "30", "--out", f.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&f).unwrap();
    for line in ["variable Kc      index 10", "variable Vd      index 2", "variable tshear  index 30", "variable muprep  index 0", "variable e       index 0.7"] {
        assert!(text.lines().any(|l| l.starts_with(line)), "missing {line:?}");
    }
    let o = slipmap(&["export-lammps", "--preset", "paper", "--out", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn classify_prints_a_summary_a_documented_json_and_a_plot() {
    let dir = tmp("classify");
    let csv = dir.join("saw.csv");
    // A periodic sawtooth in our own signal.csv layout: region V.
    let mut text = String::from("t_s,f_res_dyn,f_y_dyn,f_spring_dyn,x_cover_cm,y_cover_cm,vx_cover_cm_s\n");
    for k in 0..4000 {
        let u = (k as f64 * 0.01) % 1.0;
        let f = if u < 0.9 { u / 0.9 } else { (1.0 - u) / 0.1 };
        text += &format!("{},{},0.55,{},0,0,0\n", k as f64 * 0.01, f, 0.5 * f);
    }
    std::fs::write(&csv, text).unwrap();
    let o = slipmap(&["classify", csv.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("region V"), "{out}");
    // The period in the unit the time column `t_s` names.
    assert!(out.contains(" s by autocorrelation") && !out.contains("(time unit)"), "{out}");
    let png = dir.join("saw.png");
    let o = slipmap(&["classify", csv.to_str().unwrap(), "--json", "--plot", png.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["region"], "V");
    for key in ["confidence", "time", "shape", "curvature", "events", "cycles", "periods", "input"] {
        assert!(!v[key].is_null(), "json lacks {key}");
    }
    assert_eq!(v["schema"], "slipmap-classify/2");
    assert_eq!(v["period_method"], "autocorrelation");
    for feature in ["autocorrelation", "interval_cv", "shape_spread", "curved_fraction", "bend_consistency", "fluctuation", "slip_to_noise"] {
        assert!(v[feature]["threshold"].is_number(), "{feature} lacks its threshold");
        assert!(v[feature]["value"].is_number() || v[feature]["value"].is_null());
    }
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    // The spring force column, by name.
    let o = slipmap(&["classify", csv.to_str().unwrap(), "--force-col", "f_spring_dyn", "--json"]);
    assert!(o.status.success());
    let o = slipmap(&["classify", csv.to_str().unwrap(), "--force-col", "nope"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("`nope` does not exist"), "{}", stderr(&o));
    let empty = dir.join("empty.csv");
    std::fs::write(&empty, "").unwrap();
    let o = slipmap(&["classify", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("empty.csv"));
}

#[test]
fn a_bad_output_place_is_bad_input_and_is_found_before_anything_runs() {
    let dir = tmp("badout");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    for (out, needle) in [(file.clone(), "is a file"), (PathBuf::from("/proc/slipmap-no/x"), "/proc/slipmap-no/x")] {
        let t = std::time::Instant::now();
        let o = slipmap(&["run", "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("--out") && stderr(&o).contains(needle), "{}", stderr(&o));
        // The paper preset takes minutes to prepare: refusing in well under that means it was checked first.
        assert!(t.elapsed().as_secs_f64() < 5.0);
    }
}

#[test]
fn preflight_counts_honestly_and_warns_above_a_day() {
    let o = slipmap(&["preflight", "--kc", "1e300"]);
    assert_eq!(o.status.code(), Some(2));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(!text.contains("18446744073709551615"), "{text}");
    assert!(text.contains("more than 2^53"), "{text}");
    // 1e6 s of shear of the paper cell: accepted, with a warning naming its cost.
    let o = slipmap(&["preflight", "--duration", "1e6"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning: this plan is estimated at") && stderr(&o).contains("days"), "{}", stderr(&o));
    let o = slipmap(&["preflight"]);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    // A rate of 0 is a relaxation run (the spring's far end at rest): accepted by `run`.
    assert_eq!(slipmap(&["preflight", "--rate", "0"]).status.code(), Some(0));
}

#[test]
fn help_shows_defaults_an_example_and_the_exit_codes() {
    for cmd in ["run", "classify", "sweep", "merge", "plot", "figures", "diff", "slurm", "preflight", "preset", "export-lammps", "stats", "accuracy", "stopping"] {
        let o = slipmap(&[cmd, "--help"]);
        assert!(o.status.success());
        let h = String::from_utf8_lossy(&o.stdout);
        assert!(h.contains("Example:\n  slipmap "), "{cmd}: {h}");
        assert!(h.contains("Exit codes: 0 success; 1 a run failed while stepping"), "{cmd}: {h}");
    }
    let h = String::from_utf8_lossy(&slipmap(&["run", "--help"]).stdout).into_owned();
    for default in ["paper: 10]", "paper: 2]", "paper: 20]", "paper: 12345]", "paper: dense]", "[default: paper]"] {
        assert!(h.contains(default), "run --help lacks {default:?}: {h}");
    }
    // Every built-in preset is named where the flag is described.
    let preset_help = h.split("--preset").nth(1).unwrap_or("").split("--scene").next().unwrap_or("");
    for name in slipmap_engine::scene::preset_names() {
        assert!(preset_help.contains(name), "run --help's --preset lacks {name:?}: {preset_help}");
    }
    let h = String::from_utf8_lossy(&slipmap(&["figures", "--help"]).stdout).into_owned();
    assert!(h.contains("Cells run in parallel (threads), >= 1") && h.contains("No progress bars and no summary line"), "{h}");
    let h = String::from_utf8_lossy(&slipmap(&["stopping", "--help"]).stdout).into_owned();
    assert!(h.contains("Upper bound on the long runs' simulated shear time (s)"), "{h}");
}

#[test]
fn figures_refuses_an_unknown_preset_before_running_anything() {
    let dir = tmp("figures-preset");
    let out = dir.join("out");
    let o = slipmap(&["figures", "--preset", "paper-bnd", "--out", out.to_str().unwrap(), "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("--preset paper-bnd") && e.contains("paper-bond"), "{e}");
    assert!(!out.join("fig1").join("cells").exists(), "a cell ran before the preset was checked");
}

#[test]
fn preset_prints_the_commented_reference() {
    let o = slipmap(&["preset", "paper"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for line in ["kc_g_s2 = 10.0              # g/s^2; cover spring stiffness K_c", "seed = 12345                # integer;", "duration_s = 20.0           # s of shearing"] {
        assert!(text.contains(line), "missing {line:?} in {text}");
    }
    assert_eq!(slipmap(&["preset", "nope"]).status.code(), Some(2));
}

#[test]
fn a_rerun_removes_the_previous_runs_products_and_records_its_provenance() {
    let dir = tmp("rerun");
    let scene = small_scene(&dir);
    let out = dir.join("out");
    let s = scene.to_str().unwrap();
    let o_str = out.to_str().unwrap();
    let o = slipmap(&["run", "--scene", s, "--out", o_str, "--quiet", "--snapshot", "--dump-every", "1000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("snapshot.png").exists() && out.join("frames.xyz").exists());
    let frames = std::fs::read_to_string(out.join("frames.xyz")).unwrap();
    assert!(frames.lines().nth(1).unwrap().contains(":force:R:3:torque:R:1:contacts:I:1:id:I:1"), "{frames:.300}");
    // Every row has the 15 columns the header names (species, 3 pos, 3 velo, radius, omega, 3 force, torque, contacts, id).
    assert!(frames.lines().skip(2).take(20).all(|l| l.split(' ').count() == 15), "{frames:.600}");
    let o = slipmap(&["run", "--scene", s, "--out", o_str, "--steps", "0"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("removed the previous run's") && stderr(&o).contains("snapshot.png"), "{}", stderr(&o));
    assert!(!out.join("snapshot.png").exists() && !out.join("frames.xyz").exists());
    let record: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let p = &record["provenance"];
    assert_eq!(p["command_line"][1], "run");
    assert_eq!(p["command_line"].as_array().unwrap().last().unwrap(), "0");
    let t = p["started_utc"].as_str().unwrap();
    assert!(t.len() == 20 && t.ends_with('Z') && &t[4..5] == "-" && &t[10..11] == "T", "{t}");
    assert_eq!(p["slipmap_version"], env!("CARGO_PKG_VERSION"));
    assert!(p["cpu"].as_str().is_some_and(|c| !c.is_empty()) && p["logical_cpus"].as_u64().unwrap() >= 1);
    // Built from this checkout: the commit is a 40-digit hash.
    assert!(p["git_commit"].as_str().is_some_and(|c| c.len() == 40 && c.chars().all(|x| x.is_ascii_hexdigit())), "{p}");
}

/// A periodic sawtooth (region V), as (t, f) rows.
fn sawtooth() -> Vec<(f64, f64)> {
    (0..4000)
        .map(|k| {
            let u = (k as f64 * 0.01) % 1.0;
            (k as f64 * 0.01, if u < 0.9 { u / 0.9 } else { (1.0 - u) / 0.1 })
        })
        .collect()
}

#[test]
fn classify_reads_pandas_semicolons_decimal_commas_and_stdin_and_says_which_columns() {
    let dir = tmp("classify-read");
    let rows = sawtooth();
    // pandas DataFrame.to_csv(): an unnamed integer index first. Without the fix the index was
    // taken as time and `t` as the force: a straight ramp, never region V.
    let pandas = dir.join("pandas.csv");
    std::fs::write(&pandas, format!(",t,F\n{}", rows.iter().enumerate().map(|(i, (t, f))| format!("{i},{t},{f}\n")).collect::<String>())).unwrap();
    let o = slipmap(&["classify", pandas.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["region"], "V");
    assert_eq!(v["input"]["columns"]["time"], serde_json::json!({ "index": 2, "name": "t" }));
    assert_eq!(v["input"]["columns"]["force"], serde_json::json!({ "index": 3, "name": "F" }));
    assert_eq!(v["input"]["index_column_skipped"], true);
    assert!(stderr(&o).contains("read time `t` (column 2), force `F` (column 3)"), "{}", stderr(&o));
    // European spreadsheets: `;` between fields, decimal commas.
    let semi = dir.join("semi.csv");
    std::fs::write(&semi, format!("t;F\n{}", rows.iter().map(|(t, f)| format!("{t};{f}\n").replace('.', ",")).collect::<String>())).unwrap();
    let o = slipmap(&["classify", semi.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("region V") && out.contains("semicolon-separated, decimal commas"), "{out}");
    // A time column that names no unit: the period is in its unit.
    assert!(out.contains(" (in the unit of t) by autocorrelation"), "{out}");
    // Standard input, by `-`.
    let mut child = Command::new(env!("CARGO_BIN_EXE_slipmap"))
        .args(["classify", "-", "--json"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child.stdin.take().unwrap().write_all(&std::fs::read(&pandas).unwrap()).unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["region"], "V");
    assert_eq!(v["input"]["file"], "standard input");
}

#[test]
fn classify_takes_many_files_writes_a_table_and_exits_with_the_worst_code() {
    let dir = tmp("classify-batch");
    let good = dir.join("good.csv");
    std::fs::write(&good, format!("t,f\n{}", sawtooth().iter().map(|(t, f)| format!("{t},{f}\n")).collect::<String>())).unwrap();
    let short = dir.join("short.csv");
    std::fs::write(&short, "t,f\n0,1\n1,2\n").unwrap();
    let table = dir.join("new/folder/table.csv");
    let o = slipmap(&["classify", good.to_str().unwrap(), short.to_str().unwrap(), good.to_str().unwrap(), "--json", "--table", table.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // JSON Lines: one line per file, in order; the unreadable one says why.
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&o.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[0]["region"], "V");
    assert!(lines[1]["error"].as_str().unwrap().contains("short.csv"), "{}", lines[1]);
    assert_eq!(lines[2]["input"]["file"], good.to_str().unwrap());
    let t = std::fs::read_to_string(&table).unwrap();
    let rows: Vec<&str> = t.lines().collect();
    assert_eq!(rows.len(), 4, "{t}");
    assert!(rows[0].starts_with("file,region,confidence,"));
    // A clean sawtooth is a unanimous label: the calibrated confidence of that kind, to 3 places.
    let sure = format!(",V,{:.3},", slipmap_classify::CONFIDENCE_CALIBRATION[0].1);
    assert!(rows[1].contains(&sure) && rows[1].ends_with(",t,f,"), "{sure} in {t}");
    assert!(rows[2].contains("at least 64"), "{t}");
    // All readable: exit 0, one summary line each.
    let o = slipmap(&["classify", good.to_str().unwrap(), good.to_str().unwrap()]);
    assert!(o.status.success());
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().filter(|l| l.contains(": region V")).count(), 2);
}

#[test]
fn classify_plot_to_a_bad_place_exits_2_before_the_analysis_and_creates_missing_folders() {
    let dir = tmp("classify-plot");
    let csv = dir.join("saw.csv");
    std::fs::write(&csv, format!("t,f\n{}", sawtooth().iter().map(|(t, f)| format!("{t},{f}\n")).collect::<String>())).unwrap();
    for bad in ["/proc/x.png", "/proc/nope/x.png"] {
        let o = slipmap(&["classify", csv.to_str().unwrap(), "--plot", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        assert!(stderr(&o).contains(&format!("--plot {bad}: cannot write:")) && stderr(&o).contains("os error"), "{}", stderr(&o));
        assert!(o.stdout.is_empty(), "{bad}: printed a result before refusing");
        assert!(!stderr(&o).contains("Drawing backend"), "{}", stderr(&o));
    }
    let png = dir.join("a/b/why.png");
    let o = slipmap(&["classify", csv.to_str().unwrap(), "--plot", png.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
}

#[test]
fn accuracy_replots_from_its_json_without_running() {
    let dir = tmp("replot");
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results/accuracy/accuracy.json");
    std::fs::copy(&committed, dir.join("accuracy.json")).unwrap();
    let t = std::time::Instant::now();
    let o = slipmap(&["accuracy", "--replot", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(t.elapsed().as_secs_f64() < 30.0, "a replot runs no simulation");
    assert!(std::fs::metadata(dir.join("accuracy.png")).unwrap().len() > 20_000);
    assert!(!dir.join("accuracy.md").exists(), "a replot writes only the picture");
    std::fs::write(dir.join("accuracy.json"), "{\"schema\": \"slipmap-accuracy/2\", \"points\": 3}").unwrap();
    let o = slipmap(&["accuracy", "--replot", "--out", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("accuracy.json: `points`"), "{}", stderr(&o));
    // A study of the single-run era (schema 1) is named, not misread.
    std::fs::write(dir.join("accuracy.json"), "{\"schema\": \"slipmap-accuracy/1\", \"points\": []}").unwrap();
    let o = slipmap(&["accuracy", "--replot", "--out", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("this slipmap reads slipmap-accuracy/2"), "{}", stderr(&o));
}

/// frames.xyz, as (step, rows of numbers after the species, species).
fn xyz_frames(text: &str) -> Vec<(u64, Vec<(String, Vec<f64>)>)> {
    let mut lines = text.lines();
    let mut out = Vec::new();
    while let Some(n) = lines.next() {
        let n: usize = n.parse().unwrap();
        let head = lines.next().unwrap();
        let step = head.split("Step=").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
        let rows = (0..n)
            .map(|_| {
                let mut f = lines.next().unwrap().split(' ');
                (f.next().unwrap().to_string(), f.map(|v| v.parse().unwrap()).collect())
            })
            .collect();
        out.push((step, rows));
    }
    out
}

/// contacts.dump (LAMMPS dump local), as (step, header of the entries, rows).
fn dump_local_frames(text: &str) -> Vec<(u64, String, Vec<Vec<f64>>)> {
    let mut lines = text.lines();
    let mut out = Vec::new();
    while let Some(item) = lines.next() {
        assert_eq!(item, "ITEM: TIMESTEP");
        let step = lines.next().unwrap().parse().unwrap();
        assert_eq!(lines.next().unwrap(), "ITEM: NUMBER OF ENTRIES");
        let n: usize = lines.next().unwrap().parse().unwrap();
        assert_eq!(lines.next().unwrap(), "ITEM: BOX BOUNDS pp ff pp");
        for _ in 0..3 {
            assert_eq!(lines.next().unwrap().split(' ').filter_map(|v| v.parse::<f64>().ok()).count(), 2);
        }
        let head = lines.next().unwrap().to_string();
        let rows = (0..n).map(|_| lines.next().unwrap().split(' ').map(|v| v.parse().unwrap()).collect()).collect();
        out.push((step, head, rows));
    }
    out
}

#[test]
fn the_contact_dump_has_a_frame_per_xyz_frame_whose_pairs_sum_to_each_disks_force() {
    let dir = tmp("contacts");
    let scene = small_scene(&dir);
    let (s, out) = (scene.to_str().unwrap(), dir.join("out"));
    let o = slipmap(&["run", "--scene", s, "--out", out.to_str().unwrap(), "--quiet", "--dump-every", "500", "--dump-contacts"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let frames = xyz_frames(&std::fs::read_to_string(out.join("frames.xyz")).unwrap());
    let dumps = dump_local_frames(&std::fs::read_to_string(out.join("contacts.dump")).unwrap());
    assert!(frames.len() >= 3 && frames.len() == dumps.len(), "{} frames, {} dump frames", frames.len(), dumps.len());
    let mut worst: f64 = 0.0;
    for ((step, disks), (dstep, head, pairs)) in frames.iter().zip(&dumps).skip(1) {
        assert_eq!(step, dstep);
        assert_eq!(head, "ITEM: ENTRIES id1 id2 touching f_normal f_tangential f_cohesion fx fy bx by");
        assert!(pairs.len() > 20, "step {step}: {} pairs", pairs.len());
        // Per disk from the dump: Σ ±(fx, fy), torque −r f_t. Columns of a frames.xyz row after
        // the species: 0-2 pos, 3-5 velo, 6 radius, 7 omega, 8-10 force, 11 torque, 12 contacts, 13 id.
        let n = disks.len();
        let (mut fx, mut fy, mut tq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut scale: f64 = 0.0;
        for p in pairs {
            let (i, j) = (p[0] as usize - 1, p[1] as usize - 1);
            assert!(i < j && j < n && (p[2] == 0.0 || p[2] == 1.0), "{p:?}");
            // The branch vector is the pair's minimum-image separation in frames.xyz.
            let len = 10.0 * 0.02; // small_scene: L = 10 d, d = 0.02 cm
            let wrap = |d: f64| d - len * (d / len).round();
            let (xi, xj) = (&disks[i].1, &disks[j].1);
            assert!((wrap(xi[0] - xj[0]) - p[8]).abs() < 1e-12 && (xi[1] - xj[1] - p[9]).abs() < 1e-12, "{p:?}");
            fx[i] += p[6];
            fy[i] += p[7];
            fx[j] -= p[6];
            fy[j] -= p[7];
            tq[i] -= xi[6] * p[4];
            tq[j] -= xj[6] * p[4];
            scale = scale.max(p[6].abs() + p[7].abs());
        }
        for (k, (species, row)) in disks.iter().enumerate() {
            assert_eq!(row[13] as usize, k + 1);
            // frames.xyz's force is the last step's (dashpots at the half-step velocity); the
            // dump's is at the frame's instant, so they differ by half a step's change of the
            // damping force (measured 5.0e-3 of the largest pair force here). A wrong sign, id or
            // column would be O(1). The exact per-disk check is the engine's (tests/contact_dump.rs).
            // Gravity is in a mobile disk's y force, so y is compared on frozen and cover disks.
            worst = worst.max((fx[k] - row[8]).abs() / scale).max((tq[k] - row[11]).abs() / (scale * row[6]));
            if species != "M" {
                worst = worst.max((fy[k] - row[9]).abs() / scale);
            }
        }
    }
    assert!(worst < 0.05, "dump sums differ from frames.xyz forces by {worst} of the largest pair force");
    eprintln!("largest difference, dump sums vs frames.xyz forces: {worst:.2e} of the largest pair force");

    let o = slipmap(&["run", "--scene", s, "--out", out.to_str().unwrap(), "--quiet", "--dump-contacts"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--dump-contacts: the contacts are dumped with the frames; add --dump-every N"), "{}", stderr(&o));
}

#[test]
fn a_reader_that_stops_early_ends_the_output_without_a_panic() {
    let dir = tmp("broken-pipe");
    let csv = dir.join("saw.csv");
    // A sawtooth: 40 cycles of 50 samples.
    let rows: String = (0..2000).map(|i| format!("{},{}\n", i as f64 * 0.01, (i % 50) as f64 / 50.0)).collect();
    std::fs::write(&csv, format!("t_s,f_res_dyn\n{rows}")).unwrap();
    // 100 JSON lines of a few kB each: far more than a pipe holds, so the writes go on after `head` has gone.
    let files = vec![csv.to_str().unwrap(); 100].join(" ");
    let (table, code) = (dir.join("t.csv"), dir.join("code"));
    // slipmap's own exit code goes to a file (the pipeline's is head's).
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "('{}' classify --json {files} --table '{}'; echo $? > '{}') | head -c 100 > /dev/null",
            env!("CARGO_BIN_EXE_slipmap"),
            table.display(),
            code.display()
        ))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(&code).unwrap().trim(), "0", "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"), "{}", String::from_utf8_lossy(&o.stderr));
    // What was asked for in a file is written in full although nobody read the words.
    let rows = std::fs::read_to_string(&table).unwrap().lines().count();
    assert_eq!(rows, 101, "the table holds a header and one row per file");
}

#[test]
fn a_sweep_dry_run_needs_no_output_folder_and_a_real_sweep_does() {
    let o = slipmap(&["sweep", "fig1", "--dry-run"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &stderr(&o);
    assert!(text.contains("estimated"), "{text}");
    let o = slipmap(&["sweep", "fig1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--out"), "{}", stderr(&o));
}

/// `slipmap sweep fig1 --out fig1` run twice from one folder finds its own output folder `fig1`
/// there: the built-in sweep is still meant (a folder is never read as a sweep file), and a folder
/// under another name is refused as what it is.
#[test]
fn a_folder_named_like_a_built_in_sweep_does_not_hide_it() {
    let dir = tmp("builtin-folder");
    std::fs::create_dir_all(dir.join("fig1")).unwrap();
    std::fs::create_dir_all(dir.join("mine")).unwrap();
    let run = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_slipmap")).args(args).current_dir(&dir).output().unwrap();
    let o = run(&["sweep", "fig1", "--dry-run"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!((String::from_utf8_lossy(&o.stdout).to_string() + &stderr(&o)).contains("estimated"));
    let o = run(&["sweep", "mine", "--dry-run"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("mine: a folder, not a sweep file"), "{}", stderr(&o));
    let o = run(&["figures", "--dry-run"]);
    assert!(o.status.success(), "{}", stderr(&o));
}
