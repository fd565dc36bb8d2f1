//! File formats: reading a motion from any supported file and writing it, chosen by extension,
//! and every format on its own.
//!
//! - [`json`]: the project's own motion file (`physdiff-motion`);
//! - [`deepmimic`]: DeepMimic's `.txt` clips (input);
//! - [`bvh`]: BVH, written and read back;
//! - [`bvh_source`]: BVH of any skeleton (input to [`crate::retarget`]);
//! - [`gltf`]: glTF 2.0 (`.glb`) with the motion as an animation (export);
//! - [`asset`]: the humanoid asset (`assets/humanoid.glb`), on the small [`glb`] writer;
//! - [`urdf`]: the URDF importer behind the asset.
//!
//! Every writer goes through [`write_atomic`]: a failure never leaves a half-written file.

mod atomic;
mod files;
mod limited;

pub mod asset;
pub mod bvh;
pub mod bvh_source;
pub mod deepmimic;
pub(crate) mod glb;
pub mod gltf;
pub mod json;
mod skin;
pub mod urdf;

pub use atomic::write_atomic;
pub(crate) use files::retarget_bvh;
pub use files::{
    LoadedMotion, OutputFormat, PROJECT_FPS, output_format, read_motion, read_motion_with,
    write_motion,
};
pub use limited::{MAX_MOTION_FILE_BYTES, read_limited, read_text_limited};
pub use skin::MANNEQUIN_RGBA;
