//! Geometric invariants, as property tests: a 2D map translated (integer offsets up to ±2^20),
//! turned by a multiple of 90° and scaled by a power of two within the documented range (1–8×,
//! docs/map2d-format.md "Scale and the map unit": smaller scales compile, to trees of their own) compiles
//! to a level with the same leaf, face and cluster counts, and renders the same frame from the
//! camera moved with it: the same surface at every pixel (colours are not compared, since light
//! falls off with distance in map units, which scaling changes). These transforms are exact in
//! f64, so the compiler's choices must not change; pixels are compared one for one, with a small
//! bound for edge pixels where the rasterizer's rounding of the moved coordinates may fall the
//! other way.

use std::path::Path;

use proptest::prelude::*;
use sightline::compile::{compile, CompileOptions};
use sightline::render::{Camera, Framebuffer, Method, RenderOptions, Renderer, Scene};
use sightline::source::{Map2D, Source};

use super::helpers::root;

#[derive(Clone, Copy, Debug)]
struct Transform {
    dx: f64,
    dy: f64,
    quarter_turns: u8,
    scale: f64,
}

impl Transform {
    fn point(&self, x: f64, y: f64) -> (f64, f64) {
        let (x, y) = match self.quarter_turns % 4 {
            0 => (x, y),
            1 => (-y, x),
            2 => (-x, -y),
            _ => (y, -x),
        };
        (x * self.scale + self.dx, y * self.scale + self.dy)
    }

    fn map(&self, m: &Map2D) -> Map2D {
        let mut m = m.clone();
        for v in &mut m.vertices {
            *v = self.point(v.0, v.1);
        }
        for s in &mut m.sectors {
            s.floor *= self.scale;
            s.ceiling *= self.scale;
        }
        for t in &mut m.things {
            (t.x, t.y) = self.point(t.x, t.y);
            t.angle += 90.0 * f64::from(self.quarter_turns);
        }
        m
    }

    fn camera(&self, c: &Camera) -> Camera {
        let (x, y) = self.point(c.position.x, c.position.y);
        Camera {
            position: sightline::glam::DVec3::new(x, y, c.position.z * self.scale),
            yaw: c.yaw + 90.0 * f64::from(self.quarter_turns),
            ..*c
        }
    }
}

fn load(name: &str) -> Map2D {
    let path = root().join("maps").join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    Map2D::from_ron(&text, &path).unwrap().0
}

fn frame(map: &Map2D, camera: &Camera) -> (usize, usize, usize, Vec<u32>) {
    let options = CompileOptions { vis: sightline::level::pvs::VisMode::Fast, ..CompileOptions::default() };
    let (level, _) = compile(&Source::Map2D(map.clone()), Path::new("t.ron"), &options, Vec::new()).unwrap();
    let counts = (level.leaves.len(), level.faces.len(), level.cluster_count());
    let scene = Scene::new(level);
    let mut fb = Framebuffer::new(96, 64);
    let options = RenderOptions { method: Method::ZBuffer, write_ids: true, ..RenderOptions::default() };
    Renderer::new().render(&scene, camera, &options, &mut fb);
    // Face numbers follow the tree's order, which a turn may change: compare what each pixel
    // shows (the face's material and kind; 0 for nothing). Not its light: walls get Doom's fake
    // contrast by their compass direction, which a turn changes.
    // Materials are numbered in the order faces meet them: number them by name instead.
    let level = &scene.level;
    let mut names: Vec<&str> = level.materials.iter().map(|m| m.name.as_str()).collect();
    names.sort_unstable();
    let rank = |m: u32| names.binary_search(&level.materials[m as usize].name.as_str()).unwrap() as u32;
    let seen = fb
        .ids
        .iter()
        .map(|&id| {
            id.checked_sub(1)
                .and_then(|f| level.faces.get(f as usize))
                .map_or(0, |f| 1 + (rank(f.material) << 8 | f.kind as u32))
        })
        .collect();
    (counts.0, counts.1, counts.2, seen)
}

fn transforms() -> impl Strategy<Value = Transform> {
    (-(1i32 << 20)..(1 << 20), -(1i32 << 20)..(1 << 20), 0u8..4, 0i32..=3).prop_map(|(dx, dy, q, e)| Transform {
        dx: f64::from(dx),
        dy: f64::from(dy),
        quarter_turns: q,
        scale: 2f64.powi(e),
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn a_moved_turned_or_scaled_map_compiles_and_renders_the_same(t in transforms(), which in 0usize..2) {
        let name = ["sectors.ron", "courtyard.ron"][which];
        let map = load(name);
        let start = map.player_start().unwrap();
        let floor = map.sectors[map.sector_at(sightline::glam::DVec2::new(start.x, start.y)).unwrap()].floor;
        let camera = Camera { position: sightline::glam::DVec3::new(start.x, start.y, floor + 41.0), yaw: start.angle + 20.0, pitch: -5.0, hfov: 90.0 };
        let (l0, f0, c0, a) = frame(&map, &camera);
        let (l1, f1, c1, b) = frame(&t.map(&map), &t.camera(&camera));
        prop_assert_eq!((l0, f0), (l1, f1), "{}: leaves, faces under {:?}", name, t);
        // Clusters merge leaves greedily, longest shared edge first: equally long edges are
        // taken in the tree's order, which a turn may change, so a few more or fewer.
        prop_assert!(c0.abs_diff(c1) * 50 <= c0, "{}: {} clusters, {} under {:?}", name, c0, c1, t);
        let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        // Edge pixels only: at most 1 % of the frame.
        prop_assert!(differ * 100 <= a.len(), "{}: {} of {} pixels differ under {:?}", name, differ, a.len(), t);
    }
}
