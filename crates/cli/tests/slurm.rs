//! A small sweep submitted through a real single-node Slurm (scripts/slurm-local.sh) gives the
//! same diagram.json as a local run. Skips, saying so, where Slurm is not installed or we are not
//! root (the daemons need it); under `CI=true` (`.ci/run` installs slurm-wlm and munge) it fails
//! instead.

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

fn has(cmd: &str) -> bool {
    std::env::var("PATH").unwrap_or_default().split(':').any(|p| std::path::Path::new(p).join(cmd).exists())
}

#[test]
fn a_sweep_through_slurm_equals_a_local_run() {
    let root = Command::new("id").arg("-u").output().map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0").unwrap_or(false);
    if !has("slurmctld") || !has("munged") || !root {
        assert!(std::env::var("CI").as_deref() != Ok("true"), "CI=true: this test needs slurm-wlm, munge and root, and must not skip");
        eprintln!("SKIPPED a_sweep_through_slurm_equals_a_local_run: needs slurm-wlm, munge and root");
        return;
    }
    let dir = std::env::temp_dir().join(format!("slipmap-slurm-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let state = dir.join("state");
    let script = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scripts/slurm-local.sh"));
    let up = Command::new("bash").arg(&script).arg("start").arg(&state).output().unwrap();
    assert!(up.status.success(), "slurm-local.sh start: {}", String::from_utf8_lossy(&up.stderr));
    let conf = state.join("etc/slurm.conf");
    let sweep = dir.join("tiny.toml");
    std::fs::write(
        &sweep,
        "name = \"tiny\"\ntitle = \"tiny\"\n[scene]\npreset = \"paper\"\n[scene.cell]\nmobile_disks = 60\ndisks_per_row = 10\n\
         [scene.packing]\nsettle_s = 0.3\nrelax_s = 0.05\ncover_settle_s = 0.1\n[grid]\nkc_g_s2 = [10.0, \"inf\"]\nrate_d_s = [5.0, 50.0]\n\
         [fidelity.quick]\ndt_fraction = 50.0\ncycles = 4.0\nmin_duration_s = 0.6\nmax_duration_s = 1.0\nseeds = 1\nearly_stop = true\n",
    )
    .unwrap();
    let exe = env!("CARGO_BIN_EXE_slipmap");
    let local = dir.join("local");
    let o = Command::new(exe).args(["sweep", sweep.to_str().unwrap(), "--out", local.to_str().unwrap(), "--quiet"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let remote = dir.join("remote");
    let o = Command::new(exe)
        .args(["slurm", sweep.to_str().unwrap(), "--out", remote.to_str().unwrap(), "--tasks", "2"])
        .env("SLURM_CONF", &conf)
        .output()
        .unwrap();
    let result = (|| {
        if !o.status.success() {
            return Err(format!("slipmap slurm: {}", String::from_utf8_lossy(&o.stderr)));
        }
        let t = Instant::now();
        while !remote.join("diagram.json").exists() {
            if t.elapsed() > Duration::from_secs(240) {
                return Err("no diagram.json after 240 s".into());
            }
            std::thread::sleep(Duration::from_millis(500));
        }
        std::thread::sleep(Duration::from_millis(200));
        Ok(())
    })();
    let _ = Command::new("bash").arg(&script).arg("stop").arg(&state).output();
    result.unwrap();
    assert_eq!(std::fs::read(local.join("diagram.json")).unwrap(), std::fs::read(remote.join("diagram.json")).unwrap());
    assert!(remote.join("array.sbatch").exists() && remote.join("merge.sbatch").exists());
}
