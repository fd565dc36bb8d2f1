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
//!    toward level instead ([`ground_and_settle`]).

pub mod map;

use glam::{DMat3, DQuat, DVec3};
use serde::Serialize;

use crate::fk::forward_kinematics;
use crate::formats::bvh_source::SourceMotion;
use crate::humanoid::{Humanoid, JointKind};
use crate::motion::{JointValue, Motion, MotionMeta, Pose, make_sign_continuous, wrap_angle};
use crate::physics::metrics::{PhysicsMetrics, physics_metrics};
pub use map::{ResolvedMap, SkeletonMap, detect_map};

/// The frame rate of a retargeted motion.
pub const RETARGET_FPS: f64 = 30.0;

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

// Slots of the source points the solver uses.
const ROOT: usize = 0;
const CHEST: usize = 1;
const NECK: usize = 2;
const HEAD: usize = 3;
/// Per side: hip, knee, ankle, toe, shoulder, elbow, hand (right at 4.., left at 11..).
const HIP: usize = 0;
const KNEE: usize = 1;
const ANKLE: usize = 2;
const TOE: usize = 3;
const SHOULDER: usize = 4;
const ELBOW: usize = 5;
const HAND: usize = 6;
const SIDE: [usize; 2] = [4, 11];
const SLOTS: usize = 18;

/// The rotation `R` with `R a_l = a_w` exactly and `R b_l` as close to `b_w` as a rotation allows.
fn align(a_l: DVec3, a_w: DVec3, b_l: DVec3, b_w: DVec3) -> DQuat {
    DQuat::from_mat3(&(frame(a_w, b_w) * frame(a_l, b_l).transpose())).normalize()
}

/// The orthonormal frame with `a` as first axis and `b`'s part perpendicular to it as second.
fn frame(a: DVec3, b: DVec3) -> DMat3 {
    let x = a.normalize();
    let y = (b - x * b.dot(x))
        .try_normalize()
        .unwrap_or_else(|| x.any_orthonormal_vector());
    DMat3::from_cols(x, y, x.cross(y))
}

/// `v` normalised, or `fallback` where `v` has no length.
fn dir(v: DVec3, fallback: DVec3) -> DVec3 {
    v.try_normalize().unwrap_or(fallback)
}

/// The part of `v` perpendicular to unit `d`.
fn perp(v: DVec3, d: DVec3) -> DVec3 {
    v - d * v.dot(d)
}

fn dv(v: glam::Vec3) -> DVec3 {
    v.as_dvec3()
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The humanoid joints the solver animates, by name.
struct Targets {
    chest: usize,
    neck: usize,
    /// Per side (right, left): hip, knee, ankle, shoulder, elbow.
    limbs: [[usize; 5]; 2],
}

impl Targets {
    fn find(h: &Humanoid) -> Result<Targets, String> {
        let j = |n: &str| {
            h.joint_index(n)
                .ok_or_else(|| format!("the humanoid has no joint {n:?} to retarget onto"))
        };
        let limb = |side: &str| -> Result<[usize; 5], String> {
            Ok([
                j(&format!("{side}_hip"))?,
                j(&format!("{side}_knee"))?,
                j(&format!("{side}_ankle"))?,
                j(&format!("{side}_shoulder"))?,
                j(&format!("{side}_elbow"))?,
            ])
        };
        let t = Targets {
            chest: j("chest")?,
            neck: j("neck")?,
            limbs: [limb("right")?, limb("left")?],
        };
        let mut known = vec![t.chest, t.neck];
        known.extend(t.limbs.iter().flatten());
        for &m in h.motion_joints() {
            if !known.contains(&m) {
                return Err(format!(
                    "the humanoid's joint {:?} has no retargeting rule",
                    h.joints()[m].name
                ));
            }
        }
        for l in &t.limbs {
            for &hinge in &[l[1], l[4]] {
                if !matches!(h.joints()[hinge].kind, JointKind::Revolute { .. }) {
                    return Err(format!(
                        "the humanoid's {} is not a hinge",
                        h.joints()[hinge].name
                    ));
                }
            }
        }
        Ok(t)
    }
}

/// The child of source joint `j` with the longest rest offset (a toe, a hand, a head), if any.
fn farthest_child(src: &SourceMotion, j: usize) -> Option<usize> {
    src.children(j)
        .filter(|&c| src.joints[c].offset.length() > 1e-9)
        .max_by(|&a, &b| {
            src.joints[a]
                .offset
                .length()
                .total_cmp(&src.joints[b].offset.length())
        })
}

/// The source joint index of each slot (None where the file has nothing for it).
fn slot_joints(src: &SourceMotion, m: &ResolvedMap) -> [Option<usize>; SLOTS] {
    let mut s = [None; SLOTS];
    s[ROOT] = m.at("root");
    s[CHEST] = m.at("chest");
    s[NECK] = m.at("neck");
    s[HEAD] = m.last("neck").and_then(|n| farthest_child(src, n));
    for (side, base) in ["right", "left"].iter().zip(SIDE) {
        s[base + HIP] = m.at(&format!("{side}_hip"));
        s[base + KNEE] = m.at(&format!("{side}_knee"));
        s[base + ANKLE] = m.at(&format!("{side}_ankle"));
        s[base + TOE] = s[base + ANKLE].and_then(|a| farthest_child(src, a));
        s[base + SHOULDER] = m.at(&format!("{side}_shoulder"));
        s[base + ELBOW] = m.at(&format!("{side}_elbow"));
        s[base + HAND] = m
            .at(&format!("{side}_wrist"))
            .or_else(|| s[base + ELBOW].and_then(|e| farthest_child(src, e)));
    }
    s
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

    // Positions at the output times, in file units and axes.
    let duration = (src.frames - 1) as f64 * src.frame_time;
    let n = (duration * RETARGET_FPS + 0.05).floor() as usize + 1;
    let mut raw: Vec<[DVec3; SLOTS]> = Vec::with_capacity(n);
    let pick = |f: usize| {
        let w = src.world_positions(f);
        let mut p = [DVec3::ZERO; SLOTS];
        for (k, s) in slots.iter().enumerate() {
            if let Some(i) = s {
                p[k] = w[*i];
            }
        }
        p
    };
    let mut cache: Option<(usize, [DVec3; SLOTS], [DVec3; SLOTS])> = None;
    for k in 0..n {
        let x = k as f64 / RETARGET_FPS * src.fps();
        let i = (x.floor() as usize).min(src.frames - 1);
        let j = (i + 1).min(src.frames - 1);
        let a = x - i as f64;
        let (pi, pj) = match cache {
            Some((ci, pi, pj)) if ci == i => (pi, pj),
            _ => {
                let pi = pick(i);
                let pj = if j == i { pi } else { pick(j) };
                cache = Some((i, pi, pj));
                (pi, pj)
            }
        };
        let mut p = [DVec3::ZERO; SLOTS];
        for s in 0..SLOTS {
            p[s] = pi[s].lerp(pj[s], a.clamp(0.0, 1.0));
        }
        raw.push(p);
    }

    // Up: where the neck is relative to the ankles, over the animated frames.
    let rise = |p: &[DVec3; SLOTS]| p[NECK] - (p[SIDE[0] + ANKLE] + p[SIDE[1] + ANKLE]) * 0.5;
    let (up, up_detected) = match opt.up {
        Some(u) => (u, false),
        None => {
            let mean = raw.iter().map(rise).sum::<DVec3>() / n as f64;
            let a = mean.abs();
            if a.y >= a.x && a.y >= a.z && mean.y > 0.0 {
                (UpAxis::Y, true)
            } else if a.z >= a.x && a.z >= a.y && mean.z > 0.0 {
                (UpAxis::Z, true)
            } else {
                return Err(format!(
                    "cannot tell which way is up (the neck is at {:.3?} from the ankles on average): give --up y or z",
                    mean.to_array()
                ));
            }
        }
    };
    // Units: from the body's height.
    let rise_up = median(raw.iter().map(|p| up.to_y_up(rise(p)).y).collect());
    let height_raw = 1.254 * rise_up;
    let (units, units_detected) = match opt.units {
        Some(u) => (u, false),
        None => {
            let u = if (0.5..=3.0).contains(&height_raw) {
                Units::M
            } else if (50.0..=300.0).contains(&height_raw) {
                Units::Cm
            } else if (500.0..=3000.0).contains(&height_raw) {
                Units::Mm
            } else {
                return Err(format!(
                    "cannot tell the units from a body height of {height_raw:.3}: give --units cm or m"
                ));
            };
            (u, true)
        }
    };
    let s = units.metres();
    let mut pos = raw;
    for q in pos.iter_mut().flatten() {
        *q = up.to_y_up(*q) * s;
    }

    // Leg scale: the humanoid's thigh + shin over the source's median.
    let joints = h.joints();
    let h_leg = targets
        .limbs
        .iter()
        .map(|l| f64::from(joints[l[1]].offset.length() + joints[l[2]].offset.length()))
        .sum::<f64>()
        / 2.0;
    let src_leg = median(
        pos.iter()
            .map(|p| {
                SIDE.iter()
                    .map(|&b| {
                        (p[b + KNEE] - p[b + HIP]).length() + (p[b + ANKLE] - p[b + KNEE]).length()
                    })
                    .sum::<f64>()
                    / 2.0
            })
            .collect(),
    );
    if src_leg < 1e-3 {
        return Err("the source's legs have no length".into());
    }
    let scale = h_leg / src_leg;

    // How planted each foot is in each frame (small = planted): the heights of its toe and ankle
    // above their minima over the motion plus 0.05 s times their speed (m).
    let has = |k: usize| slots[k].is_some();
    let most_planted: [Vec<usize>; 2] = [0, 1].map(|side| {
        let b = SIDE[side];
        let pts: Vec<usize> = if has(b + TOE) {
            vec![b + ANKLE, b + TOE]
        } else {
            vec![b + ANKLE]
        };
        let lows: Vec<f64> = pts
            .iter()
            .map(|&k| pos.iter().map(|p| p[k].y).fold(f64::INFINITY, f64::min))
            .collect();
        let score = |f: usize| -> f64 {
            let g = if f == 0 { 1.min(n - 1) } else { f - 1 };
            pts.iter()
                .zip(&lows)
                .map(|(&k, low)| {
                    (pos[f][k].y - low) + 0.05 * (pos[f][k] - pos[g][k]).length() * RETARGET_FPS
                })
                .sum()
        };
        let mut order: Vec<(f64, usize)> = (0..n).map(|f| (score(f), f)).collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        order.truncate((n / 5).max(1));
        order.into_iter().map(|x| x.1).collect()
    });
    // The toe's median elevation where the foot is most planted: the source's flat foot.
    let toe_pitch: [Option<f64>; 2] = [0, 1].map(|side| {
        let b = SIDE[side];
        if !has(b + TOE) {
            return None;
        }
        let e: Vec<f64> = most_planted[side]
            .iter()
            .filter_map(|&f| (pos[f][b + TOE] - pos[f][b + ANKLE]).try_normalize())
            .map(|d| d.y.clamp(-1.0, 1.0).asin())
            .collect();
        (!e.is_empty()).then(|| median(e))
    });

    // Rest directions of the humanoid's segments (local frames).
    let off = |j: usize| dv(joints[j].offset);
    let hinge = |j: usize| match joints[j].kind {
        JointKind::Revolute { axis, lower, upper } => {
            (dv(axis).normalize(), f64::from(lower), f64::from(upper))
        }
        _ => (DVec3::Z, 0.0, 0.0),
    };
    let child_of = |j: usize| joints.iter().position(|c| c.parent == Some(j));
    let [r, l] = targets.limbs;
    let hip_line = off(r[0]) - off(l[0]);
    let hip_mid = (off(r[0]) + off(l[0])) * 0.5;
    let chest_up = off(targets.chest);
    let neck_dir = off(targets.neck);
    let shoulder_line = off(r[3]) - off(l[3]);
    let head_dir = joints[targets.neck]
        .body
        .shapes
        .iter()
        .map(|s| dv(s.body_from_shape.translation))
        .max_by(|a, b| a.length().total_cmp(&b.length()))
        .and_then(|v| v.try_normalize())
        .unwrap_or(DVec3::Y);

    let mut frames = Vec::with_capacity(n);
    let mut losses: Vec<f64> = Vec::with_capacity(4 * n);
    let mut prev_axis: [[Option<DVec3>; 2]; 2] = [[None; 2]; 2];
    for p in &pos {
        // Pelvis: bone root -> chest (or the neck where the spine starts at the hips), twist
        // from the hip line.
        let mut spine = p[CHEST] - p[ROOT];
        if spine.length() < 0.05 {
            spine = p[NECK] - p[ROOT];
        }
        let hips = p[SIDE[0] + HIP] - p[SIDE[1] + HIP];
        let root_rot = align(chest_up, spine, hip_line, hips);
        // Chest: bone chest -> neck, twist from the shoulder line.
        let chest_w = align(
            neck_dir,
            dir(p[NECK] - p[CHEST], root_rot * chest_up),
            shoulder_line,
            p[SIDE[0] + SHOULDER] - p[SIDE[1] + SHOULDER],
        );
        // Head: the smallest rotation from the chest's.
        let neck_w = if has(HEAD) {
            let from = chest_w * head_dir;
            let to = dir(p[HEAD] - p[NECK], from);
            DQuat::from_rotation_arc(from, to) * chest_w
        } else {
            chest_w
        };
        let mut local = vec![DQuat::IDENTITY; joints.len()];
        let mut angle = vec![0.0f64; joints.len()];
        local[targets.chest] = root_rot.inverse() * chest_w;
        local[targets.neck] = chest_w.inverse() * neck_w;
        for side in 0..2 {
            let b = SIDE[side];
            let t = targets.limbs[side];
            for (limb, (upper, lower, parent_w)) in [(t[0], t[1], root_rot), (t[3], t[4], chest_w)]
                .into_iter()
                .enumerate()
            {
                let (j0, j1, j2) = if limb == 0 {
                    (b + HIP, b + KNEE, b + ANKLE)
                } else {
                    (b + SHOULDER, b + ELBOW, b + HAND)
                };
                let (axis_l, lo, hi) = hinge(lower);
                let bone1_l = off(lower);
                let bone2_l = child_of(lower)
                    .map(off)
                    .and_then(|v| v.try_normalize())
                    .unwrap_or(bone1_l.normalize());
                let d1 = dir(p[j1] - p[j0], parent_w * bone1_l.normalize());
                let d2 = if has(j2) { dir(p[j2] - p[j1], d1) } else { d1 };
                let sgn = if lo + hi < 0.0 { -1.0 } else { 1.0 };
                // The axis the bend itself gives; its sign follows the previous frame's axis
                // (the parent's lateral axis in the first frame), so a limb that straightens
                // past its hinge (a hyperextended knee) keeps its twist instead of turning over.
                let c = d1.cross(d2) * sgn;
                let guide = match prev_axis[side][limb] {
                    Some(a) => perp(a, d1),
                    None if c.length() > 0.1 => c,
                    None => perp(parent_w * axis_l, d1),
                }
                .normalize_or_zero();
                // A bend against the guide is taken for a hyperextension (the hinge cannot make
                // it) only while it is small: a limb never bends backwards by more than a few
                // degrees, so a larger one is a bend in a new plane.
                let c = if c.dot(guide) < 0.0 && c.length() < 0.2 {
                    -c
                } else {
                    c
                };
                let w = 0.002 * (1.0 - c.length() / 0.05).max(0.0);
                let axis_w = (c + guide * w)
                    .try_normalize()
                    .unwrap_or_else(|| d1.any_orthonormal_vector());
                prev_axis[side][limb] = Some(axis_w);
                let upper_w = align(bone1_l, d1, axis_l, axis_w);
                local[upper] = parent_w.inverse() * upper_w;
                // The hinge: the angle about its axis from the rest direction of the lower
                // bone to the source's, clamped to the limits.
                let v = upper_w.inverse() * d2;
                let u = bone2_l;
                let pv = perp(v, axis_l);
                let theta = axis_l.dot(u.cross(pv)).atan2(u.dot(pv)).clamp(lo, hi);
                let realised = DQuat::from_axis_angle(axis_l, theta) * u;
                losses.push(realised.dot(v).clamp(-1.0, 1.0).acos().to_degrees());
                angle[lower] = theta;
                if limb == 0 {
                    // The foot: where the source's toe points, pitched to the flat foot,
                    // twist from the shin's hinge axis.
                    let shin_w = upper_w * DQuat::from_axis_angle(axis_l, theta);
                    let ankle = t[2];
                    let foot_w = match toe_pitch[side] {
                        Some(pitch) => {
                            let toe = p[b + TOE] - p[b + ANKLE];
                            match toe.try_normalize() {
                                Some(d) => {
                                    let t_l = DVec3::new(pitch.cos(), pitch.sin(), 0.0);
                                    align(t_l, d, axis_l, shin_w * axis_l)
                                }
                                None => shin_w,
                            }
                        }
                        None => shin_w,
                    };
                    local[ankle] = shin_w.inverse() * foot_w;
                }
            }
        }
        let root_pos = (p[SIDE[0] + HIP] + p[SIDE[1] + HIP]) * 0.5 * scale - root_rot * hip_mid;
        let joints_v = h
            .motion_joints()
            .iter()
            .map(|&j| match joints[j].kind {
                JointKind::Revolute { .. } => JointValue::Angle(wrap_angle(angle[j] as f32)),
                _ => JointValue::Rot(local[j].normalize().as_quat()),
            })
            .collect();
        frames.push(Pose {
            root_pos: root_pos.as_vec3(),
            root_rot: root_rot.as_quat().normalize(),
            joints: joints_v,
        });
    }
    ground_and_settle(h, &targets, &most_planted, &mut frames);
    make_sign_continuous(&mut frames);
    let motion = Motion {
        fps: RETARGET_FPS as f32,
        looping: false,
        frames,
        meta: MotionMeta::default(),
    };
    motion.validate(h).map_err(|e| e.to_string())?;

    // Foot contacts: the source's foot joints (scaled) next to the same points retargeted.
    let src_feet: Vec<[Vec<DVec3>; 2]> = pos
        .iter()
        .map(|p| {
            [0, 1].map(|side| {
                let b = SIDE[side];
                let mut v = vec![p[b + ANKLE] * scale];
                if has(b + TOE) {
                    v.push(p[b + TOE] * scale);
                }
                v
            })
        })
        .collect();
    let ret_feet: Vec<[Vec<DVec3>; 2]> = motion
        .frames
        .iter()
        .zip(&pos)
        .map(|(f, p)| {
            let w = forward_kinematics(h, f);
            [0, 1].map(|side| {
                let b = SIDE[side];
                let ankle = dv(w[targets.limbs[side][2]].translation);
                let mut v = vec![ankle];
                if has(b + TOE) {
                    v.push(ankle + (p[b + TOE] - p[b + ANKLE]) * scale);
                }
                v
            })
        })
        .collect();
    let report = RetargetReport {
        map: map.name.clone(),
        units,
        units_detected,
        up,
        up_detected,
        source_joints: src.joints.iter().filter(|j| !j.end_site).count(),
        ignored_joints: src.joints.iter().filter(|j| !j.end_site).count()
            - resolved.joints.values().map(Vec::len).sum::<usize>(),
        source_fps: src.fps(),
        source_frames: src.frames,
        source_height_m: height_raw * s,
        leg_scale: scale,
        hinge_loss_mean_deg: losses.iter().sum::<f64>() / losses.len().max(1) as f64,
        hinge_loss_max_deg: losses.iter().copied().fold(0.0, f64::max),
        source_foot_slide_mm: foot_slide_mm(&src_feet),
        retargeted_foot_slide_mm: foot_slide_mm(&ret_feet),
        metrics: physics_metrics(h, &motion),
    };
    Ok((motion, report))
}

/// Puts the motion on the ground and its feet on it, not in it:
/// 1. the ground is the median height of the feet's lowest points in the frames where the source's
///    foot is most planted (or the lowest point of any other body over the motion, if lower), so
///    a flat foot in stance stands on it;
/// 2. a foot whose lowest point is then under the ground (a rigid box foot at toe-off or heel
///    strike, where the source's foot rolls over its toes or heel) is turned about its lateral
///    axis toward level, by the smallest fraction of the way (bisection, 20 steps) that brings its
///    lowest point up to the ground; a foot that is under the ground even when level stays so.
fn ground_and_settle(
    h: &Humanoid,
    targets: &Targets,
    most_planted: &[Vec<usize>; 2],
    frames: &mut [Pose],
) {
    let feet = [targets.limbs[0][2], targets.limbs[1][2]];
    let lows: Vec<Vec<Option<glam::Vec3>>> = frames
        .iter()
        .map(|f| crate::fk::body_lowest_points(h, &forward_kinematics(h, f)))
        .collect();
    let mut planted: Vec<f64> = Vec::new();
    for (side, ids) in most_planted.iter().enumerate() {
        planted.extend(
            ids.iter()
                .filter_map(|&f| lows.get(f).and_then(|l| l[feet[side]]))
                .map(|p| f64::from(p.y)),
        );
    }
    let others = lows
        .iter()
        .flat_map(|l| {
            l.iter()
                .enumerate()
                .filter(|(b, _)| !feet.contains(b))
                .filter_map(|(_, p)| p.map(|p| p.y))
        })
        .fold(f32::INFINITY, f32::min);
    let mut ground = if planted.is_empty() {
        f32::INFINITY
    } else {
        median(planted) as f32
    };
    ground = ground.min(others);
    if !ground.is_finite() {
        return;
    }
    for f in frames.iter_mut() {
        f.root_pos.y -= ground;
    }
    let joints = h.joints();
    // Per foot: its joint, its slot in a pose, its shin, and its knee's hinge (lateral) axis.
    let settled: Vec<(usize, usize, usize, glam::Vec3)> = feet
        .iter()
        .enumerate()
        .filter_map(|(side, &foot)| {
            let slot = h.motion_joints().iter().position(|&j| j == foot)?;
            let shin = joints[foot].parent?;
            let axis = match joints[targets.limbs[side][1]].kind {
                JointKind::Revolute { axis, .. } => axis,
                _ => glam::Vec3::Z,
            };
            Some((foot, slot, shin, axis))
        })
        .collect();
    for f in frames.iter_mut() {
        // Turning one foot moves nothing else: one forward kinematics serves both feet.
        let w = forward_kinematics(h, f);
        for &(foot, slot, shin, axis) in &settled {
            let lowest_with = |r: glam::Quat| {
                let t = crate::humanoid::Iso3::new(r, w[foot].translation);
                joints[foot]
                    .body
                    .shapes
                    .iter()
                    .map(|s| crate::fk::lowest_point(&s.geometry, &(t * s.body_from_shape)).y)
                    .fold(f32::INFINITY, f32::min)
            };
            let r = w[foot].rotation;
            if lowest_with(r) >= 0.0 {
                continue;
            }
            // The lateral axis and the turn that levels the sole about it.
            let lateral = r * axis;
            let up = r * glam::Vec3::Y;
            let level = glam::Vec3::Y - lateral * glam::Vec3::Y.dot(lateral);
            let delta = lateral.dot(up.cross(level)).atan2(up.dot(level));
            let turned = |x: f32| glam::Quat::from_axis_angle(lateral, x * delta) * r;
            let fraction = if lowest_with(turned(1.0)) < 0.0 {
                1.0
            } else {
                let (mut lo, mut hi) = (0.0f32, 1.0f32);
                for _ in 0..20 {
                    let mid = 0.5 * (lo + hi);
                    if lowest_with(turned(mid)) < 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                hi
            };
            let local = (w[shin].rotation.inverse() * turned(fraction)).normalize();
            f.joints[slot] = JointValue::Rot(local);
        }
    }
}

/// Foot slide of foot points (per frame, per foot, a few points; metres, +Y up), in mm per frame:
/// a foot is in contact in a frame when its lowest point is within 3 cm of the ground (the 2nd
/// percentile of all frames' lowest foot points); per frame pair, the mean over the feet in
/// contact in both of the horizontal displacement of the point that was lowest; the mean over
/// frame pairs (0 for pairs without contact), like the skate metric.
pub fn foot_slide_mm(feet: &[[Vec<DVec3>; 2]]) -> f64 {
    let lowest = |pts: &Vec<DVec3>| {
        pts.iter()
            .enumerate()
            .min_by(|a, b| a.1.y.total_cmp(&b.1.y))
            .map(|(i, p)| (i, *p))
    };
    let mut all: Vec<f64> = feet
        .iter()
        .flat_map(|f| f.iter().filter_map(lowest).map(|l| l.1.y))
        .collect();
    if all.is_empty() || feet.len() < 2 {
        return 0.0;
    }
    all.sort_by(f64::total_cmp);
    let ground = all[all.len() / 50];
    let mut total = 0.0;
    for w in feet.windows(2) {
        let mut sum = 0.0;
        let mut count = 0;
        for (before, after) in w[0].iter().zip(&w[1]) {
            let (Some((i, a)), Some((_, b))) = (lowest(before), lowest(after)) else {
                continue;
            };
            if a.y - ground < 0.03 && b.y - ground < 0.03 {
                let d = after[i] - a;
                sum += DVec3::new(d.x, 0.0, d.z).length();
                count += 1;
            }
        }
        if count > 0 {
            total += sum / f64::from(count);
        }
    }
    total / (feet.len() - 1) as f64 * 1000.0
}
