//! The benchmark's signal, shared by `benches/classify.rs` and `examples/timing.rs`.
use slipmap_classify::ShearSignal;

/// A 10⁶-sample irregular sawtooth with noise: the expensive case (many events and stages).
pub fn irregular_sawtooth() -> ShearSignal {
    let dt = 1e-3;
    let mut state = 12345u64;
    let mut rnd = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut values = Vec::with_capacity(1_000_000);
    let mut level = 0.0;
    while values.len() < 1_000_000 {
        let len = (500.0 + 1500.0 * rnd()) as usize;
        for _ in 0..len {
            level += 1e-3;
            values.push(level + 1e-3 * (rnd() - 0.5));
        }
        level -= len as f64 * 1e-3;
    }
    values.truncate(1_000_000);
    ShearSignal { t0: 0.0, dt, values }
}
