//! The viewer's panels, one file each, each drawn by its own `*_ui` function on the state it
//! shows and changes.
//!
//! - [`settings`]: the sampling settings, run controls and status; a motion without diffusion;
//! - [`metrics`]: the physics metrics of both views and the plots;
//! - [`compare`]: the pinned run beside the current one, figure by figure;
//! - [`strip`]: the step strip (show a step, toggle its projection, presets);
//! - [`timeline`]: playback, camera, screenshot and export;
//! - [`view3d`]: one 3D view (its camera controls and its paint callback);
//! - [`look`]: how the views draw the body (mannequin, simulated bodies, both), camera angles,
//!   the output folder;
//! - [`message`]: the outcome of what the user last asked for, in the bottom bar;
//! - [`help`]: keys and ideas.

pub mod compare;
pub mod help;
pub mod look;
pub mod message;
pub mod metrics;
pub mod settings;
pub mod strip;
pub mod timeline;
pub mod view3d;
