use glam::Vec3;

use super::ik::solve_leg;
use super::*;
use crate::fk::forward_kinematics;
use crate::formats::deepmimic::read_deepmimic;
use crate::humanoid::Humanoid;
use crate::legs::legs;
use crate::motion::{JointValue, Motion};
use crate::physics::metrics::physics_metrics;
use crate::physics::test_support::{humanoid, root};

/// DeepMimic's walk looped to 4 s.
fn walk(h: &Humanoid) -> Motion {
    let path = root().join("assets/clips/deepmimic/walk.txt");
    read_deepmimic(&path, h)
        .expect("walk clip")
        .looped(30.0, 4.0, false, 0.3, Default::default())
}

#[test]
fn finds_both_legs() {
    let h = humanoid();
    let legs = legs(&h);
    assert_eq!(legs.len(), 2);
    for l in legs {
        assert!(h.joints()[l.ankle].name.ends_with("ankle"));
    }
}

#[test]
fn ik_gives_back_the_reference_leg_and_reaches_a_moved_ankle() {
    let h = humanoid();
    let m = walk(&h);
    for pose in m.frames.iter().step_by(7) {
        let wfb = forward_kinematics(&h, pose);
        for leg in legs(&h) {
            let [hs, ks, as_] = leg.slots;
            let (JointValue::Rot(hip), JointValue::Angle(knee), JointValue::Rot(ankle)) =
                (pose.joints[hs], pose.joints[ks], pose.joints[as_])
            else {
                panic!("leg joint kinds");
            };
            let foot = wfb[leg.ankle];
            // Onto its own ankle: the same leg.
            let (h2, k2, a2) = solve_leg(
                &h,
                &leg,
                &wfb[0],
                hip,
                knee,
                foot.translation,
                foot.rotation,
            )
            .expect("solvable");
            assert!(
                h2.angle_between(hip) < 2e-3,
                "hip {} knee {knee} k2 {k2}",
                h2.angle_between(hip)
            );
            assert!((k2 - knee).abs() < 2e-3, "knee {k2} vs {knee}");
            assert!(
                a2.angle_between(ankle) < 3e-3,
                "ankle {}",
                a2.angle_between(ankle)
            );
            // Onto a moved ankle: reached, foot rotation kept.
            let target = foot.translation + Vec3::new(0.06, 0.03, -0.04);
            let (h3, k3, a3) =
                solve_leg(&h, &leg, &wfb[0], hip, knee, target, foot.rotation).expect("solvable");
            let mut moved = pose.clone();
            moved.joints[hs] = JointValue::Rot(h3);
            moved.joints[ks] = JointValue::Angle(k3);
            moved.joints[as_] = JointValue::Rot(a3);
            let w2 = forward_kinematics(&h, &moved);
            let reached = (w2[leg.ankle].translation - target).length();
            if (target - wfb[leg.hip].translation).length() < 0.8 {
                assert!(reached < 1e-3, "ankle missed by {reached} m");
            }
            assert!(w2[leg.ankle].rotation.angle_between(foot.rotation) < 3e-3);
        }
    }
}

/// The walk lowered so that its median lowest point is on the ground (it floats ~5 mm).
fn grounded(h: &Humanoid, m: &Motion) -> Motion {
    let mut low = crate::physics::metrics::lowest_heights(h, m);
    low.sort_by(f32::total_cmp);
    let mut out = m.clone();
    let dy = low[low.len() / 2];
    out.frames.iter_mut().for_each(|f| f.root_pos.y -= dy);
    out
}

fn planted(h: &Humanoid, m: &Motion) -> Motion {
    let mut planter = FootPlanter::new(h, PlantSettings::default(), m.fps);
    let mut out = m.clone();
    for f in &mut out.frames {
        *f = planter.plant(h, f);
    }
    out
}

/// Each leg's stance per frame (in [`legs`] order) as `m`'s own contact labels give it (a leg
/// stands on either sole point): what a model's labels tell the planter.
fn labelled_stance(h: &Humanoid, m: &Motion) -> Vec<Vec<bool>> {
    let labels = crate::contact::contact_labels(h, m);
    let per = crate::contact::sole_points(h).len();
    labels
        .chunks(per)
        .map(|frame| {
            frame
                .chunks(crate::foot_contacts::POINTS_PER_FOOT)
                .map(|foot| foot.iter().any(|&c| c > 0.5))
                .collect()
        })
        .collect()
}

/// `m` with its root swaying 3 cm forward and back at 1.5 Hz: its stance feet slide.
fn swaying(m: &Motion) -> Motion {
    let mut out = m.clone();
    for (t, f) in out.frames.iter_mut().enumerate() {
        f.root_pos.x += 0.03 * (std::f32::consts::TAU * 1.5 * t as f32 / m.fps).sin();
    }
    out
}

#[test]
fn planted_feet_of_a_swaying_walk_do_not_slide() {
    let h = humanoid();
    let m = grounded(&h, &walk(&h));
    let swaying = swaying(&m);
    let before = physics_metrics(&h, &swaying).skate_mm;
    let after = physics_metrics(&h, &planted(&h, &swaying)).skate_mm;
    assert!(
        before > 3.0 && after < 0.2 * before,
        "skate {before} -> {after}"
    );
}

/// Told which feet stand (the contact labels a model predicts), the planter holds those and
/// no others: the swaying walk's labelled stance feet stop sliding, and told that no foot
/// stands, it holds none, whatever the feet's heights and speeds say.
#[test]
fn told_stance_is_what_is_planted() {
    let h = humanoid();
    let m = grounded(&h, &walk(&h));
    let swaying = swaying(&m);
    let stance = labelled_stance(&h, &m);
    let plant = |told: &dyn Fn(usize) -> Vec<bool>| {
        let mut planter = FootPlanter::new(&h, PlantSettings::default(), m.fps);
        let mut out = swaying.clone();
        let mut held = 0;
        for (t, f) in out.frames.iter_mut().enumerate() {
            *f = planter.plant_told(&h, f, &told(t));
            held += planter.stance().iter().filter(|&&s| s).count();
        }
        (physics_metrics(&h, &out).skate_mm, held)
    };
    let before = physics_metrics(&h, &swaying).skate_mm;
    let (labelled, held) = plant(&|t| stance[t].clone());
    assert!(labelled < 0.2 * before, "skate {before} -> {labelled}");
    assert!(held > m.frames.len(), "{held} foot-frames held");
    let (_, held) = plant(&|_| vec![false; 2]);
    assert_eq!(held, 0, "told no stance, a foot was held");
}

#[test]
fn a_clean_walk_is_barely_changed() {
    let h = humanoid();
    let m = grounded(&h, &walk(&h));
    let p = planted(&h, &m);
    let mean = m
        .frames
        .iter()
        .zip(&p.frames)
        .map(|(a, b)| crate::physics::projection::pose_distance(&h, a, b))
        .sum::<f32>()
        / m.frames.len() as f32;
    assert!(mean < 0.01, "mean joint displacement {mean} m");
    let (before, after) = (physics_metrics(&h, &m), physics_metrics(&h, &p));
    assert!(after.skate_mm <= before.skate_mm, "{before:?} -> {after:?}");
}

/// The walk drifting 0.5 m/s faster than its gait: following, the planted motion hardly
/// slides and its root lags behind; by default the root is never shifted.
#[test]
fn a_following_root_takes_the_drift_the_legs_cannot_hold() {
    let h = humanoid();
    let mut m = grounded(&h, &walk(&h));
    let fps = m.fps;
    for (t, f) in m.frames.iter_mut().enumerate() {
        f.root_pos.x += 0.5 * t as f32 / fps;
    }
    let run = |settings: PlantSettings| {
        let mut planter = FootPlanter::new(&h, settings, fps);
        let mut out = m.clone();
        for f in &mut out.frames {
            *f = planter.plant(&h, f);
        }
        (out, planter.root_shift().0)
    };
    let before = physics_metrics(&h, &m).skate_mm;
    let (fixed, no_shift) = run(PlantSettings::default());
    assert_eq!(no_shift, Vec3::ZERO);
    let (followed, shift) = run(PlantSettings::following());
    let after = physics_metrics(&h, &followed).skate_mm;
    assert!(
        before > 10.0 && after < 0.1 * before,
        "skate {before} -> {after}"
    );
    assert!(shift.x < -0.5, "the body lags behind: {shift}");
    assert!(physics_metrics(&h, &fixed).skate_mm > 2.0 * after);
}

/// Balance by stepping: with no gain the capture-point error changes nothing; with a gain
/// of 1 a body 10 cm "ahead" of its target (the error forward) lands its feet 10 cm farther
/// forward and keeps them there through the stance.
#[test]
fn swing_feet_land_along_the_capture_point_error() {
    let h = humanoid();
    let m = grounded(&h, &walk(&h));
    let error = Vec3::new(0.1, 0.0, 0.0);
    let mut plain = FootPlanter::new(&h, PlantSettings::default(), m.fps);
    let mut off = FootPlanter::new(&h, PlantSettings::default(), m.fps);
    let on_settings = PlantSettings {
        balance_gain: 1.0,
        ..PlantSettings::default()
    };
    let mut on = FootPlanter::new(&h, on_settings, m.fps);
    let legs = legs(&h);
    let (mut stance_offsets, mut n) = (Vec3::ZERO, 0);
    for f in &m.frames {
        let p = plain.plant(&h, f);
        assert_eq!(
            off.plant_balanced(&h, f, error, None, &[]),
            p,
            "gain 0 changes nothing"
        );
        let b = on.plant_balanced(&h, f, error, None, &[]);
        let (wp, wb) = (forward_kinematics(&h, &p), forward_kinematics(&h, &b));
        for (i, leg) in legs.iter().enumerate() {
            // Both in stance and the offset settled (not the first stances, when the foot
            // had not swung through the air yet).
            if on.stance()[i] && plain.stance()[i] {
                let d = wb[leg.ankle].translation - wp[leg.ankle].translation;
                if d.x > 0.0 {
                    stance_offsets += d;
                    n += 1;
                }
            }
        }
    }
    assert!(n > 30, "stance frames with an offset: {n}");
    let mean = stance_offsets / n as f32;
    assert!(
        (0.06..0.11).contains(&mean.x) && mean.z.abs() < 0.02 && mean.y.abs() < 0.02,
        "mean stance-foot offset {mean}"
    );
}

#[test]
fn capture_error_is_the_velocity_error_over_the_pendulum_frequency() {
    let e = capture_error(
        Vec3::new(1.5, 0.3, 0.0),
        Vec3::new(1.0, 0.0, 0.2),
        0.981,
        9.81,
    );
    // omega_0 = sqrt(9.81 / 0.981) = sqrt(10); the vertical part is dropped.
    let want = Vec3::new(0.5, 0.0, -0.2) / 10f32.sqrt();
    assert!((e - want).length() < 1e-6, "{e} vs {want}");
    let bad = capture_error(Vec3::NAN, Vec3::ZERO, 0.9, 9.81);
    assert_eq!(bad, Vec3::ZERO);
}

#[test]
fn reset_forgets_the_stance() {
    let h = humanoid();
    let m = walk(&h);
    let mut planter = FootPlanter::new(&h, PlantSettings::default(), m.fps);
    let first = planter.plant(&h, &m.frames[0]);
    for f in &m.frames[1..20] {
        planter.plant(&h, f);
    }
    planter.reset();
    assert_eq!(planter.plant(&h, &m.frames[0]), first);
}

/// Told when each foot lands (the labels ahead), a skimming swing foot's lift fades out before
/// it: the leg stretches for the ground with the reference's. Without the labels ahead the lift
/// holds to the landing, the knee bent until the foot drops.
#[test]
fn a_swing_leg_reaches_for_the_ground_before_its_labelled_landing() {
    let h = humanoid();
    let m = grounded(&h, &walk(&h));
    let stance = labelled_stance(&h, &m);
    // The fade alone: a foot whose labels flicker out of stance for a frame or two just before
    // it lands again would also take the take-off lift.
    let settings = PlantSettings {
        takeoff_frames: 0,
        ..PlantSettings::default()
    };
    let knees: Vec<usize> = legs(&h).iter().map(|l| l.slots[1]).collect();
    let angle = |p: &crate::motion::Pose, k: usize| match p.joints[k] {
        JointValue::Angle(a) => a,
        JointValue::Rot(_) => f32::NAN,
    };
    // Mean knee difference to the reference over the frames just before a landing.
    let bend = |fade: bool| {
        let mut planter = FootPlanter::new(&h, settings, m.fps);
        let (mut sum, mut n) = (0.0, 0);
        for (t, f) in m.frames.iter().enumerate() {
            let ahead = stance[t + 1..].iter().cloned();
            let soon = landing::frames_to_landing(knees.len(), ahead, &settings);
            let landing = if fade { &soon[..] } else { &[] };
            let p = planter.plant_balanced(&h, f, Vec3::ZERO, Some(&stance[t]), landing);
            for (i, &k) in knees.iter().enumerate() {
                if soon[i].is_some_and(|s| s <= 2) && !stance[t][i] {
                    sum += (angle(&p, k) - angle(f, k)).abs();
                    n += 1;
                }
            }
        }
        sum / n.max(1) as f32
    };
    let (faded, held) = (bend(true), bend(false));
    assert!(
        held > 0.2,
        "without the fade the knee stays bent: {held} rad"
    );
    assert!(
        faded < 0.3 * held,
        "{faded} rad with the fade, {held} without"
    );
}

/// The frame a labelled stance ends, the foot is lifted to the take-off clearance (its toe does
/// not drag as the leg swings forward); with no take-off frames it is lifted no higher than a
/// skimming swing foot.
#[test]
fn a_foot_leaving_stance_is_lifted_clear() {
    let h = humanoid();
    let m = grounded(&h, &walk(&h));
    let stance = labelled_stance(&h, &m);
    let ankles: Vec<usize> = legs(&h).iter().map(|l| l.ankle).collect();
    // Mean lowest point of the feet in the frames their stance ends.
    let height = |settings: PlantSettings| {
        let mut planter = FootPlanter::new(&h, settings, m.fps);
        let (mut sum, mut n) = (0.0, 0);
        for (t, f) in m.frames.iter().enumerate() {
            let p = planter.plant_told(&h, f, &stance[t]);
            let lows = crate::fk::body_lowest_points(&h, &forward_kinematics(&h, &p));
            for (i, &a) in ankles.iter().enumerate() {
                if t > 0 && stance[t - 1][i] && !stance[t][i] {
                    sum += lows[a].map_or(f32::NAN, |l| l.y);
                    n += 1;
                }
            }
        }
        assert!(n >= 4, "{n} take-offs");
        sum / n as f32
    };
    let settings = PlantSettings::default();
    let lifted = height(settings);
    let not = height(PlantSettings {
        takeoff_frames: 0,
        ..settings
    });
    // Without it the foot is at most lifted as a skimming foot is, to the clearance.
    assert!(
        lifted > settings.takeoff_clearance - 0.005 && not < settings.clearance + 0.005,
        "take-off lowest point {lifted} m, without the lift {not} m"
    );
}
