//! One job run: its session, every method resumed from its plain run, cached.

use std::path::Path;
use std::sync::Mutex;

use sampler::ProjectionSchedule;
use sampler::evaluator::OnnxEvaluator;
use sampler::onnx::OnnxDenoiser;

use super::attribution::{feature_groups, restored_embeds};
use super::cache::{cache_path, read_cached, write_cached};
use super::job::Job;
use super::methods::Method;
use super::{EvalContext, EvalError, EvalSettings, Outcome, sample_metrics};
use crate::session::{Session, SessionSettings};
/// The first sampling step (in sampling order) that `schedule` projects; `steps` if none.
pub(super) fn first_projected(schedule: &ProjectionSchedule, steps: usize) -> usize {
    schedule
        .mask(steps)
        .iter()
        .position(|&p| p)
        .unwrap_or(steps)
}

/// One worker's ONNX sessions.
pub(super) struct Sessions {
    pub(super) denoiser: OnnxDenoiser,
    pub(super) evaluator: OnnxEvaluator,
}

/// The session of one job (its content, style and seed) with no projection: the methods resume
/// from its plain run.
pub(super) fn job_session(
    ctx: &EvalContext,
    settings: &EvalSettings,
    job: Job,
) -> Result<Session, EvalError> {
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
pub(super) fn run_job(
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
    // The attribution's feature groups, made once a job where a method needs them.
    let mut groups = None;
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
        let restored = if settings.attribute && !reports.is_empty() {
            let groups = groups.get_or_insert_with(|| {
                feature_groups(ctx.humanoid, ctx.evaluator_dim.min(history.result.dim))
            });
            restored_embeds(evaluator, groups, &history)?
        } else {
            Vec::new()
        };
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
            residual_mgm: if reports.is_empty() {
                0.0
            } else {
                let weight = sim::physics::projection::weight(ctx.humanoid);
                reports.iter().map(|r| r.residual_torque_mean).sum::<f32>()
                    / weight
                    / reports.len() as f32
            },
            residual_share: sim::physics::projection::wrench_share(
                reports.iter().map(|r| f64::from(r.residual_impulse)).sum(),
                reports
                    .iter()
                    .map(|r| f64::from(r.residual_torque_impulse))
                    .sum(),
                reports.iter().map(|r| f64::from(r.ground_impulse)).sum(),
            ),
            restored,
        };
        write_cached(&cache_path(cache, &m.name, job), &o)?;
        out[i] = Some(o);
    }
    Ok((out.into_iter().flatten().collect(), missing))
}
