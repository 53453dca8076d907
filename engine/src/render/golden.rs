//! Visibility goldens: for fixed cameras, the set of faces the ray cast sees, stored in RON and
//! compared on every test run (blessed deliberately, never rewritten by a check). A changed set
//! means the compiler or the reference changed what is visible: look, then bless again.

use serde::{Deserialize, Serialize};

use super::{Camera, Cull, Framebuffer, Method, RenderOptions, Renderer, Scene};

/// One level's golden: the frames and what the reference saw in each.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Golden")]
pub struct Golden {
    pub level: String,
    pub width: usize,
    pub height: usize,
    pub fov: f64,
    pub frames: Vec<GoldenFrame>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Frame")]
pub struct GoldenFrame {
    pub position: (f64, f64, f64),
    pub yaw: f64,
    pub pitch: f64,
    /// How many distinct faces the ray cast sees, and an FNV-1a hash of their sorted indices.
    pub faces: usize,
    pub hash: String,
    /// The indices themselves (kept for small levels, so a failure can say which faces).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ids: Option<Vec<u32>>,
}

impl GoldenFrame {
    #[must_use]
    pub fn camera(&self, fov: f64) -> Camera {
        Camera {
            position: glam::DVec3::new(self.position.0, self.position.1, self.position.2),
            yaw: self.yaw,
            pitch: self.pitch,
            hfov: fov,
        }
    }
}

/// The sorted distinct face indices seen in a frame.
#[must_use]
pub fn visible_set(fb: &Framebuffer) -> Vec<u32> {
    let mut v: Vec<u32> = fb.ids.iter().filter(|&&i| i != 0).map(|&i| i - 1).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// FNV-1a (64-bit) of the indices, as 16 hex digits.
#[must_use]
pub fn hash(set: &[u32]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &i in set {
        for b in i.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

fn reference() -> RenderOptions {
    RenderOptions { method: Method::Raycast, cull: Cull::NONE, ..RenderOptions::default() }
}

/// Make a golden from the ray cast at `cams`.
#[must_use]
pub fn make(scene: &Scene, name: &str, cams: &[Camera], w: usize, h: usize, keep_ids: bool) -> Golden {
    let mut r = Renderer::new();
    let mut fb = Framebuffer::new(w, h);
    let frames = cams
        .iter()
        .map(|cam| {
            r.render(scene, cam, &reference(), &mut fb);
            let set = visible_set(&fb);
            GoldenFrame {
                position: (cam.position.x, cam.position.y, cam.position.z),
                yaw: cam.yaw,
                pitch: cam.pitch,
                faces: set.len(),
                hash: hash(&set),
                ids: keep_ids.then(|| set.clone()),
            }
        })
        .collect();
    Golden { level: name.to_string(), width: w, height: h, fov: cams.first().map_or(90.0, |c| c.hfov), frames }
}

/// What a check found.
#[derive(Clone, Debug, Default)]
pub struct CheckReport {
    pub frames: usize,
    /// Largest count of pixels in one frame where an exact method and the ray cast disagree.
    pub worst_tie_pixels: usize,
    pub failures: Vec<String>,
}

/// Pixels per frame the exact methods may differ from the ray cast by (documented ties: a pixel
/// centre within rounding of a shared edge): 0.01 %.
#[must_use]
pub fn tie_budget(w: usize, h: usize) -> usize {
    (w * h) / 10_000
}

/// Check a level against its golden: the ray cast's visible set per frame, and every exact
/// method (z-buffer; front-to-back and BSP painter with all culling) against the ray cast
/// pixel by pixel within the tie budget.
#[must_use]
pub fn check(scene: &Scene, golden: &Golden) -> CheckReport {
    let (w, h) = (golden.width, golden.height);
    let mut r = Renderer::new();
    let (mut rc, mut fb) = (Framebuffer::new(w, h), Framebuffer::new(w, h));
    let mut rep = CheckReport::default();
    let exact =
        [(Method::ZBuffer, Cull::BACKFACE_ONLY), (Method::FrontToBack, Cull::ALL), (Method::BspPainter, Cull::ALL)];
    for (k, f) in golden.frames.iter().enumerate() {
        let cam = f.camera(golden.fov);
        r.render(scene, &cam, &reference(), &mut rc);
        let set = visible_set(&rc);
        if set.len() != f.faces || hash(&set) != f.hash || f.ids.as_ref().is_some_and(|ids| *ids != set) {
            let detail = match &f.ids {
                Some(ids) => {
                    let gone: Vec<u32> = ids.iter().filter(|i| set.binary_search(i).is_err()).copied().collect();
                    let new: Vec<u32> = set.iter().filter(|i| ids.binary_search(i).is_err()).copied().collect();
                    format!(" (no longer seen: {gone:?}; newly seen: {new:?})")
                }
                None => String::new(),
            };
            rep.failures.push(format!(
                "{} frame {k}: the ray cast sees {} faces (hash {}), the golden {} (hash {}){detail}",
                golden.level,
                set.len(),
                hash(&set),
                f.faces,
                f.hash
            ));
        }
        for (m, cull) in exact {
            let o = RenderOptions { method: m, cull, ..RenderOptions::default() };
            r.render(scene, &cam, &o, &mut fb);
            let diff = rc.ids.iter().zip(&fb.ids).filter(|(a, b)| a != b).count();
            rep.worst_tie_pixels = rep.worst_tie_pixels.max(diff);
            if diff > tie_budget(w, h) {
                rep.failures.push(format!(
                    "{} frame {k}: {} [{}] differs from the ray cast in {diff} pixels (budget {})",
                    golden.level,
                    m.name(),
                    cull.name(),
                    tie_budget(w, h)
                ));
            }
        }
        rep.frames += 1;
    }
    rep
}

impl Golden {
    /// RON text with a header saying how it is made.
    #[must_use]
    pub fn to_ron(&self) -> String {
        let cfg = ron::ser::PrettyConfig::new().depth_limit(3).struct_names(true);
        let body = ron::ser::to_string_pretty(self, cfg).unwrap_or_default();
        format!("// Visibility golden: bless with SIGHTLINE_BLESS=1 (see docs/visibility.md). Never edit by hand.\n{body}\n")
    }

    pub fn parse(text: &str) -> Result<Golden, String> {
        ron::from_str(text).map_err(|e| format!("{}:{}: {}", e.span.start.line, e.span.start.col, e.code))
    }
}
