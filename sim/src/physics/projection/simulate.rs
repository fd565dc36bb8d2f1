//! One simulation of a motion (or a segment of it): the policy's targets, the stance legs and the
//! residual within its budget, physics steps, resets.

use glam::Vec3;

use super::super::character::{
    GroundForce, PoseVelocity, RootGains, RootLimits, SimCharacter, rotation_error,
};
use super::super::gravity::GRAVITY;
use super::super::policy::{Action, Observation, Policy};
use super::super::stance;
use super::config::{ProjectionConfig, root_gains, root_limits};
use super::poses::{grounded, head_above_lowest, lifted, pose_distance, standing_head_height};
use super::report::{FrameForceSum, FrameForces, ProjectionReport};
use super::swing::{
    FLIGHT_LANDING, FLIGHT_LIFT_CAP, FLIGHT_STEPS, aim_swing_hips, reach_swing_feet,
};
use crate::contact::CONTACT_HEIGHT;
use crate::error::{Result, SimError};
use crate::foot_contacts::FootContacts;
use crate::humanoid::Humanoid;
use crate::legs::Leg;
use crate::motion::{JointValue, Pose};

/// What one simulation tracks: `frames` with their `velocities`; `offset` is the index of
/// `frames[0]` in the whole motion (for the reset frames reported), `history` the frames a
/// simulation of the whole motion would have tracked before it (`Policy::warm_start`; frames
/// `1..=offset` of the whole motion), `contacts` the whole motion's contact labels where it has
/// them.
pub(super) struct Segment<'a> {
    pub(super) frames: &'a [Pose],
    pub(super) velocities: &'a [PoseVelocity],
    pub(super) offset: usize,
    pub(super) history: &'a [Pose],
    pub(super) contacts: Option<&'a FootContacts>,
    pub(super) fps: f32,
}

impl<'a> Segment<'a> {
    /// Frames `a..b` of this one, with the frames tracked before them.
    pub(super) fn part(&self, (a, b): (usize, usize), history: &'a [Pose]) -> Segment<'a> {
        Segment {
            frames: &self.frames[a..b],
            velocities: &self.velocities[a..b],
            offset: a,
            history,
            contacts: self.contacts,
            fps: self.fps,
        }
    }
}

/// One simulation tracking the segment from its grounded first frame (shifted where the policy's
/// targets are): the simulated poses, one per frame, and what it did.
pub(super) fn simulate(
    h: &Humanoid,
    seg: &Segment,
    policy: &mut dyn Policy,
    cfg: &ProjectionConfig,
) -> Result<(Vec<Pose>, ProjectionReport)> {
    let mut tracker = Tracker::start(h, seg, policy, cfg)?;
    for t in 1..seg.frames.len() {
        tracker.frame(t, policy)?;
    }
    Ok(tracker.finish())
}

/// Sums over every physics step, for the report's means and impulses.
#[derive(Default)]
struct Totals {
    force_mg: f64,
    torque: f64,
    steps: usize,
    ground_impulse: f64,
    residual_impulse: f64,
    residual_torque_impulse: f64,
}

/// One frame's physics steps: the policy's last (unblended) action, the residual in `m g`
/// summed, the forces summed, the last root target.
struct FrameSteps {
    action: Option<Action>,
    residual_mg: f32,
    forces: FrameForceSum,
    last_target: Vec3,
}

/// A simulation under way.
struct Tracker<'a> {
    h: &'a Humanoid,
    seg: &'a Segment<'a>,
    cfg: &'a ProjectionConfig,
    sim: SimCharacter,
    mass: f32,
    gains: RootGains,
    limits: RootLimits,
    /// The horizontal residual's cap while a foot stands (N).
    stance_horizontal: f32,
    dt: f32,
    legs: Vec<Leg>,
    /// Every body that may carry the root's wrench when it touches the ground.
    limbs: Vec<stance::Limb>,
    /// The joints between the pelvis and its upper body, which lend it a moment.
    trunk: Vec<usize>,
    /// The head's height above the body's lowest point standing (m).
    standing: f32,
    /// The ground's forces of the last physics step.
    ground: Vec<GroundForce>,
    /// Physics steps since a body last touched the ground.
    airborne: usize,
    /// Per frame of the segment: the reference's lowest sole point's height (m; infinite
    /// for a humanoid without soles).
    reference_sole: Vec<f32>,
    /// The policy's action for the frame before (unblended): the targets blend from it.
    previous_action: Option<Action>,
    totals: Totals,
    report: ProjectionReport,
    out: Vec<Pose>,
}

impl<'a> Tracker<'a> {
    /// The character built, the policy reset and warm-started, the body set on the first frame
    /// and that frame recorded.
    fn start(
        h: &'a Humanoid,
        seg: &'a Segment<'a>,
        policy: &mut dyn Policy,
        cfg: &'a ProjectionConfig,
    ) -> Result<Tracker<'a>> {
        let sim = SimCharacter::new(h, cfg.sim.clone())?;
        let mass = sim.mass();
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
        let legs = crate::legs::legs(h);
        let mut tracker = Tracker {
            h,
            seg,
            cfg,
            sim,
            mass,
            gains: root_gains(mass),
            limits,
            stance_horizontal,
            dt: 1.0 / (seg.fps * cfg.sim.substeps as f32),
            limbs: stance::limbs(h, &legs),
            trunk: stance::trunk(h, &legs),
            legs,
            standing: standing_head_height(h),
            ground: Vec::new(),
            airborne: 0,
            reference_sole: lowest_soles(h, seg.frames),
            previous_action: None,
            totals: Totals::default(),
            report: ProjectionReport {
                segments: 1,
                ..Default::default()
            },
            out: Vec::with_capacity(seg.frames.len()),
        };
        tracker.warm_start(policy);
        tracker.set_first_frame(policy)?;
        Ok(tracker)
    }

    fn warm_start(&self, policy: &mut dyn Policy) {
        policy.reset();
        let history = self.seg.history;
        if !history.is_empty() {
            let told: Vec<Option<&[bool]>> = (1..=history.len())
                .map(|i| self.seg.contacts.map(|c| c.frame(i)))
                .collect();
            policy.warm_start(self.h, history, &told, self.seg.fps);
        }
    }

    /// A segment inside the motion starts where the policy's targets are: shifted with the root's
    /// follow of the planted feet (the reference for the first segment, whose shift is 0;
    /// docs/decisions.md, "Segment start").
    fn set_first_frame(&mut self, policy: &mut dyn Policy) -> Result<()> {
        let (shift, shift_rate) = policy.root_shift();
        let mut start = grounded(self.h, &self.seg.frames[0]);
        start.root_pos += shift;
        let mut start_velocity = self.seg.velocities[0].clone();
        start_velocity.root_linear += shift_rate;
        self.sim.set_state(&start, &start_velocity)?;
        let first = self.sim.pose();
        let report = &mut self.report;
        report
            .tracking_error_mm
            .push(pose_distance(self.h, &first, &self.seg.frames[0]) * 1000.0);
        report.contacts.push(0);
        report.residual_mg.push(0.0);
        report.forces.push(FrameForces {
            residual_at: self.sim.root_com(),
            ..Default::default()
        });
        self.out.push(first);
        Ok(())
    }

    /// Frame `t`: its physics steps, a reset if the body fell or was lost, the pose recorded.
    fn frame(&mut self, t: usize, policy: &mut dyn Policy) -> Result<()> {
        let target = &self.seg.frames[t];
        let reference_com = target.root_pos + target.root_rot * self.h.joints()[0].body.com;
        let mut steps = FrameSteps {
            action: None,
            residual_mg: 0.0,
            forces: FrameForceSum::default(),
            last_target: reference_com,
        };
        for s in 0..self.cfg.sim.substeps {
            self.substep(t, s, reference_com, policy, &mut steps)?;
        }
        let mut pose = self.sim.pose();
        if self.fallen(&pose, target, steps.last_target) {
            pose = self.reset(t, policy)?;
            steps.action = None;
        }
        self.previous_action = steps.action.take();
        self.record(t, pose, steps)
    }

    /// Physics step `s` of frame `t`: the policy's action (blended from the frame before's), the
    /// joints driven, the root's wrench carried by the stance legs and the residual, one step.
    fn substep(
        &mut self,
        t: usize,
        s: usize,
        reference_com: Vec3,
        policy: &mut dyn Policy,
        steps: &mut FrameSteps,
    ) -> Result<()> {
        let mut action = self.act(t, s, reference_com, policy)?;
        let substeps = self.cfg.sim.substeps;
        if s + 1 == substeps {
            steps.action = Some(action.clone());
        }
        if let Some(before) = &self.previous_action {
            let alpha = (s + 1) as f32 / substeps as f32 + self.cfg.target_lead;
            if alpha < 1.0 {
                action = action.blended_from(before, alpha);
            }
        }
        if self.cfg.world_swing_hips {
            let world_from_pelvis = self.sim.pose_root_rot();
            aim_swing_hips(&mut action, &self.legs, &self.ground, world_from_pelvis);
        }
        if self.cfg.flight_feet {
            self.fly_feet(t, &mut action);
        }
        // In flight when no body touched the ground in the step before (the flight budget holds).
        let in_flight = self.ground.is_empty();
        self.push(&action, in_flight);
        steps.last_target = action.root.com;
        // The residual the body will feel over this step, read back from rapier's forces on
        // the pelvis (not from the clipping above).
        let (force, torque) = self.sim.applied_root_residual();
        self.sim.step(self.dt);
        self.ground = self.sim.ground_forces(self.dt);
        self.airborne = if self.ground.is_empty() {
            self.airborne + 1
        } else {
            0
        };
        self.account(force, torque, in_flight, steps);
        Ok(())
    }

    /// The feet of a body coming down from a flight set at the reference's height above the
    /// ground ([`reach_swing_feet`]): while no body has touched the ground for
    /// [`FLIGHT_STEPS`] physics steps, the pelvis falls, and the reference's lowest sole point
    /// in frame `t` is between the contact height and [`FLIGHT_LANDING`] (its feet near the
    /// ground: with the pelvis falling, about to land), lifted by the root target's height
    /// above the simulated pelvis, at most [`FLIGHT_LIFT_CAP`] either way.
    fn fly_feet(&self, t: usize, action: &mut Action) {
        let falling = self.sim.root_velocity().0.y < 0.0;
        let landing = (CONTACT_HEIGHT..FLIGHT_LANDING).contains(&self.reference_sole[t]);
        if !(falling && landing && self.airborne >= FLIGHT_STEPS) {
            return;
        }
        let lift =
            (action.root.com.y - self.sim.root_com().y).clamp(-FLIGHT_LIFT_CAP, FLIGHT_LIFT_CAP);
        let world_from_body = self.sim.world_from_body();
        reach_swing_feet(action, self.h, &self.legs, &world_from_body, lift);
    }

    /// What the policy does in physics step `s` of frame `t`.
    fn act(
        &self,
        t: usize,
        s: usize,
        reference_com: Vec3,
        policy: &mut dyn Policy,
    ) -> Result<Action> {
        let seg = self.seg;
        let pose = self.sim.pose();
        let (root_linear, root_angular) = self.sim.root_velocity();
        let obs = Observation {
            humanoid: self.h,
            frame: t,
            substep: s,
            pose: &pose,
            root_com: self.sim.root_com(),
            root_linear,
            root_angular,
            reference: &seg.frames[t],
            reference_velocity: &seg.velocities[t],
            reference_com,
            contacts: seg.contacts.map(|c| c.frame(seg.offset + t)),
            contacts_ahead: seg.contacts.map_or(&[], |c| {
                c.flags
                    .get((seg.offset + t + 1) * c.points..)
                    .unwrap_or(&[])
            }),
            mass: self.mass,
            fps: seg.fps,
        };
        let action = policy.act(&obs);
        if action.targets.len() != pose.joints.len()
            || action.target_rates.len() != pose.joints.len()
        {
            return Err(SimError::Invalid(
                "policy returned the wrong number of joint targets".into(),
            ));
        }
        Ok(action)
    }

    /// The action's forces on the body: PD targets on the joints, the root's wanted wrench
    /// through the stance legs, the rest as the residual within this step's limits (the flight
    /// budget too when `in_flight`), the weight of what is off the ground held by its joints.
    fn push(&mut self, action: &Action, in_flight: bool) {
        let cfg = self.cfg;
        self.sim.clear_forces();
        self.sim.drive_joints(&action.targets, &action.target_rates);
        // In flight the whole body falls together and nothing needs holding.
        if cfg.stance.hold_weight && !in_flight {
            let touching: Vec<usize> = self.ground.iter().map(|g| g.joint).collect();
            self.sim.hold_weight_off_ground(&touching);
        }
        let (want_force, want_torque) =
            self.sim
                .root_wrench_wanted(&action.root, &self.gains, self.dt);
        let com = self.sim.root_com();
        let share = stance::carry(
            &mut self.sim,
            &self.limbs,
            &self.ground,
            com,
            want_force,
            want_torque,
            &cfg.stance,
        );
        let scale = cfg.residual_scale(
            (action.root.com - com).length(),
            rotation_error(action.root.rot, self.sim.pose_root_rot()).length(),
        );
        let mut step_limits = self.limits.scaled(scale);
        if stance::a_foot_stands(&self.limbs, &self.ground, self.mass * GRAVITY, &cfg.stance) {
            step_limits.horizontal = step_limits.horizontal.min(self.stance_horizontal);
        }
        if in_flight {
            step_limits = step_limits.with_force_cap(cfg.flight_fraction * self.mass * GRAVITY);
        }
        // The upper body lends a moment in stance only: in the air it would only turn the
        // landing posture away from the reference's.
        let lent = if in_flight {
            Vec3::ZERO
        } else {
            let left = want_torque - share.torque;
            stance::lend_moment(&mut self.sim, &self.trunk, left, &cfg.stance)
        };
        self.sim.apply_residual(
            want_force - share.force,
            want_torque - share.torque - lent,
            &step_limits,
        );
    }

    /// One physics step's residual (`force`, `torque`) and ground forces added to the sums
    /// (`in_flight`: the step began with no body on the ground).
    fn account(&mut self, force: Vec3, torque: Vec3, in_flight: bool, steps: &mut FrameSteps) {
        let dt = self.dt;
        let ground_force: Vec3 = self.ground.iter().map(|g| g.force).sum();
        let mg = self.mass * GRAVITY;
        let totals = &mut self.totals;
        totals.force_mg += (force.length() / mg) as f64;
        totals.torque += torque.length() as f64;
        totals.ground_impulse += (ground_force.length() * dt) as f64;
        totals.residual_impulse += (force.length() * dt) as f64;
        totals.residual_torque_impulse += (torque.length() * dt) as f64;
        totals.steps += 1;
        steps.residual_mg += force.length() / mg;
        steps.forces.add(force, torque, &self.ground);
        let report = &mut self.report;
        report.residual_force_max = report.residual_force_max.max(force.length() / mg);
        report.residual_up_max = report.residual_up_max.max(force.y / mg);
        report.residual_torque_max = report.residual_torque_max.max(torque.length());
        if in_flight {
            report.flight_steps += 1;
            report.residual_flight_max = report.residual_flight_max.max(force.length() / mg);
        }
        report.physics_steps += 1;
    }

    /// Whether the body fell or was lost (see the module docs): blown up, not finite, too far
    /// from the root target `last_target` for its posture, turned too far, or its head too low.
    fn fallen(&self, pose: &Pose, target: &Pose, last_target: Vec3) -> bool {
        let cfg = self.cfg;
        let posture = head_above_lowest(self.h, pose);
        let reach = cfg.reset_reach(posture, self.standing);
        let com = self.sim.root_com();
        self.sim.blown_up()
            || !pose.root_pos.is_finite()
            || glam::Vec2::new(com.x - last_target.x, com.z - last_target.z).length() > reach
            || rotation_error(target.root_rot, pose.root_rot).length() > cfg.reset_angle
            || posture < head_above_lowest(self.h, target) - cfg.reset_head_drop
    }

    /// A new character at frame `t`'s reference: out of the ground, but in the air if it flies
    /// (docs/decisions.md, "Reset lifted"), at a part of its velocity; the reset counted.
    fn reset(&mut self, t: usize, policy: &mut dyn Policy) -> Result<Pose> {
        let cfg = self.cfg;
        self.sim = SimCharacter::new(self.h, cfg.sim.clone())?;
        self.sim.set_state(
            &lifted(self.h, &self.seg.frames[t]),
            &self.seg.velocities[t].scaled(cfg.reset_velocity_scale),
        )?;
        policy.reset();
        self.report.reset_frames.push(self.seg.offset + t);
        self.ground.clear();
        self.airborne = 0;
        Ok(self.sim.pose())
    }

    /// Frame `t`'s pose and figures recorded; an error if the pose is not finite.
    fn record(&mut self, t: usize, pose: Pose, steps: FrameSteps) -> Result<()> {
        let report = &mut self.report;
        report
            .residual_mg
            .push(steps.residual_mg / self.cfg.sim.substeps as f32);
        report.forces.push(steps.forces.mean(self.sim.root_com()));
        let finite = pose.root_pos.is_finite()
            && pose.root_rot.is_finite()
            && pose.joints.iter().all(|j| match j {
                JointValue::Rot(q) => q.is_finite(),
                JointValue::Angle(a) => a.is_finite(),
            });
        if !finite {
            return Err(SimError::Invalid(format!(
                "projection: the simulation produced NaN at frame {}",
                self.seg.offset + t
            )));
        }
        report
            .tracking_error_mm
            .push(pose_distance(self.h, &pose, &self.seg.frames[t]) * 1000.0);
        report
            .contacts
            .push(self.sim.ground_contacts().min(u16::MAX as usize) as u16);
        self.out.push(pose);
        Ok(())
    }

    /// The poses and the report with its means and shares.
    fn finish(self) -> (Vec<Pose>, ProjectionReport) {
        let mut report = self.report;
        let totals = self.totals;
        let n = self.seg.frames.len();
        report.resets = report.reset_frames.len();
        report.mean_tracking_error_mm = report.tracking_error_mm.iter().sum::<f32>() / n as f32;
        if totals.steps > 0 {
            report.residual_force_mean = (totals.force_mg / totals.steps as f64) as f32;
            report.residual_torque_mean = (totals.torque / totals.steps as f64) as f32;
        }
        report.ground_impulse = totals.ground_impulse as f32;
        report.residual_impulse = totals.residual_impulse as f32;
        report.residual_torque_impulse = totals.residual_torque_impulse as f32;
        report.set_shares(
            totals.residual_impulse,
            totals.residual_torque_impulse,
            totals.ground_impulse,
        );
        (self.out, report)
    }
}

/// Per frame: the height of the lowest sole point (infinite for a humanoid without soles).
fn lowest_soles(h: &Humanoid, frames: &[Pose]) -> Vec<f32> {
    let soles = crate::contact::sole_points(h);
    frames
        .iter()
        .map(|f| {
            let at = crate::contact::sole_positions(h, &soles, f);
            at.iter().map(|p| p.y).fold(f32::INFINITY, f32::min)
        })
        .collect()
}
