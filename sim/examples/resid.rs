//! Diagnostics (not part of the product): the root residual a clip needs, frame by frame.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use sim::physics::*;
use sim::projection::*;
fn main() {
    let h = sim::asset::load_humanoid(std::path::Path::new("assets/humanoid.glb")).unwrap();
    let name = std::env::args().nth(1).unwrap_or("walk".into());
    let src = sim::deepmimic::read_deepmimic(
        std::path::Path::new(&format!("assets/clips/deepmimic/{name}.txt")),
        &h,
    )
    .unwrap();
    let mut m = src.looped(30.0, 2.0, name.contains("turn"), 0.3, Default::default());
    if std::env::var_os("STAND").is_some() {
        let f0 = grounded(&h, &m.frames[0]);
        m.frames.iter_mut().for_each(|f| *f = f0.clone());
    }
    let mut cfg = ProjectionConfig::default();
    cfg.residual_budget = std::env::var("B")
        .ok()
        .and_then(|x| x.parse().ok())
        .unwrap_or(1.0);
    let mut sim = SimCharacter::new(&h, cfg.sim.clone()).unwrap();
    let mass = sim.mass();
    let vels: Vec<_> = (0..m.frames.len())
        .map(|t| finite_difference_velocity(&m.frames, t, 30.0))
        .collect();
    sim.set_state(&grounded(&h, &m.frames[0]), &vels[0])
        .unwrap();
    let gains = root_gains(mass);
    let limits = root_limits(
        mass,
        cfg.residual_budget,
        cfg.torque_arm,
        cfg.up_fraction,
        cfg.horizontal_fraction,
    );
    let com = h.joints()[0].body.com;
    let mg = mass * 9.81;
    for t in 1..m.frames.len() {
        let target = &m.frames[t];
        let rc = target.root_pos + target.root_rot * com;
        let mut f = glam::Vec3::ZERO;
        let mut tq = glam::Vec3::ZERO;
        for _ in 0..cfg.sim.substeps {
            let pose = sim.pose();
            let (rl, ra) = sim.root_velocity();
            let obs = Observation {
                frame: t,
                substep: 0,
                pose: &pose,
                root_com: sim.root_com(),
                root_linear: rl,
                root_angular: ra,
                reference: target,
                reference_velocity: &vels[t],
                reference_com: rc,
                mass,
            };
            let a = TrackingPolicy::new().act(&obs);
            sim.drive_joints(&a.targets, &a.target_rates);
            sim.drive_root(&a.root, &gains, &limits);
            sim.step(1.0 / 180.0);
            let (ff, tt) = sim.applied_root_residual();
            f += ff / cfg.sim.substeps as f32;
            tq += tt / cfg.sim.substeps as f32;
        }
        let e = (sim.root_com() - rc) * 1000.0;
        let low = sim::fk::lowest_point_of_pose(&h, &sim::fk::forward_kinematics(&h, &sim.pose()))
            .unwrap()
            .0
            .y
            * 1000.0;
        let rlow = sim::fk::lowest_point_of_pose(&h, &sim::fk::forward_kinematics(&h, target))
            .unwrap()
            .0
            .y
            * 1000.0;
        print!("low sim {low:5.1} ref {rlow:5.1} ");
        println!(
            "t {t:2} F/mg ({:5.2},{:5.2},{:5.2}) torque ({:6.0},{:6.0},{:6.0}) com err mm ({:5.0},{:5.0},{:5.0}) contacts {}",
            f.x / mg,
            f.y / mg,
            f.z / mg,
            tq.x,
            tq.y,
            tq.z,
            e.x,
            e.y,
            e.z,
            sim.ground_contacts()
        );
    }
}
