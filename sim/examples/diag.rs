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
    let mut m = src.looped(30.0, 4.0, name.contains("turn"), 0.3, Default::default());
    if std::env::var_os("SLIDE").is_some() {
        for (t, f) in m.frames.iter_mut().enumerate() {
            f.root_pos.x += 0.5 * t as f32 / 30.0;
        }
    }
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
    let (out, r) = project(&h, &m, &mut TrackingPolicy::new(), &cfg).unwrap();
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
    for fname in ["right_ankle", "left_ankle"] {
        let foot = h.joint_index(fname).unwrap();
        let mut line = String::new();
        for t in 1..out.frames.len().min(60) {
            let a = sim::fk::forward_kinematics(&h, &out.frames[t - 1]);
            let b = sim::fk::forward_kinematics(&h, &out.frames[t]);
            let pa = sim::fk::body_lowest_points(&h, &a)[foot].unwrap();
            let pb = sim::fk::body_lowest_points(&h, &b)[foot].unwrap();
            if pa.y < 0.005 && pb.y < 0.005 {
                let m = a[foot].inverse().transform_point(pa);
                let now = b[foot].transform_point(m);
                line += &format!(
                    "{t}:{:.0} ",
                    ((now.x - pa.x).powi(2) + (now.z - pa.z).powi(2)).sqrt() * 1000.0
                );
            }
        }
        println!("{fname} slide mm/frame: {line}");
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
