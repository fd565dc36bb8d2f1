//! Line charts as PNG files (the evaluation's Figure 5 and 6 analogues): tiny-skia draws, ab_glyph
//! sets the labels in the bundled DejaVu Sans.

use std::path::Path;

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use anyhow::{Context, Result, anyhow};
use tiny_skia::{Color, Paint, PathBuilder, Pixmap, Stroke, Transform};

/// One line of a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) points, in order.
    pub points: Vec<(f64, f64)>,
    /// RGB.
    pub color: [u8; 3],
}

/// One panel: axes, title, lines.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Above the panel.
    pub title: String,
    /// Under the x axis.
    pub x_label: String,
    /// Beside the y axis.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// x on a log(1 + x) scale (for projection counts 0..50).
    pub log1p_x: bool,
}

/// "Nice" tick values covering [lo, hi]: steps of 1, 2 or 5 times a power of ten.
fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= n as f64)
        .unwrap_or(10.0 * mag);
    let mut v = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while v <= hi + step * 1e-9 {
        out.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
        v += step;
    }
    out
}

/// Labels of tick values: the fewest decimals (at most 4) that tell neighbours apart.
fn labels(ticks: &[f64]) -> Vec<String> {
    let with = |d: usize| -> Vec<String> {
        ticks
            .iter()
            .map(|v| {
                let s = format!("{v:.d$}");
                if s.trim_start_matches('-')
                    .chars()
                    .all(|c| c == '0' || c == '.')
                {
                    s.trim_start_matches('-').to_string()
                } else {
                    s
                }
            })
            .collect()
    };
    (0..4)
        .map(with)
        .find(|l| l.windows(2).all(|w| w[0] != w[1]))
        .unwrap_or_else(|| with(4))
}

struct Canvas<'a> {
    pixmap: &'a mut Pixmap,
    font: FontRef<'a>,
}

impl Canvas<'_> {
    fn text(&mut self, s: &str, x: f32, y: f32, size: f32, anchor: f32, rgb: [u8; 3]) {
        let scale = PxScale::from(size);
        let scaled = self.font.as_scaled(scale);
        let width: f32 = s
            .chars()
            .map(|c| scaled.h_advance(self.font.glyph_id(c)))
            .sum();
        let mut caret = x - anchor * width;
        let (w, h) = (self.pixmap.width() as i32, self.pixmap.height() as i32);
        let stride = w as usize;
        for c in s.chars() {
            let id = self.font.glyph_id(c);
            let glyph = id.with_scale_and_position(scale, point(caret, y));
            caret += scaled.h_advance(id);
            let Some(outline) = self.font.outline_glyph(glyph) else {
                continue;
            };
            let bounds = outline.px_bounds();
            let data = self.pixmap.data_mut();
            outline.draw(|gx, gy, cov| {
                let px = bounds.min.x as i32 + gx as i32;
                let py = bounds.min.y as i32 + gy as i32;
                if px < 0 || py < 0 || px >= w || py >= h {
                    return;
                }
                let i = (py as usize * stride + px as usize) * 4;
                let a = cov.clamp(0.0, 1.0);
                for k in 0..3 {
                    let dst = f32::from(data[i + k]);
                    data[i + k] = (dst * (1.0 - a) + f32::from(rgb[k]) * a).round() as u8;
                }
                data[i + 3] = 255;
            });
        }
    }

    fn line(&mut self, pts: &[(f32, f32)], rgb: [u8; 3], width: f32) {
        let mut pb = PathBuilder::new();
        for (i, &(x, y)) in pts.iter().enumerate() {
            if i == 0 {
                pb.move_to(x, y);
            } else {
                pb.line_to(x, y);
            }
        }
        if pts.len() == 1 {
            pb.line_to(pts[0].0 + 0.01, pts[0].1);
        }
        let Some(path) = pb.finish() else { return };
        let mut paint = Paint::default();
        paint.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
        paint.anti_alias = true;
        let stroke = Stroke {
            width,
            ..Default::default()
        };
        self.pixmap
            .stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }

    fn dot(&mut self, x: f32, y: f32, r: f32, rgb: [u8; 3]) {
        if let Some(path) = PathBuilder::from_circle(x, y, r) {
            let mut paint = Paint::default();
            paint.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
            paint.anti_alias = true;
            self.pixmap.fill_path(
                &path,
                &paint,
                tiny_skia::FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }
}

fn draw_chart(c: &mut Canvas, chart: &Chart, x0: f32, y0: f32, w: f32, h: f32) {
    let (left, right, top, bottom) = (x0 + 70.0, x0 + w - 20.0, y0 + 40.0, y0 + h - 55.0);
    let fx = |x: f64| if chart.log1p_x { (1.0 + x).ln() } else { x };
    let pts: Vec<(f64, f64)> = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let (mut xlo, mut xhi) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (mut ylo, mut yhi) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    if !xlo.is_finite() {
        (xlo, xhi, ylo, yhi) = (0.0, 1.0, 0.0, 1.0);
    }
    if xhi <= xlo {
        xhi = xlo + 1.0;
    }
    let pad = ((yhi - ylo) * 0.08).max(1e-6);
    ylo = if ylo >= 0.0 {
        (ylo - pad).max(0.0)
    } else {
        ylo - pad
    };
    yhi += pad;
    let sx = |x: f64| left + (right - left) * ((fx(x) - fx(xlo)) / (fx(xhi) - fx(xlo))) as f32;
    let sy = |y: f64| bottom - (bottom - top) * ((y - ylo) / (yhi - ylo)) as f32;
    let grey = [215, 215, 215];
    let ink = [40, 40, 40];
    // x ticks at the data's own x values when there are few of them (projection counts), else
    // round ones.
    let mut data_x: Vec<f64> = pts.iter().map(|p| p.0).collect();
    data_x.sort_by(f64::total_cmp);
    data_x.dedup();
    let xt = if chart.log1p_x || data_x.len() <= 12 {
        data_x
    } else {
        ticks(xlo, xhi, 6)
    };
    for (&t, l) in xt.iter().zip(labels(&xt)) {
        c.line(&[(sx(t), top), (sx(t), bottom)], grey, 1.0);
        c.text(&l, sx(t), bottom + 18.0, 13.0, 0.5, ink);
    }
    let yt = ticks(ylo, yhi, 5);
    for (&t, l) in yt.iter().zip(labels(&yt)) {
        c.line(&[(left, sy(t)), (right, sy(t))], grey, 1.0);
        c.text(&l, left - 6.0, sy(t) + 4.0, 13.0, 1.0, ink);
    }
    c.line(
        &[
            (left, top),
            (left, bottom),
            (right, bottom),
            (right, top),
            (left, top),
        ],
        ink,
        1.2,
    );
    c.text(
        &chart.title,
        (left + right) / 2.0,
        y0 + 24.0,
        16.0,
        0.5,
        ink,
    );
    c.text(
        &chart.x_label,
        (left + right) / 2.0,
        bottom + 40.0,
        14.0,
        0.5,
        ink,
    );
    c.text(&chart.y_label, x0 + 6.0, top - 8.0, 13.0, 0.0, ink);
    for (k, s) in chart.series.iter().enumerate() {
        let p: Vec<(f32, f32)> = s
            .points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .map(|&(x, y)| (sx(x), sy(y)))
            .collect();
        c.line(&p, s.color, 2.2);
        for &(x, y) in &p {
            c.dot(x, y, 3.5, s.color);
        }
        let ly = top + 18.0 + 18.0 * k as f32;
        c.line(
            &[(right - 150.0, ly - 4.0), (right - 125.0, ly - 4.0)],
            s.color,
            2.5,
        );
        c.text(&s.label, right - 118.0, ly, 13.0, 0.0, ink);
    }
}

/// Writes `s` into `pixmap` at (x, y) (baseline, left) in DejaVu Sans of `size` px.
pub fn draw_text(
    pixmap: &mut Pixmap,
    font: &[u8],
    s: &str,
    x: f32,
    y: f32,
    size: f32,
    rgb: [u8; 3],
) -> Result<()> {
    let font = FontRef::try_from_slice(font).map_err(|e| anyhow!("font: {e}"))?;
    Canvas { pixmap, font }.text(s, x, y, size, 0.0, rgb);
    Ok(())
}

/// Draws `charts` side by side into one PNG of `height` pixels, `panel_width` per chart, written
/// atomically to `path`.
pub fn save_png(
    charts: &[Chart],
    panel_width: u32,
    height: u32,
    font: &[u8],
    path: &Path,
) -> Result<()> {
    let font = FontRef::try_from_slice(font).map_err(|e| anyhow!("font: {e}"))?;
    let width = panel_width * charts.len().max(1) as u32;
    let mut pixmap = Pixmap::new(width, height).ok_or_else(|| anyhow!("bad image size"))?;
    pixmap.fill(Color::WHITE);
    let mut canvas = Canvas {
        pixmap: &mut pixmap,
        font,
    };
    for (i, chart) in charts.iter().enumerate() {
        draw_chart(
            &mut canvas,
            chart,
            (i as u32 * panel_width) as f32,
            0.0,
            panel_width as f32,
            height as f32,
        );
    }
    let bytes = pixmap
        .encode_png()
        .map_err(|e| anyhow!("PNG encoding: {e}"))?;
    sim::formats::write_atomic(path, &bytes).with_context(|| format!("{}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_tell_neighbouring_ticks_apart() {
        assert_eq!(labels(&[1.70, 1.72, 1.74]), ["1.70", "1.72", "1.74"]);
        assert_eq!(labels(&[0.0, 10.0, 20.0]), ["0", "10", "20"]);
        assert_eq!(labels(&[1.5, 2.0, 2.5]), ["1.5", "2.0", "2.5"]);
        assert_eq!(labels(&[-0.0, 0.5]), ["0.0", "0.5"]);
    }

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(ticks(0.0, 10.0, 5), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t = ticks(3.2, 17.9, 5);
        assert!(
            t.first().copied().unwrap_or(0.0) >= 3.2 && t.len() >= 3,
            "{t:?}"
        );
    }
}
