//! What the viewer remembers between runs: the sampling session's settings (the root crate's
//! [`SessionSettings`], the same as the command line's) and how the views are looked at.

use physdiff::session::SessionSettings;

use crate::render::Camera;
use crate::render::scene::ViewBodies;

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
    /// Arrows of the projection's forces in the physics view (residual and ground).
    pub forces: bool,
    /// Screenshot size.
    pub shot_size: [u32; 2],
    /// Three views (x_t, x~, x^) instead of two (x~, x^).
    pub three_views: bool,
    /// How the kinematic and the physics views draw the body.
    pub body: ViewBodies,
    /// Where screenshots, videos and exports go (empty: the working directory).
    pub output_dir: String,
    /// Presentation mode: no side panel, everything larger, the metrics over the views.
    pub present: bool,
    /// The side panel is open (it collapses by dragging or double-clicking its edge).
    pub side_open: bool,
    /// Screenshots and videos carry a caption line (what is shown, the frame, phys-err).
    pub caption: bool,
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
            forces: true,
            shot_size: [1600, 800],
            three_views: false,
            body: ViewBodies::default(),
            output_dir: String::new(),
            present: false,
            side_open: true,
            caption: true,
        }
    }
}

pub use crate::render::offscreen::SHOT_SIDE;
/// Playback speeds the viewer accepts.
pub const SPEED: std::ops::RangeInclusive<f32> = 0.05..=8.0;

impl Settings {
    /// The folder outputs go to: [`Settings::output_dir`], or the working directory when empty.
    pub fn output_folder(&self) -> std::path::PathBuf {
        if self.output_dir.trim().is_empty() {
            std::env::current_dir().unwrap_or_default()
        } else {
            std::path::PathBuf::from(self.output_dir.trim())
        }
    }

    /// An error unless every setting is within its limits: the session's
    /// ([`SessionSettings::validate`]), a finite camera at a positive distance, a playback
    /// speed in [`SPEED`] and screenshot sides in [`SHOT_SIDE`].
    pub fn validate(&self) -> Result<(), String> {
        self.session.validate().map_err(|e| e.to_string())?;
        let c = &self.camera;
        let finite = c.target.is_finite() && c.yaw.is_finite() && c.pitch.is_finite();
        if !(finite && c.distance.is_finite() && c.distance > 0.0) {
            return Err("camera: not a finite position at a positive distance".into());
        }
        if !SPEED.contains(&self.speed) {
            return Err(format!(
                "speed {} is outside {}-{}",
                self.speed,
                SPEED.start(),
                SPEED.end()
            ));
        }
        if !self.shot_size.iter().all(|s| SHOT_SIDE.contains(s)) {
            return Err(format!(
                "screenshot size {}x{} is outside {}-{} pixels a side",
                self.shot_size[0],
                self.shot_size[1],
                SHOT_SIDE.start(),
                SHOT_SIDE.end()
            ));
        }
        Ok(())
    }
}

/// The viewer's persisted settings from eframe's stored text (RON), checked
/// ([`Settings::validate`]); an error names why (a file from a newer viewer, or a damaged one).
pub fn read_viewer_settings(text: &str) -> Result<Settings, String> {
    let s: Settings = ron::from_str(text).map_err(|e| format!("not readable: {e}"))?;
    s.validate()?;
    Ok(s)
}

/// The settings stored as `text` (none on a first run), or the defaults with a notice saying why
/// the stored ones were not used.
pub fn settings_or_default(text: Option<&str>) -> (Settings, Option<String>) {
    match text.map(read_viewer_settings) {
        None => (Settings::default(), None),
        Some(Ok(s)) => (s, None),
        Some(Err(e)) => {
            let e: String = e.chars().take(200).collect();
            (
                Settings::default(),
                Some(format!(
                    "saved settings not used (from a newer viewer, or damaged: {e}); defaults instead"
                )),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// eframe stores the settings as RON and silently falls back to the defaults when they do not
    /// read back: they must round-trip.
    #[test]
    fn settings_round_trip_through_ron() {
        let mut s = Settings::default();
        s.session.seed = 7;
        s.session.schedule = "start2end2".parse().unwrap();
        s.session.sampling.steps = 20;
        s.session.projection.foot_planting = false;
        s.follow = false;
        let text = ron::ser::to_string(&s).unwrap();
        let back: Settings = ron::from_str(&text).unwrap();
        assert_eq!(back, s, "{text}");
    }

    /// What an older viewer stored (the session's fields flat, `budget` for the residual
    /// budget) still reads: the view settings are kept and the session falls back to its
    /// defaults (its old flat fields are ignored).
    #[test]
    fn settings_of_the_flat_layout_still_read() {
        let old = "(action:\"run\",seed:3,frames:90,steps:50,guidance:2.5,eta:0.0,budget:1.0,schedule:\"end4space1\",camera:(target:(2.5,0.8,0.2),yaw:0.9,pitch:0.25,distance:3.6),follow:false,speed:1.0,looping:true,ghost:true,shot_size:(1600,800))";
        let s: Settings = ron::from_str(old).unwrap();
        assert!(!s.follow);
        assert_eq!(s.camera.target, glam::Vec3::new(2.5, 0.8, 0.2));
        assert_eq!(s.session, SessionSettings::default());
    }
}
