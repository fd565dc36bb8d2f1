//! The message line: the outcome of what the user last asked for (an export, a file, a
//! screenshot, a video), in the bottom bar where the eye is, not in the scrolled side panel.

use eframe::egui;

use crate::viewer::command::Command;
use crate::viewer::run_state::Message;

/// Red for a failure, green for a success, with a button that dismisses it.
pub fn message_ui(ui: &mut egui::Ui, message: Option<&Message>, commands: &mut Vec<Command>) {
    let Some(m) = message else { return };
    let colour = if m.error {
        egui::Color32::from_rgb(255, 110, 110)
    } else {
        egui::Color32::from_rgb(140, 220, 140)
    };
    ui.horizontal_wrapped(|ui| {
        ui.colored_label(colour, &m.text);
        if ui
            .small_button("x")
            .on_hover_text("dismiss this message")
            .clicked()
        {
            commands.push(Command::Dismiss);
        }
    });
}
