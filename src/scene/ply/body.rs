//! Reading values from a PLY body: whitespace-separated tokens (ASCII) or packed binary of
//! either byte order, with the position (line or byte offset) that messages name.

use super::header::{Encoding, Scalar};

/// A cursor over a PLY body.
pub(super) struct Body<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
    encoding: Encoding,
}

/// Why a value could not be read: the file ended, or (ASCII) a token is not a number.
pub(super) enum ReadError {
    End,
    NotANumber(String),
}

impl<'a> Body<'a> {
    /// A cursor at byte `pos` (line `line`) of `bytes`.
    pub(super) fn new(bytes: &'a [u8], pos: usize, line: usize, encoding: Encoding) -> Self {
        Body {
            bytes,
            pos,
            line,
            encoding,
        }
    }

    /// Bytes not read yet.
    pub(super) fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    /// Whether the body is ASCII.
    pub(super) fn is_ascii(&self) -> bool {
        self.encoding == Encoding::Ascii
    }

    /// The 1-based line (ASCII; 0 for binary) and the byte offset `prefix` messages start
    /// with (binary): where the cursor stands.
    pub(super) fn here(&self) -> (usize, String) {
        let (line, pos) = self.mark();
        (line, self.offset_prefix(pos))
    }

    /// Moves an ASCII cursor past whitespace, so that [`Body::mark`] gives the line of the
    /// next token.
    pub(super) fn skip_space(&mut self) {
        if self.encoding != Encoding::Ascii {
            return;
        }
        while let Some(&b) = self.bytes.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
    }

    /// The cursor's line (ASCII; 0 for binary) and byte offset, for a message about the item
    /// that starts here.
    pub(super) fn mark(&self) -> (usize, usize) {
        match self.encoding {
            Encoding::Ascii => (self.line, self.pos),
            _ => (0, self.pos),
        }
    }

    /// What a message about the item at byte offset `pos` starts with: the offset, for a
    /// binary body (an ASCII one names the line instead).
    pub(super) fn offset_prefix(&self, pos: usize) -> String {
        match self.encoding {
            Encoding::Ascii => String::new(),
            _ => format!("byte offset {pos}: "),
        }
    }

    fn token(&mut self) -> Option<&'a [u8]> {
        let bytes = self.bytes;
        self.skip_space();
        let start = self.pos;
        while bytes
            .get(self.pos)
            .is_some_and(|b| !b.is_ascii_whitespace())
        {
            self.pos += 1;
        }
        (self.pos > start).then(|| &bytes[start..self.pos])
    }

    /// The next value, of type `ty`, as an `f64` (exact for every integer type).
    pub(super) fn value(&mut self, ty: Scalar) -> Result<f64, ReadError> {
        if self.encoding == Encoding::Ascii {
            let token = self.token().ok_or(ReadError::End)?;
            let text = std::str::from_utf8(token).unwrap_or("");
            let parsed = if matches!(ty, Scalar::F32 | Scalar::F64) {
                text.parse::<f64>().ok()
            } else {
                text.parse::<i64>().ok().map(|v| v as f64)
            };
            return parsed
                .ok_or_else(|| ReadError::NotANumber(String::from_utf8_lossy(token).into_owned()));
        }
        let size = ty.size();
        let raw = self
            .bytes
            .get(self.pos..self.pos + size)
            .ok_or(ReadError::End)?;
        self.pos += size;
        let mut buf = [0u8; 8];
        buf[..size].copy_from_slice(raw);
        if self.encoding == Encoding::BigEndian {
            buf[..size].reverse();
        }
        let [b0, b1, b2, b3, ..] = buf;
        Ok(match ty {
            Scalar::I8 => b0 as i8 as f64,
            Scalar::U8 => b0 as f64,
            Scalar::I16 => i16::from_le_bytes([b0, b1]) as f64,
            Scalar::U16 => u16::from_le_bytes([b0, b1]) as f64,
            Scalar::I32 => i32::from_le_bytes([b0, b1, b2, b3]) as f64,
            Scalar::U32 => u32::from_le_bytes([b0, b1, b2, b3]) as f64,
            Scalar::F32 => f32::from_le_bytes([b0, b1, b2, b3]) as f64,
            Scalar::F64 => f64::from_le_bytes(buf),
        })
    }

    /// Skips `n` values of type `ty` (a list's items nobody reads).
    pub(super) fn skip(&mut self, ty: Scalar, n: u64) -> Result<(), ReadError> {
        if self.encoding == Encoding::Ascii {
            for _ in 0..n {
                self.token().ok_or(ReadError::End)?;
            }
            return Ok(());
        }
        let size = (ty.size() as u64).saturating_mul(n);
        if size > self.remaining() as u64 {
            self.pos = self.bytes.len();
            return Err(ReadError::End);
        }
        self.pos += size as usize;
        Ok(())
    }

    /// Skips `n` items of `size` bytes each at once (binary elements without lists).
    pub(super) fn skip_bytes(&mut self, size: u64) -> Result<(), ReadError> {
        if size > self.remaining() as u64 {
            return Err(ReadError::End);
        }
        self.pos += size as usize;
        Ok(())
    }
}
