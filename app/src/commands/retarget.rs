//! `physdiff retarget`: BVH files of any skeleton (or folders of them) retargeted onto the
//! humanoid, with how well it went: per file and over all of them, the hinge loss, the feet's
//! slide next to the source's own foot joints, and the physics metrics of the result.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Result, bail};
use physdiff::assets::Assets;
use sim::formats::read_motion_with;
use sim::retarget::RetargetReport;

use crate::args::MotionInputArgs;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// BVH files, or folders searched (recursively) for them.
    #[arg(required = true)]
    paths: Vec<PathBuf>,
    /// Print one line per file.
    #[arg(long)]
    each: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    motion_input: MotionInputArgs,
}

/// Every `.bvh` under `p` (itself if it is a file), sorted.
fn bvh_files(p: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    if p.is_dir() {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(p)
            .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        entries.sort();
        for e in entries {
            if e.is_dir() || e.extension().is_some_and(|x| x.eq_ignore_ascii_case("bvh")) {
                bvh_files(&e, out)?;
            }
        }
    } else {
        out.push(p.to_path_buf());
    }
    Ok(())
}

pub fn run(a: Args) -> Result<()> {
    let assets = Assets::load()?;
    let h = &assets.humanoid;
    let options = a.motion_input.options()?;
    let mut files = Vec::new();
    for p in &a.paths {
        if !p.exists() {
            bail!("{}: no such file or folder", p.display());
        }
        bvh_files(p, &mut files)?;
    }
    if files.is_empty() {
        bail!("no .bvh files in {:?}", a.paths);
    }
    let start = Instant::now();
    let mut reports: Vec<RetargetReport> = Vec::new();
    let mut frames = 0usize;
    let mut failed = Vec::new();
    for f in &files {
        match read_motion_with(f, h, &options) {
            Ok(l) => {
                let Some(r) = l.retarget else {
                    bail!(
                        "{}: a BVH of the humanoid's own skeleton (nothing to retarget)",
                        f.display()
                    );
                };
                if a.each {
                    println!("{}: {}", f.display(), r.summary());
                }
                frames += l.motion.frames.len();
                reports.push(r);
            }
            Err(e) => failed.push(e.to_string()),
        }
    }
    let secs = start.elapsed().as_secs_f64();
    let n = reports.len().max(1) as f64;
    let mean = |f: &dyn Fn(&RetargetReport) -> f64| reports.iter().map(f).sum::<f64>() / n;
    let summary = serde_json::json!({
        "files": files.len(),
        "retargeted": reports.len(),
        "failed": failed.len(),
        "frames_30fps": frames,
        "hours": frames as f64 / 30.0 / 3600.0,
        "seconds": secs,
        "hinge_loss_mean_deg": mean(&|r| r.hinge_loss_mean_deg),
        "hinge_loss_max_deg": reports.iter().map(|r| r.hinge_loss_max_deg).fold(0.0, f64::max),
        "source_foot_slide_mm": mean(&|r| r.source_foot_slide_mm),
        "retargeted_foot_slide_mm": mean(&|r| r.retargeted_foot_slide_mm),
        "penetrate_mm": mean(&|r| f64::from(r.metrics.penetrate_mm)),
        "float_mm": mean(&|r| f64::from(r.metrics.float_mm)),
        "skate_mm": mean(&|r| f64::from(r.metrics.skate_mm)),
        "maps": reports.iter().map(|r| r.map.clone()).collect::<std::collections::BTreeSet<_>>(),
    });
    for e in failed.iter().take(10) {
        eprintln!("failed: {e}");
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        let g = |k: &str| summary[k].as_f64().unwrap_or(f64::NAN);
        println!(
            "{} of {} files retargeted ({} failed), {:.2} h at 30 fps in {:.1} s",
            reports.len(),
            files.len(),
            failed.len(),
            g("hours"),
            secs
        );
        println!(
            "hinge loss mean {:.2} deg (max {:.1}); foot slide of the source's foot joints {:.2} mm/frame, retargeted {:.2}; penetrate {:.2} mm, float {:.1} mm, skate {:.2} mm/frame",
            g("hinge_loss_mean_deg"),
            g("hinge_loss_max_deg"),
            g("source_foot_slide_mm"),
            g("retargeted_foot_slide_mm"),
            g("penetrate_mm"),
            g("float_mm"),
            g("skate_mm")
        );
    }
    if !failed.is_empty() {
        bail!(
            "{} of {} files could not be retargeted",
            failed.len(),
            files.len()
        );
    }
    Ok(())
}
