//! The metrics panel: penetrate, float, skate and phys-err of both views, tracking and resets of
//! the projection, and three plots (phys-err across sampling steps, the lowest point over frames,
//! what carried the body over frames: the residual force against its budget and the ground).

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

/// Phys-err of x~ and x^ across the sampling steps, the lowest point of both views over the
/// frames, and the projection's residual and ground forces (body weights) over the frames with
/// the residual budget `budget` (mg) and the frame shown `frame`.
pub fn plots_ui(
    ui: &mut egui::Ui,
    step_errors: &StepErrors,
    views: &Views,
    mg: f32,
    budget: f32,
    frame: usize,
) {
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
    forces_plot_ui(ui, views, mg, budget, frame);
}

/// What carried the body in the projection, per frame: the residual force `|F_r| / (m g)` (the
/// help no leg gives, kept under its budget), its torque `|T_r| / (m g 1 m)` and the ground's
/// `|sum F_ground| / (m g)`.
fn forces_plot_ui(ui: &mut egui::Ui, views: &Views, mg: f32, budget: f32, frame: usize) {
    use egui_plot::{HLine, Legend, Line, Plot, PlotPoints, VLine};
    let Some(r) = views.report.as_ref() else {
        ui.label("forces over frames: once the projection is known");
        return;
    };
    ui.label(format!(
        "what carried the body (mg, m g m): residual {:.0} % of the impulse, its moment counted",
        r.residual_share * 100.0
    ))
    .on_hover_text(
        "per frame, the residual force on the pelvis (magenta: no leg makes it), its torque in m g m (violet) and the ground's force on the feet (yellow), in body weights; the dashed line is the residual budget",
    );
    let [residual, ground, moment] = crate::viewer::views::force_curves(r, mg);
    Plot::new("forces_plot")
        .height(120.0)
        .show_background(false)
        .legend(Legend::default())
        .include_y(0.0)
        .show(ui, |pl| {
            pl.line(
                Line::new("residual", PlotPoints::from(residual))
                    .color(egui::Color32::from_rgb(200, 30, 180)),
            );
            pl.line(
                Line::new("residual moment (m g m)", PlotPoints::from(moment))
                    .color(egui::Color32::from_rgb(130, 90, 230)),
            );
            pl.line(
                Line::new("ground", PlotPoints::from(ground))
                    .color(egui::Color32::from_rgb(220, 170, 0)),
            );
            pl.hline(
                HLine::new("budget", f64::from(budget))
                    .color(egui::Color32::from_rgb(200, 30, 180))
                    .style(egui_plot::LineStyle::dashed_loose()),
            );
            pl.vline(
                VLine::new("frame", frame as f64)
                    .color(egui::Color32::from_gray(200))
                    .width(1.5),
            );
        });
}
