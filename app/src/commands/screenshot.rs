//! `physdiff screenshot`: the viewer's two views of a motion, rendered offscreen to PNG without a
//! display: a file and its physics projection, or a sampled motion without and with projection.

use std::path::PathBuf;

use anyhow::{Result, bail};
use physdiff::assets::Assets;
use physdiff::session::{Session, SessionSettings};
use sampler::ProjectionSchedule;
use sim::Motion;
use sim::physics::ProjectionReport;

use crate::args::ProjectionArgs;
use crate::render::offscreen::{ShotView, headless_device, render_views, save_png};
use crate::render::scene::{ForceArrows, scene};
use crate::render::{Camera, Meshes};

/// What the views show: a motion file beside its projection, or a sample without and with
/// projection (shared with `physdiff video`).
#[derive(Debug, clap::Args)]
pub struct Source {
    /// A motion (.json, .bvh, DeepMimic .txt): shown beside its physics projection.
    #[arg(long = "in", conflicts_with = "action")]
    pub input: Option<PathBuf>,
    /// Or sample this action: without projection (left) and with --schedule (right).
    #[arg(long)]
    pub action: Option<String>,
    /// Style of the sample (an unknown one lists them); left out: any style.
    #[arg(long, requires = "action")]
    pub style: Option<String>,
    /// Seed of the sample.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Projection schedule of the sample's right view.
    #[arg(long, default_value_t = SessionSettings::default().schedule.to_string())]
    pub schedule: String,
    #[command(flatten)]
    pub projection: ProjectionArgs,
    #[command(flatten)]
    pub motion_input: crate::args::MotionInputArgs,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    source: Source,
    /// Frame to show.
    #[arg(long, default_value_t = 0)]
    frame: usize,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x640")]
    size: String,
    /// Output PNG.
    #[arg(long)]
    out: PathBuf,
    /// Draw the projection's forces at the frame as arrows on the right view: the residual on the
    /// pelvis (magenta) and the ground's force on each body (yellow), 0.8 m per body weight.
    #[arg(long)]
    forces: bool,
}

pub fn parse_size(s: &str) -> Result<(u32, u32)> {
    let Some((w, h)) = s.split_once('x') else {
        bail!("--size {s:?}: expected WIDTHxHEIGHT, like 1280x640");
    };
    match (w.parse::<u32>(), h.parse::<u32>()) {
        (Ok(w), Ok(h)) if (64..=8192).contains(&w) && (64..=8192).contains(&h) => Ok((w, h)),
        _ => bail!("--size {s:?}: width and height must be 64-8192 pixels"),
    }
}

/// The camera that frames the roots of `motions` at `frame` from the viewer's default angle
/// ([`Camera::framing`]): the views share it, so a body that lags behind the other stays in sight.
fn camera_for(motions: &[&Motion], frame: usize) -> Camera {
    Camera::framing(
        motions
            .iter()
            .filter_map(|m| m.frames.get(frame.min(m.frames.len().saturating_sub(1)))),
    )
}

/// The sampling session of `src` with `schedule`, ready to run.
pub fn session_settings(
    src: &Source,
    action: &str,
    schedule: &ProjectionSchedule,
) -> Result<SessionSettings> {
    Ok(SessionSettings {
        action: action.to_string(),
        style: src.style.clone(),
        seed: src.seed,
        schedule: schedule.clone(),
        projection: src.projection.settings()?,
        ..Default::default()
    })
}

/// The two motions of `src` and their labels: the file and its projection, or the sample
/// without projection and with `--schedule`.
/// The left and right motions, their labels, and the report of the projection that made the right
/// one (none when the schedule's last step does not project and nothing is post-processed).
pub type TwoMotions = (Motion, Motion, [String; 2], Option<ProjectionReport>);

pub fn two_motions(src: &Source, assets: &Assets) -> Result<TwoMotions> {
    let hu = &assets.humanoid;
    match (&src.input, &src.action) {
        (Some(p), _) => {
            let m = src.motion_input.read(p, hu)?.motion;
            let settings = src.projection.settings()?;
            let (phys, r) =
                sim::physics::project(hu, &m, &mut settings.policy(), &settings.config())?;
            eprintln!(
                "projected: tracking error {:.1} mm, {} resets",
                r.mean_tracking_error_mm, r.resets
            );
            Ok((
                m,
                phys,
                [
                    "input (kinematic)".to_string(),
                    "physics projection".to_string(),
                ],
                Some(r),
            ))
        }
        (None, Some(action)) => {
            let schedule: ProjectionSchedule = src.schedule.parse()?;
            let (model, mut denoiser) = physdiff::model::load_denoiser(&assets.dir, hu, 2)?;
            let mut sample =
                |schedule: &ProjectionSchedule| -> Result<(Motion, Option<ProjectionReport>)> {
                    let settings = session_settings(src, action, schedule)?;
                    let steps = settings.sampling.steps;
                    let mut session = Session::new(&model, hu, settings)?;
                    let history = session.run(&mut denoiser, &mut |_| true)?;
                    // The result is the last projection's output when the schedule projects
                    // the last step (sigma_next = 0: x_0 = x^) or post-processes.
                    let last = schedule.post() > 0 || schedule.mask(steps).last() == Some(&true);
                    let report = last
                        .then(|| session.projection.reports.last().cloned())
                        .flatten();
                    Ok((session.decode(&history.result)?, report))
                };
            let (kin, _) = sample(&ProjectionSchedule::None)?;
            let (phys, report) = sample(&schedule)?;
            Ok((
                kin,
                phys,
                [
                    "none (kinematic model)".to_string(),
                    format!("{schedule} (PhysDiff)"),
                ],
                report,
            ))
        }
        (None, None) => bail!("give --in FILE or --action NAME"),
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
    let (left, right, mut labels, report) = two_motions(&a.source, &assets)?;
    let mg = sim::physics::projection::weight(hu);
    let forces = match (&report, a.forces) {
        (Some(r), true) => {
            Some(r.forces_at(a.frame).ok_or_else(|| {
                anyhow::anyhow!("the projection has no forces at frame {}", a.frame)
            })?)
        }
        (None, true) => bail!(
            "--forces: the right view is not the output of a projection (schedule {:?} does not \
             project the last step)",
            a.source.schedule
        ),
        _ => None,
    };
    if let Some(f) = forces {
        labels[1] = format!(
            "{}: {}",
            labels[1],
            crate::render::scene::forces_line(f, mg)
        );
    }
    let (device, queue) = headless_device()?;
    let meshes = Meshes::of(hu);
    let frame = a.frame.min(left.frames.len() - 1);
    let camera = camera_for(&[&left, &right], frame);
    let views: Vec<ShotView> = [(&left, false), (&right, true)]
        .iter()
        .zip(&labels)
        .map(|((m, contacts), l)| ShotView {
            camera,
            list: scene(
                hu,
                meshes,
                m,
                frame,
                None,
                *contacts,
                forces
                    .filter(|_| *contacts)
                    .map(|forces| ForceArrows { forces, mg }),
            ),
            label: l.clone(),
        })
        .collect();
    let rgba = render_views(&device, &queue, hu, &views, w, h)?;
    let font = std::fs::read(assets.dir.join("fonts/DejaVuSans.ttf"))?;
    save_png(rgba, w, h, &labels, &font, &a.out)?;
    println!("wrote {} ({w}x{h}, frame {frame})", a.out.display());
    Ok(())
}
