//! The outcome cache: one JSON file per (method, job), with the SHA-256 of its outcome.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::job::Job;
use super::{EvalError, Outcome};

pub(super) fn cache_path(dir: &Path, method: &str, job: Job) -> PathBuf {
    let name = match job.style {
        Some(t) => format!("c{:02}-t{t:02}-s{}.json", job.class, job.seed),
        None => format!("c{:02}-s{}.json", job.class, job.seed),
    };
    dir.join(method).join(name)
}

/// Why a cache entry was not used (it is then recomputed and rewritten).
#[derive(Debug, thiserror::Error)]
pub enum CacheError {
    /// There is no entry (or it could not be read).
    #[error("{0}: cannot be read: {1}")]
    Unreadable(PathBuf, String),
    /// The entry is not a cache entry (truncated, or another file).
    #[error("{0}: not a cache entry: {1}")]
    Malformed(PathBuf, String),
    /// The outcome's bytes do not hash to the recorded SHA-256 (edited, or damaged).
    #[error("{0}: checksum mismatch (the entry was edited or damaged)")]
    Checksum(PathBuf),
    /// The outcome is for another (method, class, seed), or holds NaN.
    #[error("{0}: {1}")]
    Wrong(PathBuf, String),
}

/// Cache entries are at most this long (an outcome is about 2 KB).
pub const MAX_CACHE_ENTRY_BYTES: u64 = 1 << 20;

/// A cache entry as stored: the outcome's JSON and `sha256 = SHA-256(outcome's exact bytes)`.
#[derive(Deserialize)]
struct CacheEntry<'a> {
    #[serde(borrow)]
    outcome: &'a serde_json::value::RawValue,
    sha256: String,
}

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Reads one cache entry: the file must be at most [`MAX_CACHE_ENTRY_BYTES`], hold
/// `{"outcome": ..., "sha256": ...}` whose hash matches the outcome's bytes exactly, and an
/// outcome with finite numbers.
pub fn read_cache_entry(path: &Path) -> Result<Outcome, CacheError> {
    let text =
        sim::formats::read_text_limited(path, MAX_CACHE_ENTRY_BYTES).map_err(|e| match e {
            sim::SimError::Io { path, source } => CacheError::Unreadable(path, source.to_string()),
            sim::SimError::Format { path, message } => CacheError::Malformed(path, message),
            sim::SimError::Invalid(m) => CacheError::Malformed(path.to_path_buf(), m),
        })?;
    let entry: CacheEntry = serde_json::from_str(&text)
        .map_err(|e| CacheError::Malformed(path.into(), e.to_string()))?;
    if sha256_hex(entry.outcome.get().as_bytes()) != entry.sha256 {
        return Err(CacheError::Checksum(path.to_path_buf()));
    }
    let o: Outcome = serde_json::from_str(entry.outcome.get())
        .map_err(|e| CacheError::Malformed(path.into(), e.to_string()))?;
    let m = &o.metrics;
    let finite = o.embed.iter().all(|v| v.is_finite())
        && o.tracking_mm.is_finite()
        && [m.penetrate_mm, m.float_mm, m.skate_mm, m.phys_err_mm]
            .iter()
            .all(|v| v.is_finite());
    if !finite {
        return Err(CacheError::Wrong(
            path.into(),
            "NaN or infinite value".into(),
        ));
    }
    Ok(o)
}

/// The cached outcome of (`method`, `job`) at `path`: `Ok(None)` if there is none, `Err` (the
/// reason) if there is one that cannot be used.
pub(super) fn read_cached(
    path: &Path,
    method: &str,
    job: Job,
) -> Result<Option<Outcome>, CacheError> {
    let Job { class, style, seed } = job;
    if !path.exists() {
        return Ok(None);
    }
    let o = read_cache_entry(path)?;
    if o.method != method || o.class != class || o.seed != seed || o.style != style {
        return Err(CacheError::Wrong(
            path.into(),
            format!(
                "holds ({}, class {}, seed {}), not ({method}, class {class}, seed {seed})",
                o.method, o.class, o.seed
            ),
        ));
    }
    Ok(Some(o))
}

/// Writes `o` as a cache entry (see [`read_cache_entry`]), atomically.
pub(super) fn write_cached(path: &Path, o: &Outcome) -> Result<(), EvalError> {
    let io = |e: std::io::Error| EvalError::Io(path.to_path_buf(), e.to_string());
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(io)?;
    }
    let outcome =
        serde_json::to_string(o).map_err(|e| EvalError::Io(path.into(), e.to_string()))?;
    let text = format!(
        "{{\"outcome\":{outcome},\"sha256\":\"{}\"}}",
        sha256_hex(outcome.as_bytes())
    );
    // write_atomic's error names the path.
    Ok(sim::formats::write_atomic(path, text.as_bytes())?)
}
