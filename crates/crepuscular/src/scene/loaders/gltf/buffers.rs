//! The buffers of a glTF file, fetched only when a drawn primitive reads them: the GLB BIN
//! chunk, base64 `data:` URIs, or files given by a relative URI inside the glTF file's
//! directory, within
//! [`MeshLimits::max_data_bytes`](crate::scene::loaders::MeshLimits::max_data_bytes) in all.

use std::borrow::Cow;
use std::io::Read;
use std::path::{Component, Path, PathBuf};

use super::Loader;
use crate::error::{Error, Result};
use crate::scene::loaders::{open_regular_file, RAISE_HINT};

impl<'a> Loader<'a> {
    /// The contents of buffer `b`, cut to its byteLength.
    pub(super) fn buffer(&mut self, b: usize) -> Result<&[u8]> {
        let at = format!("buffer {b}");
        let buffer =
            self.document.buffers().nth(b).ok_or_else(|| self.err(at.clone(), format!("buffer {b} does not exist")))?;
        if self.buffers.get(b).is_some_and(|slot| slot.is_none()) {
            let length = buffer.length();
            let data: Cow<'a, [u8]> = match buffer.source() {
                ::gltf::buffer::Source::Bin => Cow::Borrowed(self.bin.ok_or_else(|| {
                    self.err(at.clone(), "missing buffer: it has no uri and the file has no GLB binary chunk")
                })?),
                ::gltf::buffer::Source::Uri(uri) => Cow::Owned(self.fetch(&at, uri, length)?),
            };
            if data.len() < length {
                return Err(self.err(
                    at,
                    format!("buffer holds {} bytes, fewer than its byteLength {length} (truncated?)", data.len()),
                ));
            }
            let data = match data {
                Cow::Borrowed(d) => Cow::Borrowed(d.get(..length).unwrap_or_default()),
                Cow::Owned(mut d) => {
                    d.truncate(length);
                    Cow::Owned(d)
                }
            };
            if let Some(slot) = self.buffers.get_mut(b) {
                *slot = Some(data);
            }
        }
        Ok(self.buffers.get(b).and_then(|slot| slot.as_deref()).unwrap_or_default())
    }

    /// Reads a buffer URI of `length` (the byteLength) bytes: a base64 `data:` URI, or a file
    /// inside the glTF file's directory (see [`Loader::buffer_file`]).
    fn fetch(&mut self, at: &str, uri: &str, length: usize) -> Result<Vec<u8>> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let (header, payload) =
                rest.split_once(',').ok_or_else(|| self.err(at, "malformed data URI (no comma)"))?;
            if !header.ends_with(";base64") {
                return Err(self.err(at, "data URI is not base64 (only base64 data URIs are supported)"));
            }
            // Bounded by the file itself: 3 bytes per 4 characters of the URI.
            return decode_base64(payload).ok_or_else(|| self.err(at, "data URI holds invalid base64"));
        }
        let file = self.buffer_file(at, uri)?;
        let budget = self.limits.max_data_bytes();
        let length = length as u64;
        if self.external_bytes.saturating_add(length) > budget {
            return Err(self.err(
                at,
                format!(
                    "buffer `{uri}` has a byteLength of {length} bytes; with the buffers read before it, that is \
                     more than the {budget} bytes of external buffers a mesh within the triangle budget may read \
                     (128 bytes per triangle plus 1 MiB; {RAISE_HINT})"
                ),
            ));
        }
        let path = self.path;
        let missing = |e: String| {
            Error::input(path, Some(at.to_string()), format!("missing buffer: cannot read `{}`: {e}", file.display()))
        };
        let (handle, size) = open_regular_file(&file).map_err(missing)?;
        if size < length {
            return Err(self.err(
                at,
                format!(
                    "buffer file `{}` holds {size} bytes, fewer than its byteLength {length} (truncated?)",
                    file.display()
                ),
            ));
        }
        self.external_bytes += length;
        // At most byteLength bytes, whatever the file's size (it may also grow meanwhile).
        let mut data = Vec::with_capacity(usize::try_from(length).unwrap_or(0));
        handle.take(length).read_to_end(&mut data).map_err(|e| missing(e.to_string()))?;
        Ok(data)
    }

    /// The file a buffer URI names. Only a relative path inside the glTF file's directory is
    /// accepted: after percent-decoding, no scheme (`file:`, `http:`), no absolute path or
    /// drive, no `..` component, and the file, symlinks resolved, must lie inside that
    /// directory. A `.gltf` from elsewhere must not make us read `/dev/zero`, `/etc/shadow` or
    /// `../../secret`.
    fn buffer_file(&self, at: &str, uri: &str) -> Result<PathBuf> {
        let refuse = |why: &str| {
            self.err(
                at,
                format!(
                    "buffer URI `{uri}` {why}; only relative paths inside the glTF file's directory (or base64 \
                     data URIs) are accepted"
                ),
            )
        };
        let scheme = uri.split_once(':').map(|(s, _)| s).filter(|s| {
            s.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
                && s.chars().all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
        });
        if scheme.is_some() {
            return Err(refuse("has a URI scheme or drive letter"));
        }
        let relative = percent_encoding::percent_decode_str(uri)
            .decode_utf8()
            .map_err(|_| refuse("is not valid UTF-8 once percent-decoded"))?
            .into_owned();
        if relative.is_empty() {
            return Err(refuse("is empty"));
        }
        if relative.starts_with(['/', '\\']) || Path::new(&relative).has_root() || Path::new(&relative).is_absolute() {
            return Err(refuse("is an absolute path"));
        }
        if relative.split(['/', '\\']).any(|c| c == "..")
            || Path::new(&relative).components().any(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
        {
            return Err(refuse("has a `..` component"));
        }
        let dir = match self.path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let file = dir.join(&relative);
        // Symlinks: the file must resolve inside the (resolved) directory. A file that does
        // not exist is reported as missing when it is opened.
        if let (Ok(real_dir), Ok(real_file)) = (dir.canonicalize(), file.canonicalize()) {
            if !real_file.starts_with(&real_dir) {
                return Err(refuse(&format!("resolves to `{}`, outside the directory", real_file.display())));
            }
        }
        Ok(file)
    }
}

/// Decodes standard or URL-safe base64, with or without `=` padding.
pub(super) fn decode_base64(s: &str) -> Option<Vec<u8>> {
    let s = s.trim_end_matches('=');
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for c in s.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    // A single leftover character (6 bits) cannot encode a byte.
    (bits < 6).then_some(out)
}
