//! The viewer driven like a person, through AccessKit (egui_kittest).

use std::time::Instant;

use eframe::egui;

use super::ViewerApp;

#[path = "../../../sim/tests/common/mod.rs"]
mod common;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sim::physics::PhysicsMetrics;

/// A 1280x720 harness, with egui_kittest's accessibility check: every input widget has an
/// accessible name (a grid's widgets are labelled by the label in its first column).
fn builder() -> egui_kittest::HarnessBuilder<ViewerApp> {
    Harness::builder().with_size(egui::vec2(1280.0, 720.0))
}

/// Polls a headless app until its physics view has a motion (at most two minutes).
fn wait_physics(app: &mut ViewerApp, projection: &physdiff::session::ProjectionSettings) {
    let start = Instant::now();
    while app.run.views.physics.is_none() {
        assert!(
            start.elapsed().as_secs() < 120,
            "the projection did not come"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
        app.run.poll(projection);
    }
}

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
    let mut h = builder().build_eframe(|cc| ViewerApp::new(cc));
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
    // The final motion is the last step's fed-back projection: its forces come from the run's
    // projection computed again off the UI thread, and the plot of them shows.
    let start = Instant::now();
    while h.state().run.views.report.is_none() {
        assert!(start.elapsed().as_secs() < 120, "the forces did not come");
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    h.run_steps(2);
    let frames = h.state().run.views.physics.as_ref().map(|m| m.frames.len());
    let report = h.state().run.views.report.clone().expect("a report");
    assert_eq!(Some(report.forces.len()), frames);
    assert!(report.ground_impulse > 0.0, "{report:?}");
    assert!(
        h.query_by_label_contains("what carried the body").is_some(),
        "the forces plot is not in the window"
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
    wait_physics(&mut app, projection);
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
    // The forces of the projection arrive with it, and the physics view draws them as arrows
    // (two shapes each: the residual and the feet on the ground) when asked.
    let a = app.run.assets.as_ref().expect("assets");
    let mg = sim::physics::projection::weight(&a.humanoid);
    let m = app.run.views.physics.as_ref().expect("the projection");
    // A frame from the 20th on whose physics steps had a foot loaded (a heel strike may carry no
    // load for a frame: the body is then within 5 mm of the ground, float 0).
    let (frame, f) = (20..30)
        .find_map(|t| {
            let f = app.run.views.forces_at(t)?;
            (!f.ground.is_empty()).then_some((t, f))
        })
        .expect("the walk stands on a foot in frames 20-29");
    let meshes = crate::render::Meshes::of(&a.humanoid);
    use crate::render::scene::{ForceArrows, Look, scene};
    let plain = Look {
        contacts: true,
        ..Default::default()
    };
    let with_forces = Look {
        forces: Some(ForceArrows { forces: f, mg }),
        ..plain
    };
    let arrows = scene(&a.humanoid, meshes, m, frame, &with_forces);
    let plain = scene(&a.humanoid, meshes, m, frame, &plain);
    let drawn = 2 * f.ground.len()
        + if f.residual.length() > mg / 800.0 {
            2
        } else {
            0
        };
    assert_eq!(arrows.shapes(), plain.shapes() + drawn);
    assert!(
        app.run.views.forces_at(100_000).is_some(),
        "past the end: the last frame's"
    );
}

/// A file dropped on the window, as the native integration hands it over (by path).
#[derive(Debug)]
struct Dropped(std::path::PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

fn drop_file(h: &mut Harness<'_, ViewerApp>, p: &std::path::Path) {
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(Dropped(p.to_path_buf())));
    h.run_steps(2);
}

/// The viewer under abuse: saved settings from a newer viewer, corrupted, huge and out-of-range
/// files dropped on the window, and a model replaced by an ONNX of another shape. Each is a
/// message in the window (found by its label), never a crash, and the viewer goes on working.
#[test]
fn abuse_is_a_message_in_the_window_never_a_crash() {
    let dir = std::env::temp_dir().join(format!("physdiff-viewer-abuse-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let assets = || physdiff::assets::Assets::load_from(common::repo().join("assets"));

    // Settings written by a newer viewer: the defaults, and a notice that says so.
    let future = "(format:3,session:{\"action\":\"walk\",\"steps\":\"adaptive\"},hologram:true)";
    let mut h = builder().build_eframe(|cc| ViewerApp::with(cc, assets(), Some(future)));
    wait_idle(&mut h);
    assert!(
        h.query_by_label_contains("saved settings not used")
            .is_some(),
        "{:?}",
        h.state().run.notice
    );
    assert_eq!(h.state().settings.session.sampling.steps, 50, "defaults");

    // Files dropped on the window.
    let walk = std::fs::read_to_string(common::repo().join("assets/clips/walk.json")).unwrap();
    let mut fast: serde_json::Value = serde_json::from_str(&walk).unwrap();
    fast["fps"] = serde_json::json!(1e9);
    let huge = dir.join("huge.json");
    std::fs::File::create(&huge)
        .unwrap()
        .set_len((64 << 20) + 1)
        .unwrap();
    let cases: Vec<(std::path::PathBuf, &str)> = vec![
        (
            write(&dir, "truncated.json", &walk[..walk.len() / 2]),
            "not a physdiff motion file",
        ),
        (
            write(&dir, "fast.json", &fast.to_string()),
            "fps must be 1 to 1000",
        ),
        (huge, "more than the 67108864"),
        (
            write(&dir, "noise.bvh", "\u{0}\u{1}garbage"),
            "expected \"HIERARCHY\"",
        ),
        (write(&dir, "motion.fbx", ""), "unknown motion file type"),
        (
            write(
                &dir,
                "no-legs.bvh",
                &std::fs::read_to_string(bandai_kick())
                    .unwrap()
                    .replace("UpperLeg", "Thing"),
            ),
            "no built-in skeleton map fits",
        ),
    ];
    for (p, needle) in &cases {
        drop_file(&mut h, p);
        let status = h.state().run.status.clone();
        assert!(status.contains(needle), "{}: {status}", p.display());
        // In the window where the eye is: in the bottom bar under the views.
        let window = egui::Rect::from_min_size(egui::pos2(0.0, 360.0), egui::vec2(1280.0, 360.0));
        let where_seen = h
            .query_all_by_label_contains(needle)
            .any(|n| window.contains_rect(n.rect()));
        assert!(where_seen, "{}: not in the bottom bar", p.display());
    }
    // A bad path typed into the path field, Return pressed, is a message there too.
    h.get_by_label("motion file path").click();
    h.run_steps(1);
    h.get_by_label("motion file path")
        .type_text("/no/such/motion.bvh");
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
    let m = h.state().run.message.clone().expect("a message");
    assert!(m.error && m.text.contains("/no/such/motion.bvh"), "{m:?}");
    let window = egui::Rect::from_min_size(egui::pos2(0.0, 360.0), egui::vec2(1280.0, 360.0));
    assert!(
        h.query_all_by_label_contains("/no/such/motion.bvh")
            .any(|n| window.contains_rect(n.rect())),
        "the bad path's message is not in the bottom bar"
    );
    // It goes on working: a good file dropped is shown.
    drop_file(&mut h, &common::repo().join("assets/clips/walk.json"));
    wait_idle(&mut h);
    assert!(
        h.state().run.views.title.starts_with("walk.json"),
        "{}",
        h.state().run.views.title
    );
    // A BVH of another skeleton is retargeted, and the side panel says how.
    drop_file(&mut h, &bandai_kick());
    wait_idle(&mut h);
    assert_eq!(
        h.state().run.retarget.as_ref().map(|r| r.map.as_str()),
        Some("bandai-namco")
    );
    assert!(
        h.query_by_label_contains("skeleton map: bandai-namco")
            .is_some(),
        "the retargeting report is not in the window"
    );
    drop_file(&mut h, &common::repo().join("assets/clips/walk.json"));
    wait_idle(&mut h);
    assert!(
        h.state().run.retarget.is_none(),
        "the report goes with its file"
    );

    // The denoiser replaced by an ONNX of another shape (61 features for the metadata's).
    let copy = common::assets_with_a_61_feature_denoiser(&dir);
    let dim = physdiff::model::ModelInfo::load(&copy.join("models/denoiser.json"))
        .unwrap()
        .feature_dim;
    // ONNX Runtime is looked for beside the assets folder.
    let ort = common::repo().join(".ort");
    if ort.exists() {
        std::os::unix::fs::symlink(&ort, dir.join(".ort")).unwrap();
    }
    let mut h = builder().build_eframe(|cc| {
        ViewerApp::with(cc, physdiff::assets::Assets::load_from(copy.clone()), None)
    });
    h.run_steps(3);
    let needle = format!("axis 2 (features) of input \"x\" is 61, the metadata says {dim}");
    let error = h.state().run.error.clone().unwrap_or_default();
    assert!(error.contains(&needle), "{error}");
    assert!(
        h.query_by_label_contains(&needle).is_some(),
        "not in the window"
    );
    // Clips still show (their projection needs no model).
    drop_file(&mut h, &common::repo().join("assets/clips/walk.json"));
    wait_idle(&mut h);
    assert!(h.state().run.views.kinematic.is_some());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A Bandai-Namco take of the test fixtures.
fn bandai_kick() -> std::path::PathBuf {
    common::bandai_take("dataset-1_kick_normal_001")
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `VmRSS` (KiB) and `Threads` of this process, from /proc (Linux).
fn rss_and_threads() -> Option<(u64, u64)> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let field = |k: &str| {
        s.lines()
            .find_map(|l| l.strip_prefix(k))
            .and_then(|v| v.split_whitespace().next())
            .and_then(|v| v.parse().ok())
    };
    Some((field("VmRSS:")?, field("Threads:")?))
}

/// Soak: the last step's projection toggled on and off through the window, each time waiting
/// for the recompute (and letting the per-step metrics and the preview finish): memory stays
/// flat (RSS growth under 5 % after a warm-up) and no thread is left behind.
/// `PHYSDIFF_SOAK_TOGGLES` sets the count (default 100; docs/viewer.md's figure is 1,000).
#[test]
fn a_thousand_toggles_leak_neither_memory_nor_threads() {
    // Memory and threads are the process's: the soak runs alone, in a process of its own (this
    // test binary run again on this test only), not beside the other tests.
    const NAME: &str = "viewer::tests::a_thousand_toggles_leak_neither_memory_nor_threads";
    if std::env::var_os("PHYSDIFF_SOAK_CHILD").is_none() {
        let exe = std::env::current_exe().expect("the test binary");
        let out = std::process::Command::new(exe)
            .args(["--exact", NAME, "--nocapture", "--test-threads=1"])
            .env("PHYSDIFF_SOAK_CHILD", "1")
            // One malloc arena for every thread, so that RSS measures what is kept, not which
            // thread's arena a buffer happened to be freed into.
            .env("MALLOC_ARENA_MAX", "1")
            .output()
            .expect("the soak runs");
        let text = String::from_utf8_lossy(&out.stderr);
        eprintln!("{text}");
        assert!(out.status.success(), "the soak failed:\n{text}");
        assert!(text.contains("soak:"), "the soak did not run:\n{text}");
        return;
    }
    let toggles: usize = std::env::var("PHYSDIFF_SOAK_TOGGLES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100);
    let mut h = builder().build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    let settle = |h: &mut Harness<'_, ViewerApp>| {
        wait_idle(h);
        let start = Instant::now();
        while h.state().run.projecting() || h.state().run.step_errors.is_empty() {
            assert!(
                start.elapsed().as_secs() < 60,
                "background work did not end"
            );
            std::thread::sleep(std::time::Duration::from_millis(5));
            h.step();
        }
    };
    // Memory rises over the first ~100 toggles (allocator pools, caches), then stays flat to the
    // KiB in a child with one malloc arena (with glibc's arena per thread it swung by 5-10 MB as
    // the background threads' arenas filled and were trimmed, and a 10 % bar failed now and then
    // without a leak): the medians of the first and the last 50 measured toggles are compared.
    let warm_up = 100;
    let mut rss = Vec::new();
    let mut threads = Vec::new();
    let started = Instant::now();
    for i in 0..toggles + warm_up {
        h.get_by_label("projection at step 50").click();
        h.step();
        assert!(h.state().run.busy(), "toggle {i} started no recompute");
        settle(&mut h);
        if i >= warm_up
            && let Some((r, t)) = rss_and_threads()
        {
            rss.push(r as f64);
            threads.push(t);
        }
    }
    let w = rss.len().min(50);
    if w == 0 {
        eprintln!("no /proc/self/status: memory not measured");
        return;
    }
    let median = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (rss0, rss1) = (median(&rss[..w]), median(&rss[rss.len() - w..]));
    // A thread left behind is counted in every later sample, while one that is just finishing
    // is counted now and then (a window's most flickered 4 -> 5 with no leak): the fewest seen
    // in each window.
    let least = |v: &[u64]| v.iter().copied().min().unwrap_or(0);
    let (threads0, threads1) = (least(&threads[..w]), least(&threads[threads.len() - w..]));
    eprintln!(
        "soak: {toggles} toggles (after {warm_up}) in {:.1} s; RSS {rss0:.0} -> {rss1:.0} KiB ({:+.1} %), threads {threads0} -> {threads1}",
        started.elapsed().as_secs_f64(),
        (rss1 / rss0 - 1.0) * 100.0
    );
    assert!(
        rss1 < rss0 * 1.05,
        "RSS grew from {rss0:.0} to {rss1:.0} KiB over {toggles} toggles"
    );
    assert!(
        threads1 <= threads0,
        "threads {threads0} -> {threads1}: some were left behind"
    );
}

/// The third view: the noisy input x_t of the selected step, decoded at the denoiser's input
/// scale; far from x~ at the first step (mostly noise), close at the last; none for the final
/// motion. The step line says what happens at the step.
#[test]
fn the_x_t_view_shows_the_noisy_input_of_the_selected_step() {
    let mut h = builder().build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    assert!(!h.state().settings.three_views);
    h.get_by_label("x_t view").click();
    h.run_steps(2);
    assert!(h.state().settings.three_views, "the layout switch");
    let distance_at = |h: &mut Harness<'_, ViewerApp>, step: usize| {
        h.get_by_label(&format!("show step {step}")).click();
        h.run_steps(2);
        let run = &h.state().run;
        let v = &run.views;
        let info = v.step.expect("a step is selected");
        let history = run.history.as_ref().expect("a history");
        assert_eq!(info.k, step - 1);
        assert_eq!(info.sigma, history.steps[step - 1].sigma);
        let (noisy, kin) = (
            v.noisy.as_ref().expect("x_t"),
            v.kinematic.as_ref().expect("x~"),
        );
        let hu = &run.assets.as_ref().expect("assets").humanoid;
        super::views::mean_distance(hu, noisy, kin)
    };
    let first = distance_at(&mut h, 1);
    let last = distance_at(&mut h, 50);
    // What the view decodes: x_t at the denoiser's input scale, x_t / sqrt(1 + sigma^2), against
    // x~, in the normalised features (RMS): unit noise at the first step, much closer at the last
    // (at the last step's small noise the under-trained denoiser still moves its input by about
    // 0.3 standard deviations, rather than returning it).
    let rms_at = |h: &mut Harness<'_, ViewerApp>, step: usize| {
        let history = h.state().run.history.clone().expect("a history");
        let s = &history.steps[step - 1];
        let scale = (1.0 / (1.0 + s.sigma * s.sigma)).sqrt() as f32;
        let n = s.x_t.data.len().max(1) as f32;
        let sum: f32 = s
            .x_t
            .data
            .iter()
            .zip(&s.denoised.data)
            .map(|(a, b)| (a * scale - b).powi(2))
            .sum();
        (sum / n).sqrt()
    };
    let (rms_first, rms_last) = (rms_at(&mut h, 1), rms_at(&mut h, 50));
    assert!(
        rms_first > 0.5 && rms_last < 0.5 * rms_first,
        "x_t is noise at the first step (RMS {rms_first:.2} from x~) and nearly x~ at the last ({rms_last:.2})"
    );
    // Decoded, the velocities' noise integrates into the root path, so the gap in mm is smaller
    assert!(
        first > 1.5 * last,
        "x_t is noise at the first step ({first:.0} mm from x~) and closer to x~ at the last ({last:.0} mm)"
    );
    assert!(
        h.query_by_label_contains("step 50 of 50: noise sigma")
            .is_some(),
        "the step line"
    );
    assert!(
        h.query_by_label_contains("projected: the simulation's x^ replaces x~")
            .is_some()
    );
    h.get_by_label("show the final motion").click();
    h.run_steps(2);
    assert!(h.state().run.views.noisy.is_none() && h.state().run.views.step.is_none());
}

/// The style picker: "any style" to start with, a style picked from its list reruns the sample
/// in that style (a different motion from the same seed), and "any style" again gives back the
/// first motion bit for bit.
#[test]
fn a_picked_style_reruns_the_sample_in_that_style() {
    let mut h = builder().build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    let styles = h.state().run.styles().to_vec();
    assert!(!styles.is_empty(), "the model has styles");
    assert_eq!(h.state().settings.session.style, None);
    let any = h.state().run.history.clone().expect("a history").result;
    // The combo box shows its choice as its value.
    h.get_by_value("any style").click();
    h.run_steps(2);
    let pick = if styles.iter().any(|s| s == "exhausted") {
        "exhausted".to_string()
    } else {
        styles[0].clone()
    };
    h.get_by_label(&pick).click();
    h.run_steps(2);
    wait_idle(&mut h);
    assert_eq!(
        h.state().settings.session.style.as_deref(),
        Some(pick.as_str())
    );
    let styled = h.state().run.history.clone().expect("a history").result;
    assert_ne!(styled, any, "the style changes the motion");
    h.get_by_value(&pick).click();
    h.run_steps(2);
    h.get_by_label("any style").click();
    h.run_steps(2);
    wait_idle(&mut h);
    assert_eq!(h.state().settings.session.style, None);
    let again = h.state().run.history.clone().expect("a history").result;
    assert_eq!(again, any, "the same seed in any style, bit for bit");
}

/// The *swing hips in world* box reruns the sample with the swing legs relative to the pelvis
/// (another projection, the same kinematic motion) and back, bit for bit.
#[test]
fn the_swing_hips_box_reruns_the_projection_and_back() {
    let mut h = builder().build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    assert!(h.state().settings.session.projection.world_swing_hips);
    let world = h.state().run.history.clone().expect("a history").result;
    let the_box = || {
        egui_kittest::kittest::By::new()
            .label("swing hips in world")
            .predicate(|n| n.role() == egui::accesskit::Role::CheckBox)
    };
    h.query(the_box()).expect("the box").click();
    h.run_steps(2);
    wait_idle(&mut h);
    assert!(!h.state().settings.session.projection.world_swing_hips);
    let pelvis = h.state().run.history.clone().expect("a history").result;
    assert_ne!(pelvis, world, "the projection changes");
    h.query(the_box()).expect("the box").click();
    h.run_steps(2);
    wait_idle(&mut h);
    let again = h.state().run.history.clone().expect("a history").result;
    assert_eq!(again, world, "back to the world frame, bit for bit");
}

/// Every input widget has an accessible name, asked for outright (the harness's own check runs
/// only where a run of frames settles): after start-up and with a file open, and by name for the
/// widgets whose label sits beside them.
#[test]
fn every_widget_has_an_accessible_name() {
    let mut h = builder().build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    assert_all_named(&h, "after start-up");
    for name in [
        "action",
        "seed",
        "frames",
        "steps",
        "guidance",
        "eta",
        "residual budget",
        "physics substeps",
        "guide substeps",
        "legs carry root",
        "foot planting",
        "root follows feet",
        "swing hips in world",
        "flight feet at motion's height",
        "speed",
        "screenshot width",
        "screenshot height",
        "motion file path",
    ] {
        // The widget itself, not the label beside it (a label that names a widget is left out).
        let widget = egui_kittest::kittest::By::new()
            .label(name)
            .predicate(|n| n.role() != egui::accesskit::Role::Label);
        assert!(
            h.query_all(widget).next().is_some(),
            "no widget is named {name:?}"
        );
    }
    drop_file(&mut h, &bandai_kick());
    wait_idle(&mut h);
    assert_all_named(&h, "with a file open");
}

fn assert_all_named(h: &Harness<'_, ViewerApp>, when: &str) {
    let unnamed = h.unnamed_widgets();
    assert!(
        unnamed.is_empty(),
        "{when}, unnamed:\n{}",
        unnamed.join("\n")
    );
}

/// Every joint of every body a view draws projects inside that view through its camera, at
/// every frame and one loop on, for two aspects (a wide and a narrow view).
fn assert_bodies_in_view(app: &ViewerApp, when: &str) {
    assert_bodies_of_views_in_view(app, &app.run.views, when);
}

/// [`assert_bodies_in_view`] for the views `v` (the current ones or a pinned run's).
fn assert_bodies_of_views_in_view(app: &ViewerApp, v: &super::views::Views, when: &str) {
    use super::camera::view_camera;
    use super::views::View;
    use crate::render::framing;
    let hu = &app.run.assets.as_ref().expect("assets").humanoid;
    let drawn: [(View, Vec<&sim::Motion>); 3] = [
        (View::Noisy, v.noisy.iter().collect()),
        (View::Kinematic, v.kinematic.iter().collect()),
        (
            View::Physics,
            v.physics
                .iter()
                .chain(v.kinematic.iter().filter(|_| app.settings.ghost))
                .collect(),
        ),
    ];
    let len = v.kinematic.as_ref().map_or(1, |m| m.frames.len()).max(1);
    for (view, motions) in &drawn {
        for aspect in [0.8f32, 1.6] {
            for f in 0..len + 5 {
                let frame = f % len;
                let cam = view_camera(hu, v, &app.settings, *view, frame, aspect);
                for m in motions {
                    let Some(p) = framing::pose_at(m, frame) else {
                        continue;
                    };
                    let out = framing::outside(hu, &cam, aspect, p, 0.95);
                    assert_eq!(
                        out, None,
                        "{when}: {view:?} view, frame {frame}, aspect {aspect}: a joint outside"
                    );
                }
            }
        }
    }
}

/// The camera keeps every body in its view: the walk sampled on start, its x_t at a step, a dash
/// (its physics body lags), and an opened file, each across a loop; from each fixed angle.
#[test]
fn every_body_stays_in_its_view() {
    let mut h = builder().build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    assert!(h.state().settings.follow);
    assert_bodies_in_view(h.state(), "the walk");
    h.get_by_label("x_t view").click();
    h.run_steps(2);
    for step in [1, 10, 40] {
        h.get_by_label(&format!("show step {step}")).click();
        h.run_steps(2);
        assert!(h.state().run.views.noisy.is_some());
        assert_bodies_in_view(h.state(), &format!("step {step}"));
    }
    for angle in ["side", "front", "three-quarter"] {
        h.get_by_label(angle).click();
        h.run_steps(1);
        assert_bodies_in_view(h.state(), angle);
    }
    h.get_by_label("show the final motion").click();
    h.state_mut().settings.session.action = "dash".into();
    h.get_by_label("Run").click();
    wait_idle(&mut h);
    assert_bodies_in_view(h.state(), "a dash");
    h.state_mut()
        .open_file(&common::repo().join("assets/clips/run.json"));
    let start = Instant::now();
    while h.state().run.views.physics.is_none() || h.state().run.projecting() {
        assert!(start.elapsed().as_secs() < 120, "the file's projection");
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert_bodies_in_view(h.state(), "a file");
    // Run after a file shows the sample it made, not the file.
    h.get_by_label("Run").click();
    wait_idle(&mut h);
    let app = h.state();
    assert!(app.run.clip.is_none(), "the file is still shown after Run");
    let frames = app.run.views.kinematic.as_ref().map(|m| m.frames.len());
    assert_eq!(frames, Some(app.settings.session.sampling.frames));
}

/// Exports go to the output folder, named for what they hold, and the message says it.
#[test]
fn exports_are_named_for_what_they_hold_in_the_output_folder() {
    let dir = common::temp_dir("viewer-exports");
    let settings = super::settings::Settings {
        output_dir: dir.display().to_string(),
        ..Default::default()
    };
    let mut app = ViewerApp::headless(settings.clone());
    let projection = &settings.session.projection;
    app.run.show_clip("walk", projection);
    wait_physics(&mut app, projection);
    let folder = settings.output_folder();
    assert_eq!(folder, dir);
    for (ext, held, what) in [
        (
            "glb",
            "physics-and-kinematic",
            "x^ (physics) and x~ (kinematic)",
        ),
        ("bvh", "physics", "x^ (physics)"),
    ] {
        app.run.export(ext, &settings.session, &folder);
        let text = app
            .run
            .message
            .as_ref()
            .map(|m| m.text.clone())
            .unwrap_or_default();
        assert!(text.contains(what), "{text}");
        let written: Vec<String> = std::fs::read_dir(&dir)
            .expect("the folder")
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n.ends_with(&format!("-{held}.{ext}")))
            .collect();
        assert_eq!(written.len(), 1, "{written:?} for {ext}");
    }
    assert_eq!(
        super::settings::Settings::default().output_folder(),
        std::env::current_dir().unwrap_or_default()
    );
}

/// Presentation mode: F5 hides the side panel, draws everything larger and the phys-err over
/// the views; Esc (or F5) gives the panel back; the Present button does the same.
#[test]
fn presentation_mode_hides_the_panel_and_enlarges() {
    let mut h = builder().build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    assert!(h.query_by_label("seed").is_some(), "the side panel");
    h.key_press(egui::Key::F5);
    h.run_steps(3);
    assert!(h.state().settings.present);
    assert_eq!(h.ctx.zoom_factor(), super::PRESENT_ZOOM);
    assert!(
        h.query_by_label("seed").is_none(),
        "the side panel while presenting"
    );
    h.key_press(egui::Key::Escape);
    h.run_steps(3);
    assert!(!h.state().settings.present);
    assert_eq!(h.ctx.zoom_factor(), 1.0);
    assert!(h.query_by_label("seed").is_some());
    h.get_by_label("Present").click();
    h.run_steps(3);
    assert!(h.state().settings.present);
}

/// At a projector's 1024x700 every button of the bottom bar and of the fixed top of the side
/// panel lies inside the window (the scrolled settings scroll), in both the normal and the
/// presentation layout.
#[test]
fn every_button_is_inside_a_small_window() {
    use egui_kittest::kittest::{By, NodeT};
    let mut h = Harness::builder()
        .with_size(egui::vec2(1024.0, 700.0))
        .build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    for present in [false, true] {
        h.state_mut().settings.present = present;
        h.run_steps(3);
        let window = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(1024.0, 700.0));
        let buttons: Vec<(String, egui::Rect)> = h
            .query_all(By::new().role(egui::accesskit::Role::Button))
            .map(|n| (n.accesskit_node().label().unwrap_or_default(), n.rect()))
            .collect();
        assert!(buttons.len() > 10, "{buttons:?}");
        for (label, rect) in &buttons {
            for needed in ["Screenshot", "Export .bvh", "Present", "Frame all", "end"] {
                if label == needed {
                    assert!(
                        window.contains_rect(*rect),
                        "{needed} at {rect:?} (present {present})"
                    );
                }
            }
        }
        for needed in ["Screenshot", "Export .bvh", "Present", "Frame all"] {
            assert!(
                buttons.iter().any(|(l, _)| l == needed),
                "no {needed} button"
            );
        }
    }
}

/// A length typed outside the model's range is brought into it and the message line says so
/// (the slider no longer clamps it silently).
#[test]
fn a_typed_length_out_of_range_is_said() {
    let mut h = builder().build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    let [_, longest] = h.state().run.length_range();
    h.state_mut().settings.session.sampling.frames = 999_999;
    h.run_steps(2);
    assert_eq!(h.state().settings.session.sampling.frames, longest);
    let text = h
        .state()
        .run
        .message
        .as_ref()
        .map(|m| m.text.clone())
        .unwrap_or_default();
    assert!(
        text.contains("frames 999999 is outside the model's")
            && text.ends_with(&format!("set to {longest}")),
        "{text}"
    );
    assert!(
        h.query_by_label_contains("frames 999999 is outside")
            .is_some(),
        "in the window"
    );
    wait_idle(&mut h);
}

/// The panels change nothing themselves: a click is a command, carried out once after the
/// panels (New seed: the seed one up and a new run); the message line's dismissal too.
#[test]
fn a_click_is_one_command_carried_out_after_the_panels() {
    let mut h = builder().build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    let seed = h.state().settings.session.seed;
    h.get_by_label("New seed").click();
    h.step();
    assert_eq!(h.state().settings.session.seed, seed + 1, "one seed up");
    assert!(h.state().run.busy(), "New seed starts a run");
    wait_idle(&mut h);
    assert_eq!(h.state().settings.session.seed, seed + 1, "and only once");
    let app = h.state_mut();
    app.run.warn("a message to dismiss");
    let mut settings = app.settings.clone();
    app.run
        .apply(super::command::Command::Dismiss, &mut settings);
    assert!(app.run.message.is_none());
}

/// Pin and compare: the walk of end4space1 pinned, the same seed shown with `none` (the paper's
/// Table 2): both runs are drawn (the pinned one's bodies inside their views too), the comparison
/// lists pinned, now and their difference, and Unpin drops it.
#[test]
fn pin_and_compare_shows_two_runs_and_their_difference() {
    let mut h = builder().build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    h.get_by_label("Pin").click();
    h.run_steps(2);
    let pinned = h.state().run.pinned.clone().expect("a pinned run");
    assert!(pinned.title.contains("end4space1"), "{}", pinned.title);
    assert!(pinned.views.physics.is_some() && pinned.views.kinematic.is_some());
    h.get_by_label("none").click();
    wait_idle(&mut h);
    let start = Instant::now();
    while h.state().run.views.physics.is_none() || h.state().run.projecting() {
        assert!(start.elapsed().as_secs() < 120, "the preview projection");
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    h.run_steps(2);
    let app = h.state();
    assert_eq!(app.settings.session.schedule.to_string(), "none");
    let d = super::pin::differences(&pinned.views, &app.run.views);
    let (name, a, b, diff) = d[6];
    assert_eq!(name, "x~ phys-err (mm)");
    let (a, b, diff) = (a.unwrap(), b.unwrap(), diff.unwrap());
    assert!((diff - (b - a)).abs() < 1e-4);
    // The paper's point, on this seed: the projected result of end4space1 (pinned x^) is more
    // physical than the kinematic sample of none (now x~).
    let (projected, kinematic) = (
        pinned.views.phys_shown.metrics.phys_err_mm,
        app.run.views.kin_shown.metrics.phys_err_mm,
    );
    assert!(
        projected < kinematic,
        "pinned x^ {projected} mm against now's x~ {kinematic} mm"
    );
    h.get_by_label("now - pinned");
    h.get_by_label(&format!("{diff:+.1}"));
    assert_bodies_of_views_in_view(h.state(), &pinned.views, "the pinned run");
    h.get_by_label("Unpin").click();
    h.run_steps(2);
    assert!(h.state().run.pinned.is_none());
}

/// A lecture example from the menu runs its sample with the paper's schedule and says what to
/// look at, where the eye is (the message line).
#[test]
fn a_lecture_example_runs_and_says_what_it_shows() {
    let mut h = builder().build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    h.get_by_label("lecture example").click();
    h.run_steps(2);
    let e = physdiff::lecture::EXAMPLES[1];
    h.get_by_label(e.title).click();
    h.step();
    wait_idle(&mut h);
    let app = h.state();
    let s = &app.settings.session;
    assert_eq!((s.action.as_str(), s.seed), (e.action, e.seed));
    assert_eq!(s.schedule.to_string(), "end4space1");
    let message = app.run.message.as_ref().expect("a message").text.clone();
    assert!(message.contains(e.point), "{message}");
    let history = app.run.history.as_ref().expect("the example's run");
    assert_eq!(
        history
            .steps
            .iter()
            .filter(|s| s.projected.is_some())
            .count(),
        4
    );
}

/// A seed typed as letters is refused, and the message line says so (no silent 0).
#[test]
fn a_seed_that_is_not_a_number_is_refused_and_said() {
    let mut h = builder().build_eframe(|cc| ViewerApp::new(cc));
    wait_idle(&mut h);
    h.state_mut().settings.session.seed = 7;
    h.run_steps(2);
    h.get_by_label("seed").click();
    h.run_steps(2);
    h.get_by_label("seed").type_text("abc");
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
    let app = h.state();
    assert_eq!(app.settings.session.seed, 7);
    let message = app.run.message.as_ref().map(|m| m.text.clone());
    assert_eq!(
        message.as_deref(),
        Some("seed \"abc\" is not a whole number from 0: kept 7")
    );
}
