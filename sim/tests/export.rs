//! Exports: BVH written and read back within 1 mm (every body's world position, all clips), glTF
//! animations that the Khronos validator accepts and that hold the motion frame for frame.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use sim::fk::forward_kinematics;
use sim::formats::bvh::{motion_from_bvh, motion_to_bvh};
use sim::formats::gltf::motions_to_glb;

/// Worst distance (mm) between the bodies of two motions over all frames.
fn worst_mm(h: &sim::Humanoid, a: &sim::Motion, b: &sim::Motion) -> f32 {
    assert_eq!(a.frames.len(), b.frames.len());
    let mut worst = 0.0f32;
    for (p, q) in a.frames.iter().zip(&b.frames) {
        for (x, y) in forward_kinematics(h, p)
            .iter()
            .zip(&forward_kinematics(h, q))
        {
            worst = worst.max((x.translation - y.translation).length() * 1000.0);
        }
    }
    worst
}

#[test]
fn bvh_round_trip_is_within_a_millimetre_on_every_clip() {
    let h = common::humanoid();
    let cat = common::catalogue();
    let mut worst = 0.0f32;
    for clip in &cat.clips {
        let m = cat.load_motion(clip, &h).unwrap();
        let text = motion_to_bvh(&h, &m).unwrap();
        let back = motion_from_bvh(&text, &h).unwrap();
        assert_eq!(back.fps, m.fps, "{}", clip.name);
        let w = worst_mm(&h, &m, &back);
        assert!(w < 1.0, "{}: {w} mm", clip.name);
        worst = worst.max(w);
    }
    eprintln!(
        "BVH round trip: worst {worst:.4} mm over {} clips",
        cat.clips.len()
    );
}

#[test]
fn bvh_of_another_skeleton_or_garbage_is_a_clear_error() {
    let h = common::humanoid();
    let m = common::clip("walk");
    let text = motion_to_bvh(&h, &m).unwrap();
    let renamed = text.replace("JOINT right_knee", "JOINT RightLeg");
    assert!(
        motion_from_bvh(&renamed, &h)
            .unwrap_err()
            .contains("RightLeg")
    );
    let short = text
        .lines()
        .take(text.lines().count() - 3)
        .collect::<Vec<_>>()
        .join("\n");
    assert!(
        motion_from_bvh(&short, &h)
            .unwrap_err()
            .contains("numbers for")
    );
    assert!(motion_from_bvh("", &h).is_err());
    assert!(motion_from_bvh(&text.replace("Frame Time: ", "Frame Time: -"), &h).is_err());
}

#[test]
fn glb_animation_holds_the_motion() {
    let h = common::humanoid();
    let m = common::clip("walk");
    let bytes = motions_to_glb(&h, &[("walk", &m)], 1.0).unwrap();
    let file = gltf::Gltf::from_slice(&bytes).unwrap();
    let blob = file.blob.clone();
    let anim = file.animations().next().expect("an animation");
    let motion_joints = h.motion_joints().len();
    // Root translation + root rotation + one rotation per animated joint.
    assert_eq!(anim.channels().count(), 2 + motion_joints);
    for ch in anim.channels() {
        let reader = ch.reader(|_| blob.as_deref());
        let times: Vec<f32> = reader.read_inputs().unwrap().collect();
        assert_eq!(times.len(), m.frames.len());
        assert!((times[1] - 1.0 / m.fps).abs() < 1e-6);
        if let Some(gltf::animation::util::ReadOutputs::Translations(t)) = reader.read_outputs() {
            let t: Vec<[f32; 3]> = t.collect();
            for (i, p) in m.frames.iter().enumerate() {
                assert!((glam::Vec3::from(t[i]) - p.root_pos).length() < 1e-6);
            }
        }
    }
}

#[test]
fn side_by_side_glb_passes_the_khronos_validator() {
    let h = common::humanoid();
    let m = common::clip("walk");
    let (projected, _) = sim::physics::project(
        &h,
        &m,
        &mut sim::physics::TrackingPolicy::new(),
        &Default::default(),
    )
    .unwrap();
    let dir = common::temp_dir("export-glb");
    let path = dir.join("walk.glb");
    sim::formats::write_motion(&h, &path, "physics", &projected, &[("kinematic", &m)]).unwrap();
    let doc = gltf::Gltf::open(&path).unwrap();
    // Two characters, each with its mannequin skinned to its own joint nodes.
    assert_eq!(doc.scenes().next().unwrap().nodes().count(), 4);
    let skins: Vec<_> = doc.skins().collect();
    assert_eq!(skins.len(), 2);
    for (skin, prefix) in skins.iter().zip(["physics/", "kinematic/"]) {
        let names: Vec<&str> = skin.joints().filter_map(|n| n.name()).collect();
        let expected: Vec<String> = h
            .joints()
            .iter()
            .map(|j| format!("{prefix}{}", j.name))
            .collect();
        assert_eq!(names, expected);
        assert!(skin.inverse_bind_matrices().is_some());
    }
    if let Some(report) = common::gltf_validator_report(&path) {
        assert_eq!(report["errors"], 0, "{report}");
        assert_eq!(report["warnings"], 0, "{report}");
    }
}

#[test]
fn unknown_extension_and_unwritable_directory_leave_nothing() {
    let h = common::humanoid();
    let m = common::clip("kick");
    let dir = common::temp_dir("export-bad");
    let bad = dir.join("kick.fbx");
    let e = sim::formats::write_motion(&h, &bad, "m", &m, &[]).unwrap_err();
    assert!(
        e.to_string().contains("expected .json, .glb or .bvh"),
        "{e}"
    );
    let missing = dir.join("no/such/dir/kick.bvh");
    assert!(sim::formats::write_motion(&h, &missing, "m", &m, &[]).is_err());
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert!(left.is_empty(), "{left:?}");
}

/// Blender (Debian's `blender`, headless) imports our .glb and .bvh with the right frame count and
/// the feet where physdiff's FK puts them (tools/blender/check_export.py). Skipped without Blender.
#[test]
fn blender_imports_glb_and_bvh_with_the_feet_in_place() {
    if std::process::Command::new("blender")
        .arg("--version")
        .output()
        .is_err()
    {
        eprintln!("skipped: blender is not installed");
        return;
    }
    let h = common::humanoid();
    let m = common::clip("walker_turn_left0");
    let dir = common::temp_dir("export-blender");
    let reference = dir.join("ref.json");
    let frames: Vec<Vec<[f32; 3]>> = m
        .frames
        .iter()
        .map(|p| {
            forward_kinematics(&h, p)
                .iter()
                .map(|t| t.translation.to_array())
                .collect()
        })
        .collect();
    let names: Vec<&str> = h.joints().iter().map(|j| j.name.as_str()).collect();
    let v = serde_json::json!({ "fps": m.fps, "joints": names, "positions": frames });
    std::fs::write(&reference, v.to_string()).unwrap();
    let script = common::repo().join("tools/blender/check_export.py");
    for (file, args) in [
        ("turn.bvh", vec![]),
        ("turn.glb", vec!["kinematic/", "1.0"]),
    ] {
        let path = dir.join(file);
        let other = m.clone();
        sim::formats::write_motion(&h, &path, "physics", &other, &[("kinematic", &m)]).unwrap();
        let out = std::process::Command::new("blender")
            .args(["-b", "--factory-startup", "--python"])
            .arg(&script)
            .arg("--")
            .arg(&path)
            .arg(&reference)
            .args(&args)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        let line = stdout
            .lines()
            .rfind(|l| l.starts_with("{\"file\""))
            .unwrap_or_else(|| panic!("no report from Blender: {stdout}"));
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        eprintln!("{r}");
        assert_eq!(r["ok"], true, "{r}");
        assert_eq!(r["frames"], m.frames.len(), "{r}");
        if file.ends_with(".glb") {
            // One skinned mesh (an armature modifier) per character, deforming with it.
            assert_eq!(r["skinned_meshes"], 2, "{r}");
            assert!(r["skin_moves_mm"].as_f64() > Some(100.0), "{r}");
        }
    }
}
