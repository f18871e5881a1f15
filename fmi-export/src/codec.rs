//! Plain-data encoding of FMU states: tagged, versioned, length-prefixed and checksummed, so that
//! a state written by one process is read by another and anything else is refused.

use std::fmt;

const MAGIC: &[u8; 8] = b"SFMU2ST\0";
const FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecodeError(pub String);

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

#[derive(Default)]
pub struct Encoder {
    buf: Vec<u8>,
}

impl Encoder {
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    pub fn i32(&mut self, v: i32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn bytes(&mut self, v: &[u8]) {
        self.u64(v.len() as u64);
        self.buf.extend_from_slice(v);
    }
}

pub struct Decoder<'a> {
    rest: &'a [u8],
}

impl<'a> Decoder<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        if self.rest.len() < n {
            return Err(DecodeError("state data is truncated".into()));
        }
        let (head, tail) = self.rest.split_at(n);
        self.rest = tail;
        Ok(head)
    }
    pub fn f64(&mut self) -> Result<f64, DecodeError> {
        Ok(f64::from_bits(self.u64()?))
    }
    pub fn u64(&mut self) -> Result<u64, DecodeError> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    pub fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.take(1)?[0])
    }
    pub fn i32(&mut self) -> Result<i32, DecodeError> {
        Ok(i32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    pub fn bytes(&mut self) -> Result<&'a [u8], DecodeError> {
        let n = self.u64()?;
        let n = usize::try_from(n).map_err(|_| DecodeError("length out of range".into()))?;
        self.take(n)
    }
    pub fn finite(&mut self) -> Result<f64, DecodeError> {
        let v = self.f64()?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(DecodeError("non-finite value in state".into()))
        }
    }
    pub fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }
}

/// FNV-1a, 64 bit: enough to catch corruption; this is not a security boundary.
pub fn fnv1a(data: &[u8], seed: u64) -> u64 {
    let mut h = seed;
    for b in data {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// Frame a payload: magic, version, owner GUID, payload, checksum.
pub fn frame(guid: &str, payload: Encoder) -> Vec<u8> {
    let mut e = Encoder::default();
    e.buf.extend_from_slice(MAGIC);
    e.buf.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    e.bytes(guid.as_bytes());
    e.bytes(&payload.buf);
    let sum = fnv1a(&e.buf, FNV_OFFSET);
    e.u64(sum);
    e.buf
}

/// Check a frame and return its payload decoder.
pub fn unframe<'a>(guid: &str, data: &'a [u8]) -> Result<Decoder<'a>, DecodeError> {
    if data.len() < MAGIC.len() + 4 + 8 || &data[..MAGIC.len()] != MAGIC {
        return Err(DecodeError(
            "not a serialized state of this FMU family (bad tag)".into(),
        ));
    }
    let (body, sum) = data.split_at(data.len() - 8);
    if u64::from_le_bytes(sum.try_into().expect("8 bytes")) != fnv1a(body, FNV_OFFSET) {
        return Err(DecodeError(
            "state checksum mismatch (corrupted or truncated data)".into(),
        ));
    }
    let version = u32::from_le_bytes(data[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(DecodeError(format!(
            "state format version {version}, this FMU reads version {FORMAT_VERSION}"
        )));
    }
    let mut d = Decoder { rest: &body[12..] };
    let owner = d.bytes()?;
    if owner != guid.as_bytes() {
        return Err(DecodeError(format!(
            "state belongs to another FMU (GUID {}, expected {guid})",
            String::from_utf8_lossy(owner)
        )));
    }
    let payload = d.bytes()?;
    if !d.is_empty() {
        return Err(DecodeError("state has trailing bytes".into()));
    }
    Ok(Decoder { rest: payload })
}

impl Encoder {
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }
}
