//! Texture sources native maps name: a 2D map's `textures` list (Doom WADs, PNG folders) and
//! PNG folders in a 3D map's worldspawn `wad` key.

use std::path::Path;

use sightline::compile::{compile, CompileOptions};
use sightline::vis::VisMode;

use super::helpers::{freedoom, root, run, scratch};

/// `maps/room.ron` with a `textures` list.
fn room_with(sources: &str) -> String {
    let text = std::fs::read_to_string(root().join("maps/room.ron")).unwrap();
    text.replacen("    name: \"One room\",\n", &format!("    name: \"One room\",\n    textures: [{sources}],\n"), 1)
}

/// A 64x64 PNG: vertical stripes of `a` and `b`, 8 texels wide.
fn stripes(path: &Path, a: [u8; 3], b: [u8; 3]) {
    let img = image::RgbImage::from_fn(64, 64, |x, _| image::Rgb(if (x / 8) % 2 == 0 { a } else { b }));
    img.save(path).unwrap();
}

fn fast() -> CompileOptions {
    CompileOptions { vis: VisMode::Fast, ..CompileOptions::default() }
}

/// The room's walls and flats from a folder of PNGs: each picture in the level, its texels the
/// palette's nearest colours to the PNG's (a palette of the folder's own), and a name the
/// folder lacks counted in one warning.
#[test]
fn a_2d_map_takes_its_pictures_from_a_png_folder_it_names() {
    let dir = scratch("tex-png-2d");
    std::fs::create_dir(dir.join("pics")).unwrap();
    stripes(&dir.join("pics/startan3.png"), [200, 40, 40], [240, 200, 60]);
    stripes(&dir.join("pics/FLOOR4_8.png"), [40, 160, 40], [20, 60, 20]);
    stripes(&dir.join("pics/CEIL3_5.PNG"), [40, 40, 200], [150, 150, 230]);
    std::fs::write(dir.join("pics/notes.txt"), "not a picture").unwrap();
    let path = dir.join("room.ron");
    std::fs::write(&path, room_with("\"pics\"")).unwrap();
    let (source, warnings) = sightline::source::load(&path, None, &Default::default()).unwrap();
    let msgs: Vec<&str> = warnings.iter().map(|w| w.message.as_str()).collect();
    let missing: Vec<&&str> = msgs.iter().filter(|m| m.contains("in none of the map's texture sources")).collect();
    assert_eq!(missing.len(), 1, "{msgs:?}");
    assert!(missing[0].starts_with("1 picture(s)") && missing[0].contains("BROWN1"), "{msgs:?}");
    let (level, _) = compile(&source, &path, &fast(), warnings).unwrap();
    let surf = level.surfaces.as_ref().expect("textured");
    let cases: [(&str, [[u8; 3]; 2]); 3] = [
        ("STARTAN3", [[200, 40, 40], [240, 200, 60]]),
        ("FLOOR4_8", [[40, 160, 40], [20, 60, 20]]),
        ("CEIL3_5", [[40, 40, 200], [150, 150, 230]]),
    ];
    for (name, colours) in cases {
        let t = surf.textures.iter().find(|t| t.name == name).unwrap_or_else(|| panic!("{name} not in the level"));
        assert_eq!((t.width, t.height), (64, 64), "{name}");
        for (x, want) in [(0usize, colours[0]), (8, colours[1])] {
            let got = surf.palette.rgb[usize::from(t.pixels[x])];
            let err = (0..3).map(|k| (i32::from(got[k]) - i32::from(want[k])).abs()).max().unwrap();
            assert!(err <= 8, "{name} texel {x}: {got:?} for {want:?}");
            // Darkened through the light rows, it stays its own colour: the palette holds each
            // picture's darker shades, as Doom's does.
            for row in [8usize, 16, 24] {
                let dim = surf.palette.rgb[usize::from(surf.palette.colormap[row * 256 + usize::from(t.pixels[x])])];
                let f = 1.0 - row as f64 / 32.0;
                let err = (0..3).map(|k| (f64::from(dim[k]) - f64::from(want[k]) * f).abs()).fold(0.0, f64::max);
                assert!(err <= 20.0, "{name} texel {x} at light row {row}: {dim:?} for {want:?} x {f}");
            }
        }
    }
    assert!(surf.textures.iter().all(|t| t.name != "BROWN1"), "BROWN1 is drawn in flat colour");
    // The same map without the list is procedural: the folder's pictures are what changed it.
    let plain = dir.join("plain.ron");
    std::fs::write(&plain, std::fs::read_to_string(root().join("maps/room.ron")).unwrap()).unwrap();
    let (p, w) = sightline::source::load(&plain, None, &Default::default()).unwrap();
    let (pl, _) = compile(&p, &plain, &fast(), w).unwrap();
    assert_ne!(
        pl.surfaces.unwrap().textures.iter().find(|t| t.name == "STARTAN3").unwrap().pixels[..16],
        surf.textures.iter().find(|t| t.name == "STARTAN3").unwrap().pixels[..16]
    );
}

/// `textures: ["freedoom2.wad"]` found through `--wad-path`: the room's walls and flats are
/// Freedoom's, byte for byte the pictures a Freedoom map imported from the WAD gets.
#[test]
fn a_2d_map_naming_a_doom_wad_draws_its_pictures() {
    let iwad = freedoom("freedoom2");
    let dir = scratch("tex-doom-2d");
    let path = dir.join("room.ron");
    std::fs::write(&path, room_with("\"freedoom2.wad\"")).unwrap();
    let out = dir.join("room.lvl");
    let wad_dir = iwad.parent().unwrap().to_str().unwrap();
    let r = run(
        "mapc",
        &["build", path.to_str().unwrap(), "--vis", "fast", "--wad-path", wad_dir, "-o", out.to_str().unwrap()],
    );
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let level = sightline::level::io::load(&out).unwrap();
    let surf = level.surfaces.as_ref().expect("textured");
    let wad = sightline::source::wad::Wad::open(&iwad).unwrap();
    let names: std::collections::BTreeSet<String> =
        ["STARTAN3", "BROWN1", "FLOOR4_8", "CEIL3_5"].iter().map(|s| (*s).to_string()).collect();
    let art =
        sightline::source::wad::textures::load_art(&wad, &names, "SKY1", &Default::default(), &Default::default())
            .unwrap();
    for n in &names {
        let t = surf.textures.iter().find(|t| &t.name == n).unwrap_or_else(|| panic!("{n} not in the level"));
        let want = art.walls.get(n).or_else(|| art.flats.get(n)).unwrap();
        assert_eq!(t.pixels, want.pixels, "{n}");
    }
    assert_eq!(surf.palette.rgb[..], art.palette[..], "PLAYPAL");
    // The first entry holding a name gives it: a folder listed before the WAD overrides its
    // STARTAN3 (in PLAYPAL's nearest colours), the WAD gives the rest.
    std::fs::create_dir(dir.join("pics")).unwrap();
    stripes(&dir.join("pics/STARTAN3.png"), [200, 40, 40], [240, 200, 60]);
    let first = dir.join("first.ron");
    std::fs::write(&first, room_with("\"pics\", \"freedoom2.wad\"")).unwrap();
    let import = sightline::source::ImportOptions {
        wad_paths: vec![iwad.parent().unwrap().to_path_buf()],
        ..Default::default()
    };
    let (src, w) = sightline::source::load(&first, None, &import).unwrap();
    let (lv, _) = compile(&src, &first, &fast(), w).unwrap();
    let s2 = lv.surfaces.as_ref().unwrap();
    let start = s2.textures.iter().find(|t| t.name == "STARTAN3").unwrap();
    let red = s2.palette.rgb[usize::from(start.pixels[0])];
    assert!(red[0] > 120 && red[1] < 90 && red[2] < 90, "STARTAN3 is not the folder's: {red:?}");
    let brown = s2.textures.iter().find(|t| t.name == "BROWN1").unwrap();
    assert_eq!(brown.pixels, art.walls["BROWN1"].pixels, "BROWN1 is not the WAD's");
    // Without --wad-path the WAD is not found: named in a warning, and the map still compiles
    // (procedural pictures).
    let r = run("mapc", &["build", path.to_str().unwrap(), "--vis", "fast", "-o", out.to_str().unwrap(), "--force"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert!(err.contains("freedoom2.wad") && err.contains("--wad-path"), "{err}");
}

/// The test room (brushmaps' six slabs) as a native 3D map, every side in `material`, its
/// worldspawn `wad` key naming the folder `pics`.
fn room_3d(dir: &Path, material: &str) -> std::path::PathBuf {
    let mut brushes = String::new();
    for (min, max) in super::brushmaps::ROOM_SLABS {
        brushes += &format!(
            "Brush(cuboid: Cuboid(min: ({}, {}, {}), max: ({}, {}, {}), material: \"{material}\")),\n",
            min[0], min[1], min[2], max[0], max[1], max[2]
        );
    }
    let text = format!(
        "Map3D(\n    version: 1,\n    name: \"png-room\",\n    brushes: [\n{brushes}    ],\n    entities: [\n        \
         (classname: \"worldspawn\", keys: {{\"wad\": \"pics\"}}),\n        \
         (classname: \"info_player_start\", origin: Some((0, 0, 24))),\n    ],\n)\n"
    );
    let path = dir.join("room.ron");
    std::fs::write(&path, &text).unwrap();
    path
}

/// A 3D map's worldspawn `wad` key naming a PNG folder: four mip levels per picture, texels
/// close to the PNG's colours, none in Quake's full-bright range.
#[test]
fn a_3d_map_takes_pictures_from_a_png_folder_in_its_wad_key() {
    let dir = scratch("tex-png-3d");
    std::fs::create_dir(dir.join("pics")).unwrap();
    stripes(&dir.join("pics/rock.png"), [120, 90, 60], [60, 45, 30]);
    let path = room_3d(&dir, "rock");
    let (source, warnings) = sightline::source::load(&path, None, &Default::default()).unwrap();
    assert!(warnings.iter().all(|w| !w.message.contains("checkerboards")), "{warnings:?}");
    let (level, _) = compile(&source, &path, &fast(), warnings).unwrap();
    let surf = level.surfaces.as_ref().expect("textured from pics/");
    let k = surf.textures.iter().position(|t| t.name == "ROCK").expect("ROCK loaded");
    assert_eq!(surf.mips[k], 4, "four mip levels");
    let t = &surf.textures[k];
    assert!(t.pixels.iter().all(|&p| p < 224), "a texel in the full-bright range");
    let got = surf.palette.rgb[usize::from(t.pixels[0])];
    assert!((0..3).all(|c| (i32::from(got[c]) - [120, 90, 60][c]).abs() <= 8), "{got:?}");
    assert_eq!(surf.texinfo.iter().filter(|ti| ti.texture == k as u32).count(), level.faces.len());
}

/// A picture that is not a PNG, or is too large, stops the compile with its file named, and
/// nothing is written.
#[test]
fn a_broken_picture_in_a_texture_folder_is_an_error_naming_it() {
    let dir = scratch("tex-bad");
    std::fs::create_dir(dir.join("pics")).unwrap();
    std::fs::write(dir.join("pics/STARTAN3.png"), b"\x89PNG\r\n\x1a\n truncated").unwrap();
    let path = dir.join("room.ron");
    std::fs::write(&path, room_with("\"pics\"")).unwrap();
    let out = dir.join("room.lvl");
    let r = run("mapc", &["build", path.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success(), "{err}");
    assert!(err.contains("STARTAN3.png") && err.contains("PNG"), "{err}");
    assert!(!out.exists(), "a level was written");
    // A picture past 4096 texels a side is refused by its declared size.
    image::RgbImage::new(5000, 1).save(dir.join("pics/STARTAN3.png")).unwrap();
    let r = run("mapc", &["build", path.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success() && err.contains("5000x1") && err.contains("4096"), "{err}");
    assert!(!out.exists(), "a level was written");
    // The texels a map reads from its folders are bounded: three of the largest pictures are
    // one too many, refused by the third's declared size before it is decoded.
    for n in ["STARTAN3", "FLOOR4_8", "CEIL3_5"] {
        image::RgbImage::new(4096, 4096).save(dir.join(format!("pics/{n}.png"))).unwrap();
    }
    let r = run("mapc", &["build", path.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success() && err.contains("33554432 texels a map"), "{err}");
    assert!(err.contains("STARTAN3.png"), "the third picture in name order is named: {err}");
    assert!(!out.exists(), "a level was written");
}

/// Quake repeats a texture at its own width, Doom at the largest power of two not above it: a
/// 96-wide Quake texture (LibreQuake's `met_*_trim28`) shows its last 32 columns, in every exact
/// method alike, in the textured look (per pixel) and the lit one (surfaces).
#[test]
fn a_quake_texture_repeats_at_its_own_width_in_every_method() {
    use sightline::render::{Camera, Cull, Framebuffer, Method, RenderOptions, Renderer, Scene, Shading};
    let dir = scratch("tex-wrap-96");
    std::fs::create_dir(dir.join("pics")).unwrap();
    // Columns 0..64 red, 64..96 blue: a 64-texel wrap never shows blue.
    let img = image::RgbImage::from_fn(96, 64, |x, _| image::Rgb(if x < 64 { [200, 30, 30] } else { [30, 30, 200] }));
    img.save(dir.join("pics/trim96.png")).unwrap();
    let path = room_3d(&dir, "trim96");
    let (source, warnings) = sightline::source::load(&path, None, &Default::default()).unwrap();
    let (level, _) = compile(&source, &path, &CompileOptions::default(), warnings).unwrap();
    let scene = Scene::new(level);
    let mut r = Renderer::new();
    let cam = Camera { position: sightline::glam::DVec3::new(0.0, 0.0, 64.0), yaw: 0.0, pitch: 0.0, hfov: 100.0 };
    for shading in [Shading::Fullbright, Shading::default()] {
        let mut frames = Vec::new();
        for (method, cull) in [
            (Method::Raycast, Cull::BACKFACE_ONLY),
            (Method::ZBuffer, Cull::BACKFACE_ONLY),
            (Method::FrontToBack, Cull::ALL),
        ] {
            let mut fb = Framebuffer::new(160, 100);
            r.render(&scene, &cam, &RenderOptions { method, cull, shading, ..RenderOptions::default() }, &mut fb);
            frames.push(fb);
        }
        let blue = frames[0].color.iter().filter(|&&c| (c & 0xFF) > 2 * ((c >> 16) & 0xFF)).count();
        let red = frames[0].color.iter().filter(|&&c| ((c >> 16) & 0xFF) > 2 * (c & 0xFF)).count();
        assert!(blue > 500 && red > 2 * blue, "{shading:?}: {blue} blue and {red} red pixels of 16000");
        for f in &frames[1..] {
            let differ = (0..f.color.len())
                .filter(|&i| f.ids[i] == frames[0].ids[i] && f.color[i] != frames[0].color[i])
                .count();
            assert_eq!(differ, 0, "{shading:?}: {differ} pixels of the same face differ from the ray cast");
        }
    }
}

/// A two-sided line's middle texture from a PNG folder keeps the PNG's alpha: drawn masked, the
/// room beyond shows through its transparent columns.
#[test]
fn a_png_middle_texture_on_a_two_sided_line_is_drawn_masked() {
    use sightline::render::{Camera, Framebuffer, Method, RenderOptions, Renderer, Scene};
    let dir = scratch("tex-png-masked");
    std::fs::create_dir(dir.join("pics")).unwrap();
    // Bars 4 texels wide, opaque green, with 4-texel holes between.
    let img = image::RgbaImage::from_fn(64, 128, |x, _| {
        image::Rgba(if (x / 4) % 2 == 0 { [40, 210, 40, 255] } else { [0, 0, 0, 0] })
    });
    img.save(dir.join("pics/GRATE.png")).unwrap();
    let text = std::fs::read_to_string(root().join("maps/sectors.ron")).unwrap();
    let doorway = "(v1: 4, v2: 7, front: (sector: 0, upper: \"STEP1\", lower: \"STEP1\"), back: (sector: 1, upper: \"STEP1\", lower: \"STEP1\"))";
    assert!(text.contains(doorway), "maps/sectors.ron's doorway (line 7) changed");
    let text = text
        .replacen(
            doorway,
            "(v1: 4, v2: 7, front: (sector: 0, upper: \"STEP1\", middle: \"GRATE\", lower: \"STEP1\"), back: (sector: 1, upper: \"STEP1\", middle: \"GRATE\", lower: \"STEP1\"))",
            1,
        )
        .replacen("Map2D(\n", "Map2D(\n    textures: [\"pics\"],\n", 1);
    let path = dir.join("sectors.ron");
    std::fs::write(&path, &text).unwrap();
    let (source, warnings) = sightline::source::load(&path, None, &Default::default()).unwrap();
    let (level, _) = compile(&source, &path, &fast(), warnings).unwrap();
    let surf = level.surfaces.as_ref().expect("textured");
    assert!(!surf.masked.is_empty(), "the grate is not a masked wall");
    let scene = Scene::new(level);
    let cam = Camera { position: sightline::glam::DVec3::new(300.0, 256.0, 41.0), yaw: 0.0, pitch: 0.0, hfov: 90.0 };
    let mut fb = Framebuffer::new(320, 200);
    let o = RenderOptions { method: Method::FrontToBack, ..RenderOptions::default() };
    Renderer::new().render(&scene, &cam, &o, &mut fb);
    let green = |c: u32| {
        let (r, g, b) = ((c >> 16) & 255, (c >> 8) & 255, c & 255);
        g > 2 * r.max(b) && g > 60
    };
    // Along a row through the grate: runs of bars and of the room beyond, alternating.
    let rows: Vec<usize> =
        (0..200).filter(|&y| (0..320).filter(|&x| green(fb.color[y * 320 + x])).count() > 8).collect();
    assert!(!rows.is_empty(), "no grate pixels in the frame");
    let y = rows[rows.len() / 2];
    let row: Vec<bool> = (0..320).map(|x| green(fb.color[y * 320 + x])).collect();
    let changes = row.windows(2).filter(|w| w[0] != w[1]).count();
    assert!(changes >= 10, "row {y}: the bars and holes do not alternate ({changes} changes)");
}

/// A Quake map whose texture WADs are nowhere (id's maps, whose WADs are not shipped): every
/// texture is its named checkerboard on a grey palette, so the level is still textured and its
/// light still shows (`--light lightmap` is not `--light flat`), and `mapc info` names them.
#[test]
fn a_quake_map_without_its_wads_is_drawn_in_named_checkerboards_and_keeps_its_light() {
    let dir = scratch("tex-no-wads");
    let mut text = String::from("{\n\"classname\" \"worldspawn\"\n\"wad\" \"gfx/nowhere.wad\"\n");
    for (i, (min, max)) in super::brushmaps::ROOM_SLABS.into_iter().enumerate() {
        text += &super::brushmaps::cuboid(min, max, if i == 0 { "FLOOR1_2" } else { "WALL14_5" });
    }
    text += "}\n{\n\"classname\" \"info_player_start\"\n\"origin\" \"0 0 24\"\n}\n";
    text += "{\n\"classname\" \"light\"\n\"origin\" \"-40 -40 96\"\n\"light\" \"250\"\n}\n";
    let map = dir.join("nowads.map");
    std::fs::write(&map, text).unwrap();
    let lvl = dir.join("nowads.lvl");
    let (m, l) = (map.to_str().unwrap(), lvl.to_str().unwrap());
    let out = run("mapc", &["build", m, "-o", l, "--vis", "fast", "--light", "fast"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("2 texture(s) in no WAD, drawn as checkerboards: FLOOR1_2, WALL14_5"), "{err}");
    let info = run("mapc", &["info", l, "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(v["textures_missing"], serde_json::json!(["FLOOR1_2", "WALL14_5"]), "{v}");
    assert_eq!(v["textured_faces"], v["faces"], "{v}");
    assert!(v["lightmap_texels"].as_u64().unwrap() > 0, "{v}");
    let mut shots = Vec::new();
    for look in ["lightmap", "flat", "textured"] {
        let png = dir.join(format!("{look}.png"));
        let p = png.to_str().unwrap();
        let out =
            run("vischeck", &["render", l, "--camera", "0,0,46,45,-20", "--size", "160x100", "--light", look, "-o", p]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        shots.push(image::open(&png).unwrap().to_rgb8());
    }
    let differing = shots[0].pixels().zip(shots[1].pixels()).filter(|(a, b)| a != b).count();
    assert!(differing > 16_000 / 2, "--light lightmap draws like --light flat ({differing} pixels differ)");
    // The light alone varies across the floor (a point light, not one colour a face).
    let greys: std::collections::BTreeSet<u8> = shots[0].pixels().map(|p| p[0]).collect();
    assert!(greys.len() > 20, "the lightmap look has {} levels", greys.len());
}
