//! The physics-based motion projection `P(x)` of PhysDiff (Sec. 3.2): a simulated humanoid tries to
//! imitate a motion, and what it actually does is the projected motion.
//!
//! An imitation [`Policy`] maps the state (simulated pose and root velocity, the next reference pose
//! and its velocity) to an [`Action`]: PD targets for every joint and a target for the root. From
//! the root target the tracker computes the wrench it wants on the pelvis (RFC's wrench,
//! [`SimCharacter::root_wrench_wanted`]); the stance legs carry what the ground can give of it
//! through joint torques ([`stance`]), and the residual force on the root carries the rest, within
//! the budget (PhysDiff and RFC-implicit's residual, the "hand of god"). The projection owns the
//! budget `b` (a fraction of the body weight `m g`), whatever a policy asks for: the residual force
//! at most `b m g` in norm (horizontal at most `b m g`, vertical within `[-b m g, min(b, up_fraction,
//! 0.9) m g]`, defaults: budget 1.0, up_fraction 0.3) and the torque at most `b m g * torque_arm` (2
//! m), all of it scaled by [`ProjectionConfig::residual_scale`] (a fifth of it while the root is on
//! its target, all of it 25 cm or 0.6 rad off), and horizontally at most `min(b, 0.5) m g` while
//! a foot stands on the ground ([`ProjectionConfig::stance_horizontal_fraction`]). The residual
//! is an explicit force held over each physics step, so the applied force is the clipped one: the
//! budget is a hard bound by construction. The vertical push never reaches the body's weight, so
//! a floating reference is pulled down by gravity, not held up.
//!
//! The projection starts from the reference's first frame, lowered or lifted so that its lowest
//! point touches the ground, with finite-difference velocities; it steps the simulation
//! `substeps` times per frame, the targets moving from the frame before's to the frame's within
//! it ([`ProjectionConfig::target_lead`]), and records the simulated pose every frame, read back
//! from rapier.
//! When the character falls or is lost, it is reset to the reference pose of that frame (lifted out
//! of the ground, in the air if the reference flies) with half the reference's velocity, and the
//! reset is counted: its root more than
//! 0.5 m away horizontally from the policy's root target (2.0 m while it stands upright, its head
//! at least 0.75 of its standing height above its lowest point: an upright body that lags catches
//! up on its legs), its root orientation more than 1.2 rad off, its head 0.5 m lower above its own
//! lowest point than the reference's above the reference's (the posture, so that a reference that
//! floats or flies does not count as a fall of a body on the ground), or the simulation blown up.
//!
//! What carried the body is reported ([`ProjectionReport`]): the impulse of the ground's contacts
//! and of the residual over the motion, the residual's share of the two, its mean and peak force
//! and torque, and per frame the residual (for the viewer's plot).

use glam::Vec3;
use serde::Serialize;

use super::character::GroundForce;
use super::character::{
    PoseVelocity, RootGains, RootLimits, SimCharacter, SimSettings, finite_difference_velocity,
    rotation_error,
};
use super::gravity::GRAVITY;
use super::policy::{Action, Observation, Policy};
use super::stance::{self, StanceSettings};
use crate::error::{Result, SimError};
use crate::fk::{forward_kinematics, lowest_point_of_pose};
use crate::foot_contacts::FootContacts;
use crate::humanoid::Humanoid;
use crate::motion::{JointValue, Motion, MotionMeta, Pose};

/// The upward residual force never exceeds this fraction of the body's weight, whatever the
/// configuration says.
pub const MAX_VERTICAL_FRACTION: f32 = 0.9;

/// The root tracker's gains for a body of `mass` kg (the wrench it wants, which the stance legs
/// and then the residual carry, [`SimCharacter::root_wrench_wanted`]): horizontal `k_p = m w^2`,
/// `k_d = 2 m w` at `w = 20 rad/s`; vertical `k_p = m w_y^2`, `k_d = m w_y` at `w_y = 30 rad/s`;
/// rotation 6000 N m/rad and 600 N m s/rad, the gains the implicit root springs had before the
/// residual became an explicit, clipped force. Explicit PD at these gains oscillated (the torque
/// sat at its cap, 800 N m mean on the walk family); the stable-PD solve of
/// `root_wrench_wanted` keeps them (walk family at the defaults: 4.2-5.7 % residual share,
/// 26-32 mm tracking; rotation 3000/300 gave 29 mm mean, 6000/150 28 mm with more skate).
/// Linear `w` 30 and 40 gave the legs more to carry than they could and raised the residual.
pub(crate) fn root_gains(mass: f32) -> RootGains {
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
    /// Lever arm (m) that turns the force budget into the torque budget.
    pub torque_arm: f32,
    /// Cap of the upward residual force, as a fraction of `m g` (itself capped at
    /// [`MAX_VERTICAL_FRACTION`]). 0.3 by measurement, with foot planting: at 0.7 the upward
    /// push unloaded the feet so much that friction could not hold them (the four walk clips of
    /// `sim/tests/projection.rs`, one segment: skate after projection 1.18 mm per frame clean and 2.33
    /// swaying at 0.7, 0.59 and 0.84 at 0.3, 0.51 and 0.90 at 0.15; tracking error 19, 22, 23 mm).
    /// Without planting, 0.7 was the best (at 0.9 a reference raised by 10 cm still floated 13 mm,
    /// at 0.5 the walk tracked 20 -> 26 mm).
    pub up_fraction: f32,
    /// Cap of the horizontal residual force, as a fraction of `m g` (1.0: the budget alone decides;
    /// 0.5 raised the walk family's tracking error from 17 to 20 mm and did not stop a sliding
    /// reference from dragging the feet).
    pub horizontal_fraction: f32,
    /// Cap of the horizontal residual force while a foot stands on the ground (carries at least
    /// [`StanceSettings::min_load`] of the weight), as a fraction of `m g`, whatever the scale of
    /// [`ProjectionConfig::residual_scale`]: a body on its feet is moved by what its legs push
    /// through friction, and a residual stronger than that drags the planted feet along. 0.5 by
    /// measurement (docs/decisions.md, "Stance horizontal cap").
    pub stance_horizontal_fraction: f32,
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
    pub fn reset_reach(&self, posture: f32, standing: f32) -> f32 {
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
    pub fn residual_scale(&self, distance: f32, angle: f32) -> f32 {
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
        {
            return Err(SimError::Invalid(format!(
                "the torque arm must be 0 to 100 m and the residual fractions 0 to 1, got {}, {}, {} and {}",
                self.torque_arm,
                self.up_fraction,
                self.horizontal_fraction,
                self.stance_horizontal_fraction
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
            torque_arm: 2.0,
            up_fraction: 0.3,
            horizontal_fraction: 1.0,
            stance_horizontal_fraction: 0.5,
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
    /// Impulse of the ground's contacts on the body over the motion, `sum |F_ground| dt` (N s).
    pub ground_impulse: f32,
    /// Impulse of the residual force over the motion, `sum |F_residual| dt` (N s).
    pub residual_impulse: f32,
    /// The residual's share of what carried the body: `residual / (residual + ground)` impulse.
    pub residual_share: f32,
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
struct FrameForceSum {
    residual: Vec3,
    torque: Vec3,
    steps: usize,
    /// Per joint: (joint, force sum, normal-weighted centre-of-pressure sum, normal sum, last cop).
    ground: Vec<(usize, Vec3, Vec3, f32, Vec3)>,
}

impl FrameForceSum {
    fn add(&mut self, residual: Vec3, torque: Vec3, ground: &[GroundForce]) {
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

    fn mean(self, at: Vec3) -> FrameForces {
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

/// `residual / (residual + ground)`, 0 when both are 0.
pub fn share_of(residual: f64, ground: f64) -> f32 {
    if residual + ground > 0.0 {
        (residual / (residual + ground)) as f32
    } else {
        0.0
    }
}

/// `pose` moved up by `lift(y)`, `y` the height of its lowest point (unmoved without one).
fn raised(h: &Humanoid, pose: &Pose, lift: impl Fn(f32) -> f32) -> Pose {
    let mut p = pose.clone();
    if let Some((low, _)) = lowest_point_of_pose(h, &forward_kinematics(h, pose)) {
        p.root_pos.y += lift(low.y);
    }
    p
}

/// The reference pose lifted out of the ground if a part of it is under it, else as it is (a
/// reset in a jump's flight restarts in the air, where the reference is, not on the ground).
pub(crate) fn lifted(h: &Humanoid, pose: &Pose) -> Pose {
    raised(h, pose, |low| (-low).max(0.0))
}

/// The reference pose moved vertically so that its lowest point touches the ground.
pub(crate) fn grounded(h: &Humanoid, pose: &Pose) -> Pose {
    raised(h, pose, |low| -low)
}

/// The head's (neck's) height above the lowest point of the body's collision shapes (m): the
/// posture, whatever the height of the body above the ground.
fn head_above_lowest(h: &Humanoid, pose: &Pose) -> f32 {
    let world_from_body = forward_kinematics(h, pose);
    let head = h.joint_index("neck").unwrap_or(world_from_body.len() - 1);
    let low = lowest_point_of_pose(h, &world_from_body).map_or(0.0, |(p, _)| p.y);
    world_from_body[head].translation.y - low
}

/// [`head_above_lowest`] of the humanoid standing in its zero pose (every joint at rest).
fn standing_head_height(h: &Humanoid) -> f32 {
    use crate::humanoid::JointKind;
    let joints = h
        .motion_joints()
        .iter()
        .map(|&i| match h.joints()[i].kind {
            JointKind::Revolute { .. } => JointValue::Angle(0.0),
            _ => JointValue::Rot(glam::Quat::IDENTITY),
        })
        .collect();
    let pose = Pose {
        root_pos: Vec3::ZERO,
        root_rot: glam::Quat::IDENTITY,
        joints,
    };
    head_above_lowest(h, &pose)
}

/// Mean distance (m) between the joint positions of two poses.
pub fn pose_distance(h: &Humanoid, a: &Pose, b: &Pose) -> f32 {
    let pa = forward_kinematics(h, a);
    let pb = forward_kinematics(h, b);
    pa.iter()
        .zip(&pb)
        .map(|(x, y)| (x.translation - y.translation).length())
        .sum::<f32>()
        / pa.len().max(1) as f32
}

/// The residual actuator's limits for budget `b` (see the module docs).
pub(crate) fn root_limits(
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

/// Projects `reference` onto what the simulated humanoid can do while `policy` imitates it.
///
/// With `cfg.segments = k > 1` (and a policy that can [`Policy::fork`]) the motion is cut at
/// `k - 1` frames `s_j` that give every segment as many frames to simulate, and the segments
/// are simulated at the same time, one thread each: segment `j` starts `segment_warmup` frames
/// before `s_j` from the grounded reference pose there (as the first segment starts at frame 0)
/// and runs `segment_blend` frames past `s_{j+1}`; frames before `s_j` come from segment
/// `j - 1`, and over `s_j .. s_j + blend` the output
/// crossfades from segment `j - 1` to segment `j` (`Pose::lerp`, weight `(t - s_j + 1) / (blend +
/// 1)`). Each segment is a simulation of its own, so the result is deterministic whatever the
/// threads do; the price is one restart per cut, hidden by the warm-up and the crossfade. Motions
/// too short for the cuts (under `k (warmup + blend + 30)` frames) run in one segment.
///
/// Fails (one line) on a motion that does not fit the humanoid or holds NaN/Inf, or when the
/// simulated pose stops being finite even after a reset.
pub fn project(
    h: &Humanoid,
    reference: &Motion,
    policy: &mut dyn Policy,
    cfg: &ProjectionConfig,
) -> Result<(Motion, ProjectionReport)> {
    reference.validate(h)?;
    cfg.validate()?;
    let frames = &reference.frames;
    let n = frames.len();
    let fps = reference.fps;
    let velocities: Vec<PoseVelocity> = (0..n)
        .map(|t| finite_difference_velocity(frames, t, fps))
        .collect();
    // A generated motion's contact labels, where they cover every frame.
    let contacts = reference
        .meta
        .contacts
        .as_ref()
        .filter(|c| c.points > 0 && c.flags.len() == n * c.points);
    let k = cfg.segments;
    let (warmup, blend) = (cfg.segment_warmup, cfg.segment_blend);
    let forks: Option<Vec<Box<dyn Policy + Send>>> = if k > 1 && n >= k * (warmup + blend + 30) {
        (1..k).map(|_| policy.fork()).collect()
    } else {
        None
    };
    let (out, report) = match forks {
        None => simulate(h, frames, &velocities, 0, &[], contacts, fps, policy, cfg)?,
        Some(mut forks) => {
            // Cuts that give every segment the same number of frames `(n + (k - 1)(W + B)) / k`:
            // `c_j = W + j (n - W - B) / k`.
            let cuts: Vec<usize> = (0..=k)
                .map(|j| match j {
                    0 => 0,
                    j if j == k => n,
                    j => warmup + j * (n - warmup - blend) / k,
                })
                .collect();
            let ranges: Vec<(usize, usize)> = (0..k)
                .map(|j| {
                    let start = if j == 0 { 0 } else { cuts[j] - warmup };
                    let end = if j + 1 == k { n } else { cuts[j + 1] + blend };
                    (start, end)
                })
                .collect();
            let results: Vec<Result<(Vec<Pose>, ProjectionReport)>> = std::thread::scope(|scope| {
                let handles: Vec<_> = forks
                    .iter_mut()
                    .zip(&ranges[1..])
                    .map(|(fork, &(a, b))| {
                        let velocities = &velocities;
                        scope.spawn(move || {
                            simulate(
                                h,
                                &frames[a..b],
                                &velocities[a..b],
                                a,
                                frames.get(1..=a).unwrap_or(&[]),
                                contacts,
                                fps,
                                fork.as_mut(),
                                cfg,
                            )
                        })
                    })
                    .collect();
                let (a, b) = ranges[0];
                let mut results = vec![simulate(
                    h,
                    &frames[a..b],
                    &velocities[a..b],
                    a,
                    &[],
                    contacts,
                    fps,
                    policy,
                    cfg,
                )];
                for handle in handles {
                    results.push(handle.join().unwrap_or_else(|_| {
                        Err(SimError::Invalid(
                            "projection: a segment's thread panicked".into(),
                        ))
                    }));
                }
                results
            });
            let segments = results.into_iter().collect::<Result<Vec<_>>>()?;
            stitch(h, frames, &cuts, &ranges, blend, segments)
        }
    };
    let mut motion = Motion {
        fps,
        looping: false,
        frames: out,
        meta: MotionMeta {
            name: reference
                .meta
                .name
                .as_ref()
                .map(|n| format!("{n}_projected")),
            class: reference.meta.class.clone(),
            source: Some(format!(
                "physdiff projection (budget {} mg)",
                cfg.residual_budget
            )),
            contacts: None,
        },
    };
    motion.make_sign_continuous();
    Ok((motion, report))
}

/// Joins the segments of a parallel projection (see [`project`]): every output frame from the
/// segment that owns it, crossfaded over the `blend` frames after each cut; the report's per-frame
/// figures are those of the output frames, its means over every physics step of every segment.
fn stitch(
    h: &Humanoid,
    frames: &[Pose],
    cuts: &[usize],
    ranges: &[(usize, usize)],
    blend: usize,
    segments: Vec<(Vec<Pose>, ProjectionReport)>,
) -> (Vec<Pose>, ProjectionReport) {
    let n = frames.len();
    let k = segments.len();
    let mut out = Vec::with_capacity(n);
    let mut report = ProjectionReport {
        segments: k,
        ..Default::default()
    };
    let (mut force_sum, mut torque_sum, mut steps) = (0.0f64, 0.0f64, 0usize);
    for (j, (poses, r)) in segments.iter().enumerate() {
        let (start, _) = ranges[j];
        let own_end = cuts[j + 1];
        for t in cuts[j]..own_end {
            let mine = &poses[t - start];
            // A crossfaded frame is new and measured again; the others keep their segment's error.
            let (pose, error) = match j.checked_sub(1) {
                Some(p) if t < cuts[j] + blend => {
                    let (pstart, _) = ranges[p];
                    let w = (t - cuts[j] + 1) as f32 / (blend + 1) as f32;
                    let pose = segments[p].0[t - pstart].lerp(mine, w);
                    let error = pose_distance(h, &pose, &frames[t]) * 1000.0;
                    (pose, error)
                }
                _ => (mine.clone(), r.tracking_error_mm[t - start]),
            };
            report.tracking_error_mm.push(error);
            report.contacts.push(r.contacts[t - start]);
            report.residual_mg.push(r.residual_mg[t - start]);
            report
                .forces
                .push(r.forces.get(t - start).cloned().unwrap_or_default());
            out.push(pose);
        }
        report.reset_frames.extend(
            r.reset_frames
                .iter()
                .copied()
                .filter(|&f| f >= cuts[j] && f < own_end),
        );
        let w = r.physics_steps as f64;
        force_sum += r.residual_force_mean as f64 * w;
        torque_sum += r.residual_torque_mean as f64 * w;
        steps += r.physics_steps;
        report.residual_force_max = report.residual_force_max.max(r.residual_force_max);
        report.residual_up_max = report.residual_up_max.max(r.residual_up_max);
        report.residual_torque_max = report.residual_torque_max.max(r.residual_torque_max);
        report.ground_impulse += r.ground_impulse;
        report.residual_impulse += r.residual_impulse;
    }
    report.residual_share = share_of(report.residual_impulse as f64, report.ground_impulse as f64);
    report.physics_steps = steps;
    report.resets = report.reset_frames.len();
    report.mean_tracking_error_mm = report.tracking_error_mm.iter().sum::<f32>() / n.max(1) as f32;
    if steps > 0 {
        report.residual_force_mean = (force_sum / steps as f64) as f32;
        report.residual_torque_mean = (torque_sum / steps as f64) as f32;
    }
    (out, report)
}

/// One simulation tracking `frames` (with their `velocities`) from the grounded first frame;
/// `offset` is the index of `frames[0]` in the whole motion (for the reset frames reported),
/// `history` the frames a simulation of the whole motion would have tracked before it
/// (`Policy::warm_start`; frames `1..=offset` of the whole motion), `contacts` the whole motion's
/// contact labels where it has them.
#[allow(clippy::too_many_arguments)]
fn simulate(
    h: &Humanoid,
    frames: &[Pose],
    velocities: &[PoseVelocity],
    offset: usize,
    history: &[Pose],
    contacts: Option<&FootContacts>,
    fps: f32,
    policy: &mut dyn Policy,
    cfg: &ProjectionConfig,
) -> Result<(Vec<Pose>, ProjectionReport)> {
    let n = frames.len();
    let mut sim = SimCharacter::new(h, cfg.sim.clone())?;
    let mass = sim.mass();
    let root_com_local = h.joints()[0].body.com;
    let gains = root_gains(mass);
    let limits = root_limits(
        mass,
        cfg.residual_budget,
        cfg.torque_arm,
        cfg.up_fraction,
        cfg.horizontal_fraction,
    );
    let stance_horizontal = cfg
        .residual_budget
        .max(0.0)
        .min(cfg.stance_horizontal_fraction)
        * mass
        * GRAVITY;
    policy.reset();
    if !history.is_empty() {
        let told: Vec<Option<&[bool]>> = (1..=history.len())
            .map(|i| contacts.map(|c| c.frame(i)))
            .collect();
        policy.warm_start(h, history, &told, fps);
    }
    // A segment inside the motion starts where the policy's targets are: shifted with the root's
    // follow of the planted feet (the reference for the first segment, whose shift is 0).
    // Started at the reference instead, a body 0.8 m behind it caught up during the blend and
    // dragged its feet (a drifting walk: 125-140 mm per frame for 5 frames after the cut).
    // Starting it in the planted pose as well was worse (the walk's skate 4.9 -> 5.8 mm a frame:
    // the first segment's stance foot is not where the planter holds it).
    let (shift, shift_rate) = policy.root_shift();
    let mut start = grounded(h, &frames[0]);
    start.root_pos += shift;
    let mut start_velocity = velocities[0].clone();
    start_velocity.root_linear += shift_rate;
    sim.set_state(&start, &start_velocity)?;
    let mut out = Vec::with_capacity(n);
    let mut report = ProjectionReport {
        segments: 1,
        ..Default::default()
    };
    let first = sim.pose();
    report
        .tracking_error_mm
        .push(pose_distance(h, &first, &frames[0]) * 1000.0);
    report.contacts.push(0);
    report.residual_mg.push(0.0);
    report.forces.push(FrameForces {
        residual_at: sim.root_com(),
        ..Default::default()
    });
    out.push(first);
    let dt = 1.0 / (fps * cfg.sim.substeps as f32);
    let (mut force_sum, mut torque_sum, mut wrench_count) = (0.0f64, 0.0f64, 0usize);
    let (mut ground_impulse, mut residual_impulse) = (0.0f64, 0.0f64);
    let legs = crate::legs::legs(h);
    let standing = standing_head_height(h);
    let mut ground: Vec<GroundForce> = Vec::new();
    // The policy's action for the frame before (unblended): the targets blend from it.
    let mut previous_action: Option<Action> = None;
    for t in 1..n {
        let mut frame_action: Option<Action> = None;
        let mut frame_residual = 0.0f32;
        let mut frame_forces = FrameForceSum::default();
        let target = &frames[t];
        let reference_com = target.root_pos + target.root_rot * root_com_local;
        let mut last_target = reference_com;
        for s in 0..cfg.sim.substeps {
            let pose = sim.pose();
            let (root_linear, root_angular) = sim.root_velocity();
            let obs = Observation {
                humanoid: h,
                frame: t,
                substep: s,
                pose: &pose,
                root_com: sim.root_com(),
                root_linear,
                root_angular,
                reference: target,
                reference_velocity: &velocities[t],
                reference_com,
                contacts: contacts.map(|c| c.frame(offset + t)),
                mass,
                fps,
            };
            let mut action = policy.act(&obs);
            if action.targets.len() != pose.joints.len()
                || action.target_rates.len() != pose.joints.len()
            {
                return Err(SimError::Invalid(
                    "policy returned the wrong number of joint targets".into(),
                ));
            }
            if s + 1 == cfg.sim.substeps {
                frame_action = Some(action.clone());
            }
            if let Some(before) = &previous_action {
                let alpha = (s + 1) as f32 / cfg.sim.substeps as f32 + cfg.target_lead;
                if alpha < 1.0 {
                    action = action.blended_from(before, alpha);
                }
            }
            sim.clear_forces();
            sim.drive_joints(&action.targets, &action.target_rates);
            let (want_force, want_torque) = sim.root_wrench_wanted(&action.root, &gains, dt);
            let com = sim.root_com();
            let share = stance::carry(
                &mut sim,
                &legs,
                &ground,
                com,
                want_force,
                want_torque,
                &cfg.stance,
            );
            let scale = cfg.residual_scale(
                (action.root.com - com).length(),
                rotation_error(action.root.rot, sim.pose_root_rot()).length(),
            );
            let mut step_limits = limits.scaled(scale);
            if stance::stance_feet(&legs, &ground, mass * GRAVITY, &cfg.stance)
                .next()
                .is_some()
            {
                step_limits.horizontal = step_limits.horizontal.min(stance_horizontal);
            }
            sim.apply_residual(
                want_force - share.force,
                want_torque - share.torque,
                &step_limits,
            );
            last_target = action.root.com;
            // The residual the body will feel over this step, read back from rapier's forces on
            // the pelvis (not from the clipping above).
            let (force, torque) = sim.applied_root_residual();
            sim.step(dt);
            ground = sim.ground_forces(dt);
            let ground_force: Vec3 = ground.iter().map(|g| g.force).sum();
            let mg = mass * GRAVITY;
            force_sum += (force.length() / mg) as f64;
            torque_sum += torque.length() as f64;
            ground_impulse += (ground_force.length() * dt) as f64;
            residual_impulse += (force.length() * dt) as f64;
            frame_residual += force.length() / mg;
            frame_forces.add(force, torque, &ground);
            wrench_count += 1;
            report.residual_force_max = report.residual_force_max.max(force.length() / mg);
            report.residual_up_max = report.residual_up_max.max(force.y / mg);
            report.residual_torque_max = report.residual_torque_max.max(torque.length());
            report.physics_steps += 1;
        }
        let mut pose = sim.pose();
        let posture = head_above_lowest(h, &pose);
        let reach = cfg.reset_reach(posture, standing);
        let fallen = sim.blown_up()
            || !pose.root_pos.is_finite()
            || glam::Vec2::new(
                sim.root_com().x - last_target.x,
                sim.root_com().z - last_target.z,
            )
            .length()
                > reach
            || rotation_error(target.root_rot, pose.root_rot).length() > cfg.reset_angle
            || posture < head_above_lowest(h, target) - cfg.reset_head_drop;
        if fallen {
            sim = SimCharacter::new(h, cfg.sim.clone())?;
            // Restart where the reference is: out of the ground, but in the air if it flies (a
            // grounded restart under a jump's flight fell again at once, its head below the
            // reference's: 63.5 -> 27.5 resets per generated backflip, `eval --quick`).
            sim.set_state(
                &lifted(h, target),
                &velocities[t].scaled(cfg.reset_velocity_scale),
            )?;
            policy.reset();
            frame_action = None;
            pose = sim.pose();
            report.reset_frames.push(offset + t);
            ground.clear();
        }
        previous_action = frame_action;
        report
            .residual_mg
            .push(frame_residual / cfg.sim.substeps as f32);
        report.forces.push(frame_forces.mean(sim.root_com()));
        let finite = pose.root_pos.is_finite()
            && pose.root_rot.is_finite()
            && pose.joints.iter().all(|j| match j {
                JointValue::Rot(q) => q.is_finite(),
                JointValue::Angle(a) => a.is_finite(),
            });
        if !finite {
            return Err(SimError::Invalid(format!(
                "projection: the simulation produced NaN at frame {}",
                offset + t
            )));
        }
        report
            .tracking_error_mm
            .push(pose_distance(h, &pose, target) * 1000.0);
        report
            .contacts
            .push(sim.ground_contacts().min(u16::MAX as usize) as u16);
        out.push(pose);
    }
    report.resets = report.reset_frames.len();
    report.mean_tracking_error_mm = report.tracking_error_mm.iter().sum::<f32>() / n as f32;
    if wrench_count > 0 {
        report.residual_force_mean = (force_sum / wrench_count as f64) as f32;
        report.residual_torque_mean = (torque_sum / wrench_count as f64) as f32;
    }
    report.ground_impulse = ground_impulse as f32;
    report.residual_impulse = residual_impulse as f32;
    report.residual_share = share_of(residual_impulse, ground_impulse);
    Ok((out, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The posture is the same at any height above the ground; the body standing in its zero pose
    /// is upright (the long reach), lying on its back it is not.
    #[test]
    fn the_posture_ignores_height_and_decides_the_reach() {
        let h = crate::physics::test_support::humanoid();
        let clip = crate::physics::test_support::walk(&h);
        let standing = standing_head_height(&h);
        assert!(standing > 1.0 && standing < 1.8, "standing {standing} m");
        let pose = grounded(&h, &clip.frames[0]);
        let mut up = pose.clone();
        up.root_pos.y += 0.45;
        let posture = head_above_lowest(&h, &pose);
        assert!((head_above_lowest(&h, &up) - posture).abs() < 1e-4);
        let cfg = ProjectionConfig::default();
        assert_eq!(
            cfg.reset_reach(posture, standing),
            cfg.upright_reset_distance
        );
        let mut lying = pose.clone();
        lying.root_rot = glam::Quat::from_rotation_z(std::f32::consts::FRAC_PI_2) * lying.root_rot;
        let flat = head_above_lowest(&h, &lying);
        assert!(
            flat < 0.5 * standing,
            "lying: head {flat} m above the lowest point"
        );
        assert_eq!(cfg.reset_reach(flat, standing), cfg.reset_distance);
    }

    /// A reset restarts a flying reference in the air and lifts a sunk one out of the ground,
    /// where the first frame is put on the ground either way.
    #[test]
    fn a_reset_keeps_the_flight_and_lifts_what_is_sunk() {
        let h = crate::physics::test_support::humanoid();
        let clip = crate::physics::test_support::walk(&h);
        let on_ground = grounded(&h, &clip.frames[0]);
        let low = |p: &Pose| {
            lowest_point_of_pose(&h, &forward_kinematics(&h, p))
                .map(|(l, _)| l.y)
                .expect("a lowest point")
        };
        assert!(low(&on_ground).abs() < 1e-4);
        for dy in [0.3f32, -0.1] {
            let mut p = on_ground.clone();
            p.root_pos.y += dy;
            let restart = lifted(&h, &p);
            let want = dy.max(0.0);
            assert!(
                (low(&restart) - want).abs() < 1e-4,
                "{dy}: lowest point {} m",
                low(&restart)
            );
            assert!(low(&grounded(&h, &p)).abs() < 1e-4);
        }
    }
}
