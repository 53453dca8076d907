//! Rewrite the generated maps in `maps/` from their generators in `tools/mapgen` (2D and 3D
//! brush maps, stress scenes, camera paths). Run: `cargo run --example gen-maps`.

use sightline_mapgen::{gen2d as gen, gen3d};

fn main() -> anyhow::Result<()> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps");
    for (name, map) in gen::all() {
        let path = dir.join(name);
        std::fs::write(&path, map.to_ron())?;
        println!(
            "{}: {} vertices, {} lines, {} sectors",
            path.display(),
            map.vertices.len(),
            map.lines.len(),
            map.sectors.len()
        );
    }
    for (name, map) in gen3d::all() {
        let path = dir.join(name);
        std::fs::write(&path, map.to_ron())?;
        println!("{}: {} brushes, {} entities", path.display(), map.brushes.len(), map.entities.len());
    }
    std::fs::create_dir_all(dir.join("paths"))?;
    let path = dir.join("paths").join("lod-showcase.ron");
    std::fs::write(&path, gen3d::path_to_ron(&gen3d::lod_showcase_path(), "the camera path of lod-showcase.ron"))?;
    std::fs::create_dir_all(dir.join("stress"))?;
    for (name, map, path) in gen3d::stress() {
        let file = dir.join("stress").join(format!("{name}.ron"));
        std::fs::write(&file, map.to_ron())?;
        let cams = dir.join("stress").join(format!("{name}.path.ron"));
        std::fs::write(&cams, gen3d::path_to_ron(&path, &format!("the camera path of {name}.ron")))?;
        println!("{}: {} brushes, {} frames", file.display(), map.brushes.len(), path.frames.len());
    }
    Ok(())
}
