//! What the sweep library's tests share: a tiny sweep.

/// 60 grains, short runs: 2 K_c × 2 rates = 4 cells (early stopping on).
pub const TINY: &str = r#"name = "tiny"
title = "tiny relabel test"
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
rate_d_s = [5.0, 50.0]
[fidelity.quick]
dt_fraction = 50.0
cycles = 4.0
min_duration_s = 0.6
max_duration_s = 1.0
seeds = 1
early_stop = true
"#;

