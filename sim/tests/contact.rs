//! Foot contact labels (`sim::contact`) on real takes and clips: a walk stands on one foot or two
//! in nearly every frame and on two in few, a labelled sole point barely slides, a wave stands
//! throughout; and the codec carries the labels through a round trip.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use sim::codec::{contact_count, decode, encode, feature_dim, feature_dim_v1};
use sim::contact::{POINTS_PER_FOOT, contact_labels, sole_points, sole_positions};
use sim::formats::read_motion_with;
use sim::retarget::RetargetOptions;

/// Per frame: how many feet stand (heel or toe labelled), and the mean horizontal slide of the
/// labelled points (m per frame).
fn stance(h: &sim::Humanoid, m: &sim::Motion) -> (Vec<usize>, f32) {
    let labels = contact_labels(h, m);
    let points = sole_points(h);
    let per = points.len();
    let feet: Vec<usize> = labels
        .chunks(per)
        .map(|f| {
            f.chunks(POINTS_PER_FOOT)
                .filter(|foot| foot.iter().any(|&c| c > 0.5))
                .count()
        })
        .collect();
    let at: Vec<Vec<glam::Vec3>> = m
        .frames
        .iter()
        .map(|f| sole_positions(h, &points, f))
        .collect();
    let (mut slide, mut n) = (0.0f32, 0usize);
    for t in 0..m.frames.len() - 1 {
        for k in 0..per {
            if labels[t * per + k] > 0.5 && labels[(t + 1) * per + k] > 0.5 {
                let d = at[t + 1][k] - at[t][k];
                slide += (d.x * d.x + d.z * d.z).sqrt();
                n += 1;
            }
        }
    }
    (feet, slide / n.max(1) as f32)
}

fn share(feet: &[usize], f: impl Fn(usize) -> bool) -> f32 {
    feet.iter().filter(|&&n| f(n)).count() as f32 / feet.len() as f32
}

#[test]
fn walks_stand_on_a_foot_and_waves_on_both() {
    let h = common::humanoid();
    assert_eq!(sole_points(&h).len(), 4, "heel and toe of two feet");
    let take = |name: &str| {
        read_motion_with(&common::bandai_take(name), &h, &RetargetOptions::default())
            .unwrap()
            .motion
    };
    for (name, m) in [
        ("bn walk", take("dataset-1_walk_normal_001")),
        (
            "bn walk-turn-left",
            take("dataset-2_walk-turn-left_normal_001"),
        ),
        ("deepmimic walk", common::clip("walk")),
    ] {
        let (feet, slide) = stance(&h, &m);
        let none = share(&feet, |n| n == 0);
        let both = share(&feet, |n| n == 2);
        eprintln!("{name}: no foot {none:.3}, both {both:.3}, slide {slide:.4} m/frame");
        assert!(none < 0.1, "{name}: {none} of the frames stand on no foot");
        assert!(
            both < 0.5,
            "{name}: {both} of the frames stand on both feet"
        );
        assert!(
            slide < 0.008,
            "{name}: labelled points slide {slide} m per frame"
        );
    }
    let (feet, _) = stance(&h, &take("dataset-2_wave-left-hand_normal_001"));
    assert!(share(&feet, |n| n == 2) > 0.9, "a wave stands on both feet");
    // A run has flight: frames on no foot.
    let (feet, _) = stance(&h, &common::clip("run"));
    assert!(share(&feet, |n| n == 0) > 0.2, "a run flies");
}

#[test]
fn the_codec_carries_the_labels_after_the_first_codec_s_features() {
    let h = common::humanoid();
    assert_eq!(feature_dim(&h), feature_dim_v1(&h) + contact_count(&h));
    assert_eq!((feature_dim_v1(&h), feature_dim(&h)), (62, 66));
    let m = common::clip("walk");
    let (f, start) = encode(&h, &m).unwrap();
    let labels = contact_labels(&h, &m);
    let first = feature_dim_v1(&h);
    for t in 0..f.frames() {
        assert_eq!(&f.row(t)[first..], &labels[t * 4..(t + 1) * 4]);
    }
    let back = decode(&h, &f, start).unwrap();
    let c = back.meta.contacts.expect("decoded contacts");
    assert_eq!(c.points, 4);
    let want: Vec<bool> = labels.iter().map(|&x| x > 0.5).collect();
    assert_eq!(c.flags, want);
    // A motion decoded from features knows which feet stand; one read from a file does not.
    assert!(m.meta.contacts.is_none());
}
