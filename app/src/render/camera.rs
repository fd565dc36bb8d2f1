//! The orbit camera every view looks through, and where a camera that frames bodies aims.

use glam::{Mat4, Vec3};
use sim::motion::Pose;

/// The vertical field of view (rad, 45 degrees).
pub const FOV_Y: f32 = std::f32::consts::FRAC_PI_4;

/// The height the camera looks at (m).
pub const TARGET_HEIGHT: f32 = 0.8;

/// The mean of `roots`, horizontally, at [`TARGET_HEIGHT`]
/// (`(mean_i x_i, TARGET_HEIGHT, mean_i z_i)`); `None` without roots or with a non-finite one.
pub fn root_target(roots: &[Vec3]) -> Option<Vec3> {
    if roots.is_empty() {
        return None;
    }
    let mean = roots.iter().copied().sum::<Vec3>() / roots.len() as f32;
    mean.is_finite()
        .then(|| Vec3::new(mean.x, TARGET_HEIGHT, mean.z))
}

/// An orbit camera around a target point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Camera {
    /// What it looks at (m).
    pub target: Vec3,
    /// Angle about +Y (rad).
    pub yaw: f32,
    /// Angle above the horizon (rad).
    pub pitch: f32,
    /// Distance from the target (m).
    pub distance: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            target: Vec3::new(0.0, TARGET_HEIGHT, 0.0),
            yaw: 0.9,
            pitch: 0.25,
            distance: 3.6,
        }
    }
}

impl Camera {
    /// The default camera aimed at the mean of the roots of `poses` ([`root_target`]:
    /// views sharing the camera keep every body in sight when one lags behind another) and drawn
    /// back by the roots' horizontal spread: `distance = 3.6 + 2 max_i |(x_i, z_i) - mean|` (m),
    /// for pictures that nobody can zoom (screenshots, videos).
    pub fn framing<'a>(poses: impl IntoIterator<Item = &'a Pose>) -> Self {
        let base = Self::default();
        let roots: Vec<Vec3> = poses.into_iter().map(|p| p.root_pos).collect();
        let Some(target) = root_target(&roots) else {
            return base;
        };
        let spread = roots
            .iter()
            .map(|r| Vec3::new(r.x - target.x, 0.0, r.z - target.z).length())
            .fold(0.0, f32::max);
        Self {
            target,
            distance: base.distance + 2.0 * spread.min(50.0),
            ..base
        }
    }

    /// Where the camera is.
    pub fn eye(&self) -> Vec3 {
        let dir = Vec3::new(
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
            self.pitch.cos() * self.yaw.cos(),
        );
        self.target + dir * self.distance
    }

    /// `clip_from_world = perspective(FOV_Y, aspect) * look_at(eye, target, +Y)`.
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        glam::camera::rh::proj::directx::perspective(FOV_Y, aspect.max(0.1), 0.05, 200.0)
            * glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Y)
    }
}

#[cfg(test)]
mod tests {
    use glam::{Quat, Vec3};
    use sim::motion::Pose;

    use super::Camera;

    fn at(x: f32, z: f32) -> Pose {
        Pose {
            root_pos: Vec3::new(x, 0.9, z),
            root_rot: Quat::IDENTITY,
            joints: Vec::new(),
        }
    }

    #[test]
    fn a_shared_camera_frames_both_bodies() {
        let (a, b) = (at(0.0, 0.0), at(1.0, 0.0));
        let c = Camera::framing([&a, &b]);
        assert_eq!(c.target, Vec3::new(0.5, 0.8, 0.0));
        let base = Camera::default();
        assert!((c.distance - (base.distance + 1.0)).abs() < 1e-6);
        assert_eq!((c.yaw, c.pitch), (base.yaw, base.pitch));
        // One body: the old camera on its root.
        let one = Camera::framing([&a]);
        assert_eq!(one.target, Vec3::new(0.0, 0.8, 0.0));
        assert_eq!(one.distance, base.distance);
        // None, or a non-finite root: the default camera, never NaN.
        assert_eq!(Camera::framing(std::iter::empty::<&Pose>()), base);
        let nan = at(f32::NAN, 0.0);
        assert_eq!(Camera::framing([&a, &nan]), base);
        assert_eq!(super::super::framing::target(&[&nan]), None);
    }
}
