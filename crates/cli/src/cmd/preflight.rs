//! `slipmap preflight`: a scene's cost and numbers, without running it.


use clap::Args;

use crate::scene_args::SceneArgs;
use crate::{input_error, Failure};

#[derive(Args, Debug)]
pub struct PreflightArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn preflight(a: PreflightArgs) -> Result<(), Failure> {
    let scene = a.scene.scene()?;
    let pf = slipmap_engine::preflight(&scene, a.scene.steps);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&pf)?);
    } else {
        print!("{}", pf.to_text());
    }
    match pf.refusal {
        Some(r) => Err(input_error(r)),
        None => {
            crate::cmd::run::warn_cost("this plan", pf.estimated_wall_s);
            Ok(())
        }
    }
}

