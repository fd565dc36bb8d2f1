//! The viewer driven like a person, through AccessKit (egui_kittest).

use std::time::Instant;

use eframe::egui;

use super::ViewerApp;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sim::physics::PhysicsMetrics;

fn wait_idle(h: &mut Harness<'_, ViewerApp>) {
    let start = Instant::now();
    loop {
        h.step();
        if !h.state().run.busy() {
            h.step();
            return;
        }
        assert!(start.elapsed().as_secs() < 300, "the run did not finish");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Drives the viewer like a person: it samples on start-up, a click shows a step, a click on
/// that step's projection cell recomputes from there, and the history and metrics change.
#[test]
fn toggling_a_step_recomputes_from_it() {
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 720.0))
        .build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    assert!(
        h.state()
            .run
            .error
            .as_deref()
            .is_none_or(|e| e.contains("no wgpu renderer")),
        "{:?}",
        h.state().run.error
    );
    let before = h
        .state()
        .run
        .history
        .clone()
        .expect("a history after start-up");
    assert_eq!(before.steps.len(), 50);
    assert_eq!(
        before
            .steps
            .iter()
            .filter(|s| s.projected.is_some())
            .count(),
        4,
        "end4space1"
    );
    h.get_by_label("show step 30").click();
    h.run_steps(2);
    assert!(
        h.state().run.views.title.starts_with("step 30 of 50"),
        "{}",
        h.state().run.views.title
    );
    assert!(
        h.state().run.views.preview,
        "step 30 is not projected: a preview"
    );
    let start = Instant::now();
    while h.state().run.views.physics.is_none() {
        assert!(
            start.elapsed().as_secs() < 120,
            "the preview projection did not come"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    let preview_metrics = physics_metrics(h.state()).expect("a preview projection");
    h.get_by_label("projection at step 30").click();
    h.step();
    assert!(h.state().run.busy(), "the toggle starts a recompute");
    wait_idle(&mut h);
    let after = h
        .state()
        .run
        .history
        .clone()
        .expect("a history after the recompute");
    assert_eq!(
        after.steps[..29],
        before.steps[..29],
        "steps before the toggle are kept"
    );
    assert!(
        after.steps[29].projected.is_some(),
        "step 30 is projected now"
    );
    assert_ne!(after.result, before.result, "the final motion changed");
    assert!(
        !h.state().run.views.preview,
        "step 30's physics view is the real projection now"
    );
    let m = physics_metrics(h.state()).expect("metrics");
    assert!(m.phys_err_mm.is_finite() && preview_metrics.phys_err_mm.is_finite());
    h.get_by_label("show the final motion").click();
    h.run_steps(2);
    assert!(
        h.state().run.views.title.starts_with("final motion"),
        "{}",
        h.state().run.views.title
    );
}

/// Physics metrics of the physics view (x^ of the selected step).
fn physics_metrics(app: &ViewerApp) -> Option<PhysicsMetrics> {
    let v = &app.run.views;
    v.physics.as_ref().map(|_| v.phys_shown.metrics)
}

/// A bundled clip is shown at once and its projection arrives from its own thread, while the
/// UI thread only polls.
#[test]
fn an_opened_clip_is_projected_off_the_ui_thread() {
    let settings = super::settings::Settings::default();
    let mut app = ViewerApp::headless(settings.clone());
    assert!(app.run.error.is_none(), "{:?}", app.run.error);
    let projection = &settings.session.projection;
    app.run.show_clip("walk", projection);
    assert!(
        app.run.views.kinematic.is_some(),
        "the clip is shown at once"
    );
    assert!(
        app.run.projecting(),
        "its projection runs in the background"
    );
    assert!(
        app.run.take_rewind() && !app.run.take_rewind(),
        "playback rewinds once"
    );
    let start = Instant::now();
    while app.run.views.physics.is_none() {
        assert!(
            start.elapsed().as_secs() < 120,
            "the projection did not come"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
        app.run.poll(projection);
    }
    assert!(!app.run.projecting());
    let shown = app.run.views.phys_shown;
    assert!(shown.metrics.penetrate_mm < 1.0, "{shown:?}");
    assert!(
        shown.tracking_mm.is_some_and(|t| t > 0.0 && t < 100.0),
        "{shown:?}"
    );
    assert!(
        app.run.views.title.starts_with("walk"),
        "{}",
        app.run.views.title
    );
}
