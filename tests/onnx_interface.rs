//! The ONNX boundary: a model whose inputs or outputs have other names, element types or sizes
//! than physdiff feeds and the metadata says is refused at load, in one line naming the
//! difference. The fixtures (`tests/fixtures/onnx/`, a few hundred bytes each) differ from the
//! real interface in one way each; `training/tools/onnx_interface_fixtures.py` writes them.

#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../sim/tests/common/mod.rs"]
mod common;

use physdiff::model::library_dirs;
use sampler::evaluator::OnnxEvaluator;
use sampler::onnx::{OnnxDenoiser, find_onnxruntime};

fn library() -> std::path::PathBuf {
    find_onnxruntime(&library_dirs(&common::repo().join("assets")))
        .expect("ONNX Runtime (bash tools/fetch-onnxruntime.sh)")
}

fn fixture(name: &str) -> std::path::PathBuf {
    common::repo()
        .join("tests/fixtures/onnx")
        .join(format!("{name}.onnx"))
}

fn one_line(e: impl std::fmt::Display) -> String {
    let s = e.to_string();
    assert!(!s.contains('\n'), "more than one line: {s}");
    s
}

#[test]
fn denoisers_of_another_interface_are_refused_at_load() {
    let lib = library();
    let load = |name: &str| OnnxDenoiser::load(&lib, &fixture(name), 62, 15, None, 1);
    assert!(load("denoiser-ok").is_ok(), "the control fixture loads");
    for (name, needle) in [
        ("denoiser-x-double", "input \"x\" is f64"),
        (
            "denoiser-61-features",
            "axis 2 (features) of input \"x\" is 61, the metadata says 62",
        ),
        (
            "denoiser-fixed-batch",
            "axis 0 (batch) of input \"x\" is fixed at 1; it must be dynamic",
        ),
        ("denoiser-output-y", "it has no output \"x0\""),
        (
            "denoiser-extra-input",
            "it takes an input \"temperature\" that physdiff does not give",
        ),
    ] {
        let e = one_line(load(name).unwrap_err());
        assert!(e.contains(needle), "{name}: {e}");
        assert!(e.contains("not a physdiff denoiser"), "{name}: {e}");
    }
    // The real model, told of another feature count than it has.
    let real = common::repo().join("assets/models/denoiser.onnx");
    let meta =
        physdiff::model::ModelInfo::load(&common::repo().join("assets/models/denoiser.json"))
            .unwrap();
    let null_style = meta.null_style_id;
    let dim = meta.feature_dim;
    let e = one_line(OnnxDenoiser::load(&lib, &real, dim + 1, 15, null_style, 1).unwrap_err());
    let want = format!("is {dim}, the metadata says {}", dim + 1);
    assert!(e.contains(&want), "{e}");
    // Metadata and model disagreeing on styles: a model with a style input told it has none,
    // and one without told it has.
    let e = match null_style {
        Some(_) => one_line(OnnxDenoiser::load(&lib, &real, dim, 15, None, 1).unwrap_err()),
        None => one_line(OnnxDenoiser::load(&lib, &real, dim, 15, Some(19), 1).unwrap_err()),
    };
    let needle = match null_style {
        Some(_) => "it takes an input \"s\" that physdiff does not give",
        None => "it has no input \"s\"",
    };
    assert!(e.contains(needle), "{e}");
    let e = one_line(
        load("denoiser-ok")
            .map(|_| ())
            .and_then(|()| {
                OnnxDenoiser::load(&lib, &fixture("denoiser-ok"), 62, 15, Some(19), 1).map(|_| ())
            })
            .unwrap_err(),
    );
    assert!(e.contains("it has no input \"s\""), "{e}");
}

#[test]
fn evaluators_of_another_interface_are_refused_at_load() {
    let lib = library();
    let load = |name: &str| OnnxEvaluator::load(&lib, &fixture(name), 62, 15, 1);
    assert!(load("evaluator-ok").is_ok(), "the control fixture loads");
    for (name, needle) in [
        (
            "evaluator-10-classes",
            "axis 1 (classes) of output \"logits\" is 10, the metadata says 15",
        ),
        ("evaluator-no-embed", "it has no output \"embed\""),
        (
            "evaluator-embed-int64",
            "output \"embed\" is i64 [-1, 32], expected f32 [batch, width]",
        ),
        ("denoiser-ok", "it takes an input \"t\""),
    ] {
        let e = one_line(load(name).expect_err(name));
        assert!(e.contains(needle), "{name}: {e}");
    }
}
