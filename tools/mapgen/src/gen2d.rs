//! The generator of our 2D maps in `maps/`: each map is written as sector outlines with heights
//! and looks, and `MapBuilder` derives the lines. `cargo run --example gen-maps` rewrites the RON
//! files; `tests/maps.rs` checks the committed files still equal this output.
//! (`maps/room.ron` is written by hand and not generated.)

use sightline::source::builder::{ngon, rect, MapBuilder, SectorSpec};
use sightline::source::map2d::ThingKind;
use sightline::source::Map2D;

/// Every generated map: (file name under `maps/`, map).
pub fn all() -> Vec<(&'static str, Map2D)> {
    vec![("pillars.ron", pillars()), ("sectors.ron", sectors()), ("courtyard.ron", courtyard())]
}

fn square(cx: f64, cy: f64, half: f64) -> Vec<(f64, f64)> {
    rect(cx - half, cy - half, cx + half, cy + half)
}

/// A hall with square and octagonal pillars (a non-convex room) and a low alcove.
pub fn pillars() -> Map2D {
    let mut b = MapBuilder::new("Pillared hall");
    let mut hall =
        SectorSpec::rect(0.0, 0.0, 1024.0, 768.0, 0.0, 192.0).light(176).looks("FLAT5", "CEIL1", "MARBLE", "TRIM");
    for (x, y) in [(192.0, 192.0), (192.0, 576.0), (832.0, 192.0), (832.0, 576.0)] {
        hall = hall.hole(square(x, y, 32.0));
    }
    hall = hall.hole(ngon(512.0, 384.0, 72.0, 8));
    b.sector(hall);
    b.sector(
        SectorSpec::rect(1024.0, 320.0, 1152.0, 448.0, 0.0, 128.0).light(144).looks("FLAT5", "CEIL1", "MARBLE", "TRIM"),
    );
    b.thing(ThingKind::PlayerStart, 96.0, 384.0, 0.0);
    b.colour("MARBLE", 170, 160, 150);
    b.build()
}

/// Several sectors: steps up to a second room with a raised platform, windows (two-sided lines
/// with upper and lower walls) and a door-height opening into a third room, a too-low crawl
/// opening and a slit narrower than the player.
pub fn sectors() -> Map2D {
    let mut b = MapBuilder::new("Steps, windows and a door");
    let looks = |s: SectorSpec| s.looks("FLOOR4_8", "CEIL3_5", "STARTAN3", "STEP1");
    // Room A, where the player starts.
    b.sector(looks(SectorSpec::rect(0.0, 0.0, 512.0, 512.0, 0.0, 160.0)).light(192));
    // Four steps of 16 up to room B.
    for i in 0..4 {
        let x = 512.0 + 64.0 * f64::from(i);
        b.sector(looks(SectorSpec::rect(x, 192.0, x + 64.0, 320.0, 16.0 * f64::from(i + 1), 224.0)).light(160));
    }
    // Room B with a raised platform (48 above its floor: too high to step onto).
    let platform = rect(928.0, 160.0, 1120.0, 352.0);
    b.sector(looks(SectorSpec::rect(768.0, 0.0, 1280.0, 512.0, 64.0, 288.0)).light(200).hole(platform.clone()));
    b.sector(looks(SectorSpec::new(platform, 112.0, 288.0)).light(224));
    // Room C beyond a 16-unit wall with two windows and a door-height opening.
    b.sector(looks(SectorSpec::rect(0.0, 528.0, 512.0, 1040.0, 0.0, 160.0)).light(176));
    for x in [96.0, 288.0] {
        b.sector(looks(SectorSpec::rect(x, 512.0, x + 128.0, 528.0, 48.0, 112.0)).light(176));
    }
    b.sector(looks(SectorSpec::rect(448.0, 512.0, 496.0, 528.0, 0.0, 72.0)).light(176));
    // Closet E behind an opening 40 high (the player is 56): seen, not entered.
    b.sector(looks(SectorSpec::rect(528.0, 800.0, 720.0, 992.0, 0.0, 128.0)).light(144));
    b.sector(looks(SectorSpec::rect(512.0, 864.0, 528.0, 928.0, 0.0, 40.0)).light(144));
    // Closet F behind a slit 24 wide (the player is 32).
    b.sector(looks(SectorSpec::rect(960.0, 528.0, 1152.0, 720.0, 64.0, 192.0)).light(160));
    b.sector(looks(SectorSpec::rect(1040.0, 512.0, 1064.0, 528.0, 64.0, 192.0)).light(160));
    b.thing(ThingKind::PlayerStart, 128.0, 256.0, 0.0);
    b.build()
}

/// An opening sector in the wall band between two areas.
fn opening(b: &mut MapBuilder, r: (f64, f64, f64, f64), floor: f64, ceiling: f64, light: u8) {
    b.sector(
        SectorSpec::rect(r.0, r.1, r.2, r.3, floor, ceiling)
            .light(light)
            .looks("FLOOR7_1", "CEIL5_1", "BRICK", "DOORTRAK"),
    );
}

/// The larger map: a sky-lit courtyard with a fountain and trees, four wings (a pillared hall,
/// a staircase hall, a sunken colonnade, a dark hall with a walkway) and four corner rooms, all
/// joined by door-height openings through 64-unit walls.
pub fn courtyard() -> Map2D {
    let mut b = MapBuilder::new("Courtyard");
    // Courtyard with fountain and four trees.
    let fountain = ngon(1536.0, 1536.0, 128.0, 16);
    let basin = ngon(1536.0, 1536.0, 80.0, 12);
    let mut yard = SectorSpec::rect(1024.0, 1024.0, 2048.0, 2048.0, 0.0, 384.0)
        .light(224)
        .looks("GRASS1", "F_SKY1", "STONE2", "STONE3")
        .hole(fountain.clone());
    for (x, y) in [(1280.0, 1792.0), (1792.0, 1792.0), (1792.0, 1280.0), (1280.0, 1280.0)] {
        yard = yard.hole(ngon(x + 40.0, y - 40.0, 24.0, 6));
    }
    b.sector(yard);
    b.sector(
        SectorSpec::new(fountain, 24.0, 384.0)
            .light(224)
            .looks("FLAT19", "F_SKY1", "STONE2", "MARBLE1")
            .hole(basin.clone()),
    );
    b.sector(SectorSpec::new(basin, 8.0, 384.0).light(224).looks("FWATER1", "F_SKY1", "STONE2", "MARBLE1"));

    // Openings between the courtyard and the wings, three per side.
    for k in 0..3 {
        let a = 1216.0 + 256.0 * f64::from(k);
        opening(&mut b, (a, 2048.0, a + 128.0, 2112.0), 0.0, 112.0, 192); // north
        opening(&mut b, (2048.0, a, 2112.0, a + 128.0), 0.0, 112.0, 192); // east
        opening(&mut b, (a, 960.0, a + 128.0, 1024.0), -16.0, 112.0, 176); // south (steps down)
        opening(&mut b, (960.0, a, 1024.0, a + 128.0), 8.0, 112.0, 160); // west
    }

    // North wing: a pillared hall.
    let mut north = SectorSpec::rect(1024.0, 2112.0, 2048.0, 2560.0, 0.0, 224.0)
        .light(176)
        .looks("FLOOR0_1", "CEIL3_3", "STARTAN2", "STEP2");
    for i in 0..7 {
        north = north.hole(square(1152.0 + 128.0 * f64::from(i), 2336.0, 24.0));
    }
    b.sector(north);

    // East wing: a staircase of eight steps up to a landing.
    b.sector(
        SectorSpec::rect(2112.0, 1024.0, 2560.0, 2048.0, 0.0, 256.0)
            .light(168)
            .looks("FLOOR5_1", "CEIL5_2", "BROWN1", "STEP3")
            .hole(rect(2368.0, 1088.0, 2496.0, 1984.0)),
    );
    for i in 0..8 {
        let y = 1088.0 + 64.0 * f64::from(i);
        b.sector(
            SectorSpec::rect(2368.0, y, 2496.0, y + 64.0, 16.0 * f64::from(i + 1), 256.0)
                .light(168)
                .looks("STEP3", "CEIL5_2", "BROWN1", "STEP3"),
        );
    }
    b.sector(
        SectorSpec::rect(2368.0, 1600.0, 2496.0, 1984.0, 128.0, 256.0)
            .light(200)
            .looks("FLOOR5_1", "CEIL5_2", "BROWN1", "STEP3"),
    );

    // South wing: a sunken colonnade.
    let mut south = SectorSpec::rect(1024.0, 512.0, 2048.0, 960.0, -32.0, 160.0)
        .light(152)
        .looks("FLOOR6_2", "CEIL1", "GRAY1", "STEP4");
    for i in 0..4 {
        south = south.hole(ngon(1152.0 + 256.0 * f64::from(i), 736.0, 32.0, 10));
    }
    b.sector(south);

    // West wing: a dark hall with a raised walkway and wall stubs.
    b.sector(
        SectorSpec::rect(512.0, 1024.0, 960.0, 2048.0, 16.0, 144.0)
            .light(112)
            .looks("FLOOR1_1", "CEIL4_1", "COMPBLUE", "STEP5")
            .hole(rect(576.0, 1088.0, 640.0, 1984.0))
            .hole(rect(704.0, 1216.0, 896.0, 1248.0))
            .hole(rect(704.0, 1472.0, 896.0, 1504.0))
            .hole(rect(704.0, 1728.0, 896.0, 1760.0)),
    );
    b.sector(
        SectorSpec::rect(576.0, 1088.0, 640.0, 1984.0, 48.0, 144.0)
            .light(128)
            .looks("FLOOR1_1", "CEIL4_1", "COMPBLUE", "STEP5"),
    );

    // Corner rooms and their openings.
    let corner = |b: &mut MapBuilder, r: (f64, f64, f64, f64), floor: f64, light: u8, wall: &str| {
        b.sector(
            SectorSpec::rect(r.0, r.1, r.2, r.3, floor, floor + 192.0)
                .light(light)
                .looks("FLOOR0_3", "CEIL3_1", wall, "STEP6"),
        );
    };
    corner(&mut b, (512.0, 512.0, 960.0, 960.0), 0.0, 160, "PIPE2"); // south-west
    opening(&mut b, (960.0, 640.0, 1024.0, 768.0), -16.0, 128.0, 160);
    opening(&mut b, (640.0, 960.0, 768.0, 1024.0), 8.0, 128.0, 140);
    corner(&mut b, (2112.0, 2112.0, 2560.0, 2560.0), 0.0, 208, "TEKWALL1"); // north-east
    opening(&mut b, (2048.0, 2240.0, 2112.0, 2368.0), 0.0, 128.0, 192);
    opening(&mut b, (2176.0, 2048.0, 2304.0, 2112.0), 0.0, 128.0, 192);
    corner(&mut b, (512.0, 2112.0, 960.0, 2560.0), 16.0, 136, "WOOD1"); // north-west
    opening(&mut b, (704.0, 2048.0, 832.0, 2112.0), 16.0, 128.0, 136);
    opening(&mut b, (960.0, 2240.0, 1024.0, 2368.0), 8.0, 128.0, 156);
    corner(&mut b, (2112.0, 512.0, 2560.0, 960.0), -32.0, 184, "SUPPORT2"); // south-east
    opening(&mut b, (2048.0, 640.0, 2112.0, 768.0), -32.0, 128.0, 168);
    opening(&mut b, (2176.0, 960.0, 2304.0, 1024.0), -16.0, 128.0, 176);

    b.thing(ThingKind::PlayerStart, 1088.0, 1536.0, 0.0);
    // Dynamic objects in the courtyard (drawn as boxes through the depth buffer).
    b.thing(ThingKind::Decoration, 1280.0, 1536.0, 0.0);
    b.thing(ThingKind::Item, 1400.0, 1450.0, 0.0);
    b.thing(ThingKind::Monster, 1536.0, 1600.0, 180.0);
    b.thing(ThingKind::Decoration, 1200.0, 1300.0, 0.0);
    b.colour("GRASS1", 70, 120, 50);
    b.colour("FWATER1", 40, 80, 170);
    b.build()
}
