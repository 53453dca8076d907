//! Scatter charts for the benchmarks and `vischeck chart`: labelled points, optional connecting
//! lines (a Pareto front, a sweep), linear or log axes. Layout, ticks and log scales are
//! plotters'; SVG is its SVG backend, PNG a small backend over the engine's framebuffer and HUD
//! font ([`FramebufferBackend`]), so no font file and no second image stack are needed.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use plotters_backend::{BackendColor, BackendCoord, BackendTextStyle, DrawingErrorKind};
use sightline::render::Framebuffer;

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

/// The `i`-th colour of the chart palette.
#[must_use]
pub fn colour(i: usize) -> [u8; 3] {
    PALETTE[i % PALETTE.len()]
}

/// The range an axis shows: the data's, padded (linear) or widened to whole decades (log).
fn axis_range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        (lo, hi) = if log { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        let (a, b) = (lo.log10().floor(), hi.log10().ceil().max(lo.log10().floor() + 1.0));
        (10f64.powf(a), 10f64.powf(b))
    } else {
        let pad = ((hi - lo) * 0.08).max(hi.abs() * 0.02).max(1e-9);
        let lo = if lo >= 0.0 { (lo - pad).max(0.0).min(lo) } else { lo - pad };
        (lo, hi + pad)
    }
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Draw the chart on any plotters backend, with the axes' coordinate kinds chosen by the caller.
fn draw<DB: DrawingBackend, X, Y>(
    chart: &Chart,
    root: DrawingArea<DB, plotters::coord::Shift>,
    x: X,
    y: Y,
) -> Result<(), String>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let mut ctx = ChartBuilder::on(&root)
        .caption(&chart.title, ("sans-serif", 16))
        .margin(12)
        .margin_right(200)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)
        .map_err(err)?;
    ctx.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .light_line_style(RGBColor(236, 236, 236))
        .draw()
        .map_err(err)?;
    for s in &chart.series {
        let c = rgb(s.colour);
        if s.line && s.points.len() > 1 {
            let mut pts: Vec<(f64, f64)> = s.points.iter().map(|p| (p.x, p.y)).collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            ctx.draw_series(LineSeries::new(pts, c.stroke_width(1))).map_err(err)?;
        }
        let labels = s.labels;
        ctx.draw_series(s.points.iter().map(|p| {
            let label = if labels { p.label.clone() } else { String::new() };
            EmptyElement::at((p.x, p.y))
                + Circle::new((0, 0), 3, c.filled())
                + Text::new(label, (6, -10), ("sans-serif", 11).into_font().color(&c))
        }))
        .map_err(err)?
        .label(s.name.as_str())
        .legend(move |(lx, ly)| PathElement::new(vec![(lx, ly), (lx + 12, ly)], c.stroke_width(2)));
    }
    ctx.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .margin(-190)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(200, 200, 200))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// [`draw`] with linear or log axes as the chart asks.
fn draw_any<DB: DrawingBackend>(chart: &Chart, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<(), String> {
    let all = || chart.series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = axis_range(all().map(|p| p.x), chart.log_x);
    let (y0, y1) = axis_range(all().map(|p| p.y), chart.log_y);
    match (chart.log_x, chart.log_y) {
        (false, false) => draw(chart, root, x0..x1, y0..y1),
        (true, false) => draw(chart, root, (x0..x1).log_scale(), y0..y1),
        (false, true) => draw(chart, root, x0..x1, (y0..y1).log_scale()),
        (true, true) => draw(chart, root, (x0..x1).log_scale(), (y0..y1).log_scale()),
    }
}

impl Chart {
    /// The chart as an SVG document.
    pub fn to_svg(&self, w: u32, h: u32) -> anyhow::Result<String> {
        let mut out = String::new();
        {
            let root = SVGBackend::with_string(&mut out, (w, h)).into_drawing_area();
            draw_any(self, root).map_err(anyhow::Error::msg)?;
        }
        Ok(out)
    }

    /// The chart drawn into RGB pixels and encoded as PNG.
    pub fn to_png(&self, w: u32, h: u32) -> anyhow::Result<Vec<u8>> {
        let mut fb = Framebuffer::new(w as usize, h as usize);
        draw_any(self, FramebufferBackend { fb: &mut fb }.into_drawing_area()).map_err(anyhow::Error::msg)?;
        Ok(fb.encode_png()?)
    }

    /// Write SVG or PNG by the file's extension, as `policy` allows.
    pub fn save(
        &self,
        path: &std::path::Path,
        w: u32,
        h: u32,
        policy: sightline::atomic::WritePolicy,
    ) -> anyhow::Result<()> {
        let bytes = match path.extension().and_then(|e| e.to_str()) {
            Some("svg") => self.to_svg(w, h)?.into_bytes(),
            Some("png") => self.to_png(w, h)?,
            _ => anyhow::bail!("{}: chart output must end in .svg or .png", path.display()),
        };
        sightline::atomic::write(path, &bytes, policy)?;
        Ok(())
    }
}

/// A plotters backend over the engine's framebuffer: pixels blended in, text in the HUD's 8×8
/// font (so a PNG chart needs no font file).
pub struct FramebufferBackend<'a> {
    pub fb: &'a mut Framebuffer,
}

/// The HUD font's glyph size.
const GLYPH: i32 = 8;

impl DrawingBackend for FramebufferBackend<'_> {
    type ErrorType = std::io::Error;

    fn get_size(&self) -> (u32, u32) {
        (self.fb.width as u32, self.fb.height as u32)
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn draw_pixel(&mut self, (x, y): BackendCoord, c: BackendColor) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let (w, h) = (self.fb.width as i32, self.fb.height as i32);
        if x < 0 || y < 0 || x >= w || y >= h || c.alpha <= 0.0 {
            return Ok(());
        }
        let px = &mut self.fb.color[(y * w + x) as usize];
        let [r, g, b] = sightline::render::shade::unpack(*px);
        let a = c.alpha.clamp(0.0, 1.0);
        let mix = |old: u8, new: u8| (f64::from(old) * (1.0 - a) + f64::from(new) * a).round() as u8;
        *px = sightline::render::shade::pack([mix(r, c.rgb.0), mix(g, c.rgb.1), mix(b, c.rgb.2)]);
        Ok(())
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let (tw, th) = self.estimate_text_size(text, style)?;
        let (tw, th) = (tw as i32, th as i32);
        use plotters_backend::text_anchor::{HPos, VPos};
        let anchor = style.anchor();
        let x = match anchor.h_pos {
            HPos::Left => pos.0,
            HPos::Center => pos.0 - tw / 2,
            HPos::Right => pos.0 - tw,
        };
        let y = match anchor.v_pos {
            VPos::Top => pos.1,
            VPos::Center => pos.1 - th / 2,
            VPos::Bottom => pos.1 - th,
        };
        let c = style.color().rgb;
        // The HUD font draws a dark shadow; on a white chart it reads as a bold outline.
        sightline::render::overlay::draw_text(
            self.fb,
            x.max(0) as usize,
            y.max(0) as usize,
            1,
            sightline::render::shade::pack([c.0, c.1, c.2]),
            text,
        );
        Ok(())
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        _style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        Ok(((text.chars().count() as i32 * GLYPH) as u32, GLYPH as u32))
    }
}
