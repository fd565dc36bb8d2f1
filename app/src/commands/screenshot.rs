//! `physdiff screenshot`: the viewer's two views of a motion, rendered offscreen to PNG without a
//! display: a file and its physics projection, or a sampled motion without and with projection.

use std::path::PathBuf;

use anyhow::{Result, bail};
use physdiff::assets::Assets;
use sim::Motion;

use crate::render::framing::pose_at;
use crate::render::offscreen::{ShotView, headless_device, render_views, save_png};
use crate::render::scene::ViewBodies;
use crate::render::scene::{ForceArrows, Look, scene};
use crate::render::{Camera, Meshes};
use crate::two_views::{LookArgs, Source, caption, parse_size, two_motions};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    source: Source,
    #[command(flatten)]
    look: LookArgs,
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

/// The camera that frames the roots of `motions` at `frame` from the viewer's default angle
/// ([`Camera::framing`]): the views share it, so a body that lags behind the other stays in sight.
fn camera_for(motions: &[&Motion], frame: usize) -> Camera {
    Camera::framing(motions.iter().filter_map(|m| pose_at(m, frame)))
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
    let bodies = ViewBodies::all_or_default(a.look.body);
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
                &Look {
                    ghost: (*contacts && a.look.ghost).then_some(&left),
                    contacts: *contacts,
                    forces: forces
                        .filter(|_| *contacts)
                        .map(|forces| ForceArrows { forces, mg }),
                    body: bodies.of(*contacts),
                },
            ),
            label: l.clone(),
        })
        .collect();
    let rgba = render_views(&device, &queue, hu, &views, w, h)?;
    let font = std::fs::read(assets.dir.join("fonts/DejaVuSans.ttf"))?;
    let caption: Vec<String> = a
        .look
        .caption
        .then(|| {
            format!(
                "{}   frame {}",
                caption(&a.source, hu, &left, &right),
                frame + 1
            )
        })
        .into_iter()
        .collect();
    save_png(rgba, (w, h), &labels, &caption, &font, &a.out)?;
    println!("wrote {} ({w}x{h}, frame {frame})", a.out.display());
    Ok(())
}
