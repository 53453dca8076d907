//! The generator of our 3D brush maps in `maps/`: rooms are described as boxes with openings,
//! and the walls around them become cuboid brushes. `cargo run --example gen-maps` rewrites the
//! RON files; the test suite checks the committed files still equal this output.
//! (`maps/box.ron` is written by hand and not generated.) Units are Quake's: the player is a
//! 32×32×56 box whose origin is 24 above its feet; a step is at most 18 high.

use std::collections::BTreeMap;

use sightline::source::map3d::{BrushContents, RonBrush, RonCuboid, RonEntity, RonMap3D, MAP3D_VERSION};

/// Every generated 3D map: (file name under `maps/`, map).
pub fn all() -> Vec<(&'static str, RonMap3D)> {
    vec![("rooms.ron", rooms()), ("hall.ron", hall())]
}

type V3 = (f64, f64, f64);

struct Map {
    brushes: Vec<RonBrush>,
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
        Self { brushes: Vec::new(), entities: Vec::new(), materials: BTreeMap::new() }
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
    fn wall(&mut self, axis: usize, across: (f64, f64), u: (f64, f64), z: (f64, f64), openings: &[Opening], material: &str) {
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
                    let (min, max) = if axis == 0 { ((across.0, a, z0), (across.1, b, h.0)) } else { ((a, across.0, z0), (b, across.1, h.0)) };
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

    fn colour(&mut self, name: &str, c: (u8, u8, u8)) {
        self.materials.insert(name.into(), c);
    }

    fn finish(self, name: &str) -> RonMap3D {
        RonMap3D { version: MAP3D_VERSION, name: name.into(), materials: self.materials, brushes: self.brushes, entities: self.entities }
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
    m.brush((sky.0 .0 - T, sky.1 .0 - T, hz + 64.0), (sky.0 .1 + T, sky.1 .1 + T, hz + 64.0 + T), "SKY1", BrushContents::Sky, false);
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
