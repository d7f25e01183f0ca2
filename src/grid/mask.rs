//! Bit masks of a node's slots (OpenVDB's `NodeMask`): bit `n` is bit `n & 63` of word
//! `n >> 6`, which on disk is bit `n & 7` of byte `n >> 3`.

/// A mask of `64 · W` bits.
#[derive(Clone, PartialEq, Eq)]
pub struct BitMask<const W: usize> {
    words: [u64; W],
}

impl<const W: usize> std::fmt::Debug for BitMask<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "BitMask<{}>({} on)", W * 64, self.count_ones())
    }
}

impl<const W: usize> Default for BitMask<W> {
    fn default() -> Self {
        Self { words: [0; W] }
    }
}

impl<const W: usize> BitMask<W> {
    /// Bytes on disk.
    pub const BYTES: usize = W * 8;

    /// All bits off.
    pub fn new() -> Self {
        Self::default()
    }

    /// All bits on.
    pub fn all_on() -> Self {
        Self {
            words: [u64::MAX; W],
        }
    }

    /// Bit `i`.
    #[inline]
    pub fn get(&self, i: usize) -> bool {
        self.words[i >> 6] >> (i & 63) & 1 == 1
    }

    /// Sets bit `i` to `on`.
    #[inline]
    pub fn set(&mut self, i: usize, on: bool) {
        let bit = 1u64 << (i & 63);
        if on {
            self.words[i >> 6] |= bit;
        } else {
            self.words[i >> 6] &= !bit;
        }
    }

    /// Number of bits on.
    pub fn count_ones(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// True when no bit is on.
    pub fn is_off(&self) -> bool {
        self.words.iter().all(|w| *w == 0)
    }

    /// True when every bit is on.
    pub fn is_on(&self) -> bool {
        self.words.iter().all(|w| *w == u64::MAX)
    }

    /// The indices of the bits that are on, ascending.
    pub fn iter_ones(&self) -> impl Iterator<Item = usize> + '_ {
        self.words.iter().enumerate().flat_map(|(wi, &w)| {
            let mut w = w;
            std::iter::from_fn(move || {
                if w == 0 {
                    return None;
                }
                let b = w.trailing_zeros() as usize;
                w &= w - 1;
                Some(wi * 64 + b)
            })
        })
    }

    /// The mask of `words`, lowest bits first.
    pub fn from_words(words: [u64; W]) -> Self {
        Self { words }
    }

    /// The words, lowest bits first.
    pub fn words(&self) -> &[u64; W] {
        &self.words
    }

    /// Appends the mask's on-disk bytes (little-endian words).
    pub fn write_to(&self, out: &mut Vec<u8>) {
        for w in &self.words {
            out.extend_from_slice(&w.to_le_bytes());
        }
    }

    /// The mask from its on-disk bytes; `bytes` must be [`Self::BYTES`] long.
    pub fn from_bytes(bytes: &[u8]) -> Self {
        let mut words = [0u64; W];
        for (w, chunk) in words.iter_mut().zip(bytes.chunks_exact(8)) {
            let mut b = [0u8; 8];
            b.copy_from_slice(chunk);
            *w = u64::from_le_bytes(b);
        }
        Self { words }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_get_count_iterate_and_bytes() {
        let mut m = BitMask::<8>::new();
        for i in [0, 3, 63, 64, 83, 84, 511] {
            m.set(i, true);
        }
        assert_eq!(m.count_ones(), 7);
        assert_eq!(
            m.iter_ones().collect::<Vec<_>>(),
            vec![0, 3, 63, 64, 83, 84, 511]
        );
        m.set(3, false);
        assert!(!m.get(3) && m.get(83));
        let mut bytes = Vec::new();
        m.write_to(&mut bytes);
        assert_eq!(bytes.len(), 64);
        // Slot 83 is bit 3 of byte 10 (the format reference's worked example).
        assert_eq!(bytes[10] & 0x18, 0x18);
        assert_eq!(BitMask::<8>::from_bytes(&bytes), m);
        assert!(BitMask::<8>::all_on().is_on() && BitMask::<8>::new().is_off());
    }
}
