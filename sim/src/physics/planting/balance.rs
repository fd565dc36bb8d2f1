//! Balance by stepping: the capture-point error that moves the swing feet's landing places.

use glam::Vec3;

/// The horizontal capture-point error of a body against its target, as the swing foot sees it
/// (the input of [`FootPlanter::plant_balanced`]): `e = (v - v*) / omega_0`, `omega_0 = sqrt(g /
/// z)`, with `v` the body's pelvis velocity, `v*` its target's and `z` the pelvis height above
/// the ground (`y = 0`; at least 0.1 m). The capture point of the linear inverted pendulum is `x +
/// v / omega_0` (Pratt et al. 2006, "Capture point"); its position part `x - x*` is left out
/// because the PD targets place the foot relative to the simulated pelvis already (a body 5 cm
/// ahead of its target lands its foot 5 cm ahead), so that only the velocity's part moves the
/// landing place. Not finite (a blown-up body): zero.
pub fn capture_error(velocity: Vec3, target_velocity: Vec3, height: f32, gravity: f32) -> Vec3 {
    let omega = (gravity / height.max(0.1)).sqrt();
    let e = (velocity - target_velocity) / omega;
    let e = Vec3::new(e.x, 0.0, e.z);
    if e.is_finite() { e } else { Vec3::ZERO }
}
