//! The viewer's run state, without any egui: the model, the sampling job and its history, the
//! schedule's step toggles, the step being shown, and the work off the UI thread (the sampler's
//! worker, preview projections, projections of opened motions, the per-step metrics).

use std::path::Path;
use std::time::Instant;

use physdiff::assets::Assets;
use physdiff::model::ModelInfo;
use physdiff::pipeline::FeatureSpace;
use physdiff::pipeline::SimProjection;
use physdiff::session::{ProjectionSettings, Session, SessionSettings};
use sampler::onnx::OnnxDenoiser;
use sampler::worker::{Job, Request, spawn};
use sampler::{History, Projection, ProjectionSchedule, Sample};
use sim::Motion;
use sim::physics::{ProjectionReport, physics_metrics};

use super::task::{Task, poll};
use super::views::{Shown, StepInfo, View, Views, lows_of};

/// A projection computed off the UI thread: the projected motion (none when the view already
/// shows it: a fed-back step's report is computed again) and its report.
type ProjectionTask = Task<Result<(Option<Motion>, ProjectionReport), String>>;

/// A video being written off the UI thread: its result (the path, or why not) and its progress
/// (frames done, frames in all).
type VideoTask = (
    Task<Result<String, String>>,
    std::sync::Arc<[std::sync::atomic::AtomicUsize; 2]>,
);

/// Phys-err of x~ (and of x^ where projected) per sampling step.
pub type StepErrors = Vec<(f32, Option<f32>)>;

/// One line for the user about what they asked for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    /// What happened.
    pub text: String,
    /// It failed (drawn in red).
    pub error: bool,
}

/// Everything about the run that the panels show and change.
#[derive(Debug, Default)]
pub struct RunState {
    /// The assets (the humanoid, the clips), if they loaded.
    pub assets: Option<Assets>,
    model: Option<ModelInfo>,
    /// The model's feature space (what the history's samples are in).
    space: Option<FeatureSpace>,
    denoiser: Option<OnnxDenoiser>,
    job: Option<Job<OnnxDenoiser, SimProjection>>,
    /// The projection the last finished run used (its settings), to compute a fed-back step's
    /// report again.
    run_projection: Option<SimProjection>,
    job_started: Option<Instant>,
    /// The history of the last finished run.
    pub history: Option<History>,
    /// Projection per sampling step (sampling order).
    pub mask: Vec<bool>,
    /// Post-processing projections.
    pub post: usize,
    /// Selected step (sampling order); `steps` = the final result.
    pub selected: usize,
    /// What the two views show.
    pub views: Views,
    /// Phys-err of x~ and x^ per step, for the plot.
    pub step_errors: StepErrors,
    step_errors_task: Option<Task<StepErrors>>,
    /// A clip or file shown instead of diffusion, and its name.
    pub clip: Option<(String, Motion)>,
    /// The bundled clips' names.
    pub clip_names: Vec<String>,
    /// The projection of step `.0` (a preview) or of the opened motion (`None`).
    projecting: Option<(Option<usize>, ProjectionTask)>,
    /// Set when a new motion is shown, so that playback starts from its first frame.
    rewind: bool,
    /// One line about the last thing that happened.
    pub status: String,
    /// The outcome of the last thing the user asked for (an export, a file, a screenshot, a
    /// video), shown in the bottom bar over the views until the next one or until dismissed.
    pub message: Option<Message>,
    /// What keeps the viewer from working (no assets, no model, no renderer).
    pub error: Option<String>,
    /// A warning that stays while the viewer runs (its saved settings were not used, and why).
    pub notice: Option<String>,
    /// How files of other skeletons are retargeted (`view --skeleton-map/--units/--up`).
    pub retarget_options: sim::retarget::RetargetOptions,
    /// How the shown file was retargeted onto the humanoid (a BVH of another skeleton).
    pub retarget: Option<sim::retarget::RetargetReport>,
    /// Seconds of the last run or recompute.
    pub last_recompute: Option<f64>,
    /// A run kept for comparison, drawn below the current views ([`super::pin`]).
    pub pinned: Option<super::pin::Pinned>,
    video: Option<VideoTask>,
}

impl RunState {
    /// The assets (or why there are none) and the model loaded (errors are kept in
    /// [`RunState::error`]), nothing started; the step toggles follow `settings`' schedule.
    pub fn with_assets(
        settings: &SessionSettings,
        assets: Result<Assets, physdiff::assets::AssetError>,
    ) -> Self {
        let mut run = Self::default();
        match assets {
            Ok(a) => {
                match physdiff::model::load_denoiser(
                    &a.dir,
                    &a.humanoid,
                    physdiff::model::DENOISER_THREADS,
                ) {
                    Ok((model, denoiser)) => {
                        run.space = Some(model.feature_space());
                        run.model = Some(model);
                        run.denoiser = Some(denoiser);
                    }
                    Err(e) => run.error = Some(format!("{e:#}")),
                }
                run.clip_names = a
                    .catalogue()
                    .map(|c| c.clips.iter().map(|c| c.name.clone()).collect())
                    .unwrap_or_default();
                run.assets = Some(a);
            }
            Err(e) => run.error = Some(format!("{e:#}")),
        }
        let steps = settings.sampling.steps.max(1);
        run.set_schedule(&settings.schedule, steps);
        run.selected = steps;
        run
    }

    /// The model's action classes.
    pub fn classes(&self) -> &[String] {
        self.model.as_ref().map_or(&[], |m| &m.classes)
    }

    /// The model's styles (empty for a model without them).
    pub fn styles(&self) -> &[String] {
        self.model.as_ref().map_or(&[], |m| &m.styles)
    }

    /// The model's shortest and longest motion (frames).
    pub fn length_range(&self) -> [usize; 2] {
        self.model.as_ref().map_or([30, 120], |m| m.length_range)
    }

    /// The step toggles of `schedule` over `steps` steps.
    pub fn set_schedule(&mut self, schedule: &ProjectionSchedule, steps: usize) {
        self.mask = schedule.mask(steps);
        self.post = schedule.post();
    }

    /// The schedule that the step toggles describe (by its preset name when it is one).
    pub fn schedule(&self) -> ProjectionSchedule {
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

    /// Whether a projection for a view is being computed.
    pub fn projecting(&self) -> bool {
        self.projecting.is_some()
    }

    /// Steps done and steps in all of the run in progress.
    pub fn progress(&self) -> Option<(usize, usize)> {
        self.job.as_ref().map(|j| j.progress())
    }

    /// Cancels the run in progress.
    pub fn cancel(&self) {
        if let Some(j) = &self.job {
            j.cancel();
        }
    }

    /// `true` once after a new motion was shown (playback goes back to its first frame).
    pub fn take_rewind(&mut self) -> bool {
        std::mem::take(&mut self.rewind)
    }

    /// Starts a run of `settings` from scratch (`resume = None`) or from step `k` of the current
    /// history, on the sampler's worker thread. The length is clamped to the model's range.
    pub fn start_run(&mut self, settings: &mut SessionSettings, resume: Option<usize>) {
        if self.job.is_some() {
            return;
        }
        if self.mask.len() != settings.sampling.steps {
            self.set_schedule(&settings.schedule, settings.sampling.steps);
        }
        let (Some(model), Some(assets)) = (self.model.as_ref(), self.assets.as_ref()) else {
            return;
        };
        let [lo, hi] = model.length_range;
        settings.sampling.frames = settings.sampling.frames.clamp(lo, hi);
        let run = SessionSettings {
            schedule: self.schedule(),
            ..settings.clone()
        };
        let session = match Session::new(model, &assets.humanoid, run) {
            Ok(s) => s,
            Err(e) => {
                self.status = e.to_string();
                return;
            }
        };
        let Some(denoiser) = self.denoiser.take() else {
            return;
        };
        let steps = settings.sampling.steps;
        let resume = match (resume, self.history.clone()) {
            (Some(k), Some(h)) if h.steps.len() == steps => Some((h, k)),
            _ => None,
        };
        self.status = match &resume {
            Some((_, k)) => format!("recomputing from step {} of {steps}", k + 1),
            None => "sampling".into(),
        };
        if !(self.clip.is_some() && resume.is_none() && self.history.is_none()) {
            self.clip = None;
            self.retarget = None;
        }
        let request = Request {
            cond: session.condition(),
            sampler: session.sampler,
            frames: session.settings.sampling.frames,
            dim: session.dim,
            schedule: session.settings.schedule,
            resume,
        };
        self.job = Some(spawn(request, denoiser, session.projection));
        self.job_started = Some(Instant::now());
    }

    /// Picks up whatever finished off the UI thread: the run (then its step is shown), the
    /// per-step metrics and a projection for a view. `projection` is what a preview uses.
    pub fn poll(&mut self, projection: &ProjectionSettings) {
        self.poll_job(projection);
        if let Some(done) = poll(&mut self.step_errors_task) {
            self.step_errors = done.unwrap_or_default();
        }
        self.poll_projection();
        if self.video.as_ref().is_some_and(|(t, _)| t.is_finished())
            && let Some((task, _)) = self.video.take()
        {
            match task.join() {
                Ok(Ok(done)) => self.tell(done),
                Ok(Err(e)) => self.warn(format!("video failed: {e}")),
                Err(()) => self.warn("the video thread stopped unexpectedly"),
            }
        }
    }

    /// Frames written and frames in all of the video being written.
    pub fn video_progress(&self) -> Option<(usize, usize)> {
        use std::sync::atomic::Ordering::Relaxed;
        self.video
            .as_ref()
            .map(|(_, p)| (p[0].load(Relaxed), p[1].load(Relaxed)))
    }

    /// Writes a video off the UI thread into `settings`' output folder: the shown views played
    /// (`film = false`; three with its `three_views`), or the diffusion film of the run (`film`),
    /// at its screenshot size (rounded down to even sides, at most 1920x1080) and 30 fps.
    pub fn write_video(&mut self, film: bool, settings: &super::settings::Settings) {
        let (three_views, size, session) = (
            settings.three_views && !film,
            settings.shot_size,
            &settings.session,
        );
        let bodies = settings.body;
        use crate::render::film::{FilmView, Segment, diffusion_film, played, write_video};
        if self.video.is_some() {
            return;
        }
        let (Some(a), Some(space)) = (self.assets.as_ref(), self.space.as_ref()) else {
            return;
        };
        let h = a.humanoid.clone();
        let name = self.file_stem(session);
        let segments: Result<Vec<Segment>, String> = if film {
            match (&self.history, &self.clip) {
                (Some(history), None) => {
                    diffusion_film(&h, space, history, 0.2).map_err(|e| e.to_string())
                }
                _ => Err("the film needs a diffusion run (not a file or clip)".into()),
            }
        } else {
            let v = &self.views;
            // A video has no x_t view where there is no x_t (the final motion, a file).
            let views: Vec<FilmView> = v
                .shown(three_views && v.noisy.is_some())
                .into_iter()
                .map(|(m, label, kind)| {
                    let physics = kind == View::Physics;
                    FilmView {
                        // As shown: the ghost of x~ and the forces in the physics view when on.
                        ghost: v.kinematic.clone().filter(|_| physics && settings.ghost),
                        forces: v.report.clone().filter(|_| physics && settings.forces),
                        ..FilmView::new(m.cloned(), label.into(), physics)
                    }
                })
                .collect();
            let follow = usize::from(views.len() == 3);
            Ok(vec![Segment {
                follow,
                ..played(views, if settings.caption { &v.title } else { "" })
            }])
        };
        let segments = match segments {
            Ok(s) => s,
            Err(e) => {
                self.warn(format!("no video: {e}"));
                return;
            }
        };
        let path = settings.output_folder().join(format!(
            "physdiff-{name}{}.mp4",
            if film { "-film" } else { "" }
        ));
        let (w, hgt) = ((size[0].min(1920) / 2) * 2, (size[1].min(1080) / 2) * 2);
        let font = a.dir.join("fonts/DejaVuSans.ttf");
        let progress = std::sync::Arc::new([
            std::sync::atomic::AtomicUsize::new(0),
            std::sync::atomic::AtomicUsize::new(0),
        ]);
        let p = progress.clone();
        let task = Task::spawn(move || {
            let font = std::fs::read(&font).map_err(|e| format!("{}: {e}", font.display()))?;
            let (device, queue) =
                crate::render::offscreen::headless_device().map_err(|e| format!("{e:#}"))?;
            let mut report = |done: usize, total: usize| {
                p[0].store(done, std::sync::atomic::Ordering::Relaxed);
                p[1].store(total, std::sync::atomic::Ordering::Relaxed);
            };
            let (frames, bytes) = write_video(
                &device,
                &queue,
                &h,
                &segments,
                bodies,
                &path,
                (w, hgt),
                30,
                &font,
                &mut report,
            )
            .map_err(|e| format!("{e:#}"))?;
            Ok(format!(
                "video written to {} ({frames} frames, {} KB)",
                path.display(),
                bytes.div_ceil(1024)
            ))
        });
        self.status = "writing the video...".into();
        self.video = Some((task, progress));
    }

    fn poll_job(&mut self, projection: &ProjectionSettings) {
        if !self.job.as_ref().is_some_and(|j| j.is_finished()) {
            return;
        }
        let Some(job) = self.job.take() else { return };
        let Some((result, denoiser, mut run_projection)) = job.join() else {
            self.status = "the sampling thread stopped unexpectedly".into();
            self.error = Some("the sampler thread panicked; restart the viewer".into());
            return;
        };
        self.denoiser = Some(denoiser);
        run_projection.reports.clear();
        self.run_projection = Some(run_projection);
        let secs = self
            .job_started
            .map(|t| t.elapsed().as_secs_f64())
            .unwrap_or(0.0);
        match result {
            Ok(h) => {
                self.status = format!("done in {secs:.2} s ({})", h.schedule);
                self.last_recompute = Some(secs);
                self.step_errors_task = self.step_errors_of(&h);
                self.history = Some(h);
                if self.clip.is_none() {
                    self.show_step(self.selected, projection);
                }
            }
            Err(sampler::SampleError::Cancelled) => self.status = "paused (cancelled)".into(),
            Err(e) => self.status = format!("error: {e}"),
        }
    }

    /// Shows a finished projection if what it was for is still shown.
    fn poll_projection(&mut self) {
        if !self
            .projecting
            .as_ref()
            .is_some_and(|(_, t)| t.is_finished())
        {
            return;
        }
        let Some((step, task)) = self.projecting.take() else {
            return;
        };
        let current = match step {
            Some(k) => k == self.selected && self.clip.is_none(),
            None => self.clip.is_some(),
        };
        let Some(a) = self.assets.as_ref() else {
            return;
        };
        match task.join() {
            Ok(Ok((p, report))) if current => {
                if let Some(p) = p {
                    self.views.set_physics(&a.humanoid, p, Some(report.resets));
                } else {
                    self.views.phys_shown.resets = Some(report.resets);
                }
                self.views.report = Some(report);
            }
            Ok(Ok(_)) => {}
            Ok(Err(e)) => self.status = format!("projection: {e}"),
            Err(()) => self.status = "the projection stopped unexpectedly".into(),
        }
    }

    /// The phys-err of every step's x~ and x^, computed on its own thread.
    fn step_errors_of(&self, history: &History) -> Option<Task<StepErrors>> {
        let (a, space) = (self.assets.as_ref()?, self.space.clone()?);
        let (h, steps) = (a.humanoid.clone(), history.steps.clone());
        Some(Task::spawn(move || {
            let err = |s: &Sample| {
                space
                    .motion(&h, s)
                    .ok()
                    .map(|m| physics_metrics(&h, &m).phys_err_mm)
            };
            steps
                .iter()
                .map(|st| {
                    let k = err(&st.denoised).unwrap_or(f32::NAN);
                    (k, st.projected.as_ref().and_then(err))
                })
                .collect()
        }))
    }

    fn decode(&self, s: &Sample) -> Option<Motion> {
        let (a, space) = (self.assets.as_ref()?, self.space.as_ref()?);
        space.motion(&a.humanoid, s).ok()
    }

    /// Projects `m` off the UI thread, for step `step` (a preview) or for the opened motion.
    fn project_in_background(&mut self, step: Option<usize>, m: Motion, p: &ProjectionSettings) {
        let Some(a) = self.assets.as_ref() else {
            return;
        };
        // A step's preview is of a generated motion; the opened motion is given.
        let policy = if step.is_some() {
            p.generated_policy()
        } else {
            p.policy()
        };
        let (h, mut policy, config) = (a.humanoid.clone(), policy, p.config());
        let task = Task::spawn(move || {
            sim::physics::project(&h, &m, &mut policy, &config)
                .map(|(p, r)| (Some(p), r))
                .map_err(|e| e.to_string())
        });
        self.projecting = Some((step, task));
    }

    /// The report of a fed-back projection of step `step` (or of the final motion), computed
    /// again off the UI thread: the run's own projection applied `times` times to `x` (the
    /// step's x~, or the kinematic result before post-processing), the last report kept. The
    /// simulation is deterministic, so this is the projection the run fed back.
    fn report_in_background(&mut self, step: usize, x: Sample, times: usize, guide: bool) {
        let Some(mut projection) = self.run_projection.clone() else {
            return;
        };
        let task = Task::spawn(move || {
            let mut x = x;
            for _ in 0..times {
                x = if guide {
                    projection.project_guide(&x)
                } else {
                    projection.project(&x)
                }
                .map_err(|e| e.to_string())?;
            }
            projection
                .reports
                .pop()
                .map(|r| (None, r))
                .ok_or_else(|| "no projection to report".to_string())
        });
        self.projecting = Some((Some(step), task));
    }

    /// Step `k`'s `x~` as the sampler would have projected it: with its root carried by its legs
    /// where the run carries the motions it uses ([`sampler::Projection::correct`]; the last
    /// step's `x~` is the result, already carried). `None`: shown as it is.
    fn carried_preview(&self, k: usize) -> Option<Motion> {
        let (h, a, space) = (
            self.history.as_ref()?,
            self.assets.as_ref()?,
            self.space.as_ref()?,
        );
        let carry = self.run_projection.as_ref()?.carry?;
        let st = h.steps.get(k).filter(|_| k + 1 < h.steps.len())?;
        let (x, _) = space.carried(&a.humanoid, &st.denoised, &carry).ok()?;
        space.motion(&a.humanoid, &x).ok()
    }

    /// Shows step `k` (sampling order; `steps` = the final result) in the two views. A step that
    /// the schedule does not project gets a preview projection (not fed back), computed off the
    /// UI thread with `projection`.
    pub fn show_step(&mut self, k: usize, projection: &ProjectionSettings) {
        self.selected = k;
        let (Some(h), Some(a)) = (self.history.as_ref(), self.assets.as_ref()) else {
            return;
        };
        let n = h.steps.len();
        let mut noisy = None;
        let mut step = None;
        // What the shown x^ was projected from, and how many times (post-processing).
        // And whether it guided the later steps ([`sampler::Projection::project_guide`]).
        let mut fed_back: Option<(Sample, usize, bool)> = None;
        let (kin, phys, title) = if k >= n && h.schedule.post() > 0 {
            fed_back = Some((h.kinematic_result.clone(), h.schedule.post(), false));
            let title = format!(
                "final motion: {} post-processing projections",
                h.schedule.post()
            );
            (
                self.decode(&h.kinematic_result),
                self.decode(&h.result),
                title,
            )
        } else {
            // The final motion is the last step's x^ when that step is projected, else its x~.
            let Some(st) = h.steps.get(k.min(n.saturating_sub(1))) else {
                return;
            };
            let title = if k >= n {
                format!("final motion ({})", h.schedule)
            } else {
                format!("step {} of {n}: sigma = {:.3}", k + 1, st.sigma)
            };
            let phys = st.projected.as_ref().and_then(|p| self.decode(p));
            if st.projected.is_some() {
                fed_back = Some((st.denoised.clone(), 1, sampler::guides(k, n)));
            }
            if k < n {
                // The denoiser's own input scale (sampler::onnx): x_vp = x_t / sqrt(1 + sigma^2).
                let scale = (1.0 / (1.0 + st.sigma * st.sigma).sqrt()) as f32;
                noisy = self.decode(&st.x_t.map(|v| v * scale));
                step = Some(StepInfo {
                    k,
                    steps: n,
                    t: st.t,
                    sigma: st.sigma,
                    projected: st.projected.is_some(),
                });
            }
            (self.decode(&st.denoised), phys, title)
        };
        let humanoid = &a.humanoid;
        self.views = Views {
            kin_shown: kin
                .as_ref()
                .map(|m| Shown::kinematic(humanoid, m))
                .unwrap_or_default(),
            phys_shown: phys
                .as_ref()
                .map(|p| Shown::projected(humanoid, p, kin.as_ref(), None))
                .unwrap_or_default(),
            lows: [
                lows_of(humanoid, kin.as_ref()),
                lows_of(humanoid, phys.as_ref()),
            ],
            preview: phys.is_none() && kin.is_some(),
            noisy,
            step,
            kinematic: kin,
            physics: phys,
            title,
            report: None,
        };
        self.projecting = None;
        if self.views.preview
            && let Some(km) = self.views.kinematic.clone()
        {
            let km = self.carried_preview(k).unwrap_or(km);
            self.project_in_background(Some(k), km, projection);
        } else if let (Some((x, times, guide)), true) = (fed_back, self.views.physics.is_some()) {
            self.report_in_background(k, x, times, guide);
        }
    }

    /// Shows a motion (a clip or a file) and, once computed off the UI thread, its projection.
    pub fn show_motion(&mut self, name: &str, m: Motion, projection: &ProjectionSettings) {
        let Some(a) = self.assets.as_ref() else {
            return;
        };
        self.views = Views {
            kin_shown: Shown::kinematic(&a.humanoid, &m),
            lows: [lows_of(&a.humanoid, Some(&m)), Vec::new()],
            kinematic: Some(m.clone()),
            title: format!("{name} (no diffusion)"),
            ..Default::default()
        };
        self.clip = Some((name.into(), m.clone()));
        self.retarget = None;
        self.rewind = true;
        self.project_in_background(None, m, projection);
    }

    /// Shows the bundled clip `name`.
    pub fn show_clip(&mut self, name: &str, projection: &ProjectionSettings) {
        let Some(a) = self.assets.as_ref() else {
            return;
        };
        let loaded = a.catalogue().map_err(|e| e.to_string()).and_then(|cat| {
            let c = cat.get(name).ok_or_else(|| format!("no clip {name}"))?;
            cat.load_motion(c, &a.humanoid).map_err(|e| e.to_string())
        });
        match loaded {
            Ok(m) => self.show_motion(name, m, projection),
            Err(e) => self.warn(e),
        }
    }

    /// Shows the motion file `p` (.json, .bvh, DeepMimic .txt).
    pub fn open_file(&mut self, p: &Path, projection: &ProjectionSettings) {
        let Some(a) = self.assets.as_ref() else {
            return;
        };
        match sim::formats::read_motion_with(p, &a.humanoid, &self.retarget_options) {
            Ok(l) => {
                let name = p
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                self.show_motion(&name, l.motion, projection);
                self.retarget = l.retarget;
            }
            Err(e) => self.warn(format!("cannot open: {e}")),
        }
    }

    /// A new run from scratch (*Run*, *New seed*) that shows the sample it makes, even where a
    /// motion file or clip was shown.
    pub fn run_fresh(&mut self, settings: &mut SessionSettings) {
        self.clip = None;
        self.retarget = None;
        self.history = None;
        self.start_run(settings, None);
    }

    /// Back from a shown motion to the diffusion run.
    pub fn back_to_diffusion(&mut self, projection: &ProjectionSettings) {
        self.clip = None;
        self.retarget = None;
        self.show_step(self.selected, projection);
    }

    /// Toggles projection at step `k` and recomputes from there.
    pub fn toggle_step(&mut self, settings: &mut SessionSettings, k: usize) {
        if k < self.mask.len() && !self.busy() {
            self.mask[k] = !self.mask[k];
            settings.schedule = self.schedule();
            self.start_run(settings, Some(k));
        }
    }

    /// Applies the schedule `text` and recomputes from the first step it changes.
    pub fn preset(&mut self, settings: &mut SessionSettings, text: &str) {
        let Ok(schedule) = text.parse::<ProjectionSchedule>() else {
            return;
        };
        let steps = settings.sampling.steps;
        let (old_mask, old_post) = (self.mask.clone(), self.post);
        self.set_schedule(&schedule, steps);
        settings.schedule = schedule;
        let first = (0..steps).find(|&k| old_mask.get(k) != self.mask.get(k));
        let k = match first {
            Some(k) => Some(k),
            None if old_post != self.post => Some(steps),
            None => return,
        };
        self.start_run(settings, k);
    }

    /// Frames of the shown motion (at least 1).
    pub fn frames_len(&self) -> usize {
        self.views
            .kinematic
            .as_ref()
            .map_or(1, |m| m.frames.len().max(1))
    }

    /// The name of what is shown, for the files it is written to: the clip's (dots replaced),
    /// else `<action>[-<style>]-seed<S>`.
    fn file_stem(&self, session: &SessionSettings) -> String {
        match &self.clip {
            Some((name, _)) => name.replace('.', "_"),
            None => session.stem(),
        }
    }

    /// Writes the shown motions to `physdiff-<name>.<ext>` in the working directory (`name`: the
    /// clip's, else `<action>-seed<S>`).
    pub fn export(&mut self, ext: &str, settings: &SessionSettings, folder: &std::path::Path) {
        let Some(a) = &self.assets else { return };
        let name = self.file_stem(settings);
        // A .glb holds x^ and x~ side by side; a .bvh one motion, x^ where there is one.
        let both = ext == "glb";
        let (held, what) = match (&self.views.physics, both) {
            (Some(_), true) => (
                "physics-and-kinematic",
                "x^ (physics) and x~ (kinematic) side by side",
            ),
            (Some(_), false) => ("physics", "x^ (physics)"),
            (None, _) => ("kinematic", "x~ (kinematic)"),
        };
        let path = folder.join(format!("physdiff-{name}-{held}.{ext}"));
        let h = &a.humanoid;
        let result = match (&self.views.physics, &self.views.kinematic) {
            (Some(p), Some(k)) if both => {
                sim::formats::write_motion(h, &path, "physics", p, &[("kinematic", k)])
            }
            (Some(p), _) => sim::formats::write_motion(h, &path, "physics", p, &[]),
            (None, Some(k)) => sim::formats::write_motion(h, &path, "kinematic", k, &[]),
            _ => {
                self.warn("nothing to export yet");
                return;
            }
        };
        match result {
            Ok(()) => self.tell(format!("exported {what} to {}", path.display())),
            Err(e) => self.warn(format!("export failed: {e}")),
        }
    }

    /// Says that what the user asked for was done: the status and the message line.
    pub fn tell(&mut self, text: impl Into<String>) {
        self.say(text.into(), false);
    }

    /// Says that what the user asked for failed, and why.
    pub fn warn(&mut self, text: impl Into<String>) {
        self.say(text.into(), true);
    }

    fn say(&mut self, text: String, error: bool) {
        self.status.clone_from(&text);
        self.message = Some(Message { text, error });
    }
}
