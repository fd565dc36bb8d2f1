//! BVH of any skeleton, as other tools write it: the joint tree with its rest offsets, joint
//! names of one or more words (3ds Max's `Bip01 L Thigh`), any order of 0 to 6 channels per joint
//! (`Xposition`..`Zrotation`, each at most once), `End Site`s, any frame time, in the file's own
//! units and axes. Nothing here knows the humanoid: the
//! retargeting (`crate::retarget`) turns such a file into a motion of it.
//!
//! Forward kinematics follows the BVH convention: a joint's local transform is
//! `T(t) R_1 R_2 R_3`, where `t` is its `OFFSET` with each position channel replacing its
//! component, and `R_k` are the rotation channels in the order the file lists them (degrees);
//! `world_from_joint[j] = world_from_joint[parent] * T(t_j) R_j`.

use glam::{DQuat, DVec3};

use crate::motion::{MAX_FPS, MAX_FRAMES, MIN_FPS};

/// Most joints (end sites included) a source skeleton may have.
pub(crate) const MAX_SOURCE_JOINTS: usize = 2048;
/// Deepest nesting of joints.
pub(crate) const MAX_SOURCE_DEPTH: usize = 256;
/// Most words in a joint name (names may hold spaces: `Bip01 L Thigh`).
pub(crate) const MAX_NAME_WORDS: usize = 16;
/// Longest source motion (s): what [`MAX_FRAMES`] frames last at 30 fps.
pub(crate) const MAX_SOURCE_SECONDS: f64 = (MAX_FRAMES - 1) as f64 / 30.0;

/// One channel of a joint: a position or rotation about an axis (0 = X, 1 = Y, 2 = Z).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// `Xposition`, `Yposition`, `Zposition`.
    Position(usize),
    /// `Xrotation`, `Yrotation`, `Zrotation` (degrees).
    Rotation(usize),
}

impl Channel {
    fn parse(s: &str) -> Option<Channel> {
        let axis = match s.as_bytes().first()? {
            b'X' | b'x' => 0,
            b'Y' | b'y' => 1,
            b'Z' | b'z' => 2,
            _ => return None,
        };
        match s[1..].to_ascii_lowercase().as_str() {
            "position" => Some(Channel::Position(axis)),
            "rotation" => Some(Channel::Rotation(axis)),
            _ => None,
        }
    }
}

/// A joint of the source skeleton (an `End Site` is one too, without channels).
#[derive(Debug, Clone)]
pub struct SourceJoint {
    /// Its name (`"<parent> End Site"` for an end site).
    pub name: String,
    /// The parent's index (`None` for the root).
    pub parent: Option<usize>,
    /// The rest offset from the parent, in the file's units and axes.
    pub offset: DVec3,
    /// Its channels in file order.
    pub channels: Vec<Channel>,
    /// Whether it is an `End Site`.
    pub end_site: bool,
}

/// A BVH file of any skeleton: the joints, the frame time and the channel values.
#[derive(Debug, Clone)]
pub struct SourceMotion {
    /// The joints in file order (parents before children).
    pub joints: Vec<SourceJoint>,
    /// Seconds per frame.
    pub frame_time: f64,
    /// Number of frames.
    pub frames: usize,
    per_frame: usize,
    values: Vec<f32>,
}

impl SourceMotion {
    /// Parses BVH text; one line saying what is wrong otherwise (a truncated file, a channel count
    /// that does not match the numbers, a non-numeric or non-finite value, zero frames, a frame
    /// time outside 1-1000 fps, more than [`MAX_SOURCE_SECONDS`] of motion...).
    pub fn parse(text: &str) -> Result<SourceMotion, String> {
        let mut tokens = Tokens(text.split_whitespace());
        let t = tokens.next("HIERARCHY")?;
        if t != "HIERARCHY" {
            return Err(format!("expected \"HIERARCHY\", found {t:?}"));
        }
        let joints = hierarchy(&mut tokens)?;
        let (frames, dt) = motion_header(&mut tokens)?;
        let per_frame: usize = joints.iter().map(|j| j.channels.len()).sum();
        if per_frame == 0 {
            return Err("no joint has channels".into());
        }
        let values = channel_values(tokens, text.len(), frames, per_frame)?;
        Ok(SourceMotion {
            joints,
            frame_time: dt,
            frames,
            per_frame,
            values,
        })
    }

    /// The index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The children of joint `j`.
    pub fn children(&self, j: usize) -> impl Iterator<Item = usize> + '_ {
        self.joints
            .iter()
            .enumerate()
            .filter(move |(_, c)| c.parent == Some(j))
            .map(|(i, _)| i)
    }

    /// The frames per second (`1 / frame_time`).
    pub fn fps(&self) -> f64 {
        1.0 / self.frame_time
    }

    /// Every joint's world position in frame `f` (file units and axes), by the forward kinematics
    /// of the module docs.
    pub(crate) fn world_positions(&self, f: usize) -> Vec<DVec3> {
        let row = &self.values[f * self.per_frame..(f + 1) * self.per_frame];
        let mut k = 0;
        let mut world: Vec<(DQuat, DVec3)> = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let mut t = j.offset;
            let mut r = DQuat::IDENTITY;
            for c in &j.channels {
                let v = f64::from(row[k]);
                k += 1;
                match *c {
                    Channel::Position(a) => t[a] = v,
                    Channel::Rotation(a) => {
                        let axis = [DVec3::X, DVec3::Y, DVec3::Z][a];
                        r *= DQuat::from_axis_angle(axis, v.to_radians());
                    }
                }
            }
            let w = match j.parent {
                None => (r, t),
                Some(p) => {
                    let (pr, pt) = world[p];
                    ((pr * r).normalize(), pt + pr * t)
                }
            };
            world.push(w);
        }
        world.into_iter().map(|w| w.1).collect()
    }
}

/// The file's words, one at a time.
struct Tokens<'a>(std::str::SplitWhitespace<'a>);

impl<'a> Tokens<'a> {
    /// The next word; an error naming `what` should be there at the end of the file.
    fn next(&mut self, what: &str) -> Result<&'a str, String> {
        self.0
            .next()
            .ok_or_else(|| format!("the file ends where {what} should be"))
    }
}

/// The joints of the `HIERARCHY` section, up to and with its `MOTION` keyword.
fn hierarchy(tokens: &mut Tokens) -> Result<Vec<SourceJoint>, String> {
    let mut joints: Vec<SourceJoint> = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    let mut roots = 0;
    loop {
        let t = tokens.next("a joint or MOTION")?;
        match t {
            "ROOT" | "JOINT" | "End" => {
                if t == "ROOT" {
                    roots += 1;
                    if roots > 1 || !stack.is_empty() {
                        return Err("more than one ROOT (only one skeleton per file)".into());
                    }
                } else if stack.is_empty() {
                    return Err(format!("{t} outside the ROOT joint"));
                }
                let joint = joint(tokens, t, &joints, stack.last().copied())?;
                if joints.len() == MAX_SOURCE_JOINTS {
                    return Err(format!(
                        "more than {MAX_SOURCE_JOINTS} joints and end sites"
                    ));
                }
                if stack.len() == MAX_SOURCE_DEPTH {
                    return Err(format!("joints nested deeper than {MAX_SOURCE_DEPTH}"));
                }
                joints.push(joint);
                stack.push(joints.len() - 1);
            }
            "}" => {
                stack.pop().ok_or("unbalanced \"}\" in HIERARCHY")?;
            }
            "MOTION" => break,
            other => return Err(format!("unexpected {other:?} in HIERARCHY")),
        }
    }
    if !stack.is_empty() {
        return Err("unbalanced \"{\" in HIERARCHY".into());
    }
    if joints.is_empty() {
        return Err("no ROOT joint".into());
    }
    Ok(joints)
}

/// One joint (`t` is `ROOT`, `JOINT` or `End`) below `parent`, read from its name to its
/// channels: the `{` and the children that follow are the hierarchy's.
fn joint(
    tokens: &mut Tokens,
    t: &str,
    joints: &[SourceJoint],
    parent: Option<usize>,
) -> Result<SourceJoint, String> {
    let end_site = t == "End";
    let name = if end_site {
        let s = tokens.next("Site")?;
        if s != "Site" {
            return Err(format!("expected \"Site\", found {s:?}"));
        }
        if tokens.next("{")? != "{" {
            return Err("expected \"{\" after End Site".into());
        }
        format!("{} End Site", joints[parent.unwrap_or(0)].name)
    } else {
        joint_name(tokens, t, joints)?
    };
    if tokens.next("OFFSET")? != "OFFSET" {
        return Err(format!("expected OFFSET in joint {name:?}"));
    }
    let mut o = [0.0f64; 3];
    for v in &mut o {
        *v = finite(tokens.next("an OFFSET number")?)?;
    }
    let channels = if end_site {
        Vec::new()
    } else {
        channels(tokens, &name)?
    };
    Ok(SourceJoint {
        name,
        parent,
        offset: DVec3::from_array(o),
        channels,
        end_site,
    })
}

/// A joint's name: every word up to the `{` (3ds Max writes "Bip01 L Thigh"), new in the file.
fn joint_name(tokens: &mut Tokens, t: &str, joints: &[SourceJoint]) -> Result<String, String> {
    let mut words: Vec<&str> = Vec::new();
    loop {
        let w = tokens.next("a joint name and \"{\"")?;
        if w == "{" {
            break;
        }
        if matches!(w, "}" | "OFFSET" | "CHANNELS" | "JOINT" | "End" | "MOTION") {
            return Err(format!(
                "expected \"{{\" after joint {:?}, found {w:?}",
                words.join(" ")
            ));
        }
        if words.len() == MAX_NAME_WORDS {
            return Err(format!(
                "a joint name of more than {MAX_NAME_WORDS} words, or no \"{{\" after {:?}",
                words.join(" ")
            ));
        }
        words.push(w);
    }
    if words.is_empty() {
        return Err(format!("{t} without a name"));
    }
    let n = words.join(" ");
    if joints.iter().any(|j| j.name == n) {
        return Err(format!("joint {n:?} is listed twice"));
    }
    Ok(n)
}

/// A joint's `CHANNELS` line: 0 to 6 channels, each at most once.
fn channels(tokens: &mut Tokens, name: &str) -> Result<Vec<Channel>, String> {
    if tokens.next("CHANNELS")? != "CHANNELS" {
        return Err(format!("expected CHANNELS in joint {name:?}"));
    }
    let n: usize = tokens
        .next("a channel count")?
        .parse()
        .ok()
        .filter(|n| *n <= 6)
        .ok_or_else(|| format!("bad CHANNELS count in joint {name:?} (0-6)"))?;
    let mut channels = Vec::new();
    for _ in 0..n {
        let s = tokens.next("a channel name")?;
        let c =
            Channel::parse(s).ok_or_else(|| format!("unknown channel {s:?} in joint {name:?}"))?;
        if channels.contains(&c) {
            return Err(format!("channel {s} twice in joint {name:?}"));
        }
        channels.push(c);
    }
    Ok(channels)
}

/// The `Frames:` and `Frame Time:` lines after `MOTION`: the frame count and the frame time,
/// within the frame rates and the length a motion may have.
fn motion_header(tokens: &mut Tokens) -> Result<(usize, f64), String> {
    if tokens.next("Frames:")? != "Frames:" {
        return Err("expected \"Frames:\" after MOTION".into());
    }
    let frames: usize = tokens
        .next("the frame count")?
        .parse()
        .map_err(|_| "bad Frames count".to_string())?;
    if frames == 0 {
        return Err("zero frames".into());
    }
    if tokens.next("Frame")? != "Frame" || tokens.next("Time:")? != "Time:" {
        return Err("expected \"Frame Time:\" after the frame count".into());
    }
    let dt: f64 = tokens
        .next("the frame time")?
        .parse()
        .map_err(|_| "bad Frame Time".to_string())?;
    check_frame_time(dt)?;
    if (frames - 1) as f64 * dt > MAX_SOURCE_SECONDS {
        return Err(format!(
            "{frames} frames of {dt} s, longer than the {MAX_SOURCE_SECONDS:.0} s a motion may last"
        ));
    }
    Ok((frames, dt))
}

/// The channel values: exactly `frames` x `per_frame` finite numbers, the rest of a text of
/// `text_len` bytes.
fn channel_values(
    tokens: Tokens,
    text_len: usize,
    frames: usize,
    per_frame: usize,
) -> Result<Vec<f32>, String> {
    let expected = frames
        .checked_mul(per_frame)
        .ok_or("too many frames for the channels")?;
    // Every number takes at least two bytes of text: more than that cannot be there.
    if expected > text_len / 2 + 1 {
        return Err(format!(
            "the file is too short for {frames} frames of {per_frame} channels"
        ));
    }
    let mut values: Vec<f32> = Vec::with_capacity(expected);
    for t in tokens.0 {
        if values.len() == expected {
            return Err(format!(
                "more numbers than {frames} frames of {per_frame} channels"
            ));
        }
        values.push(finite(t)? as f32);
    }
    if values.len() != expected {
        return Err(format!(
            "{} numbers for {frames} frames of {per_frame} channels (truncated?)",
            values.len()
        ));
    }
    Ok(values)
}

/// A BVH Frame Time (s) within [`MIN_FPS`]-[`MAX_FPS`] frames per second.
pub(crate) fn check_frame_time(dt: f64) -> Result<(), String> {
    if (1.0 / MAX_FPS as f64..=1.0 / MIN_FPS as f64).contains(&dt) {
        Ok(())
    } else {
        Err(format!(
            "Frame Time {dt} s is outside {MIN_FPS}-{MAX_FPS} fps"
        ))
    }
}

/// A number that is finite as a 32-bit float.
pub(crate) fn finite(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("bad number {s:?}"))?;
    if !v.is_finite() || v.abs() > f64::from(f32::MAX) {
        return Err(format!("value {s} is not a finite 32-bit number"));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_BONES: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
  JOINT Knee
  {
    OFFSET 0 -40 0
    CHANNELS 3 Xrotation Zrotation Yrotation
    End Site
    {
      OFFSET 0 -40 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.008333
0 90 0 0 0 0 0 0 0
10 90 0 90 0 0 90 0 0
";

    #[test]
    fn forward_kinematics_applies_channels_in_file_order() {
        let s = SourceMotion::parse(TWO_BONES).unwrap();
        assert_eq!(s.joints.len(), 3);
        assert!(s.joints[2].end_site);
        assert!((s.fps() - 120.0).abs() < 0.01);
        let p0 = s.world_positions(0);
        assert!((p0[2] - DVec3::new(0.0, 10.0, 0.0)).length() < 1e-9);
        // Frame 1: root turned 90 degrees about Y (no effect on a vertical bone), knee 90 about X:
        // the lower bone points along -Y rotated by Ry(90) Rx(90).
        let p1 = s.world_positions(1);
        let want = DVec3::new(10.0, 50.0, 0.0)
            + DQuat::from_rotation_y(90f64.to_radians())
                * DQuat::from_rotation_x(90f64.to_radians())
                * DVec3::new(0.0, -40.0, 0.0);
        assert!((p1[2] - want).length() < 1e-9, "{:?} vs {want:?}", p1[2]);
    }

    #[test]
    fn bad_files_are_one_line() {
        let cases = [
            (TWO_BONES.replace("Frames: 2", "Frames: 0"), "zero frames"),
            (
                TWO_BONES.replace("Frame Time: 0.008333", "Frame Time: 0"),
                "outside",
            ),
            (TWO_BONES.replace("10 90", "10 nan"), "finite"),
            (TWO_BONES.replace("10 90", "10 x"), "bad number"),
            (TWO_BONES.replace("CHANNELS 3", "CHANNELS 2"), "unexpected"),
            (TWO_BONES[..TWO_BONES.len() - 8].to_string(), "truncated"),
            (TWO_BONES.replace("Frames: 2", "Frames: 3"), "truncated"),
            (TWO_BONES.replace("JOINT Knee", "JOINT Hips"), "twice"),
            (
                TWO_BONES.replace("Xrotation Zrotation", "Xrotation Xrotation"),
                "twice",
            ),
            (
                TWO_BONES[..TWO_BONES.find("End Site").unwrap()].to_string(),
                "ends",
            ),
        ];
        for (text, want) in cases {
            let e = SourceMotion::parse(&text).unwrap_err();
            assert!(e.contains(want), "{e:?} should say {want:?}");
            assert!(!e.contains('\n'));
        }
    }
}
