//! Reading a motion from any supported file and writing it, chosen by extension.

use std::path::Path;

use super::bvh_source::SourceMotion;
use super::deepmimic::{DeepMimicClip, read_deepmimic};
use super::limited::{MAX_MOTION_FILE_BYTES, read_text_limited};
use super::{bvh, gltf};
use crate::error::{Result, SimError};
use crate::humanoid::Humanoid;
use crate::motion::{Motion, MotionMeta};
use crate::retarget::{RetargetOptions, RetargetReport, retarget};

/// The frame rate every motion is brought to on import.
pub const PROJECT_FPS: f32 = 30.0;

/// A motion read from a file, with the DeepMimic keyframes where that is what it was.
#[derive(Debug, Clone)]
pub struct LoadedMotion {
    /// The motion (DeepMimic clips resampled to [`PROJECT_FPS`]).
    pub motion: Motion,
    /// The source keyframes of a DeepMimic clip.
    pub deepmimic: Option<DeepMimicClip>,
    /// How a BVH of another skeleton was retargeted onto the humanoid.
    pub retarget: Option<RetargetReport>,
}

/// Whether BVH text is of the humanoid's own skeleton (as [`bvh::motion_to_bvh`] writes it): its
/// `ROOT` carries the humanoid root's name.
fn is_own_bvh(text: &str, h: &Humanoid) -> bool {
    let mut t = text.split_whitespace();
    t.next() == Some("HIERARCHY")
        && t.next() == Some("ROOT")
        && t.next() == h.joints().first().map(|j| j.name.as_str())
}

/// The BVH text of another skeleton, read from `path`, parsed and retargeted onto `h` with `opt`;
/// errors name `path`.
pub(crate) fn retarget_bvh(
    path: &Path,
    text: String,
    h: &Humanoid,
    opt: &RetargetOptions,
) -> Result<(Motion, RetargetReport)> {
    let src = SourceMotion::parse(&text).map_err(|m| SimError::format(path, m))?;
    drop(text);
    retarget(&src, h, opt).map_err(|m| SimError::format(path, m))
}

/// Reads a motion as [`read_motion`] does, a BVH of another skeleton retargeted onto the humanoid
/// with `opt` (skeleton map, units, up axis; [`crate::retarget`]).
pub fn read_motion_with(path: &Path, h: &Humanoid, opt: &RetargetOptions) -> Result<LoadedMotion> {
    let is_bvh = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("bvh"));
    if !is_bvh {
        return read_motion(path, h);
    }
    let text = read_text_limited(path, MAX_MOTION_FILE_BYTES)?;
    let explicit = opt.map.is_some() || opt.units.is_some() || opt.up.is_some();
    let (mut motion, report) = if is_own_bvh(&text, h) && !explicit {
        (
            bvh::motion_from_bvh(&text, h).map_err(|m| SimError::format(path, m))?,
            None,
        )
    } else {
        let (m, r) = retarget_bvh(path, text, h, opt)?;
        (m, Some(r))
    };
    motion.meta.name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
    motion.meta.source = Some(path.display().to_string());
    Ok(LoadedMotion {
        motion,
        deepmimic: None,
        retarget: report,
    })
}

/// Reads `.json` (the project's format), `.txt` (DeepMimic, resampled to 30 fps by slerp) or
/// `.bvh` (this humanoid's skeleton, as [`bvh::motion_to_bvh`] writes it, or any other skeleton,
/// retargeted with the detected map, units and up axis: [`read_motion_with`]). Files over
/// [`MAX_MOTION_FILE_BYTES`] are refused unread; what is read is checked by [`Motion::validate`]
/// (frame rate, length, finite unit values).
pub fn read_motion(path: &Path, h: &Humanoid) -> Result<LoadedMotion> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
    match ext.as_deref() {
        Some("json") => {
            let text = read_text_limited(path, MAX_MOTION_FILE_BYTES)?;
            let motion = Motion::from_json(&text, h).map_err(|m| SimError::format(path, m))?;
            Ok(LoadedMotion {
                motion,
                deepmimic: None,
                retarget: None,
            })
        }
        Some("txt") => {
            let clip = read_deepmimic(path, h)?;
            let meta = MotionMeta {
                name,
                class: None,
                source: Some(path.display().to_string()),
                contacts: None,
            };
            let motion = clip.to_motion(PROJECT_FPS, meta);
            motion
                .validate(h)
                .map_err(|e| SimError::format(path, e.to_string()))?;
            Ok(LoadedMotion {
                motion,
                deepmimic: Some(clip),
                retarget: None,
            })
        }
        Some("bvh") => read_motion_with(path, h, &RetargetOptions::default()),
        _ => Err(SimError::format(
            path,
            "unknown motion file type (expected .json, .bvh or DeepMimic .txt)",
        )),
    }
}

/// The formats a motion can be written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    /// The project's JSON.
    Json,
    /// glTF 2.0 binary with the motion as an animation.
    Glb,
    /// BVH.
    Bvh,
}

/// The output format of `path`, by extension (.json, .glb, .bvh).
pub fn output_format(path: &Path) -> Result<OutputFormat> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("json") => Ok(OutputFormat::Json),
        Some("glb") => Ok(OutputFormat::Glb),
        Some("bvh") => Ok(OutputFormat::Bvh),
        _ => Err(SimError::format(
            path,
            "unknown output format (expected .json, .glb or .bvh)",
        )),
    }
}

/// Writes `motion` to `path` in the format its extension names, atomically. A `.glb` also holds
/// the `beside` motions as further characters (see [`gltf::motions_to_glb`]); the other
/// formats hold `motion` alone.
pub fn write_motion(
    h: &Humanoid,
    path: &Path,
    name: &str,
    motion: &Motion,
    beside: &[(&str, &Motion)],
) -> Result<()> {
    match output_format(path)? {
        OutputFormat::Json => motion.save_json(h, path),
        OutputFormat::Bvh => bvh::save_bvh(h, motion, path),
        OutputFormat::Glb => {
            let mut all = vec![(name, motion)];
            all.extend_from_slice(beside);
            gltf::save_glb(h, &all, 1.0, path)
        }
    }
}
