//! `physdiff metrics`: PhysDiff's physics metrics of a motion.

use std::path::PathBuf;

use anyhow::Result;
use physdiff::assets::Assets;

use crate::report::{glide_line, metrics_line};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The motion (.json, .bvh of any skeleton, or DeepMimic .txt).
    #[arg(long = "in")]
    input: PathBuf,
    /// Print JSON (keys penetrate_mm, float_mm, skate_mm, phys_err_mm, glide_mm, moving_pairs).
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    motion_input: crate::args::MotionInputArgs,
}

pub fn run(a: Args) -> Result<()> {
    let assets = Assets::load()?;
    let m = a.motion_input.read(&a.input, &assets.humanoid)?.motion;
    let metrics = sim::physics::physics_metrics(&assets.humanoid, &m);
    let glide = sim::physics::glide(&assets.humanoid, &m);
    if a.json {
        let mut v = serde_json::to_value(metrics)?;
        if let (Some(o), serde_json::Value::Object(g)) =
            (v.as_object_mut(), serde_json::to_value(glide)?)
        {
            o.extend(g);
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!("{}; {}", metrics_line(&metrics), glide_line(&glide));
    }
    Ok(())
}
