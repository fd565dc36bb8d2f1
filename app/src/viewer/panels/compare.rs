//! The comparison of the pinned run with the current one: what each is, and per figure pinned,
//! now and the difference.

use eframe::egui;

use crate::viewer::pin::{Pinned, differences};
use crate::viewer::views::Views;

/// The pinned run's title, the figures side by side (pinned, now, now - pinned).
pub fn compare_ui(ui: &mut egui::Ui, pinned: &Pinned, now: &Views) {
    ui.strong("Compare (Unpin in the bottom bar drops it)");
    ui.label(format!("pinned (below): {}", pinned.title));
    ui.label(format!("now (above): {}", now.title));
    let cell = |v: Option<f32>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
    egui::Grid::new("compare")
        .num_columns(4)
        .striped(true)
        .show(ui, |ui| {
            for h in ["", "pinned", "now", "now - pinned"] {
                ui.strong(h);
            }
            ui.end_row();
            for (name, a, b, d) in differences(&pinned.views, now) {
                ui.label(name);
                ui.label(cell(a));
                ui.label(cell(b));
                let text = d.map_or("-".to_string(), |d| format!("{d:+.1}"));
                // Lower is better for every figure: green where now is lower.
                let colour = match d {
                    Some(d) if d < -0.05 => egui::Color32::from_rgb(40, 150, 60),
                    Some(d) if d > 0.05 => egui::Color32::from_rgb(190, 60, 60),
                    _ => ui.visuals().text_color(),
                };
                ui.colored_label(colour, text);
                ui.end_row();
            }
        });
}
