//! The physics projection on clips with artifacts added on purpose, determinism, and garbage in.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use glam::{Quat, Vec3};
use sim::Motion;
use sim::formats::deepmimic::read_deepmimic;
use sim::motion::JointValue;
use sim::physics::planting::PlantSettings;
use sim::physics::{PhysicsMetrics, physics_metrics};
use sim::physics::{ProjectionConfig, ProjectionReport, TrackingPolicy, project};

fn looped(name: &str, seconds: f32) -> Motion {
    let h = common::humanoid();
    let clip = read_deepmimic(&common::deepmimic(name), &h).unwrap();
    clip.looped(
        30.0,
        seconds,
        name.contains("turn"),
        0.3,
        Default::default(),
    )
}

fn projected(m: &Motion) -> (Motion, ProjectionReport, PhysicsMetrics) {
    projected_with(m, TrackingPolicy::new())
}

fn projected_with(
    m: &Motion,
    mut policy: TrackingPolicy,
) -> (Motion, ProjectionReport, PhysicsMetrics) {
    let h = common::humanoid();
    let (p, r) = project(&h, m, &mut policy, &ProjectionConfig::default()).unwrap();
    let metrics = physics_metrics(&h, &p);
    (p, r, metrics)
}

fn shifted(m: &Motion, dy: f32) -> Motion {
    let mut out = m.clone();
    out.frames.iter_mut().for_each(|f| f.root_pos.y += dy);
    out
}

/// The whole body drifts forward on top of the gait, so planted feet slide (0.5 m/s).
fn drifting(m: &Motion) -> Motion {
    let mut out = m.clone();
    for (t, f) in out.frames.iter_mut().enumerate() {
        f.root_pos.x += 0.5 * t as f32 / m.fps;
    }
    out
}

/// The body sways over its feet (3 cm, at 1.5 Hz forward-back and 1.1 Hz sideways, on top of
/// the gait), so planted feet slide back and forth without the body going anywhere faster.
fn swaying(m: &Motion) -> Motion {
    let mut out = m.clone();
    for (t, f) in out.frames.iter_mut().enumerate() {
        let time = t as f32 / m.fps;
        f.root_pos.x += 0.03 * (std::f32::consts::TAU * 1.5 * time).sin();
        f.root_pos.z += 0.03 * (std::f32::consts::TAU * 1.1 * time).cos();
    }
    out
}

/// Every joint rotation jittered by up to 0.08 rad about a pseudo-random axis, every frame.
fn jittered(m: &Motion) -> Motion {
    let mut out = m.clone();
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut rand = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
    };
    for f in &mut out.frames {
        for v in &mut f.joints {
            match v {
                JointValue::Rot(q) => {
                    let axis = Vec3::new(rand(), rand(), rand()).normalize_or(Vec3::X);
                    *q = (Quat::from_axis_angle(axis, 0.08 * rand()) * *q).normalize();
                }
                JointValue::Angle(a) => *a += 0.08 * rand(),
            }
        }
    }
    out
}

/// An artifact: its name, how to add it, and whether it adds foot sliding.
type Artifact = (&'static str, fn(&Motion) -> Motion, bool);

/// Mean metrics over several motions.
fn mean(ms: &[PhysicsMetrics]) -> PhysicsMetrics {
    let n = ms.len() as f32;
    let s = |f: fn(&PhysicsMetrics) -> f32| ms.iter().map(f).sum::<f32>() / n;
    PhysicsMetrics {
        penetrate_mm: s(|m| m.penetrate_mm),
        float_mm: s(|m| m.float_mm),
        skate_mm: s(|m| m.skate_mm),
        phys_err_mm: s(|m| m.phys_err_mm),
    }
}

/// Artifacts added on purpose to four clips of the walk family: after projection, penetrate and
/// float are at the level of the projected clean clips (within 3 mm) and, where the artifact adds
/// skate, it falls by at least 70 %. Averaged over the clips, because a single walk is chaotic (a
/// rounding difference in the target changes which frame a heel lands in, and skate by a few mm).
///
/// The clips are first lowered so that their median lowest point is on the ground: DeepMimic's
/// clips float 5-10 mm (see `notes/data.md`), which leaves most of their stance frames outside
/// the metric's 5 mm band, so that measured on them "before" would count only a fraction of the
/// sliding an artifact adds (swaying: 2.5 mm per frame unlowered, 8.4 lowered).
#[test]
fn artifacts_are_removed_by_projection() {
    // (artifact, whether skate is what it adds): a sunk motion's "skate" is the metric counting
    // swing feet under the ground as in contact, not sliding; raising adds none.
    let artifacts: [Artifact; 4] = [
        ("raised 10 cm", |m| shifted(m, 0.10), false),
        ("sunk 5 cm", |m| shifted(m, -0.05), false),
        ("swaying", swaying, true),
        ("jittered", jittered, true),
    ];
    check_artifacts(&artifacts);
}

/// A body that drifts 0.5 m/s faster than its gait (the feet slide forward 17 mm per stance
/// frame): planting the feet would need strides 0.4 m longer than the reference's, which a
/// tracking controller does not invent, so without the root's follow the feet are dragged
/// (lowered clips: skate 14.7 -> 17.8 mm per frame, 2026-12-15). With the root following the
/// planted feet (`PlantSettings::following`) the body lags behind instead: 14.7 -> 0.95 mm (-94 %,
/// with the stance correction capped at 2 cm; 2.6 at 5 cm, 2026-12-16; -35 % before three changes: a segment inside the motion starts where the shifted
/// targets are, not at the reference; stance is decided on the foot as the shifted body carries
/// it; the swing foot's clearance 5 -> 6.5 cm, since the lagging body's swing feet brushed the
/// ground at 3-4 m/s).
#[test]
fn drifting_body_does_not_drag_its_feet() {
    let artifacts: [Artifact; 1] = [("drifting", drifting, true)];
    check_artifacts_with(&artifacts, following);
}

fn following() -> TrackingPolicy {
    TrackingPolicy::with_planting(Some(PlantSettings::following()))
}

/// The root following the planted feet: a drifting body slides at most 3/4 as much as without
/// (the walk: 2.8 against 12.8 mm per frame, 2026-12-16; 0.86 against 17.6 on 2026-12-17, with the
/// targets moving within a frame), and a clean walk still tracks without resets.
#[test]
fn a_following_root_lets_a_drifting_body_slide_less() {
    let h = common::humanoid();
    let clean = grounded_clip(&h, &looped("walk", 4.0));
    let m = drifting(&clean);
    let (_, _, fixed) = projected(&m);
    let (_, r, follows) = projected_with(&m, following());
    println!(
        "drifting walk skate {} -> {} following, tracking {} mm",
        fixed.skate_mm, follows.skate_mm, r.mean_tracking_error_mm
    );
    assert!(
        follows.skate_mm < 0.75 * fixed.skate_mm,
        "skate {} (following) vs {} (not)",
        follows.skate_mm,
        fixed.skate_mm
    );
    assert!(r.mean_tracking_error_mm > 200.0, "the body lags: {r:?}");
    let (_, clean_report, _) = projected_with(&clean, following());
    assert_eq!(clean_report.resets, 0);
}

/// A walk whose root outruns its steps by 0.2 and 0.5 m/s (along its way), projected with its root
/// following the planted feet (`--root-follow always` for a given motion): the planted feet hold,
/// skate after projection at most 3 mm per frame (1.5-2.4 on 2026-12-21, against 7-21 with the
/// 8 cm correction a given motion is planted with otherwise), and the body lags instead.
#[test]
fn planted_feet_hold_under_a_drifting_root() {
    for name in ["walk", "walker_0walk_forward"] {
        let clean = looped(name, 4.0);
        let way = clean.frames[clean.frames.len() - 1].root_pos - clean.frames[0].root_pos;
        let along = glam::Vec3::new(way.x, 0.0, way.z).normalize_or_zero();
        for speed in [0.2, 0.5] {
            let mut m = clean.clone();
            for (t, f) in m.frames.iter_mut().enumerate() {
                f.root_pos += along * (speed * t as f32 / m.fps);
            }
            let (_, r, after) = projected_with(&m, following());
            println!(
                "{name} drifting {speed} m/s: skate {} mm, tracking {} mm",
                after.skate_mm, r.mean_tracking_error_mm
            );
            assert!(
                after.skate_mm <= 3.0,
                "{name} at {speed} m/s: skate {}",
                after.skate_mm
            );
            assert_eq!(r.resets, 0, "{name} at {speed} m/s");
        }
    }
}

/// Targets that move within a frame ([`ProjectionConfig::target_lead`] 1/3) slide the stance feet
/// of the walk family less than targets that jump to the next frame's every 1/30 s (lead 1): over
/// the six clips 0.73 -> 0.51 mm per frame (`physdiff project-clips --only walk [--target-lead
/// 1]`, late 2026-12-16). Here three of them, looped to 4 s and planted as `project-clips` does
/// ([`PlantSettings::given`]): at most 0.85 times the skate, and no reset.
#[test]
fn targets_moving_within_a_frame_slide_the_feet_less() {
    let h = common::humanoid();
    let clips = ["walk", "walker_turn_left0", "walker_turn_right0"].map(|c| looped(c, 4.0));
    let skate = |lead: f32| {
        let cfg = ProjectionConfig {
            target_lead: lead,
            ..Default::default()
        };
        clips
            .iter()
            .map(|m| {
                let mut policy = TrackingPolicy::with_planting(Some(PlantSettings::given()));
                let (p, r) = project(&h, m, &mut policy, &cfg).unwrap();
                assert_eq!(r.resets, 0, "lead {lead}: {r:?}");
                physics_metrics(&h, &p).skate_mm
            })
            .sum::<f32>()
            / clips.len() as f32
    };
    let (moving, jumping) = (skate(ProjectionConfig::default().target_lead), skate(1.0));
    println!("walk family skate: {moving} mm per frame moving, {jumping} jumping");
    assert!(
        moving < 0.85 * jumping,
        "skate {moving} (moving targets) vs {jumping} (jumping)"
    );
}

/// The clip moved vertically so that its median lowest point is on the ground.
fn grounded_clip(h: &sim::Humanoid, m: &Motion) -> Motion {
    let mut low = sim::physics::metrics::lowest_heights(h, m);
    low.sort_by(f32::total_cmp);
    shifted(m, -low.get(low.len() / 2).copied().unwrap_or(0.0))
}

fn check_artifacts(artifacts: &[Artifact]) {
    check_artifacts_with(artifacts, TrackingPolicy::new);
}

fn check_artifacts_with(artifacts: &[Artifact], policy: fn() -> TrackingPolicy) {
    let h = common::humanoid();
    let clips = [
        "walk",
        "walker_0walk_forward",
        "walker_turn_left0",
        "walker_turn_right1",
    ];
    let clean: Vec<Motion> = clips
        .iter()
        .map(|c| grounded_clip(&h, &looped(c, 4.0)))
        .collect();
    let runs: Vec<_> = clean.iter().map(|m| projected_with(m, policy())).collect();
    assert!(
        runs.iter().all(|r| r.1.resets == 0),
        "the clean clips track without resets"
    );
    let reference = mean(&runs.iter().map(|r| r.2).collect::<Vec<_>>());
    for &(what, make, skates) in artifacts {
        let inputs: Vec<Motion> = clean.iter().map(make).collect();
        let before = mean(
            &inputs
                .iter()
                .map(|m| physics_metrics(&h, m))
                .collect::<Vec<_>>(),
        );
        let after = mean(
            &inputs
                .iter()
                .map(|m| projected_with(m, policy()).2)
                .collect::<Vec<_>>(),
        );
        println!("{what}: before {before:?}\n  after {after:?}\n  clean projected {reference:?}");
        assert!(
            (after.penetrate_mm - reference.penetrate_mm).abs() <= 3.0,
            "{what}: penetrate {} vs {}",
            after.penetrate_mm,
            reference.penetrate_mm
        );
        assert!(
            (after.float_mm - reference.float_mm).abs() <= 3.0,
            "{what}: float {} vs {}",
            after.float_mm,
            reference.float_mm
        );
        if skates {
            assert!(
                after.skate_mm <= 0.3 * before.skate_mm,
                "{what}: skate {} -> {}",
                before.skate_mm,
                after.skate_mm
            );
        } else {
            assert!(
                after.skate_mm <= reference.skate_mm + 5.0,
                "{what}: skate {} vs clean {}",
                after.skate_mm,
                reference.skate_mm
            );
        }
    }
}

#[test]
fn projection_is_deterministic() {
    // 2 s run in one segment, 4 s in two threads (the default).
    for seconds in [2.0, 4.0] {
        let m = looped("run", seconds);
        let (a, ra, _) = projected(&m);
        let (b, rb, _) = projected(&m);
        assert_eq!(a, b, "same input, same output, bit for bit");
        assert_eq!(ra, rb);
        assert_eq!(ra.segments, if seconds < 3.0 { 1 } else { 2 });
    }
}

/// The tracking controller without [`sim::physics::Policy::fork`]: cannot run in segments.
struct Unforkable(TrackingPolicy);

impl sim::physics::Policy for Unforkable {
    fn act(&mut self, obs: &sim::physics::Observation) -> sim::physics::Action {
        self.0.act(obs)
    }
}

#[test]
fn segments_agree_with_one_simulation_and_hide_their_seam() {
    let h = common::humanoid();
    let with = |segments| ProjectionConfig {
        segments,
        ..Default::default()
    };
    // The largest mean joint displacement between consecutive frames (mm).
    let largest_step = |m: &Motion| {
        m.frames
            .windows(2)
            .map(|w| sim::physics::projection::pose_distance(&h, &w[0], &w[1]) * 1000.0)
            .fold(0.0f32, f32::max)
    };
    for clip in ["walk", "run"] {
        let m = looped(clip, 4.0);
        let (one, r1) = project(&h, &m, &mut TrackingPolicy::new(), &with(1)).unwrap();
        let (two, r2) = project(&h, &m, &mut TrackingPolicy::new(), &with(2)).unwrap();
        assert_eq!((r1.segments, r2.segments), (1, 2));
        assert_eq!(two.frames.len(), m.frames.len());
        assert_eq!(r2.tracking_error_mm.len(), m.frames.len());
        assert_eq!(r1.resets + r2.resets, 0, "{clip}: no resets");
        assert!(
            r2.mean_tracking_error_mm <= 1.25 * r1.mean_tracking_error_mm + 2.0,
            "{clip}: tracking {} mm in two segments vs {} in one",
            r2.mean_tracking_error_mm,
            r1.mean_tracking_error_mm
        );
        let (p1, p2) = (physics_metrics(&h, &one), physics_metrics(&h, &two));
        // On the walk within 2 mm. Not on the run: the tracker sends its body 45-70 mm up in the
        // flight phases, and where a segment starts changes how high (phys-err 70.4 mm in one
        // segment, 48.6 in two, 2026-12-15), so only its tracking, resets and seam are compared.
        if clip == "walk" {
            assert!(
                (p1.phys_err_mm - p2.phys_err_mm).abs() <= 2.0,
                "{clip}: phys-err {p1:?} vs {p2:?}"
            );
        }
        let (s1, s2) = (largest_step(&one), largest_step(&two));
        assert!(
            s2 <= 1.5 * s1 + 5.0,
            "{clip}: a jump at the seam: largest frame step {s2} mm vs {s1} in one segment"
        );
    }
    // A policy that cannot be copied runs in one segment, whatever the configuration says.
    let m = looped("walk", 4.0);
    let (_, r) = project(&h, &m, &mut Unforkable(TrackingPolicy::new()), &with(2)).unwrap();
    assert_eq!(r.segments, 1);
}

#[test]
fn vertical_residual_never_holds_the_body_up() {
    // A reference floating 30 cm up: the character stays on the ground.
    let m = shifted(&looped("walk", 2.0), 0.3);
    let (p, r, after) = projected(&m);
    assert!(
        r.residual_up_max < 0.9 + 1e-3,
        "upward residual {} mg",
        r.residual_up_max
    );
    assert!(
        after.float_mm < 10.0,
        "the projected motion floats {} mm",
        after.float_mm
    );
    let heights = sim::physics::metrics::lowest_heights(&common::humanoid(), &p);
    assert!(
        heights.iter().skip(10).all(|y| *y < 0.05),
        "a foot stays near the ground"
    );
}

/// The flight budget holds by construction: while no body touches the ground the residual force
/// stays within it, and a jump has such steps to hold it in.
#[test]
fn the_flight_budget_bounds_the_residual_in_the_air() {
    let h = common::humanoid();
    let m = looped("jump", 2.0);
    let cfg = ProjectionConfig {
        flight_fraction: 0.1,
        ..Default::default()
    };
    let (_, r) = project(&h, &m, &mut TrackingPolicy::new(), &cfg).unwrap();
    assert!(r.flight_steps > 30, "{} steps in flight", r.flight_steps);
    assert!(
        r.residual_flight_max <= 0.1 + 1e-3,
        "{} mg in flight",
        r.residual_flight_max
    );
    let (_, free) = project(
        &h,
        &m,
        &mut TrackingPolicy::new(),
        &ProjectionConfig::default(),
    )
    .unwrap();
    assert!(
        free.residual_flight_max > 0.2,
        "without the cap the residual pushes harder in flight ({} mg)",
        free.residual_flight_max
    );
}

/// A fall is judged by the posture: a reference floating 45 cm up (its head higher than the
/// character's on the ground by more than the 35 cm of the head criterion) is no fall. Judged by
/// the head's height above the ground, as before 2026-12-16, it reset the character at once and
/// again after every restart in the air.
#[test]
fn a_floating_reference_is_no_fall() {
    let m = shifted(&looped("walk", 2.0), 0.45);
    let (_, r, after) = projected(&m);
    assert_eq!(r.resets, 0, "resets at {:?}", r.reset_frames);
    assert!(after.float_mm < 10.0, "floats {} mm", after.float_mm);
}

#[test]
fn garbage_in_gives_an_error_or_a_sane_result() {
    let h = common::humanoid();
    let walk = looped("walk", 1.0);
    // One frame.
    let one = Motion {
        frames: vec![walk.frames[0].clone()],
        ..walk.clone()
    };
    let (p, r, _) = projected(&one);
    assert_eq!((p.frames.len(), r.resets), (1, 0));
    // Random poses, 5 m under the ground, NaN.
    let mut random = jittered(&walk);
    for (t, f) in random.frames.iter_mut().enumerate() {
        f.root_rot = Quat::from_euler(
            glam::EulerRot::XYZ,
            t as f32 * 1.3,
            t as f32 * 0.7,
            t as f32 * 2.1,
        );
        f.root_pos = Vec3::new((t as f32 * 0.37).sin(), 0.2 + (t as f32).cos().abs(), 0.0);
        for v in &mut f.joints {
            if let JointValue::Rot(q) = v {
                *q = Quat::from_euler(glam::EulerRot::XYZ, t as f32, 2.0 * t as f32, 0.5);
            }
        }
    }
    for m in [random, shifted(&walk, -5.0)] {
        let (p, _, metrics) = projected(&m);
        assert_eq!(p.frames.len(), m.frames.len());
        assert!(
            p.frames
                .iter()
                .all(|f| f.root_pos.is_finite() && f.root_rot.is_finite())
        );
        assert!(metrics.phys_err_mm.is_finite());
        assert!(
            sim::physics::metrics::lowest_heights(&h, &p)
                .iter()
                .all(|y| *y > -0.2),
            "nothing ends up deep in the ground"
        );
    }
    let mut nan = walk.clone();
    nan.frames[3].root_pos.x = f32::NAN;
    let err = project(
        &h,
        &nan,
        &mut TrackingPolicy::new(),
        &ProjectionConfig::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("frame 3"), "{err}");
    let bad_budget = ProjectionConfig {
        residual_budget: f32::INFINITY,
        ..Default::default()
    };
    assert!(project(&h, &walk, &mut TrackingPolicy::new(), &bad_budget).is_err());
    for lead in [-0.1, 1.5, f32::NAN] {
        let bad_lead = ProjectionConfig {
            target_lead: lead,
            ..Default::default()
        };
        let e = project(&h, &walk, &mut TrackingPolicy::new(), &bad_lead).unwrap_err();
        assert!(e.to_string().contains("target lead"), "{e}");
    }
}

#[test]
fn simulated_character_takes_and_reports_any_pose_exactly() {
    let h = common::humanoid();
    let m = looped("cartwheel", 1.0);
    let mut sim = sim::physics::SimCharacter::new(&h, Default::default()).unwrap();
    for t in [0, 10, 20] {
        let v = sim::physics::character::finite_difference_velocity(&m.frames, t, m.fps);
        sim.set_state(&m.frames[t], &v).unwrap();
        // Rapier's bodies are where our forward kinematics puts them ...
        let ours = sim::fk::forward_kinematics(&h, &m.frames[t]);
        for (a, b) in sim.world_from_body().iter().zip(&ours) {
            assert!((a.translation - b.translation).length() < 1e-4);
            assert!(a.rotation.angle_between(b.rotation) < 1e-3);
        }
        // ... and the pose read back is the one that was set.
        assert!(sim::physics::projection::pose_distance(&h, &sim.pose(), &m.frames[t]) < 1e-4);
    }
}

/// The residual is a hard bound: on every clip, at the default budget and at a small one, the
/// force and torque rapier held on the pelvis in every physics step (read back from the body,
/// not from the clipping code) stayed within the budget, and the stance legs carried most of
/// the walk through the ground.
#[test]
fn residual_stays_within_its_budget_on_every_clip() {
    let h = common::humanoid();
    let cat = common::catalogue();
    let mg = h.total_mass() * sim::physics::GRAVITY;
    for budget in [1.0f32, 0.1] {
        let cfg = ProjectionConfig {
            residual_budget: budget,
            ..Default::default()
        };
        // With the torque peak within `b m g torque_arm` (below), the moment's peak is within
        // `b` m g m.
        assert!(cfg.torque_arm <= 1.0, "torque arm {} m", cfg.torque_arm);
        for c in &cat.clips {
            let m = looped(&c.name, 2.0);
            let (_, r) = project(&h, &m, &mut TrackingPolicy::new(), &cfg).unwrap();
            let eps = 1e-4;
            assert!(
                r.residual_force_max <= budget + eps,
                "{} at {budget} mg: residual peak {} mg",
                c.name,
                r.residual_force_max
            );
            assert!(
                r.residual_up_max <= budget.min(cfg.up_fraction) + eps,
                "{}: upward peak {} mg",
                c.name,
                r.residual_up_max
            );
            assert!(
                r.residual_torque_max <= budget * mg * cfg.torque_arm * (1.0 + eps),
                "{}: torque peak {} N m",
                c.name,
                r.residual_torque_max
            );
            assert!(
                r.ground_impulse > 0.0 && r.residual_force_share < 0.5,
                "{}: {r:?}",
                c.name
            );
            // The share counts the moment: the residual's angular impulse at the share's lever.
            let counted = sim::physics::projection::wrench_share(
                r.residual_impulse as f64,
                r.residual_torque_impulse as f64,
                r.ground_impulse as f64,
            );
            assert!(
                (r.residual_share - counted).abs() < 1e-5,
                "{}: share {} against {counted} from its impulses",
                c.name,
                r.residual_share
            );
            assert!(
                r.residual_torque_impulse > 0.0 && r.residual_share > r.residual_force_share,
                "{}: {r:?}",
                c.name
            );
            assert_eq!(r.residual_mg.len(), m.frames.len());
            if c.name.starts_with("walk") {
                assert!(
                    r.residual_force_share < 0.1 && r.residual_share < 0.25,
                    "{} at {budget} mg: the residual carried {} of the walk ({} by force)",
                    c.name,
                    r.residual_share,
                    r.residual_force_share
                );
            }
        }
    }
}

/// The per-frame forces the viewer draws agree with the report's totals: one entry a frame, the
/// residual within the frame's mean magnitude, the walk carried by its feet (the vertical ground
/// impulse m g T within 10 %), every centre of pressure on the ground under a foot.
#[test]
fn frame_forces_match_the_report() {
    let h = common::humanoid();
    let mg = h.total_mass() * sim::physics::GRAVITY;
    let m = looped("walk", 2.0);
    let (_, r, _) = projected(&m);
    assert_eq!(r.forces.len(), m.frames.len());
    let dt = 1.0 / m.fps;
    let mut vertical = 0.0f32;
    for (t, f) in r.forces.iter().enumerate() {
        assert!(
            f.residual.length() / mg <= r.residual_mg[t] + 1e-4,
            "frame {t}: mean residual {} mg above its mean magnitude {} mg",
            f.residual.length() / mg,
            r.residual_mg[t]
        );
        assert!(f.residual_at.is_finite() && f.residual_at.y > 0.5, "{f:?}");
        for g in &f.ground {
            let name = &h.joints()[g.joint].name;
            assert!(
                name.ends_with("ankle"),
                "frame {t}: the walk touches with {name}"
            );
            assert!(
                g.cop.y.abs() < 0.03,
                "frame {t}: cop {:?} off the ground",
                g.cop
            );
        }
        vertical += f.ground.iter().map(|g| g.force.y).sum::<f32>() * dt;
    }
    let weight = mg * dt * (m.frames.len() - 1) as f32;
    assert!(
        (vertical - weight).abs() < 0.1 * weight,
        "vertical ground impulse {vertical} N s vs m g T {weight} N s"
    );
    assert!(
        vertical <= r.ground_impulse * 1.001,
        "{vertical} vs {}",
        r.ground_impulse
    );
}

/// Swing legs aimed in the world ([`ProjectionConfig::world_swing_hips`]) keep the simulated body
/// with whole real walks: a pelvis the stance legs pitch forward no longer swings the foot into
/// the ground. The two whole Bandai-Namco walk fixtures (retargeted), projected as `physdiff
/// project` does (a given motion's foot planting), track within 60 mm on average each, at most
/// half as far off as with the hips relative to the pelvis (2026-12-21: 41 and 19 mm against 349
/// and 44), and slide their feet no more.
#[test]
fn whole_real_walks_keep_up_with_swing_hips_in_the_world() {
    use sim::formats::read_motion_with;
    use sim::retarget::RetargetOptions;
    let h = common::humanoid();
    let takes = [
        "dataset-1_walk_normal_001",
        "dataset-2_walk-turn-left_normal_001",
    ]
    .map(|n| {
        let m = read_motion_with(&common::bandai_take(n), &h, &RetargetOptions::default());
        (n, m.unwrap().motion)
    });
    let run = |world: bool| {
        let cfg = ProjectionConfig {
            world_swing_hips: world,
            ..Default::default()
        };
        let mut out = Vec::new();
        for (name, m) in &takes {
            let mut policy = TrackingPolicy::with_planting(Some(PlantSettings::given()));
            let (p, r) = project(&h, m, &mut policy, &cfg).unwrap();
            let skate = physics_metrics(&h, &p).skate_mm;
            println!(
                "{name} world {world}: tracking {} mm, skate {skate} mm",
                r.mean_tracking_error_mm
            );
            out.push((r.mean_tracking_error_mm, skate));
        }
        out
    };
    let (world, pelvis) = (run(true), run(false));
    let mean =
        |v: &[(f32, f32)], f: fn(&(f32, f32)) -> f32| v.iter().map(f).sum::<f32>() / v.len() as f32;
    let (tw, tp) = (mean(&world, |x| x.0), mean(&pelvis, |x| x.0));
    let (sw, sp) = (mean(&world, |x| x.1), mean(&pelvis, |x| x.1));
    assert!(world.iter().all(|x| x.0 <= 60.0), "tracking {world:?}");
    assert!(
        tw < 0.5 * tp,
        "tracking {tw} mm (world) vs {tp} mm (pelvis)"
    );
    assert!(sw <= sp, "skate {sw} mm (world) vs {sp} mm (pelvis)");
}

/// As a body in flight comes down, its feet fly at the reference's height above the ground
/// ([`ProjectionConfig::flight_feet`]): DeepMimic's run (4 s) comes out of the projection no less
/// physical than it went in and flies about as high as its reference, where with the legs'
/// targets below the simulated pelvis it bounced off a stiff leg and flew higher. Raised 7 cm,
/// it floats less than it does without the rule (the figures: docs/decisions.md, "Flight
/// feet").
#[test]
fn a_run_in_flight_lands_with_its_reference() {
    let h = common::humanoid();
    let run = looped("run", 4.0);
    let with = |m: &Motion, flight_feet: bool| {
        let cfg = ProjectionConfig {
            flight_feet,
            ..Default::default()
        };
        let (p, r) = project(&h, m, &mut TrackingPolicy::new(), &cfg).unwrap();
        assert_eq!(r.resets, 0);
        physics_metrics(&h, &p)
    };
    let before = physics_metrics(&h, &run);
    let (on, off) = (with(&run, true), with(&run, false));
    println!("run: before {before:?}\n flight feet {on:?}\n in pelvis {off:?}");
    assert!(
        on.phys_err_mm <= before.phys_err_mm,
        "phys-err {} mm after vs {} before",
        on.phys_err_mm,
        before.phys_err_mm
    );
    assert!(on.phys_err_mm < off.phys_err_mm);
    assert!(
        on.float_mm <= 1.25 * before.float_mm,
        "float {} mm vs the reference's {}",
        on.float_mm,
        before.float_mm
    );
    let raised = shifted(&run, 0.07);
    let before = physics_metrics(&h, &raised);
    let (on, off) = (with(&raised, true), with(&raised, false));
    println!("raised: before {before:?}\n flight feet {on:?}\n in pelvis {off:?}");
    assert!(on.float_mm < off.float_mm, "float {on:?} vs {off:?}");
}

/// The walk family balances on its legs (issue 34): the upper body lends the pelvis the pitch and
/// roll that one sole cannot give ([`sim::physics::stance::StanceSettings::trunk_moment`]), so the
/// residual's moment falls to 0.05-0.08 m g m per clip (`physdiff project-clips --only walk`;
/// 0.09-0.12 without, docs/decisions.md, "Every body on the ground carries"). Here the six walks,
/// looped to 4 s and planted as `project-clips` does: each clip's moment within 0.085 m g m and
/// its force within 0.105 mg (the floors, 0.08 and 0.1, with room for another machine's
/// rounding), the six's moment at most 0.8 times what it is without the trunk, and no reset.
#[test]
fn the_walks_balance_with_the_upper_body_not_the_residual() {
    let h = common::humanoid();
    let weight = sim::physics::projection::weight(&h);
    let walks = [
        "walk",
        "walker_0walk_forward",
        "walker_turn_left0",
        "walker_turn_left1",
        "walker_turn_right0",
        "walker_turn_right1",
    ];
    let run = |trunk_moment: f32| {
        let mut cfg = ProjectionConfig::default();
        cfg.stance.trunk_moment = trunk_moment;
        walks
            .iter()
            .map(|&c| {
                let mut policy = TrackingPolicy::with_planting(Some(PlantSettings::given()));
                let (_, r) = project(&h, &looped(c, 4.0), &mut policy, &cfg).unwrap();
                assert_eq!(r.resets, 0, "{c}: {r:?}");
                (c, r.residual_torque_mean / weight, r.residual_force_mean)
            })
            .collect::<Vec<_>>()
    };
    let lent = run(sim::physics::stance::StanceSettings::default().trunk_moment);
    let alone = run(0.0);
    println!("walks, with the trunk: {lent:?}\n without: {alone:?}");
    for &(c, moment, force) in &lent {
        assert!(moment <= 0.085, "{c}: residual moment {moment} m g m");
        assert!(force <= 0.105, "{c}: residual force {force} mg");
    }
    let sum = |v: &[(&str, f32, f32)]| v.iter().map(|x| x.1).sum::<f32>();
    assert!(
        sum(&lent) <= 0.8 * sum(&alone),
        "{} vs {} m g m",
        sum(&lent),
        sum(&alone)
    );
}
