//! Scatter charts as SVG and PNG: labelled points, optional connecting lines (a Pareto front, a
//! sweep), linear or log axes with ticks. PNG is drawn by our own rasteriser and the HUD font,
//! so no second image stack is needed.

#![allow(dead_code)]

use std::fmt::Write as _;

#[derive(Clone, Debug)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub label: String,
}

#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub colour: [u8; 3],
    pub points: Vec<Point>,
    /// Join the points (in x order) with a line.
    pub line: bool,
    /// Write each point's label next to it.
    pub labels: bool,
}

#[derive(Clone, Debug, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub series: Vec<Series>,
}

/// The points that no other point beats on both axes (lower is better on both), in x order.
#[must_use]
pub fn pareto_front(points: &[Point]) -> Vec<Point> {
    let mut front: Vec<Point> = points
        .iter()
        .filter(|a| !points.iter().any(|b| b.x <= a.x && b.y <= a.y && (b.x < a.x || b.y < a.y)))
        .cloned()
        .collect();
    front.sort_by(|a, b| a.x.total_cmp(&b.x));
    front
}

const PALETTE: [[u8; 3]; 8] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];

#[must_use]
pub fn colour(i: usize) -> [u8; 3] {
    PALETTE[i % PALETTE.len()]
}

struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
}

impl Axis {
    fn new(values: impl Iterator<Item = f64>, log: bool) -> Axis {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        if log {
            let (a, b) = (lo.log10().floor(), hi.log10().ceil().max(lo.log10().floor() + 1.0));
            Axis { lo: 10f64.powf(a), hi: 10f64.powf(b), log }
        } else {
            let pad = ((hi - lo) * 0.08).max(hi.abs() * 0.02).max(1e-9);
            Axis { lo: (lo - pad).min(if lo >= 0.0 { lo.min(0.0).max(lo - pad) } else { lo - pad }), hi: hi + pad, log }
        }
    }

    /// 0..1 along the axis.
    fn t(&self, v: f64) -> f64 {
        if self.log {
            (v.max(self.lo).log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }

    fn ticks(&self) -> Vec<f64> {
        if self.log {
            let (a, b) = (self.lo.log10().round() as i32, self.hi.log10().round() as i32);
            return (a..=b).map(|e| 10f64.powi(e)).collect();
        }
        let span = self.hi - self.lo;
        let raw = span / 6.0;
        let mag = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(mag * 10.0);
        let mut v = (self.lo / step).ceil() * step;
        let mut out = Vec::new();
        while v <= self.hi + step * 1e-9 {
            out.push(v);
            v += step;
        }
        out
    }
}

fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e9 || v.abs() < 1e-3 {
        format!("{v:.1e}")
    } else if v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Layout shared by both renderers.
struct Frame {
    w: f64,
    h: f64,
    left: f64,
    right: f64,
    top: f64,
    bottom: f64,
    x: Axis,
    y: Axis,
}

impl Frame {
    fn new(c: &Chart, w: f64, h: f64) -> Frame {
        let all = || c.series.iter().flat_map(|s| s.points.iter());
        let x = Axis::new(all().map(|p| p.x), c.log_x);
        let y = Axis::new(all().map(|p| p.y), c.log_y);
        Frame { w, h, left: 80.0, right: w - 190.0, top: 40.0, bottom: h - 60.0, x, y }
    }
    fn px(&self, v: f64) -> f64 {
        self.left + self.x.t(v) * (self.right - self.left)
    }
    fn py(&self, v: f64) -> f64 {
        self.bottom - self.y.t(v) * (self.bottom - self.top)
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

impl Chart {
    #[must_use]
    pub fn to_svg(&self, w: u32, h: u32) -> String {
        let f = Frame::new(self, f64::from(w), f64::from(h));
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif">"#
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="24" font-size="16" text-anchor="middle">{}</text>"#,
            f.w / 2.0,
            esc(&self.title)
        );
        let _ = writeln!(
            s,
            r#"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="black"/>"#,
            f.left,
            f.top,
            f.right - f.left,
            f.bottom - f.top
        );
        for t in f.x.ticks() {
            let x = f.px(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x}" y1="{}" x2="{x}" y2="{}" stroke="#ddd"/><text x="{x}" y="{}" font-size="11" text-anchor="middle">{}</text>"##,
                f.top,
                f.bottom,
                f.bottom + 16.0,
                fmt_tick(t)
            );
        }
        for t in f.y.ticks() {
            let y = f.py(t);
            let _ = writeln!(
                s,
                r##"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="#ddd"/><text x="{}" y="{}" font-size="11" text-anchor="end">{}</text>"##,
                f.left,
                f.right,
                f.left - 6.0,
                y + 4.0,
                fmt_tick(t)
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" font-size="13" text-anchor="middle">{}</text>"#,
            (f.left + f.right) / 2.0,
            f.h - 18.0,
            esc(&self.x_label)
        );
        let _ = writeln!(
            s,
            r#"<text x="18" y="{}" font-size="13" text-anchor="middle" transform="rotate(-90 18 {})">{}</text>"#,
            (f.top + f.bottom) / 2.0,
            (f.top + f.bottom) / 2.0,
            esc(&self.y_label)
        );
        for (k, ser) in self.series.iter().enumerate() {
            let [r, g, b] = ser.colour;
            let col = format!("rgb({r},{g},{b})");
            if ser.line && ser.points.len() > 1 {
                let mut pts = ser.points.clone();
                pts.sort_by(|a, b| a.x.total_cmp(&b.x));
                let path: Vec<String> = pts.iter().map(|p| format!("{:.1},{:.1}", f.px(p.x), f.py(p.y))).collect();
                let _ = writeln!(
                    s,
                    r#"<polyline points="{}" fill="none" stroke="{col}" stroke-width="1.5"/>"#,
                    path.join(" ")
                );
            }
            for p in &ser.points {
                let (x, y) = (f.px(p.x), f.py(p.y));
                let _ = writeln!(
                    s,
                    r#"<circle cx="{x:.1}" cy="{y:.1}" r="3.5" fill="{col}"><title>{}: {} ({}, {})</title></circle>"#,
                    esc(&ser.name),
                    esc(&p.label),
                    fmt_tick(p.x),
                    fmt_tick(p.y)
                );
                if ser.labels && !p.label.is_empty() {
                    let _ = writeln!(
                        s,
                        r#"<text x="{:.1}" y="{:.1}" font-size="10" fill="{col}">{}</text>"#,
                        x + 5.0,
                        y - 4.0,
                        esc(&p.label)
                    );
                }
            }
            let ly = f.top + 14.0 + 18.0 * k as f64;
            let _ = writeln!(
                s,
                r#"<circle cx="{}" cy="{}" r="4" fill="{col}"/><text x="{}" y="{}" font-size="12">{}</text>"#,
                f.right + 14.0,
                ly - 4.0,
                f.right + 24.0,
                ly,
                esc(&ser.name)
            );
        }
        s.push_str("</svg>\n");
        s
    }

    /// The same chart drawn into RGB pixels and encoded as PNG.
    pub fn to_png(&self, w: u32, h: u32) -> anyhow::Result<Vec<u8>> {
        use sightline::render::{overlay::draw_text, Framebuffer};
        let f = Frame::new(self, f64::from(w), f64::from(h));
        let mut fb = Framebuffer::new(w as usize, h as usize);
        fb.color.fill(0x00FF_FFFF);
        let pack = |c: [u8; 3]| (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2]);
        let line = |fb: &mut Framebuffer, x0: f64, y0: f64, x1: f64, y1: f64, c: u32| {
            let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
            for i in 0..=n {
                let t = i as f64 / n as f64;
                let (x, y) = ((x0 + (x1 - x0) * t).round() as i64, (y0 + (y1 - y0) * t).round() as i64);
                if x >= 0 && y >= 0 && (x as usize) < fb.width && (y as usize) < fb.height {
                    fb.color[y as usize * fb.width + x as usize] = c;
                }
            }
        };
        let text = |fb: &mut Framebuffer, x: f64, y: f64, c: u32, s: &str| {
            // The glyph shadow is black; over white it reads as bold.
            draw_text(fb, x.max(0.0) as usize, y.max(0.0) as usize, 1, c, s);
        };
        let grey = 0x00DD_DDDD;
        for t in f.x.ticks() {
            let x = f.px(t);
            line(&mut fb, x, f.top, x, f.bottom, grey);
            let l = fmt_tick(t);
            text(&mut fb, x - 4.0 * l.len() as f64, f.bottom + 6.0, 0, &l);
        }
        for t in f.y.ticks() {
            let y = f.py(t);
            line(&mut fb, f.left, y, f.right, y, grey);
            let l = fmt_tick(t);
            text(&mut fb, f.left - 6.0 - 8.0 * l.len() as f64, y - 4.0, 0, &l);
        }
        for (a, b, c, d) in [
            (f.left, f.top, f.right, f.top),
            (f.left, f.bottom, f.right, f.bottom),
            (f.left, f.top, f.left, f.bottom),
            (f.right, f.top, f.right, f.bottom),
        ] {
            line(&mut fb, a, b, c, d, 0);
        }
        text(&mut fb, f.w / 2.0 - 4.0 * self.title.len() as f64, 10.0, 0, &self.title);
        text(&mut fb, (f.left + f.right) / 2.0 - 4.0 * self.x_label.len() as f64, f.h - 24.0, 0, &self.x_label);
        text(&mut fb, 4.0, f.top - 16.0, 0, &self.y_label);
        for (k, ser) in self.series.iter().enumerate() {
            let c = pack(ser.colour);
            if ser.line && ser.points.len() > 1 {
                let mut pts = ser.points.clone();
                pts.sort_by(|a, b| a.x.total_cmp(&b.x));
                for p in pts.windows(2) {
                    line(&mut fb, f.px(p[0].x), f.py(p[0].y), f.px(p[1].x), f.py(p[1].y), c);
                }
            }
            for p in &ser.points {
                let (x, y) = (f.px(p.x), f.py(p.y));
                for dy in -3i64..=3 {
                    for dx in -3i64..=3 {
                        if dx * dx + dy * dy <= 10 {
                            let (px, py) = (x as i64 + dx, y as i64 + dy);
                            if px >= 0 && py >= 0 && (px as usize) < fb.width && (py as usize) < fb.height {
                                fb.color[py as usize * fb.width + px as usize] = c;
                            }
                        }
                    }
                }
                if ser.labels && !p.label.is_empty() {
                    text(&mut fb, x + 6.0, y - 10.0, c, &p.label);
                }
            }
            let ly = f.top + 10.0 + 18.0 * k as f64;
            line(&mut fb, f.right + 10.0, ly + 4.0, f.right + 18.0, ly + 4.0, c);
            text(&mut fb, f.right + 24.0, ly, c, &ser.name);
        }
        Ok(fb.encode_png()?)
    }

    /// Write SVG or PNG by the file's extension.
    pub fn save(&self, path: &std::path::Path, w: u32, h: u32) -> anyhow::Result<()> {
        let bytes = match path.extension().and_then(|e| e.to_str()) {
            Some("svg") => self.to_svg(w, h).into_bytes(),
            Some("png") => self.to_png(w, h)?,
            _ => anyhow::bail!("{}: chart output must end in .svg or .png", path.display()),
        };
        sightline::level::io::write_atomic(path, &bytes)?;
        Ok(())
    }
}
