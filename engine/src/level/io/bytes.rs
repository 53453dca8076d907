//! Little-endian writing and bounds-checked reading of a level's sections. A reader never
//! panics and never allocates from an unchecked count: every failure is a [`LoadError`] naming
//! the section and the offset.

use glam::{DVec3, Vec3};

use super::LoadError;
use crate::geom::Aabb;

/// A section being written.
#[derive(Default)]
pub(crate) struct Writer {
    pub buf: Vec<u8>,
}

impl Writer {
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    pub fn u16(&mut self, v: u16) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn vec3f(&mut self, v: Vec3) {
        for c in v.to_array() {
            self.buf.extend_from_slice(&c.to_le_bytes());
        }
    }
    pub fn vec3(&mut self, v: DVec3) {
        self.f64(v.x);
        self.f64(v.y);
        self.f64(v.z);
    }
    pub fn aabb(&mut self, b: &Aabb) {
        self.vec3(b.min);
        self.vec3(b.max);
    }
    /// A string: `u16` length, then UTF-8 (longer strings are cut at 65,535 bytes).
    pub fn str(&mut self, s: &str) {
        let b = s.as_bytes();
        let n = b.len().min(u16::MAX as usize);
        self.u16(n as u16);
        self.buf.extend_from_slice(&b[..n]);
    }
    pub fn bytes(&mut self, b: &[u8]) {
        self.buf.extend_from_slice(b);
    }
    /// Take the section written so far, leaving the writer empty for the next.
    pub fn take(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.buf)
    }
}

/// A section being read.
pub(crate) struct Reader<'a> {
    pub data: &'a [u8],
    pub pos: usize,
    /// The section's offset in the file (for messages).
    pub base: usize,
    pub section: &'static str,
}

impl<'a> Reader<'a> {
    pub fn new(data: &'a [u8], base: usize, section: &'static str) -> Self {
        Self { data, pos: 0, base, section }
    }

    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    pub fn take(&mut self, n: usize) -> Result<&'a [u8], LoadError> {
        if self.remaining() < n {
            return Err(LoadError::Truncated {
                section: self.section.to_string(),
                offset: self.base + self.pos,
                need: n,
                have: self.remaining(),
            });
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], LoadError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
    pub fn u8(&mut self) -> Result<u8, LoadError> {
        Ok(self.take(1)?[0])
    }
    pub fn u16(&mut self) -> Result<u16, LoadError> {
        Ok(u16::from_le_bytes(self.array()?))
    }
    pub fn u32(&mut self) -> Result<u32, LoadError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    pub fn u64(&mut self) -> Result<u64, LoadError> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    /// A finite f64.
    pub fn f64(&mut self) -> Result<f64, LoadError> {
        let v = f64::from_le_bytes(self.array()?);
        self.finite(v)
    }
    /// A finite f32.
    pub fn f32(&mut self) -> Result<f32, LoadError> {
        let v = f32::from_le_bytes(self.array()?);
        self.finite(v)
    }
    /// `v` if it is finite, else the error naming the section.
    fn finite<T: Copy + Into<f64>>(&self, v: T) -> Result<T, LoadError> {
        if !v.into().is_finite() {
            return Err(LoadError::BadValue {
                what: "value in section",
                index: self.pos,
                reason: format!("{} is not finite", self.section),
            });
        }
        Ok(v)
    }
    pub fn vec3(&mut self) -> Result<DVec3, LoadError> {
        Ok(DVec3::new(self.f64()?, self.f64()?, self.f64()?))
    }
    pub fn vec3f(&mut self) -> Result<Vec3, LoadError> {
        Ok(Vec3::new(self.f32()?, self.f32()?, self.f32()?))
    }
    /// A box: six f64, infinities allowed (empty boxes store them), NaN refused.
    pub fn aabb(&mut self) -> Result<Aabb, LoadError> {
        let mut v = [0.0f64; 6];
        for x in &mut v {
            *x = f64::from_le_bytes(self.array()?);
            if x.is_nan() {
                return Err(LoadError::BadValue {
                    what: "bounds in section",
                    index: self.pos,
                    reason: self.section.to_string(),
                });
            }
        }
        Ok(Aabb::new(DVec3::new(v[0], v[1], v[2]), DVec3::new(v[3], v[4], v[5])))
    }
    pub fn str(&mut self) -> Result<String, LoadError> {
        let n = self.u16()? as usize;
        let b = self.take(n)?;
        String::from_utf8(b.to_vec()).map_err(|_| LoadError::BadValue {
            what: "string in section",
            index: self.pos,
            reason: format!("{} holds invalid UTF-8", self.section),
        })
    }
    /// A record count, checked against the bytes left (`record` bytes at least per record), so
    /// a corrupted count cannot allocate wildly.
    pub fn count(&mut self, record: usize) -> Result<usize, LoadError> {
        let n = self.u32()? as usize;
        let left = self.remaining();
        if n.saturating_mul(record) > left {
            return Err(LoadError::BadCount {
                section: self.section.to_string(),
                count: n as u64,
                length: left as u64,
            });
        }
        Ok(n)
    }
}
