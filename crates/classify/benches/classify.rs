//! Classifying a 10⁶-sample signal (target: well under a second).
//! cargo bench -p slipmap-classify --bench classify
use criterion::{criterion_group, criterion_main, Criterion};
use slipmap_classify::{classify, ShearSignal, Thresholds};

fn bench(c: &mut Criterion) {
    let dt = 1e-3;
    // Irregular sawtooth with noise: the expensive case (many events and stages).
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
    let sig = ShearSignal { t0: 0.0, dt, values };
    let mut g = c.benchmark_group("classify");
    g.sample_size(10);
    g.bench_function("1e6_samples", |b| b.iter(|| classify(&sig, &Thresholds::default())));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
