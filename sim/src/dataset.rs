//! The bundled clip catalogue and the training data set that `training/` reads with numpy alone.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::codec::{CODEC_VERSION, encode, feature_dim, feature_names};
use crate::error::{Result, SimError};
use crate::formats::deepmimic::read_deepmimic;
use crate::formats::write_atomic;
use crate::humanoid::Humanoid;
use crate::motion::{Motion, MotionMeta, mirror_class};

/// One bundled clip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClipEntry {
    /// Short name; the converted motion is `<name>.json` beside the catalogue.
    pub name: String,
    /// The action class.
    pub class: String,
    /// The DeepMimic source clip, relative to the catalogue.
    pub source: String,
    /// When looping, carry the cycle's heading change over into the next cycle (turns).
    #[serde(default)]
    pub carry_yaw: bool,
}

/// `assets/clips/clips.json`: the clips, their classes and sources.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Catalogue {
    /// Frame rate of the converted clips.
    pub fps: f32,
    /// The clips.
    pub clips: Vec<ClipEntry>,
    /// Directory of the catalogue file (not stored).
    #[serde(skip)]
    pub dir: PathBuf,
}

impl Catalogue {
    /// Reads `clips.json`.
    pub fn load(path: &Path) -> Result<Catalogue> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::io(path, e))?;
        let mut c: Catalogue = serde_json::from_str(&text)
            .map_err(|e| SimError::format(path, format!("bad clip catalogue: {e}")))?;
        c.dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(c)
    }

    /// The entry named `name`.
    pub fn get(&self, name: &str) -> Option<&ClipEntry> {
        self.clips.iter().find(|c| c.name == name)
    }

    /// Path of a clip's converted motion.
    pub fn motion_path(&self, clip: &ClipEntry) -> PathBuf {
        self.dir.join(format!("{}.json", clip.name))
    }

    /// Path of a clip's DeepMimic source.
    pub fn source_path(&self, clip: &ClipEntry) -> PathBuf {
        self.dir.join(&clip.source)
    }

    /// Loads a clip's converted motion.
    pub fn load_motion(&self, clip: &ClipEntry, h: &Humanoid) -> Result<Motion> {
        let path = self.motion_path(clip);
        let text = std::fs::read_to_string(&path).map_err(|e| SimError::io(&path, e))?;
        Motion::from_json(&text, h).map_err(|m| SimError::format(&path, m))
    }

    /// Every class of the data set: the clips' classes and their mirror images, sorted.
    pub fn classes(&self) -> Vec<String> {
        let mut c: Vec<String> = self
            .clips
            .iter()
            .flat_map(|e| [e.class.clone(), mirror_class(&e.class)])
            .collect();
        c.sort();
        c.dedup();
        c
    }
}

/// How the data set is made.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetOptions {
    /// Frame rate (the codec's velocities are per second at this rate).
    pub fps: f32,
    /// Cyclic clips are looped to this many seconds.
    pub loop_seconds: f32,
    /// Seconds blended at every loop seam.
    pub seam_blend: f32,
    /// Add every sequence mirrored left/right.
    pub mirror: bool,
    /// Time-warp factors (1.0 = as captured); each adds a copy of every sequence.
    pub speeds: Vec<f32>,
}

impl DatasetOptions {
    /// An error (one line) unless the frame rate is 30 fps, the loop length more than 0 and at
    /// most [`MAX_DURATION_S`](crate::formats::deepmimic::MAX_DURATION_S), the seam blend 0 to 1 s
    /// and every speed 0.25 to 4 (a motion warped by a speed `v` has `1/v` times the frames).
    pub fn validate(&self) -> Result<()> {
        use crate::formats::deepmimic::MAX_DURATION_S;
        let bad = |m: String| Err(SimError::Invalid(m));
        if self.fps != crate::formats::PROJECT_FPS {
            return bad(format!("the data set is made at 30 fps, not {}", self.fps));
        }
        if !(self.loop_seconds > 0.0 && f64::from(self.loop_seconds) <= MAX_DURATION_S) {
            return bad(format!(
                "--loop-seconds must be more than 0 and at most {MAX_DURATION_S:.0}, got {}",
                self.loop_seconds
            ));
        }
        if !(0.0..=1.0).contains(&self.seam_blend) {
            return bad(format!(
                "the seam blend must be 0 to 1 s, got {}",
                self.seam_blend
            ));
        }
        if self.speeds.is_empty() || !self.speeds.iter().all(|v| (0.25..=4.0).contains(v)) {
            return bad(format!(
                "--speeds must each be 0.25 to 4, got {:?}",
                self.speeds
            ));
        }
        Ok(())
    }
}

impl Default for DatasetOptions {
    fn default() -> Self {
        Self {
            fps: 30.0,
            loop_seconds: 10.0,
            seam_blend: 0.3,
            mirror: true,
            speeds: vec![1.0],
        }
    }
}

/// One sequence of the data set, described in `meta.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SequenceInfo {
    /// The clip it comes from.
    pub clip: String,
    /// Its class name.
    pub class: String,
    /// Index into the class list.
    pub class_id: usize,
    /// Mirrored left/right.
    pub mirrored: bool,
    /// Time-warp factor.
    pub speed: f32,
    /// Frames.
    pub frames: usize,
}

/// The data set in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Numbers per frame.
    pub dim: usize,
    /// All sequences' features concatenated, `frames x dim`.
    pub features: Vec<f32>,
    /// The sequences in order.
    pub sequences: Vec<SequenceInfo>,
    /// Class names; the null class (classifier-free guidance) is index `classes.len()`.
    pub classes: Vec<String>,
    /// Per-feature mean over all frames.
    pub mean: Vec<f32>,
    /// Per-feature standard deviation over all frames, floored at 1e-3.
    pub std: Vec<f32>,
    /// Frame rate.
    pub fps: f32,
}

/// The per-sequence motions of the data set (before encoding), with their descriptions.
pub(crate) fn dataset_motions(
    cat: &Catalogue,
    h: &Humanoid,
    opt: &DatasetOptions,
) -> Result<Vec<(Motion, SequenceInfo)>> {
    let classes = cat.classes();
    let mut out = Vec::new();
    for clip in &cat.clips {
        let src = read_deepmimic(&cat.source_path(clip), h)?;
        let meta = MotionMeta {
            name: Some(clip.name.clone()),
            class: Some(clip.class.clone()),
            source: Some(clip.source.clone()),
        };
        let base = if src.looping {
            src.looped(
                opt.fps,
                opt.loop_seconds,
                clip.carry_yaw,
                opt.seam_blend,
                meta,
            )
        } else {
            src.to_motion(opt.fps, meta)
        };
        for &speed in &opt.speeds {
            if !(speed.is_finite() && speed > 0.0) {
                return Err(SimError::Invalid(format!(
                    "speed factor must be positive, got {speed}"
                )));
            }
            let warped = if speed == 1.0 {
                base.clone()
            } else {
                Motion {
                    fps: opt.fps * speed,
                    ..base.clone()
                }
                .resampled(opt.fps)
            };
            let mut variants = vec![(warped.clone(), false)];
            if opt.mirror {
                variants.push((warped.mirrored(h)?, true));
            }
            for (m, mirrored) in variants {
                let class = m.meta.class.clone().unwrap_or_default();
                let class_id = classes
                    .iter()
                    .position(|c| *c == class)
                    .unwrap_or(classes.len());
                let info = SequenceInfo {
                    clip: clip.name.clone(),
                    class,
                    class_id,
                    mirrored,
                    speed,
                    frames: m.frames.len(),
                };
                out.push((m, info));
            }
        }
    }
    Ok(out)
}

/// Builds the data set: every clip (looped when cyclic), time-warped and mirrored as asked,
/// encoded by the codec, with normalisation statistics.
pub fn build_dataset(cat: &Catalogue, h: &Humanoid, opt: &DatasetOptions) -> Result<Dataset> {
    opt.validate()?;
    let dim = feature_dim(h);
    let mut features = Vec::new();
    let mut sequences = Vec::new();
    for (m, info) in dataset_motions(cat, h, opt)? {
        features.extend(encode(h, &m)?.0.data);
        sequences.push(info);
    }
    let n = (features.len() / dim).max(1) as f64;
    let mut mean = vec![0.0f64; dim];
    for row in features.chunks(dim) {
        for (m, x) in mean.iter_mut().zip(row) {
            *m += *x as f64;
        }
    }
    mean.iter_mut().for_each(|m| *m /= n);
    let mut var = vec![0.0f64; dim];
    for row in features.chunks(dim) {
        for ((v, x), m) in var.iter_mut().zip(row).zip(&mean) {
            *v += (*x as f64 - m).powi(2);
        }
    }
    let std = var
        .iter()
        .map(|v| ((v / n).sqrt() as f32).max(1e-3))
        .collect();
    Ok(Dataset {
        dim,
        features,
        sequences,
        classes: cat.classes(),
        mean: mean.into_iter().map(|m| m as f32).collect(),
        std,
        fps: opt.fps,
    })
}

/// A `.npy` file (format 1.0, little-endian, C order) of `shape` with numpy type `descr`.
pub(crate) fn npy_bytes(descr: &str, shape: &[usize], data: &[u8]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_str = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header =
        format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_str}, }}");
    // Magic (6) + version (2) + length (2) + header + '\n', padded to a multiple of 64.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(data);
    out
}

fn le_f32(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn le_i64(v: impl Iterator<Item = usize>) -> Vec<u8> {
    v.flat_map(|x| (x as i64).to_le_bytes()).collect()
}

impl Dataset {
    /// Total frames.
    pub fn frames(&self) -> usize {
        self.features.len() / self.dim.max(1)
    }

    /// Writes `features.npy` (float32, frames x dim), `lengths.npy`, `offsets.npy`, `class_ids.npy`
    /// (int64, one per sequence), `mean.npy`, `std.npy` (float32, dim) and `meta.json` (fps, codec
    /// version, feature names, classes with the null class, sequences, the content hash) into
    /// `dir`, each file atomically. Returns the content hash (SHA-256 of the arrays and classes).
    pub fn write(&self, dir: &Path, h: &Humanoid, options: &DatasetOptions) -> Result<String> {
        std::fs::create_dir_all(dir).map_err(|e| SimError::io(dir, e))?;
        let mut offsets = Vec::with_capacity(self.sequences.len());
        let mut o = 0;
        for s in &self.sequences {
            offsets.push(o);
            o += s.frames;
        }
        let n = self.sequences.len();
        let arrays: Vec<(&str, Vec<u8>)> = vec![
            (
                "features.npy",
                npy_bytes("<f4", &[self.frames(), self.dim], &le_f32(&self.features)),
            ),
            (
                "lengths.npy",
                npy_bytes(
                    "<i8",
                    &[n],
                    &le_i64(self.sequences.iter().map(|s| s.frames)),
                ),
            ),
            (
                "offsets.npy",
                npy_bytes("<i8", &[n], &le_i64(offsets.into_iter())),
            ),
            (
                "class_ids.npy",
                npy_bytes(
                    "<i8",
                    &[n],
                    &le_i64(self.sequences.iter().map(|s| s.class_id)),
                ),
            ),
            (
                "mean.npy",
                npy_bytes("<f4", &[self.dim], &le_f32(&self.mean)),
            ),
            ("std.npy", npy_bytes("<f4", &[self.dim], &le_f32(&self.std))),
        ];
        let mut hasher = Sha256::new();
        hasher.update(CODEC_VERSION.to_le_bytes());
        for (name, bytes) in &arrays {
            hasher.update(name.as_bytes());
            hasher.update(bytes);
        }
        for c in &self.classes {
            hasher.update(c.as_bytes());
            hasher.update([0u8]);
        }
        let hash: String = hasher
            .finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        for (name, bytes) in &arrays {
            write_atomic(&dir.join(name), bytes)?;
        }
        let meta = serde_json::json!({
            "format": "physdiff-dataset",
            "codec_version": CODEC_VERSION,
            "fps": self.fps,
            "feature_dim": self.dim,
            "feature_names": feature_names(h),
            "classes": self.classes,
            "null_class_id": self.classes.len(),
            "num_sequences": n,
            "num_frames": self.frames(),
            "seconds": self.frames() as f32 / self.fps,
            "options": {
                "loop_seconds": options.loop_seconds,
                "seam_blend_seconds": options.seam_blend,
                "mirror": options.mirror,
                "speeds": options.speeds,
            },
            "sequences": self.sequences,
            "hash": hash,
        });
        let text = serde_json::to_string_pretty(&meta)
            .map_err(|e| SimError::Invalid(format!("JSON: {e}")))?;
        write_atomic(&dir.join("meta.json"), text.as_bytes())?;
        Ok(hash)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_aligned_and_parsable() {
        let b = npy_bytes("<f4", &[2, 3], &[0u8; 24]);
        assert_eq!(&b[..6], b"\x93NUMPY");
        let hl = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hl) % 64, 0);
        let header = std::str::from_utf8(&b[10..10 + hl]).unwrap_or("");
        assert!(header.contains("'shape': (2, 3)"), "{header}");
        assert_eq!(b.len(), 10 + hl + 24);
    }
}
