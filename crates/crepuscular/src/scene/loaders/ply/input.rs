//! The data of a PLY file as a byte stream (inflated as it is read for a `.ply.gz`), with its
//! offset, for the locations in errors, and a cap on how many bytes may be read.

use std::io::BufRead;

/// An error from a reader: message and location.
pub(super) type Fail = (String, String);

/// "byte N", in the decompressed data for `.ply.gz`.
pub(super) fn location_at(pos: u64, gzipped: bool) -> String {
    if gzipped {
        format!("byte {pos} of the decompressed data")
    } else {
        format!("byte {pos}")
    }
}

/// How [`Input::read_line`] stopped.
pub(super) enum LineEnd {
    Newline,
    Eof,
    TooLong,
}

/// The data as a byte stream, with its offset (for locations), the decompression's errors and
/// a cap on how much may be read.
pub(super) struct Input<R> {
    reader: R,
    /// Bytes consumed so far.
    pub(super) pos: u64,
    pub(super) gzipped: bool,
    /// The total size, when known (uncompressed data in memory).
    pub(super) total: Option<u64>,
    /// The most bytes that may be consumed, and why (for the error).
    pub(super) limit: Option<(u64, String)>,
}

impl<R: BufRead> Input<R> {
    pub(super) fn new(reader: R, gzipped: bool, total: Option<u64>) -> Self {
        Input { reader, pos: 0, gzipped, total, limit: None }
    }

    /// The buffered bytes (refilled if empty; empty at the end of the data), cut at the limit.
    pub(super) fn fill(&mut self) -> std::result::Result<&[u8], Fail> {
        let (pos, gzipped) = (self.pos, self.gzipped);
        let buf = match self.reader.fill_buf() {
            Ok(buf) => buf,
            Err(e) if gzipped => return Err((format!("cannot decompress gzip data: {e}"), location_at(pos, gzipped))),
            Err(e) => return Err((format!("cannot read the data: {e}"), location_at(pos, gzipped))),
        };
        match &self.limit {
            Some((limit, why)) if !buf.is_empty() && pos >= *limit => Err((
                format!("the decompressed data is larger than the cap of {limit} bytes ({why})"),
                location_at(pos, gzipped),
            )),
            Some((limit, _)) => {
                let room = usize::try_from(limit.saturating_sub(pos)).unwrap_or(usize::MAX);
                Ok(buf.get(..buf.len().min(room)).unwrap_or_default())
            }
            None => Ok(buf),
        }
    }

    pub(super) fn consume(&mut self, n: usize) {
        self.reader.consume(n);
        self.pos += n as u64;
    }

    /// The next byte, not consumed; `None` at the end.
    pub(super) fn peek(&mut self) -> std::result::Result<Option<u8>, Fail> {
        Ok(self.fill()?.first().copied())
    }

    /// Fills `out` as far as the data goes; returns how many bytes were read.
    pub(super) fn read_up_to(&mut self, out: &mut [u8]) -> std::result::Result<usize, Fail> {
        let mut done = 0;
        while done < out.len() {
            let buf = self.fill()?;
            if buf.is_empty() {
                break;
            }
            let n = buf.len().min(out.len() - done);
            out[done..done + n].copy_from_slice(&buf[..n]);
            self.consume(n);
            done += n;
        }
        Ok(done)
    }

    /// Skips `n` bytes; returns how many there were.
    pub(super) fn skip(&mut self, mut n: u64) -> std::result::Result<u64, Fail> {
        let wanted = n;
        while n > 0 {
            let available = self.fill()?.len();
            if available == 0 {
                break;
            }
            let k = usize::try_from(n).unwrap_or(usize::MAX).min(available);
            self.consume(k);
            n -= k as u64;
        }
        Ok(wanted - n)
    }

    /// Appends the bytes up to the next `\n` (consumed, not appended) to `out`, reading at most
    /// `max` bytes.
    pub(super) fn read_line(&mut self, out: &mut Vec<u8>, max: usize) -> std::result::Result<LineEnd, Fail> {
        loop {
            let buf = self.fill()?;
            if buf.is_empty() {
                return Ok(LineEnd::Eof);
            }
            let (n, newline) = match buf.iter().position(|&b| b == b'\n') {
                Some(i) => (i, true),
                None => (buf.len(), false),
            };
            if out.len() + n + usize::from(newline) > max {
                return Ok(LineEnd::TooLong);
            }
            out.extend_from_slice(&buf[..n]);
            self.consume(n + usize::from(newline));
            if newline {
                return Ok(LineEnd::Newline);
            }
        }
    }
}
