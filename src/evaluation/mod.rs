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

mod attribution;
mod cache;
mod job;
mod jobs;
mod methods;
mod rows;
mod windows;

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};

use sampler::evaluator::OnnxEvaluator;
use sampler::onnx::OnnxDenoiser;
use sampler::{Sample, SampleError};
use sim::Humanoid;
use sim::physics::{PhysicsMetrics, physics_metrics};

use crate::model::ModelInfo;
pub use crate::model::Split;
use crate::pipeline::FeatureSpace;
use crate::session::{ProjectionSettings, SamplingSettings};

pub use attribution::{AttributionRow, FeatureGroup, Restored, attribution_rows, feature_groups};
pub use cache::{CacheError, MAX_CACHE_ENTRY_BYTES, read_cache_entry};
pub use job::{Job, jobs};
use jobs::{Sessions, run_job};
pub use methods::*;
pub use rows::*;
pub use windows::*;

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
    /// Whether every projected result is also judged with each group of its features restored
    /// from what its last projection was given ([`attribution`], `eval --attribute`). Left out
    /// of the JSON when off, so that the cache key of an evaluation without it is unchanged.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub attribute: bool,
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
    /// Mean residual moment of the projections (`m g m`), 0 without.
    #[serde(default)]
    pub residual_mgm: f32,
    /// The residual's share of what carried and turned the body over the projections, its
    /// moment counted (`sim::physics::projection::wrench_share` of the summed impulses), 0
    /// without.
    #[serde(default)]
    pub residual_share: f32,
    /// With [`EvalSettings::attribute`], for a projected result: its embedding with each group of
    /// features restored ([`attribution`]); empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub restored: Vec<Restored>,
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
