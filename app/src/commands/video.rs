//! `physdiff video`: the views as a video (.mp4 H.264 or .gif), rendered offscreen without a
//! display: a motion beside its projection, a sample without and with projection, or (`--film`)
//! the diffusion film, every sampling step one after another and then the final motion.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Result, bail};
use physdiff::assets::Assets;
use physdiff::session::Session;
use sampler::ProjectionSchedule;

use crate::render::film::{
    FilmView, Segment, diffusion_film, frame_count, side_by_side, write_video,
};
use crate::render::offscreen::headless_device;
use crate::render::scene::ViewBodies;
use crate::two_views::{LookArgs, Source, caption, parse_size, session_settings, two_motions};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    source: Source,
    #[command(flatten)]
    look: LookArgs,
    /// The diffusion film of the --action sample with --schedule: each sampling step's x~ beside
    /// its x^ (where projected), then the final motion.
    #[arg(long, requires = "action")]
    film: bool,
    /// Seconds of video for each sampling step of the film.
    #[arg(long, default_value_t = 0.2)]
    step_seconds: f32,
    /// Video size, WIDTHxHEIGHT (even sides).
    #[arg(long, default_value = "960x480")]
    size: String,
    /// Draw the projection's forces as arrows in the physics view at every frame (residual
    /// magenta, ground yellow, 0.8 m per body weight).
    #[arg(long, conflicts_with = "film")]
    forces: bool,
    /// Frames per second of the video (the motion plays in real time).
    #[arg(long, default_value_t = 30)]
    fps: u32,
    /// Output: .mp4 (H.264) or .gif.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(a: Args) -> Result<()> {
    crate::video::VideoFormat::of(&a.out)?;
    let (w, h) = parse_size(&a.size)?;
    crate::video::check(w, h, a.fps)?;
    if !(a.step_seconds.is_finite() && (0.02..=10.0).contains(&a.step_seconds)) {
        bail!("--step-seconds {}: must be 0.02-10", a.step_seconds);
    }
    let assets = Assets::load()?;
    let hu = &assets.humanoid;
    let segments: Vec<Segment> = if a.film {
        let action = a.source.action.clone().unwrap_or_default();
        let schedule: ProjectionSchedule = a.source.schedule.parse()?;
        let (model, mut denoiser) =
            physdiff::model::load_denoiser(&assets.dir, hu, physdiff::model::DENOISER_THREADS)?;
        let settings = session_settings(&a.source, &action, &schedule)?;
        let mut session = Session::new(&model, hu, settings)?;
        let history = session.run(&mut denoiser, &mut |_| true)?;
        diffusion_film(hu, &model.feature_space(), &history, a.step_seconds)?
    } else {
        let (left, right, [l, r], report) = two_motions(&a.source, &assets)?;
        if a.forces && report.is_none() {
            bail!(
                "--forces: the result of --schedule {} is not a projection's output",
                a.source.schedule
            );
        }
        let physics = FilmView {
            ghost: a.look.ghost.then(|| left.clone()),
            forces: report.filter(|_| a.forces),
            ..FilmView::new(Some(right), r, true)
        };
        let text = if a.look.caption {
            caption(
                &a.source,
                hu,
                &left,
                physics.motion.as_ref().unwrap_or(&left),
            )
        } else {
            String::new()
        };
        vec![side_by_side(
            FilmView::new(Some(left), l, false),
            physics,
            &text,
        )]
    };
    let total = frame_count(&segments, a.fps);
    let (device, queue) = headless_device()?;
    let font = std::fs::read(assets.dir.join("fonts/DejaVuSans.ttf"))?;
    let started = std::time::Instant::now();
    let mut progress = |done: usize, total: usize| {
        if done % 10 == 0 || done == total {
            eprint!("\rvideo: frame {done}/{total}");
            let _ = std::io::stderr().flush();
        }
    };
    let (frames, bytes) = write_video(
        &device,
        &queue,
        hu,
        &segments,
        ViewBodies::all_or_default(a.look.body),
        &a.out,
        (w, h),
        a.fps,
        &font,
        &mut progress,
    )?;
    eprintln!();
    debug_assert_eq!(frames, total);
    println!(
        "wrote {} ({w}x{h}, {frames} frames at {} fps, {:.1} s, {} KB) in {:.1} s",
        a.out.display(),
        a.fps,
        frames as f32 / a.fps as f32,
        bytes.div_ceil(1024),
        started.elapsed().as_secs_f32()
    );
    Ok(())
}
