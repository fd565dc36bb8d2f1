//! `physdiff view`: the viewer opened on a motion file beside its projection.

use std::path::PathBuf;

use anyhow::Result;
use physdiff::assets::Assets;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The motion to show.
    #[arg(long = "in")]
    input: PathBuf,
}

pub fn run(a: Args) -> Result<()> {
    // A bad file is one line on the terminal, before any window opens.
    sim::formats::read_motion(&a.input, &Assets::load()?.humanoid)?;
    crate::viewer::run(Some(a.input))
}
