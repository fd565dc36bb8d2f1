//! A method's row of the tables: FID, diversity, multimodality, accuracies, physics metrics.

use serde::{Deserialize, Serialize};

use sim::physics::PhysicsMetrics;

use super::Outcome;
use super::methods::Method;
use crate::stats::{diversity, fid, multimodality};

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
    /// Mean residual moment of the projections (`m g m`).
    #[serde(default)]
    pub residual_mgm: f64,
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
    /// Mean residual moment of the projections (`m g m`).
    pub residual_mgm: f32,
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
        residual_mgm: items.iter().map(|i| f64::from(i.residual_mgm)).sum::<f64>() / n,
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
                    residual_mgm: o.residual_mgm,
                    residual_share: o.residual_share,
                })
                .collect();
            row(&m.name, &items, reference)
        })
        .collect()
}
