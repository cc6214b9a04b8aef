//! What each effect costs: ns per disk-step of the `paper` cell (K_c = 10 g/s², 2 d/s) with one
//! effect switched on or off on the same packing, from the step's stage timers (`--profile`'s).
//!
//! cargo run --profile test -p slipmap-engine --example effect_cost [-- ROUNDS STEPS]
//!
//! The packing is prepared once (once more with blades, which change the geometry) and each case
//! runs from it, its key patched to the case's scene. The cases alternate within each of ROUNDS
//! rounds (default 5), so a load that drifts touches them alike; the table gives each case's
//! median over the rounds, its spread, and the contacts' and the neighbour rebuild's shares.

use slipmap_engine::{engine_from_packing, packing_key, prepare, shear_observed, NullSink, Plan, Scene, Stage, StageTimer};

fn main() {
    let args: Vec<u64> = std::env::args().skip(1).map(|a| a.parse().expect("ROUNDS STEPS: whole numbers")).collect();
    let rounds = args.first().copied().unwrap_or(5) as usize;
    let steps = args.get(1).copied().unwrap_or(4000);
    let base = ["drive.kc_g_s2=10.0", "drive.rate_d_s=2.0"];
    let cases: [(&str, &[&str]); 7] = [
        ("paper (friction, rotation, gravity, spring)", &[]),
        ("friction off", &["contact.friction=0.0"]),
        ("rotation off", &["contact.rotation=false"]),
        ("gravity off", &["cell.gravity_cm_s2=0.0"]),
        ("spring off (K_c = inf)", &["drive.kc_g_s2=\"inf\""]),
        ("cohesion on", &["cohesion.enabled=true"]),
        ("blades on", &["cover.blades=true"]),
    ];
    let scene = |extra: &[&str]| {
        let sets: Vec<String> = base.iter().chain(extra).map(|s| s.to_string()).collect();
        Scene::preset("paper").unwrap().with_overrides(&sets).unwrap()
    };
    let plain = prepare(&Plan::new(&scene(&[]), None).unwrap()).unwrap();
    let bladed = prepare(&Plan::new(&scene(&["cover.blades=true"]), None).unwrap()).unwrap();
    // ns per disk-step and the stage times, per case and round.
    let mut cost = vec![Vec::new(); cases.len()];
    let mut shares = vec![(0.0, 0.0); cases.len()];
    for _ in 0..rounds {
        for (k, (_, extra)) in cases.iter().enumerate() {
            let s = scene(extra);
            let plan = Plan::new(&s, Some(steps)).unwrap();
            let mut packing = if s.cover.blades { bladed.clone() } else { plain.clone() };
            packing.key = packing_key(&s);
            let mut engine = engine_from_packing(&plan, &packing).unwrap();
            let mut timer = StageTimer::default();
            shear_observed(&plan, &mut engine, &mut NullSink, 0, &mut |_| {}, Some(&mut timer)).unwrap();
            let t = timer.times;
            cost[k].push(t.total() * 1e9 / (steps as f64 * plan.disks() as f64));
            shares[k].0 += t.get(Stage::Contacts) / t.total() / rounds as f64;
            shares[k].1 += t.get(Stage::NeighborRebuild) / t.total() / rounds as f64;
        }
    }
    println!("| case | ns per disk-step (median of {rounds}) | min–max | contacts | neighbour rebuild |");
    println!("|---|---|---|---|---|");
    for (k, (name, _)) in cases.iter().enumerate() {
        let mut c = cost[k].clone();
        c.sort_by(f64::total_cmp);
        println!(
            "| {name} | {:.1} | {:.1}–{:.1} | {:.0} % | {:.1} % |",
            c[c.len() / 2],
            c[0],
            c[c.len() - 1],
            100.0 * shares[k].0,
            100.0 * shares[k].1
        );
    }
}
