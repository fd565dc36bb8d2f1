//! The subcommands, one file each; [`run`] dispatches. What several of them share lives outside
//! this folder ([`crate::args`], [`crate::report`], [`crate::render`]), so that no command
//! imports another's internals.

mod clips;
mod convert;
mod dataset;
mod eval;
mod import_clips;
mod info;
mod make_humanoid;
mod metrics;
mod project;
mod project_clips;
mod retarget;
mod sample;
mod screenshot;
mod video;
mod view;

use anyhow::Result;
use clap::Subcommand;

#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the bundled motion clips: name, class, frames, seconds.
    Clips(clips::Args),
    /// Summarise a motion file (.json, .bvh of any skeleton, or DeepMimic .txt).
    Info(info::Args),
    /// Convert or export a motion (.json, .bvh or DeepMimic .txt) to .json, .glb (glTF animation)
    /// or .bvh at 30 fps; --physics exports its physics projection too.
    #[command(visible_alias = "export")]
    Convert(convert::Args),
    /// Write the training data set (numpy arrays + meta.json) that training/ reads.
    Dataset(dataset::Args),
    /// Make the humanoid asset (.glb) from a URDF (DeepMimic's humanoid.urdf from pybullet).
    MakeHumanoid(make_humanoid::Args),
    /// Re-convert every clip of the catalogue (assets/clips/clips.json) from its DeepMimic source.
    ImportClips,
    /// Project a motion onto physics: a simulated humanoid imitates it; writes what it really did.
    Project(project::Args),
    /// Retarget BVH files of any skeleton (or folders of them) onto the humanoid and report how
    /// well it went (hinge loss, foot slide next to the source's, physics metrics).
    Retarget(retarget::Args),
    /// Print PhysDiff's physics metrics of a motion (penetrate, float, skate, phys-err, in mm).
    Metrics(metrics::Args),
    /// Project every bundled clip and print a table: metrics before and after, tracking, resets.
    ProjectClips(project_clips::Args),
    /// Generate a motion with the diffusion model, physics projection inside the loop (PhysDiff).
    Sample(sample::Args),
    /// The paper's experiments: FID, accuracy, diversity and physics metrics for every schedule.
    Eval(eval::Args),
    /// Open the viewer on a motion file (.json, .bvh, DeepMimic .txt) beside its projection.
    View(view::Args),
    /// A PNG of the viewer's two views, rendered offscreen (no display needed).
    Screenshot(screenshot::Args),
    /// A video (.mp4 H.264 or .gif) of the views, rendered offscreen: a motion beside its
    /// projection, a sample without and with projection, or --film: the diffusion film.
    Video(video::Args),
}

/// Runs one subcommand.
pub fn run(cmd: Command) -> Result<()> {
    match cmd {
        Command::Clips(a) => clips::run(a),
        Command::Info(a) => info::run(a),
        Command::Convert(a) => convert::run(a),
        Command::Dataset(a) => dataset::run(a),
        Command::MakeHumanoid(a) => make_humanoid::run(a),
        Command::ImportClips => import_clips::run(),
        Command::Project(a) => project::run(a),
        Command::Metrics(a) => metrics::run(a),
        Command::Retarget(a) => retarget::run(a),
        Command::ProjectClips(a) => project_clips::run(a),
        Command::Sample(a) => sample::run(a),
        Command::Eval(a) => eval::run(a),
        Command::View(a) => view::run(a),
        Command::Screenshot(a) => screenshot::run(a),
        Command::Video(a) => video::run(a),
    }
}
