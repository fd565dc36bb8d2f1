//! `physdiff-fuzz`: a seeded mutation fuzzer for every reader of physdiff (no coverage-guided
//! fuzzer runs on the stable toolchain: cargo-fuzz and libFuzzer need nightly's sanitizers).
//!
//! Each target ([`targets::targets`]) starts from real files ([`targets::Target::corpus`]);
//! each input is a stack of 1-4 mutations ([`mutate::mutate`]) of a corpus file or of an
//! earlier input that the reader accepted. The binary (`src/main.rs`) runs a target in a worker
//! process: a panic is caught and saved with its input, a hang (one input over 5 s) or a memory
//! blow-up (over 1 GiB live on the heap, counted by its allocator) ends the worker, and the
//! supervisor saves the input and restarts it. Findings that were fixed are kept in
//! `fuzz/regressions/<target>/` and replayed by `cargo test -p physdiff-fuzz`.

pub mod mutate;
pub mod targets;

use std::panic::AssertUnwindSafe;
use std::path::Path;
use std::sync::Mutex;

/// What one input did to a target.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Read and used.
    Accepted,
    /// Refused with this message.
    Refused(String),
    /// Panicked with this message (a finding).
    Panicked(String),
}

/// Where the last panic happened (`file:line`), kept by [`quiet_panics`]' hook.
static LAST_PANIC: Mutex<String> = Mutex::new(String::new());

/// Replaces the panic hook by one that prints nothing and keeps the location for [`run_one`].
pub fn quiet_panics() {
    std::panic::set_hook(Box::new(|info| {
        if let (Some(l), Ok(mut last)) = (info.location(), LAST_PANIC.lock()) {
            *last = format!("{}:{}", l.file(), l.line());
        }
    }));
}

/// Runs `target` on the file at `path`, catching a panic (its message and, after
/// [`quiet_panics`], where it happened).
pub fn run_one(ctx: &targets::Ctx, target: &targets::Target, path: &Path) -> Verdict {
    match std::panic::catch_unwind(AssertUnwindSafe(|| (target.run)(ctx, path))) {
        Ok(Ok(())) => Verdict::Accepted,
        Ok(Err(m)) => Verdict::Refused(m),
        Err(p) => {
            let at = LAST_PANIC.lock().map(|l| l.clone()).unwrap_or_default();
            Verdict::Panicked(format!("{} at {at}", panic_message(p.as_ref())))
        }
    }
}

/// The text of a panic's payload.
pub fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-text payload".into()
    }
}
