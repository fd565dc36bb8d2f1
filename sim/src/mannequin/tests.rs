use std::collections::HashMap;

use glam::{Mat4, Quat, Vec3};

use super::bind_pose::bind_pose;
use super::volumes::{Volume, volumes};
use super::*;
use crate::formats::read_motion;
use crate::humanoid::JointKind;
use crate::motion::JointValue;
use crate::physics::test_support::{humanoid, root};

#[test]
fn the_mannequin_is_closed_small_normalised_and_deterministic() {
    let h = humanoid();
    let m = Mannequin::build(&h).unwrap_or_else(|e| panic!("{e}"));
    let triangles = m.mesh.indices.len() / 3;
    assert!((5_000..=MAX_TRIANGLES).contains(&triangles), "{triangles}");
    assert_eq!(super::surface_nets::open_edges(&m.mesh), 0);
    for (js, ws) in m.joints.iter().zip(&m.weights) {
        assert!((ws.iter().sum::<f32>() - 1.0).abs() < 1e-5, "{ws:?}");
        assert!(ws.iter().all(|w| (0.0..=1.0).contains(w)));
        assert!(js.iter().all(|&j| usize::from(j) < h.joints().len()));
    }
    // Some vertices blend across a joint, most follow one body.
    let blended = m.weights.iter().filter(|w| w[1] > 0.0).count();
    assert!(
        blended > m.weights.len() / 20 && blended < m.weights.len() / 2,
        "{blended}"
    );
    assert_eq!(Mannequin::build(&h).ok().as_ref(), Some(&m));
    // The viewer's coarser one is closed too, with fewer triangles.
    let coarse = Mannequin::build_with_cell(&h, VIEW_CELL).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(super::surface_nets::open_edges(&coarse.mesh), 0);
    assert!(coarse.mesh.indices.len() * 2 < m.mesh.indices.len());
    // The skin wraps the head, the hands and the feet: the mesh spans the body.
    let (lo, hi) = m.mesh.bounds();
    assert!(hi[1] - lo[1] > 1.5 && hi[2] - lo[2] > 0.45, "{lo:?} {hi:?}");
}

#[test]
fn in_the_bind_pose_the_skin_is_where_it_was_built() {
    let h = humanoid();
    let m = Mannequin::build(&h).unwrap_or_else(|e| panic!("{e}"));
    let posed = m.skinned(&m.skinning(&h, &bind_pose(&h)));
    for (a, b) in posed.iter().zip(&m.mesh.positions) {
        assert!(a.distance(Vec3::from(*b)) < 1e-5);
    }
}

/// The distance from a posed vertex to the nearest posed volume of the joints that move it.
fn distance_to_bones(vols: &[Volume], matrices: &[Mat4], v: Vec3, js: &[u16], ws: &[f32]) -> f32 {
    js.iter()
        .zip(ws)
        .filter(|(_, w)| **w > 0.0)
        .flat_map(|(&j, _)| {
            let j = usize::from(j);
            let at_rest = matrices[j].inverse().transform_point3(v);
            vols.iter()
                .filter(move |vol| vol.joint == j)
                .map(move |vol| vol.solid.distance(at_rest).abs())
        })
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn posed_by_clips_every_vertex_stays_near_its_bones() {
    let h = humanoid();
    let m = Mannequin::build(&h).unwrap_or_else(|e| panic!("{e}"));
    let vols = volumes(&h, &m.bind);
    for clip in ["walk", "dance_a", "cartwheel"] {
        let path = root().join(format!("assets/clips/{clip}.json"));
        let motion = read_motion(&path, &h)
            .unwrap_or_else(|e| panic!("{e}"))
            .motion;
        let mut worst = 0.0f32;
        for pose in motion.frames.iter().step_by(3) {
            let matrices = m.skinning(&h, pose);
            for (k, v) in m.skinned(&matrices).into_iter().enumerate() {
                let d = distance_to_bones(&vols, &matrices, v, &m.joints[k], &m.weights[k]);
                worst = worst.max(d);
            }
        }
        assert!(worst < 0.03, "{clip}: a vertex {worst} m from its bones");
    }
}

/// The bind pose with joint `j` turned by `angle` about `axis` (its local frame; a revolute
/// joint: set to the angle).
fn bent(h: &Humanoid, j: usize, axis: Vec3, angle: f32) -> Pose {
    let mut pose = bind_pose(h);
    if let Some(k) = h.motion_joints().iter().position(|&x| x == j) {
        pose.joints[k] = match pose.joints[k] {
            JointValue::Angle(_) => JointValue::Angle(angle),
            JointValue::Rot(q) => JointValue::Rot(q * Quat::from_axis_angle(axis, angle)),
        };
    }
    pose
}

/// Mean distance of `vertices` from `centre`.
fn spread(points: &[Vec3], vertices: &[usize], centre: Vec3) -> f32 {
    vertices
        .iter()
        .map(|&i| points[i].distance(centre))
        .sum::<f32>()
        / vertices.len() as f32
}

#[test]
fn joints_at_their_limits_and_twisted_do_not_collapse() {
    let h = humanoid();
    let m = Mannequin::build(&h).unwrap_or_else(|e| panic!("{e}"));
    let rest: Vec<Vec3> = m.mesh.positions.iter().map(|p| Vec3::from(*p)).collect();
    for &j in h.motion_joints() {
        // The vertices that blend across joint j and its parent.
        let Some(parent) = h.joints()[j].parent else {
            continue;
        };
        let shared: Vec<usize> = (0..rest.len())
            .filter(|&i| {
                let has = |x: usize| {
                    m.joints[i]
                        .iter()
                        .zip(&m.weights[i])
                        .any(|(&k, &w)| usize::from(k) == x && w > 0.2)
                };
                has(j) && has(parent)
            })
            .collect();
        if shared.len() < 10 {
            continue;
        }
        let before = spread(&rest, &shared, m.bind[j].translation);
        let bends: Vec<(Vec3, f32)> = match h.joints()[j].kind {
            JointKind::Revolute { axis, lower, upper } => vec![(axis, lower), (axis, upper)],
            _ => {
                // Twisted half a turn each way about the bone below the joint (its child's
                // direction, or down).
                let child = (0..h.joints().len()).find(|&c| h.joints()[c].parent == Some(j));
                let axis = child
                    .map(|c| h.joints()[c].offset.normalize_or(Vec3::NEG_Y))
                    .unwrap_or(Vec3::NEG_Y);
                vec![(axis, 1.4), (axis, -1.4)]
            }
        };
        for (axis, angle) in bends {
            let pose = bent(&h, j, axis, angle);
            let matrices = m.skinning(&h, &pose);
            let posed = m.skinned(&matrices);
            let centre = matrices[j].transform_point3(m.bind[j].translation);
            let after = spread(&posed, &shared, centre);
            let name = &h.joints()[j].name;
            assert!(
                after > 0.6 * before,
                "{name} at {angle} rad: spread {after} m, {before} m at rest"
            );
        }
    }
}

/// Whether segment `p q` crosses triangle `t` strictly inside both (Moller-Trumbore).
fn segment_crosses(p: Vec3, q: Vec3, t: [Vec3; 3]) -> bool {
    let (e1, e2, d) = (t[1] - t[0], t[2] - t[0], q - p);
    let h = d.cross(e2);
    let a = e1.dot(h);
    if a.abs() < 1e-12 {
        return false;
    }
    let s = p - t[0];
    let u = s.dot(h) / a;
    let qv = s.cross(e1);
    let v = d.dot(qv) / a;
    let w = e2.dot(qv) / a;
    let eps = 1e-4;
    u > eps && v > eps && u + v < 1.0 - eps && w > eps && w < 1.0 - eps
}

#[test]
fn at_rest_the_surface_does_not_cross_itself() {
    let h = humanoid();
    let m = Mannequin::build(&h).unwrap_or_else(|e| panic!("{e}"));
    let tri = |k: usize| -> [Vec3; 3] {
        let i = &m.mesh.indices[3 * k..3 * k + 3];
        [0, 1, 2].map(|c| Vec3::from(m.mesh.positions[i[c] as usize]))
    };
    let n = m.mesh.indices.len() / 3;
    let key = |p: Vec3| (p / (2.0 * CELL)).floor().as_ivec3();
    let mut buckets: HashMap<glam::IVec3, Vec<usize>> = HashMap::new();
    for k in 0..n {
        let c = key(tri(k).iter().copied().sum::<Vec3>() / 3.0);
        buckets.entry(c).or_default().push(k);
    }
    let mut crossings = 0;
    for a in 0..n {
        let ta = tri(a);
        let ia = &m.mesh.indices[3 * a..3 * a + 3];
        let c = key(ta.iter().copied().sum::<Vec3>() / 3.0);
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let Some(others) = buckets.get(&(c + glam::IVec3::new(dx, dy, dz))) else {
                        continue;
                    };
                    for &b in others {
                        let ib = &m.mesh.indices[3 * b..3 * b + 3];
                        if b == a || ia.iter().any(|i| ib.contains(i)) {
                            continue;
                        }
                        let tb = tri(b);
                        if (0..3).any(|e| segment_crosses(ta[e], ta[(e + 1) % 3], tb)) {
                            crossings += 1;
                        }
                    }
                }
            }
        }
    }
    assert_eq!(crossings, 0, "{crossings} edges cross another triangle");
}

#[test]
fn a_humanoid_without_shapes_has_no_mannequin() {
    let mut joints = humanoid().joints().to_vec();
    joints.iter_mut().for_each(|j| j.body.shapes.clear());
    let bare = Humanoid::new(joints).unwrap_or_else(|e| panic!("{e}"));
    let err = Mannequin::build(&bare).err().map(|e| e.to_string());
    assert_eq!(
        err.as_deref(),
        Some("mannequin: the humanoid has no shapes")
    );
}
