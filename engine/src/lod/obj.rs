//! Wavefront OBJ, the parts a prop needs: `v x y z` and `f a b c ...` (indices 1-based or
//! negative, `a/b/c` forms; polygons fanned into triangles). Everything else (`vt`, `vn`, `o`,
//! `g`, `s`, `usemtl`, `mtllib`, comments) is skipped. Errors name the file and line.
//!
//! Our own ~80 lines rather than `tobj`: `tobj` reports a bad index or a NaN without the line it
//! was on, and naming the line is the point of a clear error.

use std::path::{Path, PathBuf};

use glam::Vec3;

use super::Mesh;

/// A bad OBJ: which file, which line (0 when the file itself could not be read), what.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {message}", file.display(), if *line > 0 { format!(":{line}") } else { String::new() })]
pub struct ObjError {
    pub file: PathBuf,
    pub line: usize,
    pub message: String,
}

/// Read and parse an OBJ file.
pub fn load(path: &Path) -> Result<Mesh, ObjError> {
    let text = crate::input::read_text(path, crate::input::Kind::Model).map_err(|e| ObjError {
        file: path.to_path_buf(),
        line: 0,
        message: format!("cannot read: {e}"),
    })?;
    parse(&text, path)
}

/// Parse OBJ text (`path` names it in errors).
pub fn parse(text: &str, path: &Path) -> Result<Mesh, ObjError> {
    let err = |line: usize, message: String| ObjError { file: path.to_path_buf(), line, message };
    let mut mesh = Mesh::default();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let l = raw.split('#').next().unwrap_or("").trim();
        let mut it = l.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<&str> = it.collect();
                if c.len() < 3 {
                    return Err(err(line, format!("a vertex needs x y z, got {l:?}")));
                }
                let mut v = [0f32; 3];
                for (k, s) in c.iter().take(3).enumerate() {
                    let x: f32 = s.parse().map_err(|_| err(line, format!("{s:?} is not a number")))?;
                    if !x.is_finite() || x.abs() > 1.0e7 {
                        return Err(err(line, format!("coordinate {s} is not finite or beyond ±1e7")));
                    }
                    v[k] = x;
                }
                mesh.positions.push(Vec3::from_array(v));
            }
            Some("f") => {
                let mut face = Vec::new();
                for tok in it {
                    let s = tok.split('/').next().unwrap_or("");
                    let k: i64 = s.parse().map_err(|_| err(line, format!("{tok:?} is not a vertex index")))?;
                    let n = mesh.positions.len() as i64;
                    let idx = if k > 0 { k - 1 } else { n + k };
                    if k == 0 || idx < 0 || idx >= n {
                        return Err(err(line, format!("vertex index {k} is out of range (1..={n} so far)")));
                    }
                    face.push(idx as u32);
                }
                if face.len() < 3 {
                    return Err(err(line, format!("a face needs at least 3 vertices, got {}", face.len())));
                }
                for k in 1..face.len() - 1 {
                    mesh.indices.extend([face[0], face[k], face[k + 1]]);
                }
            }
            _ => {}
        }
    }
    if mesh.indices.is_empty() {
        return Err(err(0, "no faces".into()));
    }
    Ok(mesh)
}

/// OBJ text of a mesh (for the generated assets).
#[must_use]
pub fn to_obj(mesh: &Mesh, comment: &str) -> String {
    let mut s = format!("# {comment}\n");
    for p in &mesh.positions {
        s.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
    }
    for t in mesh.indices.chunks(3) {
        s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    s
}
