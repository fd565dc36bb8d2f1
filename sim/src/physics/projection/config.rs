//! The projection's settings: the residual's budget and its limits, the root tracker's gains,
//! resets and segments.

use super::super::character::{RootGains, RootLimits, SimSettings};
use super::super::gravity::GRAVITY;
use super::super::stance::StanceSettings;
use crate::error::{Result, SimError};

/// The upward residual force never exceeds this fraction of the body's weight, whatever the
/// configuration says.
pub const MAX_VERTICAL_FRACTION: f32 = 0.9;

/// The root tracker's gains for a body of `mass` kg (the wrench it wants, which the stance legs
/// and then the residual carry, [`SimCharacter::root_wrench_wanted`]): horizontal `k_p = m w^2`,
/// `k_d = 2 m w` at `w = 20 rad/s`; vertical `k_p = m w_y^2`, `k_d = m w_y` at `w_y = 30 rad/s`;
/// rotation 6000 N m/rad and 600 N m s/rad. The stable-PD solve of `root_wrench_wanted` keeps
/// such stiff gains stable (docs/decisions.md, "Root gains").
pub(super) fn root_gains(mass: f32) -> RootGains {
    let (w, wy) = (20.0, 30.0);
    RootGains {
        kp_linear: mass * w * w,
        kd_linear: 2.0 * mass * w,
        kp_vertical: mass * wy * wy,
        kd_vertical: mass * wy,
        kp_angular: 6000.0,
        kd_angular: 600.0,
    }
}

/// The default of [`ProjectionConfig::target_lead`]: a third of a frame.
pub const DEFAULT_TARGET_LEAD: f32 = 1.0 / 3.0;

/// Settings of a projection.
#[derive(Debug, Clone, PartialEq)]
pub struct ProjectionConfig {
    /// The residual budget as a fraction of the body's weight `m g` (see the module docs).
    pub residual_budget: f32,
    /// Lever arm (m) that turns the force budget into the torque budget: 1 m, where the residual's
    /// moment stays within `b` m g m and the dynamic clips still keep their balance
    /// (docs/decisions.md, "Softer legs, a shorter torque arm").
    pub torque_arm: f32,
    /// Whether the swing legs are aimed in the world frame, their hip targets turned by the
    /// pelvis's orientation error (`aim_swing_hips`): on, so that a pelvis the stance legs
    /// tilt does not swing the foot into the ground (docs/decisions.md, "Swing hips in the world
    /// frame").
    pub world_swing_hips: bool,
    /// Whether a body coming down from a flight (no body on the ground for a few physics
    /// steps, the reference's feet coming down to land) flies its feet at the reference's
    /// height above the ground, its legs re-solved from the simulated pelvis
    /// (`reach_swing_feet`): on, so that a body that took off too low lands when its reference
    /// does, on a bent knee, instead of bouncing off a stiff leg (docs/decisions.md, "Flight
    /// feet").
    pub flight_feet: bool,
    /// Cap of the upward residual force, as a fraction of `m g` (itself capped at
    /// [`MAX_VERTICAL_FRACTION`]): 0.3, so that the upward push does not unload the planted
    /// feet beyond what friction holds (docs/decisions.md, "Upward cap").
    pub up_fraction: f32,
    /// Cap of the horizontal residual force, as a fraction of `m g` (1.0: the budget alone
    /// decides; docs/decisions.md, "Horizontal cap").
    pub horizontal_fraction: f32,
    /// Cap of the horizontal residual force while a foot stands on the ground (carries at least
    /// [`StanceSettings::min_load`] of the weight), as a fraction of `m g`, whatever the scale of
    /// [`ProjectionConfig::residual_scale`]: a body on its feet is moved by what its legs push
    /// through friction, and a residual stronger than that drags the planted feet along. 0.5 by
    /// measurement (docs/decisions.md, "Stance horizontal cap").
    pub stance_horizontal_fraction: f32,
    /// Cap of the residual force while no body touches the ground, as a fraction of `m g` (the
    /// flight budget), whatever the budget; what the residual did in flight is reported
    /// ([`crate::physics::ProjectionReport::residual_flight_max`]). 1 (no cap beyond the budget)
    /// until the tracker stops over-propelling dynamic motion: at 0.1 a run's body flies higher
    /// and falls behind (docs/decisions.md, "Flight budget").
    pub flight_fraction: f32,
    /// The share of the budget the residual may use while the character tracks well: it grows
    /// linearly from this to the whole budget as the root strays from its target (see
    /// [`ProjectionConfig::residual_scale`]). 1: the whole budget always.
    pub residual_floor: f32,
    /// Root position error (m) at which the whole budget is available.
    pub residual_ramp_distance: f32,
    /// Root orientation error (rad) at which the whole budget is available.
    pub residual_ramp_angle: f32,
    /// How much of the root tracker's wrench the stance legs carry through the ground
    /// ([`stance`]); the residual takes the rest, within the budget.
    pub stance: StanceSettings,
    /// How far ahead (a fraction of a frame) of the physics step's own time the PD and root
    /// targets are: in physics step `s` of `S` between frames `t - 1` and `t`, the policy's action
    /// for frame `t` blended from frame `t - 1`'s by `alpha = min(1, (s + 1) / S + lead)`
    /// ([`Action::blended_from`]; the first frame after a start or a reset takes frame `t`'s
    /// as it is). Targets that jump every 1/30 s unload the stance foot for one step and let it
    /// slide; 1/3 by measurement (docs/decisions.md, "Target lead").
    pub target_lead: f32,
    /// The simulated character.
    pub sim: SimSettings,
    /// Reset when the root is this far from the policy's root target horizontally (m).
    pub reset_distance: f32,
    /// The same while the character stands upright ([`ProjectionConfig::upright_fraction`]) (m):
    /// a body on its feet that lags catches up as fast as its legs carry it, rather than being
    /// put back; 2 m by measurement (docs/decisions.md, "Upright reach").
    pub upright_reset_distance: f32,
    /// The character stands upright while its head is at least this fraction of its standing
    /// height (the zero pose's head above its lowest point) above its own lowest point.
    pub upright_fraction: f32,
    /// Reset when the root orientation is this far off (rad).
    pub reset_angle: f32,
    /// Reset when the head stands this much lower above the body's lowest point than the
    /// reference's above its own (m): measured from the lowest point (the posture), not the
    /// ground, so that a floating or flying reference does not make a body on the ground "fall";
    /// 0.5, so that a crouching body whose reference stands up may still rise (docs/decisions.md,
    /// "Fall by the head").
    pub reset_head_drop: f32,
    /// The share of the reference's velocity that a reset starts with (0 to 1): `v = s v_ref`
    /// for the root's linear and angular velocity and every joint's. Where a generated motion
    /// throws the body off, its finite-difference velocity is often the impossible part; 0.5 by
    /// measurement (docs/decisions.md, "Reset velocity").
    pub reset_velocity_scale: f32,
    /// Split the motion into this many segments simulated in parallel, one thread each (1: the
    /// whole motion in one simulation, as in the paper). See [`project`]. 2 by default, for the
    /// two cores of a small laptop: as accurate as one, and faster (docs/decisions.md,
    /// "Segments").
    pub segments: usize,
    /// Frames a segment after the first starts early, to settle from its starting pose before the
    /// frames it delivers.
    pub segment_warmup: usize,
    /// Frames over which a segment's output crossfades into the next one's.
    pub segment_blend: usize,
}

impl ProjectionConfig {
    /// How far (m) the root may stray horizontally from its target before a reset, for a body
    /// whose head stands `posture` above its lowest point and `standing` when it stands in its
    /// zero pose: [`ProjectionConfig::upright_reset_distance`] while `posture >=
    /// upright_fraction * standing`, else [`ProjectionConfig::reset_distance`].
    pub(crate) fn reset_reach(&self, posture: f32, standing: f32) -> f32 {
        if posture >= self.upright_fraction * standing {
            self.upright_reset_distance
        } else {
            self.reset_distance
        }
    }

    /// The fraction of the budget the residual may use now: `f + (1 - f) min(1, max(d / d_1,
    /// a / a_1))` for a root `d` metres and `a` radians off its target, with `f` the
    /// [`ProjectionConfig::residual_floor`] and `d_1`, `a_1` the ramps. The residual is a last
    /// resort: small while the legs track, the whole budget only as the character falls away.
    pub(crate) fn residual_scale(&self, distance: f32, angle: f32) -> f32 {
        let f = self.residual_floor.clamp(0.0, 1.0);
        let s = (distance / self.residual_ramp_distance.max(1e-6))
            .max(angle / self.residual_ramp_angle.max(1e-6));
        if s.is_finite() {
            f + (1.0 - f) * s.clamp(0.0, 1.0)
        } else {
            1.0
        }
    }

    /// An error (one line) unless the budget is a non-negative number, the torque arm 0 to 100 m,
    /// the residual fractions 0 to 1, the reset distances positive, the upright fraction and the
    /// reset's velocity scale 0 to 1, the segments at least 1 and the simulation's settings valid
    /// ([`SimSettings::validate`]).
    pub fn validate(&self) -> Result<()> {
        if !(self.residual_budget.is_finite() && self.residual_budget >= 0.0) {
            return Err(SimError::Invalid(format!(
                "residual budget must be a non-negative number, got {}",
                self.residual_budget
            )));
        }
        if !(0.0..=100.0).contains(&self.torque_arm)
            || !(0.0..=1.0).contains(&self.up_fraction)
            || !(0.0..=1.0).contains(&self.horizontal_fraction)
            || !(0.0..=1.0).contains(&self.stance_horizontal_fraction)
            || !(0.0..=1.0).contains(&self.flight_fraction)
        {
            return Err(SimError::Invalid(format!(
                "the torque arm must be 0 to 100 m and the residual fractions 0 to 1, got {}, {}, {}, {} and {}",
                self.torque_arm,
                self.up_fraction,
                self.horizontal_fraction,
                self.stance_horizontal_fraction,
                self.flight_fraction
            )));
        }
        let reaches = self.reset_distance > 0.0 && self.upright_reset_distance > 0.0;
        let shares = (0.0..=1.0).contains(&self.upright_fraction)
            && (0.0..=1.0).contains(&self.reset_velocity_scale);
        if !(reaches && shares) {
            return Err(SimError::Invalid(format!(
                "the reset distances must be positive and the upright fraction and the reset's velocity scale 0 to 1, got {} m, {} m, {} and {}",
                self.reset_distance,
                self.upright_reset_distance,
                self.upright_fraction,
                self.reset_velocity_scale
            )));
        }
        let ramps = self.residual_ramp_distance > 0.0 && self.residual_ramp_angle > 0.0;
        if !((0.0..=1.0).contains(&self.residual_floor) && ramps) {
            return Err(SimError::Invalid(format!(
                "the residual floor must be 0 to 1 and its ramps positive, got {}, {} m and {} rad",
                self.residual_floor, self.residual_ramp_distance, self.residual_ramp_angle
            )));
        }
        if !(0.0..=1.0).contains(&self.target_lead) {
            return Err(SimError::Invalid(format!(
                "the target lead must be 0 to 1 frame, got {}",
                self.target_lead
            )));
        }
        if !(0.0..=10.0).contains(&self.stance.trunk_moment) {
            return Err(SimError::Invalid(format!(
                "the trunk's moment must be 0 to 10 m g m, got {}",
                self.stance.trunk_moment
            )));
        }
        if self.segments == 0 {
            return Err(SimError::Invalid(
                "segments must be at least 1 (1: one simulation of the whole motion)".into(),
            ));
        }
        self.sim.validate()
    }
}

impl Default for ProjectionConfig {
    fn default() -> Self {
        Self {
            residual_budget: 1.0,
            torque_arm: 1.0,
            world_swing_hips: true,
            flight_feet: true,
            up_fraction: 0.3,
            horizontal_fraction: 1.0,
            stance_horizontal_fraction: 0.5,
            flight_fraction: 1.0,
            residual_floor: 0.2,
            residual_ramp_distance: 0.25,
            residual_ramp_angle: 0.6,
            stance: StanceSettings::default(),
            target_lead: DEFAULT_TARGET_LEAD,
            sim: SimSettings::default(),
            reset_distance: 0.5,
            upright_reset_distance: 2.0,
            upright_fraction: 0.75,
            reset_angle: 1.2,
            reset_head_drop: 0.5,
            reset_velocity_scale: 0.5,
            segments: 2,
            segment_warmup: 10,
            segment_blend: 4,
        }
    }
}

/// The residual actuator's limits for budget `b` (see the module docs).
pub(super) fn root_limits(
    mass: f32,
    budget: f32,
    torque_arm: f32,
    up_fraction: f32,
    horizontal_fraction: f32,
) -> RootLimits {
    let mg = mass * GRAVITY;
    let b = budget.max(0.0);
    RootLimits {
        horizontal: b.min(horizontal_fraction.max(0.0)) * mg,
        up: b.min(up_fraction.max(0.0)).min(MAX_VERTICAL_FRACTION) * mg,
        down: b * mg,
        torque: b * mg * torque_arm.max(0.0),
        total: b * mg,
    }
}
