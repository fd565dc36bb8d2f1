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
    /// Style names (empty for a model trained without styles).
    #[serde(default)]
    pub styles: Vec<String>,
    /// The null style ("any style"; the unconditional pass): `styles.len()`.
    #[serde(default)]
    pub null_style_id: Option<usize>,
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
        "the denoiser was trained for codec {0} with {1} features; this build reads codec {2} with {3} and codec 1 with its first ones"
    )]
    Codec(u32, usize, u32, usize),
    /// ONNX Runtime or the model file failed.
    #[error(transparent)]
    Onnx(#[from] sampler::SampleError),
}

/// The largest metadata file read (today's are 10 KB).
pub const MAX_METADATA_BYTES: u64 = 16 << 20;
/// The most features per frame a model may have.
pub const MAX_FEATURES: usize = 4096;
/// The most classes a model may have.
pub const MAX_CLASSES: usize = 4096;

/// The text of a metadata file, refused unread above [`MAX_METADATA_BYTES`].
fn read_metadata(path: &Path) -> Result<String, ModelError> {
    sim::formats::read_text_limited(path, MAX_METADATA_BYTES).map_err(|e| match e {
        sim::SimError::Io { path, source } => ModelError::Io(path, source),
        sim::SimError::Format { path, message } => ModelError::Format(path, message),
        sim::SimError::Invalid(m) => ModelError::Format(path.to_path_buf(), m),
    })
}

/// An error naming the first inconsistency of a feature normalisation: `dim` within
/// 1..=[`MAX_FEATURES`], `mean` and `std` of `dim` finite numbers, `std > 0`.
fn check_features(dim: usize, mean: &[f32], std: &[f32]) -> Result<(), String> {
    if !(1..=MAX_FEATURES).contains(&dim) {
        return Err(format!("feature_dim {dim} is outside 1-{MAX_FEATURES}"));
    }
    if mean.len() != dim || std.len() != dim {
        return Err(format!(
            "feature_mean has {} and feature_std {} numbers for feature_dim {dim}",
            mean.len(),
            std.len()
        ));
    }
    if !mean.iter().all(|m| m.is_finite()) || !std.iter().all(|s| s.is_finite() && *s > 0.0) {
        return Err("feature_mean must be finite and feature_std finite and positive".into());
    }
    Ok(())
}

/// An error unless there are 1..=[`MAX_CLASSES`] classes.
fn check_classes(classes: &[String]) -> Result<(), String> {
    if classes.is_empty() || classes.len() > MAX_CLASSES {
        return Err(format!(
            "{} classes (1 to {MAX_CLASSES} expected)",
            classes.len()
        ));
    }
    Ok(())
}

impl ModelInfo {
    /// Reads and checks the metadata file: at most [`MAX_METADATA_BYTES`], the features'
    /// normalisation consistent, 1 to [`MAX_CLASSES`] classes with the null class after them, the
    /// training lengths within 1 to [`sim::motion::MAX_FRAMES`] and the frame rate 30 fps.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let text = read_metadata(path)?;
        let m: ModelInfo = serde_json::from_str(&text)
            .map_err(|e| ModelError::Format(path.to_path_buf(), e.to_string()))?;
        m.check()
            .map_err(|e| ModelError::Format(path.to_path_buf(), e))?;
        Ok(m)
    }

    fn check(&self) -> Result<(), String> {
        check_features(self.feature_dim, &self.feature_mean, &self.feature_std)?;
        check_classes(&self.classes)?;
        if self.null_class_id != self.classes.len() {
            return Err(format!(
                "null_class_id {} is not the class count {}",
                self.null_class_id,
                self.classes.len()
            ));
        }
        if self.styles.len() > MAX_CLASSES {
            return Err(format!(
                "{} styles (at most {MAX_CLASSES})",
                self.styles.len()
            ));
        }
        match self.null_style_id {
            None if !self.styles.is_empty() => {
                return Err("styles without a null_style_id".into());
            }
            Some(n) if n != self.styles.len() => {
                return Err(format!(
                    "null_style_id {n} is not the style count {}",
                    self.styles.len()
                ));
            }
            _ => {}
        }
        let [lo, hi] = self.length_range;
        if lo == 0 || lo > hi || hi > sim::motion::MAX_FRAMES {
            return Err(format!(
                "length_range [{lo}, {hi}] is not within 1-{}",
                sim::motion::MAX_FRAMES
            ));
        }
        if self.fps != sim::formats::PROJECT_FPS {
            return Err(format!(
                "fps {} is not the project's {}",
                self.fps,
                sim::formats::PROJECT_FPS
            ));
        }
        Ok(())
    }
}

impl ModelInfo {
    /// The class id of the action named `action`.
    pub fn class_id(&self, action: &str) -> Option<usize> {
        self.classes.iter().position(|c| c == action)
    }

    /// The id of the style named `style`.
    pub fn style_id(&self, style: &str) -> Option<usize> {
        self.styles.iter().position(|c| c == style)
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

/// Threads of the denoiser's ONNX session where one run has the machine (the CLI, the viewer, the
/// benchmarks): two, the cores of the laptop this project targets. `eval`'s workers take one each.
pub const DENOISER_THREADS: usize = 2;

/// The trained denoiser of the assets directory `assets`: its metadata (checked against this
/// build's feature codecs for `h`: 2, or 1 without the contact labels) and its ONNX session on
/// `threads` threads.
pub fn load_denoiser(
    assets: &Path,
    h: &sim::Humanoid,
    threads: usize,
) -> Result<(ModelInfo, sampler::onnx::OnnxDenoiser), ModelError> {
    let model = ModelInfo::load(&assets.join("models/denoiser.json"))?;
    // Codec 2, or codec 1 (the same numbers without the contact labels: it samples, and its
    // motions are planted by the feet's heights and speeds).
    let dim = sim::codec::feature_dim_of(h, model.codec_version);
    if dim != Some(model.feature_dim) {
        return Err(ModelError::Codec(
            model.codec_version,
            model.feature_dim,
            sim::codec::CODEC_VERSION,
            sim::codec::feature_dim(h),
        ));
    }
    let library = sampler::onnx::find_onnxruntime(&library_dirs(assets))?;
    let denoiser = sampler::onnx::OnnxDenoiser::load(
        &library,
        &assets.join("models/denoiser.onnx"),
        model.feature_dim,
        model.null_class_id,
        model.null_style_id,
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
    /// Style names (empty for an evaluator without a style head).
    #[serde(default)]
    pub styles: Vec<String>,
    /// Embedding size.
    pub embed_dim: usize,
    /// The held-out split.
    pub split: Split,
    /// Held-out accuracy measured by the training script.
    pub heldout_accuracy: f64,
    /// The same on the windows of DeepMimic's clips alone (what CI can check without the
    /// Bandai-Namco data).
    #[serde(default)]
    pub heldout_accuracy_deepmimic: Option<f64>,
    /// The data set it was trained on.
    pub dataset_hash: String,
}

impl EvaluatorInfo {
    /// Reads and checks the metadata file.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let text = read_metadata(path)?;
        let m: EvaluatorInfo = serde_json::from_str(&text)
            .map_err(|e| ModelError::Format(path.to_path_buf(), e.to_string()))?;
        let checked = check_features(m.feature_dim, &m.feature_mean, &m.feature_std)
            .and_then(|()| check_classes(&m.classes))
            .and_then(|()| m.split.check());
        checked.map_err(|e| ModelError::Format(path.to_path_buf(), e))?;
        Ok(m)
    }
}

/// How the evaluator's held-out windows are cut (`training/train_evaluator.py`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// Window stride in a held-out take (frames).
    #[serde(default = "default_take_stride")]
    pub take_stride: usize,
    /// The contents split by take (those with held-out takes in the training data); the others
    /// are split in time. Absent: whichever contents have held-out takes in the data at hand.
    #[serde(default)]
    pub by_take: Option<Vec<String>>,
}

fn default_take_stride() -> usize {
    30
}

impl Split {
    /// An error unless `test_fraction` is within 0 to 0.5 and the frame counts are at most
    /// [`sim::motion::MAX_FRAMES`], the window and the stride at least 1.
    pub fn check(&self) -> Result<(), String> {
        let max = sim::motion::MAX_FRAMES;
        let counts = [
            self.min_test_frames,
            self.window,
            self.stride,
            self.short,
            self.take_stride,
        ];
        if !(0.0..=0.5).contains(&self.test_fraction)
            || counts.iter().any(|&c| c > max)
            || self.window == 0
            || self.stride == 0
            || self.take_stride == 0
        {
            return Err(format!(
                "split {self:?}: test_fraction must be 0 to 0.5, frame counts 1 to {max}"
            ));
        }
        Ok(())
    }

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
