//! One 3D view: orbit, pan and zoom with the mouse, the shown motion at the current frame drawn
//! by the renderer in eframe's render pass (a paint callback), and its label.

use eframe::egui;
use eframe::egui_wgpu;

use crate::render::scene::{ForceArrows, Look, RESIDUAL_RGB, scene};
use crate::render::{Camera, DrawList, Meshes, Renderer};
use crate::viewer::camera::view_camera;
use crate::viewer::pin::Pinned;
use crate::viewer::run_state::RunState;
use crate::viewer::settings::Settings;

use crate::viewer::views::{View, Views};

/// View `view` of the current run, or of `pinned` (its row below), in `rect`; `meshes` is `None`
/// without a renderer.
#[allow(clippy::too_many_arguments)]
pub fn view_ui(
    ui: &mut egui::Ui,
    view: View,
    pinned: Option<&Pinned>,
    rect: egui::Rect,
    settings: &mut Settings,
    run: &RunState,
    meshes: Option<Meshes>,
    frame: usize,
) {
    // Each view its own GPU buffers: the pinned row's after the current row's three.
    let id = view as usize + if pinned.is_some() { 3 } else { 0 };
    let response = ui.interact(
        rect,
        egui::Id::unique(("physdiff-view", id)),
        egui::Sense::click_and_drag(),
    );
    let views = pinned.map_or(&run.views, |p| &p.views);
    let aspect = rect.width() / rect.height().max(1.0);
    // Panning stops following: it starts from where this view's framing looks.
    let framed_target = |s: &Settings| {
        run.assets
            .as_ref()
            .map(|a| view_camera(&a.humanoid, views, s, view, frame, aspect).target)
    };
    camera_controls(ui, &response, settings, framed_target);
    let physics = view == View::Physics;
    let motion = match view {
        View::Noisy => &views.noisy,
        View::Kinematic => &views.kinematic,
        View::Physics => &views.physics,
    };
    let (Some(meshes), Some(a)) = (meshes, run.assets.as_ref()) else {
        ui.painter().text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            run.error.clone().unwrap_or_default(),
            egui::FontId::proportional(14.0),
            egui::Color32::RED,
        );
        return;
    };
    let mg = sim::physics::projection::weight(&a.humanoid);
    let forces = (physics && settings.forces)
        .then(|| views.forces_at(frame))
        .flatten();
    // A view without a motion still gets its sky and ground (an empty draw list).
    let list = motion.as_ref().map_or_else(DrawList::default, |m| {
        let ghost = (physics && settings.ghost)
            .then_some(views.kinematic.as_ref())
            .flatten();
        let look = Look {
            ghost,
            contacts: physics,
            forces: forces.map(|forces| ForceArrows { forces, mg }),
            body: settings.body.of(physics),
        };
        scene(&a.humanoid, meshes, m, frame, &look)
    });
    let camera = view_camera(&a.humanoid, views, settings, view, frame, aspect);
    let cb = ViewCallback::new(id, camera, rect, list);
    ui.painter()
        .add(egui_wgpu::Callback::new_paint_callback(rect, cb));
    let clip = match pinned {
        Some(p) => p.clip.as_deref(),
        None => run.clip.as_ref().map(|c| c.0.as_str()),
    };
    let label = match (view, clip, views.preview) {
        (View::Noisy, _, _) => match views.step {
            Some(s) => format!("noisy input x_t (sigma = {:.3})", s.sigma),
            None => "noisy input x_t".to_string(),
        },
        (View::Kinematic, Some(name), _) => format!("the motion: {name}"),
        (View::Kinematic, None, _) => "kinematic x~ (the denoiser's estimate)".to_string(),
        (View::Physics, _, true) if settings.three_views => {
            "physics x^: PREVIEW (not projected)".to_string()
        }
        (View::Physics, _, true) => {
            "physics x^: PREVIEW, not fed back (this step is not projected)".to_string()
        }
        (View::Physics, _, false) => "physics x^ (the projection)".to_string(),
    };
    let label = match pinned {
        Some(_) => format!("PINNED {label}"),
        None => label,
    };
    ui.painter().text(
        rect.left_top() + egui::vec2(8.0, 6.0),
        egui::Align2::LEFT_TOP,
        label,
        egui::FontId::proportional(15.0),
        egui::Color32::from_gray(20),
    );
    if let Some(f) = forces.filter(|_| motion.is_some()) {
        let [r, g, b] = RESIDUAL_RGB.map(|c| (c * 200.0) as u8);
        ui.painter().text(
            rect.left_bottom() + egui::vec2(8.0, -8.0),
            egui::Align2::LEFT_BOTTOM,
            crate::render::scene::forces_line(f, mg),
            egui::FontId::proportional(14.0),
            egui::Color32::from_rgb(r, g, b),
        );
    }
    if settings.present && motion.is_some() {
        present_overlay_ui(ui, rect, view, views);
    }
    if motion.is_none() {
        ui.painter().text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            if view == View::Noisy && !run.busy() {
                "no x_t here: pick a step"
            } else if pinned.is_none() && (run.busy() || run.projecting()) {
                "computing..."
            } else {
                "nothing to show"
            },
            egui::FontId::proportional(16.0),
            egui::Color32::from_gray(60),
        );
    }
}

/// Presentation mode's large line over a view: its phys-err (and, in the physics view, the share
/// of it the projection removed).
fn present_overlay_ui(ui: &egui::Ui, rect: egui::Rect, view: View, v: &Views) {
    let (k, p) = (
        v.kin_shown.metrics.phys_err_mm,
        v.phys_shown.metrics.phys_err_mm,
    );
    let text = match view {
        View::Noisy => return,
        View::Kinematic => format!("phys-err {k:.1} mm"),
        View::Physics if k > 0.0 => {
            format!("phys-err {p:.1} mm ({:+.0} %)", 100.0 * (p - k) / k)
        }
        View::Physics => format!("phys-err {p:.1} mm"),
    };
    ui.painter().text(
        rect.right_top() + egui::vec2(-12.0, 34.0),
        egui::Align2::RIGHT_TOP,
        text,
        egui::FontId::proportional(26.0),
        egui::Color32::from_gray(25),
    );
}

/// Drag: orbit; right or middle drag: pan (stops following, from `framed`, where the view
/// looked; asked only when a pan starts); scroll: zoom.
fn camera_controls(
    ui: &egui::Ui,
    response: &egui::Response,
    settings: &mut Settings,
    framed: impl Fn(&Settings) -> Option<glam::Vec3>,
) {
    if settings.follow
        && (response.drag_started_by(egui::PointerButton::Secondary)
            || response.drag_started_by(egui::PointerButton::Middle))
        && let Some(target) = framed(settings)
    {
        settings.camera.target = target;
    }
    let cam = &mut settings.camera;
    if response.dragged_by(egui::PointerButton::Primary) {
        let d = response.drag_delta();
        cam.yaw -= d.x * 0.01;
        cam.pitch = (cam.pitch + d.y * 0.01).clamp(-0.2, 1.5);
    }
    if response.dragged_by(egui::PointerButton::Secondary)
        || response.dragged_by(egui::PointerButton::Middle)
    {
        let d = response.drag_delta();
        let right = glam::Vec3::new(cam.yaw.cos(), 0.0, -cam.yaw.sin());
        cam.target += (-right * d.x + glam::Vec3::Y * d.y) * 0.004 * cam.distance;
        settings.follow = false;
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        cam.distance = (cam.distance * (1.0 - scroll * 0.002)).clamp(0.5, 50.0);
    }
}

/// The paint callback of one 3D view.
pub struct ViewCallback {
    view: usize,
    camera: Camera,
    aspect: f32,
    list: DrawList,
}

impl ViewCallback {
    /// View number `view` (each has its own GPU buffers) of `list` through `camera`, in `rect`.
    pub fn new(view: usize, camera: Camera, rect: egui::Rect, list: DrawList) -> Self {
        Self {
            view,
            camera,
            aspect: rect.width() / rect.height().max(1.0),
            list,
        }
    }
}

impl egui_wgpu::CallbackTrait for ViewCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(r) = resources.get_mut::<Renderer>() {
            r.prepare(
                device,
                queue,
                self.view,
                &self.camera,
                self.aspect,
                &self.list,
            );
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(r) = resources.get::<Renderer>() {
            r.paint(pass, self.view);
        }
    }
}
