//! `physdiff convert` (alias `export`): a motion to .json, .glb or .bvh at 30 fps, optionally its
//! physics projection.

use std::path::PathBuf;

use anyhow::Result;
use physdiff::assets::Assets;
use sim::formats::{PROJECT_FPS, write_motion};

use crate::args::ProjectionArgs;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Input motion (.json, .bvh of any skeleton, or DeepMimic .txt).
    #[arg(long = "in")]
    input: PathBuf,
    /// Output file: .json, .glb or .bvh.
    #[arg(long)]
    out: PathBuf,
    /// Class label to store in the file.
    #[arg(long)]
    class: Option<String>,
    /// Project the motion onto physics and export what the simulated humanoid did; in a .glb
    /// the input motion stands beside it (1 m to its right), both playing together.
    #[arg(long)]
    physics: bool,
    #[command(flatten)]
    projection: ProjectionArgs,
    #[command(flatten)]
    motion_input: crate::args::MotionInputArgs,
}

pub fn run(a: Args) -> Result<()> {
    sim::formats::output_format(&a.out)?;
    let assets = Assets::load()?;
    let h = &assets.humanoid;
    let mut m = a.motion_input.read(&a.input, h)?.motion;
    if m.fps != PROJECT_FPS {
        m = m.resampled(PROJECT_FPS);
    }
    if a.class.is_some() {
        m.meta.class = a.class;
    }
    if a.physics {
        let settings = a.projection.settings()?;
        let (projected, report) =
            sim::physics::project(h, &m, &mut settings.policy(), &settings.config())?;
        write_motion(h, &a.out, "physics", &projected, &[("kinematic", &m)])?;
        println!(
            "wrote {} (physics projection: {} frames, tracking error {:.1} mm, {} resets)",
            a.out.display(),
            projected.frames.len(),
            report.mean_tracking_error_mm,
            report.resets
        );
        return Ok(());
    }
    write_motion(h, &a.out, "motion", &m, &[])?;
    println!(
        "wrote {} ({} frames at {} fps)",
        a.out.display(),
        m.frames.len(),
        m.fps
    );
    Ok(())
}
