//! What the offscreen views show, shared by `physdiff screenshot` and `physdiff video`: the flags
//! that choose it ([`Source`]), the image size, and the two motions side by side
//! ([`two_motions`]): a motion file beside its projection, or a sample without and with projection.

use std::path::PathBuf;

use anyhow::{Result, bail};
use physdiff::assets::Assets;
use physdiff::session::{Session, SessionSettings};
use sampler::ProjectionSchedule;
use sim::Motion;
use sim::physics::ProjectionReport;

use crate::args::ProjectionArgs;
use crate::render::offscreen::SHOT_SIDE;

/// How the pictures draw the body (`screenshot`, `video`).
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct LookArgs {
    /// The body in every view: the skinned mannequin, the simulated bodies (collision shapes) or
    /// both; by default the mannequin in the kinematic views and both in the physics views.
    #[arg(long, value_enum)]
    pub body: Option<crate::render::scene::BodyStyle>,
    /// Draw the left view's motion (the input, or the sample without projection) translucent
    /// inside the physics view, as the viewer's "ghost of x~".
    #[arg(long)]
    pub ghost: bool,
    /// A caption line at the bottom: what is shown (the file, or action, style, seed and
    /// schedule) and both views' phys-err.
    #[arg(long)]
    pub caption: bool,
}

/// The caption of `src`'s two views: what they show and their phys-err (PhysDiff's metric, mm),
/// e.g. "walk (any style), seed 0: phys-err none 15.9 mm, end4space1 7.7 mm".
pub fn caption(src: &Source, hu: &sim::Humanoid, left: &Motion, right: &Motion) -> String {
    let err = |m: &Motion| sim::physics::physics_metrics(hu, m).phys_err_mm;
    let (l, r) = (err(left), err(right));
    match (&src.input, &src.action) {
        (Some(p), _) => format!(
            "{}: phys-err input {l:.1} mm, projected {r:.1} mm",
            p.file_name()
                .map(|f| f.to_string_lossy())
                .unwrap_or_default()
        ),
        (None, action) => format!(
            "{} ({}), seed {}: phys-err none {l:.1} mm, {} {r:.1} mm",
            action.as_deref().unwrap_or(""),
            src.style.as_deref().unwrap_or("any style"),
            src.seed,
            src.schedule
        ),
    }
}

/// What the views show: a motion file beside its projection, or a sample without and with
/// projection.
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

/// `WIDTHxHEIGHT`, each side in [`SHOT_SIDE`].
pub fn parse_size(s: &str) -> Result<(u32, u32)> {
    let Some((w, h)) = s.split_once('x') else {
        bail!("--size {s:?}: expected WIDTHxHEIGHT, like 1280x640");
    };
    match (w.parse::<u32>(), h.parse::<u32>()) {
        (Ok(w), Ok(h)) if SHOT_SIDE.contains(&w) && SHOT_SIDE.contains(&h) => Ok((w, h)),
        _ => bail!(
            "--size {s:?}: width and height must be {}-{} pixels",
            SHOT_SIDE.start(),
            SHOT_SIDE.end()
        ),
    }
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

/// The left and right motions, their labels, and the report of the projection that made the right
/// one (none when the schedule's last step does not project and nothing is post-processed).
pub type TwoMotions = (Motion, Motion, [String; 2], Option<ProjectionReport>);

/// The two motions of `src` and their labels: the file and its projection, or the sample
/// without projection and with `--schedule`.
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
            let (model, mut denoiser) =
                physdiff::model::load_denoiser(&assets.dir, hu, physdiff::model::DENOISER_THREADS)?;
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
