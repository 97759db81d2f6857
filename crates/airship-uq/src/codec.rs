//! A minimal little-endian binary codec for shard files (statistics that must survive a
//! round trip bit for bit).

use crate::UqError;

/// Appends little-endian words.
#[derive(Default)]
pub struct Writer {
    /// The bytes written so far.
    pub buf: Vec<u8>,
}

impl Writer {
    /// A `u64`.
    pub fn u64(&mut self, x: u64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    /// An `f64`, bit for bit.
    pub fn f64(&mut self, x: f64) {
        self.u64(x.to_bits());
    }
    /// An `f32`, bit for bit.
    pub fn f32(&mut self, x: f32) {
        self.buf.extend_from_slice(&x.to_bits().to_le_bytes());
    }
    /// Raw bytes.
    pub fn bytes(&mut self, b: &[u8]) {
        self.buf.extend_from_slice(b);
    }
}

/// Reads what [`Writer`] wrote.
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// Reads from `buf`.
    pub fn new(buf: &'a [u8]) -> Self {
        Reader { buf, pos: 0 }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], UqError> {
        if self.pos + n > self.buf.len() {
            return Err(UqError::Corrupt(format!("truncated at byte {} (wanted {n} more)", self.pos)));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    /// A `u64`.
    pub fn u64(&mut self) -> Result<u64, UqError> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }
    /// A length, bounded by what remains (guards against corrupt sizes).
    pub fn len(&mut self, item_bytes: usize) -> Result<usize, UqError> {
        let n = self.u64()? as usize;
        if n.saturating_mul(item_bytes) > self.buf.len() - self.pos {
            return Err(UqError::Corrupt(format!("length {n} at byte {} exceeds the data", self.pos)));
        }
        Ok(n)
    }
    /// An `f64`.
    pub fn f64(&mut self) -> Result<f64, UqError> {
        Ok(f64::from_bits(self.u64()?))
    }
    /// An `f32`.
    pub fn f32(&mut self) -> Result<f32, UqError> {
        Ok(f32::from_bits(u32::from_le_bytes(self.take(4)?.try_into().expect("4 bytes"))))
    }
    /// The next `n` raw bytes.
    pub fn bytes(&mut self, n: usize) -> Result<&'a [u8], UqError> {
        self.take(n)
    }
    /// Expects these bytes.
    pub fn expect(&mut self, magic: &[u8]) -> Result<(), UqError> {
        if self.take(magic.len())? != magic {
            return Err(UqError::Corrupt(format!("bad magic, expected {:?}", String::from_utf8_lossy(magic))));
        }
        Ok(())
    }
    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }
    /// True when everything was read.
    pub fn at_end(&self) -> bool {
        self.pos == self.buf.len()
    }
}
