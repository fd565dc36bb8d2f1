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

    /// What the viewer of d084f6b stored (the session's fields flat, `budget` for the residual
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
