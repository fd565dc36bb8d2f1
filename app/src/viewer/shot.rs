//! `physdiff screenshot`: the viewer's two views of a motion, rendered offscreen to PNG without a
//! display: a file and its physics projection, or a sampled motion without and with projection.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use physdiff::assets::Assets;
use sim::Motion;

use super::offscreen::{ShotView, headless_device, render_views, save_png};
use super::render::Camera;
use super::scene::{Meshes, scene};

#[derive(Debug, Args)]
pub struct ScreenshotArgs {
    /// A motion (.json, .bvh, DeepMimic .txt): shown beside its physics projection.
    #[arg(long = "in", conflicts_with = "action")]
    input: Option<PathBuf>,
    /// Or sample this action: without projection (left) and with --schedule (right).
    #[arg(long)]
    action: Option<String>,
    /// Seed of the sample.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Projection schedule of the sample's right view.
    #[arg(long, default_value = "end4space1")]
    schedule: String,
    /// Frame to show.
    #[arg(long, default_value_t = 0)]
    frame: usize,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x640")]
    size: String,
    /// Output PNG.
    #[arg(long)]
    out: PathBuf,
}

fn parse_size(s: &str) -> Result<(u32, u32)> {
    let Some((w, h)) = s.split_once('x') else {
        bail!("--size {s:?}: expected WIDTHxHEIGHT, like 1280x640");
    };
    match (w.parse::<u32>(), h.parse::<u32>()) {
        (Ok(w), Ok(h)) if (64..=8192).contains(&w) && (64..=8192).contains(&h) => Ok((w, h)),
        _ => bail!("--size {s:?}: width and height must be 64-8192 pixels"),
    }
}

/// The camera that frames a motion's root at `frame` from the viewer's default angle.
pub fn camera_for(m: &Motion, frame: usize) -> Camera {
    let p = &m.frames[frame.min(m.frames.len() - 1)];
    Camera {
        target: glam::Vec3::new(p.root_pos.x, 0.8, p.root_pos.z),
        ..Default::default()
    }
}

pub fn screenshot(a: ScreenshotArgs) -> Result<()> {
    if a.out.extension().and_then(|e| e.to_str()) != Some("png") {
        bail!(
            "{}: the screenshot is a PNG (--out FILE.png)",
            a.out.display()
        );
    }
    let (w, h) = parse_size(&a.size)?;
    let assets = Assets::load()?;
    let hu = &assets.humanoid;
    let (left, right, labels) = match (&a.input, &a.action) {
        (Some(p), _) => {
            let m = sim::files::read_motion(p, hu)?.motion;
            let (phys, r) = sim::projection::project(
                hu,
                &m,
                &mut sim::projection::TrackingPolicy::new(),
                &Default::default(),
            )?;
            eprintln!(
                "projected: tracking error {:.1} mm, {} resets",
                r.mean_tracking_error_mm, r.resets
            );
            (
                m,
                phys,
                [
                    "input (kinematic)".to_string(),
                    "physics projection".to_string(),
                ],
            )
        }
        (None, Some(action)) => {
            let schedule: sampler::ProjectionSchedule = a.schedule.parse()?;
            let kin = crate::commands::sample_motion(
                &assets,
                action,
                a.seed,
                &sampler::ProjectionSchedule::None,
            )?;
            let phys = crate::commands::sample_motion(&assets, action, a.seed, &schedule)?;
            (
                kin,
                phys,
                [
                    "none (kinematic model)".to_string(),
                    format!("{schedule} (PhysDiff)"),
                ],
            )
        }
        (None, None) => bail!("give --in FILE or --action NAME"),
    };
    let (device, queue) = headless_device()?;
    let meshes = Meshes::of(hu);
    let frame = a.frame.min(left.frames.len() - 1);
    let views: Vec<ShotView> = [(&left, false), (&right, true)]
        .iter()
        .zip(&labels)
        .map(|((m, contacts), l)| ShotView {
            camera: camera_for(&left, frame),
            list: scene(hu, meshes, m, frame, None, *contacts),
            label: l.clone(),
        })
        .collect();
    let rgba = render_views(&device, &queue, hu, &views, w, h)?;
    let font = std::fs::read(assets.dir.join("fonts/DejaVuSans.ttf"))?;
    save_png(rgba, w, h, &labels, &font, &a.out)?;
    println!("wrote {} ({w}x{h}, frame {frame})", a.out.display());
    Ok(())
}
