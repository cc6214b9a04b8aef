//! The pair kernel's census: how many listed pairs touch (the share of its vector lanes that carry
//! a force; an apart pair goes through the same arithmetic with weight 0), how often the list was
//! rebuilt, and the shear's CPU time on this thread, so that an A/B of two builds on a shared
//! machine is not blurred by the other jobs' wall time. The `anchor` cell at constant velocity.
//!
//! cargo run --release -p slipmap-engine --example pair_census [-- RATE_D_S STEPS]   (2, 20000)
use slipmap_engine::{engine_from_packing, prepare, shear_observed, NullSink, Plan, Scene};

/// CPU time spent on this thread so far (s; /proc/thread-self/schedstat, NaN where absent).
fn thread_cpu_s() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let rate: f64 = args.first().map_or(Ok(2.0), |s| s.parse()).expect("RATE_D_S: a number (d/s)");
    let steps: u64 = args.get(1).map_or(Ok(20_000), |s| s.parse()).expect("STEPS: a whole number");
    let sets = vec!["drive.kc_g_s2=\"inf\"".to_string(), format!("drive.rate_d_s={rate}")];
    let scene = Scene::preset("anchor").unwrap().with_overrides(&sets).expect("the anchor preset at this rate");
    let plan = Plan::new(&scene, Some(steps)).expect("plan");
    let packing = prepare(&plan).expect("packing");
    let mut e = engine_from_packing(&plan, &packing).expect("engine");
    let t0 = thread_cpu_s();
    shear_observed(&plan, &mut e, &mut NullSink, 0, &mut |_| {}, None).expect("shear");
    let cpu = thread_cpu_s() - t0;
    let (w, nl) = (e.world(), e.neighbors());
    let touching = (0..nl.len())
        .filter(|&k| {
            let (i, j) = nl.pair(k);
            let (dx, dy) = (w.wrap_dx(w.x()[i] - w.x()[j]), w.y()[i] - w.y()[j]);
            let rsum = w.radius()[i] + w.radius()[j];
            dx * dx + dy * dy < rsum * rsum
        })
        .count();
    println!(
        "{} disks ({} grains), {rate} d/s, {steps} steps: {} listed pairs at the end, {touching} touching ({:.0} %); {} rebuilds; shear {cpu:.3} s CPU = {:.2} ns per disk-step",
        w.len(),
        w.n_mobile(),
        nl.len(),
        100.0 * touching as f64 / nl.len().max(1) as f64,
        nl.builds(),
        cpu * 1e9 / (steps as f64 * w.len() as f64)
    );
}
