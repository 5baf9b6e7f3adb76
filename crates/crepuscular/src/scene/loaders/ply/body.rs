//! The rows after a PLY header, read value by value: ASCII (one row per line, values separated
//! by blanks) or binary (scalars back to back, little- or big-endian).

use std::borrow::Cow;
use std::io::BufRead;

use super::input::{location_at, Fail, Input};
use super::Scalar;

/// The longest ASCII value (a number), in bytes.
const MAX_TOKEN_BYTES: usize = 256;

/// A value read from the data: every PLY scalar fits an `f64` exactly.
#[derive(Clone, Copy, Debug)]
pub(super) struct Value(f64);

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // f64's Display prints integral values without a fractional part (`4`, `-1`).
        write!(f, "{}", self.0)
    }
}

impl Value {
    pub(super) fn as_f32(self) -> f32 {
        self.0 as f32
    }

    /// A non-negative integer (list length or vertex index) below 2^32, if it is one.
    pub(super) fn as_count(self) -> Option<usize> {
        let v = self.0;
        (v >= 0.0 && v.fract() == 0.0 && v <= f64::from(u32::MAX)).then_some(v as usize)
    }
}

/// Row-by-row access to the data, ASCII or binary.
pub(super) trait Reader {
    /// Starts a row (ASCII: finds its line).
    fn begin_row(&mut self) -> std::result::Result<(), Fail>;
    /// Reads one scalar of type `t`.
    fn scalar(&mut self, t: Scalar) -> std::result::Result<Value, Fail>;
    /// Skips `n` scalars of type `t`.
    fn skip(&mut self, t: Scalar, n: usize) -> std::result::Result<(), Fail>;
    /// Ends a row (ASCII: checks nothing is left on the line).
    fn end_row(&mut self) -> std::result::Result<(), Fail>;
    /// Where the next read happens, for error messages.
    fn location(&self) -> String {
        self.location_at(self.mark())
    }
    /// Where the next read happens, as a number (a line or a byte offset): cheap to take.
    fn mark(&self) -> u64;
    /// A mark, described for an error message.
    fn location_at(&self, mark: u64) -> String;
    /// The bytes left, when known.
    fn remaining(&self) -> Option<u64>;
}

/// ASCII data: one row per line, values separated by blanks.
pub(super) struct AsciiReader<'a, R> {
    pub(super) input: &'a mut Input<R>,
    /// The line of the next byte (1-based, counting the header).
    pub(super) line: usize,
    /// The last value read by `token` (reused, so reading a value allocates nothing).
    pub(super) token: Vec<u8>,
}

impl<R: BufRead> AsciiReader<'_, R> {
    /// Skips blanks other than `\n`; returns the next byte (not consumed), `None` at the end.
    fn skip_blanks(&mut self) -> std::result::Result<Option<u8>, Fail> {
        loop {
            let buf = self.input.fill()?;
            let n = buf.iter().position(|&b| !b.is_ascii_whitespace() || b == b'\n');
            match n {
                Some(n) => {
                    let next = buf.get(n).copied();
                    self.input.consume(n);
                    return Ok(next);
                }
                None if buf.is_empty() => return Ok(None),
                None => {
                    let n = buf.len();
                    self.input.consume(n);
                }
            }
        }
    }

    /// Reads the next value of the current line into `self.token`; `false` at the end of the
    /// line (the newline is not consumed).
    fn token(&mut self) -> std::result::Result<bool, Fail> {
        match self.skip_blanks()? {
            None | Some(b'\n') => return Ok(false),
            Some(_) => {}
        }
        self.token.clear();
        loop {
            let buf = self.input.fill()?;
            let n = buf.iter().position(|b| b.is_ascii_whitespace()).unwrap_or(buf.len());
            if self.token.len() + n > MAX_TOKEN_BYTES {
                return Err((format!("value longer than {MAX_TOKEN_BYTES} bytes"), self.location()));
            }
            self.token.extend_from_slice(&buf[..n]);
            let ended = n < buf.len() || buf.is_empty();
            self.input.consume(n);
            if ended {
                return Ok(true);
            }
        }
    }

    /// The last token, as text for parsing and messages.
    fn word(&self) -> Cow<'_, str> {
        String::from_utf8_lossy(&self.token)
    }
}

impl<R: BufRead> Reader for AsciiReader<'_, R> {
    fn begin_row(&mut self) -> std::result::Result<(), Fail> {
        // Blank lines between rows are tolerated.
        loop {
            match self.skip_blanks()? {
                None => return Err(("data ends early (missing row)".into(), self.location())),
                Some(b'\n') => {
                    self.input.consume(1);
                    self.line += 1;
                }
                Some(_) => return Ok(()),
            }
        }
    }

    fn scalar(&mut self, t: Scalar) -> std::result::Result<Value, Fail> {
        let line = self.line;
        let at = move || format!("line {line}");
        if !self.token()? {
            return Err(("row ends early (missing value)".to_string(), at()));
        }
        let word = self.word();
        let bad = || (format!("bad {} value `{word}`", t.name()), at());
        match t.int_range() {
            Some((lo, hi)) => {
                let v: i64 = word.parse().map_err(|_| bad())?;
                if v < lo || v > hi {
                    return Err((format!("value {v} out of range for {}", t.name()), at()));
                }
                Ok(Value(v as f64))
            }
            // Parse `float` as f32 directly: going through f64 could round twice.
            None if t == Scalar::F32 => word.parse::<f32>().map(|v| Value(v.into())).map_err(|_| bad()),
            None => word.parse::<f64>().map(Value).map_err(|_| bad()),
        }
    }

    fn skip(&mut self, t: Scalar, n: usize) -> std::result::Result<(), Fail> {
        for _ in 0..n {
            self.scalar(t)?;
        }
        Ok(())
    }

    fn end_row(&mut self) -> std::result::Result<(), Fail> {
        if self.token()? {
            Err((format!("unexpected extra value `{}` at the end of the row", self.word()), self.location()))
        } else {
            if self.input.peek()? == Some(b'\n') {
                self.input.consume(1);
                self.line += 1;
            }
            Ok(())
        }
    }

    fn mark(&self) -> u64 {
        self.line as u64
    }

    fn location_at(&self, mark: u64) -> String {
        format!("line {mark}")
    }

    fn remaining(&self) -> Option<u64> {
        self.input.total.map(|t| t.saturating_sub(self.input.pos))
    }
}

/// Binary data: scalars back to back, little- or big-endian.
pub(super) struct BinaryReader<'a, R> {
    pub(super) input: &'a mut Input<R>,
    pub(super) big_endian: bool,
}

impl<R: BufRead> BinaryReader<'_, R> {
    fn data_ends_early(needed: u64, got: u64) -> String {
        format!("data ends early (needs {needed} more bytes, {got} left)")
    }
}

impl<R: BufRead> Reader for BinaryReader<'_, R> {
    fn begin_row(&mut self) -> std::result::Result<(), Fail> {
        Ok(())
    }

    fn scalar(&mut self, t: Scalar) -> std::result::Result<Value, Fail> {
        let big = self.big_endian;
        let mark = self.mark();
        let mut b = [0u8; 8];
        let n = t.size();
        let got = self.input.read_up_to(&mut b[..n])?;
        if got < n {
            return Err((Self::data_ends_early(n as u64, got as u64), self.location_at(mark)));
        }
        macro_rules! read {
            ($ty:ty) => {{
                let mut raw = [0u8; std::mem::size_of::<$ty>()];
                raw.copy_from_slice(&b[..std::mem::size_of::<$ty>()]);
                if big {
                    <$ty>::from_be_bytes(raw)
                } else {
                    <$ty>::from_le_bytes(raw)
                }
            }};
        }
        Ok(Value(match t {
            Scalar::I8 => read!(i8).into(),
            Scalar::U8 => read!(u8).into(),
            Scalar::I16 => read!(i16).into(),
            Scalar::U16 => read!(u16).into(),
            Scalar::I32 => read!(i32).into(),
            Scalar::U32 => read!(u32).into(),
            Scalar::F32 => read!(f32).into(),
            Scalar::F64 => read!(f64),
        }))
    }

    fn skip(&mut self, t: Scalar, n: usize) -> std::result::Result<(), Fail> {
        let mark = self.mark();
        let bytes = (t.size() as u64).saturating_mul(n as u64);
        let got = self.input.skip(bytes)?;
        if got < bytes {
            return Err((Self::data_ends_early(bytes, got), self.location_at(mark)));
        }
        Ok(())
    }

    fn end_row(&mut self) -> std::result::Result<(), Fail> {
        Ok(())
    }

    fn mark(&self) -> u64 {
        self.input.pos
    }

    fn location_at(&self, mark: u64) -> String {
        location_at(mark, self.input.gzipped)
    }

    fn remaining(&self) -> Option<u64> {
        self.input.total.map(|t| t.saturating_sub(self.input.pos))
    }
}
