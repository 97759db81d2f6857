//! A minimal little-endian binary codec for shard files (statistics that must survive a
//! round trip bit for bit).

use crate::UqError;

/// Appends little-endian words: to `buf`, or, for a streaming writer
/// ([`Writer::streaming`]), to a sink that gets the bytes a megabyte at a time, so that a
/// large encoding never sits whole in memory.
#[derive(Default)]
pub struct Writer<'a> {
    /// The bytes written so far (for a streaming writer: not yet handed to the sink).
    pub buf: Vec<u8>,
    sink: Option<Sink<'a>>,
    error: Option<std::io::Error>,
}

/// Where a streaming [`Writer`] hands its bytes.
type Sink<'a> = Box<dyn FnMut(&[u8]) -> std::io::Result<()> + 'a>;

/// Bytes a streaming [`Writer`] gathers before handing them to its sink.
const STREAM_CHUNK: usize = 1 << 20;

impl<'a> Writer<'a> {
    /// A writer handing its bytes to `sink` as it goes; [`Writer::finish`] hands the rest and
    /// says whether every call succeeded (after a failure, the sink is not called again).
    pub fn streaming(sink: impl FnMut(&[u8]) -> std::io::Result<()> + 'a) -> Self {
        Writer { buf: Vec::with_capacity(STREAM_CHUNK + 64), sink: Some(Box::new(sink)), error: None }
    }

    #[inline]
    fn spill(&mut self) {
        if self.buf.len() >= STREAM_CHUNK {
            self.hand_over();
        }
    }

    fn hand_over(&mut self) {
        if let Some(sink) = self.sink.as_mut() {
            if self.error.is_none()
                && let Err(e) = sink(&self.buf)
            {
                self.error = Some(e);
            }
            self.buf.clear();
        }
    }

    /// Hands the remaining bytes to the sink; the first error of the sink, if any.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.hand_over();
        self.error.take().map_or(Ok(()), Err)
    }

    /// A `u64`.
    pub fn u64(&mut self, x: u64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
        self.spill();
    }
    /// An `f64`, bit for bit.
    pub fn f64(&mut self, x: f64) {
        self.u64(x.to_bits());
    }
    /// An `f32`, bit for bit.
    pub fn f32(&mut self, x: f32) {
        self.buf.extend_from_slice(&x.to_bits().to_le_bytes());
        self.spill();
    }
    /// Raw bytes.
    pub fn bytes(&mut self, b: &[u8]) {
        self.buf.extend_from_slice(b);
        self.spill();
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

#[cfg(test)]
mod streaming_tests {
    use super::*;

    /// A streaming writer hands its sink exactly the bytes a buffered one keeps, over several
    /// chunks; a failing sink is reported by `finish` and not called again.
    #[test]
    fn streaming_equals_buffered_and_reports_the_sink_error() {
        let fill = |w: &mut Writer| {
            for i in 0..300_000u64 {
                w.u64(i * 7);
                w.f32(i as f32);
            }
            w.bytes(b"end");
        };
        let mut buffered = Writer::default();
        fill(&mut buffered);
        let mut got = Vec::new();
        let mut calls = 0;
        {
            let mut w = Writer::streaming(|b: &[u8]| {
                calls += 1;
                got.extend_from_slice(b);
                Ok(())
            });
            fill(&mut w);
            w.finish().unwrap();
        }
        assert!(calls >= 3, "{calls}");
        assert!(got == buffered.buf);
        let mut failing_calls = 0;
        let mut w = Writer::streaming(|_: &[u8]| {
            failing_calls += 1;
            Err(std::io::Error::other("disk full"))
        });
        fill(&mut w);
        assert_eq!(w.finish().unwrap_err().to_string(), "disk full");
        assert_eq!(failing_calls, 1);
    }
}
