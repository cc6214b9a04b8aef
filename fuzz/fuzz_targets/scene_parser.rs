//! Any bytes as a scene file: parse, validate and pre-flight must return a value or a typed
//! error, never panic (the pre-flight runs no simulation, so each input is cheap).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(scene) = slipmap_engine::Scene::from_toml_str(text, "fuzz.toml") {
        let _ = slipmap_engine::Plan::new(&scene, None).map(|p| p.preflight.dt_s);
    }
});
