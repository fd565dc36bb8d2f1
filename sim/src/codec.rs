//! The feature codec: motion <-> per-frame feature vectors, the space the denoiser learns in.
//!
//! Heading-invariant, in the spirit of MDM's HumanML3D vectors. Layout version
//! [`CODEC_VERSION`] = 2, per frame `t` (for the DeepMimic humanoid: 66 numbers):
//!
//! | index | feature | unit |
//! |---|---|---|
//! | 0 | root height `y_t` | m |
//! | 1, 2 | planar root velocity in the heading frame, `R_y(-h_t) (p_{t+1} - p_t) fps`, its x (forward) and z (right) | m/s |
//! | 3 | heading angular velocity `wrap(h_{t+1} - h_t) fps` | rad/s |
//! | 4..10 | root tilt `R_y(-h_t) q_t` in the continuous 6D form | - |
//! | then, per animated joint in order | spherical: its local rotation in 6D (6 numbers); revolute: its angle (1) | -, rad |
//! | then, per leg, heel and toe | foot contact: 1 standing, 0 not ([`crate::contact`]) | - |
//!
//! Version 1 is the same layout without the contact labels (62 numbers): its features are the
//! first [`feature_dim_v1`] of version 2's, so an evaluator trained on version 1 reads version
//! 2's prefix. Decoding reads a contact as standing above 0.5 and keeps the labels in
//! [`MotionMeta::contacts`].
//!
//! `h_t` is the root's heading (the twist about +Y, [`crate::motion::heading_of`]). The 6D form
//! of a rotation matrix `R` (Zhou et al., CVPR 2019) is its first two columns,
//! `(R_00, R_10, R_20, R_01, R_11, R_21)`; decoding orthonormalises them by Gram-Schmidt. The last
//! frame has no successor: it repeats the previous frame's velocities.
//!
//! Decoding integrates the velocities from a start [`Placement`]:
//! `h_{t+1} = h_t + omega_t / fps`, `p_{t+1} = p_t + R_y(h_t) v_t / fps`.

use glam::{Mat3, Quat, Vec2, Vec3};

use crate::contact::{FootContacts, contact_labels};
use crate::error::{Result, SimError};
use crate::humanoid::{Humanoid, JointKind};
use crate::motion::{
    JointValue, Motion, MotionMeta, Pose, heading_of, make_sign_continuous, wrap_angle,
};

/// Version of the feature layout; bump it whenever the layout changes.
pub const CODEC_VERSION: u32 = 2;

/// Where a decoded motion starts on the ground: the root's (x, z) and heading.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Placement {
    /// Root position on the ground plane (x, z), m.
    pub xz: Vec2,
    /// Heading (rad).
    pub heading: f32,
}

impl Placement {
    /// The placement of a pose.
    pub fn of(pose: &Pose) -> Self {
        Self {
            xz: Vec2::new(pose.root_pos.x, pose.root_pos.z),
            heading: heading_of(pose.root_rot),
        }
    }
}

/// Feature vectors of one motion: `frames x dim`, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Features {
    /// Numbers per frame.
    pub dim: usize,
    /// Frame rate the velocities are measured at.
    pub fps: f32,
    /// `frames * dim` numbers.
    pub data: Vec<f32>,
}

impl Features {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.data.len().checked_div(self.dim).unwrap_or(0)
    }

    /// Frame `t`'s feature vector.
    pub fn row(&self, t: usize) -> &[f32] {
        &self.data[t * self.dim..(t + 1) * self.dim]
    }
}

/// Numbers per frame for humanoid `h`: `10 + 6 * spherical + revolute + 2 * legs`.
pub fn feature_dim(h: &Humanoid) -> usize {
    feature_dim_v1(h) + contact_count(h)
}

/// The contact labels per frame: [`crate::contact::POINTS_PER_FOOT`] per leg.
pub fn contact_count(h: &Humanoid) -> usize {
    crate::contact::sole_points(h).len()
}

/// Numbers per frame of codec version 1 (no contact labels): `10 + 6 * spherical + revolute`,
/// the prefix of version 2's.
pub fn feature_dim_v1(h: &Humanoid) -> usize {
    10 + h
        .motion_joints()
        .iter()
        .map(|&i| {
            if matches!(h.joints()[i].kind, JointKind::Spherical) {
                6
            } else {
                1
            }
        })
        .sum::<usize>()
}

/// A name for every feature (`root_height`, `vel_fwd`, `chest.6d3`, `right_knee.angle`, ...).
pub fn feature_names(h: &Humanoid) -> Vec<String> {
    let mut names: Vec<String> = ["root_height", "vel_forward", "vel_right", "heading_rate"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    names.extend((0..6).map(|k| format!("root_tilt.6d{k}")));
    for &i in h.motion_joints() {
        let j = &h.joints()[i];
        match j.kind {
            JointKind::Spherical => names.extend((0..6).map(|k| format!("{}.6d{k}", j.name))),
            _ => names.push(format!("{}.angle", j.name)),
        }
    }
    for p in crate::contact::sole_points(h) {
        names.push(format!("{}.{}_contact", h.joints()[p.joint].name, p.part));
    }
    names
}

/// The 6D form of a rotation: the first two columns of its matrix.
pub(crate) fn rot_to_6d(q: Quat) -> [f32; 6] {
    let m = Mat3::from_quat(q);
    [
        m.x_axis.x, m.x_axis.y, m.x_axis.z, m.y_axis.x, m.y_axis.y, m.y_axis.z,
    ]
}

/// A rotation from a 6D vector by Gram-Schmidt: `b1 = a1/|a1|`, `b2 = normalise(a2 - (b1.a2) b1)`,
/// `b3 = b1 x b2`. `None` when the columns are degenerate or not finite.
pub(crate) fn rot_from_6d(v: &[f32]) -> Option<Quat> {
    let a1 = Vec3::new(v[0], v[1], v[2]);
    let a2 = Vec3::new(v[3], v[4], v[5]);
    let b1 = a1.try_normalize()?;
    let b2 = (a2 - b1 * b1.dot(a2)).try_normalize()?;
    let b3 = b1.cross(b2);
    let q = Quat::from_mat3(&Mat3::from_cols(b1, b2, b3)).normalize();
    q.is_finite().then_some(q)
}

/// Encodes a motion (see the module docs); also returns the first frame's placement, which
/// decoding needs to put the motion back where it was.
pub fn encode(h: &Humanoid, m: &Motion) -> Result<(Features, Placement)> {
    m.validate(h)?;
    let dim = feature_dim(h);
    let n = m.frames.len();
    let headings: Vec<f32> = m.frames.iter().map(|f| heading_of(f.root_rot)).collect();
    let contacts = contact_labels(h, m);
    let points = contact_count(h);
    let mut data = Vec::with_capacity(n * dim);
    for t in 0..n {
        let f = &m.frames[t];
        // Velocities toward the next frame; the last frame repeats the one before it.
        let (a, b) = match (t + 1 < n, t > 0) {
            (true, _) => (t, t + 1),
            (false, true) => (t - 1, t),
            (false, false) => (t, t),
        };
        let unturn = Quat::from_rotation_y(-headings[t]);
        let v = unturn * ((m.frames[b].root_pos - m.frames[a].root_pos) * m.fps);
        let omega = wrap_angle(headings[b] - headings[a]) * m.fps;
        data.push(f.root_pos.y);
        data.extend_from_slice(&[v.x, v.z, omega]);
        data.extend_from_slice(&rot_to_6d(unturn * f.root_rot));
        for v in &f.joints {
            match v {
                JointValue::Rot(q) => data.extend_from_slice(&rot_to_6d(*q)),
                JointValue::Angle(x) => data.push(*x),
            }
        }
        data.extend_from_slice(&contacts[t * points..(t + 1) * points]);
    }
    Ok((
        Features {
            dim,
            fps: m.fps,
            data,
        },
        Placement::of(&m.frames[0]),
    ))
}

/// The feature count of codec `version` for `h` (1 or 2; `None` for a version this build does
/// not know).
pub fn feature_dim_of(h: &Humanoid, version: u32) -> Option<usize> {
    match version {
        1 => Some(feature_dim_v1(h)),
        CODEC_VERSION => Some(feature_dim(h)),
        _ => None,
    }
}

/// Decodes feature vectors into a motion starting at `start` (see the module docs): codec 2's
/// [`feature_dim`] numbers a frame, or codec 1's [`feature_dim_v1`] (a motion without contact
/// labels). Fails with one line naming the frame when a value is NaN or infinite or a 6D block is
/// degenerate.
pub fn decode(h: &Humanoid, f: &Features, start: Placement) -> Result<Motion> {
    if f.dim != feature_dim(h) && f.dim != feature_dim_v1(h) {
        return Err(SimError::Invalid(format!(
            "features have {} numbers per frame, the codec {} (codec 1: {})",
            f.dim,
            feature_dim(h),
            feature_dim_v1(h)
        )));
    }
    if !(f.fps.is_finite() && f.fps > 0.0) || f.frames() == 0 || f.data.len() % f.dim != 0 {
        return Err(SimError::Invalid("features: bad fps or shape".into()));
    }
    let bad = |t: usize, what: &str| SimError::Invalid(format!("features: frame {t}: {what}"));
    let mut frames = Vec::with_capacity(f.frames());
    let points = if f.dim == feature_dim(h) {
        contact_count(h)
    } else {
        0
    };
    let first_contact = f.dim - points;
    let mut contacts = FootContacts {
        points,
        flags: Vec::with_capacity(f.frames() * points),
    };
    let mut xz = start.xz;
    let mut heading = start.heading;
    for t in 0..f.frames() {
        let r = f.row(t);
        if let Some(k) = r.iter().position(|x| !x.is_finite()) {
            return Err(bad(t, &format!("feature {k} is NaN or infinite")));
        }
        let turn = Quat::from_rotation_y(heading);
        let tilt = rot_from_6d(&r[4..10]).ok_or_else(|| bad(t, "degenerate root tilt"))?;
        let mut joints = Vec::with_capacity(h.motion_joints().len());
        let mut c = 10;
        for &ji in h.motion_joints() {
            if matches!(h.joints()[ji].kind, JointKind::Spherical) {
                let q = rot_from_6d(&r[c..c + 6]).ok_or_else(|| {
                    bad(
                        t,
                        &format!("degenerate rotation of {}", h.joints()[ji].name),
                    )
                })?;
                joints.push(JointValue::Rot(q));
                c += 6;
            } else {
                joints.push(JointValue::Angle(r[c]));
                c += 1;
            }
        }
        contacts
            .flags
            .extend(r[first_contact..].iter().map(|&c| c > 0.5));
        frames.push(Pose {
            root_pos: Vec3::new(xz.x, r[0], xz.y),
            root_rot: (turn * tilt).normalize(),
            joints,
        });
        let step = turn * Vec3::new(r[1], 0.0, r[2]) / f.fps;
        xz += Vec2::new(step.x, step.z);
        heading = wrap_angle(heading + r[3] / f.fps);
    }
    make_sign_continuous(&mut frames);
    Ok(Motion {
        fps: f.fps,
        looping: false,
        frames,
        meta: MotionMeta {
            contacts: (points > 0).then_some(contacts),
            ..MotionMeta::default()
        },
    })
}
