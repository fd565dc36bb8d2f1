//! `physdiff dataset`: the training data set (numpy arrays + meta.json) that `training/` reads.

use std::path::PathBuf;

use anyhow::Result;
use physdiff::assets::Assets;
use sim::dataset::{DatasetOptions, build_dataset};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Cyclic clips are looped to this length (s).
    #[arg(long, default_value_t = 10.0)]
    loop_seconds: f32,
    /// Do not add left/right mirrored copies.
    #[arg(long)]
    no_mirror: bool,
    /// Time-warp factors, comma-separated (each adds a copy of every sequence).
    #[arg(long, value_delimiter = ',', default_value = "1.0")]
    speeds: Vec<f32>,
}

pub fn run(a: Args) -> Result<()> {
    let assets = Assets::load()?;
    let cat = assets.catalogue()?;
    let opt = DatasetOptions {
        loop_seconds: a.loop_seconds,
        mirror: !a.no_mirror,
        speeds: a.speeds,
        ..Default::default()
    };
    let ds = build_dataset(&cat, &assets.humanoid, &opt)?;
    let hash = ds.write(&a.out, &assets.humanoid, &opt)?;
    println!(
        "wrote {}: {} sequences, {} frames ({:.1} s) of {} features, {} classes + null, hash {}",
        a.out.display(),
        ds.sequences.len(),
        ds.frames(),
        ds.frames() as f32 / ds.fps,
        ds.dim,
        ds.classes.len(),
        &hash[..16]
    );
    Ok(())
}
