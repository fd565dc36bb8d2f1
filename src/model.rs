//! The trained denoiser's metadata (`assets/models/denoiser.json`) and where ONNX Runtime is looked for.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// What the sampler needs to know about the trained denoiser.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ModelInfo {
    /// Feature codec version it was trained with.
    pub codec_version: u32,
    /// Numbers per frame.
    pub feature_dim: usize,
    /// Frame rate.
    pub fps: f32,
    /// Per-feature normalisation.
    pub feature_mean: Vec<f32>,
    /// Per-feature normalisation.
    pub feature_std: Vec<f32>,
    /// Class names.
    pub classes: Vec<String>,
    /// The null class (classifier-free guidance).
    pub null_class_id: usize,
    /// Shortest and longest training window (frames).
    pub length_range: [usize; 2],
    /// The data set it was trained on.
    pub dataset_hash: String,
}

/// Why the model metadata could not be had.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// Missing or unreadable.
    #[error("{0}: {1} (the trained denoiser ships in assets/models/; see training/README.md)")]
    Io(PathBuf, std::io::Error),
    /// Not the expected JSON.
    #[error("{0}: not a model metadata file: {1}")]
    Format(PathBuf, String),
    /// Trained for another feature codec than this build's.
    #[error(
        "the denoiser was trained for codec {0} with {1} features; this build has codec {2} with {3}"
    )]
    Codec(u32, usize, u32, usize),
    /// ONNX Runtime or the model file failed.
    #[error(transparent)]
    Onnx(#[from] sampler::SampleError),
}

impl ModelInfo {
    /// Reads and checks the metadata file.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let text =
            std::fs::read_to_string(path).map_err(|e| ModelError::Io(path.to_path_buf(), e))?;
        let m: ModelInfo = serde_json::from_str(&text)
            .map_err(|e| ModelError::Format(path.to_path_buf(), e.to_string()))?;
        let ok = m.feature_mean.len() == m.feature_dim
            && m.feature_std.len() == m.feature_dim
            && m.feature_std.iter().all(|s| s.is_finite() && *s > 0.0)
            && m.null_class_id == m.classes.len()
            && m.length_range[0] <= m.length_range[1];
        if ok {
            Ok(m)
        } else {
            Err(ModelError::Format(
                path.to_path_buf(),
                "inconsistent fields".into(),
            ))
        }
    }
}

impl ModelInfo {
    /// The class id of the action named `action`.
    pub fn class_id(&self, action: &str) -> Option<usize> {
        self.classes.iter().position(|c| c == action)
    }

    /// The normalised feature space the model works in.
    pub fn feature_space(&self) -> crate::pipeline::FeatureSpace {
        crate::pipeline::FeatureSpace {
            mean: self.feature_mean.clone(),
            std: self.feature_std.clone(),
            fps: self.fps,
        }
    }
}

/// The trained denoiser of the assets directory `assets`: its metadata (checked against this
/// build's feature codec for `h`) and its ONNX session on `threads` threads.
pub fn load_denoiser(
    assets: &Path,
    h: &sim::Humanoid,
    threads: usize,
) -> Result<(ModelInfo, sampler::onnx::OnnxDenoiser), ModelError> {
    let model = ModelInfo::load(&assets.join("models/denoiser.json"))?;
    let (codec, dim) = (sim::codec::CODEC_VERSION, sim::codec::feature_dim(h));
    if model.codec_version != codec || model.feature_dim != dim {
        return Err(ModelError::Codec(
            model.codec_version,
            model.feature_dim,
            codec,
            dim,
        ));
    }
    let library = sampler::onnx::find_onnxruntime(&library_dirs(assets))?;
    let denoiser = sampler::onnx::OnnxDenoiser::load(
        &library,
        &assets.join("models/denoiser.onnx"),
        model.null_class_id,
        threads,
    )?;
    Ok((model, denoiser))
}

/// Folders searched for the ONNX Runtime library after `$ORT_DYLIB_PATH`: `.ort/` beside the
/// assets folder (where `tools/fetch-onnxruntime.sh` puts it) and the executable's folder.
pub fn library_dirs(assets: &Path) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(root) = assets.parent() {
        dirs.push(root.join(".ort"));
    }
    if let Some(dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf))
    {
        dirs.push(dir);
    }
    dirs
}

/// What the evaluation needs to know about the trained evaluator (`assets/models/evaluator.json`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct EvaluatorInfo {
    /// Feature codec version it was trained with.
    pub codec_version: u32,
    /// Numbers per frame.
    pub feature_dim: usize,
    /// Per-feature normalisation (the data set's, as the denoiser's).
    pub feature_mean: Vec<f32>,
    /// Per-feature normalisation.
    pub feature_std: Vec<f32>,
    /// Class names.
    pub classes: Vec<String>,
    /// Embedding size.
    pub embed_dim: usize,
    /// The held-out split.
    pub split: Split,
    /// Held-out accuracy measured by the training script.
    pub heldout_accuracy: f64,
    /// The data set it was trained on.
    pub dataset_hash: String,
}

impl EvaluatorInfo {
    /// Reads and checks the metadata file.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let text =
            std::fs::read_to_string(path).map_err(|e| ModelError::Io(path.to_path_buf(), e))?;
        let m: EvaluatorInfo = serde_json::from_str(&text)
            .map_err(|e| ModelError::Format(path.to_path_buf(), e.to_string()))?;
        if m.feature_mean.len() == m.feature_dim && m.feature_std.len() == m.feature_dim {
            Ok(m)
        } else {
            Err(ModelError::Format(
                path.to_path_buf(),
                "inconsistent fields".into(),
            ))
        }
    }
}

/// How the evaluator's held-out windows are cut (`training/train_evaluator.py`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Split {
    /// Fraction of every sequence never trained on.
    pub test_fraction: f32,
    /// At least this many frames held out.
    pub min_test_frames: usize,
    /// Held-out window length (frames; shorter if the held-out range is).
    pub window: usize,
    /// Held-out window stride (frames).
    pub stride: usize,
    /// Sequences shorter than this are held out in their middle, others at their end.
    pub short: usize,
}

impl Split {
    /// `[start, end)` of the held-out frames of a sequence of `len` frames:
    /// `test = min(max(min_test, round(len f)), len / 2)` frames, at the end of the sequence, or
    /// centred in it when `len < short`.
    pub fn heldout_range(&self, len: usize) -> (usize, usize) {
        let test = self
            .min_test_frames
            .max((len as f32 * self.test_fraction).round() as usize)
            .min(len / 2);
        if len < self.short {
            let start = (len - test) / 2;
            (start, start + test)
        } else {
            (len - test, len)
        }
    }
}
