//! Forward kinematics agrees with pybullet's own, for every body of every bundled clip.
//!
//! The fixture `sim/tests/fixtures/pybullet_fk.json` was made by `training/tools/pybullet_fk_fixture.py`
//! with pybullet 3.2.7: every third keyframe of each DeepMimic clip, each link's frame origin and
//! centre of mass in millimetres.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use serde_json::Value;
use sim::fk::forward_kinematics;
use sim::formats::deepmimic::read_deepmimic;

#[test]
fn fk_matches_pybullet_within_a_millimetre_on_all_clips() {
    let h = common::humanoid();
    let text = std::fs::read_to_string(common::repo().join("sim/tests/fixtures/pybullet_fk.json"))
        .expect("fixture");
    let fixture: Value = serde_json::from_str(&text).expect("fixture JSON");
    let links: Vec<&str> = fixture["links"]
        .as_array()
        .expect("links")
        .iter()
        .map(|v| v.as_str().unwrap_or(""))
        .collect();
    let index: Vec<usize> = links
        .iter()
        .map(|l| h.joint_index(l).unwrap_or_else(|| panic!("no joint {l}")))
        .collect();
    let clips = fixture["clips"].as_object().expect("clips");
    assert_eq!(clips.len(), 20, "the fixture covers all 20 clips");
    let mut worst = (0.0f32, String::new());
    let mut checked = 0;
    for (name, rows) in clips {
        let clip = read_deepmimic(&common::deepmimic(name), &h).expect("clip reads");
        for row in rows.as_array().expect("rows") {
            let frame = row["frame"].as_u64().expect("frame") as usize;
            let world_from_body = forward_kinematics(&h, &clip.poses[frame]);
            for key in ["link_frame", "com"] {
                let v: Vec<f32> = row[key]
                    .as_array()
                    .expect("values")
                    .iter()
                    .map(|x| x.as_f64().unwrap_or(f64::NAN) as f32)
                    .collect();
                for (k, &ji) in index.iter().enumerate() {
                    let reference = glam::Vec3::new(v[3 * k], v[3 * k + 1], v[3 * k + 2]) / 1000.0;
                    let local = if key == "com" {
                        h.joints()[ji].body.com
                    } else {
                        glam::Vec3::ZERO
                    };
                    let ours = world_from_body[ji].transform_point(local);
                    let err = (ours - reference).length() * 1000.0;
                    if err > worst.0 {
                        worst = (err, format!("{name} frame {frame} {} {key}", links[k]));
                    }
                    checked += 1;
                }
            }
        }
    }
    println!(
        "checked {checked} positions; worst error {:.4} mm at {}",
        worst.0, worst.1
    );
    assert!(checked > 15_000);
    assert!(
        worst.0 < 1.0,
        "worst FK error {:.3} mm at {}",
        worst.0,
        worst.1
    );
}
