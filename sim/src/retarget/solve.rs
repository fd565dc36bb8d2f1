//! One output frame solved from the source's points (steps 2-5 of the module docs): the trunk's
//! rotations, the limbs' upper rotations and hinge angles, the feet, the root's place.

use glam::{DQuat, DVec3};

use super::geometry::{align, dir, dv, perp};
use super::source_points::{
    ANKLE, CHEST, ELBOW, HAND, HEAD, HIP, KNEE, NECK, Points, ROOT, SHOULDER, SIDE, SLOTS, TOE,
};
use super::targets::Targets;
use crate::humanoid::{Humanoid, JointKind};
use crate::motion::{JointValue, Pose, wrap_angle};

/// The humanoid's rest directions (local frames) that the trunk is aligned with.
struct Rest {
    hip_line: DVec3,
    hip_mid: DVec3,
    chest_up: DVec3,
    neck_dir: DVec3,
    shoulder_line: DVec3,
    head_dir: DVec3,
}

impl Rest {
    fn new(h: &Humanoid, targets: &Targets) -> Rest {
        let joints = h.joints();
        let off = |j: usize| dv(joints[j].offset);
        let [r, l] = targets.limbs;
        Rest {
            hip_line: off(r[0]) - off(l[0]),
            hip_mid: (off(r[0]) + off(l[0])) * 0.5,
            chest_up: off(targets.chest),
            neck_dir: off(targets.neck),
            shoulder_line: off(r[3]) - off(l[3]),
            head_dir: joints[targets.neck]
                .body
                .shapes
                .iter()
                .map(|s| dv(s.body_from_shape.translation))
                .max_by(|a, b| a.length().total_cmp(&b.length()))
                .and_then(|v| v.try_normalize())
                .unwrap_or(DVec3::Y),
        }
    }
}

/// A frame's joints being solved: local rotations and hinge angles, by humanoid joint.
struct Local {
    rot: Vec<DQuat>,
    angle: Vec<f64>,
}

/// Solves frame after frame; a hinge's axis follows the previous frame's.
pub(super) struct Solver<'a> {
    h: &'a Humanoid,
    targets: &'a Targets,
    rest: Rest,
    has: [bool; SLOTS],
    toe_pitch: [Option<f64>; 2],
    scale: f64,
    prev_axis: [[Option<DVec3>; 2]; 2],
    /// What the hinges could not make (degrees), per frame and hinge.
    pub(super) losses: Vec<f64>,
}

impl<'a> Solver<'a> {
    /// A solver for `frames` frames: `has` the slots the source fills, `toe_pitch` the feet's flat
    /// elevations, `scale` the leg scale.
    pub(super) fn new(
        h: &'a Humanoid,
        targets: &'a Targets,
        has: [bool; SLOTS],
        toe_pitch: [Option<f64>; 2],
        scale: f64,
        frames: usize,
    ) -> Solver<'a> {
        Solver {
            h,
            targets,
            rest: Rest::new(h, targets),
            has,
            toe_pitch,
            scale,
            prev_axis: [[None; 2]; 2],
            losses: Vec::with_capacity(4 * frames),
        }
    }

    fn off(&self, j: usize) -> DVec3 {
        dv(self.h.joints()[j].offset)
    }

    /// A hinge's local axis and limits (Z and no range for a joint that is not one).
    fn hinge(&self, j: usize) -> (DVec3, f64, f64) {
        match self.h.joints()[j].kind {
            JointKind::Revolute { axis, lower, upper } => {
                (dv(axis).normalize(), f64::from(lower), f64::from(upper))
            }
            _ => (DVec3::Z, 0.0, 0.0),
        }
    }

    /// The pose of the frame whose source points are `p`.
    pub(super) fn pose(&mut self, p: &Points) -> Pose {
        let joints = self.h.joints();
        let (root_rot, chest_w, neck_w) = self.trunk(p);
        let mut out = Local {
            rot: vec![DQuat::IDENTITY; joints.len()],
            angle: vec![0.0f64; joints.len()],
        };
        out.rot[self.targets.chest] = root_rot.inverse() * chest_w;
        out.rot[self.targets.neck] = chest_w.inverse() * neck_w;
        for side in 0..2 {
            self.limb(p, side, 0, root_rot, &mut out);
            self.limb(p, side, 1, chest_w, &mut out);
        }
        let root_pos =
            (p[SIDE[0] + HIP] + p[SIDE[1] + HIP]) * 0.5 * self.scale - root_rot * self.rest.hip_mid;
        let joints_v = self
            .h
            .motion_joints()
            .iter()
            .map(|&j| match joints[j].kind {
                JointKind::Revolute { .. } => JointValue::Angle(wrap_angle(out.angle[j] as f32)),
                _ => JointValue::Rot(out.rot[j].normalize().as_quat()),
            })
            .collect();
        Pose {
            root_pos: root_pos.as_vec3(),
            root_rot: root_rot.as_quat().normalize(),
            joints: joints_v,
        }
    }

    /// World rotations of the pelvis (bone root -> chest, or the neck where the spine starts at
    /// the hips; twist from the hip line), the chest (bone chest -> neck, twist from the shoulder
    /// line) and the head (the smallest rotation from the chest's).
    fn trunk(&self, p: &Points) -> (DQuat, DQuat, DQuat) {
        let r = &self.rest;
        let mut spine = p[CHEST] - p[ROOT];
        if spine.length() < 0.05 {
            spine = p[NECK] - p[ROOT];
        }
        let hips = p[SIDE[0] + HIP] - p[SIDE[1] + HIP];
        let root_rot = align(r.chest_up, spine, r.hip_line, hips);
        let chest_w = align(
            r.neck_dir,
            dir(p[NECK] - p[CHEST], root_rot * r.chest_up),
            r.shoulder_line,
            p[SIDE[0] + SHOULDER] - p[SIDE[1] + SHOULDER],
        );
        let neck_w = if self.has[HEAD] {
            let from = chest_w * r.head_dir;
            let to = dir(p[HEAD] - p[NECK], from);
            DQuat::from_rotation_arc(from, to) * chest_w
        } else {
            chest_w
        };
        (root_rot, chest_w, neck_w)
    }

    /// A leg (`limb` 0: thigh, knee, foot) or an arm (1: upper arm, elbow) of `side`, below a
    /// parent at world rotation `parent_w`: the upper segment along its bone with its twist from
    /// the hinge's axis, the hinge's angle clamped to its limits, its loss recorded.
    fn limb(&mut self, p: &Points, side: usize, limb: usize, parent_w: DQuat, out: &mut Local) {
        let b = SIDE[side];
        let t = self.targets.limbs[side];
        let (upper, lower) = if limb == 0 {
            (t[0], t[1])
        } else {
            (t[3], t[4])
        };
        let (j0, j1, j2) = if limb == 0 {
            (b + HIP, b + KNEE, b + ANKLE)
        } else {
            (b + SHOULDER, b + ELBOW, b + HAND)
        };
        let (axis_l, lo, hi) = self.hinge(lower);
        let bone1_l = self.off(lower);
        let child = self.h.joints().iter().position(|c| c.parent == Some(lower));
        let bone2_l = child
            .map(|c| self.off(c))
            .and_then(|v| v.try_normalize())
            .unwrap_or(bone1_l.normalize());
        let d1 = dir(p[j1] - p[j0], parent_w * bone1_l.normalize());
        let d2 = if self.has[j2] {
            dir(p[j2] - p[j1], d1)
        } else {
            d1
        };
        let sgn = if lo + hi < 0.0 { -1.0 } else { 1.0 };
        let axis_w = self.hinge_axis(side, limb, d1.cross(d2) * sgn, d1, parent_w * axis_l);
        let upper_w = align(bone1_l, d1, axis_l, axis_w);
        out.rot[upper] = parent_w.inverse() * upper_w;
        // The hinge: the angle about its axis from the rest direction of the lower bone to the
        // source's, clamped to the limits.
        let v = upper_w.inverse() * d2;
        let u = bone2_l;
        let pv = perp(v, axis_l);
        let theta = axis_l.dot(u.cross(pv)).atan2(u.dot(pv)).clamp(lo, hi);
        let realised = DQuat::from_axis_angle(axis_l, theta) * u;
        self.losses
            .push(realised.dot(v).clamp(-1.0, 1.0).acos().to_degrees());
        out.angle[lower] = theta;
        if limb == 0 {
            let shin_w = upper_w * DQuat::from_axis_angle(axis_l, theta);
            out.rot[t[2]] = shin_w.inverse() * self.foot(p, side, shin_w, axis_l);
        }
    }

    /// The hinge's world axis from the bend `c` (step 3 of the module docs). Its sign follows the
    /// previous frame's axis (the parent's lateral axis `parent_axis` in the first frame), so a
    /// limb that straightens past its hinge (a hyperextended knee) keeps its twist instead of
    /// turning over; a bend against that guide is taken for a hyperextension only while it is
    /// small (a limb never bends backwards by more than a few degrees: a larger one is a bend in
    /// a new plane).
    fn hinge_axis(
        &mut self,
        side: usize,
        limb: usize,
        c: DVec3,
        d1: DVec3,
        parent_axis: DVec3,
    ) -> DVec3 {
        let guide = match self.prev_axis[side][limb] {
            Some(a) => perp(a, d1),
            None if c.length() > 0.1 => c,
            None => perp(parent_axis, d1),
        }
        .normalize_or_zero();
        let c = if c.dot(guide) < 0.0 && c.length() < 0.2 {
            -c
        } else {
            c
        };
        let w = 0.002 * (1.0 - c.length() / 0.05).max(0.0);
        let axis_w = (c + guide * w)
            .try_normalize()
            .unwrap_or_else(|| d1.any_orthonormal_vector());
        self.prev_axis[side][limb] = Some(axis_w);
        axis_w
    }

    /// The foot's world rotation: where the source's toe points, pitched to the flat foot, twist
    /// from the shin's hinge axis; the shin's own where the source has no toe.
    fn foot(&self, p: &Points, side: usize, shin_w: DQuat, axis_l: DVec3) -> DQuat {
        let b = SIDE[side];
        let Some(pitch) = self.toe_pitch[side] else {
            return shin_w;
        };
        match (p[b + TOE] - p[b + ANKLE]).try_normalize() {
            Some(d) => {
                let t_l = DVec3::new(pitch.cos(), pitch.sin(), 0.0);
                align(t_l, d, axis_l, shin_w * axis_l)
            }
            None => shin_w,
        }
    }
}
