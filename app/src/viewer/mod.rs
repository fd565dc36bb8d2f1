//! The viewer: `physdiff` with no subcommand. Watch the diffusion sampler work step by step, the
//! denoised (kinematic) motion x~ and its physics projection x^ side by side, and turn projection
//! steps on and off (the run is recomputed from that step on, in the background).

pub mod offscreen;
pub mod render;
pub mod scene;
pub mod shot;

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Result, anyhow};
use eframe::egui;
use eframe::egui_wgpu;
use physdiff::assets::Assets;
use physdiff::model::ModelInfo;
use physdiff::pipeline::{FeatureSpace, SimProjection};
use sampler::onnx::OnnxDenoiser;
use sampler::worker::{Job, Request, spawn};
use sampler::{History, NoiseSchedule, ProjectionSchedule, Sample, Sampler};
use sim::Motion;
use sim::codec::{Placement, decode};
use sim::metrics::{PhysicsMetrics, lowest_heights, physics_metrics};
use sim::projection::{ProjectionConfig, TrackingPolicy, pose_distance, project};

use render::{Camera, Renderer};
use scene::{Meshes, scene};

/// Settings that persist between runs.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Action class name.
    pub action: String,
    /// Seed.
    pub seed: u64,
    /// Frames.
    pub frames: usize,
    /// Sampling steps.
    pub steps: usize,
    /// Guidance scale.
    pub guidance: f32,
    /// The paper's eta.
    pub eta: f32,
    /// Residual force budget.
    pub budget: f32,
    /// Projection schedule text.
    pub schedule: String,
    /// Camera.
    pub camera: Camera,
    /// Follow the root.
    pub follow: bool,
    /// Playback speed.
    pub speed: f32,
    /// Loop playback.
    pub looping: bool,
    /// Ghost of x~ inside the physics view.
    pub ghost: bool,
    /// Screenshot size.
    pub shot_size: [u32; 2],
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            action: "walk".into(),
            seed: 0,
            frames: 120,
            steps: 50,
            guidance: 2.5,
            eta: 0.0,
            budget: 1.0,
            schedule: "end4space1".into(),
            camera: Camera::default(),
            follow: true,
            speed: 1.0,
            looping: true,
            ghost: true,
            shot_size: [1600, 800],
        }
    }
}

/// What the model side needs, loaded once.
struct Model {
    info: ModelInfo,
    space: FeatureSpace,
}

/// Metrics of one motion shown in the panel.
#[derive(Debug, Clone, Copy, Default)]
struct Shown {
    metrics: PhysicsMetrics,
    tracking_mm: Option<f32>,
    resets: Option<usize>,
}

/// What the two views show.
#[derive(Default)]
struct Views {
    kinematic: Option<Motion>,
    physics: Option<Motion>,
    /// The physics view is a preview: this step is not projected in the schedule.
    preview: bool,
    kin_shown: Shown,
    phys_shown: Shown,
    title: String,
    /// Lowest-point height (mm) per frame of each view, for the plot.
    lows: [Vec<[f64; 2]>; 2],
}

fn lows_of(h: &sim::Humanoid, m: Option<&Motion>) -> Vec<[f64; 2]> {
    m.map(|m| {
        lowest_heights(h, m)
            .iter()
            .enumerate()
            .map(|(i, y)| [i as f64, f64::from(*y) * 1000.0])
            .collect()
    })
    .unwrap_or_default()
}

/// The viewer's state.
pub struct ViewerApp {
    settings: Settings,
    assets: Option<Assets>,
    model: Option<Model>,
    denoiser: Option<OnnxDenoiser>,
    projection: Option<SimProjection>,
    job: Option<Job<OnnxDenoiser, SimProjection>>,
    job_started: Option<Instant>,
    history: Option<History>,
    /// Projection per sampling step (sampling order) and post-processing count.
    mask: Vec<bool>,
    post: usize,
    /// Selected step (sampling order); `steps` = the final result.
    selected: usize,
    views: Views,
    /// Phys-err of x~ (and x^ where projected) per step, for the plot.
    step_errors: Vec<(f32, Option<f32>)>,
    /// A clip or file shown instead of diffusion.
    clip: Option<Motion>,
    clip_name: String,
    clip_names: Vec<String>,
    file_path: String,
    frame: f32,
    playing: bool,
    last_tick: Option<Instant>,
    status: String,
    error: Option<String>,
    help: bool,
    last_recompute: Option<f64>,
    shot_requested: bool,
    meshes: Option<Meshes>,
    fps_estimate: f32,
    /// `PHYSDIFF_VIEWER_BENCH`: toggles a step every few seconds and logs frame rates to stderr.
    bench: Option<Bench>,
    /// The preview projection being computed for step `.0`, off the UI thread.
    preview_job: Option<(usize, PreviewJob)>,
}

/// A preview projection on its own thread: the projected motion and its resets.
type PreviewJob = std::thread::JoinHandle<Result<(Motion, usize), String>>;

/// Frame-rate bookkeeping of the benchmark mode.
#[derive(Debug, Default)]
struct Bench {
    started: Option<Instant>,
    last_toggle: Option<Instant>,
    idle: (u32, f64),
    busy: (u32, f64),
    toggles: u32,
    recompute_secs: Vec<f64>,
}

impl std::fmt::Debug for ViewerApp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ViewerApp")
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}

const SETTINGS_KEY: &str = "physdiff-settings";

fn load_model(assets: &Assets) -> Result<(Model, OnnxDenoiser)> {
    let (info, denoiser) = physdiff::model::load_denoiser(&assets.dir, &assets.humanoid, 2)?;
    let space = info.feature_space();
    Ok((Model { info, space }, denoiser))
}

impl ViewerApp {
    /// The app, with the settings of the last run from `storage` and the renderer installed in
    /// eframe's wgpu state.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let settings: Settings = cc
            .storage
            .and_then(|s| eframe::get_value(s, SETTINGS_KEY))
            .unwrap_or_default();
        let mut app = Self::headless(settings);
        if let (Some(rs), Some(assets)) = (cc.wgpu_render_state.as_ref(), app.assets.as_ref()) {
            let renderer = Renderer::new(&rs.device, rs.target_format, &assets.humanoid);
            app.meshes = Some(Meshes::of(&assets.humanoid));
            rs.renderer.write().callback_resources.insert(renderer);
        } else if app.error.is_none() {
            app.error = Some("no wgpu renderer: the 3D views are off".into());
        }
        app.start_run(None);
        app
    }

    /// The app without a window (for tests): assets and model loaded, nothing started.
    pub fn headless(settings: Settings) -> Self {
        let mut app = Self {
            settings,
            assets: None,
            model: None,
            denoiser: None,
            projection: None,
            job: None,
            job_started: None,
            history: None,
            mask: Vec::new(),
            post: 0,
            selected: 0,
            views: Views::default(),
            step_errors: Vec::new(),
            clip: None,
            clip_name: String::new(),
            clip_names: Vec::new(),
            file_path: String::new(),
            frame: 0.0,
            playing: true,
            last_tick: None,
            status: String::new(),
            error: None,
            help: false,
            last_recompute: None,
            shot_requested: false,
            meshes: None,
            fps_estimate: 0.0,
            bench: std::env::var_os("PHYSDIFF_VIEWER_BENCH").map(|_| Bench::default()),
            preview_job: None,
        };
        match Assets::load() {
            Ok(a) => {
                match load_model(&a) {
                    Ok((m, d)) => {
                        app.projection = Some(SimProjection::new(
                            a.humanoid.clone(),
                            m.space.clone(),
                            ProjectionConfig::default(),
                        ));
                        app.model = Some(m);
                        app.denoiser = Some(d);
                    }
                    Err(e) => app.error = Some(format!("{e:#}")),
                }
                app.clip_names = a
                    .catalogue()
                    .map(|c| c.clips.iter().map(|c| c.name.clone()).collect())
                    .unwrap_or_default();
                app.assets = Some(a);
            }
            Err(e) => app.error = Some(format!("{e:#}")),
        }
        let s = app.settings.steps.max(1);
        app.set_schedule_text(&app.settings.schedule.clone(), s);
        app.selected = s;
        app
    }

    fn set_schedule_text(&mut self, text: &str, steps: usize) {
        match text.parse::<ProjectionSchedule>() {
            Ok(p) => {
                self.mask = p.mask(steps);
                self.post = p.post();
                self.settings.schedule = p.to_string();
            }
            Err(e) => self.status = e.to_string(),
        }
    }

    /// The schedule that the step toggles describe (by its preset name when it is one).
    fn schedule(&self) -> ProjectionSchedule {
        let n = self.mask.len();
        for text in ["none", "end4space1", "uniform4", "start3end1", "all"] {
            if let Ok(p) = text.parse::<ProjectionSchedule>()
                && p.mask(n) == self.mask
                && self.post == 0
            {
                return p;
            }
        }
        let steps: std::collections::BTreeSet<usize> = self
            .mask
            .iter()
            .enumerate()
            .filter(|(_, p)| **p)
            .map(|(k, _)| n - 1 - k)
            .collect();
        if self.post > 0 && steps.is_empty() {
            ProjectionSchedule::Post(self.post)
        } else if steps.is_empty() {
            ProjectionSchedule::None
        } else {
            ProjectionSchedule::Steps(steps)
        }
    }

    /// Whether a run or a recompute is in progress.
    pub fn busy(&self) -> bool {
        self.job.is_some()
    }

    /// The history of the last finished run.
    #[cfg_attr(not(test), allow(dead_code))]
    pub fn history(&self) -> Option<&History> {
        self.history.as_ref()
    }

    /// Physics metrics of the physics view (x^ of the selected step).
    #[cfg_attr(not(test), allow(dead_code))]
    pub fn physics_metrics(&self) -> Option<PhysicsMetrics> {
        self.views
            .physics
            .as_ref()
            .map(|_| self.views.phys_shown.metrics)
    }

    /// Starts a run from scratch (`resume = None`) or from step `k` of the current history.
    pub fn start_run(&mut self, resume: Option<usize>) {
        if self.job.is_some() {
            return;
        }
        if self.mask.len() != self.settings.steps {
            let text = self.settings.schedule.clone();
            self.set_schedule_text(&text, self.settings.steps);
        }
        let (Some(model), Some(den), Some(proj)) = (
            self.model.as_ref(),
            self.denoiser.take(),
            self.projection.take(),
        ) else {
            return;
        };
        let Some(class) = model
            .info
            .classes
            .iter()
            .position(|c| *c == self.settings.action)
        else {
            self.status = format!("unknown action {}", self.settings.action);
            self.denoiser = Some(den);
            self.projection = Some(proj);
            return;
        };
        let (lo, hi) = (model.info.length_range[0], model.info.length_range[1]);
        self.settings.frames = self.settings.frames.clamp(lo, hi);
        let sampler = NoiseSchedule::cosine(1000)
            .map_err(|e| anyhow!("{e}"))
            .and_then(|n| {
                Sampler::new(
                    n,
                    self.settings.steps,
                    self.settings.eta,
                    self.settings.guidance,
                    self.settings.seed,
                )
                .map_err(|e| anyhow!("{e}"))
            });
        let sampler = match sampler {
            Ok(s) => s,
            Err(e) => {
                self.status = format!("{e}");
                self.denoiser = Some(den);
                self.projection = Some(proj);
                return;
            }
        };
        let mut proj = proj;
        proj.config.residual_budget = self.settings.budget;
        proj.reports.clear();
        let resume = match (resume, self.history.clone()) {
            (Some(k), Some(h)) if h.steps.len() == self.settings.steps => Some((h, k)),
            _ => None,
        };
        let request = Request {
            sampler,
            class: Some(class),
            frames: self.settings.frames,
            dim: model.info.feature_dim,
            schedule: self.schedule(),
            resume,
        };
        let keep_clip = self.clip.is_some() && request.resume.is_none() && self.history.is_none();
        self.status = match &request.resume {
            Some((_, k)) => format!(
                "recomputing from step {k} (t = {})",
                self.settings.steps - 1 - k.min(&(self.settings.steps - 1))
            ),
            None => "sampling".into(),
        };
        if !keep_clip {
            self.clip = None;
        }
        self.job = Some(spawn(request, den, proj));
        self.job_started = Some(Instant::now());
    }

    fn poll_job(&mut self) {
        let Some(job) = &self.job else { return };
        if !job.is_finished() {
            return;
        }
        let Some(job) = self.job.take() else { return };
        let Some((result, den, proj)) = job.join() else {
            self.status = "the sampling thread stopped unexpectedly".into();
            self.error = Some("the sampler thread panicked; restart the viewer".into());
            return;
        };
        self.denoiser = Some(den);
        self.projection = Some(proj);
        let secs = self
            .job_started
            .map(|t| t.elapsed().as_secs_f64())
            .unwrap_or(0.0);
        match result {
            Ok(h) => {
                self.status = format!("done in {secs:.2} s ({})", h.schedule);
                self.last_recompute = Some(secs);
                self.history = Some(h);
                self.compute_step_errors();
                if self.clip.is_none() {
                    self.show_step(self.selected);
                }
            }
            Err(sampler::SampleError::Cancelled) => self.status = "paused (cancelled)".into(),
            Err(e) => self.status = format!("error: {e}"),
        }
    }

    /// Shows the preview projection once its thread is done (if that step is still shown).
    fn poll_preview(&mut self) {
        if !self
            .preview_job
            .as_ref()
            .is_some_and(|(_, j)| j.is_finished())
        {
            return;
        }
        let Some((k, job)) = self.preview_job.take() else {
            return;
        };
        let Some(a) = self.assets.clone() else { return };
        match job.join() {
            Ok(Ok((p, resets))) if k == self.selected && self.clip.is_none() => {
                self.views.phys_shown = Shown {
                    metrics: physics_metrics(&a.humanoid, &p),
                    tracking_mm: self
                        .views
                        .kinematic
                        .as_ref()
                        .map(|km| mean_distance(&a.humanoid, &p, km)),
                    resets: Some(resets),
                };
                self.views.lows[1] = lows_of(&a.humanoid, Some(&p));
                self.views.physics = Some(p);
            }
            Ok(Ok(_)) => {}
            Ok(Err(e)) => self.status = format!("preview projection: {e}"),
            Err(_) => self.status = "the preview projection stopped unexpectedly".into(),
        }
    }

    fn decode(&self, s: &Sample) -> Option<Motion> {
        let (a, m) = (self.assets.as_ref()?, self.model.as_ref()?);
        decode(&a.humanoid, &m.space.features(s), Placement::default()).ok()
    }

    fn compute_step_errors(&mut self) {
        let Some(h) = &self.history else { return };
        let Some(a) = &self.assets else { return };
        let mut out = Vec::new();
        for st in &h.steps {
            let k = self
                .decode(&st.denoised)
                .map(|m| physics_metrics(&a.humanoid, &m).phys_err_mm);
            let p = st
                .projected
                .as_ref()
                .and_then(|p| self.decode(p))
                .map(|m| physics_metrics(&a.humanoid, &m).phys_err_mm);
            out.push((k.unwrap_or(f32::NAN), p));
        }
        self.step_errors = out;
    }

    /// Shows step `k` (sampling order; `steps` = the final result) in the two views.
    pub fn show_step(&mut self, k: usize) {
        self.selected = k;
        let Some(h) = self.history.clone() else {
            return;
        };
        let Some(a) = self.assets.clone() else { return };
        let n = h.steps.len();
        let (kin, phys, preview, title) = if k >= n && h.schedule.post() > 0 {
            let kin = self.decode(&h.kinematic_result);
            let phys = self.decode(&h.result);
            (
                kin,
                phys,
                false,
                format!(
                    "final motion: {} post-processing projections",
                    h.schedule.post()
                ),
            )
        } else {
            // The final motion is the last step's x^ when that step is projected, else its x~.
            let last = k >= n;
            let Some(st) = h.steps.get(k.min(n.saturating_sub(1))) else {
                return;
            };
            let kin = self.decode(&st.denoised);
            let phys = st.projected.as_ref().and_then(|p| self.decode(p));
            let title = if last {
                format!("final motion ({})", h.schedule)
            } else {
                format!(
                    "step {} of {n}: t = {}, sigma = {:.3}",
                    k + 1,
                    n - 1 - k,
                    st.sigma
                )
            };
            (kin, phys, false, title)
        };
        let (phys, preview, resets) = match (phys, &kin) {
            (Some(p), _) => (Some(p), preview, None),
            (None, Some(km)) => {
                // Not projected in this schedule: a preview projection, not fed back, computed
                // on its own thread (`poll_preview` shows it when it is done).
                let cfg = ProjectionConfig {
                    residual_budget: self.settings.budget,
                    ..Default::default()
                };
                let (hu, m) = (a.humanoid.clone(), km.clone());
                let job = std::thread::spawn(move || {
                    project(&hu, &m, &mut TrackingPolicy::new(), &cfg)
                        .map(|(p, r)| (p, r.resets))
                        .map_err(|e| e.to_string())
                });
                self.preview_job = Some((k, job));
                (None, true, None)
            }
            _ => (None, false, None),
        };
        let kin_shown = kin.as_ref().map(|m| Shown {
            metrics: physics_metrics(&a.humanoid, m),
            ..Default::default()
        });
        let phys_shown = phys.as_ref().map(|p| Shown {
            metrics: physics_metrics(&a.humanoid, p),
            tracking_mm: kin.as_ref().map(|km| mean_distance(&a.humanoid, p, km)),
            resets,
        });
        self.views = Views {
            kin_shown: kin_shown.unwrap_or_default(),
            phys_shown: phys_shown.unwrap_or_default(),
            lows: [
                lows_of(&a.humanoid, kin.as_ref()),
                lows_of(&a.humanoid, phys.as_ref()),
            ],
            kinematic: kin,
            physics: phys,
            preview,
            title,
        };
    }

    /// Shows a motion (a clip or a file) and its projection, without diffusion.
    pub fn show_motion(&mut self, name: &str, m: Motion) {
        let Some(a) = self.assets.clone() else { return };
        let cfg = ProjectionConfig {
            residual_budget: self.settings.budget,
            ..Default::default()
        };
        let projected = project(&a.humanoid, &m, &mut TrackingPolicy::new(), &cfg);
        let (phys, resets) = match projected {
            Ok((p, r)) => (Some(p), Some(r.resets)),
            Err(e) => {
                self.status = format!("{name}: {e}");
                (None, None)
            }
        };
        self.views = Views {
            kin_shown: Shown {
                metrics: physics_metrics(&a.humanoid, &m),
                ..Default::default()
            },
            phys_shown: phys
                .as_ref()
                .map(|p| Shown {
                    metrics: physics_metrics(&a.humanoid, p),
                    tracking_mm: Some(mean_distance(&a.humanoid, p, &m)),
                    resets,
                })
                .unwrap_or_default(),
            lows: [
                lows_of(&a.humanoid, Some(&m)),
                lows_of(&a.humanoid, phys.as_ref()),
            ],
            physics: phys,
            kinematic: Some(m.clone()),
            preview: false,
            title: format!("{name} (no diffusion)"),
        };
        self.clip = Some(m);
        self.clip_name = name.into();
        self.frame = 0.0;
    }

    /// Toggles projection at step `k` and recomputes from there.
    pub fn toggle_step(&mut self, k: usize) {
        if k < self.mask.len() && !self.busy() {
            self.mask[k] = !self.mask[k];
            self.settings.schedule = self.schedule().to_string();
            self.start_run(Some(k));
        }
    }

    fn preset(&mut self, text: &str) {
        let steps = self.settings.steps;
        let old_mask = self.mask.clone();
        let old_post = self.post;
        self.set_schedule_text(text, steps);
        let first = (0..steps).find(|&k| old_mask.get(k) != self.mask.get(k));
        let k = match first {
            Some(k) => Some(k),
            None if old_post != self.post => Some(steps),
            None => return,
        };
        self.start_run(k);
    }

    fn frames_len(&self) -> usize {
        self.views
            .kinematic
            .as_ref()
            .map_or(1, |m| m.frames.len().max(1))
    }

    fn settings_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("physdiff");
        ui.label("PhysDiff: diffusion with a physics projection inside the loop.");
        ui.separator();
        let classes: Vec<String> = self
            .model
            .as_ref()
            .map(|m| m.info.classes.clone())
            .unwrap_or_default();
        let mut rerun = false;
        egui::Grid::new("settings").num_columns(2).show(ui, |ui| {
            ui.label("action");
            egui::ComboBox::from_id_salt("action")
                .selected_text(&self.settings.action)
                .show_ui(ui, |ui| {
                    for c in &classes {
                        rerun |= ui
                            .selectable_value(&mut self.settings.action, c.clone(), c)
                            .changed();
                    }
                });
            ui.end_row();
            ui.label("seed");
            rerun |= ui
                .add(egui::DragValue::new(&mut self.settings.seed))
                .changed();
            ui.end_row();
            let s = &mut self.settings;
            rerun |= slider_row_ui(
                ui,
                "frames",
                "length at 30 fps (the model's range: 30-120)",
                egui::Slider::new(&mut s.frames, 30..=120),
            );
            rerun |= slider_row_ui(
                ui,
                "steps",
                "sampling steps S (the noise schedule respaced)",
                egui::Slider::new(&mut s.steps, 5..=100),
            );
            rerun |= slider_row_ui(
                ui,
                "guidance",
                "classifier-free guidance scale w",
                egui::Slider::new(&mut s.guidance, 0.0..=5.0),
            );
            rerun |= slider_row_ui(
                ui,
                "eta",
                "the paper's eta: 0 = DDPM-like (fresh noise), 1 = deterministic DDIM",
                egui::Slider::new(&mut s.eta, 0.0..=1.0),
            );
            rerun |= slider_row_ui(
                ui,
                "residual budget",
                "largest residual force on the root, in body weights (upward at most 0.3)",
                egui::Slider::new(&mut s.budget, 0.0..=2.0),
            );
        });
        if rerun && !self.busy() {
            self.history = None;
            self.start_run(None);
        }
        ui.horizontal(|ui| {
            if ui
                .add_enabled(!self.busy(), egui::Button::new("Run"))
                .clicked()
            {
                self.history = None;
                self.start_run(None);
            }
            if ui
                .add_enabled(!self.busy(), egui::Button::new("New seed"))
                .clicked()
            {
                self.settings.seed += 1;
                self.history = None;
                self.start_run(None);
            }
            if ui
                .add_enabled(self.busy(), egui::Button::new("Pause"))
                .on_hover_text("cancel the run in progress")
                .clicked()
                && let Some(j) = &self.job
            {
                j.cancel();
            }
            if ui
                .button("Step")
                .on_hover_text("show the next sampling step")
                .clicked()
            {
                let n = self.mask.len();
                self.show_step((self.selected + 1).min(n));
            }
        });
        if let Some(j) = &self.job {
            let (done, total) = j.progress();
            ui.add(
                egui::ProgressBar::new(done as f32 / total.max(1) as f32)
                    .text(format!("{done} / {total} steps")),
            );
        }
        ui.label(&self.status);
        if let Some(s) = self.last_recompute {
            ui.label(format!("last run or recompute: {s:.2} s"));
        }
        ui.separator();
        self.metrics_ui(ui);
        ui.separator();
        self.plots_ui(ui);
        ui.separator();
        self.motion_source_ui(ui);
    }

    fn metrics_ui(&mut self, ui: &mut egui::Ui) {
        ui.strong(&self.views.title);
        egui::Grid::new("metrics").num_columns(3).striped(true).show(ui, |ui| {
            ui.label("mm");
            ui.label("x~ kinematic").on_hover_text("x~: the denoiser's estimate of the clean motion at this step");
            ui.label(if self.views.preview { "x^ physics (preview)" } else { "x^ physics" })
                .on_hover_text("x^: what the simulated humanoid did when it tried to imitate x~ (the projection)");
            ui.end_row();
            let (k, p) = (self.views.kin_shown, self.views.phys_shown);
            for (name, a, b) in [
                ("penetrate", k.metrics.penetrate_mm, p.metrics.penetrate_mm),
                ("float", k.metrics.float_mm, p.metrics.float_mm),
                ("skate", k.metrics.skate_mm, p.metrics.skate_mm),
                ("phys-err", k.metrics.phys_err_mm, p.metrics.phys_err_mm),
            ] {
                ui.label(name);
                ui.label(format!("{a:.2}"));
                ui.label(if self.views.physics.is_some() { format!("{b:.2}") } else { "-".into() });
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

    fn plots_ui(&mut self, ui: &mut egui::Ui) {
        use egui_plot::{Legend, Line, Plot, PlotPoints, Points};
        ui.label("phys-err (mm) across sampling steps");
        let kin: PlotPoints = self
            .step_errors
            .iter()
            .enumerate()
            .filter(|(_, e)| e.0.is_finite())
            .map(|(k, e)| [k as f64, f64::from(e.0)])
            .collect();
        let proj: PlotPoints = self
            .step_errors
            .iter()
            .enumerate()
            .filter_map(|(k, e)| e.1.map(|p| [k as f64, f64::from(p)]))
            .collect();
        Plot::new("steps_plot")
            .height(120.0)
            .legend(Legend::default())
            .show(ui, |p| {
                p.line(Line::new("x~", kin));
                p.points(Points::new("x^", proj).radius(3.0));
            });
        ui.label("lowest point (mm) over frames");
        let k = PlotPoints::from(self.views.lows[0].clone());
        let p = PlotPoints::from(self.views.lows[1].clone());
        Plot::new("low_plot")
            .height(120.0)
            .legend(Legend::default())
            .show(ui, |pl| {
                pl.line(Line::new("x~", k));
                pl.line(Line::new("x^", p));
            });
    }

    fn motion_source_ui(&mut self, ui: &mut egui::Ui) {
        ui.label("Any motion, without diffusion:");
        let clips = self.clip_names.clone();
        let mut pick = None;
        egui::ComboBox::from_id_salt("clip")
            .selected_text(if self.clip.is_some() {
                self.clip_name.as_str()
            } else {
                "bundled clip"
            })
            .show_ui(ui, |ui| {
                for c in &clips {
                    if ui.selectable_label(false, c).clicked() {
                        pick = Some(c.clone());
                    }
                }
            });
        if let (Some(name), Some(a)) = (pick, self.assets.clone()) {
            match a.catalogue().map_err(|e| anyhow!("{e}")).and_then(|cat| {
                let c = cat.get(&name).ok_or_else(|| anyhow!("no clip {name}"))?;
                Ok(cat.load_motion(c, &a.humanoid)?)
            }) {
                Ok(m) => self.show_motion(&name, m),
                Err(e) => self.status = format!("{e}"),
            }
        }
        ui.horizontal(|ui| {
            ui.text_edit_singleline(&mut self.file_path)
                .on_hover_text(".json, .bvh or DeepMimic .txt; or drop a file on the window");
            if ui.button("Open").clicked() {
                let p = PathBuf::from(self.file_path.trim());
                self.open_file(&p);
            }
        });
        if self.clip.is_some() && ui.button("Back to diffusion").clicked() {
            self.clip = None;
            self.show_step(self.selected);
        }
    }

    fn open_file(&mut self, p: &std::path::Path) {
        let Some(a) = self.assets.clone() else { return };
        match sim::files::read_motion(p, &a.humanoid) {
            Ok(l) => {
                let name = p
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                self.show_motion(&name, l.motion);
            }
            Err(e) => self.status = format!("cannot open: {e}"),
        }
    }

    fn strip_ui(&mut self, ui: &mut egui::Ui) {
        let n = self.mask.len();
        ui.horizontal(|ui| {
            ui.label("steps").on_hover_text("one cell per sampling step, from noise (left) to clean (right); click to show it. The row below turns projection at that step on or off: a projection replaces x~ by x^ before the next step.");
            ui.label("preset");
            for (label, text) in [
                ("none", "none"),
                ("end4space1 (paper)", "end4space1"),
                ("uniform4", "uniform4"),
                ("start3end1", "start3end1"),
                ("post-processing", "post1"),
                ("all", "all"),
            ] {
                if ui.add_enabled(!self.busy(), egui::Button::new(label).small()).clicked() {
                    self.preset(text);
                }
            }
            ui.label(format!("schedule: {}", self.settings.schedule));
        });
        let width = ((ui.available_width() - 110.0) / n.max(1) as f32 - 1.0).clamp(3.0, 22.0);
        let mut toggle = None;
        let mut select = None;
        ui.horizontal(|ui| {
            ui.spacing_mut().item_spacing.x = 1.0;
            ui.label("show ");
            for k in 0..=n {
                let selected = k == self.selected;
                let fill = if selected {
                    egui::Color32::from_rgb(60, 110, 200)
                } else {
                    egui::Color32::from_gray(90)
                };
                let label = if k == n { "end" } else { "" };
                let b = egui::Button::new(label)
                    .fill(fill)
                    .min_size(egui::vec2(if k == n { 30.0 } else { width }, 16.0));
                let name = if k == n {
                    "show the final motion".to_string()
                } else {
                    format!("show step {}", k + 1)
                };
                let r = ui.add(b);
                r.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, &name));
                let r = r.on_hover_text(if k == n {
                    "the final motion".to_string()
                } else {
                    format!("step {}: t = {}", k + 1, n - 1 - k)
                });
                if r.clicked() {
                    select = Some(k);
                }
            }
        });
        ui.horizontal(|ui| {
            ui.spacing_mut().item_spacing.x = 1.0;
            ui.label("proj ");
            for k in 0..n {
                let on = self.mask[k];
                let fill = if on {
                    egui::Color32::from_rgb(230, 140, 30)
                } else {
                    egui::Color32::from_gray(50)
                };
                let r = ui.add_enabled(
                    !self.busy(),
                    egui::Button::new("")
                        .fill(fill)
                        .min_size(egui::vec2(width, 12.0)),
                );
                let name = format!("projection at step {}", k + 1);
                r.widget_info(|| {
                    egui::WidgetInfo::labeled(egui::Role::Button, !self.busy(), &name)
                });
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
        if let Some(k) = select {
            self.clip = None;
            self.show_step(k);
        }
        if let Some(k) = toggle {
            self.toggle_step(k);
        }
    }

    fn timeline_ui(&mut self, ui: &mut egui::Ui) {
        let len = self.frames_len();
        ui.horizontal(|ui| {
            if ui
                .button(if self.playing { "Pause" } else { "Play" })
                .on_hover_text("space")
                .clicked()
            {
                self.playing = !self.playing;
            }
            let mut f = self.frame as usize;
            if ui
                .add(egui::Slider::new(&mut f, 0..=len - 1).text("frame"))
                .changed()
            {
                self.frame = f as f32;
                self.playing = false;
            }
            ui.label(format!("{:.2} s", self.frame / 30.0));
            ui.label("speed");
            egui::ComboBox::from_id_salt("speed")
                .selected_text(format!("{}x", self.settings.speed))
                .show_ui(ui, |ui| {
                    for s in [0.25f32, 0.5, 1.0, 2.0] {
                        ui.selectable_value(&mut self.settings.speed, s, format!("{s}x"));
                    }
                });
            ui.checkbox(&mut self.settings.looping, "loop");
            ui.checkbox(&mut self.settings.follow, "follow");
            ui.checkbox(&mut self.settings.ghost, "ghost of x~");
            if ui.button("Frame all").clicked() {
                self.frame_all();
            }
            if ui
                .button("Screenshot")
                .on_hover_text("P: a PNG of both views, rendered offscreen")
                .clicked()
            {
                self.shot_requested = true;
            }
            for ext in ["glb", "bvh"] {
                if ui
                    .button(format!("Export .{ext}"))
                    .on_hover_text(if ext == "glb" {
                        "glTF animation: the physics motion and the kinematic one 1 m to its right"
                    } else {
                        "BVH of the physics motion (the kinematic one if there is none)"
                    })
                    .clicked()
                {
                    self.export(ext);
                }
            }
            ui.add(egui::DragValue::new(&mut self.settings.shot_size[0]).range(64..=4096));
            ui.label("x");
            ui.add(egui::DragValue::new(&mut self.settings.shot_size[1]).range(64..=4096));
            if ui.button("?").clicked() {
                self.help = !self.help;
            }
            ui.label(format!("{:.0} fps", self.fps_estimate));
        });
    }

    /// Writes the shown motions to `physdiff-<action>-seed<S>.<ext>` in the working directory.
    fn export(&mut self, ext: &str) {
        let Some(a) = &self.assets else { return };
        let name = if self.clip.is_some() {
            self.clip_name.replace('.', "_")
        } else {
            format!("{}-seed{}", self.settings.action, self.settings.seed)
        };
        let path = std::env::current_dir()
            .unwrap_or_default()
            .join(format!("physdiff-{name}.{ext}"));
        let result = match (&self.views.physics, &self.views.kinematic) {
            (Some(p), Some(k)) => {
                sim::files::write_motion(&a.humanoid, &path, "physics", p, &[("kinematic", k)])
            }
            (None, Some(k)) => sim::files::write_motion(&a.humanoid, &path, "kinematic", k, &[]),
            _ => {
                self.status = "nothing to export yet".into();
                return;
            }
        };
        self.status = match result {
            Ok(()) => format!("exported {}", path.display()),
            Err(e) => format!("export failed: {e}"),
        };
    }

    fn frame_all(&mut self) {
        let Some(m) = &self.views.kinematic else {
            return;
        };
        let (mut lo, mut hi) = (
            glam::Vec3::splat(f32::INFINITY),
            glam::Vec3::splat(f32::NEG_INFINITY),
        );
        for p in &m.frames {
            lo = lo.min(p.root_pos);
            hi = hi.max(p.root_pos);
        }
        self.settings.follow = false;
        self.settings.camera.target = (lo + hi) / 2.0;
        self.settings.camera.distance = ((hi - lo).length() * 1.4).max(3.0);
    }

    fn view_ui(&mut self, ui: &mut egui::Ui, id: usize, rect: egui::Rect) {
        let response = ui.interact(
            rect,
            egui::Id::unique(("physdiff-view", id)),
            egui::Sense::click_and_drag(),
        );
        let cam = &mut self.settings.camera;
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
            self.settings.follow = false;
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            cam.distance = (cam.distance * (1.0 - scroll * 0.002)).clamp(0.5, 50.0);
        }
        let motion = if id == 0 {
            &self.views.kinematic
        } else {
            &self.views.physics
        };
        let ghost = if id == 1 && self.settings.ghost {
            self.views.kinematic.as_ref()
        } else {
            None
        };
        let (Some(meshes), Some(a)) = (self.meshes, self.assets.as_ref()) else {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                self.error.clone().unwrap_or_default(),
                egui::FontId::proportional(14.0),
                egui::Color32::RED,
            );
            return;
        };
        let frame = self.frame as usize;
        if let Some(m) = motion {
            let list = scene(&a.humanoid, meshes, m, frame, ghost, id == 1);
            let cb = ViewCallback {
                view: id,
                camera: self.settings.camera,
                aspect: rect.width() / rect.height().max(1.0),
                list,
            };
            ui.painter()
                .add(egui_wgpu::Callback::new_paint_callback(rect, cb));
        }
        let label = if id == 0 && self.clip.is_some() {
            format!("the motion: {}", self.clip_name)
        } else if id == 0 {
            "kinematic x~ (the denoiser's estimate)".to_string()
        } else if self.views.preview {
            "physics x^: PREVIEW, not fed back (this step is not projected)".to_string()
        } else {
            "physics x^ (the projection)".to_string()
        };
        ui.painter().text(
            rect.left_top() + egui::vec2(8.0, 6.0),
            egui::Align2::LEFT_TOP,
            label,
            egui::FontId::proportional(15.0),
            egui::Color32::from_gray(20),
        );
        if motion.is_none() {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                if self.busy() || self.preview_job.is_some() {
                    "computing..."
                } else {
                    "nothing to show"
                },
                egui::FontId::proportional(16.0),
                egui::Color32::from_gray(60),
            );
        }
    }

    fn keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let len = self.frames_len() as f32;
        ctx.input(|i| {
            if i.key_pressed(egui::Key::Space) {
                self.playing = !self.playing;
            }
            if i.key_pressed(egui::Key::ArrowRight) {
                self.frame = (self.frame + 1.0).min(len - 1.0);
                self.playing = false;
            }
            if i.key_pressed(egui::Key::ArrowLeft) {
                self.frame = (self.frame - 1.0).max(0.0);
                self.playing = false;
            }
            if i.key_pressed(egui::Key::P) {
                self.shot_requested = true;
            }
            if i.key_pressed(egui::Key::H) || i.key_pressed(egui::Key::F1) {
                self.help = !self.help;
            }
        });
        let (up, down) = ctx.input(|i| {
            (
                i.key_pressed(egui::Key::ArrowUp),
                i.key_pressed(egui::Key::ArrowDown),
            )
        });
        let n = self.mask.len();
        if up {
            self.show_step((self.selected + 1).min(n));
        }
        if down {
            self.show_step(self.selected.saturating_sub(1));
        }
        let dropped = ctx.input(|i| i.raw.dropped_files.first().map(|f| f.path().to_path_buf()));
        if let Some(p) = dropped {
            self.open_file(&p);
        }
    }

    fn bench_tick(&mut self, dt: f64) {
        let busy = self.busy();
        let Some(b) = self.bench.as_mut() else { return };
        let started = *b.started.get_or_insert_with(Instant::now);
        if busy {
            b.busy.0 += 1;
            b.busy.1 += dt;
        } else {
            b.idle.0 += 1;
            b.idle.1 += dt;
        }
        let due = b
            .last_toggle
            .is_none_or(|t| t.elapsed().as_secs_f64() > 3.0);
        let mut toggle = None;
        if !busy && due && started.elapsed().as_secs_f64() > 3.0 && self.history.is_some() {
            if b.toggles > 0
                && let Some(s) = self.last_recompute
            {
                b.recompute_secs.push(s);
            }
            b.toggles += 1;
            b.last_toggle = Some(Instant::now());
            toggle = Some(self.mask.len().saturating_sub(8));
            eprintln!(
                "viewer bench: idle {:.1} fps ({} frames), during recompute {:.1} fps ({} frames), toggle -> final motion {:?} s",
                b.idle.0 as f64 / b.idle.1.max(1e-9),
                b.idle.0,
                b.busy.0 as f64 / b.busy.1.max(1e-9),
                b.busy.0,
                b.recompute_secs
            );
        }
        if let Some(k) = toggle {
            self.toggle_step(k);
        }
    }

    fn tick(&mut self, ctx: &egui::Context) {
        let now = Instant::now();
        let raw = self
            .last_tick
            .map(|t| (now - t).as_secs_f64())
            .unwrap_or(0.0);
        let dt = (raw as f32).min(0.1);
        if self.bench.is_some() && self.last_tick.is_some() {
            self.bench_tick(raw);
            ctx.request_repaint();
        }
        self.last_tick = Some(now);
        if dt > 0.0 {
            self.fps_estimate = 0.9 * self.fps_estimate + 0.1 / dt;
        }
        let len = self.frames_len() as f32;
        if self.playing {
            self.frame += dt * 30.0 * self.settings.speed;
            if self.frame > len - 1.0 {
                self.frame = if self.settings.looping {
                    0.0
                } else {
                    len - 1.0
                };
            }
        }
        self.frame = self.frame.clamp(0.0, (len - 1.0).max(0.0));
        if self.settings.follow
            && let Some(m) = &self.views.kinematic
            && let Some(p) = m.frames.get(self.frame as usize)
        {
            let t = glam::Vec3::new(p.root_pos.x, 0.8, p.root_pos.z);
            self.settings.camera.target = self.settings.camera.target.lerp(t, 0.2);
        }
        if self.playing || self.busy() {
            ctx.request_repaint();
        }
    }

    fn screenshot(&mut self, frame: &eframe::Frame) {
        let (Some(rs), Some(a), Some(meshes)) =
            (frame.wgpu_render_state(), self.assets.as_ref(), self.meshes)
        else {
            self.status = "no renderer for a screenshot".into();
            return;
        };
        let [w, h] = self.settings.shot_size;
        let f = self.frame as usize;
        let mut views = Vec::new();
        for (i, m) in [&self.views.kinematic, &self.views.physics]
            .into_iter()
            .enumerate()
        {
            let list = m
                .as_ref()
                .map(|m| {
                    scene(
                        &a.humanoid,
                        meshes,
                        m,
                        f,
                        if i == 1 && self.settings.ghost {
                            self.views.kinematic.as_ref()
                        } else {
                            None
                        },
                        i == 1,
                    )
                })
                .unwrap_or_default();
            views.push(offscreen::ShotView {
                camera: self.settings.camera,
                list,
                label: if i == 0 {
                    "kinematic x~".into()
                } else if self.views.preview {
                    "physics x^ (preview)".into()
                } else {
                    "physics x^".into()
                },
            });
        }
        let path = std::env::current_dir().unwrap_or_default().join(format!(
            "physdiff-{}-seed{}-frame{f}.png",
            self.settings.action, self.settings.seed
        ));
        let result = offscreen::render_views(&rs.device, &rs.queue, &a.humanoid, &views, w, h)
            .and_then(|rgba| {
                let font = std::fs::read(a.dir.join("fonts/DejaVuSans.ttf"))?;
                let labels: Vec<String> = views.iter().map(|v| v.label.clone()).collect();
                offscreen::save_png(rgba, w, h, &labels, &font, &path)
            });
        self.status = match result {
            Ok(()) => format!("screenshot written to {}", path.display()),
            Err(e) => format!("screenshot failed: {e:#}"),
        };
    }

    fn help_ui(&mut self, ctx: &egui::Context) {
        let mut open = self.help;
        egui::Window::new("Keys and ideas").open(&mut open).show(ctx, |ui| {
            ui.label("space: play / pause    left / right: one frame    up / down: next / previous sampling step");
            ui.label("P: screenshot (PNG, rendered offscreen)    H or F1: this help");
            ui.label("drag: orbit    right-drag: pan    scroll: zoom");
            ui.separator();
            ui.label("x_t: the noisy motion at diffusion step t (pure noise at the first step).");
            ui.label("x~: the denoiser's estimate of the clean motion from x_t (left view).");
            ui.label("x^: the projection of x~: what a simulated humanoid does when it tries to imitate it (right view).");
            ui.label("A projection step feeds x^ instead of x~ into the next sampling step; that is PhysDiff.");
            ui.label("Red: below the ground. Blue bar: the gap under a floating body. Green: a foot in contact; orange: sliding.");
        });
        self.help = open;
    }
}

/// Mean distance (mm) between the bodies of two motions.
fn mean_distance(h: &sim::Humanoid, a: &Motion, b: &Motion) -> f32 {
    let n = a.frames.len().min(b.frames.len()).max(1);
    a.frames
        .iter()
        .zip(&b.frames)
        .map(|(p, q)| pose_distance(h, p, q) * 1000.0)
        .sum::<f32>()
        / n as f32
}

/// The paint callback of one 3D view.
struct ViewCallback {
    view: usize,
    camera: Camera,
    aspect: f32,
    list: render::DrawList,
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

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.poll_job();
        self.poll_preview();
        if self.preview_job.is_some() {
            ctx.request_repaint();
        }
        self.keys(&ctx);
        self.tick(&ctx);
        if self.shot_requested {
            self.shot_requested = false;
            self.screenshot(frame);
        }
        egui::Panel::left("side")
            .default_size(330.0)
            .resizable(true)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.settings_ui(ui));
            });
        egui::Panel::bottom("bottom").show(ui, |ui| {
            if let Some(e) = &self.error {
                ui.colored_label(egui::Color32::RED, e);
            }
            self.strip_ui(ui);
            self.timeline_ui(ui);
        });
        egui::CentralPanel::default().show(ui, |ui| {
            let r = ui.available_rect_before_wrap();
            let half =
                egui::Rect::from_min_size(r.min, egui::vec2(r.width() / 2.0 - 2.0, r.height()));
            let right =
                egui::Rect::from_min_size(egui::pos2(r.center().x + 2.0, r.min.y), half.size());
            ui.painter()
                .rect_filled(half, 0.0, egui::Color32::from_rgb(237, 240, 245));
            ui.painter()
                .rect_filled(right, 0.0, egui::Color32::from_rgb(237, 240, 245));
            self.view_ui(ui, 0, half);
            self.view_ui(ui, 1, right);
        });
        self.help_ui(&ctx);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        // The benchmark mode's automatic toggles are not the user's settings.
        if self.bench.is_some() {
            return;
        }
        eframe::set_value(storage, SETTINGS_KEY, &self.settings);
    }
}

/// Opens the viewer window; `open` is shown first (a motion file beside its projection).
pub fn run(open: Option<PathBuf>) -> Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("physdiff")
            .with_inner_size([1280.0, 720.0])
            .with_drag_and_drop(true),
        depth_buffer: 32,
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "physdiff",
        options,
        Box::new(move |cc| {
            let mut app = ViewerApp::new(cc);
            if let Some(p) = &open {
                app.open_file(p);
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

/// One row of a settings grid: a label with its hover text and a slider; `true` when a drag of
/// the slider ended (the moment to recompute).
fn slider_row_ui(ui: &mut egui::Ui, label: &str, hover: &str, slider: egui::Slider) -> bool {
    ui.label(label).on_hover_text(hover);
    let done = ui.add(slider).drag_stopped();
    ui.end_row();
    done
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;

    fn wait_idle(h: &mut Harness<'_, ViewerApp>) {
        let start = Instant::now();
        loop {
            h.step();
            if !h.state().busy() {
                h.step();
                return;
            }
            assert!(start.elapsed().as_secs() < 300, "the run did not finish");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }

    /// Drives the viewer like a person: it samples on start-up, a click shows a step, a click on
    /// that step's projection cell recomputes from there, and the history and metrics change.
    #[test]
    fn toggling_a_step_recomputes_from_it() {
        let mut h = Harness::builder()
            .with_size(egui::vec2(1280.0, 720.0))
            .build_eframe(|cc| ViewerApp::new(cc));
        wait_idle(&mut h);
        assert!(
            h.state()
                .error
                .as_deref()
                .is_none_or(|e| e.contains("no wgpu renderer")),
            "{:?}",
            h.state().error
        );
        let before = h
            .state()
            .history()
            .cloned()
            .expect("a history after start-up");
        assert_eq!(before.steps.len(), 50);
        assert_eq!(
            before
                .steps
                .iter()
                .filter(|s| s.projected.is_some())
                .count(),
            4,
            "end4space1"
        );
        h.get_by_label("show step 30").click();
        h.run_steps(2);
        assert!(
            h.state().views.title.starts_with("step 30 of 50"),
            "{}",
            h.state().views.title
        );
        assert!(
            h.state().views.preview,
            "step 30 is not projected: a preview"
        );
        let start = Instant::now();
        while h.state().views.physics.is_none() {
            assert!(
                start.elapsed().as_secs() < 120,
                "the preview projection did not come"
            );
            std::thread::sleep(std::time::Duration::from_millis(20));
            h.step();
        }
        let preview_metrics = h.state().physics_metrics().expect("a preview projection");
        h.get_by_label("projection at step 30").click();
        h.step();
        assert!(h.state().busy(), "the toggle starts a recompute");
        wait_idle(&mut h);
        let after = h
            .state()
            .history()
            .cloned()
            .expect("a history after the recompute");
        assert_eq!(
            after.steps[..29],
            before.steps[..29],
            "steps before the toggle are kept"
        );
        assert!(
            after.steps[29].projected.is_some(),
            "step 30 is projected now"
        );
        assert_ne!(after.result, before.result, "the final motion changed");
        assert!(
            !h.state().views.preview,
            "step 30's physics view is the real projection now"
        );
        let m = h.state().physics_metrics().expect("metrics");
        assert!(m.phys_err_mm.is_finite() && preview_metrics.phys_err_mm.is_finite());
        h.get_by_label("show the final motion").click();
        h.run_steps(2);
        assert!(
            h.state().views.title.starts_with("final motion"),
            "{}",
            h.state().views.title
        );
    }
}
