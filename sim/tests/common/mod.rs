//! Shared helpers of the end-to-end tests.
#![allow(dead_code)]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use sim::Humanoid;
use sim::dataset::Catalogue;

/// The repository's root (the helpers are shared by the tests of sim, of the root package and of app).
pub fn repo() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.ancestors()
        .find(|d| d.join("assets").is_dir())
        .map(Path::to_path_buf)
        .unwrap_or(here)
}

/// The bundled humanoid.
pub fn humanoid() -> Humanoid {
    sim::formats::asset::load_humanoid(&repo().join("assets/humanoid.glb"))
        .expect("assets/humanoid.glb loads")
}

/// The bundled clip catalogue.
pub fn catalogue() -> Catalogue {
    Catalogue::load(&repo().join("assets/clips/clips.json")).expect("clip catalogue loads")
}

/// A bundled clip's converted motion, by name.
pub fn clip(name: &str) -> sim::Motion {
    let cat = catalogue();
    cat.load_motion(cat.get(name).expect("clip in the catalogue"), &humanoid())
        .expect("clip loads")
}

/// A DeepMimic source clip by file stem.
pub fn deepmimic(name: &str) -> PathBuf {
    repo()
        .join("assets/clips/deepmimic")
        .join(format!("{name}.txt"))
}

/// The Bandai-Namco fixtures (`sim/tests/fixtures/bandai-namco`: four takes of both sets, in the
/// data set's folder layout).
pub fn bandai_fixtures() -> PathBuf {
    repo().join("sim/tests/fixtures/bandai-namco")
}

/// A Bandai-Namco fixture take's BVH, by file stem (`dataset-1_walk_normal_001`).
pub fn bandai_take(name: &str) -> PathBuf {
    let set = if name.starts_with("dataset-1") { 1 } else { 2 };
    bandai_fixtures().join(format!(
        "Bandai-Namco-Research-Motiondataset-{set}/data/{name}.bvh"
    ))
}

/// A copy of the assets at `dir/assets` whose denoiser is replaced by an ONNX of another shape
/// (`tests/fixtures/onnx/denoiser-61-features.onnx`: 61 features, fewer than the metadata's).
pub fn assets_with_a_61_feature_denoiser(dir: &Path) -> PathBuf {
    let assets = dir.join("assets");
    copy_tree(&repo().join("assets"), &assets);
    std::fs::copy(
        repo().join("tests/fixtures/onnx/denoiser-61-features.onnx"),
        assets.join("models/denoiser.onnx"),
    )
    .unwrap();
    assets
}

/// A fresh temporary directory for one test.
pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("physdiff-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// The Khronos glTF validator's report on `path` (`tools/gltf/validate.js`), or `None` when the
/// validator is not installed (an error under `PHYSDIFF_REQUIRE_TOOLS`, as in CI).
pub fn gltf_validator_report(path: &Path) -> Option<serde_json::Value> {
    let tools = repo().join("tools/gltf");
    if !tools.join("node_modules/gltf-validator").is_dir() {
        assert!(
            std::env::var_os("PHYSDIFF_REQUIRE_TOOLS").is_none(),
            "gltf-validator is not installed: npm ci --prefix tools/gltf"
        );
        eprintln!("skipped: gltf-validator not installed (npm ci --prefix tools/gltf)");
        return None;
    }
    let out = std::process::Command::new("node")
        .arg(tools.join("validate.js"))
        .arg(path)
        .output()
        .expect("node runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    Some(serde_json::from_str(stdout.trim()).expect("a validator report"))
}

/// Copies the folder `from` to `to`, recursively (a copy of the assets to break).
pub fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), &target).unwrap();
        }
    }
}
