//! Vanilla export: our node builder's NODES, SEGS, SSECTORS and VERTEXES written in vanilla
//! Doom format, with the map's other lumps (THINGS, LINEDEFS, SIDEDEFS, SECTORS, REJECT,
//! BLOCKMAP) kept. Seg angles and offsets come from the exact split points; split vertices are
//! rounded to the nearest integer (the worst rounding error is reported: it is what draws slime
//! trails). Maps beyond vanilla limits are refused.

use std::path::Path;
use std::time::Instant;

use glam::DVec2;

use crate::compile::nodes2d::{build_nodes, PartitionChild, PartitionTree};
use crate::compile::NodeOptions;
use crate::diag::Warning;
use crate::source::wad::import::import_geometry;
use crate::source::wad::{DoomMap, Wad, WadError, WadErrorKind, NO_SIDE};

/// Vanilla indexes vertices, segs, subsectors and nodes with signed 16-bit numbers.
pub const VANILLA_LIMIT: usize = 32767;

#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct ExportStats {
    pub map: String,
    pub vertices: usize,
    pub new_vertices: usize,
    pub segs: usize,
    pub splits: usize,
    pub subsectors: usize,
    pub nodes: usize,
    pub depth_max: usize,
    pub depth_avg: f64,
    /// Largest distance between a split point and its rounded vertex (map units).
    pub worst_rounding: f64,
    /// Segs that rounding shrank to zero length.
    pub zero_length_segs: usize,
    /// Sector pairs the written REJECT marks as unable to see each other, and the map's own.
    pub reject_pairs: usize,
    pub reject_shipped_pairs: usize,
    pub time_ms: f64,
}

/// Set bits among the first `n²` of a REJECT lump.
fn count_bits(lump: &[u8], n: usize) -> usize {
    (0..n * n).filter(|&b| lump.get(b / 8).is_some_and(|&x| x >> (b % 8) & 1 != 0)).count()
}

/// One map's lumps, in vanilla order, ready to write.
pub struct ExportedMap {
    pub lumps: Vec<(String, Vec<u8>)>,
    pub stats: ExportStats,
    pub warnings: Vec<Warning>,
}

fn push_i16(out: &mut Vec<u8>, v: i16) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn push_u16(out: &mut Vec<u8>, v: u16) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn to_i16(map: &str, what: &'static str, v: f64) -> Result<i16, WadKindError> {
    let r = v.round();
    if r < f64::from(i16::MIN) || r > f64::from(i16::MAX) {
        return Err(WadErrorKind::Invalid {
            map: map.to_string(),
            message: format!("{what} {v} does not fit the vanilla format's 16-bit coordinates"),
        });
    }
    Ok(r as i16)
}

type WadKindError = WadErrorKind;

/// Where an exported map's REJECT lump comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Reject {
    /// Sector to sector from our full PVS (doors open, heights ignored: conservative).
    #[default]
    FromPvs,
    /// The map's own lump, kept.
    Keep,
}

/// REJECT from a compiled 2D level's PVS: bit `i·n + j` (LSB first) is set when no leaf of
/// sector `i` has a leaf of sector `j` in its cluster's PVS (a monster in `i` cannot see `j`).
/// A sector with no leaf (degenerate) rejects nothing. Returns the lump and the pairs rejected.
#[must_use]
pub fn reject_from_pvs(level: &crate::level::Level, sectors: usize) -> (Vec<u8>, usize) {
    use crate::bits::BitSet;
    let clusters = level.cluster_count();
    // The clusters of each sector.
    let mut of_sector: Vec<BitSet> = (0..sectors).map(|_| BitSet::new(clusters)).collect();
    for l in &level.leaves {
        if l.cluster != u32::MAX && (l.sector as usize) < sectors {
            of_sector[l.sector as usize].insert(l.cluster as usize);
        }
    }
    // What each sector's clusters see together.
    let sees: Vec<BitSet> = of_sector
        .iter()
        .map(|cl| {
            let mut seen = BitSet::new(clusters);
            for c in cl.iter() {
                seen.union_with(&level.pvs.as_ref().map_or_else(|| BitSet::full(clusters), |p| p.row(c as u32)));
            }
            seen
        })
        .collect();
    let mut lump = vec![0u8; (sectors * sectors).div_ceil(8)];
    let mut rejected = 0;
    for i in 0..sectors {
        for j in 0..sectors {
            let empty = of_sector[i].is_empty() || of_sector[j].is_empty();
            let visible = empty || of_sector[j].iter().any(|c| sees[i].contains(c));
            if !visible {
                let bit = i * sectors + j;
                lump[bit / 8] |= 1 << (bit % 8);
                rejected += 1;
            }
        }
    }
    (lump, rejected)
}

/// Build and encode one map's nodes, keeping the map's REJECT.
pub fn export_map(wad: &Wad, dm: &DoomMap, options: &NodeOptions) -> Result<ExportedMap, WadError> {
    export_map_with(wad, dm, options, Reject::Keep)
}

/// Build and encode one map's nodes, and its REJECT as asked.
pub fn export_map_with(
    wad: &Wad,
    dm: &DoomMap,
    options: &NodeOptions,
    reject: Reject,
) -> Result<ExportedMap, WadError> {
    let t0 = Instant::now();
    let err = |kind| WadError { file: wad.path.clone(), kind };
    let (map, line_origin, warnings) = import_geometry(wad, dm)?;
    let bsp = build_nodes(&map, options);
    let name = dm.name.clone();
    for (what, count) in [
        ("vertices", bsp.vertices.len()),
        ("segs", bsp.segs.len()),
        ("subsectors", bsp.subsectors.len()),
        ("nodes", bsp.nodes.len()),
    ] {
        if count > VANILLA_LIMIT {
            return Err(err(WadErrorKind::VanillaLimit { map: name, what, count, limit: VANILLA_LIMIT }));
        }
    }
    let encoded = encode(&name, dm, &bsp, &line_origin).map_err(err)?;
    let (depth_max, depth_avg) = {
        let d = bsp.subsector_depths();
        (d.iter().copied().max().unwrap_or(0), d.iter().sum::<usize>() as f64 / d.len().max(1) as f64)
    };
    let stats = ExportStats {
        map: name.clone(),
        vertices: bsp.vertices.len(),
        new_vertices: bsp.vertices.len() - dm.vertexes.len(),
        segs: bsp.segs.len(),
        splits: bsp.stats.splits,
        subsectors: bsp.subsectors.len(),
        nodes: bsp.nodes.len(),
        depth_max,
        depth_avg,
        worst_rounding: encoded.worst_rounding,
        zero_length_segs: encoded.zero_length,
        reject_pairs: 0,
        reject_shipped_pairs: count_bits(&dm.reject, dm.sectors.len()),
        time_ms: 0.0,
    };
    let mut lumps = vec![(name.clone(), Vec::new())];
    let things = wad_lump(wad, dm, "THINGS");
    lumps.push(("THINGS".into(), things));
    lumps.push(("LINEDEFS".into(), encoded.linedefs));
    lumps.push(("SIDEDEFS".into(), wad_lump(wad, dm, "SIDEDEFS")));
    lumps.push(("VERTEXES".into(), encoded.vertexes));
    lumps.push(("SEGS".into(), encoded.segs));
    lumps.push(("SSECTORS".into(), encoded.ssectors));
    lumps.push(("NODES".into(), encoded.nodes));
    lumps.push(("SECTORS".into(), wad_lump(wad, dm, "SECTORS")));
    let (reject_lump, rejected) = match reject {
        Reject::Keep => (dm.reject.clone(), None),
        Reject::FromPvs => {
            // Every sector at the lowest floor and the highest ceiling: doors, lifts and
            // crushers move, so only one-sided lines may block sight in the REJECT's PVS.
            let mut open = map.clone();
            let floor = open.sectors.iter().map(|s| s.floor).fold(f64::INFINITY, f64::min);
            let ceiling = open.sectors.iter().map(|s| s.ceiling).fold(f64::NEG_INFINITY, f64::max).max(floor + 1.0);
            for s in &mut open.sectors {
                s.floor = floor;
                s.ceiling = ceiling;
            }
            let (level, _) = super::compile(
                &crate::source::Source::Map2D(open),
                &wad.path,
                &super::CompileOptions { nodes: *options, vis: crate::vis::VisMode::Full, ..Default::default() },
                Vec::new(),
            )
            .map_err(|e| {
                err(WadErrorKind::Invalid {
                    map: name.clone(),
                    message: format!("REJECT: the PVS compile failed: {e}"),
                })
            })?;
            let (lump, n) = reject_from_pvs(&level, dm.sectors.len());
            (lump, Some(n))
        }
    };
    lumps.push(("REJECT".into(), reject_lump));
    lumps.push(("BLOCKMAP".into(), dm.blockmap.clone()));
    let mut stats = stats;
    stats.reject_pairs = rejected.unwrap_or(stats.reject_shipped_pairs);
    stats.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(ExportedMap { lumps, stats, warnings })
}

/// The bytes of one of the map's lumps as stored in the WAD (re-encoded from what was read).
fn wad_lump(_wad: &Wad, dm: &DoomMap, lump: &str) -> Vec<u8> {
    let mut out = Vec::new();
    match lump {
        "THINGS" => {
            for t in &dm.things {
                push_i16(&mut out, t.x);
                push_i16(&mut out, t.y);
                push_i16(&mut out, t.angle);
                push_u16(&mut out, t.kind);
                push_u16(&mut out, t.flags);
            }
        }
        "SIDEDEFS" => {
            for s in &dm.sidedefs {
                push_i16(&mut out, s.x_offset);
                push_i16(&mut out, s.y_offset);
                for n in [&s.upper, &s.lower, &s.middle] {
                    let mut b = [0u8; 8];
                    let bytes = n.as_bytes();
                    b[..bytes.len().min(8)].copy_from_slice(&bytes[..bytes.len().min(8)]);
                    out.extend_from_slice(&b);
                }
                push_u16(&mut out, s.sector);
            }
        }
        "SECTORS" => {
            for s in &dm.sectors {
                push_i16(&mut out, s.floor);
                push_i16(&mut out, s.ceiling);
                for n in [&s.floor_flat, &s.ceiling_flat] {
                    let mut b = [0u8; 8];
                    let bytes = n.as_bytes();
                    b[..bytes.len().min(8)].copy_from_slice(&bytes[..bytes.len().min(8)]);
                    out.extend_from_slice(&b);
                }
                push_i16(&mut out, s.light);
                push_i16(&mut out, s.special);
                push_i16(&mut out, s.tag);
            }
        }
        _ => {}
    }
    out
}

struct Encoded {
    linedefs: Vec<u8>,
    vertexes: Vec<u8>,
    segs: Vec<u8>,
    ssectors: Vec<u8>,
    nodes: Vec<u8>,
    worst_rounding: f64,
    zero_length: usize,
}

fn encode(map: &str, dm: &DoomMap, bsp: &PartitionTree, line_origin: &[(u32, bool)]) -> Result<Encoded, WadErrorKind> {
    // LINEDEFS: as read, with the lines the import flipped flipped here too (so every seg's
    // side exists).
    let mut linedefs = Vec::with_capacity(dm.linedefs.len() * 14);
    let mut flipped = vec![false; dm.linedefs.len()];
    for &(orig, flip) in line_origin {
        flipped[orig as usize] = flip;
    }
    for (i, l) in dm.linedefs.iter().enumerate() {
        let (v1, v2, right, left) =
            if flipped[i] { (l.v2, l.v1, l.left, l.right) } else { (l.v1, l.v2, l.right, l.left) };
        push_u16(&mut linedefs, v1);
        push_u16(&mut linedefs, v2);
        push_u16(&mut linedefs, l.flags);
        push_i16(&mut linedefs, l.special);
        push_i16(&mut linedefs, l.tag);
        push_u16(&mut linedefs, right);
        push_u16(&mut linedefs, left);
    }

    // VERTEXES: the map's own (exact), then the split points rounded.
    let mut vertexes = Vec::with_capacity(bsp.vertices.len() * 4);
    let mut rounded: Vec<DVec2> = Vec::with_capacity(bsp.vertices.len());
    let mut worst = 0.0f64;
    for (i, v) in bsp.vertices.iter().enumerate() {
        let x = to_i16(map, "vertex x", v.x)?;
        let y = to_i16(map, "vertex y", v.y)?;
        if i >= dm.vertexes.len() {
            worst = worst.max(v.distance(DVec2::new(f64::from(x), f64::from(y))));
        }
        rounded.push(DVec2::new(f64::from(x), f64::from(y)));
        push_i16(&mut vertexes, x);
        push_i16(&mut vertexes, y);
    }

    // SEGS, grouped by subsector.
    let mut segs = Vec::with_capacity(bsp.segs.len() * 12);
    let mut zero_length = 0;
    for s in &bsp.segs {
        let (a, b) = (bsp.vertices[s.start as usize], bsp.vertices[s.end as usize]);
        let angle = (b.y - a.y).atan2(b.x - a.x);
        let bam = ((angle / std::f64::consts::TAU * 65536.0).round() as i64).rem_euclid(65536) as u16;
        let (orig, _) = line_origin[s.line as usize];
        if rounded[s.start as usize] == rounded[s.end as usize] {
            zero_length += 1;
        }
        push_u16(&mut segs, s.start as u16);
        push_u16(&mut segs, s.end as u16);
        push_u16(&mut segs, bam);
        push_u16(&mut segs, orig as u16);
        push_i16(&mut segs, i16::from(s.side));
        push_i16(&mut segs, to_i16(map, "seg offset", s.offset)?);
    }
    let mut ssectors = Vec::with_capacity(bsp.subsectors.len() * 4);
    for ss in &bsp.subsectors {
        push_u16(&mut ssectors, ss.seg_count as u16);
        push_u16(&mut ssectors, ss.first_seg as u16);
    }

    // NODES: partition, the two children's boxes (top, bottom, left, right), children.
    let boxes = child_boxes(bsp);
    let mut nodes = Vec::with_capacity(bsp.nodes.len() * 28);
    let child_code = |c: PartitionChild| match c {
        PartitionChild::Node(n) => n as u16,
        PartitionChild::Subsector(s) => 0x8000 | s as u16,
    };
    for (i, n) in bsp.nodes.iter().enumerate() {
        for v in [n.line.point.x, n.line.point.y, n.line.dir.x, n.line.dir.y] {
            if v.fract() != 0.0 {
                return Err(WadErrorKind::Invalid {
                    map: map.to_string(),
                    message: format!("node {i}: partition {v} is not an integer (vanilla cannot store it)"),
                });
            }
            push_i16(&mut nodes, to_i16(map, "partition coordinate", v)?);
        }
        for &(lo, hi) in &boxes[i] {
            for v in [hi.y.ceil(), lo.y.floor(), lo.x.floor(), hi.x.ceil()] {
                push_i16(&mut nodes, to_i16(map, "node box", v)?);
            }
        }
        push_u16(&mut nodes, child_code(n.children[0]));
        push_u16(&mut nodes, child_code(n.children[1]));
    }
    let _ = NO_SIDE;
    Ok(Encoded { linedefs, vertexes, segs, ssectors, nodes, worst_rounding: worst, zero_length })
}

/// Bounding boxes (min, max) of each node's two children, over their segs' exact endpoints.
fn child_boxes(bsp: &PartitionTree) -> Vec<[(DVec2, DVec2); 2]> {
    let empty = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    let mut node_box = vec![empty; bsp.nodes.len()];
    let mut out = vec![[empty; 2]; bsp.nodes.len()];
    let ss_box = |s: u32| {
        let ss = &bsp.subsectors[s as usize];
        let mut b = empty;
        for seg in &bsp.segs[ss.first_seg as usize..(ss.first_seg + ss.seg_count) as usize] {
            for v in [seg.start, seg.end] {
                b.0 = b.0.min(bsp.vertices[v as usize]);
                b.1 = b.1.max(bsp.vertices[v as usize]);
            }
        }
        b
    };
    // Children come before their parent in Doom order, so one forward pass suffices.
    for (i, n) in bsp.nodes.iter().enumerate() {
        for (side, child) in out[i].iter_mut().zip(n.children) {
            *side = match child {
                PartitionChild::Node(c) => node_box[c as usize],
                PartitionChild::Subsector(s) => ss_box(s),
            };
        }
        node_box[i] = (out[i][0].0.min(out[i][1].0), out[i][0].1.max(out[i][1].1));
    }
    out
}

/// Write a PWAD of the given lumps atomically, as `policy` allows.
pub fn write_pwad(
    path: &Path,
    lumps: &[(String, Vec<u8>)],
    policy: crate::atomic::WritePolicy,
) -> Result<(), WadError> {
    let mut data = Vec::new();
    data.extend_from_slice(b"PWAD");
    data.extend_from_slice(&(lumps.len() as i32).to_le_bytes());
    data.extend_from_slice(&0i32.to_le_bytes());
    let mut dir = Vec::with_capacity(lumps.len() * 16);
    for (name, bytes) in lumps {
        let offset = data.len() as i32;
        data.extend_from_slice(bytes);
        dir.extend_from_slice(&offset.to_le_bytes());
        dir.extend_from_slice(&(bytes.len() as i32).to_le_bytes());
        let mut n = [0u8; 8];
        n[..name.len().min(8)].copy_from_slice(&name.as_bytes()[..name.len().min(8)]);
        dir.extend_from_slice(&n);
    }
    let dir_offset = data.len() as i32;
    data[8..12].copy_from_slice(&dir_offset.to_le_bytes());
    data.extend_from_slice(&dir);
    crate::atomic::write(path, &data, policy)
        .map_err(|e| WadError { file: path.to_path_buf(), kind: WadErrorKind::Io(e.to_string()) })
}
