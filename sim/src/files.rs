//! Reading a motion from any supported file, chosen by extension.

use std::path::Path;

use crate::deepmimic::{DeepMimicClip, read_deepmimic};
use crate::error::{Result, SimError};
use crate::humanoid::Humanoid;
use crate::motion::{Motion, MotionMeta};

/// The frame rate every motion is brought to on import.
pub const PROJECT_FPS: f32 = 30.0;

/// A motion read from a file, with the DeepMimic keyframes where that is what it was.
#[derive(Debug, Clone)]
pub struct LoadedMotion {
    /// The motion (DeepMimic clips resampled to [`PROJECT_FPS`]).
    pub motion: Motion,
    /// The source keyframes of a DeepMimic clip.
    pub deepmimic: Option<DeepMimicClip>,
}

/// Reads `.json` (the project's format) or `.txt` (DeepMimic, resampled to 30 fps by slerp).
pub fn read_motion(path: &Path, h: &Humanoid) -> Result<LoadedMotion> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
    match ext.as_deref() {
        Some("json") => {
            let text = std::fs::read_to_string(path).map_err(|e| SimError::io(path, e))?;
            let motion = Motion::from_json(&text, h).map_err(|m| SimError::format(path, m))?;
            Ok(LoadedMotion {
                motion,
                deepmimic: None,
            })
        }
        Some("txt") => {
            let clip = read_deepmimic(path, h)?;
            let meta = MotionMeta {
                name,
                class: None,
                source: Some(path.display().to_string()),
            };
            Ok(LoadedMotion {
                motion: clip.to_motion(PROJECT_FPS, meta),
                deepmimic: Some(clip),
            })
        }
        _ => Err(SimError::format(
            path,
            "unknown motion file type (expected .json or DeepMimic .txt)",
        )),
    }
}
