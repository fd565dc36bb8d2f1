//! BVH, written and read back: the joint tree with each joint's rest offset (metres, +Y up, as
//! Blender's importer reads right way up with its defaults), the root with `Xposition Yposition
//! Zposition Zrotation Xrotation Yrotation` and every other joint with `Zrotation Xrotation
//! Yrotation` (degrees; `R = Rz(z) Rx(x) Ry(y)`), an `End Site` at every leaf, and one line per
//! frame. Revolute joints are written as the rotation `axis-angle(axis, theta)` and read back as
//! `theta` = the twist of the rotation about the axis; fixed joints are written with zero rotation.

use std::path::Path;

use glam::{EulerRot, Quat, Vec3};

use super::atomic::write_atomic;
use super::bvh_source::{check_frame_time, finite};
use crate::error::Result;
use crate::fk::local_rotations;
use crate::humanoid::{Humanoid, JointKind};
use crate::motion::{JointValue, MAX_FRAMES, Motion, MotionMeta, Pose, make_sign_continuous};

/// `R = Rz(z) Rx(x) Ry(y)` -> (z, x, y) in degrees.
fn zxy_degrees(q: Quat) -> [f64; 3] {
    let (z, x, y) = q.to_euler(EulerRot::ZXY);
    [
        f64::from(z).to_degrees(),
        f64::from(x).to_degrees(),
        f64::from(y).to_degrees(),
    ]
}

/// Where a leaf joint's `End Site` goes: past its body's farthest shape centre (or 5 cm up).
fn end_site(h: &Humanoid, j: usize) -> Vec3 {
    h.joints()[j]
        .body
        .shapes
        .iter()
        .map(|s| s.body_from_shape.translation * 2.0)
        .max_by(|a, b| a.length().total_cmp(&b.length()))
        .filter(|v| v.length() > 1e-4)
        .unwrap_or(Vec3::Y * 0.05)
}

fn num(v: f64) -> String {
    let s = format!("{v:.6}");
    if s == "-0.000000" {
        "0.000000".into()
    } else {
        s
    }
}

/// The motion as BVH text (see the module docs).
pub fn motion_to_bvh(h: &Humanoid, m: &Motion) -> Result<String> {
    m.validate(h)?;
    let joints = h.joints();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); joints.len()];
    for (i, j) in joints.iter().enumerate() {
        if let Some(p) = j.parent {
            children[p].push(i);
        }
    }
    let mut out = String::from("HIERARCHY\n");
    let mut order = Vec::new();
    fn write_joint(
        h: &Humanoid,
        children: &[Vec<usize>],
        j: usize,
        depth: usize,
        out: &mut String,
        order: &mut Vec<usize>,
    ) {
        let pad = "  ".repeat(depth);
        let joint = &h.joints()[j];
        let o = joint.offset;
        if j == 0 {
            out.push_str(&format!("ROOT {}\n{pad}{{\n", joint.name));
            out.push_str(&format!("{pad}  OFFSET 0.000000 0.000000 0.000000\n"));
            out.push_str(&format!(
                "{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
            ));
        } else {
            out.push_str(&format!("{pad}JOINT {}\n{pad}{{\n", joint.name));
            out.push_str(&format!(
                "{pad}  OFFSET {} {} {}\n",
                num(f64::from(o.x)),
                num(f64::from(o.y)),
                num(f64::from(o.z))
            ));
            out.push_str(&format!(
                "{pad}  CHANNELS 3 Zrotation Xrotation Yrotation\n"
            ));
        }
        order.push(j);
        if children[j].is_empty() {
            let e = end_site(h, j);
            out.push_str(&format!(
                "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET {} {} {}\n{pad}  }}\n",
                num(f64::from(e.x)),
                num(f64::from(e.y)),
                num(f64::from(e.z))
            ));
        }
        for &c in &children[j] {
            write_joint(h, children, c, depth + 1, out, order);
        }
        out.push_str(&format!("{pad}}}\n"));
    }
    write_joint(h, &children, 0, 0, &mut out, &mut order);
    out.push_str(&format!(
        "MOTION\nFrames: {}\nFrame Time: {:.8}\n",
        m.frames.len(),
        1.0 / f64::from(m.fps)
    ));
    for p in &m.frames {
        let local = local_rotations(h, p);
        let mut vals: Vec<String> = p
            .root_pos
            .to_array()
            .iter()
            .map(|v| num(f64::from(*v)))
            .collect();
        for &j in &order {
            vals.extend(zxy_degrees(local[j]).iter().map(|v| num(*v)));
        }
        out.push_str(&vals.join(" "));
        out.push('\n');
    }
    Ok(out)
}

/// Writes the motion to `path` as BVH (atomically).
pub fn save_bvh(h: &Humanoid, m: &Motion, path: &Path) -> Result<()> {
    write_atomic(path, motion_to_bvh(h, m)?.as_bytes())
}

/// Reads a BVH file of this humanoid's skeleton (as [`motion_to_bvh`] writes it, or any BVH whose
/// joints carry the humanoid's names with 3 rotation channels each and 6 on the root).
pub fn motion_from_bvh(text: &str, h: &Humanoid) -> std::result::Result<Motion, String> {
    let mut tokens: Words = text.split_whitespace().peekable();
    expect("HIERARCHY", &mut tokens)?;
    let order = own_hierarchy(&mut tokens, h)?;
    let (frames, dt) = own_motion_header(&mut tokens)?;
    let per_frame: usize = order.iter().map(|o| o.1.len()).sum();
    let expected = frames * per_frame;
    let mut values: Vec<f64> = Vec::with_capacity(expected);
    for t in tokens {
        let v = finite(t)?;
        if values.len() == expected {
            return Err(format!(
                "more numbers than {frames} frames of {per_frame} channels"
            ));
        }
        values.push(v);
    }
    if frames == 0 || values.len() != expected {
        return Err(format!(
            "{} numbers for {frames} frames of {per_frame} channels",
            values.len()
        ));
    }
    let mut poses = values
        .chunks(per_frame)
        .map(|row| own_pose(h, &order, row))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    make_sign_continuous(&mut poses);
    for p in &mut poses {
        for v in &mut p.joints {
            if let JointValue::Angle(a) = v {
                *a = crate::motion::wrap_angle(*a);
            }
        }
    }
    // Frame Time is written with 8 decimals: 0.03333333 is 30 fps.
    let fps = 1.0 / dt;
    let fps = if (fps - fps.round()).abs() < 1e-3 {
        fps.round()
    } else {
        fps
    };
    let m = Motion {
        fps: fps as f32,
        looping: false,
        frames: poses,
        meta: MotionMeta::default(),
    };
    m.validate(h).map_err(|e| e.to_string())?;
    Ok(m)
}

/// The words of a BVH text.
type Words<'a> = std::iter::Peekable<std::str::SplitWhitespace<'a>>;

/// Each animated joint in file order, with its channel names.
type Layout = Vec<(usize, Vec<String>)>;

/// The next word, which must be `want`.
fn expect(want: &str, tokens: &mut Words) -> std::result::Result<(), String> {
    match tokens.next() {
        Some(t) if t == want => Ok(()),
        Some(t) => Err(format!("expected {want:?}, found {t:?}")),
        None => Err(format!("expected {want:?}, found the end of the file")),
    }
}

/// The `HIERARCHY` of a file of the humanoid's own skeleton, up to and with `MOTION`: the joint
/// order and channel layout; the root first, every joint the humanoid's under its own parent.
fn own_hierarchy(tokens: &mut Words, h: &Humanoid) -> std::result::Result<Layout, String> {
    let mut order: Layout = Vec::new();
    let mut stack: Vec<Option<usize>> = Vec::new();
    loop {
        let Some(t) = tokens.next() else {
            return Err("no MOTION section".into());
        };
        match t {
            "ROOT" | "JOINT" => {
                let parent = stack.last().copied().flatten();
                let (j, chans) = own_joint(tokens, h, parent, &order)?;
                order.push((j, chans));
                stack.push(Some(j));
            }
            "End" => {
                expect("Site", tokens)?;
                expect("{", tokens)?;
                expect("OFFSET", tokens)?;
                for _ in 0..3 {
                    tokens.next().ok_or("short OFFSET")?;
                }
                expect("}", tokens)?;
            }
            "}" => {
                stack.pop().ok_or("unbalanced }")?;
            }
            "MOTION" => break,
            other => return Err(format!("unexpected {other:?} in HIERARCHY")),
        }
    }
    if !stack.is_empty() {
        return Err("unbalanced { in HIERARCHY".into());
    }
    if order.first().map(|o| o.0) != Some(0) {
        return Err("the root joint must come first".into());
    }
    Ok(order)
}

/// One `ROOT` or `JOINT` below `parent`: the humanoid's joint of its name and its channels (3, or
/// 6 on the root), listed once.
fn own_joint(
    tokens: &mut Words,
    h: &Humanoid,
    parent: Option<usize>,
    order: &Layout,
) -> std::result::Result<(usize, Vec<String>), String> {
    let name = tokens.next().ok_or("joint without a name")?;
    let j = h
        .joint_index(name)
        .ok_or_else(|| format!("joint {name:?} is not in the humanoid"))?;
    if h.joints()[j].parent != parent {
        return Err(format!(
            "joint {name:?} has another parent than the humanoid's"
        ));
    }
    expect("{", tokens)?;
    expect("OFFSET", tokens)?;
    for _ in 0..3 {
        tokens.next().ok_or("short OFFSET")?;
    }
    expect("CHANNELS", tokens)?;
    let n: usize = tokens
        .next()
        .and_then(|n| n.parse().ok())
        .filter(|n| *n == 3 || *n == 6)
        .ok_or("bad CHANNELS count (3 or 6 per joint)")?;
    if order.iter().any(|o| o.0 == j) {
        return Err(format!("joint {name:?} is listed twice"));
    }
    let chans: Vec<String> = (0..n)
        .map(|_| tokens.next().map(str::to_string).ok_or("short CHANNELS"))
        .collect::<std::result::Result<_, _>>()?;
    Ok((j, chans))
}

/// The `Frames:` and `Frame Time:` lines: at most [`MAX_FRAMES`] frames, a frame rate a motion
/// may have.
fn own_motion_header(tokens: &mut Words) -> std::result::Result<(usize, f64), String> {
    expect("Frames:", tokens)?;
    let frames: usize = tokens
        .next()
        .and_then(|n| n.parse().ok())
        .ok_or("bad Frames count")?;
    if frames > MAX_FRAMES {
        return Err(format!(
            "{frames} frames, more than the {MAX_FRAMES} a motion may have"
        ));
    }
    expect("Frame", tokens)?;
    expect("Time:", tokens)?;
    let dt: f64 = tokens
        .next()
        .and_then(|n| n.parse().ok())
        .filter(|d: &f64| d.is_finite() && *d > 0.0)
        .ok_or("bad Frame Time")?;
    check_frame_time(dt)?;
    Ok((frames, dt))
}

/// One frame's pose from its channel values `row` in the layout's order: the root's position,
/// each joint's rotation as the product of its rotation channels, a hinge's angle its twist
/// about the axis, `theta = 2 atan2(q_v . axis, q_w)`.
fn own_pose(h: &Humanoid, order: &Layout, row: &[f64]) -> std::result::Result<Pose, String> {
    let mut local = vec![Quat::IDENTITY; h.joints().len()];
    let mut root_pos = Vec3::ZERO;
    let mut k = 0;
    for (j, chans) in order {
        let mut q = Quat::IDENTITY;
        for c in chans {
            let v = row[k];
            k += 1;
            match c.as_str() {
                "Xposition" => root_pos.x = v as f32,
                "Yposition" => root_pos.y = v as f32,
                "Zposition" => root_pos.z = v as f32,
                "Xrotation" => q *= Quat::from_rotation_x(v.to_radians() as f32),
                "Yrotation" => q *= Quat::from_rotation_y(v.to_radians() as f32),
                "Zrotation" => q *= Quat::from_rotation_z(v.to_radians() as f32),
                other => return Err(format!("unknown channel {other:?}")),
            }
        }
        local[*j] = q.normalize();
    }
    let joints = h
        .motion_joints()
        .iter()
        .map(|&j| match h.joints()[j].kind {
            JointKind::Revolute { axis, .. } => {
                let q = local[j];
                JointValue::Angle(2.0 * q.xyz().dot(axis).atan2(q.w))
            }
            _ => JointValue::Rot(local[j]),
        })
        .collect();
    Ok(Pose {
        root_pos,
        root_rot: local[0],
        joints,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_zxy_degrees(z: f64, x: f64, y: f64) -> Quat {
        Quat::from_euler(
            EulerRot::ZXY,
            z.to_radians() as f32,
            x.to_radians() as f32,
            y.to_radians() as f32,
        )
    }

    #[test]
    fn zxy_is_rz_rx_ry() {
        let q = from_zxy_degrees(30.0, -50.0, 120.0);
        let r = Quat::from_rotation_z(30f32.to_radians())
            * Quat::from_rotation_x((-50f32).to_radians())
            * Quat::from_rotation_y(120f32.to_radians());
        assert!(q.dot(r).abs() > 1.0 - 1e-6);
        let [z, x, y] = zxy_degrees(r);
        assert!((z - 30.0).abs() < 1e-3 && (x + 50.0).abs() < 1e-3 && (y - 120.0).abs() < 1e-3);
    }
}
