//! The trained denoiser's metadata (`assets/models/denoiser.json`) and where ONNX Runtime is looked for.

use std::path::{Path, PathBuf};

use serde::Deserialize;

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
    pub split: crate::evaluation::Split,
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
