//! Any bytes as a signal file (text or JSON): reading returns a signal or a typed error, and a
//! signal read is classified without a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use slipmap_classify::{classify, read_signal, ReadOptions, Thresholds};

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("slipmap-fuzz-{}.csv", std::process::id()));
    if std::fs::write(&path, data).is_err() {
        return;
    }
    if let Ok(loaded) = read_signal(&path, &ReadOptions::default()) {
        let _ = classify(&loaded.signal, &Thresholds::default());
    }
});
