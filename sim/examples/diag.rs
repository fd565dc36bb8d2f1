//! Diagnostics of the tracker on one clip (not part of the product): per-frame errors.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use sim::projection::*;
fn main() {
    let h = sim::asset::load_humanoid(std::path::Path::new("assets/humanoid.glb")).unwrap();
    let name = std::env::args().nth(1).unwrap_or("walk".into());
    let src = sim::deepmimic::read_deepmimic(
        std::path::Path::new(&format!("assets/clips/deepmimic/{name}.txt")),
        &h,
    )
    .unwrap();
    let m = src.looped(30.0, 4.0, name.contains("turn"), 0.3, Default::default());
    let mut sim = sim::physics::SimCharacter::new(&h, Default::default()).unwrap();
    let gs: f32 = std::env::var("GS")
        .ok()
        .and_then(|x| x.parse().ok())
        .unwrap_or(1.0);
    let mut cfg = ProjectionConfig::default();
    cfg.sim.gain_scale = gs;
    let v = sim::physics::finite_difference_velocity(&m.frames, 0, 30.0);
    sim.set_state(&m.frames[0], &v).unwrap();
    let p = sim.pose();
    println!(
        "readback error after set_state: {:.3} mm",
        pose_distance(&h, &p, &m.frames[0]) * 1000.0
    );
    let ours = sim::fk::forward_kinematics(&h, &m.frames[0]);
    for (i, (a, b)) in sim.world_from_body().iter().zip(&ours).enumerate() {
        println!(
            "  {} rapier {:?} ours {:?}",
            h.joints()[i].name,
            a.translation,
            b.translation
        );
    }
    let (out, r) = project(&h, &m, &mut TrackingPolicy, &cfg).unwrap();
    for t in (0..m.frames.len()).step_by(3).take(14) {
        let a = sim::fk::joint_positions(&h, &out.frames[t]);
        let b = sim::fk::joint_positions(&h, &m.frames[t]);
        let root = (a[0] - b[0]) * 1000.0;
        let rel: f32 = a
            .iter()
            .zip(&b)
            .map(|(x, y)| ((*x - a[0]) - (*y - b[0])).length())
            .sum::<f32>()
            / a.len() as f32
            * 1000.0;
        let rerr = sim::physics::rotation_error(m.frames[t].root_rot, out.frames[t].root_rot);
        println!(
            "t {t:3} err {:6.1} root ({:6.1},{:6.1},{:6.1}) root-relative {:6.1} contacts {} root rot err deg ({:5.1},{:5.1},{:5.1})",
            r.tracking_error_mm[t],
            root.x,
            root.y,
            root.z,
            rel,
            r.contacts[t],
            rerr.x.to_degrees(),
            rerr.y.to_degrees(),
            rerr.z.to_degrees()
        );
    }
    println!("resets {:?}", r.reset_frames);
    let foot = h.joint_index("right_ankle").unwrap();
    let mut prev: Option<glam::Vec3> = None;
    for t in 0..40 {
        let s = sim::fk::body_lowest_points(&h, &sim::fk::forward_kinematics(&h, &out.frames[t]))
            [foot]
            .unwrap();
        let q = sim::fk::body_lowest_points(&h, &sim::fk::forward_kinematics(&h, &m.frames[t]))
            [foot]
            .unwrap();
        let dxz = prev.map_or(0.0, |p| ((s.x - p.x).powi(2) + (s.z - p.z).powi(2)).sqrt());
        println!(
            "t {t:2} sim foot y {:6.1} mm ref foot y {:6.1} mm  sim dxz {:5.1} mm  sim x {:6.3} ref x {:6.3} contacts {}",
            s.y * 1000.0,
            q.y * 1000.0,
            dxz * 1000.0,
            s.x,
            q.x,
            r.contacts[t]
        );
        prev = Some(s);
    }
    for t in [6usize, 12, 18, 24] {
        let errs: Vec<String> = out.frames[t]
            .joints
            .iter()
            .zip(&m.frames[t].joints)
            .enumerate()
            .map(|(k, (a, b))| {
                let e = match (a, b) {
                    (sim::JointValue::Rot(a), sim::JointValue::Rot(b)) => {
                        sim::physics::rotation_error(*a, *b).length()
                    }
                    (sim::JointValue::Angle(a), sim::JointValue::Angle(b)) => (a - b).abs(),
                    _ => 0.0,
                };
                format!(
                    "{}:{:.0}",
                    h.joints()[h.motion_joints()[k]].name,
                    e.to_degrees()
                )
            })
            .collect();
        println!("t {t} joint errors deg {}", errs.join(" "));
    }
}
