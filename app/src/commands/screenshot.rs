//! `physdiff screenshot`: the viewer's two views of a motion, rendered offscreen to PNG without a
//! display: a file and its physics projection, or a sampled motion without and with projection.

use std::path::PathBuf;

use anyhow::{Result, bail};
use physdiff::assets::Assets;
use physdiff::session::{Session, SessionSettings};
use sampler::ProjectionSchedule;
use sim::Motion;

use crate::args::ProjectionArgs;
use crate::render::offscreen::{ShotView, headless_device, render_views, save_png};
use crate::render::scene::scene;
use crate::render::{Camera, Meshes};

#[derive(Debug, clap::Args)]
pub struct Args {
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
    #[arg(long, default_value_t = SessionSettings::default().schedule.to_string())]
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
    #[command(flatten)]
    projection: ProjectionArgs,
    #[command(flatten)]
    motion_input: crate::args::MotionInputArgs,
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
fn camera_for(m: &Motion, frame: usize) -> Camera {
    let p = &m.frames[frame.min(m.frames.len() - 1)];
    Camera {
        target: glam::Vec3::new(p.root_pos.x, 0.8, p.root_pos.z),
        ..Default::default()
    }
}

pub fn run(a: Args) -> Result<()> {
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
            let m = a.motion_input.read(p, hu)?.motion;
            let settings = a.projection.settings()?;
            let (phys, r) =
                sim::physics::project(hu, &m, &mut settings.policy(), &settings.config())?;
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
            let schedule: ProjectionSchedule = a.schedule.parse()?;
            let (model, mut denoiser) = physdiff::model::load_denoiser(&assets.dir, hu, 2)?;
            let mut sample = |schedule: &ProjectionSchedule| -> Result<Motion> {
                let settings = SessionSettings {
                    action: action.clone(),
                    seed: a.seed,
                    schedule: schedule.clone(),
                    projection: a.projection.settings()?,
                    ..Default::default()
                };
                let mut session = Session::new(&model, hu, settings)?;
                let history = session.run(&mut denoiser, &mut |_| true)?;
                Ok(session.decode(&history.result)?)
            };
            let kin = sample(&ProjectionSchedule::None)?;
            let phys = sample(&schedule)?;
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
