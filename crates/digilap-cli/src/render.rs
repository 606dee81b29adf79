//! A small offscreen renderer: triangle meshes to PNG with a z-buffer, Lambert shading,
//! per-vertex scalars through a colormap, and optional iso-lines. No display or GPU needed.

use digilap::numeric::vec3::{bounding_box, cross, sub, value_range};
use digilap::{Error, Result};

/// Colormaps for per-vertex scalars.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Colormap {
    /// Perceptually ordered dark-blue → green → yellow (viridis-like)
    Viridis,
    /// Diverging blue → white → red, centred on 0 (for eigenfunctions).
    BlueWhiteRed,
    /// Uniform light grey (shape only).
    Grey,
}

impl Colormap {
    /// The colour of `v ∈ [0, 1]` (clamped).
    pub fn color(self, v: f64) -> [f64; 3] {
        let v = if v.is_finite() {
            v.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let lerp = |stops: &[[f64; 3]]| {
            let x = v * (stops.len() - 1) as f64;
            let i = (x.floor() as usize).min(stops.len() - 2);
            let f = x - i as f64;
            [0, 1, 2].map(|k| stops[i][k] + (stops[i + 1][k] - stops[i][k]) * f)
        };
        match self {
            Colormap::Viridis => lerp(&[
                [0.267, 0.005, 0.329],
                [0.230, 0.322, 0.546],
                [0.128, 0.567, 0.551],
                [0.369, 0.789, 0.383],
                [0.993, 0.906, 0.144],
            ]),
            Colormap::BlueWhiteRed => {
                lerp(&[[0.10, 0.25, 0.75], [1.0, 1.0, 1.0], [0.75, 0.10, 0.10]])
            }
            Colormap::Grey => [0.8, 0.8, 0.8],
        }
    }
}

/// Camera and image options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Rotation about the vertical (y) axis, degrees.
    pub azimuth_deg: f64,
    /// Rotation about the horizontal axis, degrees (positive looks from above).
    pub elevation_deg: f64,
    /// Number of iso-lines across the value range (0: none).
    pub iso_lines: usize,
}

impl Default for View {
    fn default() -> Self {
        View {
            width: 512,
            height: 512,
            azimuth_deg: 30.0,
            elevation_deg: 20.0,
            iso_lines: 0,
        }
    }
}

fn normalize(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n > 0.0 {
        v.map(|c| c / n)
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// An 8-bit RGB image, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `3·width·height` bytes, RGB interleaved.
    pub pixels: Vec<u8>,
}

impl RgbImage {
    /// PNG encoding.
    pub fn to_png(&self) -> Result<Vec<u8>> {
        crate::plot::encode_png(self.width, self.height, &self.pixels)
    }
}

/// Tiles equally sized `images` row by row, `columns` per row, on a white background.
pub fn mosaic(images: &[RgbImage], columns: usize) -> Result<RgbImage> {
    let first = images
        .first()
        .ok_or_else(|| Error::InvalidArgument("no image to tile".into()))?;
    let (w, h) = (first.width, first.height);
    if columns == 0 || images.iter().any(|i| i.width != w || i.height != h) {
        return Err(Error::InvalidArgument(
            "mosaic needs ≥ 1 column and images of one size".into(),
        ));
    }
    let rows = images.len().div_ceil(columns);
    let (width, height) = (w * columns.min(images.len()), h * rows);
    let mut pixels = vec![255u8; 3 * width * height];
    for (index, image) in images.iter().enumerate() {
        let (ox, oy) = ((index % columns) * w, (index / columns) * h);
        for y in 0..h {
            let src = &image.pixels[3 * w * y..3 * w * (y + 1)];
            let start = 3 * ((oy + y) * width + ox);
            pixels[start..start + 3 * w].copy_from_slice(src);
        }
    }
    Ok(RgbImage {
        width,
        height,
        pixels,
    })
}

/// The value range a colormap spans: `range` if given, else min..max of `values` (symmetric
/// about 0 for [`Colormap::BlueWhiteRed`]), else 0..1. Non-finite values are ignored.
pub fn color_range(
    values: Option<&[f64]>,
    colormap: Colormap,
    range: Option<(f64, f64)>,
) -> (f64, f64) {
    match (values, range) {
        (_, Some(r)) => r,
        (Some(v), None) => {
            let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
            let (a, b) = if finite.is_empty() {
                (0.0, 1.0)
            } else {
                value_range(&finite)
            };
            if colormap == Colormap::BlueWhiteRed {
                let m = a.abs().max(b.abs());
                (-m, m)
            } else {
                (a, b)
            }
        }
        (None, None) => (0.0, 1.0),
    }
}

/// Per-vertex 8-bit RGB colours of `values` through `colormap` over `range` (default as in
/// [`color_range`]); values outside the range are clamped, non-finite ones get the low end.
/// `O(n)`.
pub fn vertex_colors(
    values: &[f64],
    colormap: Colormap,
    range: Option<(f64, f64)>,
) -> Vec<[u8; 3]> {
    let (lo, hi) = color_range(Some(values), colormap, range);
    let span = if hi > lo { hi - lo } else { 1.0 };
    values
        .iter()
        .map(|&v| {
            colormap
                .color((v - lo) / span)
                .map(|c| (c * 255.0).round() as u8)
        })
        .collect()
}

/// Renders `triangles` over `positions` (orthographic, fitted to the image). `values` (one per
/// vertex) are mapped through `colormap` over `range` (default: min..max, or symmetric about 0
/// for [`Colormap::BlueWhiteRed`]). Returns PNG bytes.
pub fn render_mesh(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    values: Option<&[f64]>,
    colormap: Colormap,
    range: Option<(f64, f64)>,
    view: &View,
) -> Result<Vec<u8>> {
    render_mesh_rgb(positions, triangles, values, colormap, range, view)?.to_png()
}

/// [`render_mesh`] without the PNG encoding (e.g. to tile images with [`mosaic`]).
pub fn render_mesh_rgb(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    values: Option<&[f64]>,
    colormap: Colormap,
    range: Option<(f64, f64)>,
    view: &View,
) -> Result<RgbImage> {
    let n = positions.len();
    if view.width == 0 || view.height == 0 || view.width > 8192 || view.height > 8192 {
        return Err(Error::InvalidArgument(format!(
            "image size {}×{} must be within 1..8192",
            view.width, view.height
        )));
    }
    if let Some(v) = values {
        if v.len() != n {
            return Err(Error::InvalidArgument(format!(
                "{} values for {n} vertices",
                v.len()
            )));
        }
    }
    if let Some(t) = triangles
        .iter()
        .find(|t| t.iter().any(|&i| i as usize >= n))
    {
        return Err(Error::InvalidArgument(format!(
            "triangle {t:?} out of range"
        )));
    }
    if n == 0 || positions.iter().flatten().any(|c| !c.is_finite()) {
        return Err(Error::InvalidArgument(
            "positions must be finite and non-empty".into(),
        ));
    }
    // Rotate: azimuth about y, then elevation about x.
    let (sa, ca) = view.azimuth_deg.to_radians().sin_cos();
    let (se, ce) = view.elevation_deg.to_radians().sin_cos();
    let rot = |p: [f64; 3]| {
        let (x, z) = (ca * p[0] + sa * p[2], -sa * p[0] + ca * p[2]);
        let (y, z) = (ce * p[1] - se * z, se * p[1] + ce * z);
        [x, y, z]
    };
    let q: Vec<[f64; 3]> = positions.iter().map(|&p| rot(p)).collect();
    // Vertex normals (area-weighted), rotated with the mesh.
    let mut normals = vec![[0.0; 3]; n];
    for t in triangles {
        let [a, b, c] = t.map(|i| q[i as usize]);
        let cr = cross(sub(b, a), sub(c, a));
        for &i in t {
            for k in 0..3 {
                normals[i as usize][k] += cr[k];
            }
        }
    }
    let normals: Vec<[f64; 3]> = normals.into_iter().map(normalize).collect();
    let (lo, hi) = bounding_box(&q);
    let (w, h) = (view.width as f64, view.height as f64);
    let scale = 0.92 * (w / (hi[0] - lo[0]).max(1e-300)).min(h / (hi[1] - lo[1]).max(1e-300));
    let cx = 0.5 * (lo[0] + hi[0]);
    let cy = 0.5 * (lo[1] + hi[1]);
    let sx: Vec<(f64, f64)> = q
        .iter()
        .map(|p| (w / 2.0 + (p[0] - cx) * scale, h / 2.0 - (p[1] - cy) * scale))
        .collect();
    let (vmin, vmax) = color_range(values, colormap, range);
    let span = if vmax > vmin { vmax - vmin } else { 1.0 };
    let light = normalize([0.35, 0.5, 1.0]);
    let (wi, hi_) = (view.width, view.height);
    let mut depth = vec![f64::NEG_INFINITY; wi * hi_];
    let mut value_at = vec![f64::NAN; wi * hi_];
    let mut rgb = vec![[1.0f64; 3]; wi * hi_];
    for t in triangles {
        let [i0, i1, i2] = t.map(|i| i as usize);
        let (p0, p1, p2) = (sx[i0], sx[i1], sx[i2]);
        let den = (p1.1 - p2.1) * (p0.0 - p2.0) + (p2.0 - p1.0) * (p0.1 - p2.1);
        if den.abs() < 1e-12 {
            continue;
        }
        let xmin = p0.0.min(p1.0).min(p2.0).floor().max(0.0) as usize;
        let xmax = (p0.0.max(p1.0).max(p2.0).ceil() as usize).min(wi - 1);
        let ymin = p0.1.min(p1.1).min(p2.1).floor().max(0.0) as usize;
        let ymax = (p0.1.max(p1.1).max(p2.1).ceil() as usize).min(hi_ - 1);
        for py in ymin..=ymax {
            for px in xmin..=xmax {
                let (x, y) = (px as f64 + 0.5, py as f64 + 0.5);
                let a = ((p1.1 - p2.1) * (x - p2.0) + (p2.0 - p1.0) * (y - p2.1)) / den;
                let b = ((p2.1 - p0.1) * (x - p2.0) + (p0.0 - p2.0) * (y - p2.1)) / den;
                let c = 1.0 - a - b;
                if a < -1e-9 || b < -1e-9 || c < -1e-9 {
                    continue;
                }
                let z = a * q[i0][2] + b * q[i1][2] + c * q[i2][2];
                let k = px + wi * py;
                if z <= depth[k] {
                    continue;
                }
                depth[k] = z;
                let nrm = normalize(
                    [0, 1, 2].map(|d| a * normals[i0][d] + b * normals[i1][d] + c * normals[i2][d]),
                );
                // Two-sided Lambert with some ambient light.
                let shade =
                    0.25 + 0.75 * (nrm[0] * light[0] + nrm[1] * light[1] + nrm[2] * light[2]).abs();
                let base = match values {
                    Some(v) => {
                        let val = a * v[i0] + b * v[i1] + c * v[i2];
                        value_at[k] = val;
                        colormap.color((val - vmin) / span)
                    }
                    None => colormap.color(0.5),
                };
                rgb[k] = base.map(|ch| ch * shade);
            }
        }
    }
    // Iso-lines: pixels whose level index differs from a neighbour's.
    if view.iso_lines > 0 && values.is_some() {
        let level = |v: f64| ((v - vmin) / span * view.iso_lines as f64).floor();
        let mut dark = vec![false; wi * hi_];
        for py in 0..hi_ {
            for px in 0..wi {
                let k = px + wi * py;
                if value_at[k].is_nan() {
                    continue;
                }
                let l = level(value_at[k]);
                let right = (px + 1 < wi)
                    .then(|| value_at[k + 1])
                    .filter(|v| !v.is_nan());
                let down = (py + 1 < hi_)
                    .then(|| value_at[k + wi])
                    .filter(|v| !v.is_nan());
                if right.is_some_and(|v| level(v) != l) || down.is_some_and(|v| level(v) != l) {
                    dark[k] = true;
                }
            }
        }
        for (k, d) in dark.iter().enumerate() {
            if *d {
                rgb[k] = rgb[k].map(|c| c * 0.25);
            }
        }
    }
    let bytes: Vec<u8> = rgb
        .iter()
        .flat_map(|c| c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8))
        .collect();
    Ok(RgbImage {
        width: wi,
        height: hi_,
        pixels: bytes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_an_octahedron_with_a_scalar() {
        let p = [
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ];
        let t = [
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        let v: Vec<f64> = p.iter().map(|q| q[2]).collect();
        let view = View {
            width: 64,
            height: 64,
            iso_lines: 4,
            ..View::default()
        };
        let png = render_mesh(&p, &t, Some(&v), Colormap::BlueWhiteRed, None, &view).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut buf).unwrap();
        // The centre pixel is covered (not the white background), the corner is background.
        let px = |x: usize, y: usize| &buf[3 * (x + 64 * y)..3 * (x + 64 * y) + 3];
        assert_ne!(px(32, 32), &[255, 255, 255]);
        assert_eq!(px(0, 0), &[255, 255, 255]);
        assert!(render_mesh(&p, &t, Some(&v[..3]), Colormap::Viridis, None, &view).is_err());
        assert!(render_mesh(&p, &[[0, 1, 9]], None, Colormap::Grey, None, &view).is_err());
    }
}
