//! The paint of a face in one frame: which pixel function draws it (a ramp, a texture under
//! Doom's light, a lightmapped surface, a sky, a liquid), set up from the view once per face,
//! and Quake's surface build (texture × light per texel, as `r_surf.c`).
//!
//! The colour of a textured pixel is a pure function of (face, pixel centre): `u·w`, `v·w` and
//! `w` are affine in the screen and evaluated in f32 in one fixed order (`(c + b·yc) + a·xc`) by
//! every method, then `u = (u·w)/w` exactly per pixel — perspective correct, and the same bits in
//! the rasterizers and the ray caster. Light is Doom's: a light row of `COLORMAP` from the sector
//! light and the pixel's `w` (walls by scale, flats by distance, the fake contrast on
//! axis-aligned walls), then `palette[colormap[row][texel]]`. The sky is the map's sky texture
//! mapped to the screen as vanilla maps it (a column per angle, 1024 per turn; rows from the
//! screen row), at full brightness.

use super::camera::View;
use super::frame::Frame;
use super::lit::{lerp_rgb, lit_texel, modulate, LitShade, SurfShade};
use super::options::Shading;
use super::skin::{FacePaint, LmFace, Skin, FULLBRIGHT, WALL_V_SHIFT};
use super::sky::{QuakeSkyShade, SkyShade};
use super::surfcache::{Surface, SurfaceLook, MAX_SURFACE_TEXELS, MIPS};
use super::texel::TexShade;
use crate::level::surfaces::Surfaces;

impl Skin {
    /// The shade of `texture` with screen gradients `u`, `v`, light table `light`, light scales
    /// `(kw, kz)`, row shift `v_shift` and the screen's centre pixel `centre` (see [`TexShade`]).
    fn tex_shade(
        &self,
        texture: u32,
        (u, v): ([f32; 3], [f32; 3]),
        light: u16,
        (kw, kz): (f32, f32),
        v_shift: f32,
        centre: (i32, i32),
    ) -> TexShade<'_> {
        let entry = self.textures[texture as usize];
        let texels = entry.texels(&self.pixels);
        TexShade::new(entry, texels, (&self.tables[usize::from(light)], &self.lut), (u, v), (kw, kz), v_shift, centre)
    }

    /// How face `fi` is painted in this view, given its `w` gradient `(a, b, c)`.
    pub fn paint<'s>(&'s self, frame: &Frame<'s>, surf: &Surfaces, fi: usize, (a, b, c): (f64, f64, f64)) -> Paint<'s> {
        let (view, time) = (frame.view, frame.options.time);
        let bounds = frame.scene.face_bounds(fi);
        match self.faces[fi] {
            FacePaint::Ramp => Paint::Ramp,
            FacePaint::QuakeSky => {
                let Some(sky) = self.sky else { return Paint::Ramp };
                let sky = self.textures[sky as usize];
                let (w, h) = (sky.width, sky.height);
                if w < 256 || h < 128 {
                    return Paint::Ramp;
                }
                let f = view.focal;
                let v3 = |d: glam::DVec3| [d.x as f32, d.y as f32, d.z as f32];
                // The ray through (x, y): forward + right·(x − cx)/f − up·(y − cy)/f.
                Paint::QuakeSky(QuakeSkyShade {
                    pixels: sky.texels(&self.pixels),
                    width: w,
                    base: v3(view.forward - view.right * (view.cx / f) + view.up * (view.cy / f)),
                    dx: v3(view.right / f),
                    dy: v3(-view.up / f),
                    time: time as f32,
                    lut: &self.lut[..256],
                })
            }
            FacePaint::Warp { texture } => {
                let ti = &surf.texinfo[fi];
                let t = self.textures[texture as usize];
                let u = screen_axis(view, &ti.s, 1.0, f64::from(t.wrap), (a, b, c));
                let v = screen_axis(view, &ti.t, 1.0, f64::from(t.height), (a, b, c));
                Paint::Warp(self.tex_shade(
                    texture,
                    (u, v),
                    0,
                    (0.0, 0.0),
                    (time as f32).rem_euclid(std::f32::consts::TAU * 8.0),
                    (view.cx.floor() as i32, view.cy.floor() as i32),
                ))
            }
            FacePaint::Sky => {
                let Some(sky) = self.sky else { return Paint::Ramp };
                let sky_cols = frame.sky_cols.get_or_init(|| {
                    let mut cols = Vec::with_capacity(view.width);
                    self.sky_columns(view, &mut cols);
                    cols
                });
                if sky_cols.len() != view.width {
                    return Paint::Ramp;
                }
                let sky = self.textures[sky as usize];
                // Vanilla: texture row = 100 + (y − centre)·(200 / height) at 320x200.
                let scale = 200.0 / view.height as f64;
                Paint::Sky(SkyShade {
                    pixels: sky.texels(&self.pixels),
                    width: sky.width,
                    height: sky.height as i32,
                    mask: sky.mask,
                    cols: sky_cols,
                    row0: (100.0 - view.cy * scale) as f32,
                    row_step: scale as f32,
                    lut: &self.lut[..256],
                })
            }
            FacePaint::Texture { texture, light, wall, mips, texel_scale, lightmap } => {
                let ti = &surf.texinfo[fi];
                // The mip level: texels per pixel at the face's nearest point, as a power of two.
                let mip = if mips > 1 {
                    let o = view.origin;
                    let d = (bounds.min - o).max(o - bounds.max).max(glam::DVec3::ZERO).length().max(1.0);
                    let tpp = f64::from(texel_scale) * d / view.focal;
                    (tpp.max(1.0).log2().floor() as u8).min(mips - 1)
                } else {
                    0
                };
                // Animated textures and flats: vanilla's 8 tics (of 35 a second) a frame.
                let texture = match surf.anims.get(texture as usize) {
                    Some(&(k, n)) if n > 1 && time > 0.0 => {
                        let frame = ((time * 35.0 / 8.0) as u64 % u64::from(n)) as u32;
                        texture - u32::from(k) + (u32::from(k) + frame) % u32::from(n)
                    }
                    _ => texture,
                };
                let texture = texture + u32::from(mip);
                let k = 1.0 / f64::from(1u32 << mip);
                let t = self.textures[texture as usize];
                let u = screen_axis(view, &ti.s, k, f64::from(t.wrap), (a, b, c));
                let v = screen_axis(view, &ti.t, k, f64::from(t.height), (a, b, c));
                // Walls: vanilla's scale index `(centrex·16)/z` for a 320-wide screen; flats: z/16.
                let shading = frame.options.shading;
                let v_shift = if wall { WALL_V_SHIFT } else { 0.0 };
                let centre = (view.cx.floor() as i32, view.cy.floor() as i32);
                if let (true, Some(lm)) = (lightmap && shading != Shading::Fullbright, &self.lightmaps[fi]) {
                    let SurfaceLook { grey, cap } = frame.look;
                    if let Some(p) = self.surface_paint(frame, fi, lm, (texture, mip), v_shift, (a, b, c)) {
                        return p;
                    }
                    let tex = self.tex_shade(texture, (u, v), FULLBRIGHT, (0.0, 0.0), v_shift, centre);
                    return Paint::Lit(LitShade {
                        tex,
                        lu: screen_axis_unreduced(view, &lm.s, (a, b, c)),
                        lv: screen_axis_unreduced(view, &lm.t, (a, b, c)),
                        luxels: &self.luxels[lm.offset..lm.offset + (lm.width * lm.height + lm.width + 1) as usize],
                        lw: lm.width,
                        lh: lm.height,
                        cap,
                        grey,
                    });
                }
                if shading == Shading::Fullbright {
                    return Paint::Texture(self.tex_shade(texture, (u, v), FULLBRIGHT, (0.0, 0.0), v_shift, centre));
                }
                let (kw, kz) = if wall {
                    ((16.0 * view.focal * 320.0 / view.width as f64) as f32, 0.0)
                } else {
                    (0.0, 1.0 / 16.0)
                };
                Paint::Texture(self.tex_shade(texture, (u, v), light, (kw, kz), v_shift, centre))
            }
        }
    }
}

impl Skin {
    /// Face `fi` drawn from its surface at `mip` (built into the frame's cache if missing), or
    /// `None` when it is not drawn from a surface (too large, animated, degenerate axes).
    #[allow(clippy::too_many_arguments)]
    fn surface_paint<'s>(
        &'s self,
        frame: &Frame<'s>,
        fi: usize,
        lm: &LmFace,
        (texture, mip): (u32, u8),
        v_shift: f32,
        abc: (f64, f64, f64),
    ) -> Option<Paint<'s>> {
        let from_texture = lm.from_texture?;
        if lm.animated || usize::from(mip) >= MIPS || !frame.options.surface_cache {
            return None;
        }
        let k = 1.0 / f64::from(1u32 << mip);
        let e = &lm.extents;
        let (u0, v0) = ((e[0] * k).floor() as i64 - 1, (e[2] * k).floor() as i64 - 1);
        let (w, h) = ((e[1] * k).ceil() as i64 + 1 - u0, (e[3] * k).ceil() as i64 + 1 - v0);
        if w <= 0 || h <= 0 || (w as u64) * (h as u64) > MAX_SURFACE_TEXELS {
            return None;
        }
        let surface = frame.surfaces.get(fi, usize::from(mip), || {
            // The look chosen once per surface: the texel loop has no branch on it.
            let rect = (u0, v0, w as u32, h as u32);
            let masked = self.textures[texture as usize].masked_columns();
            let SurfaceLook { grey, cap } = frame.look;
            match (grey, masked) {
                (true, true) => self.build_surface::<true, true>(lm, &from_texture, texture, k, rect, cap),
                (false, true) => self.build_surface::<false, true>(lm, &from_texture, texture, k, rect, cap),
                (true, false) => self.build_surface::<true, false>(lm, &from_texture, texture, k, rect, cap),
                (false, false) => self.build_surface::<false, false>(lm, &from_texture, texture, k, rect, cap),
            }
        })?;
        let ti = &frame.scene.level.surfaces.as_ref()?.texinfo[fi];
        let view = frame.view;
        let gradient = |a: &[f32; 4], o: i64| {
            let sv = glam::DVec3::new(f64::from(a[0]), f64::from(a[1]), f64::from(a[2])) * k;
            axis_gradient(view, sv, sv.dot(view.origin) + f64::from(a[3]) * k - o as f64, abc)
        };
        Some(Paint::Surface(SurfShade {
            u: gradient(&ti.s, u0),
            v: gradient(&ti.t, v0),
            pixels: &surface.pixels,
            width: surface.width,
            wmax: surface.width as i32 - 1,
            hmax: surface.height as i32 - 1,
            v_shift,
        }))
    }

    /// The surface of a face: texel `(u0 + i, v0 + j)` of `texture` (a mip level `k` = 2⁻ᵐⁱᵖ;
    /// `GREY`: mid grey instead, the lightmap look) times the lightmap at that texel's centre,
    /// capped at `cap`, for `i < w`, `j < h`. `MASKED`: columns wrap by the texture's mask (else
    /// by a remainder of its wrap width; chosen once per surface).
    fn build_surface<const GREY: bool, const MASKED: bool>(
        &self,
        lm: &LmFace,
        from_texture: &[f64; 6],
        texture: u32,
        k: f64,
        (u0, v0, w, h): (i64, i64, u32, u32),
        cap: u32,
    ) -> Surface {
        let entry = self.textures[texture as usize];
        let (tw, th, mask, wrap) = (entry.width, entry.height, entry.mask, entry.wrap);
        let tex = entry.texels(&self.pixels);
        let column =
            |ut: i64| if MASKED { (ut as u32 & mask) as usize } else { ut.rem_euclid(i64::from(wrap)) as usize };
        let luxels = &self.luxels[lm.offset..lm.offset + (lm.width * lm.height + lm.width + 1) as usize];
        let (lxmax, lymax) = ((lm.width as i32 - 1) * 256, (lm.height as i32 - 1) * 256);
        let [a, b, c, d, e, f] = *from_texture;
        let lw = lm.width as usize;
        // Luxel coordinates step along a row in fixed point, 2⁻²⁴ luxel (256ths: `>> 16`).
        let fixed = |x: f64| (x * 16_777_216.0).round() as i64;
        let (sx, sy) = (fixed(a / k), fixed(d / k));
        let mut blended = vec![0u32; lw + 1];
        let mut pixels = Vec::with_capacity((w * h) as usize);
        for j in 0..i64::from(h) {
            let vt = v0 + j;
            let trow = &tex[(vt.rem_euclid(i64::from(th)) as u32 * tw) as usize..][..tw as usize];
            // The first texel centre in mip-0 texture units, and its luxel coordinates.
            let (uc, vc) = ((u0 as f64 + 0.5) / k, (vt as f64 + 0.5) / k);
            let (mut ax, mut ay) = (fixed(a * uc + b * vc + c), fixed(d * uc + e * vc + f));
            let texel = |ut: i64| if GREY { 0x0080_8080 } else { self.lut[usize::from(trow[column(ut)])] };
            if sy == 0 {
                // The whole row at one `ly`: each luxel column's vertical blend once.
                let ly = (ay >> 16).clamp(0, i64::from(lymax)) as usize;
                let (at, fy) = ((ly >> 8) * lw, (ly & 255) as u32);
                for (x, v) in blended.iter_mut().enumerate() {
                    *v = lerp_rgb(luxels[at + x], luxels[at + lw + x], fy);
                }
                for i in 0..i64::from(w) {
                    let lx = (ax >> 16).clamp(0, i64::from(lxmax)) as usize;
                    ax += sx;
                    let light = lerp_rgb(blended[lx >> 8], blended[(lx >> 8) + 1], (lx & 255) as u32);
                    pixels.push(modulate(texel(u0 + i), light, cap));
                }
            } else {
                for i in 0..i64::from(w) {
                    let lx = (ax >> 16).clamp(0, i64::from(lxmax)) as i32;
                    let ly = (ay >> 16).clamp(0, i64::from(lymax)) as i32;
                    (ax, ay) = (ax + sx, ay + sy);
                    pixels.push(lit_texel(texel(u0 + i), luxels, lw, lx, ly, cap));
                }
            }
        }
        Surface { pixels: pixels.into_boxed_slice(), width: w, height: h }
    }
}

/// The screen gradient `[a, b, c]` of `t·w` for an axis whose values stay small (a lightmap's:
/// luxels across one face), without the period reduction of [`screen_axis`].
fn screen_axis_unreduced(view: &View, axis: &[f32; 4], abc: (f64, f64, f64)) -> [f32; 3] {
    let sv = glam::DVec3::new(f64::from(axis[0]), f64::from(axis[1]), f64::from(axis[2]));
    axis_gradient(view, sv, sv.dot(view.origin) + f64::from(axis[3]), abc)
}

/// The screen gradient of `t·w` for `t = sv·p + k`, given `k0 = t` at the eye.
fn axis_gradient(view: &View, sv: glam::DVec3, k0: f64, (a, b, c): (f64, f64, f64)) -> [f32; 3] {
    let (r, u, fw) = (sv.dot(view.right) / view.focal, sv.dot(view.up) / view.focal, sv.dot(view.forward));
    [(k0 * a + r) as f32, (k0 * b - u) as f32, (k0 * c + fw - r * view.cx + u * view.cy) as f32]
}

/// The screen gradient `[a, b, c]` of `t·w` for texture axis `axis` (`t = k·(axis·p + axis₃)`),
/// its constant reduced by whole periods so it stays small in f32.
pub(crate) fn screen_axis(view: &View, axis: &[f32; 4], k: f64, period: f64, abc: (f64, f64, f64)) -> [f32; 3] {
    let sv = glam::DVec3::new(f64::from(axis[0]), f64::from(axis[1]), f64::from(axis[2])) * k;
    axis_gradient(view, sv, (sv.dot(view.origin) + f64::from(axis[3]) * k).rem_euclid(period), abc)
}

/// How a face's pixels get their colour (chosen per face, per frame).
#[derive(Clone, Copy, Debug)]
pub enum Paint<'a> {
    /// The face's ramp by `w` (flat colour with distance light).
    Ramp,
    Texture(TexShade<'a>),
    Sky(SkyShade<'a>),
    QuakeSky(QuakeSkyShade<'a>),
    /// A liquid: the texture warped (`v_shift` holds the time).
    Warp(TexShade<'a>),
    /// A texture lit by its face's lightmap, per pixel.
    Lit(LitShade<'a>),
    /// A lightmapped face drawn from its cached surface.
    Surface(SurfShade<'a>),
}
