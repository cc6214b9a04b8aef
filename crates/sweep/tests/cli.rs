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
        (vec!["run", "--rate", "-1", "--out", o_str], vec!["drive.rate_d_s", "-1"]),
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
    let png = dir.join("saw.png");
    let o = slipmap(&["classify", csv.to_str().unwrap(), "--json", "--plot", png.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["region"], "V");
    for key in ["confidence", "time", "shape", "curvature", "events", "cycles", "periods", "input"] {
        assert!(!v[key].is_null(), "json lacks {key}");
    }
    for feature in ["interval_cv", "spectral_prominence", "spectral_share", "shape_spread", "curved_fraction"] {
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
