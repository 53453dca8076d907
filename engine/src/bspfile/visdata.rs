//! Quake's visibility rows: one bit per leaf (from leaf 1), run-length coded by zero bytes — a
//! zero byte is followed by how many zero bytes it stands for.

/// Expand one compressed row to `row_bytes` bytes. A row cut short by the end of the lump, or a
/// run longer than the row, is filled with zeros up to the row's end and no further (as the
/// engines read it: they stop at the row's length).
#[must_use]
pub fn decompress_row(data: &[u8], row_bytes: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(row_bytes);
    let mut i = 0;
    while out.len() < row_bytes && i < data.len() {
        let b = data[i];
        i += 1;
        if b != 0 {
            out.push(b);
            continue;
        }
        let run = data.get(i).copied().unwrap_or(0) as usize;
        i += 1;
        let n = run.min(row_bytes - out.len());
        out.resize(out.len() + n, 0);
    }
    out.resize(row_bytes, 0);
    out
}

/// Compress one row as Quake's vis does, appending it to `out` (our level's PVS rows are
/// coded the same way).
pub fn compress_row(row: &[u8], out: &mut Vec<u8>) {
    let mut i = 0;
    while i < row.len() {
        if row[i] != 0 {
            out.push(row[i]);
            i += 1;
            continue;
        }
        let mut run = 0u8;
        while i < row.len() && row[i] == 0 && run < 255 {
            run += 1;
            i += 1;
        }
        out.push(0);
        out.push(run);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_survive_compression() {
        let mut rng = 0x1234_5678u32;
        for len in [0usize, 1, 7, 64, 300, 1000] {
            let row: Vec<u8> = (0..len)
                .map(|_| {
                    rng ^= rng << 13;
                    rng ^= rng >> 17;
                    rng ^= rng << 5;
                    if rng % 3 == 0 {
                        (rng >> 8) as u8
                    } else {
                        0
                    }
                })
                .collect();
            let mut packed = Vec::new();
            compress_row(&row, &mut packed);
            assert_eq!(decompress_row(&packed, len), row);
        }
    }

    #[test]
    fn a_cut_row_is_filled_not_overrun() {
        assert_eq!(decompress_row(&[0xff, 0], 4), vec![0xff, 0, 0, 0]);
        assert_eq!(decompress_row(&[0, 200], 3), vec![0, 0, 0]);
    }
}
