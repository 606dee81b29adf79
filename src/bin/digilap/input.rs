//! Input options shared by the commands: an implicit shape or a volume file.

use clap::Args;
use digilap::shape::ImplicitShape;
use digilap::{digitize, parse_shape, Adjacency, Error, Result, Volume};
use std::path::PathBuf;

/// Where the voxels come from.
#[derive(Args, Debug)]
#[group(required = true, multiple = false, id = "source")]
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
    /// Grid step h (default: 0.1 for shapes, 1 for volume files)
    #[arg(long, value_name = "H")]
    pub h: Option<f64>,
    /// Dimensions of a --raw volume
    #[arg(long, value_name = "NX,NY,NZ", value_delimiter = ',')]
    pub dims: Option<Vec<usize>>,
    /// Surfel adjacency where two inside voxels share only an edge
    #[arg(long, default_value = "interior", value_parser = ["interior", "exterior"])]
    pub adjacency: String,
}

/// A loaded input: the volume and, for implicit shapes, the shape itself.
pub struct Input {
    pub volume: Volume,
    pub shape: Option<Box<dyn ImplicitShape>>,
    pub adjacency: Adjacency,
}

impl InputArgs {
    /// Digitizes or reads the input.
    pub fn load(&self) -> Result<Input> {
        self.load_with_h(self.h)
    }

    /// Like [`load`](Self::load) with another grid step (`None`: the defaults).
    pub fn load_with_h(&self, h: Option<f64>) -> Result<Input> {
        let adjacency: Adjacency = self.adjacency.parse()?;
        if let Some(spec) = &self.source.shape {
            let shape = parse_shape(spec)?;
            let h = h.unwrap_or(0.1);
            let volume = digitize(shape.as_ref(), h, None)?;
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

/// The source surfel of `geodesic` and `export`: the one nearest `point` (X,Y,Z), or by default
/// the surfel of largest z.
pub fn source_surfel(centroids: &[[f64; 3]], point: Option<&[f64]>) -> Result<usize> {
    let empty = || Error::InvalidArgument("empty surface".into());
    let target = match point {
        Some(&[x, y, z]) => [x, y, z],
        Some(_) => return Err(Error::InvalidArgument("--source takes X,Y,Z".into())),
        None => {
            let top = (0..centroids.len())
                .max_by(|&a, &b| centroids[a][2].total_cmp(&centroids[b][2]))
                .ok_or_else(empty)?;
            centroids[top]
        }
    };
    let d2 = |p: [f64; 3]| (0..3).map(|a| (p[a] - target[a]).powi(2)).sum::<f64>();
    (0..centroids.len())
        .min_by(|&a, &b| d2(centroids[a]).total_cmp(&d2(centroids[b])))
        .ok_or_else(empty)
}
