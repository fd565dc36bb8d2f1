//! `PHYSDIFF_VIEWER_BENCH=1`: the viewer toggles a projection step every few seconds and prints
//! its frame rates to stderr, idle and during a recompute.
//!
//! It draws as fast as it can; `PHYSDIFF_VIEWER_BENCH=paced` measures the same with the window's
//! normal pacing (each motion frame drawn once), which is what a user gets.
//!
//! `PHYSDIFF_VIEWER_BODY=mannequin|bodies|both` draws every view's body so (the bare window's
//! too), for measuring the mannequin side by side with the capsules; `PHYSDIFF_VIEWER_PIN=1`
//! pins the first run, so that four views are drawn (pin and compare).
//!
//! `PHYSDIFF_VIEWER_BENCH=bare`: the yardstick, a plain eframe window of the same size with one 3D
//! callback (the walk clip playing, through the same renderer) and nothing else, measured and
//! printed the same way (it never recomputes).

use std::time::Instant;

use anyhow::{Result, anyhow};
use eframe::{egui, egui_wgpu};

use super::panels::view3d::ViewCallback;
use super::playback::Playback;
use crate::render::scene::{BodyStyle, Look, scene};
use crate::render::{Camera, Meshes, Renderer};

/// The body style `PHYSDIFF_VIEWER_BODY` asks for (module docs), if it names one.
pub fn body_override() -> Option<BodyStyle> {
    let v = std::env::var("PHYSDIFF_VIEWER_BODY").ok()?;
    clap::ValueEnum::from_str(&v, true).ok()
}

/// Frame-rate bookkeeping of the benchmark mode.
#[derive(Debug, Default)]
pub struct Bench {
    started: Option<Instant>,
    last_toggle: Option<Instant>,
    idle: (u32, f64),
    busy: (u32, f64),
    toggles: u32,
    recompute_secs: Vec<f64>,
    /// Repaints paced as in normal use (`PHYSDIFF_VIEWER_BENCH=paced`), not as fast as it can.
    pub paced: bool,
    /// Pin the first run (`PHYSDIFF_VIEWER_PIN`), to measure with a pinned row drawn too.
    pub pin: bool,
}

impl Bench {
    /// The benchmark, if `PHYSDIFF_VIEWER_BENCH` is set.
    pub fn from_env() -> Option<Self> {
        std::env::var_os("PHYSDIFF_VIEWER_BENCH").map(|v| Self {
            paced: v == "paced",
            pin: std::env::var_os("PHYSDIFF_VIEWER_PIN").is_some(),
            ..Self::default()
        })
    }

    /// Counts a frame of `dt` seconds, idle or `busy`; every 3 s (when idle, once a run has
    /// finished) prints the line and returns `true`: time to toggle a step. `last_recompute` is
    /// the duration of the last recompute.
    pub fn tick(&mut self, dt: f64, busy: bool, ready: bool, last_recompute: Option<f64>) -> bool {
        let started = *self.started.get_or_insert_with(Instant::now);
        let counter = if busy { &mut self.busy } else { &mut self.idle };
        counter.0 += 1;
        counter.1 += dt;
        let due = self
            .last_toggle
            .is_none_or(|t| t.elapsed().as_secs_f64() > 3.0);
        if busy || !due || started.elapsed().as_secs_f64() <= 3.0 || !ready {
            return false;
        }
        if self.toggles > 0
            && let Some(s) = last_recompute
        {
            self.recompute_secs.push(s);
        }
        self.toggles += 1;
        self.last_toggle = Some(Instant::now());
        eprintln!(
            "viewer bench: idle {:.1} fps ({} frames), during recompute {:.1} fps ({} frames), toggle -> final motion {:?} s",
            self.idle.0 as f64 / self.idle.1.max(1e-9),
            self.idle.0,
            self.busy.0 as f64 / self.busy.1.max(1e-9),
            self.busy.0,
            self.recompute_secs
        );
        true
    }
}

/// Whether `PHYSDIFF_VIEWER_BENCH=bare` asks for the bare window.
pub fn bare_requested() -> bool {
    std::env::var_os("PHYSDIFF_VIEWER_BENCH").is_some_and(|v| v == "bare")
}

/// The bare window: one central panel, one 3D view of the walk clip.
struct BareApp {
    bench: Bench,
    playback: Playback,
    humanoid: sim::Humanoid,
    motion: sim::Motion,
    meshes: Meshes,
}

impl eframe::App for BareApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let len = self.motion.frames.len();
        if let Some(dt) = self.playback.tick(len, 1.0, true) {
            self.bench.tick(dt, false, true, None);
        }
        egui::CentralPanel::default().show(ui, |ui| {
            let rect = ui.available_rect_before_wrap();
            let list = scene(
                &self.humanoid,
                self.meshes,
                &self.motion,
                self.playback.index(),
                &Look {
                    body: body_override().unwrap_or_default(),
                    ..Default::default()
                },
            );
            let camera = Camera::default();
            ui.painter().add(egui_wgpu::Callback::new_paint_callback(
                rect,
                ViewCallback::new(0, camera, rect, list),
            ));
        });
        ui.ctx().request_repaint();
    }
}

/// Opens the bare window (`PHYSDIFF_VIEWER_BENCH=bare`).
pub fn run_bare(options: eframe::NativeOptions) -> Result<()> {
    let assets = physdiff::assets::Assets::load()?;
    let cat = assets.catalogue()?;
    let clip = cat
        .get("walk")
        .ok_or_else(|| anyhow!("the bundled clips have no walk"))?;
    let motion = cat.load_motion(clip, &assets.humanoid)?;
    let humanoid = assets.humanoid;
    eframe::run_native(
        "physdiff (bare bench)",
        options,
        Box::new(move |cc| {
            let rs = cc.wgpu_render_state.as_ref().ok_or("no wgpu renderer")?;
            let renderer = Renderer::new(&rs.device, rs.target_format, &humanoid);
            rs.renderer.write().callback_resources.insert(renderer);
            Ok(Box::new(BareApp {
                bench: Bench::default(),
                playback: Playback::default(),
                meshes: Meshes::of(&humanoid),
                humanoid,
                motion,
            }))
        }),
    )
    .map_err(|e| anyhow!("cannot open the bench window: {e}"))
}
