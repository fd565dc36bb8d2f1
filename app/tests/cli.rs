//! The `physdiff` binary: help everywhere, and bad input gives one clear line and a non-zero exit.

#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../../sim/tests/common/mod.rs"]
mod common;

use std::path::Path;
use std::process::{Command, Output};

fn physdiff(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_physdiff"))
        .args(args)
        .env("PHYSDIFF_ASSETS", common::repo().join("assets"))
        .output()
        .expect("physdiff runs")
}

/// Runs `args`, expects failure with exactly one line on stderr containing `needle`.
fn fails_with(args: &[&str], needle: &str) {
    let out = physdiff(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(
        !stderr.contains("panicked") && !stderr.contains("backtrace"),
        "{args:?} panicked: {stderr}"
    );
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "{args:?}: expected one line, got:\n{stderr}"
    );
    assert!(
        stderr.contains(needle),
        "{args:?}: {stderr:?} does not mention {needle:?}"
    );
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p.display().to_string()
}

#[test]
fn help_works_for_every_subcommand() {
    for sub in [
        None,
        Some("clips"),
        Some("info"),
        Some("convert"),
        Some("dataset"),
        Some("make-humanoid"),
        Some("import-clips"),
    ] {
        let args: Vec<&str> = sub.into_iter().chain(["--help"]).collect();
        let out = physdiff(&args);
        assert!(out.status.success(), "{args:?}");
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("Usage"),
            "{args:?}"
        );
    }
}

#[test]
fn clips_lists_all_twenty_and_the_models_contents_and_styles() {
    let out = physdiff(&["clips", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let contents = v["contents"].as_array().expect("contents");
    for c in ["walk", "backflip", "dance_a"] {
        let known = contents.iter().any(|x| x.as_str() == Some(c));
        assert_eq!(known, c != "dance_a", "{c} (a clip, not a content)");
    }
    assert!(v["styles"].is_array());
    let clips = v["clips"].as_array().expect("array");
    assert_eq!(clips.len(), 20);
    let secs: f64 = clips
        .iter()
        .map(|c| c["seconds"].as_f64().unwrap_or(0.0))
        .sum();
    assert!((39.0..40.0).contains(&secs), "{secs} s of motion");
}

#[test]
fn info_reads_both_formats() {
    for f in ["assets/clips/deepmimic/roll.txt", "assets/clips/roll.json"] {
        let out = physdiff(&[
            "info",
            &common::repo().join(f).display().to_string(),
            "--json",
        ]);
        assert!(out.status.success(), "{f}");
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        assert_eq!(v["fps"].as_f64(), Some(30.0));
        assert!(
            (v["seconds"].as_f64().unwrap_or(0.0) - 2.0).abs() < 0.02,
            "{f}: {v}"
        );
    }
}

#[test]
fn bad_motion_files_give_one_line() {
    let dir = common::temp_dir("cli-bad");
    let walk = std::fs::read_to_string(common::deepmimic("walk")).expect("walk");
    let truncated = write(&dir, "truncated.txt", &walk[..walk.len() / 2]);
    let not_json = write(&dir, "not_json.txt", "this is not a motion\n");
    // One number fewer in frame 3.
    let mut v: serde_json::Value = serde_json::from_str(&walk).expect("json");
    v["Frames"][3].as_array_mut().expect("row").pop();
    let columns = write(&dir, "columns.txt", &v.to_string());
    let nan = write(&dir, "nan.txt", &walk.replacen("0.8475320000", "NaN", 1));
    let inf = write(&dir, "inf.txt", &walk.replacen("0.8475320000", "1e999", 1));
    let zero_q = write(&dir, "zero_q.txt", &{
        let mut v: serde_json::Value = serde_json::from_str(&walk).expect("json");
        for k in 4..8 {
            v["Frames"][2][k] = serde_json::json!(0.0);
        }
        v.to_string()
    });
    fails_with(&["info", "/nonexistent/walk.txt"], "/nonexistent/walk.txt");
    fails_with(&["info", &truncated], "invalid JSON");
    fails_with(&["info", &not_json], "invalid JSON");
    fails_with(&["info", &columns], "frame 3 has 43 columns, expected 44");
    fails_with(&["info", &nan], "nan.txt");
    fails_with(&["info", &inf], "inf.txt");
    fails_with(&["info", &zero_q], "zero quaternion");
    fails_with(
        &["info", &write(&dir, "motion.bvh", "HIERARCHY")],
        "the file ends where a joint or MOTION should be",
    );
    fails_with(
        &["info", &write(&dir, "motion.fbx", "")],
        "unknown motion file type",
    );

    // The project's JSON format.
    let json =
        std::fs::read_to_string(common::repo().join("assets/clips/walk.json")).expect("walk.json");
    fails_with(
        &[
            "info",
            &write(
                &dir,
                "unknown_joint.json",
                &json.replacen("\"right_knee\"", "\"right_knees\"", 1),
            ),
        ],
        "unknown joint \"right_knees\"",
    );
    fails_with(
        &[
            "info",
            &write(
                &dir,
                "big.json",
                &json.replacen("\"fps\":30.0", "\"fps\":1e999", 1),
            ),
        ],
        "big.json",
    );
    fails_with(
        &[
            "info",
            &write(
                &dir,
                "version.json",
                &json.replacen("\"version\":1", "\"version\":7", 1),
            ),
        ],
        "version 7",
    );
    fails_with(&["info", &write(&dir, "empty.json", "")], "empty.json");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_outputs_leave_no_partial_file() {
    let dir = common::temp_dir("cli-out");
    let walk = common::deepmimic("walk").display().to_string();
    fails_with(
        &[
            "convert",
            "--in",
            &walk,
            "--out",
            "/nonexistent/dir/walk.json",
        ],
        "/nonexistent/dir/walk.json",
    );
    let bad_ext = dir.join("walk.xyz").display().to_string();
    fails_with(
        &["convert", "--in", &walk, "--out", &bad_ext],
        "unknown output format",
    );
    let as_file = write(&dir, "a_file", "x");
    fails_with(&["dataset", "--out", &as_file], "a_file");
    // Before any sampling: the report folder cannot be made.
    fails_with(
        &["eval", "--quick", "--out", &format!("{as_file}/report")],
        "a_file",
    );
    fails_with(
        &[
            "make-humanoid",
            "--urdf",
            &write(&dir, "bad.urdf", "<robot><link"),
            "--out",
            &dir.join("h.glb").display().to_string(),
        ],
        "not valid XML",
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(left.len(), 2, "only the two inputs remain: {left:?}");
    // And a good conversion writes a file that reads back.
    let out_path = dir.join("walk.json");
    let out = physdiff(&[
        "convert",
        "--in",
        &walk,
        "--out",
        &out_path.display().to_string(),
        "--class",
        "walk",
    ]);
    assert!(out.status.success());
    let back = physdiff(&["info", &out_path.display().to_string(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&back.stdout).expect("JSON");
    assert_eq!(v["class"], "walk");
    assert_eq!(v["frames"], 39);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn metrics_and_project_work_and_refuse_bad_input() {
    let walk = common::repo()
        .join("assets/clips/walk.json")
        .display()
        .to_string();
    let out = physdiff(&["metrics", "--in", &walk, "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    for key in ["penetrate_mm", "float_mm", "skate_mm", "phys_err_mm"] {
        assert!(v[key].as_f64().is_some_and(f64::is_finite), "{key} in {v}");
    }
    let dir = common::temp_dir("cli-project");
    let projected = dir.join("walk_projected.json").display().to_string();
    let out = physdiff(&["project", "--in", &walk, "--out", &projected, "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(v["after"]["phys_err_mm"].as_f64().is_some() && v["resets"].as_u64().is_some());
    assert!(
        physdiff(&["info", &projected]).status.success(),
        "the projected motion reads back"
    );
    fails_with(
        &[
            "project",
            "--in",
            &walk,
            "--out",
            &projected,
            "--residual-budget=-1",
        ],
        "--residual-budget must be 0 to 100, got -1",
    );
    fails_with(
        &[
            "project",
            "--in",
            &walk,
            "--out",
            &projected,
            "--substeps",
            "0",
        ],
        "substeps",
    );
    fails_with(
        &[
            "project",
            "--in",
            &walk,
            "--out",
            &projected,
            "--segments",
            "0",
        ],
        "segments",
    );
    fails_with(
        &["project", "--in", "/nonexistent.json", "--out", &projected],
        "/nonexistent.json",
    );
    fails_with(
        &["metrics", "--in", &write(&dir, "bad.json", "{}")],
        "bad.json",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sample_is_deterministic_and_refuses_bad_input() {
    let dir = common::temp_dir("cli-sample");
    let a = dir.join("a.json").display().to_string();
    let b = dir.join("b.json").display().to_string();
    let args = |out: &str| -> Vec<String> {
        [
            "sample",
            "--action",
            "walk",
            "--frames",
            "60",
            "--steps",
            "10",
            "--seed",
            "3",
            "--schedule",
            "end2space1",
            "--out",
            out,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    for out in [&a, &b] {
        let argv: Vec<String> = args(out);
        let argv: Vec<&str> = argv.iter().map(String::as_str).collect();
        let r = physdiff(&argv);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        assert!(String::from_utf8_lossy(&r.stdout).contains("phys-err"));
    }
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "same seed, same motion, bit for bit"
    );
    let v: serde_json::Value =
        serde_json::from_slice(&physdiff(&["info", &a, "--json"]).stdout).unwrap();
    assert_eq!(v["frames"], 60);
    fails_with(
        &["sample", "--action", "fly", "--out", &a],
        "valid: backflip",
    );
    fails_with(
        &["sample", "--frames", "5000", "--out", &a],
        "outside the model's range",
    );
    fails_with(
        &["sample", "--schedule", "sometimes", "--out", &a],
        "unknown projection schedule",
    );
    fails_with(&["sample", "--eta", "2", "--out", &a], "eta");
    // A bad flag value is clap's usage error, its first line saying what is wrong.
    let out = physdiff(&["sample", "--root-follow", "sometimes", "--out", &a]);
    let first = String::from_utf8_lossy(&out.stderr)
        .lines()
        .next()
        .unwrap_or_default()
        .to_string();
    assert!(!out.status.success() && first.contains("valid: generated, always, never"));
    // Bad projection settings are refused before sampling, not at the first projected step.
    fails_with(&["sample", "--segments", "0", "--out", &a], "segments");
    fails_with(&["sample", "--substeps", "0", "--out", &a], "substeps");
    let eval_out = dir.join("eval").display().to_string();
    fails_with(
        &["eval", "--quick", "--segments", "0", "--out", &eval_out],
        "segments",
    );
    // No ONNX Runtime library where it is said to be: one line that says how to provide it.
    let out = Command::new(env!("CARGO_BIN_EXE_physdiff"))
        .args(["sample", "--out", &a])
        .env("PHYSDIFF_ASSETS", common::repo().join("assets"))
        .env("ORT_DYLIB_PATH", "/nonexistent/libonnxruntime.so.1.31.1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success()
            && stderr.trim_end().lines().count() == 1
            && stderr.contains("ORT_DYLIB_PATH"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_writes_glb_and_bvh_that_read_back() {
    let dir = common::temp_dir("cli-export");
    let walk = common::repo()
        .join("assets/clips/walk.json")
        .display()
        .to_string();
    let glb = dir.join("walk.glb").display().to_string();
    let bvh = dir.join("walk.bvh").display().to_string();
    let r = physdiff(&["export", "--in", &walk, "--out", &glb, "--physics"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let doc = gltf::Gltf::open(&glb).unwrap();
    assert_eq!(doc.animations().count(), 1);
    assert_eq!(
        doc.scenes().next().unwrap().nodes().count(),
        4,
        "physics and kinematic, each with its mannequin"
    );
    assert_eq!(doc.skins().count(), 2);
    let r = physdiff(&["export", "--in", &walk, "--out", &bvh]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v: serde_json::Value =
        serde_json::from_slice(&physdiff(&["info", &bvh, "--json"]).stdout).unwrap();
    assert_eq!(v["frames"], 39);
    assert_eq!(v["fps"], 30.0);
    fails_with(
        &[
            "export",
            "--in",
            &walk,
            "--out",
            &dir.join("walk.fbx").display().to_string(),
        ],
        "expected .json, .glb or .bvh",
    );
    fails_with(
        &[
            "project",
            "--in",
            &walk,
            "--out",
            "/nonexistent/dir/walk.glb",
        ],
        "/nonexistent/dir/walk.glb",
    );
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(left.len(), 2, "{left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Pixels of a PNG as RGBA.
/// `true` (the test is skipped) when a rendering command failed for want of a graphics adapter,
/// which fails the test instead where `PHYSDIFF_REQUIRE_TOOLS` is set (CI); else it must have
/// succeeded.
fn no_graphics_adapter(r: &Output) -> bool {
    let stderr = String::from_utf8_lossy(&r.stderr);
    if !r.status.success() && stderr.contains("no graphics adapter") {
        assert!(
            std::env::var_os("PHYSDIFF_REQUIRE_TOOLS").is_none(),
            "no Vulkan adapter: apt-get install mesa-vulkan-drivers libvulkan1"
        );
        eprintln!("skipped: no graphics adapter");
        return true;
    }
    assert!(r.status.success(), "{stderr}");
    false
}

fn png_pixels(path: &str) -> (u32, u32, Vec<u8>) {
    let p = tiny_skia::Pixmap::load_png(path).expect("a PNG");
    (p.width(), p.height(), p.data().to_vec())
}

#[test]
fn headless_screenshot_shows_the_character_and_the_projection() {
    let dir = common::temp_dir("cli-shot");
    // The walk sunk by 5 cm: the left view (the input) has parts under the ground, tinted red;
    // the physics projection stands on the ground.
    let h = common::humanoid();
    let mut sunk = common::clip("walk");
    for f in &mut sunk.frames {
        f.root_pos.y -= 0.05;
    }
    let input = dir.join("sunk.json");
    sunk.save_json(&h, &input).unwrap();
    let out = dir.join("shot.png").display().to_string();
    let r = physdiff(&[
        "screenshot",
        "--in",
        &input.display().to_string(),
        "--frame",
        "10",
        "--size",
        "640x320",
        "--body",
        "bodies",
        "--out",
        &out,
    ]);
    if no_graphics_adapter(&r) {
        return;
    }
    let (w, hgt, px) = png_pixels(&out);
    assert_eq!((w, hgt), (640, 320));
    let count = |x0: u32, x1: u32, pred: &dyn Fn(u8, u8, u8) -> bool| {
        let mut n = 0;
        for y in 0..hgt {
            for x in x0..x1 {
                let i = ((y * w + x) * 4) as usize;
                if pred(px[i], px[i + 1], px[i + 2]) {
                    n += 1;
                }
            }
        }
        n
    };
    // The character: its blue (left side) shapes, in both views.
    let blue = |r: u8, g: u8, b: u8| {
        b > 120 && u16::from(b) > u16::from(r) + 40 && u16::from(b) > u16::from(g) + 20
    };
    let (blue_l, blue_r) = (count(0, w / 2, &blue), count(w / 2, w, &blue));
    assert!(
        blue_l > 200 && blue_r > 200,
        "character pixels {blue_l} / {blue_r}"
    );
    // Under the ground: saturated red, only where the input penetrates.
    let under = |r: u8, g: u8, b: u8| r > 200 && g < 115 && b < 115;
    let (red_l, red_r) = (count(0, w / 2, &under), count(w / 2, w, &under));
    assert!(
        red_l > 50 && red_l > 5 * red_r.max(1),
        "under-ground pixels {red_l} vs {red_r}"
    );
    fails_with(
        &[
            "screenshot",
            "--in",
            &input.display().to_string(),
            "--out",
            &dir.join("x.jpg").display().to_string(),
        ],
        "PNG",
    );
    fails_with(
        &[
            "screenshot",
            "--in",
            &input.display().to_string(),
            "--size",
            "10",
            "--out",
            &out,
        ],
        "WIDTHxHEIGHT",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn inputs_beyond_the_limits_are_refused_in_one_line() {
    let dir = common::temp_dir("cli-limits");
    let walk = std::fs::read_to_string(common::repo().join("assets/clips/walk.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&walk).unwrap();
    for (fps, needle) in [
        (1e9, "fps must be 1 to 1000, got 1000000000"),
        (0.5, "got 0.5"),
    ] {
        v["fps"] = serde_json::json!(fps);
        let p = write(&dir, "fps.json", &v.to_string());
        fails_with(&["info", &p], needle);
        let out = dir.join("p.json").display().to_string();
        fails_with(&["project", "--in", &p, "--out", &out], needle);
    }
    // A file over the size limit is refused before it is read (a sparse file: no disk used).
    let big = dir.join("big.json");
    std::fs::File::create(&big)
        .unwrap()
        .set_len((64 << 20) + 1)
        .unwrap();
    fails_with(
        &["info", big.to_str().unwrap()],
        "67108865 bytes, more than the 67108864",
    );
    let out = dir.join("x.json").display().to_string();
    let sample = |extra: &[&str], needle: &str| {
        let mut args = vec!["sample", "--action", "walk", "--out", &out];
        args.extend_from_slice(extra);
        fails_with(&args, needle);
    };
    sample(&["--steps", "5000"], "--steps must be 1 to 1000, got 5000");
    sample(&["--guidance", "1e9"], "--guidance must be 0 to 100");
    sample(&["--eta", "2"], "--eta must be 0 to 1");
    sample(&["--substeps", "1000"], "--substeps must be 1 to 64");
    sample(&["--segments", "65"], "--segments must be 1 to 64");
    sample(
        &["--guide-clearance", "NaN"],
        "--guide-clearance must be 0 to 0.3 m, got NaN",
    );
    sample(
        &["--residual-budget", "1e39"],
        "--residual-budget must be 0 to 100, got inf",
    );
    sample(
        &["--frames", "100000"],
        "--frames 100000 is outside the model's range",
    );
    assert!(!Path::new(&out).exists(), "nothing written");
    let eval_out = dir.join("eval").display().to_string();
    fails_with(
        &["eval", "--seeds", "100000", "--out", &eval_out],
        "--seeds must be 1 to 1000",
    );
    fails_with(
        &[
            "screenshot",
            "--size",
            "100000x10",
            "--out",
            &out.replace(".json", ".png"),
        ],
        "width and height must be 64-8192 pixels",
    );
    // Found while stating the limits: --loop-seconds 1e9 allocated past the memory and aborted
    // with a backtrace (a looped clip of 3e10 frames).
    let ds = dir.join("ds").display().to_string();
    let cases: [(&[&str], &str); 6] = [
        (
            &["project-clips", "--only", "walk", "--loop-seconds", "1e9"],
            "--loop-seconds must be 0 (one pass) to 1200",
        ),
        (
            &["project-clips", "--only", "walk", "--friction=-1"],
            "friction must be 0 to 10",
        ),
        (
            &["project-clips", "--only", "walk", "--up-fraction", "5"],
            "residual fractions 0 to 1",
        ),
        (
            &["project-clips", "--only", "walk", "--trunk-moment", "NaN"],
            "the trunk's moment must be 0 to 10 m g m",
        ),
        (
            &["dataset", "--out", &ds, "--loop-seconds", "1e9"],
            "--loop-seconds must be more than 0 and at most 1200",
        ),
        (
            &["dataset", "--out", &ds, "--speeds", "0.000001"],
            "--speeds must each be 0.25 to 4",
        ),
    ];
    for (args, needle) in cases {
        fails_with(args, needle);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A model file replaced by an ONNX of another shape: every command that loads it says so in one
/// line, naming the mismatch.
#[test]
fn a_model_of_another_shape_is_refused_in_one_line() {
    let dir = common::temp_dir("cli-model-shape");
    let assets = common::assets_with_a_61_feature_denoiser(&dir);
    let ort = physdiff::model::library_dirs(&common::repo().join("assets"));
    let lib = sampler::onnx::find_onnxruntime(&ort).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_physdiff"))
        .args(["sample", "--action", "walk", "--out"])
        .arg(dir.join("x.json"))
        .env("PHYSDIFF_ASSETS", &assets)
        .env(sampler::onnx::ORT_ENV, &lib)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    let dim = physdiff::model::ModelInfo::load(&assets.join("models/denoiser.json"))
        .unwrap()
        .feature_dim;
    let want = format!("axis 2 (features) of input \"x\" is 61, the metadata says {dim}");
    assert!(stderr.contains(&want), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A Bandai-Namco fixture take.
fn bandai(name: &str) -> String {
    common::bandai_take(name).display().to_string()
}

#[test]
fn foreign_bvh_is_retargeted_by_every_command_that_reads_motions() {
    let walk = bandai("dataset-1_walk_normal_001");
    let out = physdiff(&["info", &walk, "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["retarget"]["map"], "bandai-namco");
    assert_eq!(v["retarget"]["units"], "cm");
    assert_eq!(v["frames"], 195);
    let out = physdiff(&["metrics", "--in", &walk, "--json"]);
    assert!(out.status.success());
    let dir = common::temp_dir("cli-foreign-bvh");
    let glb = dir.join("walk.glb").display().to_string();
    let out = physdiff(&["export", "--in", &walk, "--out", &glb]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Overrides: given units and up axis are used (and the report says they were given).
    let out = physdiff(&["info", &walk, "--json", "--units", "cm", "--up", "y"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["retarget"]["units_detected"], false);
    // A map file in the documented form.
    let map = write(
        &dir,
        "map.json",
        r#"{ "format": "physdiff-skeleton-map", "version": 1,
             "joints": { "root": "Hips", "chest": ["Spine", "Chest"], "neck": "Neck",
                         "right_hip": "UpperLeg_R", "right_knee": "LowerLeg_R", "right_ankle": "Foot_R",
                         "right_shoulder": "UpperArm_R", "right_elbow": "LowerArm_R",
                         "left_hip": "UpperLeg_L", "left_knee": "LowerLeg_L", "left_ankle": "Foot_L",
                         "left_shoulder": "UpperArm_L", "left_elbow": "LowerArm_L" } }"#,
    );
    let out = physdiff(&["info", &walk, "--skeleton-map", &map, "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["retarget"]["map"].as_str().unwrap().ends_with("map.json"));
    // The set at once.
    let fixtures = common::bandai_fixtures();
    let out = physdiff(&["retarget", &fixtures.display().to_string(), "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["retargeted"], 4);
    // Bad input: one line each, nothing written.
    let bad_map = write(
        &dir,
        "bad-map.json",
        r#"{"format": "other", "version": 1, "joints": {}}"#,
    );
    fails_with(&["info", &walk, "--skeleton-map", &bad_map], "format");
    let lacking = write(
        &dir,
        "lacking.json",
        &std::fs::read_to_string(&map)
            .unwrap()
            .replace("LowerLeg_R", "Shin_R"),
    );
    fails_with(&["info", &walk, "--skeleton-map", &lacking], "Shin_R");
    let text = std::fs::read_to_string(&walk).unwrap();
    let no_legs = write(
        &dir,
        "no-legs.bvh",
        &text
            .replace("UpperLeg", "Thing")
            .replace("LowerLeg", "Other"),
    );
    fails_with(&["info", &no_legs], "right_hip");
    let out_glb = dir.join("never.glb");
    fails_with(
        &[
            "export",
            "--in",
            &no_legs,
            "--out",
            &out_glb.display().to_string(),
        ],
        "--skeleton-map",
    );
    assert!(!out_glb.exists());
    // A bad flag value is clap's usage error (its first line says what is wrong).
    let out = physdiff(&["info", &walk, "--units", "furlong"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success()
            && stderr
                .lines()
                .next()
                .unwrap()
                .contains("expected mm, cm, m or in")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_closed_stdout_ends_quietly() {
    // `physdiff info --positions FILE | head -c 1`: the reader goes away before the output is
    // written (more than a pipe's 64 KiB buffer, so the write cannot be done before).
    let mut child = Command::new(env!("CARGO_BIN_EXE_physdiff"))
        .args(["info", "--positions"])
        .arg(bandai("dataset-1_walk_normal_001"))
        .env("PHYSDIFF_ASSETS", common::repo().join("assets"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("physdiff runs");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("physdiff ends");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.is_empty(), "{stderr}");
    assert_eq!(out.status.code(), Some(141));
}

/// Frames, width, height and codec of a video file, by ffprobe (FFmpeg: a decoder independent of
/// the encoders physdiff uses); `None` when ffprobe is not installed.
fn ffprobe(path: &str) -> Option<(usize, u32, u32, String)> {
    let out = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-count_frames",
            "-select_streams",
            "v:0",
            "-show_entries",
            "stream=codec_name,width,height,nb_read_frames",
            "-of",
            "default=noprint_wrappers=1",
            path,
        ])
        .output()
        .ok()?;
    assert!(
        out.status.success(),
        "ffprobe cannot read {path}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let field = |k: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(&format!("{k}=")))
            .unwrap_or_default()
            .to_string()
    };
    Some((
        field("nb_read_frames").parse().unwrap(),
        field("width").parse().unwrap(),
        field("height").parse().unwrap(),
        field("codec_name"),
    ))
}

#[test]
fn videos_decode_with_an_independent_decoder_and_bad_requests_are_refused() {
    let dir = common::temp_dir("cli-video");
    let walk = common::repo().join("assets/clips/walk.json");
    let walk = walk.display().to_string();
    let frames = common::clip("walk").frames.len();
    for (ext, fps, codec) in [("mp4", 30usize, "h264"), ("gif", 15, "gif")] {
        let out = dir.join(format!("walk.{ext}")).display().to_string();
        let r = physdiff(&[
            "video",
            "--in",
            &walk,
            "--size",
            "320x160",
            "--fps",
            &fps.to_string(),
            "--out",
            &out,
        ]);
        if no_graphics_adapter(&r) {
            return;
        }
        let Some((n, w, h, c)) = ffprobe(&out) else {
            assert!(
                std::env::var_os("PHYSDIFF_REQUIRE_TOOLS").is_none(),
                "no ffprobe: apt-get install ffmpeg"
            );
            eprintln!("skipped: no ffprobe");
            return;
        };
        // The motion plays once in real time: its 30 fps frames at the video's rate.
        let expect = (frames as f32 / 30.0 * fps as f32).round() as usize;
        assert_eq!((n, w, h, c.as_str()), (expect, 320, 160, codec), "{out}");
    }
    // The diffusion film: 50 steps of 0.1 s, then the final motion (120 frames), at 10 fps.
    let film = dir.join("film.mp4").display().to_string();
    let r = physdiff(&[
        "video",
        "--action",
        "walk",
        "--film",
        "--step-seconds",
        "0.1",
        "--size",
        "320x160",
        "--fps",
        "10",
        "--out",
        &film,
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let (n, ..) = ffprobe(&film).unwrap();
    assert_eq!(n, 50 + 40, "{film}");
    let bad = dir.join("bad.mp4").display().to_string();
    fails_with(
        &[
            "video",
            "--in",
            &walk,
            "--out",
            &dir.join("a.avi").display().to_string(),
        ],
        ".mp4 (H.264) or .gif",
    );
    fails_with(
        &["video", "--in", &walk, "--size", "321x160", "--out", &bad],
        "must be even",
    );
    fails_with(
        &["video", "--in", &walk, "--fps", "0", "--out", &bad],
        "--fps 0",
    );
    fails_with(
        &[
            "video",
            "--action",
            "walk",
            "--film",
            "--step-seconds",
            "NaN",
            "--out",
            &bad,
        ],
        "--step-seconds",
    );
    assert!(!Path::new(&bad).exists(), "nothing half-written");
}

/// A 640x320 screenshot of the walk clip at frame 12 with `extra` flags, written to `dir/name`:
/// its size and RGBA pixels, or `None` on a machine without a graphics adapter.
fn walk_shot(dir: &std::path::Path, name: &str, extra: &[&str]) -> Option<(u32, u32, Vec<u8>)> {
    let walk = common::repo()
        .join("assets/clips/walk.json")
        .display()
        .to_string();
    let out = dir.join(name).display().to_string();
    let mut args = vec![
        "screenshot",
        "--in",
        &walk,
        "--frame",
        "12",
        "--size",
        "640x320",
    ];
    args.extend_from_slice(extra);
    args.extend(["--out", &out]);
    let r = physdiff(&args);
    if no_graphics_adapter(&r) {
        return None;
    }
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    Some(png_pixels(&out))
}

/// `screenshot --body`: by default the mannequin in the input view and the simulated bodies
/// (blue on the left side) with the mannequin over them in the physics view; `mannequin` draws no
/// shape in either, `bodies` the shapes in both; another name is a usage error.
#[test]
fn screenshot_draws_the_body_it_is_asked_for() {
    let dir = common::temp_dir("cli-body");
    let walk = common::repo()
        .join("assets/clips/walk.json")
        .display()
        .to_string();
    let blue_pixels = |body: Option<&str>| {
        let name = format!("{}.png", body.unwrap_or("default"));
        let flags: Vec<&str> = body.map(|b| vec!["--body", b]).unwrap_or_default();
        let (w, hgt, px) = walk_shot(&dir, &name, &flags)?;
        let blue = |i: usize| {
            let (r, g, b) = (px[i], px[i + 1], px[i + 2]);
            b > 120 && u16::from(b) > u16::from(r) + 40 && u16::from(b) > u16::from(g) + 20
        };
        let half = |x0: u32| {
            (0..hgt)
                .flat_map(|y| (x0..x0 + w / 2).map(move |x| ((y * w + x) * 4) as usize))
                .filter(|&i| blue(i))
                .count()
        };
        Some((half(0), half(w / 2)))
    };
    let Some((left, right)) = blue_pixels(None) else {
        return;
    };
    // (A few blue pixels may be the bar under a foot in the air.)
    assert!(left < 20 && right > 200, "default: {left} / {right}");
    let mannequin = blue_pixels(Some("mannequin")).unwrap_or_default();
    assert!(
        mannequin.0 < 20 && mannequin.1 < 20,
        "mannequin: {mannequin:?}"
    );
    let bodies = blue_pixels(Some("bodies")).unwrap_or_default();
    assert!(bodies.0 > 200 && bodies.1 > 200, "bodies: {bodies:?}");
    let r = physdiff(&[
        "screenshot",
        "--in",
        &walk,
        "--body",
        "skin",
        "--out",
        "x.png",
    ]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("invalid value 'skin' for '--body <BODY>'"),
        "{err}"
    );
}

/// `video --ghost --forces`: the video carries what the viewer shows: the force arrows (yellow
/// ground forces) and the ghost in the physics view; without the flags neither; a schedule whose
/// result no projection made has no forces to draw (one line).
#[test]
fn a_video_carries_the_ghost_and_the_forces_when_asked() {
    let dir = common::temp_dir("cli-video-look");
    let walk = common::repo()
        .join("assets/clips/walk.json")
        .display()
        .to_string();
    let frames = |name: &str, flags: &[&str]| -> Option<Vec<Vec<u8>>> {
        let out = dir.join(name).display().to_string();
        let mut args = vec![
            "video", "--in", &walk, "--size", "640x320", "--fps", "10", "--out", &out,
        ];
        args.extend_from_slice(flags);
        let r = physdiff(&args);
        if no_graphics_adapter(&r) {
            return None;
        }
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::RGBA);
        let mut decoder = options
            .read_info(std::fs::File::open(&out).expect("the gif"))
            .expect("a gif");
        let mut all = Vec::new();
        while let Some(f) = decoder.read_next_frame().expect("a frame") {
            all.push(f.buffer.to_vec());
        }
        Some(all)
    };
    let Some(plain) = frames("plain.gif", &[]) else {
        return;
    };
    let shown = frames("shown.gif", &["--ghost", "--forces"]).unwrap_or_default();
    assert_eq!(plain.len(), shown.len());
    // Pixels of the right half (the physics view) only.
    let right = |px: &[u8], pred: &dyn Fn(&[u8]) -> bool| {
        px.chunks(4)
            .enumerate()
            .filter(|(i, c)| i % 640 >= 320 && pred(c))
            .count()
    };
    let yellow = |c: &[u8]| c[0] > 150 && c[1] > 110 && c[2] < 60 && c[0] > c[1];
    let arrows: usize = shown.iter().map(|f| right(f, &yellow)).sum();
    let none: usize = plain.iter().map(|f| right(f, &yellow)).sum();
    assert!(
        arrows > 50 && none < arrows / 10,
        "yellow pixels {arrows} with, {none} without"
    );
    // Pixels (column `x` where `columns(x)`) that differ by more than `by` in a channel.
    let changed =
        |columns: &dyn Fn(usize) -> bool, skip: &dyn Fn(&[u8]) -> bool, by: u8| -> usize {
            plain
                .iter()
                .zip(&shown)
                .map(|(a, b)| {
                    a.chunks(4)
                        .zip(b.chunks(4))
                        .enumerate()
                        .filter(|(i, (p, q))| {
                            columns(i % 640)
                                && !skip(q)
                                && p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > by)
                        })
                        .count()
                })
                .sum()
        };
    // The ghost: the physics view differs beyond the arrows' pixels.
    let differ = changed(&|x| x >= 320, &yellow, 24);
    assert!(differ > 200 * plain.len(), "ghost pixels {differ}");
    // The input view (left half) is the same picture with and without: what differs there is
    // only how each GIF frame's own palette quantised it (up to 63 in a channel), while a drawn
    // body or arrow differs by far more.
    let left_differ = changed(&|x| x < 300, &|_| false, 64);
    assert!(
        left_differ < differ / 20,
        "input view pixels {left_differ} changed (the physics view {differ})"
    );
    fails_with(
        &[
            "video",
            "--action",
            "walk",
            "--schedule",
            "none",
            "--forces",
            "--out",
            "x.gif",
        ],
        "is not a projection's output",
    );
}

/// `screenshot --caption`: a line of text at the bottom (what is shown, the frame, phys-err).
#[test]
fn a_screenshot_has_a_caption_when_asked() {
    let dir = common::temp_dir("cli-caption");
    let dark_bottom = |name: &str, caption: bool| {
        let flags: &[&str] = if caption { &["--caption"] } else { &[] };
        let (w, h, px) = walk_shot(&dir, name, flags)?;
        let dark = (h - 28..h)
            .flat_map(|y| (0..w).map(move |x| ((y * w + x) * 4) as usize))
            .filter(|&i| px[i] < 90 && px[i + 1] < 90 && px[i + 2] < 90)
            .count();
        Some(dark)
    };
    let Some(without) = dark_bottom("plain.png", false) else {
        return;
    };
    let with = dark_bottom("caption.png", true).unwrap_or_default();
    assert!(
        with > without + 100,
        "dark pixels at the bottom: {with} with, {without} without"
    );
}

/// `screenshot --forces`: the ground's force (yellow) and the residual (magenta) are drawn as
/// arrows in the physics view only, and only when asked; the view's label gives both in body
/// weights. A schedule whose result is not a projection's output is refused in one line.
#[test]
fn screenshot_draws_the_forces_when_asked() {
    let dir = common::temp_dir("cli-forces");
    let walk = common::repo()
        .join("assets/clips/walk.json")
        .display()
        .to_string();
    let backflip = common::repo()
        .join("assets/clips/backflip.json")
        .display()
        .to_string();
    let shot = |name: &str, clip: &str, frame: &str, forces: bool| {
        let out = dir.join(name).display().to_string();
        let mut args = vec![
            "screenshot",
            "--in",
            clip,
            "--frame",
            frame,
            "--size",
            "640x320",
            "--out",
            &out,
        ];
        if forces {
            args.push("--forces");
        }
        let r = physdiff(&args);
        (out, r)
    };
    // Frame 22: the first heel strike, 1.2 body weights on the ground (frame 20 before the
    // projection's targets moved within a frame; now the body is between its steps there, 0.2).
    let (with, r) = shot("with.png", &walk, "22", true);
    if no_graphics_adapter(&r) {
        return;
    }
    let (without, _) = shot("without.png", &walk, "22", false);
    // In the backflip's flight (frame 25) the residual is the only force, and large.
    let (flight, _) = shot("flight.png", &backflip, "25", true);
    let count = |path: &str, x0: u32, x1: u32, pred: &dyn Fn(u8, u8, u8) -> bool| {
        let (w, hgt, px) = png_pixels(path);
        let mut n = 0;
        for y in 0..hgt {
            for x in x0..x1.min(w) {
                let i = ((y * w + x) * 4) as usize;
                if pred(px[i], px[i + 1], px[i + 2]) {
                    n += 1;
                }
            }
        }
        n
    };
    // The arrows' colours (scene::GROUND_RGB, RESIDUAL_RGB), shaded.
    let yellow = |r: u8, g: u8, b: u8| r > 150 && g > 110 && b < 60 && r > g;
    let magenta =
        |r: u8, g: u8, b: u8| u16::from(r) > u16::from(g) + 60 && u16::from(b) > u16::from(g) + 60;
    let m_flight = count(&flight, 320, 640, &magenta);
    assert!(m_flight > 20, "residual arrow pixels in flight {m_flight}");
    assert_eq!(count(&flight, 0, 320, &magenta), 0);
    let y_right = count(&with, 320, 640, &yellow);
    assert!(y_right > 40, "ground arrow pixels {y_right}");
    assert_eq!(
        count(&with, 0, 320, &yellow),
        0,
        "no arrows in the input view"
    );
    assert!(
        count(&without, 320, 640, &yellow) < y_right / 4,
        "without --forces the arrows are not drawn"
    );
    assert!(
        count(&with, 320, 640, &magenta) > 0,
        "the residual arrow or its label"
    );
    fails_with(
        &[
            "screenshot",
            "--action",
            "walk",
            "--schedule",
            "none",
            "--forces",
            "--out",
            &dir.join("x.png").display().to_string(),
        ],
        "--forces: the right view is not the output of a projection",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
