//! Videos of the views: a motion beside its projection (or a sample without and with projection),
//! and the diffusion film (every sampling step's x~, with x^ at projected steps, then the final
//! motion played). A film is a list of [`Segment`]s; each is rendered offscreen frame by frame,
//! labelled (view labels, the step and sigma, a frame counter) and encoded by
//! [`crate::video::VideoWriter`].

use std::path::Path;

use anyhow::Result;
use physdiff::pipeline::FeatureSpace;
use sampler::History;
use sim::physics::ProjectionReport;
use sim::{Humanoid, Motion};

use super::offscreen::{Offscreen, ShotView, draw_labels};
use super::scene::{ForceArrows, Look, ViewBodies, scene};
use super::{Camera, Meshes};
use crate::video::VideoWriter;

/// One view of a segment: its motion (none: an empty view, e.g. an unprojected step's x^), its
/// label, and whether foot contacts are marked.
#[derive(Debug, Clone)]
pub struct FilmView {
    /// The motion shown.
    pub motion: Option<Motion>,
    /// Written in the view's corner.
    pub label: String,
    /// Mark foot contacts (the physics views).
    pub contacts: bool,
    /// Drawn translucent inside the view (the kinematic reference of a physics view).
    pub ghost: Option<Motion>,
    /// The projection that made the motion: its forces drawn as arrows at each frame.
    pub forces: Option<ProjectionReport>,
}

impl FilmView {
    /// A view of `motion` without ghost or forces.
    pub fn new(motion: Option<Motion>, label: String, contacts: bool) -> Self {
        Self {
            motion,
            label,
            contacts,
            ghost: None,
            forces: None,
        }
    }
}

/// A stretch of video: views side by side playing from `start` (seconds into their motions) for
/// `seconds`, with a caption line.
#[derive(Debug, Clone)]
pub struct Segment {
    /// The views, left to right.
    pub views: Vec<FilmView>,
    /// Where in the motions it starts (s).
    pub start: f32,
    /// How long it lasts (s of video).
    pub seconds: f32,
    /// The caption at the bottom (the frame counter is added).
    pub caption: String,
    /// The first view whose root the camera frames: it frames this one and those after it
    /// ([`Camera::framing`]; the noisy `x_t` before them is left out, its decoded root wanders).
    pub follow: usize,
}

/// Two views played once from the start: `left` beside `right`.
pub fn side_by_side(left: FilmView, right: FilmView, caption: &str) -> Segment {
    played(vec![left, right], caption)
}

/// `views` side by side, played once from the start (as long as the first motion).
pub fn played(views: Vec<FilmView>, caption: &str) -> Segment {
    let frames = views
        .iter()
        .find_map(|v| v.motion.as_ref())
        .map_or(1, |m| m.frames.len());
    Segment {
        views,
        start: 0.0,
        seconds: frames as f32 / 30.0,
        caption: caption.into(),
        follow: 0,
    }
}

/// The diffusion film of `history`: each sampling step for `step_seconds` (x~ of the step beside
/// x^ where it was projected, the step's number and sigma in the caption; the motions keep
/// playing from step to step), then the final motion played once beside the last step's x~.
pub fn diffusion_film(
    h: &Humanoid,
    space: &FeatureSpace,
    history: &History,
    step_seconds: f32,
) -> Result<Vec<Segment>> {
    let n = history.steps.len();
    let mut segments = Vec::with_capacity(n + 1);
    let mut clock = 0.0;
    let mut last_kin = None;
    for (k, st) in history.steps.iter().enumerate() {
        let kin = space.motion(h, &st.denoised)?;
        let phys = match &st.projected {
            Some(p) => Some(space.motion(h, p)?),
            None => None,
        };
        let projected = phys.is_some();
        segments.push(Segment {
            views: vec![
                FilmView::new(
                    Some(kin.clone()),
                    "x~ (the denoiser's estimate)".into(),
                    false,
                ),
                FilmView::new(
                    phys,
                    if projected {
                        "x^ (physics projection, fed back)".into()
                    } else {
                        "x^: not projected at this step".into()
                    },
                    true,
                ),
            ],
            start: clock,
            seconds: step_seconds,
            follow: 0,
            caption: format!(
                "step {} of {n}   sigma = {:.3}   {}",
                k + 1,
                st.sigma,
                if projected { "PROJECTED" } else { "" }
            ),
        });
        clock += step_seconds;
        last_kin = Some(kin);
    }
    let result = space.motion(h, &history.result)?;
    segments.push(side_by_side(
        FilmView::new(last_kin, "x~ of the last step".into(), false),
        FilmView::new(
            Some(result),
            format!("final motion ({})", history.schedule),
            true,
        ),
        "the final motion",
    ));
    Ok(segments)
}

/// Video frames of `segments` at `fps`.
pub fn frame_count(segments: &[Segment], fps: u32) -> usize {
    segments
        .iter()
        .map(|s| ((s.seconds * fps as f32).round() as usize).max(1))
        .sum()
}

/// Renders `segments` at `width` x `height` and `fps` into `path` (.mp4 or .gif, atomically),
/// the bodies drawn as `bodies` says (a view that marks contacts is a physics view);
/// `progress(done, total)` is called after every frame. Returns the frames and the file's bytes.
#[allow(clippy::too_many_arguments)]
pub fn write_video(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    h: &Humanoid,
    segments: &[Segment],
    bodies: ViewBodies,
    path: &Path,
    (width, height): (u32, u32),
    fps: u32,
    font: &[u8],
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(usize, u64)> {
    let mut writer = VideoWriter::new(path, width, height, fps)?;
    let meshes = Meshes::of(h);
    let mg = sim::physics::projection::weight(h);
    let mut offscreen = Offscreen::new(device, h, width, height);
    let total = frame_count(segments, fps);
    for seg in segments {
        let count = ((seg.seconds * fps as f32).round() as usize).max(1);
        for i in 0..count {
            let t = seg.start + i as f32 / fps as f32;
            // Frames are counted on the first framed view's motion.
            let lead = seg
                .views
                .get(seg.follow)
                .and_then(|v| v.motion.as_ref())
                .or_else(|| seg.views.iter().find_map(|v| v.motion.as_ref()));
            // The camera frames the roots of the views' motions (unsmoothed: a film's motions
            // loop and change from step to step, and a lagging camera would lose them).
            let index = |m: &Motion| ((t * 30.0) as usize) % m.frames.len().max(1);
            let cam = Camera::framing(
                seg.views
                    .iter()
                    .skip(seg.follow)
                    .filter_map(|v| v.motion.as_ref())
                    .filter_map(|m| m.frames.get(index(m))),
            );
            let views: Vec<ShotView> = seg
                .views
                .iter()
                .map(|v| ShotView {
                    camera: cam,
                    list: v
                        .motion
                        .as_ref()
                        .map(|m| {
                            let forces = v.forces.as_ref().and_then(|r| r.forces_at(index(m)));
                            let look = Look {
                                ghost: v.ghost.as_ref(),
                                contacts: v.contacts,
                                forces: forces.map(|forces| ForceArrows { forces, mg }),
                                body: bodies.of(v.contacts),
                            };
                            scene(h, meshes, m, index(m), &look)
                        })
                        .unwrap_or_default(),
                    label: v.label.clone(),
                })
                .collect();
            let rgba = offscreen.render(device, queue, &views)?;
            let labels: Vec<String> = views.iter().map(|v| v.label.clone()).collect();
            let frame = lead.map_or(0, index);
            let len = lead.map_or(1, |m| m.frames.len());
            let lines = [format!("{}   frame {}/{len}", seg.caption, frame + 1)];
            let pixmap = draw_labels(rgba, width, height, &labels, &lines, font)?;
            writer.push(pixmap.data())?;
            progress(writer.frames(), total);
        }
    }
    let frames = writer.frames();
    let bytes = writer.finish()?;
    Ok((frames, bytes))
}
