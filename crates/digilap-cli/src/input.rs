//! The input of every command that builds a digital surface: an implicit shape or a volume
//! file, the grid step and the adjacency; and the helpers that pick surfels by position.

use crate::operator_args::{named, OperatorArgs};
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::Args;
use digilap::image::ImageFormat;
use digilap::operators::OperatorKind;
use digilap::pipeline::{Input, Positions, Prepared, Recipe, Storage};
use digilap::voxelize::MeshGrid;
use digilap::{parse_shape, Adjacency, Error, Grid, Image, Named, Result, ScalarType, Selection};
use std::path::{Path, PathBuf};

/// Where the voxels come from (at most one; a command may have a default shape).
#[derive(Args, Debug)]
#[group(required = false, multiple = false, id = "source")]
pub struct Source {
    /// Implicit shape: sphere, sphere:radius=2, ellipsoid:a=1,b=0.8,c=0.6, torus:R=1,r=0.4,
    /// spheres:n=100,r=0.02,seed=1,
    /// cube:a=1,rx=10,ry=20,rz=30, superquadric:a=1, goursat, poly:EXPR
    #[arg(long, value_name = "SPEC")]
    pub shape: Option<String>,
    /// An image file of any supported format, by extension: .vol, .nii, .nii.gz, .hdr/.img,
    /// .raw (with --dims, --dtype); non-zero voxels are inside unless --threshold/--label
    #[arg(long, value_name = "FILE")]
    pub input: Option<PathBuf>,
    /// DGtal .vol volume (Version 2 or 3); any non-zero voxel is inside
    #[arg(long, value_name = "FILE")]
    pub vol: Option<PathBuf>,
    /// Headerless .raw volume of one byte per voxel (x fastest); needs --dims
    #[arg(long, value_name = "FILE", requires = "dims")]
    pub raw: Option<PathBuf>,
    /// A triangle mesh (.ply, .obj, .off, .stl), voxelized by its generalized winding number
    /// (holes, flipped or duplicated faces allowed) at --resolution or --h
    #[arg(long, value_name = "FILE")]
    pub mesh: Option<PathBuf>,
}

/// Options common to every command that builds a digital surface.
#[derive(Args, Debug)]
pub struct InputArgs {
    #[command(flatten)]
    pub source: Source,
    /// Grid step h, or one spacing per axis HX,HY,HZ (default: 0.1 for shapes unless the
    /// command says otherwise; a volume file's own spacing)
    #[arg(long, value_name = "H|HX,HY,HZ")]
    pub h: Option<Spacing>,
    /// Digitize the shape on a grid rotated by RX, RY, RZ degrees about x, then y, then z
    /// (direction R = Rz·Ry·Rx); positions and normals are reported in the shape's frame
    #[arg(
        long,
        value_name = "RX,RY,RZ",
        value_delimiter = ',',
        allow_negative_numbers = true
    )]
    pub rotate: Option<Vec<f64>>,
    /// Voxels along the longest side of a --mesh's bounding box (default 256; --h gives the
    /// voxel size instead)
    #[arg(long, value_name = "N", conflicts_with = "h")]
    pub resolution: Option<usize>,
    #[command(flatten)]
    pub raw: RawArgs,
    #[command(flatten)]
    pub selection: SelectionArgs,
    /// Surfel adjacency where two inside voxels share only an edge
    #[arg(long, value_parser = named::<Adjacency>(), default_value = "interior")]
    pub adjacency: Adjacency,
    /// Where surfels sit on a thresholded grey image: face centroids or the interpolated
    /// iso-surface crossings (auto: crossings for the heat operators, measured better there)
    #[arg(long, value_parser = named::<Positions>(), default_value = "auto")]
    pub positions: Positions,
    /// How the voxels are stored: one byte per voxel of the box, bricks of the occupied shell
    /// (a --shape is digitized straight into them, even beyond the 4 GiB voxel limit; other
    /// inputs are converted after reading), or auto (bricks for a --shape beyond 2^30 voxels)
    #[arg(long, value_parser = named::<Storage>(), default_value = "auto")]
    pub storage: Storage,
}

/// `--h`: one grid step, or one spacing per axis (length units, each finite and > 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spacing(pub [f64; 3]);

impl std::str::FromStr for Spacing {
    type Err = Error;
    fn from_str(text: &str) -> Result<Spacing> {
        let values: Vec<f64> = text
            .split(',')
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .map_err(|_| Error::Parse(format!("grid step '{v}' is not a number")))
            })
            .collect::<Result<_>>()?;
        let spacing = match values[..] {
            [h] => [h; 3],
            [x, y, z] => [x, y, z],
            _ => {
                return Err(Error::Parse(format!(
                    "--h takes H or HX,HY,HZ, got '{text}'"
                )))
            }
        };
        Grid::with_spacing(spacing)?;
        Ok(Spacing(spacing))
    }
}

impl Spacing {
    /// The one grid step of an isotropic spacing (commands that sweep `h` take one).
    pub fn isotropic(self) -> Result<f64> {
        let [x, y, z] = self.0;
        if x == y && y == z {
            Ok(x)
        } else {
            Err(Error::InvalidArgument(format!(
                "this command takes one grid step, not the spacing {:?}",
                self.0
            )))
        }
    }
}

impl From<f64> for Spacing {
    fn from(h: f64) -> Spacing {
        Spacing([h; 3])
    }
}

/// An image format named on the command line (overrides the extension): one of the library's
/// formats, or a headerless `raw` file laid out by `--dims`, `--dtype`, `--big-endian`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileFormat {
    /// A format with a header.
    Image(ImageFormat),
    /// Headerless voxels.
    Raw,
}

/// The parser of `--format`: the library's format names and `raw`.
fn file_format() -> impl TypedValueParser<Value = FileFormat> {
    PossibleValuesParser::new(
        ImageFormat::TABLE
            .iter()
            .map(|(_, name, help)| PossibleValue::new(*name).help(*help))
            .chain([PossibleValue::new("raw").help("headerless voxels (--dims, --dtype)")]),
    )
    .try_map(|name: String| match name.as_str() {
        "raw" => Ok(FileFormat::Raw),
        name => ImageFormat::from_name(name).map(FileFormat::Image),
    })
}

/// How a headerless `.raw` file is laid out, and the format of an image file.
#[derive(Args, Debug, Clone)]
pub struct RawArgs {
    /// Image format of --input or of `info`'s file (default: by extension)
    #[arg(long, value_parser = file_format())]
    pub format: Option<FileFormat>,
    /// Dimensions of a .raw volume
    #[arg(long, value_name = "NX,NY,NZ", value_delimiter = ',')]
    pub dims: Option<Vec<usize>>,
    /// Voxel type of a .raw volume
    #[arg(long, value_parser = named::<ScalarType>(), default_value = "u8")]
    pub dtype: ScalarType,
    /// The .raw voxels are big-endian (default little-endian)
    #[arg(long)]
    pub big_endian: bool,
}

/// Which voxels of an image are inside: one definition for every command.
#[derive(Args, Debug, Clone)]
pub struct SelectionArgs {
    /// Keep the voxels in DGtal's ]LO, HI] ("LO," or ",HI" for one side) instead of the
    /// non-zero ones
    #[arg(long, value_name = "LO,HI", allow_hyphen_values = true)]
    pub threshold: Option<String>,
    /// Keep the voxels whose value is one of these labels
    #[arg(
        long,
        value_name = "L[,L2…]",
        value_delimiter = ',',
        allow_negative_numbers = true,
        conflicts_with = "threshold"
    )]
    pub label: Option<Vec<i64>>,
}

impl SelectionArgs {
    /// The rule the flags give, or `None` (the default: non-zero is inside).
    pub fn selection(&self) -> Result<Option<Selection>> {
        Ok(match (&self.threshold, &self.label) {
            (Some(t), _) => Some(Selection::parse_threshold(t)?),
            (None, Some(labels)) => Some(Selection::Labels(labels.clone())),
            (None, None) => None,
        })
    }
}

impl RawArgs {
    /// Reads `path` as a headerless `.raw` file laid out by these flags.
    fn read_raw(&self, path: &Path) -> Result<Image> {
        let d = self
            .dims
            .as_deref()
            .filter(|d| d.len() == 3)
            .ok_or_else(|| Error::InvalidArgument("a .raw file needs --dims NX,NY,NZ".into()))?;
        Image::read_raw(path, [d[0], d[1], d[2]], self.dtype, self.big_endian)
    }
}

/// Reads an image file in the `--format` given, else by its extension (`.raw`: laid out by
/// `raw`); returns the format's name and the image.
pub fn read_image(path: &Path, raw: &RawArgs) -> Result<(&'static str, Image)> {
    let by_extension = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("raw"));
    let format = match raw.format {
        Some(FileFormat::Raw) => None,
        Some(FileFormat::Image(f)) => Some(f),
        None if by_extension => None,
        None => return Image::read(path).map(|(f, image)| (f.name(), image)),
    };
    match format {
        Some(f) => Ok((f.name(), Image::read_as(path, f)?)),
        None => Ok(("raw", raw.read_raw(path)?)),
    }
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
        self.source.shape.is_some() || (!self.has_file() && defaults.shape.is_some())
    }

    /// Whether a volume file is given (--input, --vol or --raw).
    fn has_file(&self) -> bool {
        self.source.input.is_some()
            || self.source.vol.is_some()
            || self.source.raw.is_some()
            || self.source.mesh.is_some()
    }

    /// Reads or describes the input (a source is required) and prepares its surface with the
    /// operator flags `operator`, surfels placed for the operators `kinds`.
    pub fn prepare(&self, operator: &OperatorArgs, kinds: &[OperatorKind]) -> Result<Prepared> {
        self.prepare_with(InputDefaults::REQUIRED, self.h, operator, kinds)
    }

    /// [`prepare`](Self::prepare) with a command's defaults and spacing `h` (`None`: the
    /// defaults).
    pub fn prepare_with(
        &self,
        defaults: InputDefaults,
        h: Option<Spacing>,
        operator: &OperatorArgs,
        kinds: &[OperatorKind],
    ) -> Result<Prepared> {
        operator.apply_to(self.recipe(defaults, h)?).prepare(kinds)
    }

    /// The library recipe of these flags with a command's defaults, with spacing `h` (`None`:
    /// the defaults): the input read (files) or described (shapes), adjacency, positions and
    /// storage; normals and operators keep the library defaults.
    pub fn recipe(&self, defaults: InputDefaults, h: Option<Spacing>) -> Result<Recipe> {
        let recipe = |input| Recipe {
            adjacency: self.adjacency,
            positions: self.positions,
            storage: self.storage,
            ..Recipe::new(input)
        };
        if self.resolution.is_some() && self.source.mesh.is_none() {
            return Err(Error::InvalidArgument(
                "--resolution sets the voxels of a --mesh".into(),
            ));
        }
        let spec = self.source.shape.as_deref().or(if self.has_file() {
            None
        } else {
            defaults.shape
        });
        let selects = self.selection.threshold.is_some() || self.selection.label.is_some();
        // The library refuses it too; here the message names the flags.
        if self.positions == Positions::Interpolated && self.selection.threshold.is_none() {
            return Err(Error::InvalidArgument(
                "--positions interpolated needs a grey image selected by --threshold".into(),
            ));
        }
        if let Some(spec) = spec {
            if selects {
                return Err(Error::InvalidArgument(
                    "--threshold and --label select voxels of a volume file, not of a --shape"
                        .into(),
                ));
            }
            let shape = parse_shape(spec)?;
            let spacing = h.unwrap_or(Spacing::from(defaults.shape_h)).0;
            let direction = match self.rotate.as_deref() {
                None => digilap::grid::IDENTITY,
                Some(&[rx, ry, rz]) if [rx, ry, rz].iter().all(|v| v.is_finite()) => {
                    Grid::rotation_degrees(rx, ry, rz)
                }
                Some(_) => {
                    return Err(Error::InvalidArgument(
                        "--rotate takes three finite angles RX,RY,RZ (degrees)".into(),
                    ))
                }
            };
            let grid = Grid {
                spacing,
                origin: [0.0; 3],
                direction,
            };
            return Ok(recipe(Input::Shape { shape, grid }));
        }
        if let Some(path) = &self.source.mesh {
            if selects {
                return Err(Error::InvalidArgument(
                    "--threshold and --label select voxels of an image, not of a --mesh".into(),
                ));
            }
            if self.rotate.is_some() {
                return Err(Error::InvalidArgument(
                    "--rotate places the grid of a --shape, not of a --mesh".into(),
                ));
            }
            let mesh = digilap::mesh_io::read_mesh(path)?;
            let grid = match (h, self.resolution) {
                (Some(spacing), _) => MeshGrid::Step(spacing.isotropic()?),
                (None, Some(n)) => MeshGrid::Resolution(n),
                (None, None) => MeshGrid::default(),
            };
            return Ok(recipe(Input::Mesh { mesh, grid }));
        }
        let image = match (&self.source.input, &self.source.vol, &self.source.raw) {
            (Some(path), _, _) => read_image(path, &self.raw)?.1,
            (None, Some(path), _) => Image::read_vol(path)?,
            (None, None, Some(path)) => self.raw.read_raw(path)?,
            (None, None, None) => {
                return Err(Error::InvalidArgument(
                    "give --shape, --input, --vol, --raw or --mesh".into(),
                ))
            }
        };
        if self.rotate.is_some() {
            return Err(Error::InvalidArgument(
                "--rotate places the grid of a --shape; a volume file has its own direction".into(),
            ));
        }
        let selection = self.selection.selection()?.unwrap_or(Selection::NonZero);
        Ok(recipe(Input::Image {
            image,
            selection,
            spacing: h.map(|s| s.0),
        }))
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
