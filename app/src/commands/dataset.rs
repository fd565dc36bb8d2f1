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
    /// Add the takes of the Bandai-Namco Research Motion Dataset under this folder (a set
    /// folder, or one above `Bandai-Namco-Research-Motiondataset-{1,2}`), retargeted, with their
    /// content and style labels; repeatable. CC BY-NC 4.0: a model trained on it is for
    /// non-commercial use.
    #[arg(long, value_name = "DIR")]
    bandai_namco: Vec<PathBuf>,
}

pub fn run(a: Args) -> Result<()> {
    let assets = Assets::load()?;
    let cat = assets.catalogue()?;
    let opt = DatasetOptions {
        loop_seconds: a.loop_seconds,
        mirror: !a.no_mirror,
        speeds: a.speeds,
        bandai_namco: a.bandai_namco,
        ..Default::default()
    };
    let start = std::time::Instant::now();
    let ds = build_dataset(&cat, &assets.humanoid, &opt)?;
    let hash = ds.write(&a.out, &assets.humanoid, &opt)?;
    println!(
        "wrote {}: {} sequences, {} frames ({:.1} s) of {} features, {} classes + null, {} styles + null, hash {} ({:.1} s)",
        a.out.display(),
        ds.sequences.len(),
        ds.frames(),
        ds.frames() as f32 / ds.fps,
        ds.dim,
        ds.classes.len(),
        ds.styles.len(),
        &hash[..16],
        start.elapsed().as_secs_f64()
    );
    let summary = ds.summary();
    let line = |key: &str| {
        summary[key]
            .as_object()
            .map(|m| {
                m.iter()
                    .map(|(k, v)| {
                        format!(
                            "{k} {} ({:.1} min)",
                            v["sequences"],
                            v["frames"].as_f64().unwrap_or(0.0) / f64::from(ds.fps) / 60.0
                        )
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            })
            .unwrap_or_default()
    };
    println!("split:    {}", line("per_split"));
    println!("contents: {}", line("per_content"));
    println!("styles:   {}", line("per_style"));
    Ok(())
}
