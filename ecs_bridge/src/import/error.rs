//! The importers' error type: every variant names the model file and says what is wrong.
//!
//! Errors are returned, never logged; `kind()` gives a short stable name for summaries.

use std::path::PathBuf;
use std::time::Duration;

use super::budget::{MEMORY_BUDGET_ENV, format_bytes, suggested_budget};

/// Why an import failed. `Display` starts with the model file's path.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    // The io error is part of the message, not a `source`, so chains print it once.
    #[error("{}: cannot read {what}: {error}", path.display())]
    Io { path: PathBuf, what: String, error: std::io::Error },
    #[error("{}: unsupported file type '{extension}' (expected .gltf, .glb, .obj or .fbx)", path.display())]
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
    #[error(
        "{}: the import needs more memory than its budget of {}: {what} asks for {} with {} already reserved; \
         raise the budget with {MEMORY_BUDGET_ENV}={} (or `editor import --memory-budget {}`)",
        path.display(),
        format_bytes(*budget_bytes),
        format_bytes(*requested_bytes),
        format_bytes(*used_bytes),
        suggested_budget(used_bytes.saturating_add(*requested_bytes)),
        suggested_budget(used_bytes.saturating_add(*requested_bytes))
    )]
    BudgetExceeded { path: PathBuf, what: String, requested_bytes: u64, used_bytes: u64, budget_bytes: u64 },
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
            Self::BudgetExceeded { .. } => "budget-exceeded",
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
            | Self::TimedOut { path, .. }
            | Self::BudgetExceeded { path, .. } => path,
        }
    }

    /// Whether a texture that failed this way may be left out of an import that goes on
    /// (a missing, unreadable, refused or undecodable file); running out of the time limit
    /// or the memory budget ends the import.
    pub fn is_skippable_texture_error(&self) -> bool {
        matches!(self, Self::Io { .. } | Self::UriRefused { .. } | Self::Image { .. } | Self::Malformed { .. })
    }

    /// The message without the model file's path in front (for warnings listed per file).
    pub fn message(&self) -> String {
        let text = self.to_string();
        let prefix = format!("{}: ", self.path().display());
        text.strip_prefix(&prefix).map_or_else(|| text.clone(), str::to_owned)
    }
}
