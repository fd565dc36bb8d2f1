//! How the views look and where their pictures go: the body (the mannequin, the simulated bodies
//! or both, for the kinematic and the physics views apart), the camera's fixed angles and the
//! output folder of screenshots, videos and exports.

use crate::render::Camera;
use crate::render::framing::Angle;
use crate::render::scene::{BodyStyle, ViewBodies};

/// The body rows, the camera angles and the output folder (all persisted with the settings).
pub fn look_ui(
    ui: &mut egui::Ui,
    bodies: &mut ViewBodies,
    camera: &mut Camera,
    dir: &mut String,
    caption: &mut bool,
) {
    egui::Grid::new("look").num_columns(2).show(ui, |ui| {
        style_row_ui(ui, "body (x~, x_t)", "body-kinematic", &mut bodies.kinematic);
        style_row_ui(ui, "body (physics)", "body-physics", &mut bodies.physics);
        angle_row_ui(ui, camera);
        output_row_ui(ui, dir);
        ui.label("pictures");
        ui.checkbox(caption, "caption").on_hover_text(
            "screenshots and videos get a line at the bottom: what is shown, the frame, the phys-err of x~ and x^",
        );
        ui.end_row();
    });
}

/// Where screenshots, videos and exports are written (empty: the working directory).
fn output_row_ui(ui: &mut egui::Ui, dir: &mut String) {
    let label = ui.label("output folder").on_hover_text(
        "where Screenshot, Video, Film and Export write their files; empty: the folder physdiff was started in",
    );
    ui.add(
        egui::TextEdit::singleline(dir)
            .hint_text("the working directory")
            .desired_width(150.0),
    )
    .labelled_by(label.id);
    ui.end_row();
}

/// Buttons that turn the camera to a fixed angle (world axes: they do not drift).
fn angle_row_ui(ui: &mut egui::Ui, camera: &mut Camera) {
    ui.label("camera").on_hover_text(
        "fixed angles: three-quarter (front right, above), side (from the character's right), front; drag a view to orbit",
    );
    ui.horizontal(|ui| {
        for angle in Angle::ALL {
            let (yaw, pitch) = angle.yaw_pitch();
            let on = (camera.yaw - yaw).abs() < 1e-4 && (camera.pitch - pitch).abs() < 1e-4;
            if ui.selectable_label(on, angle.label()).clicked() {
                camera.yaw = yaw;
                camera.pitch = pitch;
            }
        }
    });
    ui.end_row();
}

fn style_row_ui(ui: &mut egui::Ui, label: &str, id: &str, style: &mut BodyStyle) {
    let label = ui.label(label).on_hover_text(
        "mannequin: a skinned surface on the skeleton; simulated bodies: the capsules, spheres and boxes the physics simulates; both: the bodies with the mannequin faintly over them",
    );
    egui::ComboBox::from_id_salt(id)
        .selected_text(style.label())
        .show_ui(ui, |ui| {
            for s in BodyStyle::ALL {
                ui.selectable_value(style, s, s.label());
            }
        })
        .response
        .labelled_by(label.id);
    ui.end_row();
}
