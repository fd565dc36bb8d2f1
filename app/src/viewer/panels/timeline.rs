//! The timeline: play and pause, the frame, speed, loop, camera follow, the ghost, "frame all",
//! pin and compare, presentation mode, the screenshot and the exports.

use eframe::egui;

use crate::viewer::command::Command;
use crate::viewer::playback::Playback;
use crate::viewer::run_state::RunState;
use crate::viewer::settings::{SHOT_SIDE, Settings};

/// The timeline row.
pub fn timeline_ui(
    ui: &mut egui::Ui,
    settings: &mut Settings,
    run: &RunState,
    playback: &mut Playback,
    commands: &mut Vec<Command>,
) {
    let len = run.frames_len();
    // Wrapped, so that everything fits in a 1280-pixel window.
    ui.horizontal_wrapped(|ui| {
        if ui
            .button(if playback.playing { "Pause" } else { "Play" })
            .on_hover_text("space")
            .clicked()
        {
            playback.playing = !playback.playing;
        }
        let mut f = playback.index();
        if ui
            .add(egui::Slider::new(&mut f, 0..=len - 1).text("frame"))
            .changed()
        {
            playback.frame = f as f32;
            playback.playing = false;
        }
        ui.label(format!("{:.2} s", playback.frame / 30.0));
        let label = ui.label("speed");
        egui::ComboBox::from_id_salt("speed")
            .selected_text(format!("{}x", settings.speed))
            .show_ui(ui, |ui| {
                for s in [0.25f32, 0.5, 1.0, 2.0] {
                    ui.selectable_value(&mut settings.speed, s, format!("{s}x"));
                }
            })
            .response
            .labelled_by(label.id);
        ui.checkbox(&mut settings.looping, "loop");
        ui.checkbox(&mut settings.follow, "follow");
        ui.checkbox(&mut settings.ghost, "ghost of x~")
            .on_hover_text("the kinematic motion drawn faintly inside the physics view");
        ui.checkbox(&mut settings.forces, "forces").on_hover_text(
            "arrows in the physics view: the residual force on the pelvis (magenta, the help no leg gives) and the ground's force on each foot from its centre of pressure (yellow); 0.8 m per body weight",
        );
        ui.checkbox(&mut settings.three_views, "x_t view").on_hover_text(
            "three views: the noisy input x_t of the step, the denoiser's estimate x~, the projection x^ (read left to right)",
        );
        if ui.button("Frame all").clicked() {
            frame_all(settings, run);
        }
        if run.pinned.is_none() {
            if ui
                .button("Pin")
                .on_hover_text(
                    "keep these views below the next runs, with the metrics' difference: pin end4space1, then show none of the same seed (the paper's Table 2), or pin the end schedule and show post1 (its Figure 6)",
                )
                .clicked()
            {
                commands.push(Command::Pin);
            }
        } else if ui.button("Unpin").on_hover_text("drop the pinned run").clicked() {
            commands.push(Command::Unpin);
        }
        ui.toggle_value(&mut settings.present, "Present").on_hover_text(
            "F5: presentation mode, for a projector: no side panel, everything larger, phys-err over the views (F5 or Esc to leave)",
        );
        if ui
            .button("Screenshot")
            .on_hover_text("P: a PNG of both views, rendered offscreen")
            .clicked()
        {
            commands.push(Command::Screenshot);
        }
        if let Some((done, total)) = run.video_progress() {
            ui.label(format!("video: frame {done}/{total}"));
        } else {
            if ui
                .button("Video")
                .on_hover_text("an .mp4 (H.264) of the views as shown, played once, at the screenshot size")
                .clicked()
            {
                commands.push(Command::WriteVideo { film: false });
            }
            if ui
                .button("Film")
                .on_hover_text("the diffusion film (.mp4): every sampling step's x~ beside its x^ where projected, then the final motion")
                .clicked()
            {
                commands.push(Command::WriteVideo { film: true });
            }
        }
        for ext in ["glb", "bvh"] {
            if ui
                .button(format!("Export .{ext}"))
                .on_hover_text(if ext == "glb" {
                    "glTF animation: the physics motion and the kinematic one 1 m to its right"
                } else {
                    "BVH of the physics motion (the kinematic one if there is none)"
                })
                .clicked()
            {
                commands.push(Command::Export(ext));
            }
        }
        ui.add(egui::DragValue::new(&mut settings.shot_size[0]).range(SHOT_SIDE))
            .accessible_name("screenshot width");
        ui.label("x");
        ui.add(egui::DragValue::new(&mut settings.shot_size[1]).range(SHOT_SIDE))
            .accessible_name("screenshot height");
        if ui.button("?").clicked() {
            commands.push(Command::ToggleHelp);
        }
        ui.label(format!("{:.0} fps", playback.fps_estimate));
    });
}

/// Points the camera at the middle of the shown motion's root path, far enough to see all of it.
fn frame_all(settings: &mut Settings, run: &RunState) {
    let Some(m) = &run.views.kinematic else {
        return;
    };
    let (mut lo, mut hi) = (
        glam::Vec3::splat(f32::INFINITY),
        glam::Vec3::splat(f32::NEG_INFINITY),
    );
    for p in &m.frames {
        lo = lo.min(p.root_pos);
        hi = hi.max(p.root_pos);
    }
    settings.follow = false;
    settings.camera.target = (lo + hi) / 2.0;
    settings.camera.distance = ((hi - lo).length() * 1.4).max(3.0);
}
