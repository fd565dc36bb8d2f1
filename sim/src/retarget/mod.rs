//! Retargeting a BVH of any skeleton onto the humanoid, from joint positions.
//!
//! The zero pose of a foreign file (all channels 0) is often no pose at all (the Bandai-Namco
//! skeleton lays its spine along +X), so nothing here uses rotations relative to a rest pose.
//! Instead, per output frame (30 fps; source frames are interpolated linearly in position):
//!
//! 1. the source's forward kinematics ([`SourceMotion::world_positions`]) gives the world
//!    positions of the mapped joints, brought to metres ([`Units`]) and +Y up ([`UpAxis`]);
//! 2. every humanoid segment gets the world rotation `R` that points its bone exactly along the
//!    matching source bone and takes its twist from a neighbour: `R a_l = a_w` and `R b_l` as close
//!    to `b_w` as a rotation allows ([`align`]: `R = F(a_w, b_w) F(a_l, b_l)^T`, `F` the
//!    Gram-Schmidt frame of the two vectors). Pelvis: bone root -> chest, twist from the hip line;
//!    chest: bone chest -> neck (the whole source spine chain maps onto the one chest joint),
//!    twist from the shoulder line; head: the smallest rotation from the chest's; thigh and upper
//!    arm: their bone, twist from the hinge axis of the knee or elbow below;
//! 3. a hinge (knee, elbow) gets the angle between its two bones. Its world axis is
//!    `c + 0.002 max(0, 1 - |c| / 0.05) g` normalised, where `c = +-s (d_1 x d_2)` (`d_1`, `d_2`
//!    the two bone directions, `s` the sign of the middle of the joint's range) and `g` is the
//!    previous frame's axis made perpendicular to `d_1` (in the first frame the bend's own axis,
//!    or the parent segment's lateral axis if it bends less than 6 degrees). The sign of `c` is
//!    flipped to agree with `g` only while `|c| < 0.2`: a limb bent backwards by less than 11.5
//!    degrees is a hyperextension and keeps its twist, a larger bend is a bend in a new plane. So
//!    the bend alone decides the axis, `g` only where the limb is straight within 3 degrees. Then
//!    `theta = atan2(axis . (u x v), u . v)`, `u` the rest direction of the lower bone and `v` the
//!    source's lower bone in the upper segment's frame, clamped to the joint's limits; what the
//!    hinge cannot make (the angle between the source's lower bone and the realised one) is
//!    reported as the hinge loss;
//! 4. the foot points where the source's toe points, pitched by the toe's median elevation over
//!    the 20 % of frames where the foot is most planted (lowest toe and ankle heights above their
//!    minima plus 0.05 s times their speed), so a flat source foot is a flat humanoid foot,
//!    twist from the shin's hinge axis;
//! 5. the root is placed at the midpoint of the source's hips, the path scaled by the ratio of
//!    leg lengths (humanoid thigh + shin over the source's median), and the motion is put on the
//!    ground where its feet are planted, a rigid foot that would go under it at toe-off turned
//!    toward level instead ([`ground::ground_and_settle`]).

mod detect;
mod geometry;
mod ground;
pub mod map;
mod planted;
mod report;
mod solve;
mod source_points;
mod targets;

use glam::DVec3;
use serde::Serialize;

use crate::formats::bvh_source::SourceMotion;
use crate::humanoid::Humanoid;
use crate::motion::{Motion, MotionMeta, Pose, make_sign_continuous};
use crate::physics::metrics::{PhysicsMetrics, physics_metrics};
use ground::ground_and_settle;
pub use map::{ResolvedMap, SkeletonMap, detect_map};
use report::foot_slide_mm;
use solve::Solver;
use source_points::{resample, slot_joints};
use targets::Targets;

/// The frame rate of a retargeted motion.
pub(crate) const RETARGET_FPS: f64 = 30.0;

/// The length unit of a source file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// Millimetres.
    Mm,
    /// Centimetres.
    Cm,
    /// Metres.
    M,
    /// Inches.
    In,
}

impl Units {
    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            Units::Mm => 0.001,
            Units::Cm => 0.01,
            Units::M => 1.0,
            Units::In => 0.0254,
        }
    }

    /// `mm`, `cm`, `m` or `in`.
    pub fn parse(s: &str) -> Option<Units> {
        match s {
            "mm" => Some(Units::Mm),
            "cm" => Some(Units::Cm),
            "m" => Some(Units::M),
            "in" => Some(Units::In),
            _ => None,
        }
    }

    /// Its short name.
    pub fn name(self) -> &'static str {
        match self {
            Units::Mm => "mm",
            Units::Cm => "cm",
            Units::M => "m",
            Units::In => "in",
        }
    }
}

/// The up axis of a source file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum UpAxis {
    /// +Y up (the humanoid's convention).
    Y,
    /// +Z up; brought to +Y by `(x, y, z) -> (x, z, -y)`.
    Z,
}

impl UpAxis {
    /// `y` or `z`.
    pub fn parse(s: &str) -> Option<UpAxis> {
        match s {
            "y" | "Y" => Some(UpAxis::Y),
            "z" | "Z" => Some(UpAxis::Z),
            _ => None,
        }
    }

    fn to_y_up(self, v: DVec3) -> DVec3 {
        match self {
            UpAxis::Y => v,
            UpAxis::Z => DVec3::new(v.x, v.z, -v.y),
        }
    }
}

/// What the caller may decide instead of the detection.
#[derive(Debug, Clone, Default)]
pub struct RetargetOptions {
    /// The skeleton map (else detected from the joint names).
    pub map: Option<SkeletonMap>,
    /// The units (else detected from the body's height).
    pub units: Option<Units>,
    /// The up axis (else detected from where the head is relative to the feet).
    pub up: Option<UpAxis>,
}

/// How a retargeting went.
#[derive(Debug, Clone, Serialize)]
pub struct RetargetReport {
    /// The skeleton map used.
    pub map: String,
    /// The source's units, and whether they were detected.
    pub units: Units,
    /// Whether `units` was detected (else given).
    pub units_detected: bool,
    /// The source's up axis.
    pub up: UpAxis,
    /// Whether `up` was detected (else given).
    pub up_detected: bool,
    /// Joints (end sites not counted) in the source.
    pub source_joints: usize,
    /// Source joints that no humanoid joint stands for (fingers, toes, twist bones, a root bone).
    pub ignored_joints: usize,
    /// The source's frame rate and frame count.
    pub source_fps: f64,
    /// The source's frame count.
    pub source_frames: usize,
    /// The source body's height estimate (m): 1.254 x its median neck height above the ankles (the
    /// humanoid's ratio).
    pub source_height_m: f64,
    /// Humanoid leg length over the source's.
    pub leg_scale: f64,
    /// What the knees and elbows could not make (degrees, mean and max over frames and hinges).
    pub hinge_loss_mean_deg: f64,
    /// The max of the same.
    pub hinge_loss_max_deg: f64,
    /// Foot slide of the source's own foot joints (ankle, toe), scaled to the humanoid (mm/frame).
    pub source_foot_slide_mm: f64,
    /// The same measure on the retargeted ankles and toes.
    pub retargeted_foot_slide_mm: f64,
    /// The retargeted motion's physics metrics (penetrate, float, skate of the collision shapes).
    pub metrics: PhysicsMetrics,
}

impl RetargetReport {
    /// One line: map, units, up, scale, hinge loss, foot slide.
    pub fn summary(&self) -> String {
        format!(
            "retargeted with the {} map ({}{}, +{} up{}), leg scale {:.3}, hinge loss mean {:.1} max {:.1} deg, foot slide {:.1} -> {:.1} mm/frame, {} of {} source joints ignored",
            self.map,
            self.units.name(),
            if self.units_detected { " detected" } else { "" },
            match self.up {
                UpAxis::Y => "Y",
                UpAxis::Z => "Z",
            },
            if self.up_detected { " detected" } else { "" },
            self.leg_scale,
            self.hinge_loss_mean_deg,
            self.hinge_loss_max_deg,
            self.source_foot_slide_mm,
            self.retargeted_foot_slide_mm,
            self.ignored_joints,
            self.source_joints
        )
    }
}

/// Retargets a parsed BVH of any skeleton onto `h` (see the module docs): the motion at 30 fps
/// and the report; one line saying what is wrong otherwise.
pub fn retarget(
    src: &SourceMotion,
    h: &Humanoid,
    opt: &RetargetOptions,
) -> Result<(Motion, RetargetReport), String> {
    let targets = Targets::find(h)?;
    let map = match &opt.map {
        Some(m) => m.clone(),
        None => detect_map(src)?,
    };
    let resolved = map.resolve(src)?;
    let slots = slot_joints(src, &resolved);
    let has = slots.map(|s| s.is_some());
    let raw = resample(src, &slots);
    let (up, up_detected) = match opt.up {
        Some(u) => (u, false),
        None => (detect::detect_up(&raw)?, true),
    };
    let height_raw = detect::body_height(&raw, up);
    let (units, units_detected) = match opt.units {
        Some(u) => (u, false),
        None => (detect::detect_units(height_raw)?, true),
    };
    let pos = detect::to_metres_y_up(raw, up, units.metres());
    let scale = detect::leg_scale(h, &targets, &pos)?;
    let most_planted = planted::most_planted(&pos, &has);
    let toe_pitch = planted::toe_pitch(&pos, &has, &most_planted);

    let mut solver = Solver::new(h, &targets, has, toe_pitch, scale, pos.len());
    let mut frames: Vec<Pose> = pos.iter().map(|p| solver.pose(p)).collect();
    ground_and_settle(h, &targets, &most_planted, &mut frames);
    make_sign_continuous(&mut frames);
    let motion = Motion {
        fps: RETARGET_FPS as f32,
        looping: false,
        frames,
        meta: MotionMeta::default(),
    };
    motion.validate(h).map_err(|e| e.to_string())?;

    let losses = &solver.losses;
    let source_joints = src.joints.iter().filter(|j| !j.end_site).count();
    let report = RetargetReport {
        map: map.name.clone(),
        units,
        units_detected,
        up,
        up_detected,
        source_joints,
        ignored_joints: source_joints - resolved.joints.values().map(Vec::len).sum::<usize>(),
        source_fps: src.fps(),
        source_frames: src.frames,
        source_height_m: height_raw * units.metres(),
        leg_scale: scale,
        hinge_loss_mean_deg: losses.iter().sum::<f64>() / losses.len().max(1) as f64,
        hinge_loss_max_deg: losses.iter().copied().fold(0.0, f64::max),
        source_foot_slide_mm: foot_slide_mm(&report::source_feet(&pos, &has, scale)),
        retargeted_foot_slide_mm: foot_slide_mm(&report::retargeted_feet(
            h, &targets, &motion, &pos, &has, scale,
        )),
        metrics: physics_metrics(h, &motion),
    };
    Ok((motion, report))
}
