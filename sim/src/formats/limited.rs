//! Reading a file with a size limit: every reader refuses an oversized file before it reads it.

use std::path::Path;

use crate::error::{Result, SimError};

/// The largest motion file read (64 MiB: the longest motion, [`crate::motion::MAX_FRAMES`]
/// frames, is about 25 MB in any of the formats).
pub const MAX_MOTION_FILE_BYTES: u64 = 64 << 20;

/// The bytes of the file at `path`, refused unread if it is larger than `limit` bytes.
pub fn read_limited(path: &Path, limit: u64) -> Result<Vec<u8>> {
    let len = std::fs::metadata(path)
        .map_err(|e| SimError::io(path, e))?
        .len();
    if len > limit {
        return Err(SimError::format(
            path,
            format!("{len} bytes, more than the {limit} this file may have"),
        ));
    }
    std::fs::read(path).map_err(|e| SimError::io(path, e))
}

/// The text of the file at `path`: [`read_limited`], then refused if it is not UTF-8.
pub fn read_text_limited(path: &Path, limit: u64) -> Result<String> {
    String::from_utf8(read_limited(path, limit)?)
        .map_err(|_| SimError::format(path, "stream did not contain valid UTF-8"))
}
