//! `physdiff view`: the viewer opened on a motion file beside its projection.

use std::path::PathBuf;

use anyhow::Result;
use physdiff::assets::Assets;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The motion to show.
    #[arg(long = "in")]
    input: PathBuf,
    #[command(flatten)]
    motion_input: crate::args::MotionInputArgs,
}

pub fn run(a: Args) -> Result<()> {
    // A bad file is one line on the terminal, before any window opens.
    let options = a.motion_input.options()?;
    sim::formats::read_motion_with(&a.input, &Assets::load()?.humanoid, &options)?;
    crate::viewer::run(Some((a.input, options)))
}
