//! The root tracker: the wrench it wants on the pelvis and the clipped residual that applies
//! what the legs do not carry.

use glam::{Quat, Vec3};
use rapier3d::prelude::*;

use super::SimCharacter;
use super::velocity::{clip_norm, rotation_error};

/// Where a policy wants the root: the pelvis centre of mass, rotation and their velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootTarget {
    /// Pelvis centre of mass (world, m).
    pub com: Vec3,
    /// Pelvis rotation (world).
    pub rot: Quat,
    /// Velocity of the centre of mass (m/s).
    pub lin_vel: Vec3,
    /// Angular velocity (rad/s).
    pub ang_vel: Vec3,
}

/// Gains of the root tracker (the wrench it wants on the pelvis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootGains {
    /// Horizontal stiffness (N/m).
    pub kp_linear: f32,
    /// Horizontal damping (N s/m).
    pub kd_linear: f32,
    /// Vertical stiffness (N/m).
    pub kp_vertical: f32,
    /// Vertical damping (N s/m).
    pub kd_vertical: f32,
    /// Rotational stiffness (N m/rad).
    pub kp_angular: f32,
    /// Rotational damping (N m s/rad).
    pub kd_angular: f32,
}

/// Limits of the root's residual actuator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootLimits {
    /// Horizontal force (N).
    pub horizontal: f32,
    /// Upward force (N).
    pub up: f32,
    /// Downward force (N).
    pub down: f32,
    /// Torque (N m).
    pub torque: f32,
    /// The whole force, horizontal and vertical together (N).
    pub total: f32,
}

impl RootLimits {
    /// These limits with every force limit at most `cap` (N); the torque's kept.
    pub fn with_force_cap(&self, cap: f32) -> Self {
        let cap = cap.max(0.0);
        Self {
            horizontal: self.horizontal.min(cap),
            up: self.up.min(cap),
            down: self.down.min(cap),
            torque: self.torque,
            total: self.total.min(cap),
        }
    }

    /// Every limit times `k` (clamped to 0..1).
    pub fn scaled(&self, k: f32) -> Self {
        let k = if k.is_finite() {
            k.clamp(0.0, 1.0)
        } else {
            1.0
        };
        Self {
            horizontal: self.horizontal * k,
            up: self.up * k,
            down: self.down * k,
            torque: self.torque * k,
            total: self.total * k,
        }
    }
}

impl SimCharacter {
    /// The wrench the root tracker wants on the pelvis (world frame, about its centre of mass),
    /// as a stable PD controller (Tan et al. 2011) over the free root's six coordinates: with
    /// `e` the position and rotation error (`log(q_ref q^-1)`), `u = v_ref - v` the velocity error
    /// and `A` the root block of the inverse augmented mass matrix (how a wrench changes the
    /// root's velocity within a step `dt`), it solves
    ///
    /// `(I + dt (dt K_p + K_d) A) F = K_p e + (dt K_p + K_d) u`,
    ///
    /// the wrench that a spring-damper evaluated at the end of the step would give (what
    /// implicit springs apply), so that stiff gains stay stable although the wrench is applied
    /// as an explicit force, and the residual part of it can be clipped exactly. Without a mass
    /// matrix yet (the first step) it is the explicit `K_p e + K_d u`. This is the wrench of
    /// PhysDiff's residual force control (RFC) before anything carries it: the stance legs
    /// ([`crate::physics::stance`]) take what the ground can give, the residual the rest.
    pub(crate) fn root_wrench_wanted(
        &self,
        target: &RootTarget,
        gains: &RootGains,
        dt: f32,
    ) -> (Vec3, Vec3) {
        use rapier3d::na;
        let (v, w) = self.root_velocity();
        let e = target.com - self.root_com();
        let u = target.lin_vel - v;
        let er = rotation_error(target.rot, self.pose_root_rot());
        let ur = target.ang_vel - w;
        let kp = [
            gains.kp_linear,
            gains.kp_vertical,
            gains.kp_linear,
            gains.kp_angular,
            gains.kp_angular,
            gains.kp_angular,
        ];
        let kd = [
            gains.kd_linear,
            gains.kd_vertical,
            gains.kd_linear,
            gains.kd_angular,
            gains.kd_angular,
            gains.kd_angular,
        ];
        let err = [e.x, e.y, e.z, er.x, er.y, er.z];
        let vel = [u.x, u.y, u.z, ur.x, ur.y, ur.z];
        let rhs =
            na::DVector::<f32>::from_fn(6, |i, _| kp[i] * err[i] + (dt * kp[i] + kd[i]) * vel[i]);
        let explicit = || {
            let f: Vec<f32> = (0..6).map(|i| kp[i] * err[i] + kd[i] * vel[i]).collect();
            (Vec3::new(f[0], f[1], f[2]), Vec3::new(f[3], f[4], f[5]))
        };
        let finite = |(f, t): (Vec3, Vec3)| {
            if f.is_finite() && t.is_finite() {
                (f, t)
            } else {
                (Vec3::ZERO, Vec3::ZERO)
            }
        };
        let Some(mb) = self.multibody() else {
            return finite(explicit());
        };
        // The root's block of `M^{-1}` (its first 6 coordinates): all the tracker needs, and
        // along the kinematic tree only the leading block of the factors is read.
        let n = mb.ndofs();
        let block = (n >= 6 && mb.inv_augmented_mass().dim() == n)
            .then(|| mb.inv_augmented_mass().leading_inverse_block(6))
            .flatten();
        let Some(a) = block.filter(|a| a.iter().all(|x| x.is_finite())) else {
            return finite(explicit());
        };
        let mut lhs = na::DMatrix::<f32>::identity(6, 6);
        for r in 0..6 {
            let g = dt * (dt * kp[r] + kd[r]);
            for c in 0..6 {
                lhs[(r, c)] += g * a[(r, c)];
            }
        }
        match lhs.lu().solve(&rhs) {
            Some(f) if f.iter().all(|x| x.is_finite()) => {
                (Vec3::new(f[0], f[1], f[2]), Vec3::new(f[3], f[4], f[5]))
            }
            _ => finite(explicit()),
        }
    }

    /// Applies the residual wrench on the root for the next step, clipped hard to `limits`: the
    /// horizontal force by its norm to `limits.horizontal`, the vertical force to
    /// `[-limits.down, limits.up]`, then the whole force by its norm to `limits.total`, the
    /// torque by its norm to `limits.torque`. The wrench is an
    /// explicit force, held over the step, so what is applied is exactly what this returns
    /// (the budget is a bound by construction; [`SimCharacter::applied_root_residual`]).
    pub(crate) fn apply_residual(&mut self, force: Vec3, torque: Vec3, limits: &RootLimits) {
        let h = clip_norm(Vec3::new(force.x, 0.0, force.z), limits.horizontal);
        let fy = if force.y.is_finite() {
            force.y.clamp(-limits.down, limits.up)
        } else {
            0.0
        };
        let f = clip_norm(Vec3::new(h.x, fy, h.z), limits.total);
        let t = clip_norm(torque, limits.torque);
        if let Some(rb) = self.world.bodies.get_mut(self.bodies[0]) {
            rb.add_force(f, true);
            rb.add_torque(t, true);
        }
    }

    /// The residual force and torque (world frame) applied on the root in the last step, read
    /// back from the forces rapier holds on the pelvis body: all of its force (joint torques add
    /// none), and its torque less the stance hips' torques on it.
    pub(crate) fn applied_root_residual(&self) -> (Vec3, Vec3) {
        self.world
            .bodies
            .get(self.bodies[0])
            .map_or((Vec3::ZERO, Vec3::ZERO), |rb| {
                (rb.user_force(), rb.user_torque() - self.legs_on_root)
            })
    }
}
