//! (Why this file is long: it is data — the room, showcase and stress-scene descriptions —
//! written as code.)
//!
//! The generator of our 3D brush maps in `maps/`: rooms are described as boxes with openings,
//! and the walls around them become cuboid brushes. `cargo run --example gen-maps` rewrites the
//! RON files; the test suite checks the committed files still equal this output.
//! (`maps/box.ron` is written by hand and not generated.) Units are Quake's: the player is a
//! 32×32×56 box whose origin is 24 above its feet; a step is at most 18 high.

use std::collections::BTreeMap;

use sightline::render::cameras::{CameraPath, PathFrame};
use sightline::source::map3d::{
    BrushContents, RonBrush, RonCuboid, RonEntity, RonMap3D, RonPatch, RonSide, MAP3D_VERSION,
};

/// Every generated 3D map: (file name under `maps/`, map).
pub fn all() -> Vec<(&'static str, RonMap3D)> {
    vec![("rooms.ron", rooms()), ("hall.ron", hall()), ("lod-showcase.ron", lod_showcase())]
}

/// The LOD showcase: a hall of fluted columns (mesh props) joined by arches and roofed by a
/// barrel vault (Bézier patches), opening onto a tiled heightfield terrain with rocks (the
/// 51,200-triangle noise rock at several scales), spheres on the hall's axis and a pipe along
/// its wall, all under one sky box for a camera path that flies from near to far.
pub fn lod_showcase() -> RonMap3D {
    let mut m = Map::new();
    m.colour("WALL", (120, 115, 110));
    m.colour("FLOOR", (95, 90, 85));
    m.colour("SKY1", (110, 150, 210));
    let (x1, y1, z1) = (SHOWCASE_X, SHOWCASE_Y, 1536.0);
    m.cuboid((-T, -T, -T), (x1 + T, y1 + T, 0.0), "FLOOR");
    m.cuboid((-T, -T, z1), (x1 + T, y1 + T, z1 + T), "SKY1");
    m.cuboid((-T, -T, 0.0), (0.0, y1 + T, z1), "WALL");
    m.cuboid((x1, -T, 0.0), (x1 + T, y1 + T, z1), "WALL");
    m.cuboid((0.0, -T, 0.0), (x1, 0.0, z1), "WALL");
    m.cuboid((0.0, y1, 0.0), (x1, y1 + T, z1), "WALL");
    let prop = |m: &mut Map, model: &str, o: V3, yaw: f64, scale: f64| {
        let mut keys = vec![("model", model.to_string())];
        if scale != 1.0 {
            keys.push(("scale", format!("{scale}")));
        }
        let keys: Vec<(&str, &str)> = keys.iter().map(|(k, v)| (*k, v.as_str())).collect();
        m.entity("prop", o, yaw, &keys);
    };
    // Two rows of columns down the hall (2 × the generated column: 320 high, 32 in radius),
    // arches from column to column, and a barrel vault over the nave between the rows.
    let (ya, yb, top) = (1536.0, 2560.0, 320.0);
    let xs: Vec<f64> = (0..8).map(|i| 256.0 + i as f64 * 256.0).collect();
    for &x in &xs {
        prop(&mut m, "gen:column", (x, ya, 0.0), 0.0, 2.0);
        prop(&mut m, "gen:column", (x, yb, 0.0), 0.0, 2.0);
    }
    for w in xs.windows(2) {
        for y in [ya, yb] {
            m.patch(arch((w[0], y, top), (w[1], y, top), 110.0, 28.0));
        }
    }
    let (x0, x7) = (xs[0], xs[xs.len() - 1]);
    let rise = 2.0 * 340.0;
    m.patch(RonPatch {
        width: 3,
        height: 3,
        points: vec![
            (x0, ya, top + 100.0),
            ((x0 + x7) / 2.0, ya, top + 100.0),
            (x7, ya, top + 100.0),
            (x0, (ya + yb) / 2.0, top + 100.0 + rise),
            ((x0 + x7) / 2.0, (ya + yb) / 2.0, top + 100.0 + rise),
            (x7, (ya + yb) / 2.0, top + 100.0 + rise),
            (x0, yb, top + 100.0),
            ((x0 + x7) / 2.0, yb, top + 100.0),
            (x7, yb, top + 100.0),
        ],
        material: "WALL".into(),
    });
    // A pipe along the hall's south wall: a full ring of four quarter-circle pieces (9 control
    // points around) by 3 along its length.
    m.patch(pipe((64.0, 1000.0, 96.0), 2048.0, 48.0));
    // Spheres on the axis of the hall.
    for i in 0..4 {
        prop(&mut m, "gen:sphere", (384.0 + i as f64 * 512.0, (ya + yb) / 2.0, 96.0), 0.0, 1.5);
    }
    // The terrain beyond: 256 × 256 quads over 4096 (a quad every 16 units) in 8 × 8 tiles.
    let (tx, size, amp) = (2304.0, 4096.0, 128.0);
    let base = format!("{}", -TERRAIN_Z);
    let keys =
        [("heightmap", "gen:hills:256"), ("size", "4096"), ("height", "128"), ("tile", "32"), ("base", base.as_str())];
    m.entity("terrain", (tx, 0.0, TERRAIN_Z), 0.0, &keys);
    let hills = sightline::lod::terrain::Heightfield::hills(256, size as f32, amp as f32);
    let ground = |x: f64, y: f64| {
        let (i, j) = (((x - tx) / 16.0).round() as usize, (y / 16.0).round() as usize);
        f64::from(hills.at(i.min(256), j.min(256))) + TERRAIN_Z
    };
    for (k, &(x, y, s)) in [
        (2900.0, 900.0, 1.5),
        (3600.0, 2900.0, 2.0),
        (4300.0, 1500.0, 1.2),
        (5000.0, 3300.0, 3.0),
        (3300.0, 2000.0, 1.0),
        (5800.0, 900.0, 2.5),
    ]
    .iter()
    .enumerate()
    {
        prop(&mut m, "gen:rock", (x, y, ground(x, y) + 30.0 * s), k as f64 * 40.0, s);
    }
    // Light for the light stage and its light grid (props, patches and terrain are lit by it):
    // a low sun through the sky ceiling and four lamps down the nave, 1/x falloff.
    m.entities.push(RonEntity {
        classname: "worldspawn".into(),
        origin: None,
        angle: 0.0,
        keys: [("light", "32"), ("_sunlight", "90"), ("_sun_mangle", "35 -35 0")]
            .iter()
            .map(|(k, v)| ((*k).to_string(), (*v).to_string()))
            .collect(),
    });
    for i in 0..4 {
        let x = 384.0 + i as f64 * 512.0;
        m.entity("light", (x - 256.0, (ya + yb) / 2.0, 260.0), 0.0, &[("light", "110"), ("delay", "1")]);
    }
    m.entity("info_player_start", (96.0, 2048.0, 24.0), 0.0, &[]);
    m.finish("LOD showcase")
}

/// Height of the showcase's terrain's zero above the floor: the hills (±128) stand on a plateau
/// whose border walls reach down to the floor.
const TERRAIN_Z: f64 = 136.0;

/// The showcase's extent (x, y).
const SHOWCASE_X: f64 = 6656.0;
const SHOWCASE_Y: f64 = 4096.0;

/// An arch from `a` to `b` (same height), rising `h` at its middle, `w` wide across.
fn arch(a: V3, b: V3, h: f64, w: f64) -> RonPatch {
    let mid = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0, a.2 + 2.0 * h);
    let across = |p: V3, d: f64| (p.0, p.1 + d, p.2);
    let row = |d: f64| [across(a, d), across(mid, d), across(b, d)];
    RonPatch { width: 3, height: 3, points: [row(-w / 2.0), row(0.0), row(w / 2.0)].concat(), material: "WALL".into() }
}

/// A pipe of radius `r` from `start` along +x for `length`: each ring is four quadratic pieces
/// with their middle control points on the corners of the circumscribed square.
fn pipe(start: V3, length: f64, r: f64) -> RonPatch {
    let ring: [(f64, f64); 9] =
        [(r, 0.0), (r, r), (0.0, r), (-r, r), (-r, 0.0), (-r, -r), (0.0, -r), (r, -r), (r, 0.0)];
    let mut points = Vec::new();
    for &(dy, dz) in &ring {
        for k in 0..3 {
            points.push((start.0 + length * k as f64 / 2.0, start.1 + dy, start.2 + dz));
        }
    }
    RonPatch { width: 3, height: 9, points, material: "WALL".into() }
}

/// The showcase's camera path, near to far: among the columns at eye height down the hall,
/// out over the terrain and climbing, then turning back at the far corner to look over the whole
/// scene from high above.
pub fn lod_showcase_path() -> CameraPath {
    let keys: [((f64, f64, f64), f64, f64); 6] = [
        ((160.0, 1850.0, 110.0), 5.0, -4.0),
        ((1300.0, 1800.0, 170.0), 10.0, -6.0),
        ((2600.0, 2048.0, 420.0), -5.0, -15.0),
        ((4200.0, 2300.0, 900.0), 20.0, -25.0),
        ((5800.0, 2900.0, 1250.0), 110.0, -28.0),
        ((6450.0, 3850.0, 1480.0), 205.0, -18.0),
    ];
    let n = 60;
    let frames = (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64 * (keys.len() - 1) as f64;
            let k = (t.floor() as usize).min(keys.len() - 2);
            let f = t - k as f64;
            // Smooth in and out of every key.
            let f = f * f * (3.0 - 2.0 * f);
            let (a, b) = (keys[k], keys[k + 1]);
            let lerp = |p: f64, q: f64| p + (q - p) * f;
            PathFrame {
                position: (lerp(a.0 .0, b.0 .0), lerp(a.0 .1, b.0 .1), lerp(a.0 .2, b.0 .2)),
                yaw: lerp(a.1, b.1),
                pitch: lerp(a.2, b.2),
            }
        })
        .collect();
    CameraPath { fov: 90.0, frames }
}

/// The stress scenes of `maps/stress/`: (name, map, camera path). Each is built to break some
/// method; `docs/visibility.md` says which and where.
pub fn stress() -> Vec<(&'static str, RonMap3D, CameraPath)> {
    vec![
        ("cycle", painter_cycles(1), overhead_path(512.0, 512.0, 260.0, 12)),
        ("boxes", interpenetrating_boxes(), orbit_path((512.0, 512.0, 100.0), 330.0, 12)),
        ("coplanar", coplanar_faces(), orbit_path((512.0, 512.0, 90.0), 300.0, 12)),
        ("corridor", corridor(16384.0), corridor_path(16384.0, 12)),
        ("far", offset_room(1.0e6), orbit_path((1.0e6 + 256.0, 1.0e6 + 192.0, 1.0e6 + 96.0), 120.0, 12)),
        ("slivers", slivers(24), orbit_path((512.0, 512.0, 64.0), 280.0, 12)),
        ("tjunctions", tjunction_lattice(6), orbit_path((512.0, 512.0, 120.0), 300.0, 12)),
    ]
}

/// The RON text of a camera path.
pub fn path_to_ron(p: &CameraPath, what: &str) -> String {
    let cfg = ron::ser::PrettyConfig::new().depth_limit(2).struct_names(true);
    let body = ron::ser::to_string_pretty(p, cfg).unwrap_or_default();
    format!(
        "// Generated by tools/mapgen/src/gen3d.rs (`cargo run --example gen-maps`): {what}. Format: docs/visibility.md.\n{body}\n"
    )
}

/// A closed box room x 0..1024, y 0..1024, z 0..`height` (walls 16 thick) with a player start.
fn stress_room(m: &mut Map, height: f64) {
    m.colour("WALL", (130, 130, 140));
    m.colour("FLOOR", (90, 95, 105));
    let (x, y, z) = (1024.0, 1024.0, height);
    m.cuboid((-T, -T, -T), (x + T, y + T, 0.0), "FLOOR");
    m.cuboid((-T, -T, z), (x + T, y + T, z + T), "WALL");
    m.cuboid((-T, -T, 0.0), (0.0, y + T, z), "WALL");
    m.cuboid((x, -T, 0.0), (x + T, y + T, z), "WALL");
    m.cuboid((0.0, -T, 0.0), (x, 0.0, z), "WALL");
    m.cuboid((0.0, y, 0.0), (x, y + T, z), "WALL");
    m.entity("info_player_start", (64.0, 64.0, 24.0), 45.0, &[]);
}

/// A brush from outward planes `(normal, dist)`.
fn plane_brush(m: &mut Map, planes: &[((f64, f64, f64), f64)], material: &str) {
    m.brushes.push(RonBrush {
        contents: BrushContents::Solid,
        detail: false,
        seals: true,
        cuboid: None,
        sides: planes
            .iter()
            .map(|&(normal, dist)| RonSide::Plane { normal, dist, material: material.into() })
            .collect(),
    });
}

/// A straight bar from `a` to `b` (centre line), `width` across and `thick` high, its top and
/// bottom following the slope. Six planes, rounded to 1/1024 so the text stays short.
fn bar(m: &mut Map, a: V3, b: V3, width: f64, thick: f64, material: &str) {
    let r = |v: f64| (v * 1024.0).round() / 1024.0;
    let d = (b.0 - a.0, b.1 - a.1, b.2 - a.2);
    let len2 = (d.0 * d.0 + d.1 * d.1).sqrt();
    let (dx, dy) = (d.0 / len2, d.1 / len2);
    let (nx, ny) = (-dy, dx);
    let mid = ((a.0 + b.0) * 0.5, (a.1 + b.1) * 0.5, (a.2 + b.2) * 0.5);
    // Top normal: perpendicular to the bar's direction and to its horizontal cross axis.
    let slope = d.2 / len2;
    let top = (r(-slope * dx), r(-slope * dy), 1.0);
    let dot = |n: (f64, f64, f64), p: V3| n.0 * p.0 + n.1 * p.1 + n.2 * p.2;
    let up = (mid.0, mid.1, mid.2 + thick * 0.5);
    let down = (mid.0, mid.1, mid.2 - thick * 0.5);
    let side = (r(nx), r(ny), 0.0);
    let along = (r(dx), r(dy), 0.0);
    let neg = |n: (f64, f64, f64)| (-n.0, -n.1, -n.2);
    let half = len2 * 0.5;
    plane_brush(
        m,
        &[
            (top, r(dot(top, up))),
            (neg(top), r(-dot(top, down))),
            (side, r(dot(side, mid) + width * 0.5)),
            (neg(side), r(-dot(side, mid) + width * 0.5)),
            (along, r(dot(along, mid) + half)),
            (neg(along), r(-dot(along, mid) + half)),
        ],
        material,
    );
}

/// `n` painter's cycles: each three bars at 120°, every bar over the next one at one crossing
/// and under the previous one at the other, so no order of the three is right everywhere.
pub fn painter_cycles(n: usize) -> RonMap3D {
    let mut m = Map::new();
    stress_room(&mut m, 512.0);
    m.colour("BAR0", (200, 60, 50));
    m.colour("BAR1", (60, 180, 70));
    m.colour("BAR2", (60, 90, 210));
    let per_row = (n as f64).sqrt().ceil() as usize;
    let cell = 1024.0 / per_row as f64;
    let scale = cell / 1024.0;
    for k in 0..n {
        let c = ((k % per_row) as f64 * cell + cell * 0.5, (k / per_row) as f64 * cell + cell * 0.5);
        let (r, half, zc, slope) = (80.0 * scale, 300.0 * scale, 128.0, 0.15);
        for i in 0..3 {
            let th = std::f64::consts::FRAC_PI_2 + i as f64 * std::f64::consts::TAU / 3.0;
            let (dx, dy) = (th.cos(), th.sin());
            let (nx, ny) = (-dy, dx);
            let o = (c.0 + nx * r, c.1 + ny * r);
            let a = (o.0 - dx * half, o.1 - dy * half, zc - slope * half);
            let b = (o.0 + dx * half, o.1 + dy * half, zc + slope * half);
            bar(&mut m, a, b, 48.0 * scale, 12.0 * scale.max(0.5), &format!("BAR{i}"));
        }
    }
    m.finish(&format!("Painter's cycles x{n}"))
}

/// Boxes pushed into each other (and a tilted one through them): the CSG keeps only the outer
/// skin, so the BSP methods are exact; a face sort without the BSP is not.
pub fn interpenetrating_boxes() -> RonMap3D {
    let mut m = Map::new();
    stress_room(&mut m, 384.0);
    m.colour("BOXA", (190, 120, 60));
    m.colour("BOXB", (80, 150, 190));
    m.cuboid((400.0, 400.0, 0.0), (560.0, 560.0, 160.0), "BOXA");
    m.cuboid((480.0, 460.0, 0.0), (640.0, 620.0, 120.0), "BOXB");
    m.cuboid((440.0, 520.0, 60.0), (520.0, 700.0, 200.0), "BOXA");
    bar(&mut m, (380.0, 380.0, 40.0), (700.0, 640.0, 180.0), 40.0, 40.0, "BOXB");
    m.finish("Interpenetrating boxes")
}

/// Coplanar overlapping faces: slabs whose tops share a plane and overlap, and a thin plate
/// lying on a block's face. A z-buffer of polygons would fight there; the CSG keeps one face.
pub fn coplanar_faces() -> RonMap3D {
    let mut m = Map::new();
    stress_room(&mut m, 320.0);
    m.colour("SLABA", (180, 60, 60));
    m.colour("SLABB", (60, 60, 180));
    m.cuboid((300.0, 300.0, 0.0), (600.0, 500.0, 64.0), "SLABA");
    m.cuboid((450.0, 400.0, 0.0), (750.0, 700.0, 64.0), "SLABB");
    m.cuboid((300.0, 600.0, 0.0), (420.0, 720.0, 96.0), "SLABA");
    m.cuboid((300.0, 600.0, 96.0), (420.0, 720.0, 96.5), "SLABB");
    m.finish("Coplanar faces")
}

/// A long corridor (x 0..`length`, 128 wide, 128 high) with cross ribs every 256 units: depth
/// precision runs out far down it when the near plane is tiny.
pub fn corridor(length: f64) -> RonMap3D {
    let mut m = Map::new();
    m.colour("WALL", (130, 130, 140));
    m.colour("RIB", (170, 140, 90));
    m.colour("FLOOR", (90, 95, 105));
    let (w, h) = (128.0, 128.0);
    m.cuboid((-T, -T, -T), (length + T, w + T, 0.0), "FLOOR");
    m.cuboid((-T, -T, h), (length + T, w + T, h + T), "WALL");
    m.cuboid((-T, -T, 0.0), (0.0, w + T, h), "WALL");
    m.cuboid((length, -T, 0.0), (length + T, w + T, h), "WALL");
    m.cuboid((0.0, -T, 0.0), (length, 0.0, h), "WALL");
    m.cuboid((0.0, w, 0.0), (length, w + T, h), "WALL");
    let mut x = 256.0;
    while x < length - 64.0 {
        // A rib: a pillar against each wall and a beam, leaving the middle open.
        m.cuboid((x, 0.0, 0.0), (x + 8.0, 24.0, h), "RIB");
        m.cuboid((x, w - 24.0, 0.0), (x + 8.0, w, h), "RIB");
        m.cuboid((x, 24.0, h - 24.0), (x + 8.0, w - 24.0, h), "RIB");
        x += 256.0;
    }
    m.entity("info_player_start", (32.0, 64.0, 24.0), 0.0, &[]);
    m.finish("Long corridor")
}

/// `maps/box.ron`'s room moved `offset` units along every axis: float precision of planes,
/// clipping and depth far from the origin.
pub fn offset_room(offset: f64) -> RonMap3D {
    let mut m = Map::new();
    m.colour("WALL", (150, 140, 125));
    m.colour("BLOCK", (140, 90, 60));
    let o = offset;
    let (x, y, z) = (512.0, 384.0, 192.0);
    let c =
        |m: &mut Map, a: V3, b: V3, mat: &str| m.cuboid((a.0 + o, a.1 + o, a.2 + o), (b.0 + o, b.1 + o, b.2 + o), mat);
    c(&mut m, (-T, -T, -T), (x + T, y + T, 0.0), "WALL");
    c(&mut m, (-T, -T, z), (x + T, y + T, z + T), "WALL");
    c(&mut m, (-T, -T, 0.0), (0.0, y + T, z), "WALL");
    c(&mut m, (x, -T, 0.0), (x + T, y + T, z), "WALL");
    c(&mut m, (0.0, -T, 0.0), (x, 0.0, z), "WALL");
    c(&mut m, (0.0, y, 0.0), (x, y + T, z), "WALL");
    c(&mut m, (200.0, 150.0, 0.0), (260.0, 210.0, 120.0), "BLOCK");
    c(&mut m, (300.0, 100.0, 0.0), (330.0, 300.0, 60.0), "BLOCK");
    m.entity("info_player_start", (64.0 + o, 192.0 + o, 24.0 + o), 0.0, &[]);
    m.finish(&format!("Box room offset by {o}"))
}

/// A fan of `n` thin wedges around a hub whose faces differ by small angles: slivers and
/// near-parallel partitions for the BSP's epsilon policy.
pub fn slivers(n: usize) -> RonMap3D {
    let mut m = Map::new();
    stress_room(&mut m, 256.0);
    m.colour("FAN", (160, 150, 100));
    let (cx, cy) = (512.0, 512.0);
    for i in 0..n {
        // Wedge i spans a tiny angle and is 4 units thick at its far end.
        let a0 = i as f64 * std::f64::consts::PI / n as f64;
        let a1 = a0 + 0.004 + 0.0005 * i as f64;
        let (r0, r1) = (40.0, 360.0);
        let p = |a: f64, r: f64| (cx + a.cos() * r, cy + a.sin() * r);
        bar(
            &mut m,
            (p((a0 + a1) * 0.5, r0).0, p((a0 + a1) * 0.5, r0).1, 40.0),
            (p((a0 + a1) * 0.5, r1).0, p((a0 + a1) * 0.5, r1).1, 40.0 + i as f64 * 0.01),
            1.0 + (a1 - a0) * r1,
            80.0,
            "FAN",
        );
    }
    m.finish("Slivers")
}

/// A lattice of blocks of different sizes side by side, so edges end in the middle of other
/// faces (T-junctions) everywhere: a rasterizer without the compiler's T-junction fix cracks.
pub fn tjunction_lattice(n: usize) -> RonMap3D {
    let mut m = Map::new();
    stress_room(&mut m, 320.0);
    m.colour("LATTICE", (120, 160, 120));
    let step = 512.0 / n as f64;
    for i in 0..n {
        for j in 0..n {
            let (x0, y0) = (256.0 + i as f64 * step, 256.0 + j as f64 * step);
            let hgt = 32.0 + ((i * 7 + j * 3) % 5) as f64 * 24.0;
            if (i + j) % 2 == 0 {
                m.cuboid((x0, y0, 0.0), (x0 + step, y0 + step, hgt), "LATTICE");
            } else {
                // Split into two halves of different heights.
                m.cuboid((x0, y0, 0.0), (x0 + step * 0.5, y0 + step, hgt * 0.5), "LATTICE");
                m.cuboid((x0 + step * 0.5, y0, 0.0), (x0 + step, y0 + step, hgt), "LATTICE");
            }
        }
    }
    m.finish("T-junction lattice")
}

/// Frames looking down at `(x, y)` from height `z`, turning.
fn overhead_path(x: f64, y: f64, z: f64, frames: usize) -> CameraPath {
    let frames = (0..frames)
        .map(|i| {
            let a = i as f64 / frames as f64 * 360.0;
            let r = 40.0 + 10.0 * i as f64;
            PathFrame {
                position: (x - a.to_radians().cos() * r, y - a.to_radians().sin() * r, z),
                yaw: a,
                pitch: -70.0,
            }
        })
        .collect();
    CameraPath { fov: 90.0, frames }
}

/// Frames on a circle of `radius` around `centre`, looking at it.
fn orbit_path(centre: V3, radius: f64, frames: usize) -> CameraPath {
    let frames = (0..frames)
        .map(|i| {
            let a = i as f64 / frames as f64 * std::f64::consts::TAU;
            let p = (centre.0 + a.cos() * radius, centre.1 + a.sin() * radius, centre.2 + 40.0);
            let yaw = (centre.1 - p.1).atan2(centre.0 - p.0).to_degrees();
            PathFrame { position: p, yaw, pitch: -15.0 }
        })
        .collect();
    CameraPath { fov: 90.0, frames }
}

/// Frames walking down the corridor, looking along it.
fn corridor_path(length: f64, frames: usize) -> CameraPath {
    let frames = (0..frames)
        .map(|i| PathFrame {
            position: (40.0 + i as f64 * (length * 0.05 / frames as f64), 64.0 + (i % 3) as f64 * 10.0 - 10.0, 60.0),
            yaw: 0.5 * (i % 5) as f64,
            pitch: 1.0,
        })
        .collect();
    CameraPath { fov: 90.0, frames }
}

type V3 = (f64, f64, f64);

struct Map {
    brushes: Vec<RonBrush>,
    patches: Vec<RonPatch>,
    entities: Vec<RonEntity>,
    materials: BTreeMap<String, (u8, u8, u8)>,
}

/// A rectangular opening in a wall: `(u0, u1)` along the wall, `(z0, z1)` in height.
#[derive(Clone, Copy)]
struct Opening {
    u: (f64, f64),
    z: (f64, f64),
}

impl Map {
    fn new() -> Self {
        Self { brushes: Vec::new(), patches: Vec::new(), entities: Vec::new(), materials: BTreeMap::new() }
    }

    fn cuboid(&mut self, min: V3, max: V3, material: &str) {
        self.brush(min, max, material, BrushContents::Solid, false);
    }

    fn brush(&mut self, min: V3, max: V3, material: &str, contents: BrushContents, detail: bool) {
        self.brushes.push(RonBrush {
            contents,
            detail,
            seals: true,
            sides: Vec::new(),
            cuboid: Some(RonCuboid { min, max, material: material.into(), top: None, bottom: None }),
        });
    }

    /// A wall slab with rectangular openings cut out, as few cuboids as the openings allow.
    /// `axis` 0: the wall spans y (u) at x in `across`; axis 1: it spans x (u) at y in `across`.
    fn wall(
        &mut self,
        axis: usize,
        across: (f64, f64),
        u: (f64, f64),
        z: (f64, f64),
        openings: &[Opening],
        material: &str,
    ) {
        let mut cuts: Vec<f64> = vec![u.0, u.1];
        for o in openings {
            cuts.push(o.u.0);
            cuts.push(o.u.1);
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let mid = (a + b) * 0.5;
            // The z-ranges of this column left after the openings over it.
            let mut holes: Vec<(f64, f64)> =
                openings.iter().filter(|o| o.u.0 <= mid && mid <= o.u.1).map(|o| o.z).collect();
            holes.sort_by(|x, y| x.0.total_cmp(&y.0));
            let mut z0 = z.0;
            for h in holes.iter().copied().chain(std::iter::once((z.1, z.1))) {
                if h.0 > z0 {
                    let (min, max) = if axis == 0 {
                        ((across.0, a, z0), (across.1, b, h.0))
                    } else {
                        ((a, across.0, z0), (b, across.1, h.0))
                    };
                    self.cuboid(min, max, material);
                }
                z0 = z0.max(h.1);
            }
        }
    }

    fn entity(&mut self, classname: &str, origin: V3, angle: f64, keys: &[(&str, &str)]) {
        self.entities.push(RonEntity {
            classname: classname.into(),
            origin: Some(origin),
            angle,
            keys: keys.iter().map(|(k, v)| ((*k).to_string(), (*v).to_string())).collect(),
        });
    }

    fn patch(&mut self, p: RonPatch) {
        self.patches.push(p);
    }

    fn colour(&mut self, name: &str, c: (u8, u8, u8)) {
        self.materials.insert(name.into(), c);
    }

    fn finish(self, name: &str) -> RonMap3D {
        RonMap3D {
            version: MAP3D_VERSION,
            name: name.into(),
            materials: self.materials,
            brushes: self.brushes,
            patches: self.patches,
            entities: self.entities,
        }
    }
}

const T: f64 = 16.0;

/// Three rooms in a row joined by doorways, each a different height, the last a step up.
pub fn rooms() -> RonMap3D {
    let mut m = Map::new();
    m.colour("STONE", (150, 140, 120));
    m.colour("WOOD", (140, 100, 60));
    m.colour("FLOOR", (110, 110, 120));
    // Room x-ranges, ceiling heights and floor heights.
    let rooms = [((0.0, 384.0), 160.0, 0.0), ((400.0, 784.0), 224.0, 0.0), ((800.0, 1184.0), 192.0, 16.0)];
    let (y0, y1) = (0.0, 384.0);
    let door = |floor: f64| Opening { u: (160.0, 224.0), z: (floor, floor + 112.0) };
    for (i, &((x0, x1), ceil, floor)) in rooms.iter().enumerate() {
        m.brush((x0, y0, floor - T), (x1, y1, floor), "FLOOR", BrushContents::Solid, false);
        m.cuboid((x0, y0, ceil), (x1, y1, ceil + T), "STONE");
        m.wall(1, (y0 - T, y0), (x0, x1), (floor - T, ceil + T), &[], "STONE");
        m.wall(1, (y1, y1 + T), (x0, x1), (floor - T, ceil + T), &[], "STONE");
        if i == 0 {
            m.wall(0, (x0 - T, x0), (y0 - T, y1 + T), (floor - T, ceil + T), &[], "STONE");
        }
        if i == rooms.len() - 1 {
            m.wall(0, (x1, x1 + T), (y0 - T, y1 + T), (floor - T, ceil + T), &[], "STONE");
        } else {
            // The wall to the next room, with a doorway at the higher of the two floors.
            let next = rooms[i + 1];
            let top = ceil.max(next.1) + T;
            let low = floor.min(next.2) - T;
            m.wall(0, (x1, x1 + T), (y0 - T, y1 + T), (low, top), &[door(floor.max(next.2))], "WOOD");
        }
    }
    // The step up into the last room fills the doorway's floor.
    m.cuboid((784.0, 160.0, 0.0), (800.0, 224.0, 16.0), "FLOOR");
    m.entity("info_player_start", (64.0, 192.0, 24.0), 0.0, &[]);
    for &((x0, x1), ceil, _) in &rooms {
        m.entity("light", ((x0 + x1) * 0.5, 192.0, ceil - 32.0), 0.0, &[("light", "300")]);
    }
    m.finish("Three rooms")
}

/// A pillared hall with stairs up to a gallery, a window onto a side room, a sunken pool of
/// water, a skylight, a detail table and a clip brush.
pub fn hall() -> RonMap3D {
    let mut m = Map::new();
    m.colour("MARBLE", (170, 165, 155));
    m.colour("PILLAR", (190, 180, 150));
    m.colour("STEP", (130, 120, 110));
    m.colour("TILE", (90, 110, 130));
    m.colour("GALLERY", (120, 90, 80));
    m.colour("TABLE", (120, 80, 40));
    // The hall: x 0..1024, y 0..768, z 0..256. The pool: x 640..896, y 96..352, 96 deep.
    let (hx, hy, hz) = (1024.0, 768.0, 256.0);
    // Floor around the pool (four slabs) and the pool's basin.
    m.cuboid((0.0, 0.0, -T), (hx, 96.0, 0.0), "MARBLE");
    m.cuboid((0.0, 352.0, -T), (hx, hy, 0.0), "MARBLE");
    m.cuboid((0.0, 96.0, -T), (640.0, 352.0, 0.0), "MARBLE");
    m.cuboid((896.0, 96.0, -T), (hx, 352.0, 0.0), "MARBLE");
    m.cuboid((640.0, 96.0, -96.0 - T), (896.0, 352.0, -96.0), "TILE");
    m.wall(0, (640.0 - T, 640.0), (96.0, 352.0), (-96.0 - T, -T), &[], "TILE");
    m.wall(0, (896.0, 896.0 + T), (96.0, 352.0), (-96.0 - T, -T), &[], "TILE");
    m.wall(1, (96.0 - T, 96.0), (640.0 - T, 896.0 + T), (-96.0 - T, -T), &[], "TILE");
    m.wall(1, (352.0, 352.0 + T), (640.0 - T, 896.0 + T), (-96.0 - T, -T), &[], "TILE");
    m.brush((640.0, 96.0, -96.0), (896.0, 352.0, -8.0), "*WATER1", BrushContents::Water, false);
    // Ceiling with a skylight over the middle, closed above by sky.
    let sky = ((384.0, 640.0), (320.0, 448.0));
    m.cuboid((0.0, 0.0, hz), (sky.0 .0, hy, hz + T), "MARBLE");
    m.cuboid((sky.0 .1, 0.0, hz), (hx, hy, hz + T), "MARBLE");
    m.cuboid((sky.0 .0, 0.0, hz), (sky.0 .1, sky.1 .0, hz + T), "MARBLE");
    m.cuboid((sky.0 .0, sky.1 .1, hz), (sky.0 .1, hy, hz + T), "MARBLE");
    m.wall(0, (sky.0 .0 - T, sky.0 .0), (sky.1 .0, sky.1 .1), (hz, hz + 64.0), &[], "MARBLE");
    m.wall(0, (sky.0 .1, sky.0 .1 + T), (sky.1 .0, sky.1 .1), (hz, hz + 64.0), &[], "MARBLE");
    m.wall(1, (sky.1 .0 - T, sky.1 .0), (sky.0 .0 - T, sky.0 .1 + T), (hz, hz + 64.0), &[], "MARBLE");
    m.wall(1, (sky.1 .1, sky.1 .1 + T), (sky.0 .0 - T, sky.0 .1 + T), (hz, hz + 64.0), &[], "MARBLE");
    m.brush(
        (sky.0 .0 - T, sky.1 .0 - T, hz + 64.0),
        (sky.0 .1 + T, sky.1 .1 + T, hz + 64.0 + T),
        "SKY1",
        BrushContents::Sky,
        false,
    );
    // Outer walls. West: solid. North: a doorway at gallery level (z 128) into the upper room.
    // East: a window (z 64..160) and a doorway onto the side room. South: solid.
    m.wall(0, (-T, 0.0), (-T, hy + T), (-T, hz + T), &[], "MARBLE");
    m.wall(1, (-T, 0.0), (-T, hx + T), (-T, hz + T), &[], "MARBLE");
    m.wall(1, (hy, hy + T), (-T, hx + T), (-T, hz + T), &[Opening { u: (96.0, 192.0), z: (128.0, 240.0) }], "MARBLE");
    m.wall(
        0,
        (hx, hx + T),
        (-T, hy + T),
        (-T, hz + T),
        &[Opening { u: (448.0, 640.0), z: (64.0, 160.0) }, Opening { u: (128.0, 224.0), z: (0.0, 112.0) }],
        "MARBLE",
    );
    // Pillars: two rows of three.
    for x in [256.0, 512.0, 768.0] {
        for y in [192.0, 576.0] {
            if (640.0..=896.0).contains(&x) && (96.0..=352.0).contains(&y) {
                continue;
            }
            m.cuboid((x - 24.0, y - 24.0, 0.0), (x + 24.0, y + 24.0, hz), "PILLAR");
        }
    }
    // Stairs along the north wall up to a gallery at z 128 (8 steps of 16 × 32).
    for k in 0..8 {
        let x0 = 352.0 - 32.0 * f64::from(k);
        m.cuboid((x0 - 32.0, hy - 128.0, 0.0), (x0, hy, 16.0 * f64::from(k + 1)), "STEP");
    }
    m.cuboid((0.0, hy - 128.0, 0.0), (96.0, hy, 128.0), "GALLERY");
    // The upper room beyond the north doorway: x 96..192 wide passage, then a room.
    let (ux0, ux1, uy0, uy1, uz0, uz1) = (0.0, 384.0, hy + T, hy + T + 256.0, 128.0, 256.0);
    m.cuboid((ux0, uy0, uz0 - T), (ux1, uy1, uz0), "GALLERY");
    m.cuboid((ux0, uy0, uz1), (ux1, uy1, uz1 + T), "GALLERY");
    m.wall(0, (ux0 - T, ux0), (uy0, uy1 + T), (uz0 - T, uz1 + T), &[], "GALLERY");
    m.wall(0, (ux1, ux1 + T), (uy0, uy1 + T), (uz0 - T, uz1 + T), &[], "GALLERY");
    m.wall(1, (uy1, uy1 + T), (ux0 - T, ux1 + T), (uz0 - T, uz1 + T), &[], "GALLERY");
    // The side room east of the hall, seen through the window.
    let (sx0, sx1, sy0, sy1, sz) = (hx + T, hx + T + 320.0, 64.0, 704.0, 192.0);
    m.cuboid((sx0, sy0, -T), (sx1, sy1, 0.0), "TILE");
    m.cuboid((sx0, sy0, sz), (sx1, sy1, sz + T), "MARBLE");
    m.wall(1, (sy0 - T, sy0), (sx0, sx1 + T), (-T, sz + T), &[], "MARBLE");
    m.wall(1, (sy1, sy1 + T), (sx0, sx1 + T), (-T, sz + T), &[], "MARBLE");
    m.wall(0, (sx1, sx1 + T), (sy0 - T, sy1 + T), (-T, sz + T), &[], "MARBLE");
    // A detail table (does not split the vis tree) and a clip brush fencing the gallery's edge.
    m.brush((160.0, 288.0, 0.0), (288.0, 352.0, 40.0), "TABLE", BrushContents::Solid, true);
    m.brush((0.0, hy - 136.0, 128.0), (96.0, hy - 128.0, 176.0), "CLIP", BrushContents::Clip, false);
    m.entity("info_player_start", (96.0, 96.0, 24.0), 45.0, &[]);
    m.entity("light", (512.0, 384.0, 200.0), 0.0, &[("light", "400")]);
    m.entity("light", (192.0, hy + 128.0 + T, 224.0), 0.0, &[("light", "250")]);
    m.finish("Pillared hall")
}
