//! The tensors an ONNX model must take and give, checked when it is loaded: the same names, the
//! same element types and ranks, the batch and frame axes dynamic and the feature and class axes
//! of the sizes the metadata says. A mismatch is one line naming it, before any run.

use std::path::Path;

use ort::value::{Outlet, TensorElementType};

/// One axis of a tensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Axis {
    /// Must be dynamic (the sampler sends batches of 1 or 2 and any length).
    Dynamic(&'static str),
    /// Must be this size (or dynamic).
    Size(i64, &'static str),
    /// Any size (an embedding's width).
    Any(&'static str),
}

/// One tensor of an interface.
#[derive(Debug, Clone)]
pub(crate) struct Port {
    pub name: &'static str,
    pub ty: TensorElementType,
    pub axes: Vec<Axis>,
}

impl Port {
    pub fn new(name: &'static str, ty: TensorElementType, axes: &[Axis]) -> Self {
        Self {
            name,
            ty,
            axes: axes.to_vec(),
        }
    }

    fn describe(&self) -> String {
        let axes: Vec<String> = self
            .axes
            .iter()
            .map(|a| match a {
                Axis::Dynamic(w) | Axis::Any(w) => (*w).to_string(),
                Axis::Size(n, w) => format!("{n} {w}"),
            })
            .collect();
        format!("{} [{}]", self.ty, axes.join(", "))
    }
}

/// An error naming the first difference between the model's `inputs` and `outputs` and the
/// wanted ones: every wanted input and output present, no input that is not wanted (nothing
/// would feed it), each of the wanted element type and rank, each axis as [`Axis`] says.
pub(crate) fn check_interface(
    model: &Path,
    what: &str,
    inputs: &[Outlet],
    outputs: &[Outlet],
    want_inputs: &[Port],
    want_outputs: &[Port],
) -> Result<(), String> {
    let fail = |m: String| format!("{}: not a physdiff {what}: {m}", model.display());
    let names = |o: &[Outlet]| o.iter().map(|x| x.name().to_string()).collect::<Vec<_>>();
    let wanted = |p: &[Port]| p.iter().map(|x| x.name).collect::<Vec<_>>().join(", ");
    for i in inputs {
        if !want_inputs.iter().any(|w| w.name == i.name()) {
            return Err(fail(format!(
                "it takes an input {:?} that physdiff does not give (a {what} takes {})",
                i.name(),
                wanted(want_inputs)
            )));
        }
    }
    for (side, have, want) in [
        ("input", inputs, want_inputs),
        ("output", outputs, want_outputs),
    ] {
        for w in want {
            let Some(o) = have.iter().find(|o| o.name() == w.name) else {
                return Err(fail(format!(
                    "it has no {side} {:?} ({side}s: {:?}; a {what} has {})",
                    w.name,
                    names(have),
                    wanted(want)
                )));
            };
            let dtype = o.dtype();
            let (Some(ty), Some(shape)) = (dtype.tensor_type(), dtype.tensor_shape()) else {
                return Err(fail(format!("{side} {:?} is not a tensor", w.name)));
            };
            let expected = w.describe();
            if ty != w.ty || shape.len() != w.axes.len() {
                return Err(fail(format!(
                    "{side} {:?} is {ty} {:?}, expected {expected}",
                    w.name,
                    &shape[..]
                )));
            }
            for (k, (&d, a)) in shape.iter().zip(&w.axes).enumerate() {
                match *a {
                    Axis::Dynamic(axis) if d >= 0 => {
                        return Err(fail(format!(
                            "axis {k} ({axis}) of {side} {:?} is fixed at {d}; it must be dynamic (expected {expected})",
                            w.name
                        )));
                    }
                    Axis::Size(n, axis) if d >= 0 && d != n => {
                        return Err(fail(format!(
                            "axis {k} ({axis}) of {side} {:?} is {d}, the metadata says {n} (expected {expected})",
                            w.name
                        )));
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(())
}
