//! Little-endian byte helpers for [`Model::serialize`](crate::Model::serialize) /
//! [`Model::deserialize`](crate::Model::deserialize) (also used for the layer's own header).

use crate::model::ModelError;

/// Appends little-endian values to a `Vec<u8>`.
#[derive(Debug, Default, Clone)]
pub struct Writer {
    pub buf: Vec<u8>,
}

impl Writer {
    pub fn new() -> Writer {
        Writer::default()
    }
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.buf.push(v);
        self
    }
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn u64(&mut self, v: u64) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn bool(&mut self, v: bool) -> &mut Self {
        self.u8(u8::from(v))
    }
    pub fn f64s(&mut self, v: &[f64]) -> &mut Self {
        for x in v {
            self.f64(*x);
        }
        self
    }
    /// A length-prefixed (u64) byte string.
    pub fn bytes(&mut self, v: &[u8]) -> &mut Self {
        self.u64(v.len() as u64);
        self.buf.extend_from_slice(v);
        self
    }
    pub fn str(&mut self, v: &str) -> &mut Self {
        self.bytes(v.as_bytes())
    }
    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
}

/// Reads what a [`Writer`] wrote; every read checks the remaining length and returns a
/// [`ModelError::Error`] ("truncated ...") instead of panicking.
#[derive(Debug, Clone)]
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    pub fn new(buf: &'a [u8]) -> Reader<'a> {
        Reader { buf, pos: 0 }
    }
    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], ModelError> {
        if self.remaining() < n {
            return Err(ModelError::error(format!(
                "serialized state truncated: need {n} more bytes at offset {}, have {}",
                self.pos,
                self.remaining()
            )));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], ModelError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
    pub fn u8(&mut self) -> Result<u8, ModelError> {
        Ok(self.array::<1>()?[0])
    }
    pub fn u32(&mut self) -> Result<u32, ModelError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    pub fn u64(&mut self) -> Result<u64, ModelError> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    pub fn i32(&mut self) -> Result<i32, ModelError> {
        Ok(i32::from_le_bytes(self.array()?))
    }
    pub fn f64(&mut self) -> Result<f64, ModelError> {
        Ok(f64::from_le_bytes(self.array()?))
    }
    pub fn bool(&mut self) -> Result<bool, ModelError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(ModelError::error(format!(
                "serialized state corrupt: bool byte {b}"
            ))),
        }
    }
    pub fn f64s(&mut self, out: &mut [f64]) -> Result<(), ModelError> {
        for x in out {
            *x = self.f64()?;
        }
        Ok(())
    }
    pub fn bytes(&mut self) -> Result<&'a [u8], ModelError> {
        let n = self.u64()?;
        let n = usize::try_from(n)
            .map_err(|_| ModelError::error("serialized state corrupt: length overflow"))?;
        self.take(n)
    }
    pub fn str(&mut self) -> Result<&'a str, ModelError> {
        std::str::from_utf8(self.bytes()?)
            .map_err(|_| ModelError::error("serialized state corrupt: invalid UTF-8"))
    }
    /// Errors if bytes are left over.
    pub fn finish(&self) -> Result<(), ModelError> {
        if self.remaining() != 0 {
            return Err(ModelError::error(format!(
                "serialized state corrupt: {} unexpected trailing bytes",
                self.remaining()
            )));
        }
        Ok(())
    }
}

/// 64-bit FNV-1a (GUID hash and checksum of the serialized state; not cryptographic).
pub(crate) fn fnv1a(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in data {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}
