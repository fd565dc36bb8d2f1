//! The legs carry the root of what the model samples (`sim::carry`, on by default): sampled walks
//! no longer glide, and without projections nothing but the result's root velocity changes.

#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../sim/tests/common/mod.rs"]
mod common;

use physdiff::model::{DENOISER_THREADS, load_denoiser};
use physdiff::session::{SamplingSettings, Session, SessionSettings};
use sampler::ProjectionSchedule;
use sim::physics::glide;

/// The glide floor of sampled walks (mm per frame; real walks 2-4).
const GLIDE_MM: f32 = 8.0;

#[test]
fn sampled_walks_are_carried_by_their_legs() {
    let h = common::humanoid();
    let assets = common::repo().join("assets");
    let (model, mut denoiser) = load_denoiser(&assets, &h, DENOISER_THREADS).unwrap();
    let (mut carried_sum, mut model_sum) = (0.0, 0.0);
    for (action, seed) in [("walk", 11), ("walk-left", 12), ("walk-turn-right", 13)] {
        let run = |carry_root: bool, denoiser: &mut dyn sampler::Denoiser| {
            let settings = SessionSettings {
                action: action.into(),
                seed,
                schedule: ProjectionSchedule::None,
                sampling: SamplingSettings {
                    carry_root,
                    ..Default::default()
                },
                ..Default::default()
            };
            let mut s = Session::new(&model, &h, settings).unwrap();
            let history = s.run(denoiser, &mut |_| true).unwrap();
            let motion = s.decode(&history.result).unwrap();
            (history.result, glide(&h, &motion).glide_mm.unwrap_or(0.0))
        };
        let (carried, carried_glide) = run(true, &mut denoiser);
        let (own, own_glide) = run(false, &mut denoiser);
        println!("{action} seed {seed}: glide {own_glide:.1} -> {carried_glide:.1} mm per frame");
        // Only the last step's x~ is corrected without projections, and only its velocity.
        for (k, (a, b)) in carried.data.iter().zip(&own.data).enumerate() {
            if !matches!(k % carried.dim, 1 | 2) {
                assert_eq!(a.to_bits(), b.to_bits(), "feature {}", k % carried.dim);
            }
        }
        carried_sum += carried_glide;
        model_sum += own_glide;
    }
    let (carried, own) = (carried_sum / 3.0, model_sum / 3.0);
    assert!(
        carried < GLIDE_MM && carried < 0.5 * own,
        "glide {own:.1} -> {carried:.1} mm per frame"
    );
}
