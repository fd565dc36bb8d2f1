//! Retargeting BVH of other skeletons: real Bandai-Namco takes, a round trip through this
//! project's own BVH with its joints renamed, its rest pose changed, in centimetres and +Z up, and
//! bad input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use glam::{EulerRot, Quat, Vec3};
use sim::fk::{forward_kinematics, joint_positions};
use sim::formats::bvh_source::SourceMotion;
use sim::formats::read_motion_with;
use sim::humanoid::{Humanoid, JointKind};
use sim::motion::{JointValue, Motion};
use sim::retarget::{RetargetOptions, SkeletonMap, Units, UpAxis, retarget};

const TAKES: [&str; 4] = [
    "dataset-1_walk_normal_001",
    "dataset-1_kick_normal_001",
    "dataset-2_wave-left-hand_normal_001",
    "dataset-2_walk-turn-left_normal_001",
];

#[test]
fn bandai_namco_takes_retarget_upright_on_the_ground() {
    let h = common::humanoid();
    for take in TAKES {
        let loaded =
            read_motion_with(&common::bandai_take(take), &h, &RetargetOptions::default()).unwrap();
        let r = loaded.retarget.expect("a foreign skeleton is retargeted");
        let m = loaded.motion;
        eprintln!("{take}: {} {:?}", r.summary(), r.metrics);
        assert_eq!(r.map, "bandai-namco", "{take}");
        assert_eq!((r.units, r.up), (Units::Cm, UpAxis::Y), "{take}");
        assert!(r.units_detected && r.up_detected);
        assert!(
            (1.4..2.0).contains(&r.source_height_m),
            "{take}: height {}",
            r.source_height_m
        );
        assert_eq!(m.fps, 30.0);
        let src_seconds = (r.source_frames - 1) as f32 / r.source_fps as f32;
        assert!((m.duration() - src_seconds).abs() < 0.04, "{take}");
        // Upright: the head above the pelvis above the feet, in every frame.
        let neck = h.joint_index("neck").unwrap();
        let ankle = h.joint_index("right_ankle").unwrap();
        let left_ankle = h.joint_index("left_ankle").unwrap();
        for (i, f) in m.frames.iter().enumerate() {
            let p = joint_positions(&h, f);
            assert!(
                p[neck].y > p[0].y + 0.3 && p[0].y > p[ankle].y.min(p[left_ankle].y) + 0.5,
                "{take} frame {i}: neck {} root {} ankle {}",
                p[neck].y,
                p[0].y,
                p[ankle].y
            );
        }
        // On the ground, not in it; the feet keep the source's contacts.
        assert!(r.metrics.penetrate_mm < 2.0, "{take}: {:?}", r.metrics);
        assert!(r.metrics.float_mm < 5.0, "{take}: {:?}", r.metrics);
        assert!(
            r.retargeted_foot_slide_mm < r.source_foot_slide_mm * 1.5 + 1.0,
            "{take}: {}",
            r.summary()
        );
        assert!(r.hinge_loss_mean_deg < 5.0, "{take}: {}", r.summary());
        // Deterministic.
        let again =
            read_motion_with(&common::bandai_take(take), &h, &RetargetOptions::default()).unwrap();
        assert_eq!(m.to_json(&h).unwrap(), again.motion.to_json(&h).unwrap());
    }
}

/// A foreign BVH of a humanoid motion: joints renamed (`Bone0`, `Bone1`, ...), every joint's
/// frame turned by its own rotation `C_j` (offsets `C_p^-1 o_j`, rotations `C_p^-1 R_j C_j`, so
/// the posed positions are unchanged), channels `Xrotation Yrotation Zrotation` on every joint and
/// positions on the root, centimetres, +Z up.
fn foreign_bvh(h: &Humanoid, m: &Motion) -> (String, SkeletonMap) {
    foreign_bvh_named(h, m, &|j| format!("Bone{j}"))
}

/// [`foreign_bvh`] with the joints named by `name` (joint index -> name).
fn foreign_bvh_named(
    h: &Humanoid,
    m: &Motion,
    name: &dyn Fn(usize) -> String,
) -> (String, SkeletonMap) {
    let joints = h.joints();
    let n = joints.len();
    let c: Vec<Quat> = (0..n)
        .map(|j| {
            let a = j as f32;
            Quat::from_euler(EulerRot::XYZ, 0.7 * a + 0.3, 1.3 - 0.4 * a, 0.2 * a - 1.0)
        })
        .collect();
    let up = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2); // +Y -> +Z
    let mut children = vec![Vec::new(); n];
    for (i, j) in joints.iter().enumerate() {
        if let Some(p) = j.parent {
            children[p].push(i);
        }
    }
    let mut out = String::from("HIERARCHY\n");
    let mut order = Vec::new();
    fn write(
        j: usize,
        h: &Humanoid,
        c: &[Quat],
        children: &[Vec<usize>],
        name: &dyn Fn(usize) -> String,
        out: &mut String,
        order: &mut Vec<usize>,
    ) {
        let joint = &h.joints()[j];
        let (kw, o) = match joint.parent {
            None => ("ROOT", Vec3::ZERO),
            Some(p) => ("JOINT", c[p].inverse() * joint.offset * 100.0),
        };
        out.push_str(&format!(
            "{kw} {}\n{{\nOFFSET {} {} {}\n",
            name(j),
            o.x,
            o.y,
            o.z
        ));
        if joint.parent.is_none() {
            out.push_str(
                "CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation\n",
            );
        } else {
            out.push_str("CHANNELS 3 Xrotation Yrotation Zrotation\n");
        }
        order.push(j);
        if children[j].is_empty() {
            // The tip: past the body's farthest shape centre, as motion_to_bvh writes it.
            let tip = joint
                .body
                .shapes
                .iter()
                .map(|s| s.body_from_shape.translation * 2.0)
                .max_by(|a, b| a.length().total_cmp(&b.length()))
                .unwrap_or(Vec3::Y * 0.05);
            let t = c[j].inverse() * tip * 100.0;
            out.push_str(&format!(
                "End Site\n{{\nOFFSET {} {} {}\n}}\n",
                t.x, t.y, t.z
            ));
        }
        for &k in &children[j] {
            write(k, h, c, children, name, out, order);
        }
        out.push_str("}\n");
    }
    write(0, h, &c, &children, name, &mut out, &mut order);
    out.push_str(&format!(
        "MOTION\nFrames: {}\nFrame Time: {}\n",
        m.frames.len(),
        1.0 / m.fps
    ));
    let deg = |q: Quat| {
        let (x, y, z) = q.to_euler(EulerRot::XYZ);
        [x.to_degrees(), y.to_degrees(), z.to_degrees()]
    };
    for f in &m.frames {
        let w = forward_kinematics(h, f);
        let mut vals: Vec<f32> = (up * f.root_pos * 100.0).to_array().to_vec();
        for &j in &order {
            let world_new = (match joints[j].parent {
                None => up,
                Some(_) => Quat::IDENTITY,
            }) * w[j].rotation
                * c[j];
            let local = match joints[j].parent {
                None => world_new,
                Some(p) => (w[p].rotation * c[p]).inverse() * (w[j].rotation * c[j]),
            };
            vals.extend(deg(local));
        }
        let line: Vec<String> = vals.iter().map(|v| format!("{v:.6}")).collect();
        out.push_str(&line.join(" "));
        out.push('\n');
    }
    let mut map = serde_json::Map::new();
    map.insert("root".into(), name(0).into());
    for (j, joint) in joints.iter().enumerate().skip(1) {
        if !matches!(joint.kind, JointKind::Fixed) {
            map.insert(joint.name.clone(), name(j).into());
        }
    }
    for side in ["right", "left"] {
        let w = h.joint_index(&format!("{side}_wrist")).unwrap();
        map.insert(format!("{side}_wrist"), name(w).into());
    }
    let text = serde_json::json!({"format": "physdiff-skeleton-map", "version": 1, "joints": map});
    let map = SkeletonMap::from_json(&text.to_string(), "round trip").unwrap();
    (out, map)
}

/// The clip with its lowest point on the ground over the whole motion, as retargeting leaves it.
fn grounded(h: &Humanoid, mut m: Motion) -> Motion {
    let low = sim::physics::metrics::lowest_heights(h, &m)
        .into_iter()
        .fold(f32::INFINITY, f32::min);
    for f in &mut m.frames {
        f.root_pos.y -= low;
    }
    m
}

/// Retargets `text` with `map`, everything else detected.
fn retarget_with(
    text: &str,
    h: &Humanoid,
    map: Option<SkeletonMap>,
) -> (Motion, sim::retarget::RetargetReport) {
    let src = SourceMotion::parse(text).unwrap();
    retarget(
        &src,
        h,
        &RetargetOptions {
            map,
            ..Default::default()
        },
    )
    .unwrap()
}

/// The largest distance between the joints of `a` and `b` frame by frame once `b` is moved by one
/// height for the whole motion (that of the first frame's root), and that height.
fn joint_gap(h: &Humanoid, a: &Motion, b: &Motion) -> (f32, f32) {
    let dy = b.frames[0].root_pos.y - a.frames[0].root_pos.y;
    let mut worst = 0.0f32;
    for (fa, fb) in a.frames.iter().zip(&b.frames) {
        for (p, q) in joint_positions(h, fa).iter().zip(joint_positions(h, fb)) {
            worst = worst.max((*p - q + Vec3::Y * dy).length());
        }
    }
    (worst, dy)
}

#[test]
fn own_export_renamed_reposed_in_cm_and_z_up_comes_back_within_a_millimetre() {
    let h = common::humanoid();
    for clip in ["walk", "dance_a", "cartwheel"] {
        let m = grounded(&h, common::clip(clip));
        let (text, map) = foreign_bvh(&h, &m);
        // Detected: cm and +Z up from the motion; the map given.
        let (back, r) = retarget_with(&text, &h, Some(map));
        assert_eq!((r.units, r.up), (Units::Cm, UpAxis::Z), "{clip}");
        assert!((r.leg_scale - 1.0).abs() < 1e-4, "{clip}: {}", r.leg_scale);
        assert_eq!(back.frames.len(), m.frames.len());
        let (worst_xz, dy) = joint_gap(&h, &m, &back);
        eprintln!(
            "{clip}: joint positions within {worst_xz} m after a ground height difference of {dy} m"
        );
        // The joints come back within a millimetre, up to the height at which the motion is put
        // on the ground: the original stands on its lowest point over the motion, the
        // retargeted motion on its planted feet (the foot's pitch calibrated where the source's
        // foot is planted; DeepMimic's planted feet are neither flat nor at one height).
        assert!(
            worst_xz < 1e-3,
            "{clip}: joint positions differ by {worst_xz} m"
        );
        assert!(dy.abs() < 3e-2, "{clip}: ground height differs by {dy} m");
        // The knees and elbows come back as they were.
        for (a, b) in m.frames.iter().zip(&back.frames) {
            for (x, y) in a.joints.iter().zip(&b.joints) {
                if let (JointValue::Angle(x), JointValue::Angle(y)) = (x, y) {
                    assert!((x - y).abs() < 0.02, "{clip}: hinge {x} vs {y}");
                }
            }
        }
    }
}

#[test]
fn bad_input_is_one_line() {
    let h = common::humanoid();
    let walk = std::fs::read_to_string(common::bandai_take(TAKES[0])).unwrap();
    let no_legs = {
        // Rename the leg joints: a skeleton without legs for every built-in map.
        walk.replace("UpperLeg_L", "Thing_L")
            .replace("UpperLeg_R", "Thing_R")
            .replace("LowerLeg_L", "Other_L")
    };
    let src = SourceMotion::parse(&no_legs).unwrap();
    let e = retarget(&src, &h, &RetargetOptions::default()).unwrap_err();
    assert!(e.contains("right_hip") && e.contains("left_knee"), "{e}");
    assert!(e.contains("--skeleton-map"), "{e}");
    // A map naming for the right knee a joint the file lacks, or one not below the hip.
    let knee_at = |joint: &str| {
        let src = SourceMotion::parse(&walk).unwrap();
        let mut map = sim::retarget::detect_map(&src).unwrap();
        map.joints.insert("right_knee".into(), vec![joint.into()]);
        let opt = RetargetOptions {
            map: Some(map),
            ..Default::default()
        };
        retarget(&src, &h, &opt).unwrap_err()
    };
    let e = knee_at("Knee_Nowhere");
    assert!(e.contains("Knee_Nowhere") && e.contains("lacks"), "{e}");
    let e = knee_at("LowerArm_R");
    assert!(e.contains("not below"), "{e}");
    // Files: truncated, wrong counts, NaN, zero frames, frame time 0; one line each.
    let dir = common::temp_dir("retarget-bad");
    let frames_line = walk.lines().find(|l| l.starts_with("Frames:")).unwrap();
    let cases = [
        ("truncated", walk[..walk.len() / 2].to_string()),
        ("channels", walk.replacen("CHANNELS 6", "CHANNELS 3", 1)),
        ("nan", walk.replacen(" 0 ", " nan ", 200)),
        ("zero-frames", walk.replace(frames_line, "Frames: 0")),
        (
            "frame-time",
            walk.replace("Frame Time:\t0.0333333", "Frame Time:\t0"),
        ),
    ];
    for (tag, text) in cases {
        let p = dir.join(format!("{tag}.bvh"));
        std::fs::write(&p, text).unwrap();
        let e = read_motion_with(&p, &h, &RetargetOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            !e.contains('\n') && e.contains(&format!("{tag}.bvh")),
            "{tag}: {e}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_120_fps_source_comes_back_at_30_fps() {
    let h = common::humanoid();
    let m = grounded(&h, common::clip("walk"));
    let fast = m.resampled(120.0);
    let (text, map) = foreign_bvh(&h, &fast);
    let (back, r) = retarget_with(&text, &h, Some(map));
    assert_eq!(back.fps, 30.0);
    assert_eq!(back.frames.len(), m.frames.len());
    assert!((r.source_fps - 120.0).abs() < 1e-3);
    assert!(joint_gap(&h, &m, &back).0 < 1e-3);
}

#[test]
fn cmu_and_mixamo_names_are_detected_without_a_map() {
    let h = common::humanoid();
    let m = grounded(&h, common::clip("walk"));
    let cmu = |j: usize| -> String {
        let n = h.joints()[j].name.as_str();
        let side = |s: &str| {
            if n.starts_with("right") {
                format!("Right{s}")
            } else {
                format!("Left{s}")
            }
        };
        match n {
            "root" => "Hips".into(),
            "chest" => "Spine".into(),
            "neck" => "Neck".into(),
            _ if n.ends_with("_hip") => side("UpLeg"),
            _ if n.ends_with("_knee") => side("Leg"),
            _ if n.ends_with("_ankle") => side("Foot"),
            _ if n.ends_with("_shoulder") => side("Arm"),
            _ if n.ends_with("_elbow") => side("ForeArm"),
            _ if n.ends_with("_wrist") => side("Hand"),
            other => other.to_string(),
        }
    };
    for (prefix, want) in [("", "cmu"), ("mixamorig:", "mixamo")] {
        let (text, _) = foreign_bvh_named(&h, &m, &|j| format!("{prefix}{}", cmu(j)));
        let (back, r) = retarget_with(&text, &h, None);
        assert_eq!(r.map, want);
        assert!(joint_gap(&h, &m, &back).0 < 1e-3, "{want}");
    }
}

#[test]
fn biped_names_with_spaces_are_detected_without_a_map() {
    let h = common::humanoid();
    let m = grounded(&h, common::clip("walk"));
    // 3ds Max Biped: names of several words under a `Bip01 ` prefix.
    let biped = |j: usize| -> String {
        let n = h.joints()[j].name.as_str();
        let side = if n.starts_with("right") { "R" } else { "L" };
        let part = match n {
            "root" => return "Bip01 Pelvis".into(),
            "chest" => return "Bip01 Spine".into(),
            "neck" => return "Bip01 Neck".into(),
            _ if n.ends_with("_hip") => "Thigh",
            _ if n.ends_with("_knee") => "Calf",
            _ if n.ends_with("_ankle") => "Foot",
            _ if n.ends_with("_shoulder") => "UpperArm",
            _ if n.ends_with("_elbow") => "Forearm",
            _ => "Hand",
        };
        format!("Bip01 {side} {part}")
    };
    let (text, _) = foreign_bvh_named(&h, &m, &biped);
    assert!(text.contains("JOINT Bip01 L Thigh"));
    let (back, r) = retarget_with(&text, &h, None);
    assert_eq!(r.map, "biped");
    assert!(joint_gap(&h, &m, &back).0 < 1e-3);
    // A name that never ends is one line.
    let e =
        SourceMotion::parse(&text.replacen("Bip01 L Thigh\n{", "Bip01 L Thigh", 1)).unwrap_err();
    assert_eq!(
        e,
        "expected \"{\" after joint \"Bip01 L Thigh\", found \"OFFSET\""
    );
}
