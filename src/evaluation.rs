//! The evaluation of PhysDiff's claims on this project's model and data (paper Sec. 4, Tables 2
//! and 4, Figures 5 and 6): for every method (a projection schedule), samples for a fixed set of
//! seeds per action class, judged by the evaluator (accuracy on the requested class, FID and
//! diversity of its embeddings against real windows) and by the physics metrics.
//!
//! Every (class, seed) pair is one job: the kinematic run (`none`) is made once with its full
//! history, and every other method resumes from its first projected step
//! ([`sampler::Sampler::resume_from`], equal to a full run), so methods share their unprojected
//! prefix and are compared on the same noise. Jobs spread over worker threads, each with its own
//! ONNX sessions; every outcome is cached as one JSON file, so an interrupted run resumes.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};

use sampler::evaluator::OnnxEvaluator;
use sampler::onnx::OnnxDenoiser;
use sampler::{ProjectionSchedule, Sample, SampleError};
use sim::Humanoid;
use sim::codec::Features;
use sim::dataset::Dataset;
use sim::physics::{PhysicsMetrics, physics_metrics};

use crate::model::ModelInfo;
pub use crate::model::Split;
use crate::pipeline::FeatureSpace;
use crate::session::{ProjectionSettings, SamplingSettings, Session, SessionSettings};
use crate::stats::{diversity, fid, multimodality};

/// Why an evaluation failed.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// Sampling or the evaluator failed.
    #[error(transparent)]
    Sample(#[from] SampleError),
    /// Decoding a motion failed.
    #[error(transparent)]
    Sim(#[from] sim::SimError),
    /// The cache could not be written or read.
    #[error("{0}: {1}")]
    Io(PathBuf, String),
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
}

/// A window of the data set: sequence, first frame, frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// Sequence index.
    pub sequence: usize,
    /// First frame.
    pub start: usize,
    /// Frames.
    pub len: usize,
}

/// A stretch of one sequence: sequence index, `[start, end)` frames.
pub type Region = (usize, usize, usize);

/// The contents that are split by take: those the split names (the evaluator's training data
/// had held-out takes of them), else those with at least one held-out take in `data`.
fn take_split_contents(data: &Dataset, split: &Split) -> Vec<bool> {
    if let Some(names) = &split.by_take {
        return data.classes.iter().map(|c| names.contains(c)).collect();
    }
    let mut out = vec![false; data.classes.len() + 1];
    for s in data.sequences.iter().filter(|s| s.held_out) {
        if let Some(x) = out.get_mut(s.class_id) {
            *x = true;
        }
    }
    out
}

/// The training (`heldout = false`) or held-out (`true`) regions of every sequence (the rule of
/// `training/physdiff_data.py`'s `regions`): a content with held-out takes is split by take (a
/// take is all on its side); a content without (DeepMimic's single takes) is split in time,
/// [`Split::heldout_range`] held out. Regions under 10 frames are left out.
pub fn regions(data: &Dataset, split: &Split, heldout: bool) -> Vec<Region> {
    let by_take = take_split_contents(data, split);
    let mut out = Vec::new();
    for (i, s) in data.sequences.iter().enumerate() {
        let n = s.frames;
        if by_take.get(s.class_id).copied().unwrap_or(false) {
            if s.held_out == heldout {
                out.push((i, 0, n));
            }
        } else {
            let (a, b) = split.heldout_range(n);
            if heldout {
                out.push((i, a, b));
            } else {
                out.extend([(i, 0, a), (i, b, n)]);
            }
        }
    }
    out.retain(|r| r.2 - r.1 >= 10);
    out
}

/// The held-out windows: crops of `min(window, region)` frames of every held-out region, every
/// `stride` frames in a sequence split in time, every `take_stride` in a held-out take (the same
/// recipe as the training script).
pub fn heldout_windows(data: &Dataset, split: &Split) -> Vec<Window> {
    let by_take = take_split_contents(data, split);
    let mut out = Vec::new();
    for (i, a, b) in regions(data, split, true) {
        let len = split.window.min(b - a);
        let whole = by_take
            .get(data.sequences[i].class_id)
            .copied()
            .unwrap_or(false);
        let stride = if whole {
            split.take_stride
        } else {
            split.stride
        };
        let mut start = a;
        while len > 0 && start + len <= b {
            out.push(Window {
                sequence: i,
                start,
                len,
            });
            start += stride.max(1);
        }
    }
    out
}

/// `per_class` windows of `min(frames, region)` frames per class, evenly spaced over all of the
/// class's `regions` (window k at `k / per_class` of the way).
pub fn class_windows(
    data: &Dataset,
    regions: &[Region],
    frames: usize,
    per_class: usize,
) -> Vec<Window> {
    let mut out = Vec::new();
    for c in 0..data.classes.len() {
        let mine: Vec<&Region> = regions
            .iter()
            .filter(|r| data.sequences[r.0].class_id == c)
            .collect();
        let spans: Vec<(usize, usize)> = mine
            .iter()
            .map(|&&(_, a, b)| {
                let len = frames.min(b - a);
                (len, b - a - len + 1)
            })
            .collect();
        let total: usize = spans.iter().map(|s| s.1).sum();
        if total == 0 {
            continue;
        }
        for k in 0..per_class {
            let mut pos = ((k as f64 / per_class as f64) * total as f64) as usize;
            for (j, &(len, starts)) in spans.iter().enumerate() {
                if pos < starts {
                    out.push(Window {
                        sequence: mine[j].0,
                        start: mine[j].1 + pos,
                        len,
                    });
                    break;
                }
                pos -= starts;
            }
        }
    }
    out
}

/// The styles each content has among the training takes of `data` (sorted; empty for a content
/// recorded without styles): what the evaluation asks the model for, seed by seed.
pub fn content_styles(data: &Dataset) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new(); data.classes.len()];
    for s in data.sequences.iter().filter(|s| !s.held_out) {
        if s.style_id < data.styles.len()
            && let Some(v) = out.get_mut(s.class_id)
            && !v.contains(&s.style_id)
        {
            v.push(s.style_id);
        }
    }
    for v in &mut out {
        v.sort_unstable();
    }
    out
}

/// The normalised features of a window.
pub fn window_sample(data: &Dataset, space: &FeatureSpace, w: &Window) -> Sample {
    let offset: usize = data.sequences[..w.sequence].iter().map(|s| s.frames).sum();
    let rows = &data.features[(offset + w.start) * data.dim..(offset + w.start + w.len) * data.dim];
    space.sample(&Features {
        dim: data.dim,
        fps: data.fps,
        data: rows.to_vec(),
    })
}

/// One method of the evaluation: a name and a projection schedule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Method {
    /// What the report calls it.
    pub name: String,
    /// The schedule (`none` = the kinematic model alone).
    pub schedule: ProjectionSchedule,
}

impl Method {
    /// The schedule's text as the method name.
    pub fn of(schedule: ProjectionSchedule) -> Self {
        Self {
            name: schedule.to_string(),
            schedule,
        }
    }
}

/// The paper's six Table 4 schedules (50 steps): uniform 4, start 3 end 1, start 2 end 2, end 4
/// space 3, end 4 space 2 and end 4 space 1 (the default).
pub fn table4_methods() -> Vec<Method> {
    use ProjectionSchedule as P;
    vec![
        Method::of(P::Uniform(4)),
        Method::of(P::StartEnd(3, 1)),
        Method::of(P::StartEnd(2, 2)),
        Method::of(P::EndSpace(4, 3)),
        Method::of(P::EndSpace(4, 2)),
        Method::of(P::EndSpace(4, 1)),
    ]
}

/// Figure 5's projection counts, placed at the end of sampling one step apart (0 = `none`, 50 =
/// every step of a 50-step run).
pub const FIGURE5_COUNTS: [usize; 10] = [0, 1, 2, 3, 4, 6, 8, 12, 25, 50];

/// Figure 6's post-processing counts (compared with as many projections inside the loop).
pub const FIGURE6_COUNTS: [usize; 3] = [1, 2, 3];

/// `n` projections at the end of a 50-step run: `none` for 0, `all` for 50, else `endNspace1`.
pub fn end_method(n: usize) -> Method {
    use ProjectionSchedule as P;
    Method::of(match n {
        0 => P::None,
        50 => P::All,
        n => P::EndSpace(n, 1),
    })
}

/// Every method of the full evaluation: `none`, Table 4, the Figure 5 counts
/// ([`FIGURE5_COUNTS`]) and Figure 6's post-processing ([`FIGURE6_COUNTS`]).
pub fn all_methods() -> Vec<Method> {
    let mut out = vec![end_method(0)];
    for m in table4_methods()
        .into_iter()
        .chain(FIGURE5_COUNTS.map(end_method))
    {
        if !out.iter().any(|o| o.schedule == m.schedule) {
            out.push(m);
        }
    }
    for n in FIGURE6_COUNTS {
        out.push(Method::of(ProjectionSchedule::Post(n)));
    }
    out
}

/// Settings of an evaluation run. Serialised in the order frames, steps, guidance, eta, seeds,
/// base_seed, residual_budget, substeps, segments, foot_planting, reference_per_class (the cache
/// key and `results.json` hold it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalSettings {
    /// The sampler of every sample.
    #[serde(flatten)]
    pub sampling: SamplingSettings,
    /// Seeds per class.
    pub seeds: usize,
    /// First seed; the seed of (class c, i) is `base_seed + 1000 c + i`.
    pub base_seed: u64,
    /// The projection of every method.
    #[serde(flatten)]
    pub projection: ProjectionSettings,
    /// Real windows per class in the FID reference set.
    pub reference_per_class: usize,
}

/// What one sample of one method came to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Method name.
    pub method: String,
    /// Requested class.
    pub class: usize,
    /// Requested style (`None`: any style).
    #[serde(default)]
    pub style: Option<usize>,
    /// Seed.
    pub seed: u64,
    /// The evaluator's class.
    pub predicted: usize,
    /// The evaluator's style (`None` without a style head).
    #[serde(default)]
    pub predicted_style: Option<usize>,
    /// The evaluator's embedding.
    pub embed: Vec<f32>,
    /// Physics metrics of the final motion.
    pub metrics: PhysicsMetrics,
    /// Projections run.
    pub projections: usize,
    /// Resets in those projections.
    pub resets: usize,
    /// Mean tracking error of the projections (mm), 0 without.
    pub tracking_mm: f32,
    /// Mean residual force of the projections (fraction of `m g`), 0 without.
    #[serde(default)]
    pub residual_mg: f32,
    /// The residual's share of what carried the body over the projections:
    /// `sum residual impulse / sum (residual + ground) impulse`, 0 without.
    #[serde(default)]
    pub residual_share: f32,
}

/// What the evaluation needs: the character, the model files, the feature space, the data.
#[derive(Debug)]
pub struct EvalContext<'a> {
    /// The character.
    pub humanoid: &'a Humanoid,
    /// ONNX Runtime library.
    pub library: PathBuf,
    /// denoiser.onnx.
    pub denoiser: PathBuf,
    /// The denoiser's description (denoiser.json): its classes, styles, features.
    pub model: &'a ModelInfo,
    /// evaluator.onnx.
    pub evaluator: PathBuf,
    /// The model's feature space ([`ModelInfo::feature_space`], made once).
    pub space: FeatureSpace,
    /// The evaluator's feature count: the model's, or the prefix of the features that an evaluator of
    /// an earlier codec reads ([`sim::codec::feature_dim_v1`]).
    pub evaluator_dim: usize,
}

/// Physics metrics of a normalised sample decoded from the origin.
pub fn sample_metrics(
    h: &Humanoid,
    space: &FeatureSpace,
    s: &Sample,
) -> Result<PhysicsMetrics, EvalError> {
    Ok(physics_metrics(h, &space.motion(h, s)?))
}

fn cache_path(dir: &Path, method: &str, job: Job) -> PathBuf {
    let name = match job.style {
        Some(t) => format!("c{:02}-t{t:02}-s{}.json", job.class, job.seed),
        None => format!("c{:02}-s{}.json", job.class, job.seed),
    };
    dir.join(method).join(name)
}

/// One sample to make: content, style, seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    /// Content class.
    pub class: usize,
    /// Style (`None`: any style).
    pub style: Option<usize>,
    /// Seed.
    pub seed: u64,
}

/// The jobs of an evaluation: `seeds` per content of `plan`, seed `i` of content `c` being
/// `base_seed + 1000 c + i`, asking for the content's `(i + seeds c) mod n`-th style of its `n`
/// (any style where it has none): each content starts where the one before left off, so that
/// with fewer seeds than styles the contents between them still ask for every style.
pub fn jobs(plan: &[(usize, Vec<usize>)], seeds: usize, base_seed: u64) -> Vec<Job> {
    plan.iter()
        .flat_map(|(c, styles)| {
            (0..seeds).map(move |i| Job {
                class: *c,
                style: (!styles.is_empty()).then(|| styles[(i + seeds * *c) % styles.len()]),
                seed: base_seed + 1000 * *c as u64 + i as u64,
            })
        })
        .collect()
}

/// Why a cache entry was not used (it is then recomputed and rewritten).
#[derive(Debug, thiserror::Error)]
pub enum CacheError {
    /// There is no entry (or it could not be read).
    #[error("{0}: cannot be read: {1}")]
    Unreadable(PathBuf, String),
    /// The entry is not a cache entry (truncated, or another file).
    #[error("{0}: not a cache entry: {1}")]
    Malformed(PathBuf, String),
    /// The outcome's bytes do not hash to the recorded SHA-256 (edited, or damaged).
    #[error("{0}: checksum mismatch (the entry was edited or damaged)")]
    Checksum(PathBuf),
    /// The outcome is for another (method, class, seed), or holds NaN.
    #[error("{0}: {1}")]
    Wrong(PathBuf, String),
}

/// Cache entries are at most this long (an outcome is about 2 KB).
pub const MAX_CACHE_ENTRY_BYTES: u64 = 1 << 20;

/// A cache entry as stored: the outcome's JSON and `sha256 = SHA-256(outcome's exact bytes)`.
#[derive(Deserialize)]
struct CacheEntry<'a> {
    #[serde(borrow)]
    outcome: &'a serde_json::value::RawValue,
    sha256: String,
}

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Reads one cache entry: the file must be at most [`MAX_CACHE_ENTRY_BYTES`], hold
/// `{"outcome": ..., "sha256": ...}` whose hash matches the outcome's bytes exactly, and an
/// outcome with finite numbers.
pub fn read_cache_entry(path: &Path) -> Result<Outcome, CacheError> {
    let text =
        sim::formats::read_text_limited(path, MAX_CACHE_ENTRY_BYTES).map_err(|e| match e {
            sim::SimError::Io { path, source } => CacheError::Unreadable(path, source.to_string()),
            sim::SimError::Format { path, message } => CacheError::Malformed(path, message),
            sim::SimError::Invalid(m) => CacheError::Malformed(path.to_path_buf(), m),
        })?;
    let entry: CacheEntry = serde_json::from_str(&text)
        .map_err(|e| CacheError::Malformed(path.into(), e.to_string()))?;
    if sha256_hex(entry.outcome.get().as_bytes()) != entry.sha256 {
        return Err(CacheError::Checksum(path.to_path_buf()));
    }
    let o: Outcome = serde_json::from_str(entry.outcome.get())
        .map_err(|e| CacheError::Malformed(path.into(), e.to_string()))?;
    let m = &o.metrics;
    let finite = o.embed.iter().all(|v| v.is_finite())
        && o.tracking_mm.is_finite()
        && [m.penetrate_mm, m.float_mm, m.skate_mm, m.phys_err_mm]
            .iter()
            .all(|v| v.is_finite());
    if !finite {
        return Err(CacheError::Wrong(
            path.into(),
            "NaN or infinite value".into(),
        ));
    }
    Ok(o)
}

/// The cached outcome of (`method`, `job`) at `path`: `Ok(None)` if there is none, `Err` (the
/// reason) if there is one that cannot be used.
fn read_cached(path: &Path, method: &str, job: Job) -> Result<Option<Outcome>, CacheError> {
    let Job { class, style, seed } = job;
    if !path.exists() {
        return Ok(None);
    }
    let o = read_cache_entry(path)?;
    if o.method != method || o.class != class || o.seed != seed || o.style != style {
        return Err(CacheError::Wrong(
            path.into(),
            format!(
                "holds ({}, class {}, seed {}), not ({method}, class {class}, seed {seed})",
                o.method, o.class, o.seed
            ),
        ));
    }
    Ok(Some(o))
}

/// Writes `o` as a cache entry (see [`read_cache_entry`]), atomically.
fn write_cached(path: &Path, o: &Outcome) -> Result<(), EvalError> {
    let io = |e: std::io::Error| EvalError::Io(path.to_path_buf(), e.to_string());
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(io)?;
    }
    let outcome =
        serde_json::to_string(o).map_err(|e| EvalError::Io(path.into(), e.to_string()))?;
    let text = format!(
        "{{\"outcome\":{outcome},\"sha256\":\"{}\"}}",
        sha256_hex(outcome.as_bytes())
    );
    // write_atomic's error names the path.
    Ok(sim::formats::write_atomic(path, text.as_bytes())?)
}

/// The first sampling step (in sampling order) that `schedule` projects; `steps` if none.
fn first_projected(schedule: &ProjectionSchedule, steps: usize) -> usize {
    schedule
        .mask(steps)
        .iter()
        .position(|&p| p)
        .unwrap_or(steps)
}

/// One worker's ONNX sessions.
struct Sessions {
    denoiser: OnnxDenoiser,
    evaluator: OnnxEvaluator,
}

/// The session of one job (its content, style and seed) with no projection: the methods resume
/// from its plain run.
fn job_session(ctx: &EvalContext, settings: &EvalSettings, job: Job) -> Result<Session, EvalError> {
    let model = ctx.model;
    let name = |names: &[String], i: usize| {
        names.get(i).cloned().ok_or_else(|| {
            EvalError::Settings(format!(
                "job {job:?} names a content or style the model lacks"
            ))
        })
    };
    let session = SessionSettings {
        action: name(&model.classes, job.class)?,
        style: job.style.map(|s| name(&model.styles, s)).transpose()?,
        seed: job.seed,
        schedule: ProjectionSchedule::None,
        sampling: settings.sampling.clone(),
        projection: settings.projection.clone(),
    };
    Session::new(model, ctx.humanoid, session).map_err(|e| EvalError::Settings(e.to_string()))
}

/// Runs every method for one job, skipping outcomes already in the cache.
fn run_job(
    ctx: &EvalContext,
    settings: &EvalSettings,
    methods: &[Method],
    cache: &Path,
    sessions: &mut Sessions,
    job: Job,
    refused: &Mutex<Vec<String>>,
) -> Result<(Vec<Outcome>, usize), EvalError> {
    let Sessions {
        denoiser,
        evaluator,
    } = sessions;
    let mut out: Vec<Option<Outcome>> = Vec::with_capacity(methods.len());
    for m in methods {
        match read_cached(&cache_path(cache, &m.name, job), &m.name, job) {
            Ok(o) => out.push(o),
            Err(e) => {
                if let Ok(mut r) = refused.lock() {
                    r.push(e.to_string());
                }
                out.push(None);
            }
        }
    }
    let missing = out.iter().filter(|o| o.is_none()).count();
    if missing == 0 {
        return Ok((out.into_iter().flatten().collect(), 0));
    }
    let Job { class, style, seed } = job;
    let mut session = job_session(ctx, settings, job)?;
    let base = session.run(denoiser, &mut |_| true)?;
    for (i, m) in methods.iter().enumerate() {
        if out[i].is_some() {
            continue;
        }
        session.projection.reports.clear();
        let history = if m.schedule == ProjectionSchedule::None {
            base.clone()
        } else {
            let k = first_projected(&m.schedule, settings.sampling.steps);
            session.resume(&base, k, denoiser, &m.schedule)?
        };
        let judged = evaluator.judge(std::slice::from_ref(&history.result))?;
        let j = judged
            .into_iter()
            .next()
            .ok_or_else(|| EvalError::Settings("the evaluator returned nothing".into()))?;
        let reports = &session.projection.reports;
        let tracking = if reports.is_empty() {
            0.0
        } else {
            reports
                .iter()
                .map(|r| r.mean_tracking_error_mm)
                .sum::<f32>()
                / reports.len() as f32
        };
        let o = Outcome {
            method: m.name.clone(),
            class,
            style,
            seed,
            predicted: j.class(),
            predicted_style: j.style(),
            embed: j.embed,
            metrics: sample_metrics(ctx.humanoid, &ctx.space, &history.result)?,
            projections: reports.len(),
            resets: reports.iter().map(|r| r.resets).sum(),
            tracking_mm: tracking,
            residual_mg: if reports.is_empty() {
                0.0
            } else {
                reports.iter().map(|r| r.residual_force_mean).sum::<f32>() / reports.len() as f32
            },
            residual_share: sim::physics::projection::share_of(
                reports.iter().map(|r| f64::from(r.residual_impulse)).sum(),
                reports.iter().map(|r| f64::from(r.ground_impulse)).sum(),
            ),
        };
        write_cached(&cache_path(cache, &m.name, job), &o)?;
        out[i] = Some(o);
    }
    Ok((out.into_iter().flatten().collect(), missing))
}

/// What [`run_eval`] came to.
#[derive(Debug, Clone)]
pub struct EvalRun {
    /// Every outcome, sorted by (method, class, seed).
    pub outcomes: Vec<Outcome>,
    /// How many of them were computed in this run (the others came from the cache).
    pub computed: usize,
    /// The cache entries that were there but not used (edited, truncated, for another job), with
    /// why; each was recomputed and rewritten.
    pub refused: Vec<String>,
}

/// Runs `methods` for `settings.seeds` seeds of every content of `plan` (content, the styles to
/// ask for in turn: [`jobs`]) on `workers` threads; `progress` gets (jobs done, jobs) after each
/// job. Outcomes come back sorted by (method, class, seed), the same
/// whatever the number of workers. Cached outcomes are used only when their checksum holds
/// ([`read_cache_entry`]).
pub fn run_eval(
    ctx: &EvalContext,
    plan: &[(usize, Vec<usize>)],
    settings: &EvalSettings,
    methods: &[Method],
    cache: &Path,
    workers: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<EvalRun, EvalError> {
    let jobs = jobs(plan, settings.seeds, settings.base_seed);
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<Outcome>> = Mutex::new(Vec::new());
    let failure: Mutex<Option<EvalError>> = Mutex::new(None);
    let refused: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let computed = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..workers.max(1) {
            scope.spawn(|| {
                let loaded = OnnxDenoiser::load(
                    &ctx.library,
                    &ctx.denoiser,
                    ctx.model.feature_dim,
                    ctx.model.null_class_id,
                    ctx.model.null_style_id,
                    1,
                )
                .and_then(|d| {
                    // The model's class count is its null class id (ModelInfo::load).
                    let n = ctx.model.null_class_id;
                    OnnxEvaluator::load(&ctx.library, &ctx.evaluator, ctx.evaluator_dim, n, 1)
                        .map(|e| (d, e))
                });
                let mut sessions = match loaded {
                    Ok((denoiser, evaluator)) => Sessions {
                        denoiser,
                        evaluator,
                    },
                    Err(e) => {
                        if let Ok(mut f) = failure.lock() {
                            f.get_or_insert(e.into());
                        }
                        return;
                    }
                };
                loop {
                    if failure.lock().map(|f| f.is_some()).unwrap_or(true) {
                        return;
                    }
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&job) = jobs.get(i) else {
                        return;
                    };
                    match run_job(ctx, settings, methods, cache, &mut sessions, job, &refused) {
                        Ok((v, n)) => {
                            computed.fetch_add(n, Ordering::SeqCst);
                            if let Ok(mut r) = results.lock() {
                                r.extend(v);
                            }
                            progress(done.fetch_add(1, Ordering::SeqCst) + 1, jobs.len());
                        }
                        Err(e) => {
                            if let Ok(mut f) = failure.lock() {
                                f.get_or_insert(e);
                            }
                            return;
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().ok().flatten() {
        return Err(e);
    }
    let mut r = results
        .into_inner()
        .map_err(|_| EvalError::Settings("a worker panicked".into()))?;
    let order = |name: &str| methods.iter().position(|m| m.name == name).unwrap_or(0);
    r.sort_by_key(|o| (order(&o.method), o.class, o.seed, o.style));
    let mut refused = refused.into_inner().unwrap_or_default();
    refused.sort();
    Ok(EvalRun {
        outcomes: r,
        computed: computed.into_inner(),
        refused,
    })
}

/// One row of the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Method (or "real").
    pub method: String,
    /// Samples.
    pub samples: usize,
    /// FID against the reference windows.
    pub fid: f64,
    /// Diversity of the embeddings.
    pub diversity: f64,
    /// Multimodality: the mean distance between two samples of the same content.
    #[serde(default)]
    pub multimodality: f64,
    /// Fraction classified as the requested class.
    pub accuracy: f64,
    /// Fraction of the samples that asked for a style classified as that style (`None` if none
    /// asked, or the evaluator has no style head).
    #[serde(default)]
    pub style_accuracy: Option<f64>,
    /// Mean physics metrics.
    pub metrics: PhysicsMetrics,
    /// phys-err of the two halves of the seeds (even, odd): how stable the figure is.
    pub phys_err_halves: [f32; 2],
    /// Accuracy of the two halves.
    pub accuracy_halves: [f64; 2],
    /// Projections per sample.
    pub projections: f64,
    /// Resets per sample.
    pub resets: f64,
    /// Mean residual force of the projections (fraction of `m g`).
    #[serde(default)]
    pub residual_mg: f64,
    /// Mean over the samples of the residual's share of what carried the body.
    #[serde(default)]
    pub residual_share: f64,
}

/// One judged sample, as a report row sees it.
#[derive(Debug, Clone, Copy)]
pub struct Item<'a> {
    /// Requested class.
    pub class: usize,
    /// The evaluator's class.
    pub predicted: usize,
    /// Requested style.
    pub style: Option<usize>,
    /// The evaluator's style.
    pub predicted_style: Option<usize>,
    /// The evaluator's embedding.
    pub embed: &'a [f32],
    /// Physics metrics.
    pub metrics: PhysicsMetrics,
    /// Projections run.
    pub projections: usize,
    /// Resets.
    pub resets: usize,
    /// Mean residual force of the projections (mg).
    pub residual_mg: f32,
    /// The residual's share of the impulse that carried the body.
    pub residual_share: f32,
}

/// Mean of the physics metrics.
pub fn mean_metrics(ms: &[PhysicsMetrics]) -> PhysicsMetrics {
    let n = ms.len().max(1) as f32;
    let mut m = PhysicsMetrics::default();
    for x in ms {
        m.penetrate_mm += x.penetrate_mm / n;
        m.float_mm += x.float_mm / n;
        m.skate_mm += x.skate_mm / n;
        m.phys_err_mm += x.phys_err_mm / n;
    }
    m
}

/// The fraction of the items that asked for a style (and were judged by a style head) whose
/// judged style is it; `None` if there are none.
pub fn style_accuracy(items: &[Item]) -> Option<f64> {
    let judged: Vec<_> = items
        .iter()
        .filter_map(|i| Some((i.style?, i.predicted_style?)))
        .collect();
    (!judged.is_empty())
        .then(|| judged.iter().filter(|(a, b)| a == b).count() as f64 / judged.len() as f64)
}

/// A report row of `items`, against the `reference` embeddings.
pub fn row(method: &str, items: &[Item], reference: &[Vec<f32>]) -> Row {
    let embeds: Vec<Vec<f32>> = items.iter().map(|i| i.embed.to_vec()).collect();
    let acc = |sel: &dyn Fn(usize) -> bool| {
        let v: Vec<_> = items.iter().enumerate().filter(|(k, _)| sel(*k)).collect();
        v.iter().filter(|(_, i)| i.class == i.predicted).count() as f64 / v.len().max(1) as f64
    };
    let half = |parity: usize| {
        let ms: Vec<PhysicsMetrics> = items
            .iter()
            .enumerate()
            .filter(|(k, _)| k % 2 == parity)
            .map(|(_, i)| i.metrics)
            .collect();
        mean_metrics(&ms).phys_err_mm
    };
    let n = items.len().max(1) as f64;
    Row {
        method: method.into(),
        samples: items.len(),
        fid: fid(&embeds, reference),
        diversity: diversity(&embeds, 300, 7),
        multimodality: multimodality(&embeds, &items.iter().map(|i| i.class).collect::<Vec<_>>()),
        accuracy: acc(&|_| true),
        style_accuracy: style_accuracy(items),
        metrics: mean_metrics(&items.iter().map(|i| i.metrics).collect::<Vec<_>>()),
        phys_err_halves: [half(0), half(1)],
        accuracy_halves: [acc(&|k| k % 2 == 0), acc(&|k| k % 2 == 1)],
        projections: items.iter().map(|i| i.projections).sum::<usize>() as f64 / n,
        resets: items.iter().map(|i| i.resets).sum::<usize>() as f64 / n,
        residual_mg: items.iter().map(|i| f64::from(i.residual_mg)).sum::<f64>() / n,
        residual_share: items
            .iter()
            .map(|i| f64::from(i.residual_share))
            .sum::<f64>()
            / n,
    }
}

/// The rows of every method, in `methods` order.
pub fn method_rows(methods: &[Method], outcomes: &[Outcome], reference: &[Vec<f32>]) -> Vec<Row> {
    methods
        .iter()
        .map(|m| {
            let items: Vec<_> = outcomes
                .iter()
                .filter(|o| o.method == m.name)
                .map(|o| Item {
                    class: o.class,
                    predicted: o.predicted,
                    style: o.style,
                    predicted_style: o.predicted_style,
                    embed: &o.embed,
                    metrics: o.metrics,
                    projections: o.projections,
                    resets: o.resets,
                    residual_mg: o.residual_mg,
                    residual_share: o.residual_share,
                })
                .collect();
            row(&m.name, &items, reference)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With fewer seeds than styles the contents together still ask for every style, each seed
    /// keeps its number, and a content without styles asks for any style.
    #[test]
    fn jobs_cycle_the_styles_across_the_contents() {
        let styles: Vec<usize> = (10..15).collect();
        let plan = vec![
            (0, styles.clone()),
            (1, styles.clone()),
            (2, styles.clone()),
            (3, Vec::new()),
        ];
        let js = jobs(&plan, 2, 7);
        assert_eq!(js.len(), 8);
        let asked: std::collections::BTreeSet<usize> = js.iter().filter_map(|j| j.style).collect();
        assert_eq!(asked, styles.iter().copied().collect());
        assert_eq!(js[2].seed, 7 + 1000);
        assert_eq!(js[3].style, Some(13));
        assert!(js[6].style.is_none() && js[7].style.is_none());
    }
}
