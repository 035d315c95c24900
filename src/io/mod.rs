//! Readers and writers.
//!
//! Every reader returns a typed [`ReadError`] naming the line (text formats) or byte offset
//! (binary formats) of malformed input; none panics.

/// The 3D image type, now in [`crate::model::image`] (re-exported for compatibility).
pub mod image {
    pub use crate::model::image::*;
}
pub mod medit;
pub mod off;
pub mod readers;
pub mod vtu;
pub mod xyz;

pub use crate::model::TriangleMesh;
use std::fmt;

/// A malformed input file.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadError {
    /// The format being read, e.g. `"xyz"`.
    pub format: &'static str,
    /// 1-based line number for text formats, 0 when not applicable.
    pub line: usize,
    /// Byte offset for binary formats, when known.
    pub offset: Option<u64>,
    /// What is wrong and how to fix it.
    pub message: String,
}

impl ReadError {
    /// An error at a 1-based line of a text file.
    pub fn at_line(format: &'static str, line: usize, message: impl Into<String>) -> Self {
        ReadError {
            format,
            line,
            offset: None,
            message: message.into(),
        }
    }
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.line, self.offset) {
            (0, Some(o)) => write!(f, "{} file, byte {o}: {}", self.format, self.message),
            (0, None) => write!(f, "{} file: {}", self.format, self.message),
            (l, _) => write!(f, "{} file, line {l}: {}", self.format, self.message),
        }
    }
}

impl std::error::Error for ReadError {}
