//! The viewer: `physdiff` with no subcommand. Watch the diffusion sampler work step by step, the
//! denoised (kinematic) motion x~ and its physics projection x^ side by side, and turn projection
//! steps on and off (the run is recomputed from that step on, in the background).
//!
//! [`ViewerApp`] is a thin `eframe::App` shell over:
//! - [`run_state`]: the model, the sampling job, the history, what the views show, and every
//!   slow computation off the UI thread ([`task`]);
//! - [`settings`]: what persists between runs (the session's settings, the camera);
//! - [`camera`]: each view's camera (framed on its bodies while following);
//! - [`playback`]: the frame clock; [`bench`]: the `PHYSDIFF_VIEWER_BENCH` mode;
//! - [`panels`]: one file per panel, each with its `*_ui`, reading the run and pushing
//!   [`command::Command`]s that [`RunState::apply`] carries out; [`shot`]: the screenshot button;
//! - the renderer and its scenes in [`crate::render`].

pub mod actions;
pub mod bench;
pub mod camera;
pub mod command;
pub mod panels;
pub mod pin;
pub mod playback;
pub mod run_state;
pub mod settings;
pub mod shot;
pub mod task;
pub mod views;

#[cfg(test)]
mod tests;

use std::path::PathBuf;

use anyhow::{Result, anyhow};
use eframe::egui;

use crate::render::{Meshes, Renderer};
use bench::Bench;
use command::Command;
use playback::Playback;
use run_state::RunState;
use settings::{SETTINGS_KEY, Settings, settings_or_default};
use views::View;

/// The viewer window's state.
#[derive(Debug)]
pub struct ViewerApp {
    settings: Settings,
    run: RunState,
    playback: Playback,
    /// The renderer's mesh layout, when there is a renderer.
    meshes: Option<Meshes>,
    bench: Option<Bench>,
    help: bool,
    file_path: String,
    shot_requested: bool,
}

/// How much larger everything is drawn in presentation mode.
pub const PRESENT_ZOOM: f32 = 1.35;

impl ViewerApp {
    /// The app, with the settings of the last run from `storage` and the renderer installed in
    /// eframe's wgpu state; the first run starts.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let stored = cc.storage.and_then(|s| s.get_string(SETTINGS_KEY));
        Self::with(cc, physdiff::assets::Assets::load(), stored.as_deref())
    }

    /// [`ViewerApp::new`] with these assets and this stored settings text (for tests).
    pub fn with(
        cc: &eframe::CreationContext<'_>,
        assets: Result<physdiff::assets::Assets, physdiff::assets::AssetError>,
        stored: Option<&str>,
    ) -> Self {
        square_widgets(&cc.egui_ctx);
        let (mut settings, notice) = settings_or_default(stored);
        if let Some(body) = bench::body_override() {
            settings.body = crate::render::scene::ViewBodies::all_or_default(Some(body));
        }
        let mut app = Self::headless_with(settings, assets);
        app.run.notice = notice;
        if let (Some(rs), Some(assets)) = (cc.wgpu_render_state.as_ref(), app.run.assets.as_ref()) {
            let renderer = Renderer::new(&rs.device, rs.target_format, &assets.humanoid);
            app.meshes = Some(Meshes::of(&assets.humanoid));
            rs.renderer.write().callback_resources.insert(renderer);
        } else if app.run.error.is_none() {
            app.run.error = Some("no wgpu renderer: the 3D views are off".into());
        }
        app.run.start_run(&mut app.settings.session, None);
        app
    }

    /// The app without a window (for tests): assets and model loaded, nothing started.
    #[cfg(test)]
    pub fn headless(settings: Settings) -> Self {
        Self::headless_with(settings, physdiff::assets::Assets::load())
    }

    /// [`ViewerApp::headless`] with these assets.
    pub fn headless_with(
        settings: Settings,
        assets: Result<physdiff::assets::Assets, physdiff::assets::AssetError>,
    ) -> Self {
        Self {
            run: RunState::with_assets(&settings.session, assets),
            settings,
            playback: Playback::default(),
            meshes: None,
            bench: Bench::from_env(),
            help: false,
            file_path: String::new(),
            shot_requested: false,
        }
    }

    /// Shows the motion file `p` beside its projection.
    pub fn open_file(&mut self, p: &std::path::Path) {
        self.run.open_file(p, &self.settings.session.projection);
    }

    fn keys(&mut self, ctx: &egui::Context, commands: &mut Vec<Command>) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let len = self.run.frames_len();
        let pressed = |k| ctx.input(|i| i.key_pressed(k));
        if pressed(egui::Key::Space) {
            self.playback.playing = !self.playback.playing;
        }
        if pressed(egui::Key::ArrowRight) {
            self.playback.step(1.0, len);
        }
        if pressed(egui::Key::ArrowLeft) {
            self.playback.step(-1.0, len);
        }
        if pressed(egui::Key::P) {
            commands.push(Command::Screenshot);
        }
        if pressed(egui::Key::F5) || (self.settings.present && pressed(egui::Key::Escape)) {
            self.settings.present = !self.settings.present;
        }
        if pressed(egui::Key::H) || pressed(egui::Key::F1) {
            commands.push(Command::ToggleHelp);
        }
        let n = self.run.mask.len();
        if pressed(egui::Key::ArrowUp) {
            commands.push(Command::ShowStep((self.run.selected + 1).min(n)));
        }
        if pressed(egui::Key::ArrowDown) {
            commands.push(Command::ShowStep(self.run.selected.saturating_sub(1)));
        }
        let dropped = ctx.input(|i| i.raw.dropped_files.first().map(|f| f.path().to_path_buf()));
        if let Some(p) = dropped {
            commands.push(Command::OpenFile(p));
        }
    }

    /// Advances playback, lets the camera follow the root, and keeps frames coming while
    /// something plays or computes (none while paused and idle).
    fn tick(&mut self, ctx: &egui::Context, commands: &mut Vec<Command>) {
        if self.run.take_rewind() {
            self.playback.frame = 0.0;
        }
        let s = &self.settings;
        let raw = self
            .playback
            .tick(self.run.frames_len(), s.speed, s.looping);
        if let (Some(b), Some(dt)) = (self.bench.as_mut(), raw) {
            let ready = self.run.history.is_some();
            if b.pin && ready && self.run.pinned.is_none() {
                commands.push(Command::Pin);
            }
            if b.tick(dt, self.run.busy(), ready, self.run.last_recompute) {
                commands.push(Command::ToggleStep(self.run.mask.len().saturating_sub(8)));
            }
        }
        let working =
            self.run.busy() || self.run.projecting() || self.run.video_progress().is_some();
        if self.bench.as_ref().is_some_and(|b| !b.paced) {
            // The benchmark measures how fast the window can draw: as fast as it can.
            ctx.request_repaint();
        } else if self.playback.playing {
            // Each motion frame is drawn once: the next repaint when the shown frame changes
            // (30 a second at 1x), so that a recompute keeps the cores the window does not need.
            ctx.request_repaint_after(std::time::Duration::from_secs_f32(
                self.playback.until_next_frame(self.settings.speed),
            ));
        } else if working {
            // Progress and results, at 30 frames a second.
            ctx.request_repaint_after(std::time::Duration::from_secs_f32(1.0 / 30.0));
        }
    }

    /// The 3D views side by side, left to right as the data flows (x_t, x~, x^); with a pinned
    /// run, its x~ and x^ in a row below.
    fn views_ui(&mut self, ui: &mut egui::Ui) {
        let r = ui.available_rect_before_wrap();
        let current: &[View] = if self.settings.three_views {
            &[View::Noisy, View::Kinematic, View::Physics]
        } else {
            &[View::Kinematic, View::Physics]
        };
        let (run, settings) = (&self.run, &mut self.settings);
        let pinned = run.pinned.as_ref();
        let rows = if pinned.is_some() { 2.0 } else { 1.0 };
        let h = (r.height() - 4.0 * (rows - 1.0)) / rows;
        let frame = self.playback.index();
        let row_rects = |row: usize, n: usize| {
            let w = (r.width() - 4.0 * (n as f32 - 1.0)) / n as f32;
            (0..n).map(move |i| {
                egui::Rect::from_min_size(
                    egui::pos2(
                        r.min.x + i as f32 * (w + 4.0),
                        r.min.y + row as f32 * (h + 4.0),
                    ),
                    egui::vec2(w, h),
                )
            })
        };
        for (&view, rect) in current.iter().zip(row_rects(0, current.len())) {
            panels::view3d::view_ui(ui, view, None, rect, settings, run, self.meshes, frame);
        }
        if let Some(p) = pinned {
            let below = [View::Kinematic, View::Physics];
            for (&view, rect) in below.iter().zip(row_rects(1, below.len())) {
                panels::view3d::view_ui(ui, view, Some(p), rect, settings, run, self.meshes, frame);
            }
        }
    }

    /// Carries out the frame's commands in order: the window's here, the run's by
    /// [`RunState::apply`].
    fn apply(&mut self, commands: Vec<Command>) {
        for c in commands {
            match c {
                Command::Screenshot => self.shot_requested = true,
                Command::ToggleHelp => self.help = !self.help,
                c => self.run.apply(c, &mut self.settings),
            }
        }
    }

    fn screenshot(&mut self, frame: &eframe::Frame) {
        let (Some(rs), Some(meshes)) = (frame.wgpu_render_state(), self.meshes) else {
            self.run.warn("no renderer for a screenshot");
            return;
        };
        let f = self.playback.index();
        match shot::save_screenshot(rs, &self.run, &self.settings, meshes, f) {
            Ok(path) => self
                .run
                .tell(format!("screenshot written to {}", path.display())),
            Err(e) => self.run.warn(format!("screenshot failed: {e:#}")),
        }
    }
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.run.poll(&self.settings.session.projection);
        let mut commands = Vec::new();
        self.keys(&ctx, &mut commands);
        self.tick(&ctx, &mut commands);
        if std::mem::take(&mut self.shot_requested) {
            self.screenshot(frame);
        }
        let frame_shown = self.playback.index();
        let (session, run) = (&mut self.settings.session, &self.run);
        // On a CPU renderer every filled pixel costs: the panels are not filled (the window is
        // cleared to their colour, see `clear_color`) and the 3D views shade each of their pixels
        // once (sky and ground included), over no background.
        let panel = egui::Frame::side_top_panel(ui.style()).fill(egui::Color32::TRANSPARENT);
        let zoom = if self.settings.present {
            PRESENT_ZOOM
        } else {
            1.0
        };
        if ctx.zoom_factor() != zoom {
            ctx.set_zoom_factor(zoom);
        }
        // Collapsible (drag its edge shut, or double-click it); hidden while presenting.
        let mut open = self.settings.side_open && !self.settings.present;
        egui::Panel::left("side")
            .frame(panel)
            .default_size(330.0)
            .resizable(true)
            .show_collapsible(ui, &mut open, |ui| {
                // Above the scrolled settings, so that they never move.
                panels::settings::title_ui(ui);
                ui.separator();
                panels::settings::motion_source_ui(ui, run, &mut self.file_path, &mut commands);
                ui.separator();
                egui::ScrollArea::vertical().show(ui, |ui| {
                    panels::settings::settings_ui(ui, session, run, &mut commands);
                    ui.separator();
                    panels::look::look_ui(
                        ui,
                        &mut self.settings.body,
                        &mut self.settings.camera,
                        &mut self.settings.output_dir,
                        &mut self.settings.caption,
                    );
                    ui.separator();
                    panels::metrics::metrics_ui(ui, &run.views);
                    if let Some(p) = &run.pinned {
                        ui.separator();
                        panels::compare::compare_ui(ui, p, &run.views);
                    }
                    if let Some(r) = &run.retarget {
                        panels::settings::retarget_report_ui(ui, r);
                    }
                    ui.separator();
                    let mg = run
                        .assets
                        .as_ref()
                        .map_or(1.0, |a| sim::physics::projection::weight(&a.humanoid));
                    panels::metrics::plots_ui(
                        ui,
                        &run.step_errors,
                        &run.views,
                        mg,
                        session.projection.residual_budget,
                        frame_shown,
                    );
                });
            });
        if !self.settings.present {
            self.settings.side_open = open;
        }
        egui::Panel::bottom("bottom").frame(panel).show(ui, |ui| {
            if let Some(e) = &self.run.error {
                ui.colored_label(egui::Color32::RED, e);
            }
            if let Some(n) = &self.run.notice {
                ui.colored_label(egui::Color32::YELLOW, n);
            }
            panels::message::message_ui(ui, self.run.message.as_ref(), &mut commands);
            panels::strip::strip_ui(ui, &self.settings.session, &self.run, &mut commands);
            panels::timeline::timeline_ui(
                ui,
                &mut self.settings,
                &self.run,
                &mut self.playback,
                &mut commands,
            );
        });
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| self.views_ui(ui));
        panels::help::help_ui(ui, &mut self.help);
        if !commands.is_empty() {
            // What a command changes is drawn at once, not at the next mouse move (an opened
            // file, a dismissed message).
            ctx.request_repaint();
        }
        self.apply(commands);
    }

    /// The window is cleared to the panels' colour; the panels themselves are not filled.
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.panel_fill.to_normalized_gamma_f32()
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        // The benchmark mode's automatic toggles are not the user's settings.
        if self.bench.is_some() {
            return;
        }
        eframe::set_value(storage, SETTINGS_KEY, &self.settings);
    }
}

/// Widgets with square corners: a CPU renderer pays per triangle, and a rounded button, slider or
/// combo box is several times the triangles of a square one (measured: 33 -> 38 fps while playing
/// under Xvfb + lavapipe at 1280x720).
fn square_widgets(ctx: &egui::Context) {
    ctx.global_style_mut(|s| {
        let w = &mut s.visuals.widgets;
        for v in [
            &mut w.noninteractive,
            &mut w.inactive,
            &mut w.hovered,
            &mut w.active,
            &mut w.open,
        ] {
            v.corner_radius = egui::CornerRadius::ZERO;
        }
    });
}

/// Opens the viewer window, on the motion file `open` if given (a BVH of another skeleton
/// retargeted with its options).
pub fn run(open: Option<(PathBuf, sim::retarget::RetargetOptions)>) -> Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("physdiff")
            .with_inner_size([1280.0, 720.0])
            .with_drag_and_drop(true),
        depth_buffer: 32,
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    if bench::bare_requested() {
        return bench::run_bare(options);
    }
    eframe::run_native(
        "physdiff",
        options,
        Box::new(move |cc| {
            let mut app = ViewerApp::new(cc);
            if let Some((p, options)) = open {
                app.run.retarget_options = options;
                app.open_file(&p);
            }
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| {
        anyhow!(
            "cannot open the viewer window ({e}); without a display, `physdiff screenshot` renders the views to a PNG"
        )
    })
}
