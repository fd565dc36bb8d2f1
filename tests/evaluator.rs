//! The trained evaluator through ONNX Runtime: the same numbers as PyTorch on a shared test vector
//! (one window padded and masked), its held-out accuracy from Rust, clear errors for wrong models.

#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../sim/tests/common/mod.rs"]
mod common;

use physdiff::evaluation::{heldout_windows, window_sample};
use physdiff::model::{EvaluatorInfo, library_dirs};
use physdiff::pipeline::FeatureSpace;
use sampler::Sample;
use sampler::evaluator::OnnxEvaluator;
use sampler::onnx::find_onnxruntime;

fn library() -> std::path::PathBuf {
    find_onnxruntime(&library_dirs(&common::repo().join("assets")))
        .expect("ONNX Runtime (bash tools/fetch-onnxruntime.sh)")
}

fn info() -> EvaluatorInfo {
    EvaluatorInfo::load(&common::repo().join("assets/models/evaluator.json")).unwrap()
}

fn evaluator() -> OnnxEvaluator {
    OnnxEvaluator::load(
        &library(),
        &common::repo().join("assets/models/evaluator.onnx"),
        62,
        info().classes.len(),
        1,
    )
    .unwrap()
}

#[test]
fn onnx_matches_pytorch_on_the_shared_test_vector() {
    let v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::repo().join("tests/fixtures/evaluator_vector.json"))
            .unwrap(),
    )
    .unwrap();
    let floats = |k: &str| -> Vec<f32> {
        v[k].as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap() as f32)
            .collect()
    };
    let (x, mask) = (floats("x"), floats("mask"));
    let (l, f) = (
        v["shape"][1].as_u64().unwrap() as usize,
        v["shape"][2].as_u64().unwrap() as usize,
    );
    // Two windows of different lengths: the evaluator pads the shorter one and masks it.
    let windows: Vec<Sample> = (0..2)
        .map(|i| {
            let frames = mask[i * l..(i + 1) * l]
                .iter()
                .filter(|m| **m > 0.5)
                .count();
            Sample {
                frames,
                dim: f,
                data: x[i * l * f..i * l * f + frames * f].to_vec(),
            }
        })
        .collect();
    assert_eq!((windows[0].frames, windows[1].frames), (12, 9));
    let judged = evaluator().judge(&windows).unwrap();
    let (logits, embed) = (floats("logits"), floats("embed"));
    let style = if v["style_logits"].is_array() {
        floats("style_logits")
    } else {
        Vec::new()
    };
    let (c, e, t) = (logits.len() / 2, embed.len() / 2, style.len() / 2);
    let mut worst = 0.0f32;
    for (i, j) in judged.iter().enumerate() {
        assert_eq!(j.style_logits.len(), t, "style logits");
        let pairs = [
            (&j.logits, &logits[i * c..(i + 1) * c]),
            (&j.embed, &embed[i * e..(i + 1) * e]),
            (&j.style_logits, &style[i * t..(i + 1) * t]),
        ];
        for (ours, theirs) in pairs {
            for (a, b) in ours.iter().zip(theirs) {
                worst = worst.max((a - b).abs());
            }
        }
    }
    println!("evaluator, ONNX Runtime (Rust) vs PyTorch: worst difference {worst:e}");
    assert!(worst < 1e-4, "{worst}");
    // The same windows with four more numbers a frame (codec 2's contact labels after codec 1's
    // features): the evaluator reads the first 62 and judges them alike, bit for bit.
    let wider: Vec<Sample> = windows
        .iter()
        .map(|w| Sample {
            frames: w.frames,
            dim: f + 4,
            data: w
                .data
                .chunks(f)
                .flat_map(|row| row.iter().copied().chain([1.0, -3.0, 7.0, 0.5]))
                .collect(),
        })
        .collect();
    assert_eq!(evaluator().judge(&wider).unwrap(), judged);
}

/// The held-out windows of the DeepMimic clips (the data CI has; the Bandai-Namco takes need the
/// data set, see `physdiff eval --bandai-namco`): classified as the training script measured.
#[test]
fn heldout_windows_are_classified_at_90_percent() {
    let info = info();
    let h = common::humanoid();
    let data = sim::dataset::build_dataset(&common::catalogue(), &h, &Default::default()).unwrap();
    // The evaluator's own normalisation (the denoiser's too), not the DeepMimic-only data set's.
    // Codec 2's contact labels come after the evaluator's features (which it does not read).
    let extra = data.dim - info.feature_dim;
    let space = FeatureSpace {
        mean: [info.feature_mean.clone(), vec![0.0; extra]].concat(),
        std: [info.feature_std.clone(), vec![1.0; extra]].concat(),
        fps: data.fps,
    };
    assert!(
        info.classes.starts_with(&data.classes),
        "contents in the same order"
    );
    let held = heldout_windows(&data, &info.split);
    assert!(held.len() > 100, "{}", held.len());
    let mut ev = evaluator();
    let samples: Vec<Sample> = held
        .iter()
        .map(|w| window_sample(&data, &space, w))
        .collect();
    let judged = ev.judge(&samples).unwrap();
    let correct = held
        .iter()
        .zip(&judged)
        .filter(|(w, j)| j.class() == data.sequences[w.sequence].class_id)
        .count();
    let acc = correct as f64 / held.len() as f64;
    println!("held-out accuracy {acc:.4} ({correct}/{})", held.len());
    assert!(acc >= 0.90, "{acc}");
    let python = info
        .heldout_accuracy_deepmimic
        .unwrap_or(info.heldout_accuracy);
    assert!((acc - python).abs() < 0.01, "Rust {acc} vs Python {python}");
}

#[test]
fn wrong_or_broken_models_are_clear_errors() {
    let dir = common::temp_dir("evaluator-broken");
    let bad = dir.join("broken.onnx");
    std::fs::write(&bad, b"\x08\x07garbage").unwrap();
    let err = OnnxEvaluator::load(&library(), &bad, 62, 15, 1)
        .unwrap_err()
        .to_string();
    assert!(err.contains("not a usable evaluator model"), "{err}");
    // The denoiser is a valid ONNX file, but not an evaluator (and the evaluator not a denoiser).
    let den = common::repo().join("assets/models/denoiser.onnx");
    let err = OnnxEvaluator::load(&library(), &den, 62, 15, 1)
        .unwrap_err()
        .to_string();
    assert!(err.contains("takes an input \"t\""), "{err}");
    let ev = common::repo().join("assets/models/evaluator.onnx");
    let err = sampler::onnx::OnnxDenoiser::load(&library(), &ev, 62, 15, None, 1)
        .unwrap_err()
        .to_string();
    assert!(err.contains("has no input"), "{err}");
    // Windows of different feature counts.
    let err = evaluator()
        .judge(&[
            Sample {
                frames: 4,
                dim: 62,
                data: vec![0.0; 248],
            },
            Sample {
                frames: 4,
                dim: 61,
                data: vec![0.0; 244],
            },
        ])
        .unwrap_err()
        .to_string();
    assert!(err.contains("feature count"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
