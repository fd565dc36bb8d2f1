//! The simulated humanoid in rapier3d: a multibody built from the [`Humanoid`] asset.
//!
//! - One dynamic rigid body per joint; the root is a free-floating multibody base, every other
//!   joint a multibody joint (spherical, revolute with its limits, or fixed) with contacts between
//!   jointed neighbours disabled. Self-collision between other bodies is off as well: the humanoid
//!   collides with the ground only (with self-collision between non-neighbour links, DeepMimic's punch
//!   clip fell in an early tracking experiment).
//! - Masses, centres of mass and inertia from the asset ([`crate::humanoid::Body::inertia_about_com`]);
//!   colliders are massless. The pelvis body's origin sits at its centre of mass, because rapier
//!   integrates the free root's linear velocity at the body origin.
//! - The ground: the half-space `y <= 0`, friction 0.9, no restitution; gravity 9.81 m/s^2 down.
//! - Joints are driven by implicit PD springs (rapier puts `dt^2 k` on the mass-matrix diagonal, so
//!   they are stable at any gain): per axis the spring's rest position is re-linearised every
//!   physics step to `rest = q + e + (k_d / k_p) qdot_ref`, where `e` is the error to the target
//!   (`log(q_target q^-1)` for spherical joints, in the parent frame where rapier's generalised
//!   velocities live; `theta_target - theta` for revolute ones) and the last term is velocity
//!   feed-forward folded into the spring, since the implicit damper pulls toward zero velocity.
//! - The root gets a bounded residual wrench from [`SimCharacter::apply_residual`], an explicit
//!   force recomputed every physics step (see [`crate::physics::projection`] for the budget), and
//!   the legs joint torques from [`SimCharacter::add_joint_torque`] ([`crate::physics::stance`]).
//!   What the ground did is read back from rapier's contacts ([`SimCharacter::ground_forces`]).

use glam::{Quat, Vec3};
use rapier3d::prelude::*;

use crate::error::{Result, SimError};
use crate::humanoid::{Geometry, Humanoid, Iso3, JointKind};
use crate::motion::{JointValue, Pose};

/// Physics settings of the simulated character.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSettings {
    /// Physics steps per control step (one control step per motion frame). 6 by measurement: the
    /// walk family's mean tracking error was 40 mm at 4, 23 mm at 6, 21 mm at 8, and cost grows
    /// linearly with it.
    pub substeps: usize,
    /// Solver iterations per physics step.
    pub solver_iterations: usize,
    /// Ground and body friction coefficient.
    pub friction: f32,
    /// Scale applied to every joint's PD gains.
    pub gain_scale: f32,
    /// Solve each step's free accelerations with rapier's semi-implicit gyroscopic and Coriolis
    /// terms in the mass matrix (`true`) or with the plain augmented mass matrix
    /// `J^T M J + dt D + dt^2 K` and those forces explicit (`false`, the default; vendored
    /// rapier's `Multibody::set_implicit_coriolis`). rapier's energy guard threw the
    /// semi-implicit solve away and re-solved with the plain matrix in about 552 of the 714
    /// steps of a 4 s walk, so its second matrix and factorization were mostly wasted: `false`
    /// measured -24.5 % of a projection's instructions (docs/model.md, the sampler's speed).
    pub implicit_coriolis: bool,
}

/// The most physics substeps per frame, and the most solver iterations per substep.
pub const MAX_SUBSTEPS: usize = 64;

impl SimSettings {
    /// An error (one line) unless the substeps and solver iterations are 1 to [`MAX_SUBSTEPS`],
    /// the friction 0 to 10 and the gain scale more than 0 and at most 100.
    pub fn validate(&self) -> Result<()> {
        let steps = 1..=MAX_SUBSTEPS;
        if !steps.contains(&self.substeps) || !steps.contains(&self.solver_iterations) {
            return Err(SimError::Invalid(format!(
                "substeps and solver iterations must be 1 to {MAX_SUBSTEPS}, got {} and {}",
                self.substeps, self.solver_iterations
            )));
        }
        if !(0.0..=10.0).contains(&self.friction) {
            return Err(SimError::Invalid(format!(
                "friction must be 0 to 10, got {}",
                self.friction
            )));
        }
        if !(self.gain_scale > 0.0 && self.gain_scale <= 100.0) {
            return Err(SimError::Invalid(format!(
                "the gain scale must be more than 0 and at most 100, got {}",
                self.gain_scale
            )));
        }
        Ok(())
    }
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            substeps: 6,
            solver_iterations: 1,
            friction: 0.9,
            gain_scale: 1.0,
            implicit_coriolis: false,
        }
    }
}

/// Proportional and derivative gain of one joint (N m / rad, N m s / rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdGains {
    /// Stiffness `k_p`.
    pub kp: f32,
    /// Damping `k_d`.
    pub kd: f32,
}

/// The PD gains of a joint, scaled to what it moves and carries: ten times DeepMimic's gains for
/// this character (chest 1000/100, neck 100/10, hip 500/50, knee 500/50, ankle 400/40, shoulder
/// 400/40, elbow 300/30, `k_p`/`k_d`; its `humanoid3d` character file), which grow with the mass a
/// joint moves or supports. Joints of other names get `k_p = 100 m_subtree`, `k_d = k_p / 10`
/// (before the factor). The factor 10 is measured (`physdiff project-clips`, walk family, 6
/// substeps): x5 gave 29 mm mean tracking error, x10 23 mm, x20 25 mm; the springs are implicit, so
/// stiffness costs no stability.
pub(crate) fn default_gains(h: &Humanoid, joint: usize) -> PdGains {
    let name = h.joints()[joint].name.as_str();
    let base = name
        .trim_start_matches("left_")
        .trim_start_matches("right_");
    let kp = match base {
        "chest" => 1000.0,
        "neck" => 100.0,
        "hip" => 500.0,
        "knee" => 500.0,
        "ankle" => 400.0,
        "shoulder" => 400.0,
        "elbow" => 300.0,
        _ => 100.0 * subtree_mass(h, joint),
    };
    PdGains {
        kp: 10.0 * kp,
        kd: kp,
    }
}

/// Mass (kg) of a joint's body and everything below it.
pub(crate) fn subtree_mass(h: &Humanoid, joint: usize) -> f32 {
    let mut total = 0.0;
    for (i, j) in h.joints().iter().enumerate() {
        let mut k = Some(i);
        while let Some(x) = k {
            if x == joint {
                total += j.body.mass;
                break;
            }
            k = h.joints()[x].parent;
        }
    }
    total
}

/// Velocities of a pose: the root's linear (world, of the joint origin) and angular (world)
/// velocity, and per animated joint its rate (parent-frame angular velocity for spherical joints,
/// angle rate for revolute ones, in the first component).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseVelocity {
    /// Root joint origin velocity (m/s, world).
    pub root_linear: Vec3,
    /// Root angular velocity (rad/s, world).
    pub root_angular: Vec3,
    /// Per animated joint: angular velocity in the parent frame, or `(theta_dot, 0, 0)`.
    pub joints: Vec<Vec3>,
}

impl PoseVelocity {
    /// All zero for `n` animated joints.
    pub fn zero(n: usize) -> Self {
        Self {
            root_linear: Vec3::ZERO,
            root_angular: Vec3::ZERO,
            joints: vec![Vec3::ZERO; n],
        }
    }

    /// Every velocity times `s`: `(s v_root, s w_root, s w_j)`.
    pub fn scaled(&self, s: f32) -> Self {
        Self {
            root_linear: self.root_linear * s,
            root_angular: self.root_angular * s,
            joints: self.joints.iter().map(|&w| w * s).collect(),
        }
    }
}

/// `x` scaled down to norm `max` when it is longer (`x max / |x|`); zero when not finite.
pub(crate) fn clip_norm(x: Vec3, max: f32) -> Vec3 {
    let n = x.length();
    if !x.is_finite() {
        Vec3::ZERO
    } else if n > max && n > 0.0 {
        x * (max / n)
    } else {
        x
    }
}

/// `log(a b^-1)` as a rotation vector (shortest path): the rotation that takes `b` to `a`, applied
/// on the left.
pub(crate) fn rotation_error(a: Quat, b: Quat) -> Vec3 {
    let mut d = a * b.inverse();
    if d.w < 0.0 {
        d = -d;
    }
    let (axis, angle) = d.normalize().to_axis_angle();
    if angle.is_finite() && axis.is_finite() {
        axis * angle
    } else {
        Vec3::ZERO
    }
}

/// Central finite-difference velocity of frame `t` of `frames` at `fps` (one-sided at the ends).
pub fn finite_difference_velocity(frames: &[Pose], t: usize, fps: f32) -> PoseVelocity {
    let n = frames.len();
    if n < 2 {
        return PoseVelocity::zero(frames.first().map_or(0, |f| f.joints.len()));
    }
    let (a, b) = (t.saturating_sub(1), (t + 1).min(n - 1));
    let dt = (b - a) as f32 / fps;
    let (pa, pb) = (&frames[a], &frames[b]);
    PoseVelocity {
        root_linear: (pb.root_pos - pa.root_pos) / dt,
        root_angular: rotation_error(pb.root_rot, pa.root_rot) / dt,
        joints: pa
            .joints
            .iter()
            .zip(&pb.joints)
            .map(|(x, y)| match (x, y) {
                (JointValue::Rot(qa), JointValue::Rot(qb)) => rotation_error(*qb, *qa) / dt,
                (JointValue::Angle(xa), JointValue::Angle(xb)) => {
                    Vec3::new((xb - xa) / dt, 0.0, 0.0)
                }
                _ => Vec3::ZERO,
            })
            .collect(),
    }
}

/// The rapier world holding one humanoid and the ground.
pub struct SimCharacter {
    world: PhysicsWorld,
    humanoid: Humanoid,
    settings: SimSettings,
    /// Rigid body of each joint (a fixed joint shares its parent's).
    bodies: Vec<RigidBodyHandle>,
    /// Per joint, its frame in its rigid body's frame (`rigidbody_from_joint`).
    frames: Vec<Iso3>,
    /// Multibody link id of each joint.
    links: Vec<usize>,
    /// Per animated joint (slot), its joint index.
    slots: Vec<usize>,
    /// Gains per animated joint.
    gains: Vec<PdGains>,
    /// The pelvis body's origin in its joint frame (its centre of mass).
    root_com: Vec3,
    /// The ground's collider.
    ground: ColliderHandle,
    /// The joint torques on the pelvis body this step ([`SimCharacter::add_joint_torque`]).
    legs_on_root: Vec3,
    /// Each humanoid collider and the joint whose body it belongs to.
    collider_joint: Vec<(ColliderHandle, usize)>,
}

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

/// The ground's force on one body in the last physics step ([`SimCharacter::ground_forces`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundForce {
    /// The joint whose body it is.
    pub joint: usize,
    /// Contact force on the body (N, world).
    pub force: Vec3,
    /// Centre of pressure (world, m).
    pub cop: Vec3,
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

impl std::fmt::Debug for SimCharacter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimCharacter")
            .field("joints", &self.bodies.len())
            .field("settings", &self.settings)
            .finish()
    }
}

fn pose_of(t: Iso3) -> rapier3d::math::Pose {
    rapier3d::math::Pose::from_parts(t.translation, t.rotation)
}

fn mass_properties(com: Vec3, mass: f32, inertia: glam::Mat3) -> MassProperties {
    use rapier3d::na;
    let m = na::Matrix3::from_fn(|r, c| inertia.col(c)[r]);
    let eig = m.symmetric_eigen();
    let mut rot = eig.eigenvectors;
    if rot.determinant() < 0.0 {
        rot.column_mut(2).neg_mut();
    }
    let cols = [0, 1, 2].map(|c| Vec3::new(rot[(0, c)], rot[(1, c)], rot[(2, c)]));
    let frame = Quat::from_mat3(&glam::Mat3::from_cols(cols[0], cols[1], cols[2])).normalize();
    let principal = Vec3::new(eig.eigenvalues[0], eig.eigenvalues[1], eig.eigenvalues[2])
        .max(Vec3::splat(1e-6));
    MassProperties::with_principal_inertia_frame(com, mass, principal, frame)
}

impl SimCharacter {
    /// Builds the world for humanoid `h` (see the module docs).
    pub fn new(h: &Humanoid, settings: SimSettings) -> Result<Self> {
        settings.validate()?;
        let mut world = PhysicsWorld::new();
        world.gravity = Vec3::new(0.0, -super::gravity::GRAVITY, 0.0);
        world.integration_parameters.num_solver_iterations = settings.solver_iterations;
        // rapier lets contacts sink by 5 mm by default; the metrics' tolerance band is 5 mm.
        world.integration_parameters.normalized_allowed_linear_error = 0.0005;
        let body_group =
            InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
        let ground_group =
            InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);
        let ground_body = world.bodies.insert(RigidBodyBuilder::fixed());
        let ground = world.colliders.insert_with_parent(
            ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Y))
                .friction(settings.friction)
                .restitution(0.0)
                .collision_groups(ground_group),
            ground_body,
            &mut world.bodies,
        );
        let root_com = h.joints()[0].body.com;
        // Fixed joints (DeepMimic's wrists) are merged into their parent's rigid body: they add
        // links without degrees of freedom, and the mass matrix costs per link.
        let n = h.joints().len();
        let mut owner = vec![0usize; n];
        let mut frames = vec![Iso3::IDENTITY; n];
        for (i, j) in h.joints().iter().enumerate() {
            match (i, j.kind, j.parent) {
                (0, _, _) => frames[0] = Iso3::new(Quat::IDENTITY, -root_com),
                (_, JointKind::Fixed, Some(p)) => {
                    owner[i] = owner[p];
                    frames[i] = frames[p] * Iso3::new(Quat::IDENTITY, j.offset);
                }
                _ => owner[i] = i,
            }
        }
        let mut handles: Vec<Option<RigidBodyHandle>> = vec![None; n];
        for i in 0..n {
            if owner[i] != i {
                continue;
            }
            let mut mprops = MassProperties::default();
            for (k, jk) in h
                .joints()
                .iter()
                .enumerate()
                .filter(|(k, _)| owner[*k] == i)
            {
                mprops += mass_properties(jk.body.com, jk.body.mass, jk.body.inertia_about_com())
                    .transform_by(&pose_of(frames[k]));
            }
            let rb = RigidBodyBuilder::dynamic()
                .additional_mass_properties(mprops)
                .can_sleep(false)
                .linear_damping(0.0)
                .angular_damping(0.0);
            handles[i] = Some(world.bodies.insert(rb));
        }
        let mut bodies = Vec::with_capacity(n);
        let mut collider_joint = Vec::new();
        for (i, j) in h.joints().iter().enumerate() {
            let handle =
                handles[owner[i]].ok_or_else(|| SimError::Invalid("body ownership".into()))?;
            for s in &j.body.shapes {
                let shape = match s.geometry {
                    Geometry::Sphere { radius } => ColliderBuilder::ball(radius),
                    Geometry::Capsule {
                        radius,
                        half_height,
                    } => ColliderBuilder::capsule_y(half_height, radius),
                    Geometry::Cuboid { half_extents } => {
                        ColliderBuilder::cuboid(half_extents.x, half_extents.y, half_extents.z)
                    }
                };
                let local = frames[i] * s.body_from_shape;
                let c = world.colliders.insert_with_parent(
                    shape
                        .position(pose_of(local))
                        .density(0.0)
                        .friction(settings.friction)
                        .restitution(0.0)
                        .collision_groups(body_group),
                    handle,
                    &mut world.bodies,
                );
                collider_joint.push((c, i));
            }
            bodies.push(handle);
        }
        for (i, j) in h.joints().iter().enumerate().skip(1) {
            if owner[i] != i {
                continue;
            }
            let p = j
                .parent
                .ok_or_else(|| SimError::Invalid(format!("joint {} has no parent", j.name)))?;
            let anchor = frames[p].transform_point(j.offset);
            let joint: GenericJoint = match j.kind {
                JointKind::Spherical => SphericalJointBuilder::new()
                    .local_anchor1(anchor)
                    .local_anchor2(Vec3::ZERO)
                    .contacts_enabled(false)
                    .into(),
                JointKind::Revolute { axis, lower, upper } => {
                    let mut b = RevoluteJointBuilder::new(axis)
                        .local_anchor1(anchor)
                        .local_anchor2(Vec3::ZERO)
                        .contacts_enabled(false);
                    if lower.is_finite() && upper.is_finite() {
                        b = b.limits([lower, upper]);
                    }
                    b.into()
                }
                JointKind::Fixed | JointKind::Free => {
                    return Err(SimError::Invalid(format!(
                        "joint {}: unexpected kind",
                        j.name
                    )));
                }
            };
            world
                .multibody_joints
                .insert(bodies[p], bodies[i], joint, true)
                .ok_or_else(|| SimError::Invalid(format!("rapier refused joint {}", j.name)))?;
        }
        let mut links = Vec::with_capacity(bodies.len());
        for b in &bodies {
            let link = world
                .multibody_joints
                .rigid_body_link(*b)
                .ok_or_else(|| SimError::Invalid("body not in the multibody".into()))?;
            links.push(link.id);
        }
        let slots = h.motion_joints().to_vec();
        let gains = slots
            .iter()
            .map(|&j| {
                let g = default_gains(h, j);
                PdGains {
                    kp: g.kp * settings.gain_scale,
                    kd: g.kd * settings.gain_scale,
                }
            })
            .collect();
        let mut sim = Self {
            world,
            humanoid: h.clone(),
            settings,
            bodies,
            frames,
            links,
            slots,
            gains,
            root_com,
            ground,
            legs_on_root: Vec3::ZERO,
            collider_joint,
        };
        // No damping on the free root (rapier adds 0.1 on every angular DOF by default).
        let implicit_coriolis = sim.settings.implicit_coriolis;
        if let Some(mb) = sim.multibody_mut() {
            for d in 0..6 {
                mb.damping_mut()[d] = 0.0;
            }
            mb.set_implicit_coriolis(implicit_coriolis);
        }
        Ok(sim)
    }

    /// The settings it was built with.
    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    /// The humanoid it simulates.
    pub fn humanoid(&self) -> &Humanoid {
        &self.humanoid
    }

    /// The PD gains per animated joint.
    pub fn gains(&self) -> &[PdGains] {
        &self.gains
    }

    fn multibody_mut(&mut self) -> Option<&mut Multibody> {
        let link = self
            .world
            .multibody_joints
            .rigid_body_link(self.bodies[0])?;
        let index = link.multibody;
        self.world.multibody_joints.get_multibody_mut(index)
    }

    fn multibody(&self) -> Option<&Multibody> {
        let link = self
            .world
            .multibody_joints
            .rigid_body_link(self.bodies[0])?;
        self.world.multibody_joints.get_multibody(link.multibody)
    }

    /// Total mass (kg).
    pub fn mass(&self) -> f32 {
        self.humanoid.total_mass()
    }

    /// Puts the character exactly in `pose` with velocities `vel` (the reference's, for a start or a
    /// reset): the root body is placed, joint coordinates are displaced to the pose, forward
    /// kinematics updates the links and bodies, then the generalised velocities are set.
    pub fn set_state(&mut self, pose: &Pose, vel: &PoseVelocity) -> Result<()> {
        let root_com = self.root_com;
        let root_world =
            Iso3::new(pose.root_rot, pose.root_pos) * Iso3::new(Quat::IDENTITY, root_com);
        let root = self.bodies[0];
        if let Some(rb) = self.world.bodies.get_mut(root) {
            rb.set_position(pose_of(root_world), true);
        }
        let links = self.links.clone();
        let slots = self.slots.clone();
        let kinds: Vec<JointKind> = self.humanoid.joints().iter().map(|j| j.kind).collect();
        let world = &mut self.world;
        let link = world
            .multibody_joints
            .rigid_body_link(root)
            .ok_or_else(|| SimError::Invalid("no multibody".into()))?;
        let index = link.multibody;
        let mb = world
            .multibody_joints
            .get_multibody_mut(index)
            .ok_or_else(|| SimError::Invalid("no multibody".into()))?;
        mb.forward_kinematics(&world.bodies, true);
        let ndofs = mb.ndofs();
        let mut disp = vec![0.0f32; ndofs];
        for (k, &ji) in slots.iter().enumerate() {
            let l = mb
                .link(links[ji])
                .ok_or_else(|| SimError::Invalid("missing link".into()))?;
            let at = l.assembly_id();
            match (pose.joints[k], kinds[ji]) {
                (JointValue::Rot(q), _) => {
                    let e = rotation_error(q, l.joint.joint_rot());
                    disp[at..at + 3].copy_from_slice(&e.to_array());
                }
                (JointValue::Angle(a), JointKind::Revolute { .. }) => {
                    disp[at] = a - l.joint.coords()[3]
                }
                _ => {}
            }
        }
        mb.apply_displacements(&disp);
        mb.forward_kinematics(&world.bodies, false);
        mb.update_rigid_bodies(&mut world.bodies, false);
        // Velocities: the root's at its body origin (the centre of mass), then every joint's.
        let com_world = pose.root_rot * root_com;
        let mut v = vec![0.0f32; ndofs];
        let lin = vel.root_linear + vel.root_angular.cross(com_world);
        v[0..3].copy_from_slice(&lin.to_array());
        v[3..6].copy_from_slice(&vel.root_angular.to_array());
        for (k, &ji) in slots.iter().enumerate() {
            let l = mb
                .link(links[ji])
                .ok_or_else(|| SimError::Invalid("missing link".into()))?;
            let at = l.assembly_id();
            match kinds[ji] {
                JointKind::Spherical => v[at..at + 3].copy_from_slice(&vel.joints[k].to_array()),
                JointKind::Revolute { .. } => v[at] = vel.joints[k].x,
                _ => {}
            }
        }
        mb.generalized_velocity_mut().copy_from_slice(&v);
        for b in &self.bodies {
            if let Some(rb) = world.bodies.get_mut(*b) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        Ok(())
    }

    /// The simulated pose, read back from rapier: root from the pelvis body, spherical joints as
    /// `q_parent^-1 q_child` of the body rotations, revolute joints from their coordinate.
    pub fn pose(&self) -> Pose {
        let rot = |i: usize| {
            self.world
                .bodies
                .get(self.bodies[i])
                .map_or(Quat::IDENTITY, |b| b.position().rotation)
        };
        let root = self
            .world
            .bodies
            .get(self.bodies[0])
            .map_or(rapier3d::math::Pose::IDENTITY, |b| *b.position());
        let root_pos = root.translation - root.rotation * self.root_com;
        let mb = self.multibody();
        let joints = self
            .slots
            .iter()
            .map(|&ji| match self.humanoid.joints()[ji].kind {
                JointKind::Revolute { .. } => JointValue::Angle(
                    mb.and_then(|m| m.link(self.links[ji]))
                        .map_or(0.0, |l| l.joint.coords()[3]),
                ),
                _ => {
                    let p = self.humanoid.joints()[ji].parent.unwrap_or(0);
                    JointValue::Rot((rot(p).inverse() * rot(ji)).normalize())
                }
            })
            .collect();
        Pose {
            root_pos,
            root_rot: root.rotation.normalize(),
            joints,
        }
    }

    /// Every body's world transform as rapier has it (`world_from_body`, joint frames as in
    /// [`crate::fk::forward_kinematics`]).
    pub fn world_from_body(&self) -> Vec<Iso3> {
        self.bodies
            .iter()
            .zip(&self.frames)
            .map(|(b, frame)| {
                let p = self
                    .world
                    .bodies
                    .get(*b)
                    .map_or(rapier3d::math::Pose::IDENTITY, |rb| *rb.position());
                Iso3::new(p.rotation, p.translation) * *frame
            })
            .collect()
    }

    /// Root (pelvis centre of mass) linear and angular velocity, world frame.
    pub fn root_velocity(&self) -> (Vec3, Vec3) {
        self.world
            .bodies
            .get(self.bodies[0])
            .map_or((Vec3::ZERO, Vec3::ZERO), |b| (b.linvel(), b.angvel()))
    }

    /// Rotation of the pelvis (world).
    pub fn pose_root_rot(&self) -> Quat {
        self.world
            .bodies
            .get(self.bodies[0])
            .map_or(Quat::IDENTITY, |b| b.position().rotation)
    }

    /// Root position of the pelvis centre of mass (world).
    pub fn root_com(&self) -> Vec3 {
        self.world
            .bodies
            .get(self.bodies[0])
            .map_or(Vec3::ZERO, |b| b.position().translation)
    }

    /// Sets every animated joint's PD target (pose and feed-forward velocity) for the next step.
    pub fn drive_joints(&mut self, targets: &[JointValue], target_rates: &[Vec3]) {
        let Some(link) = self.world.multibody_joints.rigid_body_link(self.bodies[0]) else {
            return;
        };
        let index = link.multibody;
        let Some(mb) = self.world.multibody_joints.get_multibody_mut(index) else {
            return;
        };
        for (k, &ji) in self.slots.iter().enumerate() {
            let g = self.gains[k];
            let lead = g.kd / g.kp.max(1e-6);
            let Some(l) = mb.link_mut(self.links[ji]) else {
                continue;
            };
            let at = l.assembly_id();
            let coords = l.joint.coords();
            let n = match targets[k] {
                JointValue::Rot(q) => {
                    let e = rotation_error(q, l.joint.joint_rot());
                    for a in 0..3 {
                        l.joint.set_spring(
                            3 + a,
                            g.kp,
                            coords[3 + a] + e[a] + lead * target_rates[k][a],
                        );
                    }
                    3
                }
                JointValue::Angle(x) => {
                    l.joint.set_spring(3, g.kp, x + lead * target_rates[k].x);
                    1
                }
            };
            let damping = mb.damping_mut();
            for d in 0..n {
                damping[at + d] = g.kd;
            }
        }
    }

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
    pub fn root_wrench_wanted(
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
    pub fn apply_residual(&mut self, force: Vec3, torque: Vec3, limits: &RootLimits) {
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
    pub fn applied_root_residual(&self) -> (Vec3, Vec3) {
        self.world
            .bodies
            .get(self.bodies[0])
            .map_or((Vec3::ZERO, Vec3::ZERO), |rb| {
                (rb.user_force(), rb.user_torque() - self.legs_on_root)
            })
    }

    /// Clears every user force and torque: call once before the forces of a physics step.
    pub fn clear_forces(&mut self) {
        for b in &self.bodies {
            if let Some(rb) = self.world.bodies.get_mut(*b) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        self.legs_on_root = Vec3::ZERO;
    }

    /// A joint torque `tau` (world frame) for the next step: `+tau` on the parent's body, `-tau`
    /// on the joint's own (an actuator between the two, adding nothing to the body's momentum).
    /// A revolute joint takes only the component along its axis; the joint carries the rest.
    pub fn add_joint_torque(&mut self, joint: usize, tau: Vec3) {
        let Some(parent) = self.humanoid.joints().get(joint).and_then(|j| j.parent) else {
            return;
        };
        let (child, parent) = (self.bodies[joint], self.bodies[parent]);
        if child == parent || !tau.is_finite() {
            return;
        }
        let tau = match self.humanoid.joints()[joint].kind {
            JointKind::Revolute { axis, .. } => {
                let rot = self
                    .world
                    .bodies
                    .get(child)
                    .map_or(Quat::IDENTITY, |b| b.position().rotation);
                let a = (rot * self.frames[joint].rotation * axis).normalize_or_zero();
                a * tau.dot(a)
            }
            JointKind::Spherical => tau,
            _ => return,
        };
        if let Some(rb) = self.world.bodies.get_mut(parent) {
            rb.add_torque(tau, true);
        }
        if parent == self.bodies[0] {
            self.legs_on_root += tau;
        }
        if let Some(rb) = self.world.bodies.get_mut(child) {
            rb.add_torque(-tau, true);
        }
    }

    /// What the ground did in the last step, per joint whose body touched it: the contact force
    /// on the body (world, N: normal impulses along the normal plus the friction impulses, over
    /// `dt`) and its centre of pressure (the contact points weighted by their normal impulse).
    pub fn ground_forces(&self, dt: f32) -> Vec<GroundForce> {
        let mut out: Vec<GroundForce> = Vec::new();
        if dt <= 0.0 {
            return out;
        }
        for pair in self.world.narrow_phase.contact_pairs_with(self.ground) {
            let (other, ground_first) = if pair.collider1 == self.ground {
                (pair.collider2, true)
            } else {
                (pair.collider1, false)
            };
            let Some(&(_, joint)) = self.collider_joint.iter().find(|(c, _)| *c == other) else {
                continue;
            };
            let Some(col) = self.world.colliders.get(other) else {
                continue;
            };
            let pos = col.position();
            let (mut force, mut cop, mut weight) = (Vec3::ZERO, Vec3::ZERO, 0.0f32);
            for m in pair.solver_manifolds() {
                // The normal points from collider 1 to collider 2; the body is pushed away from
                // the ground, and friction on it is the opposite of what the ground gets.
                let n = if ground_first {
                    m.data.normal
                } else {
                    -m.data.normal
                };
                for p in &m.points {
                    let local = if ground_first { p.local_p2 } else { p.local_p1 };
                    let imp = p.data.impulse.max(0.0);
                    let t = p.data.warmstart_tangent_world;
                    let t = if ground_first { -t } else { t };
                    force += n * imp + t;
                    cop += pos.transform_point(local) * imp;
                    weight += imp;
                }
            }
            if weight <= 0.0 {
                continue;
            }
            let f = force / dt;
            let c = cop / weight;
            if !(f.is_finite() && c.is_finite()) {
                continue;
            }
            match out.iter_mut().find(|g| g.joint == joint) {
                Some(g) => {
                    let w = g.force.y.max(0.0) + f.y.max(0.0);
                    if w > 0.0 {
                        g.cop = (g.cop * g.force.y.max(0.0) + c * f.y.max(0.0)) / w;
                    }
                    g.force += f;
                }
                None => out.push(GroundForce {
                    joint,
                    force: f,
                    cop: c,
                }),
            }
        }
        out.sort_by_key(|g| g.joint);
        out
    }

    /// One physics step of `dt` seconds.
    pub fn step(&mut self, dt: f32) {
        self.world.integration_parameters.dt = dt;
        self.world.step();
    }

    /// Number of humanoid colliders touching the ground now.
    pub fn ground_contacts(&self) -> usize {
        self.world
            .narrow_phase
            .contact_pairs_with(self.ground)
            .filter(|p| p.has_any_active_contact())
            .count()
    }

    /// True when some body's state is not finite or absurdly fast (the simulation blew up).
    pub fn blown_up(&self) -> bool {
        self.bodies.iter().any(|b| {
            self.world.bodies.get(*b).is_none_or(|rb| {
                let p = rb.position().translation;
                !p.is_finite()
                    || !rb.linvel().is_finite()
                    || rb.linvel().length() > 100.0
                    || rb.angvel().length() > 500.0
            })
        })
    }
}
