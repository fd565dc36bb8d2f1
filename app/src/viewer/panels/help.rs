//! The help window: keys and what x_t, x~ and x^ are.

use eframe::egui;

/// The help window, while `open`.
pub fn help_ui(ui: &mut egui::Ui, open: &mut bool) {
    egui::Window::new("Keys and ideas").open(open).show(ui.ctx(), |ui| {
        ui.label("space: play / pause    left / right: one frame    up / down: next / previous sampling step");
        ui.label("P: screenshot (PNG, rendered offscreen)    H or F1: this help");
        ui.label("drag: orbit    right-drag: pan    scroll: zoom");
        ui.separator();
        ui.label("x_t: the noisy motion at diffusion step t (pure noise at the first step).");
        ui.label("x~: the denoiser's estimate of the clean motion from x_t (left view).");
        ui.label("x^: the projection of x~: what a simulated humanoid does when it tries to imitate it (right view).");
        ui.label("A projection step feeds x^ instead of x~ into the next sampling step; that is PhysDiff.");
        ui.label("Red: below the ground. Blue bar: the gap under a floating body. Green: a foot in contact; orange: sliding. Cyan (in the kinematic view): a heel or toe the model says stands.");
    });
}
