//! `physdiff eval`: the paper's experiments on this project's model and data: the run (real
//! windows, every method's samples, through `physdiff::evaluation` and its cache) here, the
//! report (tables, findings, per-class table, figures) in [`report`], its attribution table in
//! [`attribution`].

mod attribution;
mod report;

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use physdiff::assets::Assets;
use physdiff::evaluation::{
    EvalContext, EvalSettings, Item, Method, Outcome, all_methods, attribution_rows, class_windows,
    content_styles, heldout_windows, method_rows, regions, row, run_eval, sample_metrics,
    window_sample,
};
use physdiff::model::{EvaluatorInfo, ModelInfo, library_dirs};
use physdiff::pipeline::SimProjection;
use sampler::evaluator::{Judgement, OnnxEvaluator};
use sampler::{Projection, ProjectionSchedule, Sample};
use sha2::{Digest, Sha256};
use sim::dataset::{Dataset, DatasetOptions, build_dataset};
use sim::physics::{PhysicsMetrics, ProjectionReport};

use crate::args::{ProjectionArgs, SamplingArgs};

/// Bumped when what a cached outcome means changes (docs/eval.md, "Cache versions", says what
/// each version changed).
const EVAL_VERSION: u32 = 22;

/// The report's row of the held-out real windows after one projection each.
const REAL_PROJECTED: &str = "real, projected";

/// Most seeds per class (a full run of 8 takes about 10 minutes on 2 cores).
const MAX_SEEDS: usize = 1000;
/// Most worker threads.
const MAX_WORKERS: usize = 256;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A small version (none, end4space1, post1; 2 seeds per class) in a few minutes.
    #[arg(long)]
    quick: bool,
    /// Seeds per action class (default 8, 2 with --quick).
    #[arg(long)]
    seeds: Option<usize>,
    /// Methods (projection schedules), comma-separated; default: the full list.
    #[arg(long, value_delimiter = ',')]
    methods: Vec<String>,
    #[command(flatten)]
    sampling: SamplingArgs,
    #[command(flatten)]
    projection: ProjectionArgs,
    /// Worker threads (each runs its own sessions on one core).
    #[arg(long, default_value_t = 2)]
    workers: usize,
    /// Where the report (report.md, results.json) goes.
    #[arg(long, default_value = "eval-out")]
    out: PathBuf,
    /// Cache of per-sample outcomes (an interrupted run resumes from it).
    #[arg(long, default_value = ".physdiff-cache/eval")]
    cache: PathBuf,
    /// The Bandai-Namco Research Motion Dataset (as for `physdiff dataset`): its contents are
    /// evaluated too, against its takes (without it, only the DeepMimic contents are).
    #[arg(long = "bandai-namco", value_name = "DIR")]
    bandai_namco: Vec<PathBuf>,
    /// Also judge every projected result with each group of its features (root height, root
    /// velocity, root tilt, each joint, the contact labels) restored from what its last projection
    /// was given, and report the FID of each: where the projection moves the evaluator.
    #[arg(long)]
    attribute: bool,
}

/// Whether the evaluator's normalisation is the denoiser's, or the prefix of it that an evaluator
/// of an earlier codec reads (codec 1's 62 numbers before codec 2's contact labels), to a
/// relative 1e-5 (the two were computed over arrays of different widths).
fn same_normalisation(evaluator: &[f32], denoiser: &[f32]) -> bool {
    evaluator.len() <= denoiser.len()
        && evaluator
            .iter()
            .zip(denoiser)
            .all(|(a, b)| (a - b).abs() <= 1e-5 * a.abs().max(b.abs()).max(1e-3))
}

fn file_hash(h: &mut Sha256, path: &std::path::Path) -> Result<()> {
    let bytes = std::fs::read(path).with_context(|| format!("{}", path.display()))?;
    h.update(&bytes);
    Ok(())
}

pub fn run(a: Args) -> Result<()> {
    // The output folder first: an unwritable one is an error before the run, not after it.
    std::fs::create_dir_all(&a.out).with_context(|| format!("{}", a.out.display()))?;
    let assets = Assets::load()?;
    let h = &assets.humanoid;
    let models = assets.dir.join("models");
    let model = ModelInfo::load(&models.join("denoiser.json"))?;
    let info = EvaluatorInfo::load(&models.join("evaluator.json"))?;
    if !same_normalisation(&info.feature_mean, &model.feature_mean) || info.classes != model.classes
    {
        bail!("the evaluator and the denoiser were trained on different data sets");
    }
    let methods = methods(&a)?;
    let settings = eval_settings(&a, &model)?;
    let library = sampler::onnx::find_onnxruntime(&library_dirs(&assets.dir))?;
    let ctx = EvalContext {
        humanoid: h,
        library: library.clone(),
        denoiser: models.join("denoiser.onnx"),
        model: &model,
        evaluator: models.join("evaluator.onnx"),
        space: model.feature_space(),
        evaluator_dim: info.feature_dim,
    };
    let cache = a.cache.join(cache_key(&ctx, &settings)?);

    let options = DatasetOptions {
        bandai_namco: a.bandai_namco.clone(),
        ..Default::default()
    };
    let data = build_dataset(&assets.catalogue()?, h, &options)?;
    let plan = plan(&data, &model)?;
    let mut evaluator = OnnxEvaluator::load(
        &library,
        &ctx.evaluator,
        ctx.evaluator_dim,
        info.classes.len(),
        a.workers.max(1),
    )?;
    let (heldout_accuracy, held) = heldout_accuracy(&mut evaluator, &data, &ctx, &info)?;
    // FID's reference: windows of the training takes; the real row: windows of the held-out ones.
    let judge = |ev: &mut OnnxEvaluator, heldout, projection: Option<&mut SimProjection>| {
        let r = regions(&data, &info.split, heldout);
        judge_windows(ev, &data, &r, &ctx, &settings, projection)
    };
    let reference: Vec<Vec<f32>> = judge(&mut evaluator, false, None)?
        .into_iter()
        .map(|w| w.judged.0.embed)
        .collect();
    // The held-out windows, and (not cached, so left out of `--quick`) what the projection alone
    // does to them: each also projected once.
    let started = std::time::Instant::now();
    let mut projection = (!a.quick).then(|| settings.projection.projection(h, &ctx.space));
    let real = judge(&mut evaluator, true, projection.as_mut())?;
    if !a.quick {
        eprintln!(
            "eval: {} real windows judged and projected in {:.0} s",
            real.len(),
            started.elapsed().as_secs_f64()
        );
    }
    let weight = sim::physics::projection::weight(h);
    let real_row = row("real", &real_items(&real, false, weight), &reference);
    let real_projected_row = real
        .iter()
        .any(|w| w.projected.is_some())
        .then(|| row(REAL_PROJECTED, &real_items(&real, true, weight), &reference));

    let outcomes = run_methods(&ctx, &plan, &settings, &methods, &cache, a.workers)?;
    let rows = method_rows(&methods, &outcomes, &reference);
    let attributed = attribution_rows(&methods, &outcomes, &reference);
    report::write_report(
        &a.out,
        &settings,
        &model.classes,
        &model.styles,
        heldout_accuracy,
        held,
        &real_row,
        real_projected_row.as_ref(),
        &rows,
        &attributed,
        &outcomes,
        &real
            .iter()
            .map(|w| report::RealWindow {
                class: w.class,
                metrics: w.judged.1,
                recognised: w.judged.0.class() == w.class,
                recognised_projected: w.projected.as_ref().map(|p| p.0.class() == w.class),
            })
            .collect::<Vec<_>>(),
    )?;
    Ok(())
}

/// The eval's settings from the flags, checked against the model and the limits.
fn eval_settings(a: &Args, model: &ModelInfo) -> Result<EvalSettings> {
    let settings = EvalSettings {
        sampling: a.sampling.settings()?,
        seeds: a.seeds.unwrap_or(if a.quick { 2 } else { 8 }),
        base_seed: 0,
        projection: a.projection.settings()?,
        reference_per_class: 24,
        attribute: a.attribute,
    };
    settings.sampling.check(model)?;
    if !(1..=MAX_SEEDS).contains(&settings.seeds) {
        bail!("--seeds must be 1 to {MAX_SEEDS}, got {}", settings.seeds);
    }
    if !(1..=MAX_WORKERS).contains(&a.workers) {
        bail!("--workers must be 1 to {MAX_WORKERS}, got {}", a.workers);
    }
    Ok(settings)
}

/// Every method of every job of `plan` on `workers` threads, from the cache where it can,
/// with a progress line on stderr and what was computed and refused said after it.
fn run_methods(
    ctx: &EvalContext,
    plan: &[(usize, Vec<usize>)],
    settings: &EvalSettings,
    methods: &[Method],
    cache: &std::path::Path,
    workers: usize,
) -> Result<Vec<Outcome>> {
    let jobs = plan.len() * settings.seeds;
    eprintln!(
        "eval: {} methods x {} contents x {} seeds on {} workers (cache {})",
        methods.len(),
        plan.len(),
        settings.seeds,
        workers,
        cache.display()
    );
    let start = std::time::Instant::now();
    let progress = |done: usize, total: usize| {
        let secs = start.elapsed().as_secs_f64();
        eprint!(
            "\r  {done}/{total} jobs, {secs:.0} s elapsed, about {:.0} s left   ",
            secs / done as f64 * (total - done) as f64
        );
        let _ = std::io::stderr().flush();
    };
    let run = run_eval(ctx, plan, settings, methods, cache, workers, &progress);
    // The progress line ends here, whether the run did or failed.
    eprintln!();
    let run = run?;
    let outcomes = run.outcomes;
    eprintln!(
        "eval: {} outcomes, {} computed, {} from the cache",
        outcomes.len(),
        run.computed,
        outcomes.len() - run.computed
    );
    if let Some(first) = run.refused.first() {
        let n = run.refused.len();
        let entries = if n == 1 { "entry" } else { "entries" };
        eprintln!("eval: {n} cache {entries} refused and recomputed, e.g. {first}");
    }
    debug_assert_eq!(outcomes.len(), jobs * methods.len());
    Ok(outcomes)
}

/// The methods to run: `--methods` (with `none` first, added if missing), the quick three, or
/// the full list.
fn methods(a: &Args) -> Result<Vec<Method>> {
    if a.methods.is_empty() {
        return Ok(if a.quick {
            ["none", "end4space1", "post1"]
                .iter()
                .filter_map(|s| s.parse().ok().map(Method::of))
                .collect()
        } else {
            all_methods()
        });
    }
    let mut v = Vec::new();
    for m in &a.methods {
        let s: ProjectionSchedule = m.parse()?;
        v.push(Method::of(s));
    }
    if !v.iter().any(|m| m.schedule == ProjectionSchedule::None) {
        v.insert(0, Method::of(ProjectionSchedule::None));
    }
    Ok(v)
}

/// The cache folder's name: the first 8 bytes (hex) of SHA-256 over [`EVAL_VERSION`], both model
/// files and the settings.
fn cache_key(ctx: &EvalContext, settings: &EvalSettings) -> Result<String> {
    let mut hasher = Sha256::new();
    hasher.update(EVAL_VERSION.to_le_bytes());
    file_hash(&mut hasher, &ctx.denoiser)?;
    file_hash(&mut hasher, &ctx.evaluator)?;
    hasher.update(serde_json::to_vec(settings)?);
    Ok(hasher
        .finalize()
        .iter()
        .take(8)
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// What is evaluated: every content of the model that `data` has sequences of, with the styles
/// its training takes have (as the model's style ids; none for a model without styles). The data
/// set's contents must be the model's first ones (DeepMimic's, then Bandai-Namco's) and its
/// styles the model's.
fn plan(data: &Dataset, model: &ModelInfo) -> Result<Vec<(usize, Vec<usize>)>> {
    if !model.classes.starts_with(&data.classes) {
        bail!(
            "the data set's contents ({}) are not the model's ({})",
            data.classes.join(", "),
            model.classes.join(", ")
        );
    }
    if !data.styles.is_empty() && data.styles != model.styles {
        bail!(
            "the data set's styles ({}) are not the model's ({})",
            data.styles.join(", "),
            model.styles.join(", ")
        );
    }
    let styles = content_styles(data);
    let plan: Vec<(usize, Vec<usize>)> = (0..data.classes.len())
        .filter(|&c| data.sequences.iter().any(|s| s.class_id == c))
        .map(|c| {
            let st = if model.styles.is_empty() {
                Vec::new()
            } else {
                styles[c].clone()
            };
            (c, st)
        })
        .collect();
    if plan.len() < model.classes.len() {
        eprintln!(
            "eval: {} of the model's {} contents have data here (the others need --bandai-namco DIR)",
            plan.len(),
            model.classes.len()
        );
    }
    Ok(plan)
}

/// The evaluator's accuracy on the held-out real windows, and their count.
fn heldout_accuracy(
    evaluator: &mut OnnxEvaluator,
    data: &Dataset,
    ctx: &EvalContext,
    info: &EvaluatorInfo,
) -> Result<(f64, usize)> {
    let held = heldout_windows(data, &info.split);
    let mut correct = 0;
    for w in &held {
        let s = window_sample(data, &ctx.space, w);
        let j = evaluator.judge(std::slice::from_ref(&s))?;
        if j.first().map(|j| j.class()) == Some(data.sequences[w.sequence].class_id) {
            correct += 1;
        }
    }
    let accuracy = correct as f64 / held.len().max(1) as f64;
    eprintln!(
        "evaluator: held-out accuracy {:.1} % ({correct}/{} windows)",
        100.0 * accuracy,
        held.len()
    );
    Ok((accuracy, held.len()))
}

/// A judged real window: content, style, the evaluator's judgement and physics metrics of the
/// window, and of its projection when it was projected (with the projection's report).
struct JudgedWindow {
    class: usize,
    style: Option<usize>,
    judged: (Judgement, PhysicsMetrics),
    projected: Option<(Judgement, PhysicsMetrics, ProjectionReport)>,
}

/// Real windows of every class in `regions` (`reference_per_class` each, evenly spaced): class,
/// style, judgement and physics metrics of the window and, with `projection`, of what the
/// simulated humanoid made of it (one projection, as `post1` is of a sample).
fn judge_windows(
    evaluator: &mut OnnxEvaluator,
    data: &Dataset,
    regions: &[physdiff::evaluation::Region],
    ctx: &EvalContext,
    settings: &EvalSettings,
    mut projection: Option<&mut SimProjection>,
) -> Result<Vec<JudgedWindow>> {
    let windows = class_windows(
        data,
        regions,
        settings.sampling.frames,
        settings.reference_per_class,
    );
    let mut judge = |s: &Sample| -> Result<Option<(Judgement, PhysicsMetrics)>> {
        let j = evaluator.judge(std::slice::from_ref(s))?;
        let m = sample_metrics(ctx.humanoid, &ctx.space, s)?;
        Ok(j.into_iter().next().map(|j| (j, m)))
    };
    let mut out = Vec::new();
    for w in &windows {
        let s = window_sample(data, &ctx.space, w);
        let Some(judged) = judge(&s)? else {
            continue;
        };
        let mut projected = None;
        if let Some(p) = projection.as_deref_mut() {
            p.reports.clear();
            let ps = p.project(&s)?;
            let report = p.reports.pop().unwrap_or_default();
            projected = judge(&ps)?.map(|(j, m)| (j, m, report));
        }
        let seq = &data.sequences[w.sequence];
        let style = (seq.style_id < data.styles.len()).then_some(seq.style_id);
        out.push(JudgedWindow {
            class: seq.class_id,
            style,
            judged,
            projected,
        });
    }
    Ok(out)
}

/// The report items of judged real windows: as they are, or (`projected`) the projections of
/// those that were projected (their residual's moment in units of the body's `weight`, N).
fn real_items(real: &[JudgedWindow], projected: bool, weight: f32) -> Vec<Item<'_>> {
    real.iter()
        .filter_map(|w| {
            let (j, m, report) = if projected {
                let (j, m, r) = w.projected.as_ref()?;
                (j, m, Some(r))
            } else {
                (&w.judged.0, &w.judged.1, None)
            };
            Some(Item {
                class: w.class,
                predicted: j.class(),
                style: w.style,
                predicted_style: j.style(),
                embed: &j.embed,
                metrics: *m,
                projections: usize::from(report.is_some()),
                resets: report.map_or(0, |r| r.resets),
                residual_mg: report.map_or(0.0, |r| r.residual_force_mean),
                residual_mgm: report.map_or(0.0, |r| r.residual_torque_mean / weight),
                residual_share: report.map_or(0.0, |r| r.residual_share),
            })
        })
        .collect()
}
