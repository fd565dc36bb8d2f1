//! Finding and loading what the program needs at run time: `assets/` (the humanoid, the clips).

use std::path::{Path, PathBuf};

use sim::Humanoid;
use sim::dataset::Catalogue;

/// Why the assets could not be had.
#[derive(Debug, thiserror::Error)]
pub enum AssetError {
    /// No directory with `humanoid.glb` was found.
    #[error(
        "cannot find the assets directory (looked in {0}); set PHYSDIFF_ASSETS to the folder that holds humanoid.glb"
    )]
    NotFound(String),
    /// A file in it failed to load.
    #[error(transparent)]
    Sim(#[from] sim::SimError),
}

/// The environment variable that names the assets directory.
pub const ASSETS_ENV: &str = "PHYSDIFF_ASSETS";

/// The assets directory: `$PHYSDIFF_ASSETS`, else `assets/` beside the executable or up to three
/// levels above it (a cargo `target/<profile>/` build), else the source tree's `assets/`.
pub fn assets_dir() -> Result<PathBuf, AssetError> {
    let mut tried = Vec::new();
    let mut candidates = Vec::new();
    if let Some(dir) = std::env::var_os(ASSETS_ENV) {
        candidates.push(PathBuf::from(dir));
    }
    if let Ok(exe) = std::env::current_exe() {
        let mut dir = exe.parent().map(Path::to_path_buf);
        for _ in 0..4 {
            let Some(d) = dir else { break };
            candidates.push(d.join("assets"));
            dir = d.parent().map(Path::to_path_buf);
        }
    }
    candidates.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("assets"));
    for c in candidates {
        if c.join("humanoid.glb").is_file() {
            return Ok(c);
        }
        tried.push(c.display().to_string());
    }
    Err(AssetError::NotFound(tried.join(", ")))
}

/// The loaded run-time assets.
#[derive(Debug, Clone)]
pub struct Assets {
    /// The directory they came from.
    pub dir: PathBuf,
    /// The character.
    pub humanoid: Humanoid,
}

impl Assets {
    /// Finds the assets directory and loads the humanoid.
    pub fn load() -> Result<Assets, AssetError> {
        Self::load_from(assets_dir()?)
    }

    /// The assets of the folder `dir` (its character loaded).
    pub fn load_from(dir: PathBuf) -> Result<Assets, AssetError> {
        let humanoid = sim::formats::asset::load_humanoid(&dir.join("humanoid.glb"))?;
        Ok(Assets { dir, humanoid })
    }

    /// The bundled clip catalogue (`clips/clips.json`).
    pub fn catalogue(&self) -> Result<Catalogue, AssetError> {
        Ok(Catalogue::load(&self.dir.join("clips").join("clips.json"))?)
    }
}
