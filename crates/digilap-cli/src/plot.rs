//! Log-log line plots (Fig. 3 style) as SVG and PNG, with no system dependencies: the PNG
//! rasterizer draws with a built-in 5×7 bitmap font.

use digilap::{Error, Result};
use std::fmt::Write as _;

/// One curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend label (ASCII).
    pub label: String,
    /// `(x, y)` points, both > 0 (others are skipped).
    pub points: Vec<(f64, f64)>,
    /// RGB colour.
    pub color: [u8; 3],
    /// Dashed line (solid otherwise).
    pub dashed: bool,
}

/// A log-log plot.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LogLogPlot {
    /// Title (ASCII).
    pub title: String,
    /// Horizontal axis label.
    pub x_label: String,
    /// Vertical axis label.
    pub y_label: String,
    /// The curves; the legend lists each label once.
    pub series: Vec<Series>,
}

/// A qualitative palette of 10 distinguishable colours.
pub const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

const WIDTH: f64 = 1000.0;
const HEIGHT: f64 = 600.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 320.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;

struct Frame {
    lx: (f64, f64),
    ly: (f64, f64),
}

impl Frame {
    fn x(&self, v: f64) -> f64 {
        LEFT + (v.log10() - self.lx.0) / (self.lx.1 - self.lx.0) * (WIDTH - LEFT - RIGHT)
    }
    fn y(&self, v: f64) -> f64 {
        HEIGHT
            - BOTTOM
            - (v.log10() - self.ly.0) / (self.ly.1 - self.ly.0) * (HEIGHT - TOP - BOTTOM)
    }
}

fn decade_label(k: i32) -> String {
    format!("1e{k}")
}

impl LogLogPlot {
    fn frame(&self) -> Result<Frame> {
        let pts: Vec<(f64, f64)> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
            .collect();
        if pts.is_empty() {
            return Err(Error::InvalidArgument("plot has no positive points".into()));
        }
        let lx = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0.log10()), b.max(p.0.log10()))
            });
        let ly = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1.log10()), b.max(p.1.log10()))
            });
        let pad = |(a, b): (f64, f64)| {
            let (lo, hi) = (a.floor(), b.ceil());
            if hi - lo < 1.0 {
                (lo, lo + 1.0)
            } else {
                (lo, hi)
            }
        };
        Ok(Frame {
            lx: pad(lx),
            ly: pad(ly),
        })
    }

    fn legend(&self) -> Vec<(String, [u8; 3])> {
        let mut out: Vec<(String, [u8; 3])> = Vec::new();
        for s in &self.series {
            if !out.iter().any(|(l, _)| *l == s.label) {
                out.push((s.label.clone(), s.color));
            }
        }
        out
    }

    /// The plot as an SVG document.
    pub fn to_svg(&self) -> Result<String> {
        let f = self.frame()?;
        let esc = |s: &str| {
            s.replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;")
        };
        let mut svg = String::new();
        let _ = writeln!(
            svg,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" font-family="sans-serif" font-size="13">"#
        );
        let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let (x0, x1, y0, y1) = (LEFT, WIDTH - RIGHT, TOP, HEIGHT - BOTTOM);
        for k in f.lx.0 as i32..=f.lx.1 as i32 {
            let x = f.x(10f64.powi(k));
            let _ = writeln!(
                svg,
                r##"<line x1="{x:.1}" y1="{y0}" x2="{x:.1}" y2="{y1}" stroke="#ddd"/>"##
            );
            let _ = writeln!(
                svg,
                r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
                y1 + 18.0,
                decade_label(k)
            );
        }
        for k in f.ly.0 as i32..=f.ly.1 as i32 {
            let y = f.y(10f64.powi(k));
            let _ = writeln!(
                svg,
                r##"<line x1="{x0}" y1="{y:.1}" x2="{x1}" y2="{y:.1}" stroke="#ddd"/>"##
            );
            let _ = writeln!(
                svg,
                r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"#,
                x0 - 6.0,
                y + 4.0,
                decade_label(k)
            );
        }
        let _ = writeln!(
            svg,
            r#"<rect x="{x0}" y="{y0}" width="{}" height="{}" fill="none" stroke="black"/>"#,
            x1 - x0,
            y1 - y0
        );
        for s in &self.series {
            let pts: Vec<String> = s
                .points
                .iter()
                .filter(|(x, y)| *x > 0.0 && *y > 0.0)
                .map(|&(x, y)| format!("{:.1},{:.1}", f.x(x), f.y(y)))
                .collect();
            let [r, g, b] = s.color;
            let dash = if s.dashed {
                r#" stroke-dasharray="7,5""#
            } else {
                ""
            };
            let _ = writeln!(
                svg,
                r#"<polyline points="{}" fill="none" stroke="rgb({r},{g},{b})" stroke-width="2"{dash}/>"#,
                pts.join(" ")
            );
        }
        for (i, (label, [r, g, b])) in self.legend().iter().enumerate() {
            let y = y0 + 16.0 + 20.0 * i as f64;
            let _ = writeln!(
                svg,
                r#"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="rgb({r},{g},{b})" stroke-width="3"/>"#,
                x1 + 12.0,
                x1 + 36.0
            );
            let _ = writeln!(
                svg,
                r#"<text x="{:.1}" y="{:.1}">{}</text>"#,
                x1 + 42.0,
                y + 4.0,
                esc(label)
            );
        }
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="24" text-anchor="middle" font-size="16">{}</text>"#,
            (x0 + x1) / 2.0,
            esc(&self.title)
        );
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            (x0 + x1) / 2.0,
            HEIGHT - 16.0,
            esc(&self.x_label)
        );
        let _ = writeln!(
            svg,
            r#"<text x="18" y="{:.1}" text-anchor="middle" transform="rotate(-90 18 {:.1})">{}</text>"#,
            (y0 + y1) / 2.0,
            (y0 + y1) / 2.0,
            esc(&self.y_label)
        );
        svg.push_str("</svg>\n");
        Ok(svg)
    }

    /// The plot as a PNG image (1000 × 600, RGB).
    pub fn to_png(&self) -> Result<Vec<u8>> {
        let f = self.frame()?;
        let mut c = Canvas::new(WIDTH as usize, HEIGHT as usize);
        let (x0, x1, y0, y1) = (LEFT, WIDTH - RIGHT, TOP, HEIGHT - BOTTOM);
        let grey = [221, 221, 221];
        for k in f.lx.0 as i32..=f.lx.1 as i32 {
            let x = f.x(10f64.powi(k));
            c.line((x, y0), (x, y1), grey, 1.0, false);
            let l = decade_label(k);
            c.text(x - c.text_width(&l) / 2.0, y1 + 8.0, &l, [0, 0, 0]);
        }
        for k in f.ly.0 as i32..=f.ly.1 as i32 {
            let y = f.y(10f64.powi(k));
            c.line((x0, y), (x1, y), grey, 1.0, false);
            let l = decade_label(k);
            c.text(x0 - 8.0 - c.text_width(&l), y - 7.0, &l, [0, 0, 0]);
        }
        for (a, b, cc, d) in [
            (x0, y0, x1, y0),
            (x1, y0, x1, y1),
            (x1, y1, x0, y1),
            (x0, y1, x0, y0),
        ] {
            c.line((a, b), (cc, d), [0, 0, 0], 1.0, false);
        }
        for s in &self.series {
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .filter(|(x, y)| *x > 0.0 && *y > 0.0)
                .map(|&(x, y)| (f.x(x), f.y(y)))
                .collect();
            for w in pts.windows(2) {
                c.line(w[0], w[1], s.color, 2.0, s.dashed);
            }
        }
        for (i, (label, color)) in self.legend().iter().enumerate() {
            let y = y0 + 16.0 + 20.0 * i as f64;
            c.line((x1 + 12.0, y), (x1 + 36.0, y), *color, 3.0, false);
            c.text(x1 + 42.0, y - 7.0, label, [0, 0, 0]);
        }
        let tw = c.text_width(&self.title);
        c.text((x0 + x1) / 2.0 - tw / 2.0, 10.0, &self.title, [0, 0, 0]);
        let xw = c.text_width(&self.x_label);
        c.text(
            (x0 + x1) / 2.0 - xw / 2.0,
            HEIGHT - 26.0,
            &self.x_label,
            [0, 0, 0],
        );
        c.text(6.0, TOP - 22.0, &self.y_label, [0, 0, 0]);
        c.encode()
    }
}

/// An RGB raster with lines and bitmap text.
struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    fn new(w: usize, h: usize) -> Canvas {
        Canvas {
            w,
            h,
            px: vec![255; w * h * 3],
        }
    }

    fn blend(&mut self, x: i64, y: i64, color: [u8; 3], alpha: f64) {
        if x < 0 || y < 0 || x as usize >= self.w || y as usize >= self.h {
            return;
        }
        let i = 3 * (y as usize * self.w + x as usize);
        for k in 0..3 {
            let old = f64::from(self.px[i + k]);
            self.px[i + k] =
                (old + (f64::from(color[k]) - old) * alpha.clamp(0.0, 1.0)).round() as u8;
        }
    }

    /// A line of the given width; dashed lines alternate 7 px on, 5 px off.
    fn line(&mut self, a: (f64, f64), b: (f64, f64), color: [u8; 3], width: f64, dashed: bool) {
        let ((ax, ay), (bx, by)) = (a, b);
        let len = ((bx - ax).powi(2) + (by - ay).powi(2)).sqrt();
        let steps = (len * 2.0).ceil().max(1.0) as usize;
        let r = width / 2.0;
        for s in 0..=steps {
            let u = s as f64 / steps as f64;
            if dashed && (u * len) % 12.0 > 7.0 {
                continue;
            }
            let (x, y) = (ax + (bx - ax) * u, ay + (by - ay) * u);
            let (xi0, xi1) = ((x - r - 1.0).floor() as i64, (x + r + 1.0).ceil() as i64);
            let (yi0, yi1) = ((y - r - 1.0).floor() as i64, (y + r + 1.0).ceil() as i64);
            for py in yi0..=yi1 {
                for px in xi0..=xi1 {
                    let d = ((px as f64 - x).powi(2) + (py as f64 - y).powi(2)).sqrt();
                    let cover = (r + 0.5 - d).clamp(0.0, 1.0);
                    if cover > 0.0 {
                        self.blend(px, py, color, cover);
                    }
                }
            }
        }
    }

    const SCALE: usize = 2;

    fn text_width(&self, s: &str) -> f64 {
        (s.chars().count() * 6 * Self::SCALE) as f64
    }

    fn text(&mut self, x: f64, y: f64, s: &str, color: [u8; 3]) {
        let (x, y) = (x.round() as i64, y.round() as i64);
        for (k, ch) in s.chars().enumerate() {
            let g = glyph(ch);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..5 {
                    if bits >> (4 - col) & 1 == 1 {
                        for dy in 0..Self::SCALE {
                            for dx in 0..Self::SCALE {
                                self.blend(
                                    x + ((k * 6 + col) * Self::SCALE + dx) as i64,
                                    y + (row * Self::SCALE + dy) as i64,
                                    color,
                                    1.0,
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    fn encode(&self) -> Result<Vec<u8>> {
        encode_png(self.w, self.h, &self.px)
    }
}

/// Encodes 8-bit RGB pixels (row-major, top to bottom) as PNG.
pub(crate) fn encode_png(width: usize, height: usize, rgb: &[u8]) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc
            .write_header()
            .map_err(|e| Error::InvalidArgument(format!("PNG encoding: {e}")))?;
        writer
            .write_image_data(rgb)
            .map_err(|e| Error::InvalidArgument(format!("PNG encoding: {e}")))?;
    }
    Ok(out)
}

/// 5×7 glyphs (rows top to bottom, bit 4 = leftmost column). Upper case is drawn as lower case;
/// unknown characters as a small box.
fn glyph(c: char) -> [u8; 7] {
    match c.to_ascii_lowercase() {
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        'a' => [0x00, 0x00, 0x0E, 0x01, 0x0F, 0x11, 0x0F],
        'b' => [0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1E],
        'c' => [0x00, 0x00, 0x0E, 0x10, 0x10, 0x11, 0x0E],
        'd' => [0x01, 0x01, 0x0D, 0x13, 0x11, 0x11, 0x0F],
        'e' => [0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E],
        'f' => [0x06, 0x09, 0x08, 0x1C, 0x08, 0x08, 0x08],
        'g' => [0x00, 0x0F, 0x11, 0x11, 0x0F, 0x01, 0x0E],
        'h' => [0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11],
        'i' => [0x04, 0x00, 0x0C, 0x04, 0x04, 0x04, 0x0E],
        'j' => [0x02, 0x00, 0x06, 0x02, 0x02, 0x12, 0x0C],
        'k' => [0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12],
        'l' => [0x0C, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'm' => [0x00, 0x00, 0x1A, 0x15, 0x15, 0x11, 0x11],
        'n' => [0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11],
        'o' => [0x00, 0x00, 0x0E, 0x11, 0x11, 0x11, 0x0E],
        'p' => [0x00, 0x00, 0x1E, 0x11, 0x1E, 0x10, 0x10],
        'q' => [0x00, 0x00, 0x0D, 0x13, 0x0F, 0x01, 0x01],
        'r' => [0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10],
        's' => [0x00, 0x00, 0x0E, 0x10, 0x0E, 0x01, 0x1E],
        't' => [0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06],
        'u' => [0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0D],
        'v' => [0x00, 0x00, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'w' => [0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0A],
        'x' => [0x00, 0x00, 0x11, 0x0A, 0x04, 0x0A, 0x11],
        'y' => [0x00, 0x00, 0x11, 0x11, 0x0F, 0x01, 0x0E],
        'z' => [0x00, 0x00, 0x1F, 0x02, 0x04, 0x08, 0x1F],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        '^' => [0x04, 0x0A, 0x11, 0x00, 0x00, 0x00, 0x00],
        '/' => [0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00],
        ':' => [0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00],
        '=' => [0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00],
        ',' => [0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08],
        '+' => [0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00],
        '*' => [0x00, 0x04, 0x15, 0x0E, 0x15, 0x04, 0x00],
        '_' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F],
        ' ' => [0; 7],
        _ => [0x00, 0x1F, 0x11, 0x11, 0x11, 0x1F, 0x00],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plot() -> LogLogPlot {
        LogLogPlot {
            title: "cos(z): l2 solid, linf dashed".into(),
            x_label: "h".into(),
            y_label: "error".into(),
            series: vec![
                Series {
                    label: "heat (ii)".into(),
                    points: vec![(0.2, 0.1), (0.1, 0.05), (0.05, 0.02)],
                    color: PALETTE[0],
                    dashed: false,
                },
                Series {
                    label: "heat (ii)".into(),
                    points: vec![(0.2, 0.3), (0.1, 0.2), (0.05, 0.1)],
                    color: PALETTE[0],
                    dashed: true,
                },
            ],
        }
    }

    #[test]
    fn svg_and_png_are_well_formed() {
        let svg = plot().to_svg().unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert_eq!(svg.matches("stroke-dasharray").count(), 1);
        let png = plot().to_png().unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let reader = decoder.read_info().unwrap();
        assert_eq!((reader.info().width, reader.info().height), (1000, 600));
        let empty = LogLogPlot::default();
        assert!(empty.to_svg().is_err() && empty.to_png().is_err());
    }
}
