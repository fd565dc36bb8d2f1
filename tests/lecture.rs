//! The lecture examples show the paper's point: for each, PhysDiff's result (`end4space1`) is
//! more physical than the kinematic sample of the same seed (`none`), and the simulated body of
//! the last projection keeps up with the motion it imitates, without a reset.

#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../sim/tests/common/mod.rs"]
mod common;

use physdiff::lecture::EXAMPLES;
use physdiff::model::{DENOISER_THREADS, load_denoiser};
use physdiff::session::{Session, SessionSettings};
use sampler::ProjectionSchedule;
use sim::physics::physics_metrics;

/// The mean tracking error (mm) of the last projection under which the body keeps up (the
/// generated jump, whose flight the projection shortens, lags most: about 100 mm).
const KEEPS_UP_MM: f32 = 120.0;

#[test]
fn every_lecture_example_shows_the_papers_point() {
    let h = common::humanoid();
    let assets = common::repo().join("assets");
    let (model, mut denoiser) = load_denoiser(&assets, &h, DENOISER_THREADS).unwrap();
    for e in EXAMPLES {
        let physdiff = e.settings(&SessionSettings::default());
        let kinematic = SessionSettings {
            schedule: ProjectionSchedule::None,
            ..physdiff.clone()
        };
        let mut s = Session::new(&model, &h, kinematic).unwrap();
        let history = s.run(&mut denoiser, &mut |_| true).unwrap();
        let none = s.decode(&history.result).unwrap();
        let mut s = Session::new(&model, &h, physdiff).unwrap();
        let history = s.run(&mut denoiser, &mut |_| true).unwrap();
        let end4 = s.decode(&history.result).unwrap();
        let last = s.projection.reports.last().expect("a projection");
        let (before, after) = (
            physics_metrics(&h, &none).phys_err_mm,
            physics_metrics(&h, &end4).phys_err_mm,
        );
        println!(
            "{}: phys-err {before:.1} -> {after:.1} mm, tracking {:.1} mm, {} resets",
            e.title, last.mean_tracking_error_mm, last.resets
        );
        assert!(
            after < 0.6 * before,
            "{}: phys-err {before:.1} -> {after:.1} mm",
            e.title
        );
        assert!(
            last.mean_tracking_error_mm < KEEPS_UP_MM && last.resets == 0,
            "{}: the body lags {:.1} mm, {} resets",
            e.title,
            last.mean_tracking_error_mm,
            last.resets
        );
    }
}
