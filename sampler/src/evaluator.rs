//! The trained evaluator (a content and style classifier, `training/train_evaluator.py`), run by
//! ONNX Runtime.
//!
//! Input: windows of normalised features (the same normalisation as the denoiser's); output per
//! window: the content logits (for accuracy), the style logits where the model has a style head
//! (output `style_logits`), and the penultimate layer's embedding (for FID and diversity, as
//! HumanAct12 evaluations do). Windows of different lengths go in one padded batch
//! with a mask.

use std::path::Path;

use ort::session::Session;
use ort::value::Tensor;

use crate::onnx::session;
use crate::sampler::{Sample, SampleError};

fn eval_err(what: &str, e: impl std::fmt::Display) -> SampleError {
    SampleError::Evaluator(format!("{what}: {e}"))
}

/// What the evaluator says of one window.
#[derive(Debug, Clone, PartialEq)]
pub struct Judgement {
    /// One number per class.
    pub logits: Vec<f32>,
    /// The embedding that FID and diversity use.
    pub embed: Vec<f32>,
    /// One number per style (empty for an evaluator without a style head).
    pub style_logits: Vec<f32>,
}

/// The index of the largest number (0 for none).
fn argmax(v: &[f32]) -> usize {
    let mut best = 0;
    for (i, x) in v.iter().enumerate() {
        if *x > v[best] {
            best = i;
        }
    }
    best
}

impl Judgement {
    /// The most likely class.
    pub fn class(&self) -> usize {
        argmax(&self.logits)
    }

    /// The most likely style (`None` without a style head).
    pub fn style(&self) -> Option<usize> {
        (!self.style_logits.is_empty()).then(|| argmax(&self.style_logits))
    }
}

/// The ONNX evaluator.
pub struct OnnxEvaluator {
    session: Session,
    styles: bool,
    features: usize,
}

impl std::fmt::Debug for OnnxEvaluator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnnxEvaluator").finish_non_exhaustive()
    }
}

impl OnnxEvaluator {
    /// Loads ONNX Runtime from `library` and the model from `model`, checked to take `x` (f32
    /// [batch, frames, `features`]) and `mask` (f32 [batch, frames]) and give `logits` (f32
    /// [batch, `classes`]) and `embed` (f32 [batch, width]), and `style_logits` (f32 [batch,
    /// styles]) if it has that output.
    pub fn load(
        library: &Path,
        model: &Path,
        features: usize,
        classes: usize,
        threads: usize,
    ) -> Result<Self, SampleError> {
        use crate::interface::{Axis, Port, check_interface};
        use ort::value::TensorElementType::Float32;
        let session = session(library, model, threads, "evaluator", SampleError::Evaluator)?;
        let (b, l) = (Axis::Dynamic("batch"), Axis::Dynamic("frames"));
        let styles = session.outputs().iter().any(|o| o.name() == "style_logits");
        let mut outputs = vec![
            Port::new(
                "logits",
                Float32,
                &[b, Axis::Size(classes as i64, "classes")],
            ),
            Port::new("embed", Float32, &[b, Axis::Any("width")]),
        ];
        if styles {
            outputs.push(Port::new(
                "style_logits",
                Float32,
                &[b, Axis::Any("styles")],
            ));
        }
        check_interface(
            model,
            "evaluator",
            session.inputs(),
            session.outputs(),
            &[
                Port::new(
                    "x",
                    Float32,
                    &[b, l, Axis::Size(features as i64, "features")],
                ),
                Port::new("mask", Float32, &[b, l]),
            ],
            &outputs,
        )
        .map_err(SampleError::Evaluator)?;
        Ok(Self {
            session,
            styles,
            features,
        })
    }

    /// Judges every window (normalised features); windows are padded to the longest and masked.
    /// Windows with more features a frame than the evaluator reads give it their first ones.
    pub fn judge(&mut self, windows: &[Sample]) -> Result<Vec<Judgement>, SampleError> {
        let Some(first) = windows.first() else {
            return Ok(Vec::new());
        };
        let dim = first.dim;
        let len = windows.iter().map(|w| w.frames).max().unwrap_or(0);
        if len < 2 || windows.iter().any(|w| w.dim != dim || w.frames == 0) {
            return Err(SampleError::Settings(
                "evaluator windows must share their feature count and have at least 2 frames"
                    .into(),
            ));
        }
        if dim < self.features {
            return Err(SampleError::Settings(format!(
                "evaluator windows have {dim} features, the evaluator reads {}",
                self.features
            )));
        }
        // A window of a later codec whose features extend the evaluator's (codec 2's contact
        // labels after codec 1's numbers) is read by its first `features` numbers a frame.
        let f = self.features;
        let b = windows.len();
        let mut x = vec![0.0f32; b * len * f];
        let mut mask = vec![0.0f32; b * len];
        for (i, w) in windows.iter().enumerate() {
            for (t, row) in w.data.chunks(dim).enumerate() {
                let at = (i * len + t) * f;
                x[at..at + f].copy_from_slice(&row[..f]);
            }
            mask[i * len..i * len + w.frames].fill(1.0);
        }
        let shape = |dims: &[usize]| dims.iter().map(|&d| d as i64).collect::<Vec<i64>>();
        let inputs = ort::inputs![
            "x" => Tensor::from_array((shape(&[b, len, f]), x)).map_err(|e| eval_err("input", e))?,
            "mask" => Tensor::from_array((shape(&[b, len]), mask)).map_err(|e| eval_err("input", e))?,
        ];
        let outputs = self.session.run(inputs).map_err(|e| eval_err("run", e))?;
        let (_, logits) = outputs["logits"]
            .try_extract_tensor::<f32>()
            .map_err(|e| eval_err("output logits", e))?;
        let (_, embed) = outputs["embed"]
            .try_extract_tensor::<f32>()
            .map_err(|e| eval_err("output embed", e))?;
        if logits.len() % b != 0 || embed.len() % b != 0 {
            return Err(SampleError::Evaluator(
                "evaluator outputs do not match the batch".into(),
            ));
        }
        let style: &[f32] = if self.styles {
            outputs["style_logits"]
                .try_extract_tensor::<f32>()
                .map_err(|e| eval_err("output style_logits", e))?
                .1
        } else {
            &[]
        };
        if style.len() % b != 0 {
            return Err(SampleError::Evaluator(
                "evaluator outputs do not match the batch".into(),
            ));
        }
        let (c, e, s) = (logits.len() / b, embed.len() / b, style.len() / b);
        if logits
            .iter()
            .chain(embed)
            .chain(style)
            .any(|v| !v.is_finite())
        {
            return Err(SampleError::Evaluator("its output is not finite".into()));
        }
        Ok((0..b)
            .map(|i| Judgement {
                logits: logits[i * c..(i + 1) * c].to_vec(),
                embed: embed[i * e..(i + 1) * e].to_vec(),
                style_logits: style[i * s..(i + 1) * s].to_vec(),
            })
            .collect())
    }
}
