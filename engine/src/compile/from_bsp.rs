//! (Why this file is long: it is the reader's half of `to_bsp` — tree, faces, portals, surfaces,
//! light and models of one BSP, each needing the others' numbering.)
//!
//! A Quake BSP (ours or another compiler's) as a [`Level`], so that every tool that takes a
//! level — `vischeck pvs`, `vischeck render`, `walk`, `mapc vis` — takes a BSP too.
//!
//! The BSP's hull-0 tree is the level's tree (renumbered in pre-order, leaf 0 the shared solid
//! leaf as in both formats), its leaves the level's leaves, and the PVS its visibility: Quake's
//! row bit `j` is leaf `j + 1`, so leaf `i`'s cluster is `i − 1` and the rows carry over bit for
//! bit. Quake keeps a face on the node whose plane it lies on and lists it in every leaf it
//! touches (mark surfaces); a level's face belongs to one leaf, so each marked face is clipped
//! to each leaf's region (the half-spaces on its path from the root) and the pieces become that
//! leaf's faces: they partition the face, so nothing is drawn twice. The clipping makes
//! T-junctions where one leaf's pieces meet another's, and the compiler's own T-junction stage
//! removes them, so rays and rasterizers meet the same watertight faces.
//!
//! A BSP keeps no portals, so they are made from the tree (see [`make_portals`]).
//!
//! Read so far: the world's geometry, contents, PVS, entities and player start, its textures
//! (with the palette from `palette.lmp`), texture axes and lightmaps (RGB from a `.lit` beside
//! it), its brush models (drawn where their entities put them) and its clip hulls, which the
//! level collides with (see [`crate::collide::hull`]: a BSP has no brushes).

use std::collections::HashMap;
use std::path::Path;

use glam::DVec3;

use super::LevelBuilder;
use crate::bits::BitSet;
use crate::bspfile::{self, contents, Bsp, Child};
use crate::diag::Location;
use crate::geom::Winding;
use crate::geom::{Aabb, Plane};
use crate::level::entities::Entity;
use crate::level::hulls::ClipHulls;
use crate::level::io::LoadError;
use crate::level::pvs::{Pvs, VisMode};
use crate::level::{
    ChildRef, Contents, Face, FaceKind, Family, Leaf, Level, Material, MaterialFlags, Node, PlayerStart,
};

/// The light of a face in the flat look (as the compiler gives brush faces before light).
const FACE_LIGHT: u8 = 200;
/// A Quake entity's eye is this far above its origin (the middle of the player's box).
const EYE_ABOVE_ORIGIN: f64 = 22.0;
/// The deepest tree read. ericw-tools' trees of the shared maps are 17–56 deep (lq_e1m5 deepest);
/// a damaged file's chain of thousands would cost memory quadratic in its depth.
const MAX_DEPTH: usize = 1024;

fn bad(what: &'static str, index: usize, reason: String) -> LoadError {
    LoadError::BadValue { what, index, reason }
}

fn level_contents(c: i32) -> Contents {
    match c {
        contents::EMPTY => Contents::Empty,
        contents::WATER => Contents::Water,
        contents::SLIME => Contents::Slime,
        contents::LAVA => Contents::Lava,
        contents::SKY => Contents::Sky,
        _ => Contents::Solid,
    }
}

fn aabb(mins: [f32; 3], maxs: [f32; 3]) -> Aabb {
    Aabb::new(DVec3::from(mins.map(f64::from)), DVec3::from(maxs.map(f64::from)))
}

/// Build the level of `bsp`; `path` names it in the level and in messages.
pub fn level_from_bsp(bsp: &Bsp, path: &Path) -> Result<Level, LoadError> {
    level_from_bsp_with(bsp, path, &[])
}

/// [`level_from_bsp`], with more folders to find the palette in (`palette.lmp`; the BSP's own
/// folder and Quake's `../gfx/` beside `maps/` are looked in first).
pub fn level_from_bsp_with(bsp: &Bsp, path: &Path, palette_dirs: &[std::path::PathBuf]) -> Result<Level, LoadError> {
    let name = path.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let mut level = Level::empty(name, Family::Quake);
    level.build.source = path.display().to_string();
    let world = bsp.models[0];

    // Planes: the file's, then flipped copies for faces on their back side.
    level.planes = bsp
        .planes
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let n = DVec3::from(p.normal.map(f64::from));
            let len = n.length();
            if (len - 1.0).abs() > 1e-3 {
                return Err(bad("plane", i, format!("normal {:?} is not unit length", p.normal)));
            }
            Ok(Plane::new(n / len, f64::from(p.dist) / len))
        })
        .collect::<Result<_, _>>()?;
    let mut flipped: HashMap<u32, u32> = HashMap::new();

    // The tree, renumbered in pre-order from the world's head node; each leaf's path (the
    // half-spaces that bound it: plane, front side?).
    let mut order: Vec<u32> = Vec::new();
    let mut new_index: HashMap<u32, u32> = HashMap::new();
    let mut paths: Vec<Option<Vec<(u32, bool)>>> = vec![None; bsp.leafs.len()];
    let mut node_paths: Vec<Vec<(u32, bool)>> = Vec::new();
    let head = u32::try_from(world.headnode[0]).map_err(|_| bad("model", 0, "negative head node".into()))?;
    let mut stack: Vec<(Child, Vec<(u32, bool)>)> = vec![(Child::Node(head), Vec::new())];
    while let Some((c, path)) = stack.pop() {
        match c {
            Child::Leaf(l) => {
                if paths[l as usize].is_some() && l != 0 {
                    return Err(bad("leaf", l as usize, "is the child of two nodes".into()));
                }
                paths[l as usize] = Some(path);
            }
            Child::Node(n) => {
                if new_index.contains_key(&n) {
                    return Err(bad(
                        "node",
                        n as usize,
                        "is reached twice (the tree has a cycle or a shared subtree)".into(),
                    ));
                }
                new_index.insert(n, order.len() as u32);
                order.push(n);
                node_paths.push(path.clone());
                if path.len() >= MAX_DEPTH {
                    return Err(bad("node", n as usize, format!("lies deeper than {MAX_DEPTH} levels in the tree")));
                }
                let node = &bsp.nodes[n as usize];
                let mut back = path.clone();
                back.push((node.plane, false));
                let mut front = path;
                front.push((node.plane, true));
                // Popped front first, so the front subtree follows its parent in pre-order.
                stack.push((node.children[1], back));
                stack.push((node.children[0], front));
            }
        }
    }
    let child_ref = |c: Child| match c {
        Child::Node(n) => ChildRef::node(new_index[&n]),
        Child::Leaf(l) => ChildRef::leaf(l),
    };
    level.nodes = order
        .iter()
        .map(|&n| {
            let node = &bsp.nodes[n as usize];
            Node {
                plane: node.plane,
                children: [child_ref(node.children[0]), child_ref(node.children[1])],
                bounds: aabb(node.mins, node.maxs),
            }
        })
        .collect();
    level.root = ChildRef::node(0);

    // Leaves and their faces: each marked face clipped to the leaf's region.
    let mut vertex_ids: HashMap<[u64; 3], u32> = HashMap::new();
    let mut vertex = |level: &mut Level, p: DVec3| -> u32 {
        let key = p.to_array().map(f64::to_bits);
        *vertex_ids.entry(key).or_insert_with(|| {
            level.vertices.push(p);
            (level.vertices.len() - 1) as u32
        })
    };
    let mut materials: HashMap<String, u32> = HashMap::new();
    // The BSP face each level face is cut from.
    let mut face_source: Vec<u32> = Vec::new();
    let visleafs = world.visleafs as usize;
    for (li, l) in bsp.leafs.iter().enumerate() {
        // A leaf the world's tree does not reach is a brush model's: solid to the world.
        let path = paths[li].as_deref();
        let contents = if li == 0 || path.is_none() { Contents::Solid } else { level_contents(l.contents) };
        let mut leaf = Leaf::solid();
        leaf.contents = contents;
        leaf.bounds = aabb(l.mins, l.maxs);
        leaf.first_face = level.faces.len() as u32;
        if contents.is_open() && li >= 1 && li <= visleafs {
            leaf.cluster = (li - 1) as u32;
        }
        if contents.is_open() && li != 0 {
            let marks = &bsp.marksurfaces[l.first_marksurface as usize..][..l.num_marksurfaces as usize];
            for &fi in marks {
                let f = &bsp.faces[fi as usize];
                let points: Vec<DVec3> =
                    bsp.face_vertices(f).map(|v| DVec3::from(bsp.vertexes[v as usize].map(f64::from))).collect();
                let plane_id = if f.back {
                    *flipped.entry(f.plane).or_insert_with(|| {
                        level.planes.push(level.planes[f.plane as usize].flipped());
                        (level.planes.len() - 1) as u32
                    })
                } else {
                    f.plane
                };
                let plane = level.planes[plane_id as usize];
                let mut w = Some(Winding::new(points));
                for &(p, front) in path.unwrap_or(&[]) {
                    let Some(cur) = w else { break };
                    let split = level.planes[p as usize];
                    // The face's own plane (either way round) bounds nothing of it.
                    let along = split.normal.dot(plane.normal);
                    if along.abs() > 1.0 - 1e-9 && (split.dist - along * plane.dist).abs() < 1e-3 {
                        w = Some(cur);
                        continue;
                    }
                    w = cur.clip_front(&if front { split } else { split.flipped() });
                }
                let Some(mut w) = w else { continue };
                w.remove_duplicates();
                if w.len() < 3 || w.area() < 1e-6 {
                    continue;
                }
                // Counterclockwise seen from the front, as the level's faces are.
                if w.area_vector().dot(plane.normal) < 0.0 {
                    w = w.reversed();
                }
                let ti = &bsp.texinfo[f.texinfo as usize];
                let tex_name = bsp.textures[ti.miptex as usize].as_ref().map_or("", |t| t.name.as_str()).to_string();
                let material = material_for(&mut level, &mut materials, &tex_name);
                let first_vertex = level.face_vertices.len() as u32;
                for &p in &w.points {
                    let v = vertex(&mut level, p);
                    level.face_vertices.push(v);
                }
                level.faces.push(Face {
                    plane: plane_id,
                    first_vertex,
                    vertex_count: w.len() as u32,
                    material,
                    light: FACE_LIGHT,
                    kind: FaceKind::Brush,
                    leaf: li as u32,
                });
                face_source.push(fi);
            }
        }
        leaf.face_count = level.faces.len() as u32 - leaf.first_face;
        level.leaves.push(leaf);
    }
    level.bounds = aabb(world.mins, world.maxs);
    make_portals(&mut level, &node_paths);

    // The pieces' T-junctions, removed as the compiler removes its own.
    let mut lb = LevelBuilder::new(String::new(), Family::Quake);
    lb.vertices = std::mem::take(&mut level.vertices);
    lb.faces = std::mem::take(&mut level.faces);
    lb.face_vertices = std::mem::take(&mut level.face_vertices);
    let tj = super::tjunc::fix_tjunctions(&mut lb);
    (level.vertices, level.faces, level.face_vertices) = (lb.vertices, lb.faces, lb.face_vertices);
    level.build.tjunctions_fixed = tj.inserted as u64;
    if level.leaves.is_empty() {
        level.leaves.push(Leaf::solid());
    }
    level.leaves[0] = Leaf::solid();

    // The PVS: Quake's rows are already per cluster (leaf − 1). A leaf without a row sees all.
    // The clusters end at the last open leaf (vis leaves past it are solid detail).
    let clusters = crate::level::pvs::cluster_count(&level);
    if !bsp.visibility.is_empty() && clusters > 0 {
        let rows: Vec<BitSet> = (1..=clusters)
            .map(|leaf| {
                let mut set = BitSet::new(clusters);
                match bsp.pvs_row(leaf) {
                    Some(bytes) => set.set_from_bytes(&bytes),
                    None => (0..clusters).for_each(|c| set.insert(c)),
                }
                set
            })
            .collect();
        level.pvs = Some(Pvs::from_rows(VisMode::Full, &rows));
    }

    // Entities and the player start.
    let ents = bspfile::parse_entities(&bsp.entities).map_err(|e| bad("entities", 0, e.to_string()))?;
    for e in &ents {
        let classname = e.classname().to_string();
        let mut entity = Entity::with_keys(
            &classname,
            e.keys.iter().cloned(),
            Location::file(path).at(e.line, 1).element(format!("entity {}", level.entities.len())),
        );
        entity.origin = e.get("origin").and_then(parse_vec3);
        entity.angle =
            e.get("angle").and_then(|a| a.trim().parse::<f64>().ok()).filter(|a| a.is_finite()).unwrap_or(0.0);
        level.entities.push(entity);
    }
    let start = level
        .entities
        .iter()
        .find(|e| e.classname == "info_player_start")
        .or_else(|| level.entities.iter().find(|e| e.classname.starts_with("info_player")));
    level.player_start = match start.and_then(|e| e.origin.map(|o| (o, e.angle))) {
        Some((o, angle)) => PlayerStart { eye: o + DVec3::Z * EYE_ABOVE_ORIGIN, yaw: angle },
        None => PlayerStart { eye: level.bounds.center(), yaw: 0.0 },
    };
    read_models(bsp, &mut level, &mut face_source, &mut materials);
    level.clip_hulls = Some(read_hulls(bsp, &level)?);
    if level.faces.len() == face_source.len() {
        read_surfaces(bsp, path, palette_dirs, &mut level, &face_source);
    }
    level.build.tree_nodes = level.nodes.len() as u64;
    level.build.tree_leaves = level.leaves.len() as u64;
    level.validate()?;
    Ok(level)
}

/// The level material of a texture name (one per name, flagged sky or liquid by it).
fn material_for(level: &mut Level, materials: &mut HashMap<String, u32>, tex_name: &str) -> u32 {
    *materials.entry(tex_name.to_string()).or_insert_with(|| {
        let mut flags = 0;
        if crate::materials::is_sky_name(tex_name) {
            flags |= MaterialFlags::SKY;
        }
        if crate::materials::is_liquid_name(tex_name) {
            flags |= MaterialFlags::LIQUID;
        }
        level.materials.push(Material {
            colour: if flags & MaterialFlags::SKY != 0 {
                crate::materials::SKY_COLOUR
            } else {
                crate::materials::colour_for_name(tex_name)
            },
            name: tex_name.to_string(),
            flags: MaterialFlags(flags),
        });
        (level.materials.len() - 1) as u32
    })
}

/// The brush models (models 1… of the BSP) as the level's, each owned by the entity whose
/// `model` key names it: its faces moved to where the entity's `origin` puts them, drawn (a
/// trigger's are not), solid unless a trigger or illusionary (their hulls: [`read_hulls`]).
fn read_models(bsp: &Bsp, level: &mut Level, face_source: &mut Vec<u32>, materials: &mut HashMap<String, u32>) {
    let mut owner: HashMap<usize, usize> = HashMap::new();
    for (i, e) in level.entities.iter().enumerate() {
        if let Some(k) = e.key("model").and_then(|m| m.strip_prefix('*')).and_then(|k| k.parse::<usize>().ok()) {
            owner.entry(k).or_insert(i);
        }
    }
    let mut vertex_ids: HashMap<[u64; 3], u32> = HashMap::new();
    for (k, m) in bsp.models.iter().enumerate().skip(1) {
        let Some(&entity) = owner.get(&k) else { continue };
        let e = &level.entities[entity];
        let origin = e.origin.unwrap_or(DVec3::ZERO);
        // As the compiler has them.
        let (drawn, solid) = super::models::presence(&e.classname, e.key("spawnflags"));
        let first_face = level.faces.len() as u32;
        let mut bounds = Aabb::EMPTY;
        for fi in m.first_face..m.first_face + m.num_faces {
            if !drawn {
                break;
            }
            let f = &bsp.faces[fi as usize];
            let mut points: Vec<DVec3> =
                bsp.face_vertices(f).map(|v| DVec3::from(bsp.vertexes[v as usize].map(f64::from)) + origin).collect();
            let q = &bsp.planes[f.plane as usize];
            let n = DVec3::from(q.normal.map(f64::from));
            let (n, d) = if f.back { (-n, -f64::from(q.dist)) } else { (n, f64::from(q.dist)) };
            let plane = Plane::new(n, d + n.dot(origin));
            if crate::geom::area_vector(&points).dot(plane.normal) < 0.0 {
                points.reverse();
            }
            let ti = &bsp.texinfo[f.texinfo as usize];
            let tex_name = bsp.textures[ti.miptex as usize].as_ref().map_or("", |t| t.name.as_str()).to_string();
            let material = material_for(level, materials, &tex_name);
            level.planes.push(plane);
            let plane_id = (level.planes.len() - 1) as u32;
            let first_vertex = level.face_vertices.len() as u32;
            for p in &points {
                bounds.extend(*p);
                let v = *vertex_ids.entry(p.to_array().map(f64::to_bits)).or_insert_with(|| {
                    level.vertices.push(*p);
                    (level.vertices.len() - 1) as u32
                });
                level.face_vertices.push(v);
            }
            level.faces.push(Face {
                plane: plane_id,
                first_vertex,
                vertex_count: points.len() as u32,
                material,
                light: FACE_LIGHT,
                kind: FaceKind::Brush,
                leaf: Face::MODEL_LEAF,
            });
            face_source.push(fi);
        }
        if bounds.is_empty() {
            bounds =
                Aabb::new(DVec3::from(m.mins.map(f64::from)) + origin, DVec3::from(m.maxs.map(f64::from)) + origin);
        }
        let brushes = level.brushes.len() as u32;
        level.models.push(crate::level::Model {
            entity: entity as u32,
            first_face,
            face_count: level.faces.len() as u32 - first_face,
            first_brush: brushes,
            brush_count: 0,
            bounds,
            origin,
            drawn,
            solid,
        });
    }
}

/// The clip hulls of the world and of each solid brush model, for collision: the clip nodes as
/// they are, then hull 0 made from the tree's nodes (a leaf becomes its contents), as the
/// engines make it. A hull whose nodes loop is refused (a trace through it would never end).
fn read_hulls(bsp: &Bsp, level: &Level) -> Result<ClipHulls, LoadError> {
    use crate::bspfile::ClipNode;
    use crate::level::hulls::HullModel;
    let planes: Vec<Plane> = level.planes[..bsp.planes.len()].to_vec();
    let n_clip = bsp.clipnodes.len();
    let mut nodes: Vec<ClipNode> = bsp.clipnodes.clone();
    for n in &bsp.nodes {
        let mut children = [0i32; 2];
        for (k, c) in n.children.iter().enumerate() {
            children[k] = match *c {
                Child::Node(j) => (n_clip + j as usize) as i32,
                Child::Leaf(l) => {
                    let contents = bsp.leafs[l as usize].contents;
                    if contents >= 0 {
                        return Err(bad(
                            "leaf",
                            l as usize,
                            format!("contents {contents} is not a Quake contents code"),
                        ));
                    }
                    contents
                }
            };
        }
        nodes.push(ClipNode { plane: n.plane, children });
    }
    // A BSP with no clip nodes (hulls 1 and 2 never built) collides boxes as points.
    let heads = |m: &crate::bspfile::Model| {
        let h0 = m.headnode[0] + n_clip as i32;
        if n_clip == 0 {
            [h0; 3]
        } else {
            [h0, m.headnode[1], m.headnode[2]]
        }
    };
    let everywhere = Aabb::new(DVec3::splat(-1e9), DVec3::splat(1e9));
    let mut models = vec![HullModel { heads: heads(&bsp.models[0]), origin: DVec3::ZERO, bounds: everywhere }];
    for m in level.models.iter().filter(|m| m.solid) {
        let e = &level.entities[m.entity as usize];
        let Some(k) = e.key("model").and_then(|k| k.strip_prefix('*')).and_then(|k| k.parse::<usize>().ok()) else {
            continue;
        };
        let bm = &bsp.models[k];
        let bounds =
            Aabb::new(DVec3::from(bm.mins.map(f64::from)) + m.origin, DVec3::from(bm.maxs.map(f64::from)) + m.origin);
        models.push(HullModel { heads: heads(bm), origin: m.origin, bounds });
    }
    // Every node reachable from a head, depth first: one met again while still on the way down
    // closes a loop. (0: not seen, 1: on the path, 2: done.)
    let mut state = vec![0u8; nodes.len()];
    for m in &models {
        for &head in &m.heads {
            if head < 0 || state[head as usize] == 2 {
                continue;
            }
            // (node, how many of its children have been looked at)
            let mut stack: Vec<(usize, usize)> = vec![(head as usize, 0)];
            state[head as usize] = 1;
            while let Some(top) = stack.last_mut() {
                let (n, next) = *top;
                if next == 2 {
                    state[n] = 2;
                    stack.pop();
                    continue;
                }
                top.1 += 1;
                let c = nodes[n].children[next];
                if c < 0 {
                    continue;
                }
                match state[c as usize] {
                    0 => {
                        state[c as usize] = 1;
                        stack.push((c as usize, 0));
                    }
                    1 => {
                        let (what, i) = if (c as usize) < n_clip {
                            ("clipnode", c as usize)
                        } else {
                            ("node", c as usize - n_clip)
                        };
                        return Err(bad(what, i, "is its own descendant: the hull loops".into()));
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(ClipHulls { planes, nodes, models })
}

/// The BSP's textures, texinfo and light as the level's surfaces and lightmaps: each miptex's
/// four levels, each face's axes, and each face's luxels where the engines find them (the
/// window `floor(min / 16)`…`ceil(max / 16)` of its texture extents), RGB from a `.lit` beside
/// the BSP when there is one. The palette is Quake's `palette.lmp` (a grey ramp without one).
fn read_surfaces(bsp: &Bsp, path: &Path, palette_dirs: &[std::path::PathBuf], level: &mut Level, face_source: &[u32]) {
    use crate::level::lightmap::{FaceLightmap, Lightmaps, LUXEL};
    use crate::level::surfaces::{LightModel, Palette, Surfaces, TexInfo, Texture};
    if bsp.textures.is_empty() {
        return;
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let rgb: Vec<[u8; 3]> = [dir.to_path_buf(), dir.join("../gfx")]
        .into_iter()
        .chain(palette_dirs.iter().cloned())
        .map(|d| d.join("palette.lmp"))
        .find_map(|p| std::fs::read(p).ok().filter(|b| b.len() >= 768))
        .map_or_else(crate::source::wad2::grey_palette, |b| b[..768].chunks(3).map(|c| [c[0], c[1], c[2]]).collect());
    let mut textures: Vec<Texture> = Vec::new();
    let mut mips: Vec<u8> = Vec::new();
    let mut slot: Vec<u32> = Vec::with_capacity(bsp.textures.len());
    let mut missing: Vec<String> = Vec::new();
    let mut sky = TexInfo::NONE;
    for t in &bsp.textures {
        match t {
            Some(mt) if mt.mips.is_some() && mt.width <= 4096 && mt.height <= 4096 => {
                let levels = mt.mips.as_ref().map_or(&[][..], |m| &m[..]);
                slot.push(textures.len() as u32);
                if crate::materials::is_sky_name(&mt.name) && sky == TexInfo::NONE {
                    sky = textures.len() as u32;
                }
                for (k, px) in levels.iter().enumerate() {
                    textures.push(Texture {
                        name: mt.name.clone(),
                        width: (mt.width >> k) as u16,
                        height: (mt.height >> k) as u16,
                        pixels: px.clone(),
                    });
                    mips.push((4 - k) as u8);
                }
            }
            Some(mt) => {
                missing.push(mt.name.clone());
                slot.push(TexInfo::NONE);
            }
            None => slot.push(TexInfo::NONE),
        }
    }
    missing.sort();
    missing.dedup();
    let texinfo: Vec<TexInfo> = face_source
        .iter()
        .map(|&fi| {
            let ti = &bsp.texinfo[bsp.faces[fi as usize].texinfo as usize];
            TexInfo { s: ti.vecs[0], t: ti.vecs[1], texture: slot[ti.miptex as usize] }
        })
        .collect();
    level.surfaces = Some(Surfaces {
        light: LightModel::Orientation,
        palette: Palette { colormap: crate::source::procedural::light_rows_keeping(&rgb, 224, true), rgb },
        textures,
        texinfo,
        sky,
        sprites: Vec::new(),
        thing_sprites: Vec::new(),
        mips,
        anims: Vec::new(),
        masked: Vec::new(),
        missing,
    });
    if bsp.lighting.is_empty() {
        return;
    }
    // A `.lit` holds three bytes for each of the lighting lump's.
    let lit = std::fs::read(path.with_extension("lit"))
        .ok()
        .filter(|d| d.len() == 8 + 3 * bsp.lighting.len() && &d[..4] == b"QLIT" && d[4..8] == 1u32.to_le_bytes())
        .map(|d| d[8..].to_vec());
    let per = if lit.is_some() { 3 } else { 1 };
    let data = lit.unwrap_or_else(|| bsp.lighting.clone());
    let face_light: Vec<FaceLightmap> = bsp
        .faces
        .iter()
        .map(|f| {
            let ti = &bsp.texinfo[f.texinfo as usize];
            let Some(ofs) = f.lightofs.filter(|_| ti.flags & 1 == 0 && f.styles[0] != 255) else {
                return FaceLightmap::UNLIT;
            };
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for v in bsp.face_vertices(f) {
                let p = bsp.vertexes[v as usize].map(f64::from);
                for k in 0..2 {
                    let a = ti.vecs[k].map(f64::from);
                    let s = p[0] * a[0] + p[1] * a[1] + p[2] * a[2] + a[3];
                    lo[k] = lo[k].min(s);
                    hi[k] = hi[k].max(s);
                }
            }
            let s0 = (lo[0] / LUXEL).floor();
            let t0 = (lo[1] / LUXEL).floor();
            let w = (hi[0] / LUXEL).ceil() - s0 + 1.0;
            let h = (hi[1] / LUXEL).ceil() - t0 + 1.0;
            let offset = ofs as usize * per;
            if !(2.0..=f64::from(crate::level::lightmap::MAX_LIGHTMAP_SIDE)).contains(&w)
                || !(2.0..=f64::from(crate::level::lightmap::MAX_LIGHTMAP_SIDE)).contains(&h)
                || offset + (w * h) as usize * per > data.len()
            {
                return FaceLightmap::UNLIT;
            }
            FaceLightmap {
                offset: offset as u32,
                width: w as u16,
                height: h as u16,
                s: ti.vecs[0],
                t: ti.vecs[1],
                s0: s0 as i32,
                t0: t0 as i32,
                rgb: per == 3,
            }
        })
        .collect();
    level.lightmaps = Some(Lightmaps { faces: face_source.iter().map(|&fi| face_light[fi as usize]).collect(), data });
}

fn parse_vec3(s: &str) -> Option<DVec3> {
    let v: Vec<f64> = s.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    (v.len() == 3 && v.iter().all(|x| x.is_finite())).then(|| DVec3::new(v[0], v[1], v[2]))
}

/// The tree's portals (a BSP keeps none; Quake's qbsp writes them to a `.prt` file and drops
/// them): for every node, the part of its plane inside its region (its ancestors' half-spaces
/// and the level's box) is filtered down its front subtree, each front piece down its back
/// subtree, and every piece with an open leaf on both sides is a portal between them — so the
/// renderer's portal flood and our own vis run on another compiler's tree.
fn make_portals(level: &mut Level, node_paths: &[Vec<(u32, bool)>]) {
    let b = level.bounds.expanded(16.0);
    let extent = 2.0 * (b.max.abs().max(b.min.abs()).max_element() + 1.0);
    let walls: Vec<Plane> = (0..3)
        .flat_map(|a| {
            let mut n = DVec3::ZERO;
            n[a] = 1.0;
            [Plane::new(n, b.min[a]), Plane::new(-n, -b.max[a])]
        })
        .collect();
    let mut portals: Vec<(u32, u32, u32, Winding)> = Vec::new();
    let mut stack: Vec<(ChildRef, Winding)> = Vec::new();
    let mut front_pieces: Vec<(u32, Winding)> = Vec::new();
    for (ni, node) in level.nodes.iter().enumerate() {
        let plane = level.planes[node.plane as usize];
        let mut w = Some(Winding::base_for_plane(&plane, extent));
        for keep in walls.iter().copied().chain(node_paths[ni].iter().map(|&(p, front)| {
            let q = level.planes[p as usize];
            if front {
                q
            } else {
                q.flipped()
            }
        })) {
            w = w.and_then(|w| w.clip_front(&keep));
        }
        let Some(w) = w else { continue };
        // Down the front subtree, then each front piece down the back subtree.
        front_pieces.clear();
        filter(level, node.children[0], w, &mut stack, &mut |leaf, piece| front_pieces.push((leaf, piece)));
        for (fl, piece) in front_pieces.drain(..) {
            filter(level, node.children[1], piece, &mut stack, &mut |bl, piece| {
                if bl != fl {
                    portals.push((fl, bl, node.plane, piece));
                }
            });
        }
    }
    let mut vertex_ids: HashMap<[u64; 3], u32> = HashMap::new();
    for (a, bl, plane, w) in portals {
        let first_vertex = level.portal_vertices.len() as u32;
        for p in &w.points {
            let v = *vertex_ids.entry(p.to_array().map(f64::to_bits)).or_insert_with(|| {
                level.vertices.push(*p);
                (level.vertices.len() - 1) as u32
            });
            level.portal_vertices.push(v);
        }
        // The node's normal points to its front subtree: into `a`.
        level.portals.push(crate::level::Portal { leaves: [a, bl], plane, first_vertex, vertex_count: w.len() as u32 });
    }
    super::builder::list_leaf_portals(&level.portals, &mut level.leaves, &mut level.leaf_portals);
}

/// Split `w` down the subtree at `root`; every piece that reaches an open leaf goes to `out`.
fn filter(
    level: &Level,
    root: ChildRef,
    w: Winding,
    stack: &mut Vec<(ChildRef, Winding)>,
    out: &mut dyn FnMut(u32, Winding),
) {
    stack.clear();
    stack.push((root, w));
    while let Some((c, w)) = stack.pop() {
        if c.is_leaf() {
            let l = c.index();
            if l != 0 && level.leaves[l as usize].contents.is_open() && w.len() >= 3 && w.area() > 1e-6 {
                out(l, w);
            }
            continue;
        }
        let node = &level.nodes[c.index() as usize];
        let (f, b) = w.split(&level.planes[node.plane as usize]);
        if let Some(f) = f {
            stack.push((node.children[0], f));
        }
        if let Some(b) = b {
            stack.push((node.children[1], b));
        }
    }
}
