//! A short inline string for joint, link and frame names, so that models stay `Copy`-free of the
//! heap and usable without `std`.

use core::fmt;

/// A UTF-8 name of at most [`Name::CAPACITY`] bytes, stored inline. Longer names are cut at a
/// character boundary (names are for display and lookup by the caller, never for math).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Name {
    len: u8,
    buf: [u8; Name::CAPACITY],
}

impl Name {
    /// Maximum length in bytes.
    pub const CAPACITY: usize = 63;

    /// An empty name.
    pub const EMPTY: Name = Name { len: 0, buf: [0; Name::CAPACITY] };

    /// Copies `s`, cut to at most [`Name::CAPACITY`] bytes at a character boundary.
    pub fn new(s: &str) -> Name {
        let mut end = s.len().min(Self::CAPACITY);
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        let mut buf = [0; Self::CAPACITY];
        buf[..end].copy_from_slice(&s.as_bytes()[..end]);
        Name { len: end as u8, buf }
    }

    /// The name as a string slice.
    pub fn as_str(&self) -> &str {
        // The buffer only ever holds a prefix of valid UTF-8 cut at a char boundary.
        core::str::from_utf8(&self.buf[..self.len as usize]).unwrap_or("")
    }

    /// This name followed by `suffix` (cut to capacity).
    pub fn with_suffix(&self, suffix: &str) -> Name {
        let mut n = *self;
        for &b in suffix.as_bytes() {
            if (n.len as usize) < Self::CAPACITY {
                n.buf[n.len as usize] = b;
                n.len += 1;
            }
        }
        // Keep the buffer valid UTF-8 if the suffix was cut inside a character.
        let mut end = n.len as usize;
        while core::str::from_utf8(&n.buf[..end]).is_err() {
            end -= 1;
        }
        n.len = end as u8;
        n
    }

    /// Writes `prefix` followed by the decimal `index` (e.g. "joint3") without allocating.
    pub fn indexed(prefix: &str, index: usize) -> Name {
        let mut digits = [0u8; 20];
        let mut k = digits.len();
        let mut i = index;
        loop {
            k -= 1;
            digits[k] = b'0' + (i % 10) as u8;
            i /= 10;
            if i == 0 {
                break;
            }
        }
        let mut n = Name::new(prefix);
        for &d in &digits[k..] {
            if (n.len as usize) < Self::CAPACITY {
                n.buf[n.len as usize] = d;
                n.len += 1;
            }
        }
        n
    }
}

impl Default for Name {
    fn default() -> Self {
        Name::EMPTY
    }
}

impl fmt::Debug for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl From<&str> for Name {
    fn from(s: &str) -> Self {
        Name::new(s)
    }
}
