//! Timing script for the classifier's speed target (issue 11: a 10⁶-sample signal in < 0.5 s):
//! classifies the benchmark's signal N times (default 10) and prints the wall time and the
//! process's CPU time (user + system, from /proc/self/stat, Linux) per call. On a machine shared
//! with other jobs the wall time includes waiting for a core; the CPU time does not.
//!
//! cargo run --release -p slipmap-classify --example timing [-- N]
use slipmap_classify::{classify, Thresholds};

#[path = "../benches/support/sawtooth.rs"]
mod sawtooth;

/// User + system CPU seconds of this process so far (None where /proc is absent).
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses and may hold spaces).
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split(' ').collect();
    // utime and stime are fields 14 and 15 of the whole line, 12 and 13 after the name; in clock
    // ticks, 100 per second on Linux.
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(10);
    let sig = sawtooth::irregular_sawtooth();
    let th = Thresholds::default();
    let _ = classify(&sig, &th); // warm-up
    let (wall, cpu) = (std::time::Instant::now(), cpu_seconds());
    let mut region = None;
    for _ in 0..n {
        region = Some(classify(&sig, &th).region);
    }
    let wall = wall.elapsed().as_secs_f64() / n as f64;
    let cpu = cpu.zip(cpu_seconds()).map(|(a, b)| (b - a) / n as f64);
    // The narrow-line search alone (classifier 2.10), the same signal.
    let line = std::time::Instant::now();
    for _ in 0..n {
        std::hint::black_box(slipmap_classify::features::narrow_line(&sig.values));
    }
    println!("narrow-line search: wall {:.0} ms per call", 1e3 * line.elapsed().as_secs_f64() / n as f64);
    println!(
        "classify, {} samples, {n} calls: wall {:.0} ms per call, CPU {} per call (label {})",
        sig.values.len(),
        1e3 * wall,
        cpu.map_or("unknown".to_string(), |c| format!("{:.0} ms", 1e3 * c)),
        region.map_or("-".into(), |r| r.to_string())
    );
}
