//! `slipmap preset NAME`: a built-in preset as a complete, commented scene file.


use clap::Args;
use slipmap_engine::scene::PRESETS;
use slipmap_engine::Scene;

use crate::{input_error, Failure};

#[derive(Args, Debug)]
pub struct PresetArgs {
    /// paper, paper-literal or anchor.
    pub name: String,
}

pub fn preset(a: PresetArgs) -> Result<(), Failure> {
    let scene = Scene::preset(&a.name).map_err(input_error)?;
    print!("{}", commented_preset(&a.name, &scene));
    Ok(())
}

/// The reference scene file (`presets/paper.toml`: every key with its unit and meaning) with the
/// values of preset `name`; a key where it differs from `paper` says so. Complete: it parses back
/// to the same scene.
fn commented_preset(name: &str, scene: &Scene) -> String {
    let text = |n: &str| PRESETS.iter().find(|(p, _)| *p == n).map(|(_, t)| *t).unwrap_or("");
    let resolved = toml::Value::try_from(scene).expect("a scene always serialises");
    let mut out = format!(
        "# slipmap scene: the `{name}` preset, every key resolved (`slipmap preset {name}`).\n\
         # Save it, edit it and run it with `slipmap run --scene FILE`.\n"
    );
    if name != "paper" {
        out += "#\n";
        for line in text(name).lines().take_while(|l| l.starts_with('#')) {
            out += line;
            out += "\n";
        }
    }
    out += "#\n";
    let mut section: Vec<String> = Vec::new();
    for line in text("paper").lines() {
        let body = line.split('#').next().unwrap_or("").trim();
        if let Some(head) = body.strip_prefix('[').and_then(|b| b.strip_suffix(']')) {
            section = head.split('.').map(String::from).collect();
        } else if let Some((key, value)) = body.split_once('=') {
            let key = key.trim();
            let here = section.iter().chain(std::iter::once(&key.to_string())).try_fold(&resolved, |v, k| v.get(k.as_str()));
            let reference: Option<toml::Value> =
                format!("x = {}", value.trim()).parse::<toml::Table>().ok().and_then(|mut t| t.remove("x"));
            if let (Some(here), Some(reference)) = (here, reference) {
                let num = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
                let same = match (num(here), num(&reference)) {
                    (Some(a), Some(b)) => a == b,
                    _ => *here == reference,
                };
                if !same {
                    // Keep the comment in its column: pad the new value to the old value's width.
                    let (before, comment) = line.split_once('#').unwrap_or((line, ""));
                    let width = before.len().saturating_sub(key.len() + 3);
                    let v = here.to_string();
                    out += &format!("{key} = {v:<width$}#{comment} [`{name}`; paper: {}]\n", value.trim());
                    continue;
                }
            }
        }
        out += line;
        out += "\n";
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_prints_as_a_commented_file_that_reads_back_to_itself() {
        for (name, _) in PRESETS {
            let scene = Scene::preset(name).unwrap();
            let text = commented_preset(name, &scene);
            let back = Scene::from_toml_str(&text, "printed preset").unwrap();
            assert_eq!(back, scene, "{name}:\n{text}");
            // Units and meanings travel with it: the reference file's comments are all there.
            assert!(text.contains("# g/s^2; cover spring stiffness K_c"), "{name}");
            assert!(text.lines().filter(|l| l.contains('=') && !l.starts_with('#')).all(|l| l.contains('#')), "{name}:\n{text}");
        }
        let anchor = commented_preset("anchor", &Scene::preset("anchor").unwrap());
        assert!(anchor.contains("law = \"hooke\""), "{anchor}");
        assert!(anchor.contains("[`anchor`; paper: \"paper\"]"), "{anchor}");
    }
}
