//! The bundled clip catalogue and the training data set that `training/` reads with numpy alone:
//! the DeepMimic clips and, when given, the Bandai-Namco takes ([`bandai_namco`]), retargeted,
//! each sequence with a content label (the class) and a style label (null for DeepMimic), split
//! into training and held-out takes.

pub mod bandai_namco;
mod skeleton;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::codec::{CODEC_VERSION, encode, feature_dim, feature_names};
use crate::error::{Result, SimError};
use crate::formats::deepmimic::read_deepmimic;
use crate::formats::write_atomic;
use crate::humanoid::Humanoid;
use crate::motion::{Motion, MotionMeta, mirror_class};
use crate::retarget::RetargetOptions;
use bandai_namco::{Take, find_takes};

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
    /// Folders of the Bandai-Namco Research Motion Dataset (a set folder or one above the sets)
    /// whose takes are added.
    pub bandai_namco: Vec<PathBuf>,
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
            bandai_namco: Vec::new(),
        }
    }
}

/// One sequence of the data set, described in `meta.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SequenceInfo {
    /// The clip or take it comes from.
    pub clip: String,
    /// Where that is from: `deepmimic` or `bandai-namco-N`.
    pub source: String,
    /// Its class (content) name.
    pub class: String,
    /// Index into the class (content) list.
    pub class_id: usize,
    /// Its style (none for DeepMimic).
    pub style: Option<String>,
    /// Index into the style list; the null style (`styles.len()`) for none.
    pub style_id: usize,
    /// Held out of training (see [`bandai_namco::split_takes`]; DeepMimic clips all train).
    pub held_out: bool,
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
    /// Class (content) names; the null class (classifier-free guidance) is index `classes.len()`.
    pub classes: Vec<String>,
    /// Style names; the null style is index `styles.len()`.
    pub styles: Vec<String>,
    /// Per-feature mean over the training sequences' frames.
    pub mean: Vec<f32>,
    /// Per-feature standard deviation over the training sequences' frames, floored at 1e-3.
    pub std: Vec<f32>,
    /// Frame rate.
    pub fps: f32,
}

/// The content and style lists: the catalogue's classes, then the takes' contents (with their
/// left/right mirrors) that are new, sorted; the takes' styles, sorted.
pub fn labels(cat: &Catalogue, takes: &[Take]) -> (Vec<String>, Vec<String>) {
    let mut contents = cat.classes();
    let mut extra: Vec<String> = takes
        .iter()
        .flat_map(|t| [t.content.clone(), mirror_class(&t.content)])
        .filter(|c| !contents.contains(c))
        .collect();
    extra.sort();
    extra.dedup();
    contents.extend(extra);
    let mut styles: Vec<String> = takes.iter().map(|t| t.style.clone()).collect();
    styles.sort();
    styles.dedup();
    (contents, styles)
}

/// A motion time-warped by each speed and mirrored as asked, with its descriptions.
fn variants(
    base: &Motion,
    h: &Humanoid,
    opt: &DatasetOptions,
    describe: &dyn Fn(&Motion, bool, f32) -> SequenceInfo,
    out: &mut Vec<(Motion, SequenceInfo)>,
) -> Result<()> {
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
        let mut v = vec![(warped.clone(), false)];
        if opt.mirror {
            v.push((warped.mirrored(h)?, true));
        }
        for (m, mirrored) in v {
            let info = describe(&m, mirrored, speed);
            out.push((m, info));
        }
    }
    Ok(())
}

/// The takes retargeted onto the humanoid, on up to two threads, in the takes' order.
fn retarget_takes(takes: &[Take], h: &Humanoid) -> Result<Vec<Motion>> {
    let one = |t: &Take| -> Result<Motion> {
        let text =
            crate::formats::read_text_limited(&t.path, crate::formats::MAX_MOTION_FILE_BYTES)?;
        let (mut m, _) =
            crate::formats::retarget_bvh(&t.path, text, h, &RetargetOptions::default())?;
        m.meta = MotionMeta {
            name: Some(t.name.clone()),
            class: Some(t.content.clone()),
            source: Some(t.path.display().to_string()),

            contacts: None,
        };
        Ok(m)
    };
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 2);
    let chunk = takes.len().div_ceil(threads).max(1);
    let parts: Vec<Result<Vec<Motion>>> = std::thread::scope(|s| {
        let handles: Vec<_> = takes
            .chunks(chunk)
            .map(|c| s.spawn(move || c.iter().map(one).collect::<Result<Vec<Motion>>>()))
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(SimError::Invalid("a retargeting thread panicked".into()))
                })
            })
            .collect()
    });
    let mut out = Vec::with_capacity(takes.len());
    for p in parts {
        out.extend(p?);
    }
    Ok(out)
}

/// The per-sequence motions of a data set (before encoding) with their descriptions, and its
/// content and style lists ([`labels`]).
pub(crate) struct DatasetMotions {
    pub motions: Vec<(Motion, SequenceInfo)>,
    pub classes: Vec<String>,
    pub styles: Vec<String>,
}

/// The data set's motions (see [`DatasetMotions`]).
pub(crate) fn dataset_motions(
    cat: &Catalogue,
    h: &Humanoid,
    opt: &DatasetOptions,
) -> Result<DatasetMotions> {
    let mut takes = Vec::new();
    for root in &opt.bandai_namco {
        takes.extend(find_takes(root)?);
    }
    let (classes, styles) = labels(cat, &takes);
    let class_id = |c: &str| classes.iter().position(|x| x == c).unwrap_or(classes.len());
    let mut out = Vec::new();
    for clip in &cat.clips {
        let src = read_deepmimic(&cat.source_path(clip), h)?;
        let meta = MotionMeta {
            name: Some(clip.name.clone()),
            class: Some(clip.class.clone()),
            source: Some(clip.source.clone()),

            contacts: None,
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
        let describe = |m: &Motion, mirrored: bool, speed: f32| {
            let class = m.meta.class.clone().unwrap_or_default();
            SequenceInfo {
                clip: clip.name.clone(),
                source: "deepmimic".into(),
                class_id: class_id(&class),
                class,
                style: None,
                style_id: styles.len(),
                held_out: false,
                mirrored,
                speed,
                frames: m.frames.len(),
            }
        };
        variants(&base, h, opt, &describe, &mut out)?;
    }
    for (t, base) in takes.iter().zip(retarget_takes(&takes, h)?) {
        let describe = |m: &Motion, mirrored: bool, speed: f32| {
            let class = m.meta.class.clone().unwrap_or_default();
            SequenceInfo {
                clip: t.name.clone(),
                source: t.set.clone(),
                class_id: class_id(&class),
                class,
                style: Some(t.style.clone()),
                style_id: styles
                    .iter()
                    .position(|s| *s == t.style)
                    .unwrap_or(styles.len()),
                held_out: t.held_out,
                mirrored,
                speed,
                frames: m.frames.len(),
            }
        };
        variants(&base, h, opt, &describe, &mut out)?;
    }
    Ok(DatasetMotions {
        motions: out,
        classes,
        styles,
    })
}

/// Builds the data set: every clip (looped when cyclic) and take (retargeted), time-warped and
/// mirrored as asked, encoded by the codec, with normalisation statistics over the training
/// sequences (the held-out takes are not in them).
pub fn build_dataset(cat: &Catalogue, h: &Humanoid, opt: &DatasetOptions) -> Result<Dataset> {
    opt.validate()?;
    let dim = feature_dim(h);
    let mut features = Vec::new();
    let mut sequences = Vec::new();
    let DatasetMotions {
        motions,
        classes,
        styles,
    } = dataset_motions(cat, h, opt)?;
    for (m, info) in motions {
        features.extend(encode(h, &m)?.0.data);
        sequences.push(info);
    }
    // The rows of the training sequences.
    let mut train: Vec<&[f32]> = Vec::with_capacity(features.len() / dim.max(1));
    let mut offset = 0;
    for s in &sequences {
        if !s.held_out {
            train.extend(features[offset * dim..(offset + s.frames) * dim].chunks(dim));
        }
        offset += s.frames;
    }
    let n = train.len().max(1) as f64;
    let mut mean = vec![0.0f64; dim];
    for row in &train {
        for (m, x) in mean.iter_mut().zip(row.iter()) {
            *m += *x as f64;
        }
    }
    mean.iter_mut().for_each(|m| *m /= n);
    let mut var = vec![0.0f64; dim];
    for row in &train {
        for ((v, x), m) in var.iter_mut().zip(row.iter()).zip(&mean) {
            *v += (*x as f64 - m).powi(2);
        }
    }
    drop(train);
    let std = var
        .iter()
        .map(|v| ((v / n).sqrt() as f32).max(1e-3))
        .collect();
    Ok(Dataset {
        dim,
        features,
        sequences,
        classes,
        styles,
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
    /// Frames, hours and sequences in all, per content, per style and per split.
    pub fn summary(&self) -> serde_json::Value {
        let mut by_content: BTreeMap<&str, (usize, usize)> = BTreeMap::new();
        let mut by_style: BTreeMap<&str, (usize, usize)> = BTreeMap::new();
        let mut by_split: BTreeMap<&str, (usize, usize)> = BTreeMap::new();
        for s in &self.sequences {
            let add = |m: &mut BTreeMap<_, (usize, usize)>, k| {
                let e = m.entry(k).or_insert((0, 0));
                e.0 += 1;
                e.1 += s.frames;
            };
            add(&mut by_content, s.class.as_str());
            add(&mut by_style, s.style.as_deref().unwrap_or("(none)"));
            add(&mut by_split, if s.held_out { "held_out" } else { "train" });
        }
        let table = |m: BTreeMap<&str, (usize, usize)>| {
            m.into_iter()
                .map(|(k, (n, f))| {
                    (
                        k.to_string(),
                        serde_json::json!({"sequences": n, "frames": f}),
                    )
                })
                .collect::<serde_json::Map<_, _>>()
        };
        serde_json::json!({
            "sequences": self.sequences.len(),
            "frames": self.frames(),
            "hours": self.frames() as f64 / f64::from(self.fps) / 3600.0,
            "per_split": table(by_split),
            "per_content": table(by_content),
            "per_style": table(by_style),
        })
    }

    /// Total frames.
    pub fn frames(&self) -> usize {
        self.features.len() / self.dim.max(1)
    }

    /// Writes `features.npy` (float32, frames x dim), `lengths.npy`, `offsets.npy`, `class_ids.npy`
    /// (int64, one per sequence), `mean.npy`, `std.npy` (float32, dim), `style_ids.npy`,
    /// `held_out.npy` (int64, one per sequence, 1 = held out) and `meta.json` (fps, codec
    /// version, feature names, classes (contents) and styles with their null ids, sequences, a
    /// summary, the content hash) into `dir`, each file atomically, and the skeleton tables with
    /// their FK check ([`skeleton`]). Returns the content hash:
    /// SHA-256 of the codec version, each array's name and bytes, the class names and then the
    /// style names (each followed by a NUL byte, the styles after the bytes `styles\0`).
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
            (
                "style_ids.npy",
                npy_bytes(
                    "<i8",
                    &[n],
                    &le_i64(self.sequences.iter().map(|s| s.style_id)),
                ),
            ),
            (
                "held_out.npy",
                npy_bytes(
                    "<i8",
                    &[n],
                    &le_i64(self.sequences.iter().map(|s| usize::from(s.held_out))),
                ),
            ),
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
        hasher.update(b"styles\0");
        for c in &self.styles {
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
            "styles": self.styles,
            "null_style_id": self.styles.len(),
            "split": "by take: within every (set, content, style) group, in file-name order, the last take of a group of at least two and every tenth take are held out; DeepMimic clips all train; mirrored copies follow their take",
            "summary": self.summary(),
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
        skeleton::write_skeleton(dir, h, self)?;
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
