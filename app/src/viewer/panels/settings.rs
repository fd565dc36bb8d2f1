//! The settings panel: what to sample (action, style, seed, length, steps, guidance, eta,
//! residual budget), the run controls and the status; and any motion shown without diffusion.

use std::path::PathBuf;

use eframe::egui;
use physdiff::session::{RootFollow, SessionSettings};

use crate::viewer::actions::{display_name, grouped};
use crate::viewer::command::Command;
use crate::viewer::run_state::RunState;

/// The window's title and what it is, over the side panel.
pub fn title_ui(ui: &mut egui::Ui) {
    ui.heading("physdiff");
    ui.label("PhysDiff: diffusion with a physics projection inside the loop.");
}

/// The sampling settings and the run controls; a changed setting starts a new run.
pub fn settings_ui(
    ui: &mut egui::Ui,
    s: &mut SessionSettings,
    run: &RunState,
    commands: &mut Vec<Command>,
) {
    lecture_ui(ui, run.busy(), commands);
    let mut rerun = false;
    egui::Grid::new("settings").num_columns(2).show(ui, |ui| {
        rerun |= condition_rows_ui(ui, s, run, commands);
        rerun |= sampling_rows_ui(ui, s, run.length_range());
        rerun |= physics_rows_ui(ui, s);
    });
    for m in clamp_typed(s, run.length_range()) {
        commands.push(Command::Warn(m));
        rerun = true;
    }
    if rerun {
        commands.push(Command::Rerun);
    }
    run_controls_ui(ui, run, commands);
}

/// The lecture examples' menu: one runs a curated sample that shows the paper's point.
fn lecture_ui(ui: &mut egui::Ui, busy: bool, commands: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        let label = ui.label("lecture example");
        ui.add_enabled_ui(!busy, |ui| {
            egui::ComboBox::from_id_salt("lecture")
                .selected_text("pick one")
                .show_ui(ui, |ui| {
                    for (i, e) in physdiff::lecture::EXAMPLES.iter().enumerate() {
                        if ui.selectable_label(false, e.title).on_hover_text(e.point).clicked() {
                            commands.push(Command::Example(i));
                        }
                    }
                })
                .response
                .labelled_by(label.id)
                .on_hover_text(
                    "curated samples where physics inside the loop visibly helps: each runs end4space1; pin it and press the preset none to compare",
                );
        });
    });
}

/// The settings grid's rows of what is sampled: action, style, seed; `true` when one changed. A
/// typed seed that is not a number is refused and said (a [`Command::Warn`]).
fn condition_rows_ui(
    ui: &mut egui::Ui,
    s: &mut SessionSettings,
    run: &RunState,
    commands: &mut Vec<Command>,
) -> bool {
    let classes = run.classes().to_vec();
    let styles = run.styles().to_vec();
    let mut rerun = false;
    let label = ui.label("action");
    egui::ComboBox::from_id_salt("action")
        .selected_text(display_name(&s.action))
        .height(420.0)
        .show_ui(ui, |ui| {
            for (group, members) in grouped(&classes) {
                ui.weak(group);
                for c in members {
                    let name = display_name(&c);
                    rerun |= ui.selectable_value(&mut s.action, c, name).changed();
                }
            }
        })
        .response
        .labelled_by(label.id);
    ui.end_row();
    if !styles.is_empty() {
        let label = ui.label("style").on_hover_text(
            "how the action is performed (the Bandai-Namco styles); any style: the model's \
             null style, whatever the data had most of",
        );
        egui::ComboBox::from_id_salt("style")
            .selected_text(s.style.as_deref().unwrap_or("any style"))
            .show_ui(ui, |ui| {
                rerun |= ui
                    .selectable_value(&mut s.style, None, "any style")
                    .changed();
                for t in &styles {
                    rerun |= ui
                        .selectable_value(&mut s.style, Some(t.clone()), t)
                        .changed();
                }
            })
            .response
            .labelled_by(label.id);
        ui.end_row();
    }
    let label = ui.label("seed");
    let refused = std::cell::RefCell::new(None);
    rerun |= ui
        .add(egui::DragValue::new(&mut s.seed).custom_parser(|text| {
            let seed = parse_seed(text);
            if seed.is_none() {
                refused.replace(Some(text.trim().to_string()));
            }
            seed
        }))
        .labelled_by(label.id)
        .changed();
    if let Some(text) = refused.into_inner() {
        commands.push(Command::Warn(format!(
            "seed {text:?} is not a whole number from 0: kept {}",
            s.seed
        )));
    }
    ui.end_row();
    rerun
}

/// A typed seed: a whole number from 0 (as `f64`, DragValue's number), else `None`.
fn parse_seed(text: &str) -> Option<f64> {
    text.trim().parse::<u64>().ok().map(|v| v as f64)
}

/// The settings grid's rows of the sampler: frames, steps, guidance, eta, whether the legs carry
/// the root; `true` when a drag ended or the box was ticked.
fn sampling_rows_ui(ui: &mut egui::Ui, s: &mut SessionSettings, range: [usize; 2]) -> bool {
    let [shortest, longest] = range;
    let mut rerun = false;
    let p = &mut s.sampling;
    rerun |= slider_row_ui(
        ui,
        "frames",
        &format!("length at 30 fps (the model's range: {shortest}-{longest})"),
        // Typed values are not clamped by the sliders but by `clamp_typed`, which says so.
        egui::Slider::new(&mut p.frames, shortest..=longest).clamping(egui::SliderClamping::Never),
    );
    rerun |= slider_row_ui(
        ui,
        "steps",
        "sampling steps S (the noise schedule respaced)",
        egui::Slider::new(&mut p.steps, 5..=100).clamping(egui::SliderClamping::Never),
    );
    rerun |= slider_row_ui(
        ui,
        "guidance",
        "classifier-free guidance scale w",
        egui::Slider::new(&mut p.guidance, 0.0..=5.0).clamping(egui::SliderClamping::Never),
    );
    rerun |= slider_row_ui(
        ui,
        "eta",
        "the paper's eta: 0 = DDPM-like (fresh noise), 1 = deterministic DDIM",
        egui::Slider::new(&mut p.eta, 0.0..=1.0).clamping(egui::SliderClamping::Never),
    );
    rerun |= checkbox_row_ui(
        ui,
        "legs carry root",
        "when on, the body moves only as far as its standing feet take it: the root's \
         velocity is read off the legs in the result and in every projected step (the \
         model's own root moves faster than its legs step, and its feet glide); off, the \
         model's root velocity as it is",
        &mut p.carry_root,
    );
    rerun
}

/// Typed values outside what a run accepts, brought into it: the length into the model's range,
/// the rest into the limits the CLI and the validation share (`physdiff::session`'s `MAX_*`; a
/// slider's range is only how far it drags). One message per value changed.
pub fn clamp_typed(s: &mut SessionSettings, [shortest, longest]: [usize; 2]) -> Vec<String> {
    use physdiff::session::{
        MAX_GUIDANCE, MAX_GUIDE_CLEARANCE, MAX_RESIDUAL_BUDGET, MAX_STEPS, MAX_SUBSTEPS,
    };
    let p = &mut s.sampling;
    let r = &mut s.projection;
    let frames = clamped(&mut p.frames, shortest, longest.max(shortest)).map(|(typed, kept)| {
        format!("frames {typed} is outside the model's {shortest}-{longest}: set to {kept}")
    });
    [
        frames,
        said("steps", &mut p.steps, 1, MAX_STEPS),
        said("guidance", &mut p.guidance, 0.0, MAX_GUIDANCE),
        said("eta", &mut p.eta, 0.0, 1.0),
        said(
            "residual budget",
            &mut r.residual_budget,
            0.0,
            MAX_RESIDUAL_BUDGET,
        ),
        said("physics substeps", &mut r.substeps, 1, MAX_SUBSTEPS),
        said("guide substeps", &mut r.guide_substeps, 1, MAX_SUBSTEPS),
        said(
            "guide clearance",
            &mut r.guide_clearance,
            0.0,
            MAX_GUIDE_CLEARANCE,
        ),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// `v` brought into `lo..=hi`, and the message that says so when it changed.
fn said<T: PartialOrd + Copy + std::fmt::Display>(
    name: &str,
    v: &mut T,
    lo: T,
    hi: T,
) -> Option<String> {
    clamped(v, lo, hi)
        .map(|(typed, kept)| format!("{name} {typed} is outside {lo}-{hi}: set to {kept}"))
}

/// `v` brought into `lo..=hi` (a NaN to `lo`): `(typed, kept)` when it changed.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn clamped<T: PartialOrd + Copy>(v: &mut T, lo: T, hi: T) -> Option<(T, T)> {
    let typed = *v;
    let kept = if !(typed >= lo) {
        lo
    } else if !(typed <= hi) {
        hi
    } else {
        return None;
    };
    *v = kept;
    Some((typed, kept))
}

/// The settings grid's rows of the projection: residual budget, substeps, foot planting, root
/// follow; `true` when one changed.
fn physics_rows_ui(ui: &mut egui::Ui, s: &mut SessionSettings) -> bool {
    let mut rerun = false;
    let r = &mut s.projection;
    rerun |= slider_row_ui(
        ui,
        "residual budget",
        "the residual force: a helping hand on the pelvis that no muscle makes. Its largest \
         size in body weights (upward at most 0.3). Lower it to see how much of the motion \
         the simulated body can do on its own (it falls more); 0 = pure physics",
        egui::Slider::new(&mut r.residual_budget, 0.0..=2.0).clamping(egui::SliderClamping::Never),
    );
    rerun |= slider_row_ui(
        ui,
        "physics substeps",
        "simulation steps per 30 fps frame: more are more accurate and stable (contacts, \
         stiff joints) and cost proportionally more time",
        egui::Slider::new(&mut r.substeps, 1..=32).clamping(egui::SliderClamping::Never),
    );
    rerun |= slider_row_ui(
        ui,
        "guide substeps",
        "simulation steps per frame of the projections before the last sampling step: \
         their motion only guides the later denoising steps, so they may be coarser and \
         cheaper than the last step's, which is the result",
        egui::Slider::new(&mut r.guide_substeps, 1..=32).clamping(egui::SliderClamping::Never),
    );
    rerun |= slider_row_ui(
        ui,
        "guide clearance",
        "how high (m) those earlier projections lift a swing foot above the ground: lower \
         than the result's, so that the lift does not bend the model's knees a little more \
         at every projection",
        egui::Slider::new(&mut r.guide_clearance, 0.0..=0.15).clamping(egui::SliderClamping::Never),
    );
    rerun |= checkbox_row_ui(
        ui,
        "guides in model's terms",
        "when on, those earlier projections come back to the denoiser with the root speed \
         that the legs' carry took off given back, and with the model's own foot-contact \
         labels, so that each projection does not slow the walk; off, exactly as simulated",
        &mut r.guide_own_terms,
    );
    rerun |= checkbox_row_ui(
        ui,
        "foot planting",
        "when on, the tracker pins a foot that the motion puts on the ground (the stance \
         foot) so that it does not slide; off, the feet only follow the joint targets and \
         skate more",
        &mut r.foot_planting,
    );
    let label = ui.label("root follows feet").on_hover_text(
        "where it follows, a body whose planted feet the motion slides lags behind the \
         motion (it walks as far as its steps carry it) instead of dragging its feet: by \
         default in generated motions, not in an opened clip or file; needs foot planting",
    );
    rerun |= ui
        .add_enabled_ui(r.foot_planting, |ui| {
            root_follow_ui(ui, &mut r.root_follow, label.id)
        })
        .inner;
    ui.end_row();
    rerun |= checkbox_row_ui(
        ui,
        "swing hips in world",
        "when on, a leg off the ground is aimed where the motion aims it in the world, \
         whatever the simulated pelvis's tilt; off, its hip follows the motion's angle \
         relative to the pelvis, and a pelvis pitched forward swings the foot into the ground",
        &mut r.world_swing_hips,
    );
    rerun |= checkbox_row_ui(
        ui,
        "flight feet at motion's height",
        "when on, a body coming down from a flight flies its feet at the motion's height \
         above the ground, so that it lands when the motion does, on a bent knee; off, its \
         legs keep the motion's angles below the simulated pelvis, and a body that took off \
         too low lands early on a stiff leg and bounces",
        &mut r.flight_feet,
    );
    rerun
}

/// Run, New seed, Pause, Step, the progress and the status.
fn run_controls_ui(ui: &mut egui::Ui, run: &RunState, commands: &mut Vec<Command>) {
    let busy = run.busy();
    ui.horizontal(|ui| {
        if ui.add_enabled(!busy, egui::Button::new("Run")).clicked() {
            commands.push(Command::RunFresh);
        }
        if ui
            .add_enabled(!busy, egui::Button::new("New seed"))
            .clicked()
        {
            commands.push(Command::NewSeed);
        }
        if ui
            .add_enabled(busy, egui::Button::new("Pause"))
            .on_hover_text("cancel the run in progress")
            .clicked()
        {
            commands.push(Command::Cancel);
        }
        if ui
            .button("Step")
            .on_hover_text("show the next sampling step")
            .clicked()
        {
            let n = run.mask.len();
            commands.push(Command::ShowStep((run.selected + 1).min(n)));
        }
    });
    if let Some((done, total)) = run.progress() {
        ui.add(
            egui::ProgressBar::new(done as f32 / total.max(1) as f32)
                .text(format!("{done} / {total} steps")),
        );
    }
    ui.label(&run.status);
    if let Some(secs) = run.last_recompute {
        ui.label(format!("last run or recompute: {secs:.2} s"));
    }
}

/// A bundled clip or a file shown beside its projection, without diffusion.
pub fn motion_source_ui(
    ui: &mut egui::Ui,
    run: &RunState,
    file_path: &mut String,
    commands: &mut Vec<Command>,
) {
    let label = ui.label("Any motion, without diffusion:");
    let mut pick = None;
    egui::ComboBox::from_id_salt("clip")
        .selected_text(run.clip.as_ref().map_or("bundled clip", |c| c.0.as_str()))
        .show_ui(ui, |ui| {
            for c in &run.clip_names {
                if ui.selectable_label(false, c).clicked() {
                    pick = Some(c.clone());
                }
            }
        })
        .response
        .labelled_by(label.id);
    if let Some(name) = pick {
        commands.push(Command::ShowClip(name));
    }
    ui.horizontal(|ui| {
        let field = ui
            .add(egui::TextEdit::singleline(file_path).hint_text("a .json, .bvh or .txt file"))
            .accessible_name("motion file path")
            .on_hover_text(
                ".json, .bvh or DeepMimic .txt; Return opens it; or drop a file on the window",
            );
        let entered = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        if ui.button("Open").clicked() || entered {
            commands.push(Command::OpenFile(PathBuf::from(file_path.trim())));
        }
    });
    if run.clip.is_some() && ui.button("Back to diffusion").clicked() {
        commands.push(Command::BackToDiffusion);
    }
}

/// How the shown BVH was retargeted onto the humanoid: map, units, up axis, scale, hinge loss,
/// foot contacts.
pub fn retarget_report_ui(ui: &mut egui::Ui, r: &sim::retarget::RetargetReport) {
    egui::CollapsingHeader::new("Retargeted BVH")
        .default_open(true)
        .show(ui, |ui| {
            let detected = |d: bool| if d { " (detected)" } else { "" };
            ui.label(format!("skeleton map: {}", r.map));
            ui.label(format!(
                "units {}{}, +{} up{}",
                r.units.name(),
                detected(r.units_detected),
                match r.up {
                    sim::retarget::UpAxis::Y => "Y",
                    sim::retarget::UpAxis::Z => "Z",
                },
                detected(r.up_detected)
            ));
            ui.label(format!(
                "{} frames at {:.0} fps, body about {:.2} m, leg scale {:.3}",
                r.source_frames, r.source_fps, r.source_height_m, r.leg_scale
            ));
            ui.label(format!(
                "hinge loss (knees, elbows): mean {:.1}, max {:.1} deg",
                r.hinge_loss_mean_deg, r.hinge_loss_max_deg
            ))
            .on_hover_text("the part of the source's knee and elbow motion a hinge cannot make");
            ui.label(format!(
                "foot slide {:.1} mm/frame (source {:.1}); float {:.1} mm",
                r.retargeted_foot_slide_mm, r.source_foot_slide_mm, r.metrics.float_mm
            ));
            ui.label(format!(
                "{} of {} source joints ignored",
                r.ignored_joints, r.source_joints
            ));
        });
}

/// A picker of when the root follows the planted feet; true when it changed.
fn root_follow_ui(ui: &mut egui::Ui, follow: &mut RootFollow, label: egui::Id) -> bool {
    let mut changed = false;
    egui::ComboBox::from_id_salt("root_follow")
        .selected_text(follow.to_string())
        .show_ui(ui, |ui| {
            for (f, hover) in [
                (
                    RootFollow::Generated,
                    "in generated motions, not in a clip or file",
                ),
                (RootFollow::Always, "also in an opened clip or file"),
                (RootFollow::Never, "nowhere"),
            ] {
                changed |= ui
                    .selectable_value(follow, f, f.to_string())
                    .on_hover_text(hover)
                    .changed();
            }
        })
        .response
        .labelled_by(label);
    changed
}

/// One row of a settings grid: a label with its hover text and an "on" box named by it; `true`
/// when the box changed (the moment to recompute).
fn checkbox_row_ui(ui: &mut egui::Ui, label: &str, hover: &str, value: &mut bool) -> bool {
    let label = ui.label(label).on_hover_text(hover);
    let changed = ui.checkbox(value, "on").labelled_by(label.id).changed();
    ui.end_row();
    changed
}

/// One row of a settings grid: a label with its hover text and a slider; `true` when a drag of
/// the slider ended (the moment to recompute).
fn slider_row_ui(ui: &mut egui::Ui, label: &str, hover: &str, slider: egui::Slider) -> bool {
    let label = ui.label(label).on_hover_text(hover);
    let done = ui.add(slider).labelled_by(label.id).drag_stopped();
    ui.end_row();
    done
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Typed values beyond what a run accepts are brought into the shared limits and said, each
    /// once; values within them are left alone and nothing is said.
    #[test]
    fn typed_values_are_clamped_to_the_shared_limits_and_said() {
        let mut s = SessionSettings::default();
        assert!(clamp_typed(&mut s, [30, 180]).is_empty());
        let before = s.clone();
        s.sampling.steps = 5000;
        s.sampling.guidance = f32::NAN;
        s.projection.residual_budget = -1.0;
        s.sampling.frames = 999_999;
        let said = clamp_typed(&mut s, [30, 180]);
        assert_eq!(
            said,
            [
                "frames 999999 is outside the model's 30-180: set to 180",
                "steps 5000 is outside 1-1000: set to 1000",
                "guidance NaN is outside 0-100: set to 0",
                "residual budget -1 is outside 0-100: set to 0",
            ]
        );
        assert_eq!(s.sampling.steps, physdiff::session::MAX_STEPS);
        assert_eq!(s.sampling.guidance, 0.0);
        assert_eq!(s.projection.residual_budget, 0.0);
        assert_eq!(s.sampling.eta, before.sampling.eta);
        assert!(clamp_typed(&mut s, [30, 180]).is_empty(), "said once");
    }
}
