//! Classifying a 10⁶-sample signal (target: under 0.5 s; issue 11).
//! cargo bench -p slipmap-classify --bench classify
//! (`cargo run --release -p slipmap-classify --example timing` prints wall and CPU time per call,
//! which on a loaded machine differ.)
use criterion::{criterion_group, criterion_main, Criterion};
use slipmap_classify::{classify, Thresholds};

#[path = "support/sawtooth.rs"]
mod sawtooth;

fn bench(c: &mut Criterion) {
    let sig = sawtooth::irregular_sawtooth();
    let mut g = c.benchmark_group("classify");
    g.sample_size(10);
    g.bench_function("1e6_samples", |b| b.iter(|| classify(&sig, &Thresholds::default())));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
