//! What a projection did: the report, the forces per frame, the residual's share.

use glam::Vec3;
use serde::Serialize;

use super::super::character::GroundForce;
use super::super::gravity::GRAVITY;
use crate::humanoid::Humanoid;

/// What a projection did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ProjectionReport {
    /// Per frame: mean distance between simulated and reference joint positions (mm).
    pub tracking_error_mm: Vec<f32>,
    /// Mean of `tracking_error_mm`.
    pub mean_tracking_error_mm: f32,
    /// Mean residual force applied, as a fraction of `m g` (measured after each physics step).
    pub residual_force_mean: f32,
    /// Largest residual force (fraction of `m g`).
    pub residual_force_max: f32,
    /// Largest upward residual force (fraction of `m g`); always below 0.9.
    pub residual_up_max: f32,
    /// Mean residual torque (N m).
    pub residual_torque_mean: f32,
    /// Largest residual torque (N m).
    pub residual_torque_max: f32,
    /// Physics steps taken while no body touched the ground (in flight).
    pub flight_steps: usize,
    /// Largest residual force in flight (fraction of `m g`); at most the flight budget
    /// ([`super::ProjectionConfig::flight_fraction`]).
    pub residual_flight_max: f32,
    /// Impulse of the ground's contacts on the body over the motion, `sum |F_ground| dt` (N s).
    pub ground_impulse: f32,
    /// Impulse of the residual force over the motion, `sum |F_residual| dt` (N s).
    pub residual_impulse: f32,
    /// Angular impulse of the residual torque over the motion, `sum |T_residual| dt` (N m s).
    pub residual_torque_impulse: f32,
    /// The residual's share of what carried and turned the body, its moment counted
    /// ([`wrench_share`]).
    pub residual_share: f32,
    /// The residual force's share alone, `sum |F_r| dt / sum (|F_r| + |F_ground|) dt`.
    pub residual_force_share: f32,
    /// Per frame: mean residual force over its physics steps (fraction of `m g`).
    pub residual_mg: Vec<f32>,
    /// Per frame: number of the character's colliders touching the ground.
    pub contacts: Vec<u16>,
    /// Per frame: the residual and the ground's forces (means over its physics steps), for
    /// drawing; the first frame (the grounded start, no step yet) has none.
    #[serde(skip)]
    pub forces: Vec<FrameForces>,
    /// Frames at which the character was reset.
    pub reset_frames: Vec<usize>,
    /// Number of resets.
    pub resets: usize,
    /// Physics steps taken.
    pub physics_steps: usize,
    /// Segments the motion was simulated in (see [`ProjectionConfig::segments`]).
    pub segments: usize,
}

/// The forces on the body over one output frame: means over its physics steps.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameForces {
    /// Residual force on the pelvis, `F_r = (1/S) sum_s F_r,s` (N, world).
    pub residual: Vec3,
    /// Residual torque on the pelvis, mean over the steps (N m, world).
    pub residual_torque: Vec3,
    /// Where the residual acts: the pelvis's centre of mass at the end of the frame (world, m).
    pub residual_at: Vec3,
    /// The ground's force on each body touching it: the mean force `(1/S) sum_s F_s` and the
    /// centre of pressure `sum_s N_s c_s / sum_s N_s` weighted by the normal force `N_s`.
    pub ground: Vec<GroundForce>,
}

impl FrameForces {
    /// The ground's whole force on the body, `sum_b F_b` over the bodies touching it (N).
    pub fn ground_force(&self) -> Vec3 {
        self.ground.iter().map(|g| g.force).sum()
    }
}

impl ProjectionReport {
    /// Sets both shares from the residual's `force` and `torque` impulses and the `ground`'s
    /// (N s, N m s, N s): [`wrench_share`] and the force's share alone, [`share_of`].
    pub(super) fn set_shares(&mut self, force: f64, torque: f64, ground: f64) {
        self.residual_share = wrench_share(force, torque, ground);
        self.residual_force_share = share_of(force, ground);
    }

    /// The forces at `frame`, the last frame's past the end; `None` without any.
    pub fn forces_at(&self, frame: usize) -> Option<&FrameForces> {
        self.forces
            .get(frame.min(self.forces.len().checked_sub(1)?))
    }
}

/// The humanoid's weight `m g` (N), the unit of the residual's budget and of the report's `mg`.
pub fn weight(h: &Humanoid) -> f32 {
    h.total_mass() * GRAVITY
}

/// Sums one frame's forces over its physics steps (see [`FrameForces`]).
#[derive(Debug, Default)]
pub(super) struct FrameForceSum {
    residual: Vec3,
    torque: Vec3,
    steps: usize,
    /// Per joint: (joint, force sum, normal-weighted centre-of-pressure sum, normal sum, last cop).
    ground: Vec<(usize, Vec3, Vec3, f32, Vec3)>,
}

impl FrameForceSum {
    pub(super) fn add(&mut self, residual: Vec3, torque: Vec3, ground: &[GroundForce]) {
        self.residual += residual;
        self.torque += torque;
        self.steps += 1;
        for g in ground {
            let w = g.force.y.max(0.0);
            match self.ground.iter_mut().find(|e| e.0 == g.joint) {
                Some(e) => {
                    e.1 += g.force;
                    e.2 += g.cop * w;
                    e.3 += w;
                    e.4 = g.cop;
                }
                None => self.ground.push((g.joint, g.force, g.cop * w, w, g.cop)),
            }
        }
    }

    pub(super) fn mean(self, at: Vec3) -> FrameForces {
        let n = self.steps.max(1) as f32;
        FrameForces {
            residual: self.residual / n,
            residual_torque: self.torque / n,
            residual_at: at,
            ground: self
                .ground
                .into_iter()
                .map(|(joint, f, c, w, last)| GroundForce {
                    joint,
                    force: f / n,
                    cop: if w > 0.0 { c / w } else { last },
                })
                .collect(),
        }
    }
}

/// The lever `l` (m) by which the residual's share counts its moment: a torque `T` counts as a
/// force `|T| / l` (the `m g m` of the reports is a force of `m g` at this lever).
pub const SHARE_LEVER: f64 = 1.0;

/// The residual's share of what carried and turned the body,
///
/// `s = R / (R + G)`,  `R = sum (|F_r| + |T_r| / l) dt`,  `G = sum |F_ground| dt`,
///
/// from the residual's `force` impulse (N s), its `torque`'s angular impulse (N m s) and the
/// ground's `ground` impulse (N s), `l` = [`SHARE_LEVER`]. The ground's moment is its force's
/// lever, counted in its force; the residual's torque is help no ground gives, so it counts
/// beside its force.
pub fn wrench_share(force: f64, torque: f64, ground: f64) -> f32 {
    share_of(force + torque / SHARE_LEVER, ground)
}

/// `residual / (residual + ground)`, 0 when both are 0.
pub fn share_of(residual: f64, ground: f64) -> f32 {
    if residual + ground > 0.0 {
        (residual / (residual + ground)) as f32
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A torque counts as a force at the share's lever: 2 N m s of angular impulse and 1 N s of
    /// force against 7 N s of ground is 3 of 10; without the torque, 1 of 8; nothing, 0.
    #[test]
    fn the_share_counts_the_moment_at_its_lever() {
        let counted = wrench_share(1.0, 2.0 * SHARE_LEVER, 7.0);
        assert!((counted - 0.3).abs() < 1e-6, "{counted}");
        assert!((wrench_share(1.0, 0.0, 7.0) - share_of(1.0, 7.0)).abs() < 1e-7);
        assert!((share_of(1.0, 7.0) - 0.125).abs() < 1e-7);
        assert_eq!(wrench_share(0.0, 0.0, 0.0), 0.0);
    }
}
