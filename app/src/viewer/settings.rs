//! What the viewer remembers between runs: the sampling session's settings (the root crate's
//! [`SessionSettings`], the same as the command line's) and how the views are looked at.

use physdiff::session::SessionSettings;

use crate::render::Camera;

/// Settings that persist between runs (eframe's storage, key [`SETTINGS_KEY`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Action, seed, schedule, sampler and projection.
    pub session: SessionSettings,
    /// Camera.
    pub camera: Camera,
    /// Follow the root.
    pub follow: bool,
    /// Playback speed.
    pub speed: f32,
    /// Loop playback.
    pub looping: bool,
    /// Ghost of x~ inside the physics view.
    pub ghost: bool,
    /// Screenshot size.
    pub shot_size: [u32; 2],
}

/// The storage key of [`Settings`].
pub const SETTINGS_KEY: &str = "physdiff-settings";

impl Default for Settings {
    fn default() -> Self {
        Self {
            session: SessionSettings::default(),
            camera: Camera::default(),
            follow: true,
            speed: 1.0,
            looping: true,
            ghost: true,
            shot_size: [1600, 800],
        }
    }
}
