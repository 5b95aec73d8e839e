//! GLB container parsing: header, JSON chunk and optional BIN chunk, with every length
//! checked against the file; text files pass through as JSON.

use super::{Ctx, ImportError};

/// Splits a GLB into JSON and BIN chunks; anything else is taken as JSON text.
pub(super) fn split_container<'b>(ctx: &Ctx, bytes: &'b [u8]) -> Result<(&'b [u8], Option<&'b [u8]>), ImportError> {
    let is_glb_name = ctx.path.extension().is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    if !bytes.starts_with(b"glTF") {
        if is_glb_name && !bytes.trim_ascii_start().starts_with(b"{") {
            let magic: Vec<String> = bytes.iter().take(4).map(|b| format!("{b:02x}")).collect();
            return Err(ctx.malformed(format!("not a GLB file: magic bytes are {} instead of 'glTF'", magic.join(" "))));
        }
        return Ok((bytes, None));
    }
    let u32_at = |at: usize| bytes.get(at..at.checked_add(4)?)?.try_into().ok().map(u32::from_le_bytes);
    let (Some(version), Some(length)) = (u32_at(4), u32_at(8)) else {
        return Err(ctx.malformed(format!("truncated GLB header: {} bytes, need 12", bytes.len())));
    };
    if version != 2 {
        return Err(ctx.malformed(format!("GLB version {version} is not supported (only 2)")));
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(ctx.malformed(format!("truncated GLB: header says {length} bytes, the file has {}", bytes.len())));
    }
    if length < bytes.len() {
        ctx.warn(format!(
            "GLB header length {length} is shorter than the file ({} bytes); the rest is ignored",
            bytes.len()
        ));
    }
    let mut at = 12;
    let mut json_chunk = None;
    let mut bin_chunk = None;
    while at < length {
        let (Some(chunk_length), Some(chunk_type)) =
            (u32_at(at), bytes.get(at + 4..at + 8).filter(|_| at + 8 <= length))
        else {
            return Err(ctx.malformed(format!("truncated GLB chunk header at byte {at}")));
        };
        let start = at + 8;
        let end = start.checked_add(chunk_length as usize).filter(|&e| e <= length).ok_or_else(|| {
            ctx.malformed(format!(
                "GLB chunk at byte {at} declares {chunk_length} bytes but only {} remain",
                length.saturating_sub(start)
            ))
        })?;
        let data = bytes.get(start..end).unwrap_or_default();
        match chunk_type {
            b"JSON" if json_chunk.is_none() && at == 12 => json_chunk = Some(data),
            b"JSON" => {
                return Err(ctx.malformed("GLB has a JSON chunk that is not the first chunk"));
            }
            b"BIN\0" if json_chunk.is_some() && bin_chunk.is_none() => bin_chunk = Some(data),
            b"BIN\0" => ctx.warn("GLB has an extra or misplaced BIN chunk; it is ignored"),
            _ => ctx.warn("GLB has a chunk of unknown type; it is ignored"),
        }
        // Chunk lengths include their padding, so the next chunk starts right here.
        at = end;
    }
    let json_chunk = json_chunk.ok_or_else(|| ctx.malformed("GLB has no JSON chunk"))?;
    Ok((json_chunk, bin_chunk))
}
