//! The step strip: one cell per sampling step, from noise (left) to clean (right); a click shows
//! the step, the row below turns its projection on or off (the run is recomputed from there),
//! and presets set a whole schedule.

use eframe::egui;
use physdiff::session::SessionSettings;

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
pub fn strip_ui(ui: &mut egui::Ui, s: &mut SessionSettings, run: &mut RunState) {
    let n = run.mask.len();
    let busy = run.busy();
    ui.horizontal(|ui| {
        ui.label("steps").on_hover_text("one cell per sampling step, from noise (left) to clean (right); click to show it. The row below turns projection at that step on or off: a projection replaces x~ by x^ before the next step.");
        ui.label("preset");
        for (label, text) in PRESETS {
            if ui.add_enabled(!busy, egui::Button::new(label).small()).clicked() {
                run.preset(s, text);
            }
        }
        ui.label(format!("schedule: {}", s.schedule));
    });
    let width = ((ui.available_width() - 110.0) / n.max(1) as f32 - 1.0).clamp(3.0, 22.0);
    let select = show_row_ui(ui, n, run.selected, width);
    let toggle = projection_row_ui(ui, &run.mask, !run.busy(), width);
    if let Some(k) = select {
        run.clip = None;
        run.show_step(k, &s.projection);
    }
    if let Some(k) = toggle {
        run.toggle_step(s, k);
    }
}

/// One cell per step and one for the end; the clicked one.
fn show_row_ui(ui: &mut egui::Ui, n: usize, selected: usize, width: f32) -> Option<usize> {
    let mut select = None;
    ui.horizontal(|ui| {
        ui.spacing_mut().item_spacing.x = 1.0;
        ui.label("show ");
        for k in 0..=n {
            let fill = if k == selected {
                egui::Color32::from_rgb(60, 110, 200)
            } else {
                egui::Color32::from_gray(90)
            };
            let end = k == n;
            let b = egui::Button::new(if end { "end" } else { "" })
                .fill(fill)
                .min_size(egui::vec2(if end { 30.0 } else { width }, 16.0));
            let name = if end {
                "show the final motion".to_string()
            } else {
                format!("show step {}", k + 1)
            };
            let r = ui.add(b);
            r.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, &name));
            let r = r.on_hover_text(if end {
                "the final motion".to_string()
            } else {
                format!("step {}: t = {}", k + 1, n - 1 - k)
            });
            if r.clicked() {
                select = Some(k);
            }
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
            let fill = if on {
                egui::Color32::from_rgb(230, 140, 30)
            } else {
                egui::Color32::from_gray(50)
            };
            let r = ui.add_enabled(
                enabled,
                egui::Button::new("")
                    .fill(fill)
                    .min_size(egui::vec2(width, 12.0)),
            );
            let name = format!("projection at step {}", k + 1);
            r.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, enabled, &name));
            if r.on_hover_text(format!(
                "projection at t = {}: {}",
                n - 1 - k,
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
