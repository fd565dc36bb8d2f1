//! The viewer's screenshot button (and key P): the views shown (two or three) at the current frame, rendered
//! offscreen at the chosen size into a PNG in the output folder (the working directory unless set).

use std::path::PathBuf;

use anyhow::{Result, anyhow};
use eframe::egui_wgpu::RenderState;

use super::camera::view_camera;
use super::run_state::RunState;
use super::settings::Settings;
use super::views::View;
use crate::render::Meshes;
use crate::render::offscreen::{ShotView, render_views, save_png};
use crate::render::scene::{ForceArrows, Look, scene};

/// Renders the shown views of `run` at `frame` and writes `physdiff-<action>-seed<S>-frame<F>.png`.
pub fn save_screenshot(
    rs: &RenderState,
    run: &RunState,
    settings: &Settings,
    meshes: Meshes,
    frame: usize,
) -> Result<PathBuf> {
    let a = run
        .assets
        .as_ref()
        .ok_or_else(|| anyhow!("no assets for a screenshot"))?;
    let views = &run.views;
    let mg = sim::physics::projection::weight(&a.humanoid);
    let [w, h] = settings.shot_size;
    // No empty x_t panel: at the final motion (no step shown) the picture has two views.
    let shown = views.shown(settings.three_views && views.noisy.is_some());
    let aspect = w as f32 / shown.len() as f32 / h.max(1) as f32;
    let shots: Vec<ShotView> = shown
        .into_iter()
        .map(|(m, label, kind)| {
            let physics = kind == View::Physics;
            let ghost = (physics && settings.ghost)
                .then_some(views.kinematic.as_ref())
                .flatten();
            ShotView {
                camera: view_camera(&a.humanoid, views, settings, kind, frame, aspect),
                list: m
                    .map(|m| {
                        let forces = (physics && settings.forces)
                            .then(|| views.forces_at(frame))
                            .flatten()
                            .map(|forces| ForceArrows { forces, mg });
                        let look = Look {
                            ghost,
                            contacts: physics,
                            forces,
                            body: settings.body.of(physics),
                        };
                        scene(&a.humanoid, meshes, m, frame, &look)
                    })
                    .unwrap_or_default(),
                label: label.into(),
            }
        })
        .collect();
    let s = &settings.session;
    let path = settings
        .output_folder()
        .join(format!("physdiff-{}-frame{frame}.png", s.stem()));
    let rgba = render_views(&rs.device, &rs.queue, &a.humanoid, &shots, w, h)?;
    let font = std::fs::read(a.dir.join("fonts/DejaVuSans.ttf"))?;
    let labels: Vec<String> = shots.iter().map(|v| v.label.clone()).collect();
    let caption: Vec<String> = settings
        .caption
        .then(|| caption_line(views, frame))
        .into_iter()
        .collect();
    save_png(rgba, (w, h), &labels, &caption, &font, &path)?;
    Ok(path)
}

/// The caption of a picture of the viewer: what the views show (their title: the run's action,
/// style, schedule and step, or the file), the frame, and the phys-err of x~ and x^.
pub fn caption_line(views: &super::views::Views, frame: usize) -> String {
    let (k, p) = (
        views.kin_shown.metrics.phys_err_mm,
        views.phys_shown.metrics.phys_err_mm,
    );
    format!(
        "{}   frame {}   phys-err x~ {k:.1} mm, x^ {p:.1} mm",
        views.title,
        frame + 1
    )
}
