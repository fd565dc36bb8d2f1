//! The metrics panel: penetrate, float, skate and phys-err of both views, tracking and resets of
//! the projection, and two plots (phys-err across sampling steps, the lowest point over frames).

use eframe::egui;

use crate::viewer::run_state::StepErrors;
use crate::viewer::views::Views;

/// The metrics table of the two views.
pub fn metrics_ui(ui: &mut egui::Ui, views: &Views) {
    ui.strong(&views.title);
    egui::Grid::new("metrics")
        .num_columns(3)
        .striped(true)
        .show(ui, |ui| {
            ui.label("mm");
            ui.label("x~ kinematic")
                .on_hover_text("x~: the denoiser's estimate of the clean motion at this step");
            ui.label(if views.preview {
                "x^ physics (preview)"
            } else {
                "x^ physics"
            })
            .on_hover_text(
                "x^: what the simulated humanoid did when it tried to imitate x~ (the projection)",
            );
            ui.end_row();
            let (k, p) = (views.kin_shown, views.phys_shown);
            for (name, a, b) in [
                ("penetrate", k.metrics.penetrate_mm, p.metrics.penetrate_mm),
                ("float", k.metrics.float_mm, p.metrics.float_mm),
                ("skate", k.metrics.skate_mm, p.metrics.skate_mm),
                ("phys-err", k.metrics.phys_err_mm, p.metrics.phys_err_mm),
            ] {
                ui.label(name);
                ui.label(format!("{a:.2}"));
                ui.label(if views.physics.is_some() {
                    format!("{b:.2}")
                } else {
                    "-".into()
                });
                ui.end_row();
            }
            ui.label("tracking");
            ui.label("");
            ui.label(p.tracking_mm.map_or("-".into(), |t| format!("{t:.1}")));
            ui.end_row();
            ui.label("resets");
            ui.label("");
            ui.label(p.resets.map_or("-".into(), |r| r.to_string()));
            ui.end_row();
        });
}

/// Phys-err of x~ and x^ across the sampling steps, and the lowest point of both views over the
/// frames.
pub fn plots_ui(ui: &mut egui::Ui, step_errors: &StepErrors, views: &Views) {
    use egui_plot::{Legend, Line, Plot, PlotPoints, Points};
    ui.label("phys-err (mm) across sampling steps");
    let kin: PlotPoints = step_errors
        .iter()
        .enumerate()
        .filter(|(_, e)| e.0.is_finite())
        .map(|(k, e)| [k as f64, f64::from(e.0)])
        .collect();
    let proj: PlotPoints = step_errors
        .iter()
        .enumerate()
        .filter_map(|(k, e)| e.1.map(|p| [k as f64, f64::from(p)]))
        .collect();
    Plot::new("steps_plot")
        .height(120.0)
        // No filled background: on a CPU renderer the two plots' frames cost about 6 fps.
        .show_background(false)
        .legend(Legend::default())
        .show(ui, |p| {
            p.line(Line::new("x~", kin));
            p.points(Points::new("x^", proj).radius(3.0));
        });
    ui.label("lowest point (mm) over frames");
    let k = PlotPoints::from(views.lows[0].clone());
    let p = PlotPoints::from(views.lows[1].clone());
    Plot::new("low_plot")
        .height(120.0)
        // No filled background: on a CPU renderer the two plots' frames cost about 6 fps.
        .show_background(false)
        .legend(Legend::default())
        .show(ui, |pl| {
            pl.line(Line::new("x~", k));
            pl.line(Line::new("x^", p));
        });
}
