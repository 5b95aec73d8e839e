//! The importers' error type: every variant names the model file and says what is wrong.
//!
//! Errors are returned, never logged; `kind()` gives a short stable name for summaries.

use std::path::PathBuf;
use std::time::Duration;

/// Why an import failed. `Display` starts with the model file's path.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    // The io error is part of the message, not a `source`, so chains print it once.
    #[error("{}: cannot read {what}: {error}", path.display())]
    Io { path: PathBuf, what: String, error: std::io::Error },
    #[error("{}: unsupported file type '{extension}' (expected .gltf, .glb or .obj)", path.display())]
    UnsupportedFileType { path: PathBuf, extension: String },
    #[error("{}: {message}", path.display())]
    Malformed { path: PathBuf, message: String },
    #[error("{}: over the import limit: {message}", path.display())]
    LimitExceeded { path: PathBuf, message: String },
    #[error("{}: requires glTF extension {extension}, which is not supported", path.display())]
    UnsupportedExtension { path: PathBuf, extension: String },
    #[error("{}: refused URI '{uri}': {reason}", path.display())]
    UriRefused { path: PathBuf, uri: String, reason: String },
    #[error("{}: image {image}: {message}", path.display())]
    Image { path: PathBuf, image: String, message: String },
    #[error("{}: import exceeded its time limit of {} s (during {step})", path.display(), limit.as_secs_f32())]
    TimedOut { path: PathBuf, limit: Duration, step: String },
}

impl ImportError {
    /// A short name of the variant, e.g. for counting errors by kind.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Io { .. } => "io",
            Self::UnsupportedFileType { .. } => "unsupported-file-type",
            Self::Malformed { .. } => "malformed",
            Self::LimitExceeded { .. } => "limit-exceeded",
            Self::UnsupportedExtension { .. } => "unsupported-extension",
            Self::UriRefused { .. } => "uri-refused",
            Self::Image { .. } => "image",
            Self::TimedOut { .. } => "timed-out",
        }
    }

    /// The model file the error is about.
    pub fn path(&self) -> &std::path::Path {
        match self {
            Self::Io { path, .. }
            | Self::UnsupportedFileType { path, .. }
            | Self::Malformed { path, .. }
            | Self::LimitExceeded { path, .. }
            | Self::UnsupportedExtension { path, .. }
            | Self::UriRefused { path, .. }
            | Self::Image { path, .. }
            | Self::TimedOut { path, .. } => path,
        }
    }
}
