//! The step strip: one cell per sampling step, from noise (left) to clean (right); a click shows
//! the step, the row below turns its projection on or off (the run is recomputed from there),
//! and presets set a whole schedule.

use eframe::egui;
use physdiff::session::SessionSettings;

use crate::viewer::command::Command;
use crate::viewer::run_state::RunState;

/// The presets, their buttons' labels and schedules.
const PRESETS: [(&str, &str); 6] = [
    ("none", "none"),
    ("end4space1 (paper)", "end4space1"),
    ("uniform4", "uniform4"),
    ("start3end1", "start3end1"),
    ("post-processing", "post1"),
    ("all", "all"),
];

/// The presets, the "show" row and the "proj" row.
pub fn strip_ui(
    ui: &mut egui::Ui,
    s: &SessionSettings,
    run: &RunState,
    commands: &mut Vec<Command>,
) {
    let n = run.mask.len();
    let busy = run.busy();
    ui.horizontal(|ui| {
        ui.label("steps").on_hover_text("one cell per sampling step, from noise (left) to clean (right); click to show it. The row below turns projection at that step on or off: a projection replaces x~ by x^ before the next step.");
        ui.label("preset");
        for (label, text) in PRESETS {
            if ui.add_enabled(!busy, egui::Button::new(label).small()).clicked() {
                commands.push(Command::Preset(text));
            }
        }
        ui.label(format!("schedule: {}", s.schedule));
    });
    step_line_ui(ui, run);
    let width = ((ui.available_width() - 110.0) / n.max(1) as f32 - 1.0).clamp(3.0, 22.0);
    let select = show_row_ui(ui, n, run.selected, width);
    let toggle = projection_row_ui(ui, &run.mask, !run.busy(), width);
    if let Some(k) = select {
        commands.push(Command::SelectStep(k));
    }
    if let Some(k) = toggle {
        commands.push(Command::ToggleStep(k));
    }
}

/// "What happens at this step", in words: the noise level, whether x^ replaces x~ before the next
/// step, and the phys-err of both.
fn step_line_ui(ui: &mut egui::Ui, run: &RunState) {
    let v = &run.views;
    let text = match (v.step, &run.clip) {
        (_, Some((name, _))) => {
            format!("{name}: a motion shown beside its projection, no diffusion")
        }
        (None, None) => format!("{}: what sampling produced", v.title),
        (Some(s), None) => {
            let e = run.step_errors.get(s.k).copied();
            let kin = e.map_or("-".into(), |e| format!("{:.1} mm", e.0));
            let what = if s.projected {
                let phys = e
                    .and_then(|e| e.1)
                    .map_or("-".into(), |p| format!("{p:.1} mm"));
                format!(
                    "projected: the simulation's x^ replaces x~ before the next step (phys-err x~ {kin} -> x^ {phys})"
                )
            } else {
                format!(
                    "not projected: x~ goes on to the next step as it is (phys-err x~ {kin}; x^ is a preview)"
                )
            };
            format!(
                "step {} of {}: noise sigma = {:.3} (the model's training timestep {}); {what}",
                s.k + 1,
                s.steps,
                s.sigma,
                s.t
            )
        }
    };
    // One line, never wrapped (the rows below must not move when the numbers arrive): cut with
    // an ellipsis where the panel is narrow, the whole text on hover.
    ui.add(egui::Label::new(text).truncate());
}

/// A step cell: a square-cornered rectangle (a CPU renderer pays per triangle, and a rounded
/// button is about ten times the triangles of a plain one) that reads as a button to AccessKit.
fn cell_ui(
    ui: &mut egui::Ui,
    size: egui::Vec2,
    fill: egui::Color32,
    name: &str,
    enabled: bool,
) -> egui::Response {
    let sense = if enabled {
        egui::Sense::click()
    } else {
        egui::Sense::hover()
    };
    let (rect, r) = ui.allocate_exact_size(size, sense);
    r.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, enabled, name));
    if ui.is_rect_visible(rect) {
        let fill = if r.hovered() && enabled {
            fill.gamma_multiply(1.4)
        } else {
            fill
        };
        ui.painter().rect_filled(rect, 0.0, fill);
    }
    r
}

/// One cell per step and one for the end; the clicked one.
fn show_row_ui(ui: &mut egui::Ui, n: usize, selected: usize, width: f32) -> Option<usize> {
    let mut select = None;
    ui.horizontal(|ui| {
        ui.spacing_mut().item_spacing.x = 1.0;
        ui.label("show ");
        for k in 0..n {
            let fill = if k == selected {
                egui::Color32::from_rgb(60, 110, 200)
            } else {
                egui::Color32::from_gray(90)
            };
            let r = cell_ui(
                ui,
                egui::vec2(width, 16.0),
                fill,
                &format!("show step {}", k + 1),
                true,
            );
            if r.on_hover_text(format!("show step {} of {n}", k + 1))
                .clicked()
            {
                select = Some(k);
            }
        }
        let end = egui::Button::new("end")
            .fill(if selected >= n {
                egui::Color32::from_rgb(60, 110, 200)
            } else {
                egui::Color32::from_gray(90)
            })
            .min_size(egui::vec2(30.0, 16.0));
        let r = ui.add(end);
        r.widget_info(|| {
            egui::WidgetInfo::labeled(egui::Role::Button, true, "show the final motion")
        });
        if r.on_hover_text("the final motion").clicked() {
            select = Some(n);
        }
    });
    select
}

/// One toggle per step; the clicked one.
fn projection_row_ui(ui: &mut egui::Ui, mask: &[bool], enabled: bool, width: f32) -> Option<usize> {
    let n = mask.len();
    let mut toggle = None;
    ui.horizontal(|ui| {
        ui.spacing_mut().item_spacing.x = 1.0;
        ui.label("proj ");
        for (k, &on) in mask.iter().enumerate() {
            let fill = match (on, enabled) {
                (true, true) => egui::Color32::from_rgb(230, 140, 30),
                (true, false) => egui::Color32::from_rgb(150, 100, 45),
                (false, _) => egui::Color32::from_gray(50),
            };
            let name = format!("projection at step {}", k + 1);
            let r = cell_ui(ui, egui::vec2(width, 12.0), fill, &name, enabled);
            if r.on_hover_text(format!(
                "projection at step {} of {n}: {}",
                k + 1,
                if on { "on" } else { "off" }
            ))
            .clicked()
            {
                toggle = Some(k);
            }
        }
    });
    toggle
}
