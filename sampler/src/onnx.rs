//! The trained denoiser, run by ONNX Runtime (loaded dynamically: no build-time download).
//!
//! The network was trained in the variance-preserving form (`training/model.py`): its input is
//! `x_vp = x_ve / sqrt(1 + sigma^2)` and timestep index `t - 1`; its output is the clean motion. The
//! conditional and the unconditional (null content, null style) passes of classifier-free
//! guidance run in one batch: `x~ = x~_u + w (x~_c - x~_u)`. A model trained with styles takes a
//! style input `s` beside the content `c`; one trained without has none.

use std::path::{Path, PathBuf};

use ort::session::Session;
use ort::value::Tensor;

use crate::sampler::{Condition, Denoiser, Sample, SampleError};

/// The environment variable naming the ONNX Runtime library file.
pub const ORT_ENV: &str = "ORT_DYLIB_PATH";

/// Finds the ONNX Runtime shared library: `$ORT_DYLIB_PATH`, else the first
/// `libonnxruntime.so*` / `libonnxruntime*.dylib` / `onnxruntime.dll` in `dirs`.
pub fn find_onnxruntime(dirs: &[PathBuf]) -> Result<PathBuf, SampleError> {
    if let Some(p) = std::env::var_os(ORT_ENV) {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(SampleError::Settings(format!(
                "{ORT_ENV}={} is not a file",
                p.display()
            )))
        };
    }
    for d in dirs {
        let Ok(entries) = std::fs::read_dir(d) else {
            continue;
        };
        let mut found: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                let n = p
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                (n.starts_with("libonnxruntime.so")
                    || (n.starts_with("libonnxruntime") && n.ends_with(".dylib"))
                    || n == "onnxruntime.dll")
                    && !n.contains("providers")
            })
            .collect();
        found.sort();
        if let Some(p) = found.pop() {
            return Ok(p);
        }
    }
    Err(SampleError::Settings(format!(
        "ONNX Runtime library not found: set {ORT_ENV} to libonnxruntime.so.1.31.1 (bash tools/fetch-onnxruntime.sh puts one in .ort/)"
    )))
}

/// The process's ONNX Runtime environment (ort allows one per process): made from `library` the
/// first time it loads, shared after that.
pub(crate) fn environment(library: &Path) -> Result<ort::environment::Environment, SampleError> {
    static ENV: std::sync::Mutex<Option<ort::environment::Environment>> =
        std::sync::Mutex::new(None);
    let mut guard = ENV
        .lock()
        .map_err(|_| SampleError::Denoiser("ONNX Runtime environment lock poisoned".into()))?;
    if let Some(env) = guard.as_ref() {
        return Ok(env.clone());
    }
    if !library.is_file() {
        return Err(SampleError::Denoiser(format!(
            "cannot load ONNX Runtime from {}: no such file",
            library.display()
        )));
    }
    let env = ort::init_from(library)
        .map_err(|e| {
            ort_err(
                &format!("cannot load ONNX Runtime from {}", library.display()),
                e,
            )
        })?
        .build()
        .map_err(|e| ort_err("ONNX Runtime environment", e))?;
    *guard = Some(env.clone());
    Ok(env)
}

/// A session of `model` on `threads` intra-op threads, in the shared environment; errors say
/// (through `wrap`) that `model` is not a usable `what` model.
pub(crate) fn session(
    library: &Path,
    model: &Path,
    threads: usize,
    what: &str,
    wrap: fn(String) -> SampleError,
) -> Result<Session, SampleError> {
    let env = environment(library)?;
    let fail = |e: ort::Error| {
        wrap(format!(
            "{}: not a usable {what} model: {e}",
            model.display()
        ))
    };
    Session::builder(&env)
        .map_err(fail)?
        .with_intra_threads(threads.max(1))
        .map_err(|e| fail(e.into()))?
        // The pool's threads spin while a run lasts (fast) but would go on spinning after it, on
        // the core the physics projection's second segment runs on next: stop them when a run
        // returns (120 frames, 50 steps, end4space1: 440 -> 365 ms, the none baseline unchanged).
        .with_config_entry("session.force_spinning_stop", "1")
        .map_err(|e| fail(e.into()))?
        .commit_from_file(model)
        .map_err(fail)
}

/// The ONNX denoiser.
pub struct OnnxDenoiser {
    session: Session,
    null_class: usize,
    null_style: Option<usize>,
}

impl std::fmt::Debug for OnnxDenoiser {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnnxDenoiser")
            .field("null_class", &self.null_class)
            .field("null_style", &self.null_style)
            .finish()
    }
}

fn ort_err(what: &str, e: impl std::fmt::Display) -> SampleError {
    SampleError::Denoiser(format!("{what}: {e}"))
}

impl OnnxDenoiser {
    /// Loads ONNX Runtime from `library` and the model from `model`, checked to take `x` (f32
    /// [batch, frames, `features`]), `t` and `c` (i64 [batch]), `s` (i64 [batch]) when
    /// `null_style` is given, and `mask` (f32 [batch, frames]) and give `x0` (f32 [batch, frames,
    /// `features`]); `null_class` and `null_style` are the null tokens of the unconditional pass
    /// (the null style is also what "any style" sends).
    pub fn load(
        library: &Path,
        model: &Path,
        features: usize,
        null_class: usize,
        null_style: Option<usize>,
        threads: usize,
    ) -> Result<Self, SampleError> {
        use crate::interface::{Axis, Port, check_interface};
        use ort::value::TensorElementType::{Float32, Int64};
        let session = session(library, model, threads, "denoiser", SampleError::Denoiser)?;
        let (b, l) = (Axis::Dynamic("batch"), Axis::Dynamic("frames"));
        let f = Axis::Size(features as i64, "features");
        let mut inputs = vec![
            Port::new("x", Float32, &[b, l, f]),
            Port::new("t", Int64, &[b]),
            Port::new("c", Int64, &[b]),
            Port::new("mask", Float32, &[b, l]),
        ];
        if null_style.is_some() {
            inputs.push(Port::new("s", Int64, &[b]));
        }
        check_interface(
            model,
            "denoiser",
            session.inputs(),
            session.outputs(),
            &inputs,
            &[Port::new("x0", Float32, &[b, l, f])],
        )
        .map_err(SampleError::Denoiser)?;
        Ok(Self {
            session,
            null_class,
            null_style,
        })
    }
}

impl Denoiser for OnnxDenoiser {
    fn denoise(
        &mut self,
        x_t: &Sample,
        t: usize,
        sigma: f64,
        cond: Condition,
        guidance: f32,
    ) -> Result<Sample, SampleError> {
        let scale = (1.0 / (1.0 + sigma * sigma).sqrt()) as f32;
        let null = (self.null_class, self.null_style.unwrap_or(0));
        let this = (
            cond.content.unwrap_or(self.null_class),
            match (cond.style, self.null_style) {
                (Some(s), Some(_)) => s,
                _ => null.1,
            },
        );
        // The conditional pass first, then the unconditional one (null content, null style).
        let passes: Vec<(usize, usize)> = if cond.is_none() {
            vec![null]
        } else if guidance != 1.0 {
            vec![this, null]
        } else {
            vec![this]
        };
        let classes: Vec<i64> = passes.iter().map(|p| p.0 as i64).collect();
        let styles: Vec<i64> = passes.iter().map(|p| p.1 as i64).collect();
        let b = classes.len();
        let (l, f) = (x_t.frames, x_t.dim);
        let mut x = Vec::with_capacity(b * l * f);
        for _ in 0..b {
            x.extend(x_t.data.iter().map(|v| v * scale));
        }
        let shape = |dims: &[usize]| dims.iter().map(|&d| d as i64).collect::<Vec<i64>>();
        let mut inputs = ort::inputs![
            "x" => Tensor::from_array((shape(&[b, l, f]), x)).map_err(|e| ort_err("input", e))?,
            "t" => Tensor::from_array((shape(&[b]), vec![t.saturating_sub(1) as i64; b])).map_err(|e| ort_err("input", e))?,
            "c" => Tensor::from_array((shape(&[b]), classes)).map_err(|e| ort_err("input", e))?,
            "mask" => Tensor::from_array((shape(&[b, l]), vec![1.0f32; b * l])).map_err(|e| ort_err("input", e))?,
        ];
        if self.null_style.is_some() {
            inputs.push((
                "s".into(),
                Tensor::from_array((shape(&[b]), styles))
                    .map_err(|e| ort_err("input", e))?
                    .into(),
            ));
        }
        let outputs = self.session.run(inputs).map_err(|e| ort_err("run", e))?;
        let (out_shape, y) = outputs["x0"]
            .try_extract_tensor::<f32>()
            .map_err(|e| ort_err("output", e))?;
        if y.len() != b * l * f {
            return Err(SampleError::Denoiser(format!(
                "output shape {out_shape:?}, expected [{b}, {l}, {f}]"
            )));
        }
        let n = l * f;
        let data = if b == 2 {
            (0..n)
                .map(|i| y[n + i] + guidance * (y[i] - y[n + i]))
                .collect()
        } else {
            y[..n].to_vec()
        };
        Ok(Sample {
            frames: l,
            dim: f,
            data,
        })
    }
}
