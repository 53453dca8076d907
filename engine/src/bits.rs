//! A fixed-size bit set over cluster ids.

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct BitSet {
    words: Vec<u64>,
    len: usize,
}

impl BitSet {
    #[must_use]
    pub fn new(len: usize) -> Self {
        Self { words: vec![0; len.div_ceil(64)], len }
    }

    #[must_use]
    pub fn full(len: usize) -> Self {
        let mut s = Self { words: vec![u64::MAX; len.div_ceil(64)], len };
        s.trim();
        s
    }

    fn trim(&mut self) {
        let r = self.len % 64;
        if r != 0 {
            if let Some(w) = self.words.last_mut() {
                *w &= (1u64 << r) - 1;
            }
        }
    }

    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.words.iter().all(|&w| w == 0)
    }

    #[inline]
    #[must_use]
    pub fn contains(&self, i: usize) -> bool {
        self.words[i / 64] >> (i % 64) & 1 != 0
    }

    #[inline]
    pub fn insert(&mut self, i: usize) {
        self.words[i / 64] |= 1 << (i % 64);
    }

    pub fn union_with(&mut self, other: &BitSet) {
        for (a, b) in self.words.iter_mut().zip(&other.words) {
            *a |= b;
        }
    }

    /// `self = a & b`.
    pub fn assign_and(&mut self, a: &BitSet, b: &BitSet) {
        for ((o, x), y) in self.words.iter_mut().zip(&a.words).zip(&b.words) {
            *o = x & y;
        }
    }

    /// `self = a & b & c`.
    pub fn assign_and3(&mut self, a: &BitSet, b: &BitSet, c: &BitSet) {
        for (((o, x), y), z) in self.words.iter_mut().zip(&a.words).zip(&b.words).zip(&c.words) {
            *o = x & y & z;
        }
    }

    /// Whether `self` has a bit that `other` lacks.
    #[must_use]
    pub fn has_outside(&self, other: &BitSet) -> bool {
        self.words.iter().zip(&other.words).any(|(a, b)| a & !b != 0)
    }

    /// Clear bit `i`.
    pub fn remove(&mut self, i: usize) {
        self.words[i / 64] &= !(1u64 << (i % 64));
    }

    /// The bits of `self` that `other` lacks, appended to `out` in increasing order.
    pub fn outside_into(&self, other: &BitSet, out: &mut Vec<u32>) {
        for (wi, (a, b)) in self.words.iter().zip(&other.words).enumerate() {
            let mut w = a & !b;
            while w != 0 {
                out.push((wi * 64) as u32 + w.trailing_zeros());
                w &= w - 1;
            }
        }
    }

    #[must_use]
    pub fn count(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    pub fn iter(&self) -> impl Iterator<Item = usize> + '_ {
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

    /// Little-endian bytes, `len.div_ceil(8)` of them (bit `i` is bit `i % 8` of byte `i / 8`).
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let n = self.len.div_ceil(8);
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            out.push((self.words[i / 8] >> ((i % 8) * 8)) as u8);
        }
        out
    }

    /// Set from bytes laid out as [`BitSet::to_bytes`] writes them.
    pub fn set_from_bytes(&mut self, bytes: &[u8]) {
        for w in &mut self.words {
            *w = 0;
        }
        for (i, &b) in bytes.iter().enumerate().take(self.len.div_ceil(8)) {
            self.words[i / 8] |= u64::from(b) << ((i % 8) * 8);
        }
        self.trim();
    }
}
