//! The bundled clips through the importer, the codec, mirroring and the JSON format.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use glam::Vec3;
use serde_json::Value;
use sim::codec::{decode, encode};
use sim::fk::joint_positions;
use sim::formats::deepmimic::read_deepmimic;
use sim::motion::{JointValue, Motion};

fn max_joint_error_mm(h: &sim::Humanoid, a: &Motion, b: &Motion) -> f32 {
    assert_eq!(a.frames.len(), b.frames.len());
    let mut worst = 0.0f32;
    for (fa, fb) in a.frames.iter().zip(&b.frames) {
        for (pa, pb) in joint_positions(h, fa).iter().zip(joint_positions(h, fb)) {
            worst = worst.max((*pa - pb).length() * 1000.0);
        }
    }
    worst
}

#[test]
fn codec_round_trip_is_within_a_millimetre_on_every_clip() {
    let h = common::humanoid();
    let cat = common::catalogue();
    assert_eq!(cat.clips.len(), 20);
    let mut worst = 0.0f32;
    for clip in &cat.clips {
        let m = cat.load_motion(clip, &h).expect("clip loads");
        let (features, start) = encode(&h, &m).expect("encodes");
        assert_eq!(features.frames(), m.frames.len());
        let back = decode(&h, &features, start).expect("decodes");
        let err = max_joint_error_mm(&h, &m, &back);
        assert!(
            err < 1.0,
            "{}: codec round trip error {err:.4} mm",
            clip.name
        );
        worst = worst.max(err);
    }
    println!("codec round trip: worst joint position error {worst:.5} mm over all 20 clips");
}

#[test]
fn codec_round_trip_holds_over_long_looped_sequences() {
    let h = common::humanoid();
    for name in ["walker_turn_left1", "run", "cartwheel"] {
        let clip = read_deepmimic(&common::deepmimic(name), &h).expect("reads");
        let m = clip.looped(30.0, 20.0, true, 0.3, Default::default());
        let (f, start) = encode(&h, &m).expect("encodes");
        let err = max_joint_error_mm(&h, &m, &decode(&h, &f, start).expect("decodes"));
        assert!(err < 1.0, "{name}: {err:.4} mm after 20 s");
    }
}

#[test]
fn codec_is_heading_invariant() {
    let h = common::humanoid();
    let m = common::clip("walker_turn_left0");
    let turn = glam::Quat::from_rotation_y(1.1);
    let mut turned = m.clone();
    for f in &mut turned.frames {
        f.root_pos = turn * f.root_pos + Vec3::new(3.0, 0.0, -2.0);
        f.root_rot = turn * f.root_rot;
    }
    let (a, _) = encode(&h, &m).expect("encodes");
    let (b, _) = encode(&h, &turned).expect("encodes");
    let worst = a
        .data
        .iter()
        .zip(&b.data)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    assert!(
        worst < 1e-4,
        "features change by {worst} when the motion is turned and moved"
    );
}

fn raw_frames(name: &str) -> Vec<Vec<f64>> {
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(common::deepmimic(name)).expect("read"))
            .expect("json");
    v["Frames"]
        .as_array()
        .expect("frames")
        .iter()
        .map(|f| {
            f.as_array()
                .expect("row")
                .iter()
                .map(|x| x.as_f64().unwrap_or(f64::NAN))
                .collect()
        })
        .collect()
}

#[test]
fn kick_quaternions_are_normalised() {
    let raw = raw_frames("kick");
    // The quirk is really in the file: the right hip (columns 16..20) shrinks to |q| = 0.58.
    let min_norm = raw
        .iter()
        .map(|f| f[16..20].iter().map(|x| x * x).sum::<f64>().sqrt())
        .fold(f64::INFINITY, f64::min);
    assert!(
        min_norm < 0.6,
        "kick's right hip quaternion norm goes down to {min_norm}"
    );
    let h = common::humanoid();
    let clip = read_deepmimic(&common::deepmimic("kick"), &h).expect("reads");
    assert!(clip.renormalised > 0);
    for p in &clip.poses {
        assert!((p.root_rot.length() - 1.0).abs() < 1e-5);
        for v in &p.joints {
            if let JointValue::Rot(q) = v {
                assert!((q.length() - 1.0).abs() < 1e-5);
            }
        }
    }
}

#[test]
fn roll_honours_its_double_frame_duration() {
    let raw = raw_frames("roll");
    let dts: Vec<f64> = raw.iter().map(|f| f[0]).collect();
    assert!(
        (dts[5] / dts[4] - 2.0).abs() < 0.05,
        "roll's frame 5 lasts twice as long: {:?}",
        &dts[3..7]
    );
    let h = common::humanoid();
    let clip = read_deepmimic(&common::deepmimic("roll"), &h).expect("reads");
    let total: f64 = dts[..dts.len() - 1].iter().sum();
    assert!(
        (clip.duration() as f64 - total).abs() < 1e-4,
        "duration {} vs {total}",
        clip.duration()
    );
    assert!(((clip.times[6] - clip.times[5]) / (clip.times[5] - clip.times[4]) - 2.0).abs() < 0.05);
    // Resampled at 30 fps: the frame at the middle of the long keyframe interval is half-way
    // between keyframes 5 and 6 (not at keyframe 6, as a uniform-dt reading would put it).
    let t_mid = 0.5 * (clip.times[5] + clip.times[6]);
    let mid = clip.sample(t_mid);
    let halfway = clip.poses[5].lerp(&clip.poses[6], 0.5);
    assert!((mid.root_pos - halfway.root_pos).length() < 1e-5);
    let m = clip.to_motion(30.0, Default::default());
    assert_eq!(m.frames.len(), (total * 30.0 + 0.05).floor() as usize + 1);
}

#[test]
fn quaternions_are_made_sign_continuous() {
    // walk.txt itself has no sign flips; spin's root flips four times, cartwheel's three.
    for name in ["spin", "cartwheel", "walk"] {
        sign_continuity(name, name != "walk");
    }
}

fn sign_continuity(name: &str, flips_in_file: bool) {
    let raw = raw_frames(name);
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let flips = raw
        .windows(2)
        .filter(|w| dot(&w[0][4..8], &w[1][4..8]) < 0.0)
        .count();
    assert_eq!(
        flips > 0,
        flips_in_file,
        "{name}: {flips} sign flips of the root in the file"
    );
    let h = common::humanoid();
    let clip = read_deepmimic(&common::deepmimic(name), &h).expect("reads");
    for w in clip.poses.windows(2) {
        assert!(w[0].root_rot.dot(w[1].root_rot) > 0.0);
        for (a, b) in w[0].joints.iter().zip(&w[1].joints) {
            if let (JointValue::Rot(a), JointValue::Rot(b)) = (a, b) {
                assert!(a.dot(*b) > 0.0);
            }
        }
    }
    assert!(clip.looping);
}

#[test]
fn loop_flag_is_read() {
    let h = common::humanoid();
    assert!(
        read_deepmimic(&common::deepmimic("walk"), &h)
            .expect("reads")
            .looping
    );
    assert!(
        !read_deepmimic(&common::deepmimic("kick"), &h)
            .expect("reads")
            .looping,
        "kick has \"Loop\": \"none\""
    );
}

#[test]
fn mirroring_reflects_every_joint_and_swaps_sides() {
    let h = common::humanoid();
    let m = common::clip("walker_turn_left0");
    let mm = m.mirrored(&h).expect("mirrors");
    assert_eq!(mm.meta.class.as_deref(), Some("turn_right"));
    for (f, g) in m.frames.iter().zip(&mm.frames) {
        let a = joint_positions(&h, f);
        let b = joint_positions(&h, g);
        for (i, pa) in a.iter().enumerate() {
            let pb = b[h.mirror_of(i)];
            assert!(
                (Vec3::new(pa.x, pa.y, -pa.z) - pb).length() < 1e-5,
                "joint {}",
                h.joints()[i].name
            );
        }
    }
    // Turning left, mirrored, turns right.
    let turn = |m: &Motion| {
        let hd = |i: usize| sim::motion::heading_of(m.frames[i].root_rot);
        sim::motion::wrap_angle(hd(m.frames.len() - 1) - hd(0))
    };
    assert!(turn(&m) > 0.3 && (turn(&m) + turn(&mm)).abs() < 1e-4);
    assert_eq!(
        mm.mirrored(&h).expect("mirrors").frames.len(),
        m.frames.len()
    );
}

#[test]
fn json_motion_round_trip_is_exact() {
    let h = common::humanoid();
    let m = common::clip("spinkick");
    let back = Motion::from_json(&m.to_json(&h).expect("writes"), &h).expect("reads back");
    assert_eq!(back.frames.len(), m.frames.len());
    assert_eq!(back.meta, m.meta);
    assert!(max_joint_error_mm(&h, &m, &back) < 1e-3);
}

#[test]
fn converted_clips_are_the_deepmimic_sources_resampled() {
    let h = common::humanoid();
    let cat = common::catalogue();
    for clip in &cat.clips {
        let bundled = cat.load_motion(clip, &h).expect("loads");
        let src = read_deepmimic(&cat.source_path(clip), &h).expect("reads");
        let fresh = src.to_motion(cat.fps, bundled.meta.clone());
        assert!(
            max_joint_error_mm(&h, &bundled, &fresh) < 1e-3,
            "{}: assets/clips is stale: run physdiff import-clips",
            clip.name
        );
    }
}

#[test]
fn looping_closes_the_seams() {
    let h = common::humanoid();
    // Largest per-frame joint displacement inside one pass vs across the looped seams.
    for name in ["walk", "spinkick", "walker_turn_right0"] {
        let clip = read_deepmimic(&common::deepmimic(name), &h).expect("reads");
        let one = clip.to_motion(30.0, Default::default());
        let looped = clip.looped(
            30.0,
            3.0 * clip.duration(),
            name.contains("turn"),
            0.3,
            Default::default(),
        );
        let step = |m: &Motion| {
            m.frames
                .windows(2)
                .map(|w| {
                    let a = joint_positions(&h, &w[0]);
                    let b = joint_positions(&h, &w[1]);
                    a.iter()
                        .zip(&b)
                        .map(|(p, q)| (*p - *q).length())
                        .fold(0.0f32, f32::max)
                })
                .fold(0.0f32, f32::max)
        };
        let (inside, across) = (step(&one), step(&looped));
        assert!(
            across < 1.25 * inside,
            "{name}: looped steps up to {across:.3} m, one pass {inside:.3} m"
        );
        // The character travels on: three cycles go about three times as far as one.
        let travel = |m: &Motion| {
            m.frames
                .windows(2)
                .map(|w| (w[1].root_pos - w[0].root_pos).length())
                .sum::<f32>()
        };
        assert!(travel(&looped) > 2.5 * travel(&one), "{name}");
    }
}
