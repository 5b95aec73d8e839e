//! Safe resolution of the files a model refers to: `data:` URIs, and relative paths that must
//! stay inside the model's folder (checked lexically and again after canonicalizing).
//!
//! Every read is bounded by `ImportLimits::max_file_bytes` and reserved from the import's
//! memory budget before anything is allocated.

use std::io::Read;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

use base64::Engine as _;

use super::{Ctx, ImportError};

/// Reads `file` (any path; callers resolve it first) if it is no larger than the limit.
pub(super) fn read_bounded(ctx: &Ctx, file: &Path, what: &str) -> Result<Vec<u8>, ImportError> {
    let io_error = |error| ImportError::Io { path: ctx.path.to_owned(), what: what.to_owned(), error };
    let handle = std::fs::File::open(file).map_err(io_error)?;
    let meta = handle.metadata().map_err(io_error)?;
    if !meta.is_file() {
        return Err(ctx.malformed(format!("{what} ({}) is not a regular file", file.display())));
    }
    let limit = ctx.limits.max_file_bytes;
    if meta.len() > limit {
        return Err(ctx.limit(format!("{what} is {} bytes, the limit is {limit}", meta.len())));
    }
    let capacity = usize::try_from(meta.len()).map_err(|_| ctx.limit(format!("{what} is too large")))?;
    ctx.reserve(meta.len(), || format!("reading {what}"))?;
    let mut bytes = Vec::with_capacity(capacity);
    // `take` guards against a file that grows while it is read.
    handle.take(limit.saturating_add(1)).read_to_end(&mut bytes).map_err(io_error)?;
    if bytes.len() as u64 > limit {
        return Err(ctx.limit(format!("{what} grew past the limit of {limit} bytes while read")));
    }
    ctx.count_bytes(bytes.len());
    Ok(bytes)
}

/// Loads the bytes a glTF `uri` names: a `data:` URI or a percent-encoded relative path
/// (read once per import, however many buffers and images name it).
pub(super) fn load_gltf_uri(ctx: &Ctx, uri: &str, what: &str) -> Result<Arc<Vec<u8>>, ImportError> {
    if uri.len() >= 5 && uri.get(..5).is_some_and(|s| s.eq_ignore_ascii_case("data:")) {
        return decode_data_uri(ctx, uri, what).map(Arc::new);
    }
    if let Some(scheme) = uri_scheme(uri) {
        return Err(refused(
            ctx,
            uri,
            &format!("scheme '{scheme}:' is not allowed, only data: URIs and relative paths"),
        ));
    }
    let decoded = percent_decode(uri.as_bytes());
    let Ok(relative) = String::from_utf8(decoded) else {
        return Err(refused(ctx, uri, "the percent-decoded path is not UTF-8"));
    };
    let file = resolve_inside(ctx, uri, &relative)?;
    ctx.read_file(&file, &format!("{what} '{}'", shorten(uri)))
}

/// Resolves a relative path (no percent-decoding, `\` taken as a separator) inside the model's
/// folder, for OBJ material libraries and textures.
pub(super) fn resolve_local(ctx: &Ctx, reference: &str) -> Result<PathBuf, ImportError> {
    let relative = reference.replace('\\', "/");
    resolve_inside(ctx, reference, &relative)
}

fn resolve_inside(ctx: &Ctx, uri: &str, relative: &str) -> Result<PathBuf, ImportError> {
    if relative.is_empty() {
        return Err(refused(ctx, uri, "the path is empty"));
    }
    if relative.contains('\0') {
        return Err(refused(ctx, uri, "the path contains a NUL character"));
    }
    let candidate = Path::new(relative);
    let mut depth: usize = 0;
    for component in candidate.components() {
        match component {
            Component::Prefix(_) | Component::RootDir => {
                return Err(refused(ctx, uri, "absolute paths are not allowed"));
            }
            Component::CurDir => {}
            Component::ParentDir => {
                depth = depth.checked_sub(1).ok_or_else(|| refused(ctx, uri, "the path leaves the model's folder"))?;
            }
            Component::Normal(_) => depth += 1,
        }
    }
    let joined = ctx.base_dir.join(candidate);
    let canonical = joined.canonicalize().map_err(|error| ImportError::Io {
        path: ctx.path.to_owned(),
        what: format!("'{}' ({})", shorten(uri), joined.display()),
        error,
    })?;
    if !canonical.starts_with(&ctx.base_dir) {
        return Err(refused(ctx, uri, "the path resolves (through a link) outside the model's folder"));
    }
    Ok(canonical)
}

fn decode_data_uri(ctx: &Ctx, uri: &str, what: &str) -> Result<Vec<u8>, ImportError> {
    let Some((header, payload)) = uri.split_once(',') else {
        return Err(refused(ctx, uri, "data: URI without a ',' before its payload"));
    };
    let limit = ctx.limits.max_file_bytes;
    let payload_bytes = payload.len() as u64;
    let bytes = if header.to_ascii_lowercase().ends_with(";base64") {
        // The whitespace-free copy, then at most 3 bytes per 4 characters.
        let decoded_bytes = (payload_bytes / 4 + 1).saturating_mul(3);
        if decoded_bytes > limit.saturating_add(3) {
            return Err(ctx.limit(format!("{what} data: URI decodes to more than {limit} bytes")));
        }
        ctx.reserve(payload_bytes.saturating_add(decoded_bytes), || format!("decoding the data: URI of {what}"))?;
        let compact: Vec<u8> = payload.bytes().filter(|b| !b.is_ascii_whitespace()).collect();
        lenient_base64()
            .decode(&compact)
            .map_err(|e| ctx.malformed(format!("{what}: invalid base64 in data: URI: {e}")))?
    } else {
        ctx.reserve(payload_bytes, || format!("decoding the data: URI of {what}"))?;
        percent_decode(payload.as_bytes())
    };
    ctx.count_bytes(bytes.len());
    Ok(bytes)
}

fn lenient_base64() -> base64::engine::GeneralPurpose {
    let config = base64::engine::GeneralPurposeConfig::new()
        .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent)
        .with_decode_allow_trailing_bits(true);
    base64::engine::GeneralPurpose::new(&base64::alphabet::STANDARD, config)
}

/// The scheme of an absolute URI (RFC 3986: ALPHA *( ALPHA / DIGIT / "+" / "-" / "." ) ":").
fn uri_scheme(uri: &str) -> Option<&str> {
    let (scheme, _) = uri.split_once(':')?;
    let mut chars = scheme.chars();
    let first = chars.next()?;
    let valid = first.is_ascii_alphabetic() && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'));
    valid.then_some(scheme)
}

fn percent_decode(input: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(input.len());
    let mut i = 0;
    while let Some(&b) = input.get(i) {
        if b == b'%' {
            let hex = input.get(i + 1..i + 3).and_then(|h| std::str::from_utf8(h).ok());
            if let Some(value) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(value);
                i += 3;
                continue;
            }
        }
        out.push(b);
        i += 1;
    }
    out
}

fn refused(ctx: &Ctx, uri: &str, reason: &str) -> ImportError {
    ImportError::UriRefused { path: ctx.path.to_owned(), uri: shorten(uri), reason: reason.to_owned() }
}

/// A URI cut to a readable length for messages (data: URIs can be megabytes long).
pub(super) fn shorten(uri: &str) -> String {
    const MAX_CHARS: usize = 80;
    if uri.chars().count() <= MAX_CHARS {
        uri.to_owned()
    } else {
        let head: String = uri.chars().take(MAX_CHARS).collect();
        format!("{head}...")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemes_are_recognised() {
        assert_eq!(uri_scheme("http://x/y.bin"), Some("http"));
        assert_eq!(uri_scheme("file:///etc/passwd"), Some("file"));
        assert_eq!(uri_scheme("C:/x.bin"), Some("C"));
        assert_eq!(uri_scheme("x.bin"), None);
        assert_eq!(uri_scheme("dir/a:b.bin"), None);
    }

    #[test]
    fn percent_decoding_keeps_bad_escapes() {
        assert_eq!(percent_decode(b"a%20b%zz%4"), b"a b%zz%4".to_vec());
    }
}
