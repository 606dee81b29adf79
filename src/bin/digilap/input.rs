//! The input of every command that builds a digital surface: an implicit shape or a volume
//! file, the grid step and the adjacency; and the helpers that pick surfels by position.

use crate::operator_args::AdjacencyArg;
use clap::Args;
use digilap::shape::ImplicitShape;
use digilap::{digitize, parse_shape, Adjacency, Error, Result, Volume};
use std::path::PathBuf;

/// Where the voxels come from (at most one; a command may have a default shape).
#[derive(Args, Debug)]
#[group(required = false, multiple = false, id = "source")]
pub struct Source {
    /// Implicit shape: sphere, sphere:radius=2, ellipsoid:a=1,b=0.8,c=0.6, torus:R=1,r=0.4,
    /// cube:a=1,rx=10,ry=20,rz=30, superquadric:a=1, goursat, poly:EXPR
    #[arg(long, value_name = "SPEC")]
    pub shape: Option<String>,
    /// DGtal .vol volume (Version 2 or 3); any non-zero voxel is inside
    #[arg(long, value_name = "FILE")]
    pub vol: Option<PathBuf>,
    /// Headerless .raw volume of one byte per voxel (x fastest); needs --dims
    #[arg(long, value_name = "FILE", requires = "dims")]
    pub raw: Option<PathBuf>,
}

/// Options common to every command that builds a digital surface.
#[derive(Args, Debug)]
pub struct InputArgs {
    #[command(flatten)]
    pub source: Source,
    /// Grid step h (default: 0.1 for shapes unless the command says otherwise, 1 for volume
    /// files)
    #[arg(long, value_name = "H")]
    pub h: Option<f64>,
    /// Dimensions of a --raw volume
    #[arg(long, value_name = "NX,NY,NZ", value_delimiter = ',')]
    pub dims: Option<Vec<usize>>,
    /// Surfel adjacency where two inside voxels share only an edge
    #[arg(long, value_enum, default_value = "interior")]
    pub adjacency: AdjacencyArg,
}

/// A loaded input: the volume and, for implicit shapes, the shape itself.
pub struct Input {
    pub volume: Volume,
    pub shape: Option<Box<dyn ImplicitShape>>,
    pub adjacency: Adjacency,
}

/// A command's defaults for an input given without --shape/--vol/--raw.
#[derive(Clone, Copy)]
pub struct InputDefaults {
    /// The shape used when no source is given (`None`: a source is required).
    pub shape: Option<&'static str>,
    /// The grid step of shapes when --h is not given.
    pub shape_h: f64,
}

impl InputDefaults {
    /// A source is required; shapes default to h = 0.1.
    pub const REQUIRED: InputDefaults = InputDefaults {
        shape: None,
        shape_h: 0.1,
    };
}

impl InputArgs {
    /// Whether the input is an implicit shape (given, or the default of a command that has one).
    pub fn is_shape(&self, defaults: InputDefaults) -> bool {
        self.source.shape.is_some()
            || (self.source.vol.is_none() && self.source.raw.is_none() && defaults.shape.is_some())
    }

    /// Digitizes or reads the input (a source is required).
    pub fn load(&self) -> Result<Input> {
        self.load_with(InputDefaults::REQUIRED, self.h)
    }

    /// Digitizes or reads the input with a command's defaults, at grid step `h` (`None`: the
    /// defaults).
    pub fn load_with(&self, defaults: InputDefaults, h: Option<f64>) -> Result<Input> {
        let adjacency = self.adjacency.into();
        let spec = self.source.shape.as_deref().or(
            if self.source.vol.is_none() && self.source.raw.is_none() {
                defaults.shape
            } else {
                None
            },
        );
        if let Some(spec) = spec {
            let shape = parse_shape(spec)?;
            let volume = digitize(shape.as_ref(), h.unwrap_or(defaults.shape_h), None)?;
            return Ok(Input {
                volume,
                shape: Some(shape),
                adjacency,
            });
        }
        let mut volume = if let Some(path) = &self.source.vol {
            Volume::read_vol(path)?
        } else if let Some(path) = &self.source.raw {
            let d = self
                .dims
                .as_deref()
                .filter(|d| d.len() == 3)
                .ok_or_else(|| Error::InvalidArgument("--raw needs --dims NX,NY,NZ".into()))?;
            Volume::read_raw(path, [d[0], d[1], d[2]], [0; 3], 1.0)?
        } else {
            return Err(Error::InvalidArgument(
                "give --shape, --vol or --raw".into(),
            ));
        };
        volume.set_h(h.unwrap_or(1.0))?;
        Ok(Input {
            volume,
            shape: None,
            adjacency,
        })
    }
}

/// `--source X,Y,Z`: a point whose nearest surfel is the source of a diffusion, a geodesic or
/// an exported scalar (default: the command's own, usually the surfel of largest z).
#[derive(Args, Debug, Clone)]
pub struct SourcePoint {
    /// Source point; the nearest surfel is the source
    #[arg(
        long = "source",
        id = "source_point",
        value_delimiter = ',',
        allow_negative_numbers = true,
        value_name = "X,Y,Z"
    )]
    pub point: Option<Vec<f64>>,
}

impl SourcePoint {
    /// The source surfel: nearest the point, or by default the surfel of largest z.
    pub fn surfel(&self, centroids: &[[f64; 3]]) -> Result<usize> {
        source_surfel(centroids, self.point.as_deref())
    }
}

/// The surfel whose centroid is nearest `target` (length units).
pub fn nearest_surfel(centroids: &[[f64; 3]], target: [f64; 3]) -> Result<usize> {
    let d2 = |p: [f64; 3]| (0..3).map(|a| (p[a] - target[a]).powi(2)).sum::<f64>();
    (0..centroids.len())
        .min_by(|&a, &b| d2(centroids[a]).total_cmp(&d2(centroids[b])))
        .ok_or_else(|| Error::InvalidArgument("empty surface".into()))
}

/// The source surfel of `geodesic`, `export` and `diffusion`: the one nearest `point`
/// (X,Y,Z), or by default the surfel of largest z.
pub fn source_surfel(centroids: &[[f64; 3]], point: Option<&[f64]>) -> Result<usize> {
    let target = match point {
        Some(&[x, y, z]) if [x, y, z].iter().all(|v| v.is_finite()) => [x, y, z],
        Some(&[_, _, _]) => return Err(Error::InvalidArgument("source must be finite".into())),
        Some(_) => return Err(Error::InvalidArgument("--source takes X,Y,Z".into())),
        None => {
            let top = (0..centroids.len())
                .max_by(|&a, &b| centroids[a][2].total_cmp(&centroids[b][2]))
                .ok_or_else(|| Error::InvalidArgument("empty surface".into()))?;
            centroids[top]
        }
    };
    nearest_surfel(centroids, target)
}

/// Writes `bytes` to `path` (the error names the path).
pub fn write_file(path: &std::path::Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    std::fs::write(path, bytes).map_err(|e| Error::io(path.display(), e))
}

/// Creates the output directory `path` and its parents.
pub fn create_dir(path: &std::path::Path) -> Result<()> {
    std::fs::create_dir_all(path).map_err(|e| Error::io(path.display(), e))
}
