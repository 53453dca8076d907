//! The light sources of a brush map, read from its entities as ericw-tools' `light` reads them:
//! every entity whose classname starts with `light` is a point light (`light`, `wait`, `delay`,
//! `_color`, `mangle`/`target` spotlights with `angle` and `_softangle`, `_anglescale`), and
//! worldspawn gives the minimum light, the sun and the sky dome.

use std::collections::HashMap;

use glam::DVec3;

use crate::diag::Warning;
use crate::level::entities::Entity;

/// Distance unit of the inverse falloffs (ericw-tools' `LF_SCALE`).
pub const LF_SCALE: f64 = 128.0;

/// How a point light falls off with distance (the `delay` key).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Falloff {
    /// 0: `light − d·wait`.
    Linear,
    /// 1: `light / (d·wait/128)`.
    Inverse,
    /// 2: `light / (d·wait/128)²`.
    InverseSquare,
    /// 3: `light` at any distance.
    None,
    /// 4: raises luxels it sees to `light`, never above (a local minlight).
    LocalMin,
    /// 5: `light / ((d·wait + 128)/128)²`.
    InverseSquareOffset,
}

impl Falloff {
    fn from_delay(d: i64) -> Option<Falloff> {
        Some(match d {
            0 => Falloff::Linear,
            1 => Falloff::Inverse,
            2 => Falloff::InverseSquare,
            3 => Falloff::None,
            4 => Falloff::LocalMin,
            5 => Falloff::InverseSquareOffset,
            _ => return None,
        })
    }
}

/// A spotlight's cone: cosines of the outer and inner (full-strength) half angles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spot {
    pub dir: DVec3,
    pub cos_outer: f64,
    pub cos_inner: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    pub origin: DVec3,
    pub light: f64,
    pub wait: f64,
    pub falloff: Falloff,
    /// 0–1 per channel.
    pub colour: [f64; 3],
    pub spot: Option<Spot>,
    pub anglescale: f64,
    /// Beyond this distance the light adds less than [`GATE`].
    pub range: f64,
    /// The worldspawn's `_range` (id's and ericw-tools' `-range`, 0.5 by default): what the
    /// falloff's value is multiplied by before it is clamped to a byte, so a `light 300` gives
    /// 150 at its centre and fades over 300 units, as in Quake's own light tools.
    pub scale: f64,
    /// The entity it came from.
    pub entity: usize,
}

/// Light below this (in light levels) counts as none: ericw-tools' `-gate`, raised to a level a
/// byte cannot show anyway.
pub const GATE: f64 = 0.5;

impl PointLight {
    /// A spotlight's factor toward a point the unit vector `dir` leads from to the light: `None`
    /// outside the cone, 1 inside the full-strength cone, linear between (`_softangle`); 1 for a
    /// point light.
    #[must_use]
    pub fn cone(&self, dir: DVec3) -> Option<f64> {
        let Some(spot) = self.spot else { return Some(1.0) };
        let c = spot.dir.dot(-dir);
        if c < spot.cos_outer {
            None
        } else if c < spot.cos_inner {
            Some((c - spot.cos_outer) / (spot.cos_inner - spot.cos_outer))
        } else {
            Some(1.0)
        }
    }

    /// The light's value at distance `d`, before angle and cone (ericw-tools' formulas).
    #[must_use]
    pub fn value_at(&self, d: f64) -> f64 {
        let x = (d * self.wait).max(1.0);
        // A local minlight is a floor in light levels, not scaled.
        let scale = if self.falloff == Falloff::LocalMin { 1.0 } else { self.scale };
        scale
            * match self.falloff {
                Falloff::Linear => {
                    let v = self.light - d * self.wait;
                    if self.light >= 0.0 {
                        v.max(0.0)
                    } else {
                        v.min(0.0)
                    }
                }
                Falloff::Inverse => self.light / (x / LF_SCALE),
                Falloff::InverseSquare => self.light / (x / LF_SCALE).powi(2),
                Falloff::None | Falloff::LocalMin => self.light,
                Falloff::InverseSquareOffset => self.light / ((d * self.wait + LF_SCALE) / LF_SCALE).powi(2),
            }
    }

    fn range(&self) -> f64 {
        let l = self.light.abs();
        let g = GATE / self.scale.max(1e-6);
        let w = self.wait.max(1e-6);
        match self.falloff {
            Falloff::Linear => l / w,
            Falloff::Inverse => LF_SCALE * l / g / w,
            Falloff::InverseSquare | Falloff::InverseSquareOffset => LF_SCALE * (l / g).sqrt() / w,
            Falloff::None | Falloff::LocalMin => f64::INFINITY,
        }
    }
}

/// Sunlight from a direction (`dir`: the way the light travels), entering through sky.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sun {
    pub light: f64,
    pub dir: DVec3,
    pub colour: [f64; 3],
}

/// What worldspawn and the light entities give.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lights {
    pub points: Vec<PointLight>,
    pub minlight: f64,
    pub min_colour: [f64; 3],
    pub sun: Option<Sun>,
    /// `_sunlight2`: the dome's total and colour.
    pub dome: Option<(f64, [f64; 3])>,
    pub anglescale: f64,
}

impl Lights {
    /// Is there any light at all (a light entity, minimum light, sun or dome)?
    #[must_use]
    pub fn any(&self) -> bool {
        !self.points.is_empty() || self.minlight > 0.0 || self.sun.is_some() || self.dome.is_some()
    }

    /// Do any of the lights have a colour (an RGB lightmap is needed)?
    #[must_use]
    pub fn coloured(&self) -> bool {
        let grey = |c: &[f64; 3]| c[0] == c[1] && c[1] == c[2];
        !(self.points.iter().all(|p| grey(&p.colour))
            && grey(&self.min_colour)
            && self.sun.is_none_or(|s| grey(&s.colour))
            && self.dome.is_none_or(|d| grey(&d.1)))
    }
}

/// A direction from Quake's "yaw pitch roll" degrees (pitch 90 straight up, −90 straight down).
#[must_use]
pub fn mangle_dir(yaw: f64, pitch: f64) -> DVec3 {
    let (y, p) = (yaw.to_radians(), pitch.to_radians());
    DVec3::new(p.cos() * y.cos(), p.cos() * y.sin(), p.sin())
}

struct Keys<'a> {
    e: &'a Entity,
    index: usize,
    warnings: &'a mut Vec<Warning>,
}

impl Keys<'_> {
    fn raw(&self, names: &[&str]) -> Option<&str> {
        names.iter().find_map(|n| self.e.keys.get(*n).map(String::as_str))
    }

    fn warn(&mut self, key: &str, value: &str, why: &str) {
        self.warnings.push(Warning {
            location: self.e.location.clone(),
            message: format!(
                "entity {} ({}): {key} {value:?} {why}; the default is used",
                self.index, self.e.classname
            ),
        });
    }

    fn number(&mut self, names: &[&str], default: f64) -> f64 {
        let Some(v) = self.raw(names).map(str::to_owned) else { return default };
        match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() && x.abs() <= 1e6 => x,
            _ => {
                self.warn(names[0], &v, "is not a number within ±1e6");
                default
            }
        }
    }

    fn vector(&mut self, names: &[&str]) -> Option<[f64; 3]> {
        let v = self.raw(names)?.to_owned();
        let parts: Vec<f64> = v.split_whitespace().filter_map(|p| p.parse::<f64>().ok()).collect();
        if parts.len() != 3 || parts.iter().any(|x| !x.is_finite() || x.abs() > 1e6) {
            self.warn(names[0], &v, "is not three numbers");
            return None;
        }
        Some([parts[0], parts[1], parts[2]])
    }

    /// A colour, 0–255 (or 0–1) per channel, as 0–1.
    fn colour(&mut self, names: &[&str]) -> [f64; 3] {
        match self.vector(names) {
            Some(c) if c.iter().all(|&x| x >= 0.0) => {
                let scale = if c.iter().all(|&x| x <= 1.0) { 1.0 } else { 255.0 };
                c.map(|x| (x / scale).min(1.0))
            }
            Some(c) => {
                self.warn(names[0], &format!("{} {} {}", c[0], c[1], c[2]), "has a negative channel");
                [1.0; 3]
            }
            None => [1.0; 3],
        }
    }
}

/// Read the lights of a map's `entities` (0 the worldspawn), with a warning for every key that
/// cannot be used.
pub fn read(entities: &[Entity], warnings: &mut Vec<Warning>) -> Lights {
    let mut out = Lights { min_colour: [1.0; 3], anglescale: 0.5, ..Lights::default() };
    let Some(world) = entities.first() else { return out };
    let mut k = Keys { e: world, index: 0, warnings };
    out.minlight = k.number(&["light", "_minlight"], 0.0).max(0.0);
    out.min_colour = k.colour(&["_minlight_color", "_mincolor"]);
    out.anglescale = k.number(&["_anglescale", "_anglesense"], 0.5).clamp(0.0, 1.0);
    let range = k.number(&["_range"], 0.5).max(0.0);
    let dist = k.number(&["_dist"], 1.0);
    let sunlight = k.number(&["_sunlight"], 0.0);
    if sunlight != 0.0 {
        let m = k.vector(&["_sunlight_mangle", "_sun_mangle"]).unwrap_or([0.0, -90.0, 0.0]);
        let colour = k.colour(&["_sunlight_color"]);
        out.sun = Some(Sun { light: sunlight * range, dir: mangle_dir(m[0], m[1]), colour });
    }
    let dome = k.number(&["_sunlight2"], 0.0);
    if dome != 0.0 {
        out.dome = Some((dome * range, k.colour(&["_sunlight2_color", "_sunlight_color2"])));
    }
    let targets: HashMap<&str, DVec3> =
        entities.iter().filter_map(|e| Some((e.keys.get("targetname")?.as_str(), e.origin?))).collect();
    for (index, e) in entities.iter().enumerate().skip(1) {
        if !e.classname.starts_with("light") {
            continue;
        }
        let Some(origin) = e.origin else { continue };
        let mut k = Keys { e, index, warnings };
        if k.number(&["_nostaticlight"], 0.0) != 0.0 {
            continue;
        }
        let light = k.number(&["light", "_light"], 300.0);
        let wait = k.number(&["wait"], 1.0).max(0.0) * dist;
        let delay = k.number(&["delay"], 0.0);
        let falloff = Falloff::from_delay(delay as i64).unwrap_or_else(|| {
            k.warn("delay", &delay.to_string(), "is not 0–5");
            Falloff::Linear
        });
        let colour = k.colour(&["_color", "color"]);
        let anglescale = k.number(&["_anglescale", "_anglesense"], out.anglescale).clamp(0.0, 1.0);
        let dir = if let Some(m) = k.vector(&["mangle"]) {
            Some(mangle_dir(m[0], m[1]))
        } else if let Some(t) = e.keys.get("target") {
            match targets.get(t.as_str()) {
                Some(&to) if to != origin => Some((to - origin).normalize()),
                _ => None,
            }
        } else {
            None
        };
        let spot = dir.map(|dir| {
            let cone = k.number(&["angle"], 40.0).clamp(1.0, 180.0);
            let soft = k.number(&["_softangle"], 0.0).clamp(0.0, cone);
            let cos_outer = (cone / 2.0).to_radians().cos();
            let cos_inner = if soft > 0.0 { (soft / 2.0).to_radians().cos() } else { cos_outer };
            Spot { dir, cos_outer, cos_inner }
        });
        let mut p = PointLight {
            origin,
            light,
            wait,
            falloff,
            colour,
            spot,
            anglescale,
            range: 0.0,
            scale: range,
            entity: index,
        };
        p.range = p.range();
        if p.light != 0.0 {
            out.points.push(p);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn light(falloff: Falloff) -> PointLight {
        PointLight {
            origin: DVec3::ZERO,
            light: 300.0,
            wait: 1.0,
            falloff,
            colour: [1.0; 3],
            spot: None,
            anglescale: 0.5,
            range: 0.0,
            scale: 1.0,
            entity: 1,
        }
    }

    #[test]
    fn falloffs_follow_ericw_tools_formulas() {
        assert_eq!(light(Falloff::Linear).value_at(100.0), 200.0);
        assert_eq!(light(Falloff::Linear).value_at(400.0), 0.0);
        assert_eq!(light(Falloff::Inverse).value_at(256.0), 150.0);
        assert_eq!(light(Falloff::InverseSquare).value_at(256.0), 75.0);
        assert_eq!(light(Falloff::None).value_at(1e5), 300.0);
        assert_eq!(light(Falloff::InverseSquareOffset).value_at(128.0), 75.0);
        let mut l = light(Falloff::InverseSquare);
        l.range = l.range();
        assert!(l.value_at(l.range) <= GATE * 1.0001, "{} at the range", l.value_at(l.range));
    }

    #[test]
    fn mangle_points_where_quake_says() {
        assert!((mangle_dir(0.0, -90.0) - DVec3::NEG_Z).length() < 1e-12);
        assert!((mangle_dir(90.0, 0.0) - DVec3::Y).length() < 1e-12);
    }
}
