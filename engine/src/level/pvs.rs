//! The potentially-visible set as the level stores it: one row of cluster bits per cluster,
//! run-length coded, and the mode that computed it. Computing it is [`crate::vis`]'s job; the
//! level only holds and answers it, so `level` sits below `vis`.

use serde::Serialize;

use super::Level;
pub use crate::bits::BitSet;

/// How the PVS is computed. The default is [`VisMode::Full`], the one default of the engine and
/// the tools (`mapc build`, `mapc vis` and `vischeck pvs` take theirs from here): the PVS a
/// finished level ships with, as Quake's vis runs its full pass unless told `-fast`. Its cost is
/// bounded by [`crate::compile::CompileOptions::vis_budget`]; `Fast` is for quick iteration
/// (`walk` and `vischeck render` on a map source ask for it by name).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
pub enum VisMode {
    /// Every cluster sees every cluster (no vis run).
    None = 0,
    /// Portal flood with plane tests: conservative and loose, seconds on any map.
    Fast = 1,
    /// Portal flow with separating-plane clipping: conservative and tight.
    #[default]
    Full = 2,
}

impl VisMode {
    pub const ALL: [VisMode; 3] = [VisMode::None, VisMode::Fast, VisMode::Full];

    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            VisMode::None => "none",
            VisMode::Fast => "fast",
            VisMode::Full => "full",
        }
    }

    #[must_use]
    pub fn parse(s: &str) -> Option<Self> {
        VisMode::ALL.into_iter().find(|m| m.name() == s)
    }

    #[must_use]
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => VisMode::None,
            1 => VisMode::Fast,
            2 => VisMode::Full,
            _ => return None,
        })
    }
}

/// The compressed PVS stored in a level: one row of cluster bits per cluster, each row
/// run-length coded (a zero byte is followed by the count of zero bytes it stands for, as in
/// Quake's visdata); identical rows are stored once. When that would take more bytes than the
/// rows themselves (small levels: the offsets alone are 4 bytes a cluster), the rows are stored
/// raw instead, one after another, and `offsets` is empty.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pvs {
    pub mode: VisMode,
    pub clusters: u32,
    /// Start of each cluster's row in `data`.
    pub offsets: Vec<u32>,
    pub data: Vec<u8>,
}

impl Pvs {
    #[must_use]
    pub fn row_bytes(&self) -> usize {
        (self.clusters as usize).div_ceil(8)
    }

    /// Decompress cluster `c`'s row into `out` (`row_bytes()` bytes). Returns false if the stored
    /// row is malformed (it runs past the data or the row).
    pub fn row_into(&self, c: u32, out: &mut Vec<u8>) -> bool {
        let n = self.row_bytes();
        out.clear();
        if self.is_raw() {
            let Some(row) = self.data.get(c as usize * n..(c as usize + 1) * n) else { return false };
            out.extend_from_slice(row);
            return c < self.clusters;
        }
        let Some(&start) = self.offsets.get(c as usize) else { return false };
        let mut i = start as usize;
        while out.len() < n {
            let Some(&b) = self.data.get(i) else { return false };
            i += 1;
            if b == 0 {
                let Some(&run) = self.data.get(i) else { return false };
                i += 1;
                if run == 0 || out.len() + run as usize > n {
                    return false;
                }
                out.resize(out.len() + run as usize, 0);
            } else {
                out.push(b);
            }
        }
        true
    }

    /// True if the rows are stored raw (see the type's doc).
    #[must_use]
    pub fn is_raw(&self) -> bool {
        self.offsets.is_empty() && self.clusters > 0
    }

    /// The decompressed row of cluster `c` as a bit set.
    #[must_use]
    pub fn row(&self, c: u32) -> BitSet {
        let mut bytes = Vec::new();
        let mut set = BitSet::new(self.clusters as usize);
        if self.row_into(c, &mut bytes) {
            set.set_from_bytes(&bytes);
        }
        set
    }

    /// Compress rows of cluster bits.
    #[must_use]
    pub fn from_rows(mode: VisMode, rows: &[BitSet]) -> Self {
        let clusters = rows.len() as u32;
        let mut data = Vec::new();
        let mut offsets = Vec::with_capacity(rows.len());
        let mut seen: std::collections::HashMap<Vec<u8>, u32> = std::collections::HashMap::new();
        for r in rows {
            let bytes = r.to_bytes();
            if let Some(&o) = seen.get(&bytes) {
                offsets.push(o);
                continue;
            }
            let o = data.len() as u32;
            crate::bspfile::compress_row(&bytes, &mut data);
            seen.insert(bytes, o);
            offsets.push(o);
        }
        let raw_len = rows.len() * (clusters as usize).div_ceil(8);
        if data.len() + 4 * offsets.len() >= raw_len && !rows.is_empty() {
            let data = rows.iter().flat_map(BitSet::to_bytes).collect();
            return Self { mode, clusters, offsets: Vec::new(), data };
        }
        Self { mode, clusters, offsets, data }
    }

    /// Every row valid (the loader checks this).
    pub fn check(&self) -> Result<(), String> {
        if self.is_raw() {
            let want = self.clusters as usize * self.row_bytes();
            if self.data.len() != want {
                return Err(format!("raw rows take {} bytes, not {want}", self.data.len()));
            }
            return Ok(());
        }
        if self.offsets.len() != self.clusters as usize {
            return Err(format!("{} rows for {} clusters", self.offsets.len(), self.clusters));
        }
        let mut buf = Vec::new();
        for c in 0..self.clusters {
            if !self.row_into(c, &mut buf) {
                return Err(format!("row {c} is malformed"));
            }
        }
        Ok(())
    }
}

/// Number of clusters of a level (one past the largest cluster id of an open leaf).
#[must_use]
pub fn cluster_count(level: &Level) -> usize {
    level.leaves.iter().filter(|l| l.cluster != u32::MAX).map(|l| l.cluster as usize + 1).max().unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(n: usize, f: impl Fn(usize, usize) -> bool) -> Vec<BitSet> {
        (0..n)
            .map(|r| {
                let mut b = BitSet::new(n);
                (0..n).filter(|&c| f(r, c)).for_each(|c| b.insert(c));
                b
            })
            .collect()
    }

    #[test]
    fn rows_are_stored_raw_when_coding_would_not_save_bytes_and_read_back_either_way() {
        // 18 clusters that see most others: 54 raw bytes against 72 bytes of offsets alone.
        let dense = rows(18, |r, c| (r + c) % 5 != 0);
        let p = Pvs::from_rows(VisMode::Full, &dense);
        assert!(p.is_raw() && p.data.len() == 54, "{} bytes", p.data.len());
        // 2,000 clusters that each see a handful: run-length coding wins.
        let sparse = rows(2000, |r, c| r.abs_diff(c) < 3);
        let q = Pvs::from_rows(VisMode::Full, &sparse);
        assert!(!q.is_raw() && q.data.len() + 4 * q.offsets.len() < 2000 * 250);
        for (pvs, want) in [(&p, &dense), (&q, &sparse)] {
            pvs.check().unwrap();
            for (c, row) in want.iter().enumerate() {
                assert_eq!(pvs.row(c as u32).to_bytes(), row.to_bytes(), "row {c}");
            }
        }
        let mut bad = p.clone();
        bad.data.pop();
        assert!(bad.check().is_err());
    }
}
