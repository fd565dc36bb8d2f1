//! The humanoid asset: made from the URDF, read back identically, the right size and mass, and
//! valid glTF by the Khronos validator.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use glam::{Quat, Vec3};
use sim::fk::{forward_kinematics, lowest_point_of_pose};
use sim::humanoid::JointKind;
use sim::motion::{JointValue, Pose};

#[test]
fn asset_is_what_the_urdf_importer_makes() {
    let from_glb = common::humanoid();
    let from_urdf =
        sim::formats::urdf::load_urdf(&common::repo().join("assets/source/humanoid.urdf"), 0.25)
            .expect("URDF loads");
    assert_eq!(
        from_glb, from_urdf,
        "assets/humanoid.glb is stale: run physdiff make-humanoid (see docs/formats.md)"
    );
    let bytes = sim::formats::asset::humanoid_to_glb(&from_urdf).expect("encodes");
    assert_eq!(
        sim::formats::asset::humanoid_from_gltf(&bytes).expect("decodes"),
        from_urdf
    );
}

#[test]
#[allow(clippy::approx_constant)] // the URDF says -3.14, not -pi
fn humanoid_has_deepmimics_joints_masses_and_size() {
    let h = common::humanoid();
    assert_eq!(h.joints().len(), 15);
    assert_eq!(h.motion_joints().len(), 12);
    assert!((h.total_mass() - 45.0).abs() < 1e-4);
    let knee = &h.joints()[h.joint_index("right_knee").unwrap()];
    assert_eq!(
        knee.kind,
        JointKind::Revolute {
            axis: Vec3::Z,
            lower: -3.14,
            upper: 0.0
        }
    );
    assert_eq!(
        h.mirror_of(h.joint_index("left_elbow").unwrap()),
        h.joint_index("right_elbow").unwrap()
    );
    // The zero pose stands 1.619 m tall with the root 0.881 m above the soles (notes/data.md).
    let zero = Pose {
        root_pos: Vec3::ZERO,
        root_rot: Quat::IDENTITY,
        joints: h
            .motion_joints()
            .iter()
            .map(|&i| {
                if matches!(h.joints()[i].kind, JointKind::Spherical) {
                    JointValue::Rot(Quat::IDENTITY)
                } else {
                    JointValue::Angle(0.0)
                }
            })
            .collect(),
    };
    let world_from_body = forward_kinematics(&h, &zero);
    let (low, _) = lowest_point_of_pose(&h, &world_from_body).unwrap();
    assert!((low.y + 0.881).abs() < 1e-3, "sole at {}", low.y);
    let neck = h.joint_index("neck").unwrap();
    let head = world_from_body[neck].translation.y + 0.175 + 0.1025;
    assert!(
        (head - low.y - 1.619).abs() < 1e-3,
        "height {}",
        head - low.y
    );
    // Inertia from the shapes: symmetric positive definite for every body.
    for j in h.joints() {
        let i = j.body.inertia_about_com();
        assert!(
            i.determinant() > 0.0 && i.x_axis.x > 0.0 && (i.y_axis.x - i.x_axis.y).abs() < 1e-9,
            "{}",
            j.name
        );
    }
    // The pelvis: a sphere of 6 kg, radius 0.09, I = 2/5 m r^2 about its centre (= the COM).
    let pelvis = h.joints()[0].body.inertia_about_com();
    assert!((pelvis.x_axis.x - 0.4 * 6.0 * 0.09 * 0.09).abs() < 1e-6);
}

#[test]
fn gltf_validator_reports_no_errors() {
    if let Some(report) = common::gltf_validator_report(&common::repo().join("assets/humanoid.glb"))
    {
        assert_eq!(report["errors"], 0, "{report}");
    }
}
