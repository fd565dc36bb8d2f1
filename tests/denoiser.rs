//! The trained denoiser through ONNX Runtime: the same numbers as PyTorch on a shared test vector,
//! and clear errors for a broken model or a missing library.

#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../sim/tests/common/mod.rs"]
mod common;

use physdiff::model::{ModelInfo, library_dirs};
use sampler::onnx::{OnnxDenoiser, find_onnxruntime};
use sampler::{Denoiser, Sample};

fn library() -> std::path::PathBuf {
    find_onnxruntime(&library_dirs(&common::repo().join("assets")))
        .expect("ONNX Runtime (bash tools/fetch-onnxruntime.sh)")
}

#[test]
fn onnx_matches_pytorch_on_the_shared_test_vector() {
    let meta = ModelInfo::load(&common::repo().join("assets/models/denoiser.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::repo().join("tests/fixtures/denoiser_vector.json"))
            .unwrap(),
    )
    .unwrap();
    let floats = |k: &str| {
        v[k].as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap() as f32)
            .collect::<Vec<f32>>()
    };
    let (x, y) = (floats("x"), floats("x0"));
    let (b, l, f) = (
        v["shape"][0].as_u64().unwrap() as usize,
        v["shape"][1].as_u64().unwrap() as usize,
        v["shape"][2].as_u64().unwrap() as usize,
    );
    assert_eq!(b, 2);
    let mut d = OnnxDenoiser::load(
        &library(),
        &common::repo().join("assets/models/denoiser.onnx"),
        meta.feature_dim,
        meta.null_class_id,
        meta.null_style_id,
        1,
    )
    .unwrap();
    let n = l * f;
    let t: Vec<usize> = v["t"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_u64().unwrap() as usize)
        .collect();
    let c: Vec<usize> = v["c"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_u64().unwrap() as usize)
        .collect();
    // The style of each item (the vector of a model with styles has them).
    let st: Vec<Option<usize>> = match v["s"].as_array() {
        Some(a) => a
            .iter()
            .map(|s| Some(s.as_u64().unwrap() as usize).filter(|&s| Some(s) != meta.null_style_id))
            .collect(),
        None => vec![None; b],
    };
    let mut worst = 0.0f32;
    for i in 0..b {
        let sample = Sample {
            frames: l,
            dim: f,
            data: x[i * n..(i + 1) * n].to_vec(),
        };
        let cond = sampler::Condition {
            content: (c[i] != meta.null_class_id).then_some(c[i]),
            style: st[i],
        };
        // sigma = 0 feeds x unscaled; the denoiser passes t - 1 to the network.
        let out = d.denoise(&sample, t[i] + 1, 0.0, cond, 1.0).unwrap();
        worst = out
            .data
            .iter()
            .zip(&y[i * n..(i + 1) * n])
            .map(|(a, b)| (a - b).abs())
            .fold(worst, f32::max);
    }
    println!("ONNX Runtime (Rust) vs PyTorch: worst difference {worst:e}");
    assert!(worst < 1e-4, "{worst}");
}

#[test]
fn a_broken_model_is_a_clear_error() {
    let dir = common::temp_dir("denoiser-broken");
    let bad = dir.join("broken.onnx");
    std::fs::write(&bad, b"this is not an onnx model").unwrap();
    let err = OnnxDenoiser::load(&library(), &bad, 62, 15, None, 1)
        .unwrap_err()
        .to_string();
    assert!(err.contains("not a usable denoiser model"), "{err}");
    if std::env::var_os(sampler::onnx::ORT_ENV).is_none() {
        let err = find_onnxruntime(std::slice::from_ref(&dir))
            .unwrap_err()
            .to_string();
        assert!(err.contains("ORT_DYLIB_PATH"), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn models_of_both_codecs_load_and_others_are_refused_with_one_line() {
    let h = common::humanoid();
    // The shipped model loads, whichever of the two codecs it was trained for.
    let (shipped, _) = physdiff::model::load_denoiser(&common::repo().join("assets"), &h, 1)
        .expect("the shipped model loads");
    assert!([1, 2].contains(&shipped.codec_version));
    // The last codec-1 model's metadata (62 features, no contact labels), told another codec or
    // feature count: refused before anything is loaded, in one line.
    let v1: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::repo().join("tests/fixtures/denoiser-codec1.json"))
            .unwrap(),
    )
    .unwrap();
    let dir = common::temp_dir("denoiser-codecs");
    std::fs::create_dir_all(dir.join("models")).unwrap();
    for (codec, dim) in [(3, 66), (1, 66), (2, 62)] {
        let mut m = v1.clone();
        m["codec_version"] = codec.into();
        m["feature_dim"] = dim.into();
        for k in ["feature_mean", "feature_std"] {
            let mut v: Vec<f32> = serde_json::from_value(v1[k].clone()).unwrap();
            v.resize(dim, 1.0);
            m[k] = serde_json::to_value(v).unwrap();
        }
        std::fs::write(dir.join("models/denoiser.json"), m.to_string()).unwrap();
        let err = physdiff::model::load_denoiser(&dir, &h, 1)
            .unwrap_err()
            .to_string();
        let want = format!("trained for codec {codec} with {dim} features");
        assert!(err.contains(&want), "{err}");
        assert!(err.contains("this build reads codec 2 with 66"), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
