//! The whole pipeline as one value: a [`Recipe`] says where the voxels come from and how the
//! surface, its normals, measures and operators are made; [`Recipe::prepare`] runs it up to the
//! digital surface and resolves every scale once ([`Scales`]); the [`Prepared`] value then
//! makes normals, measures and operators with those scales. Every front end (the command line,
//! the C ABI's defaults, Python through the C ABI) builds through it, so a default changes here
//! and nowhere else.
//!
//! Long stages report progress and honour cancellation through the current
//! [`Context`](crate::Context) (see [`crate::context::stage`]).

use crate::context::stage;
use crate::digitize::{digitize, Digitization, LatticeBox};
use crate::dual_mesh::DualMesh;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::image::{Image, Selection, SelectionReport};
use crate::measures::SurfelMeasures;
use crate::mesh::TriangleMesh;
use crate::normals::integral_invariant::{
    BallCentering, IiMethod, IntegralInvariant, DGTAL_ALPHA, SCALED_K,
};
use crate::normals::NormalField;
use crate::operators::{
    build_operator, KernelTime, LaplaceOperator, OperatorInputs, OperatorKind, OperatorOptions,
};
use crate::shape::ImplicitShape;
use crate::subvoxel::{self, PositionMode};
use crate::surface::{Adjacency, DigitalSurface};
use crate::volume::{SparseVolume, Volume, Voxels};
use crate::voxelize::MeshGrid;

#[cfg(test)]
mod tests;

/// Where surfel normals (and the measures μ made from them) come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NormalSource {
    /// The trivial normals `q − p` (μ = h²).
    Trivial,
    /// The implicit shape's gradient at the surfel's projection (needs [`Input::Shape`]).
    Exact,
    /// The integral-invariant covariance estimator, radius from [`IiRule`].
    #[default]
    Ii,
    /// The grey levels' gradient (needs an [`Input::Image`] selected by a threshold).
    Gradient,
}

impl NormalSource {
    /// Every source.
    pub const ALL: [NormalSource; 4] = [
        NormalSource::Trivial,
        NormalSource::Exact,
        NormalSource::Ii,
        NormalSource::Gradient,
    ];
}

crate::named!(
    NormalSource,
    "normal source",
    [
        (NormalSource::Trivial, "trivial", "q − p of each surfel (μ = h²)"),
        (
            NormalSource::Exact,
            "exact",
            "gradient of the implicit shape at the projected centroid (needs a shape)"
        ),
        (
            NormalSource::Ii,
            "ii",
            "integral-invariant covariance estimator"
        ),
        (
            NormalSource::Gradient,
            "gradient",
            "gradient of the grey levels at the surfel (needs a grey image selected by a threshold)"
        ),
    ]
);

/// Where surfels sit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Positions {
    /// Iso-surface crossings when the input is a grey image selected by a threshold and every
    /// operator asked for is a heat operator (measured better there); face centroids otherwise.
    #[default]
    Auto,
    /// Face centroids.
    Centroid,
    /// Iso-surface crossings of the grey levels (needs a threshold selection).
    Interpolated,
}

crate::named!(
    Positions,
    "positions",
    [
        (
            Positions::Auto,
            "auto",
            "crossings for the heat operators on thresholded grey images, centroids otherwise"
        ),
        (Positions::Centroid, "centroid", "face centroids"),
        (
            Positions::Interpolated,
            "interpolated",
            "iso-surface crossings of the grey levels (needs a threshold)"
        ),
    ]
);

/// How a digitized shape's voxels are stored (the same surface either way).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Storage {
    /// Bricks when the shape's box exceeds [`SPARSE_SHAPE_VOXELS`], bytes otherwise; other
    /// inputs as read.
    #[default]
    Auto,
    /// One byte per voxel of the box (the II moments may use FFTs).
    Dense,
    /// Bricks of 16³ voxels, memory following the shell.
    Sparse,
}

crate::named!(
    Storage,
    "storage",
    [
        (
            Storage::Auto,
            "auto",
            "bricks for a shape whose box exceeds 2^30 voxels, as read otherwise"
        ),
        (
            Storage::Dense,
            "dense",
            "one byte per voxel of the box (the II moments may use FFTs)"
        ),
        (
            Storage::Sparse,
            "sparse",
            "bricks of 16³ voxels, memory following the shell"
        ),
    ]
);

/// Boxes of more voxels than this are digitized by bricks under [`Storage::Auto`] (1 GiB of
/// bytes; below it the dense box keeps the FFT path of the II moments available).
pub const SPARSE_SHAPE_VOXELS: u64 = 1 << 30;

/// Where the voxels come from.
pub enum Input {
    /// An implicit shape, Gauss-digitized on `grid` (`f(x) ≤ 0` inside).
    Shape {
        /// The shape (kept: exact normals and `mesh-projected` read it).
        shape: Box<dyn ImplicitShape>,
        /// The lattice it is digitized on (spacing, origin, direction).
        grid: Grid,
    },
    /// An image whose inside voxels `selection` picks.
    Image {
        /// The image (kept when a threshold selects it: sub-voxel positions and gradient
        /// normals read its grey levels).
        image: Image,
        /// Which voxels are inside.
        selection: Selection,
        /// Replaces the file's spacing (length units per axis), keeping origin and direction.
        spacing: Option<[f64; 3]>,
    },
    /// A triangle mesh, voxelized by its generalized winding number.
    Mesh {
        /// The mesh (kept: front ends carry values back to its vertices).
        mesh: TriangleMesh,
        /// Voxel size or resolution.
        grid: MeshGrid,
    },
    /// A caller's voxels.
    Voxels(Voxels),
}

/// The integral-invariant ball: its radius rule and how its moments are taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IiRule {
    /// Radius factor `k` in `r = k·ℓ·(h/ℓ)^α` (default [`SCALED_K`] = 1).
    pub k: f64,
    /// Radius exponent `α` (default [`DGTAL_ALPHA`] = 0.33; the theory's 1/3).
    pub alpha: f64,
    /// A fixed radius in length units, overriding `k` and `α`.
    pub radius: Option<f64>,
    /// Ball centre.
    pub centering: BallCentering,
    /// How the moments are computed (the same integers either way).
    pub method: IiMethod,
}

impl Default for IiRule {
    fn default() -> Self {
        IiRule {
            k: SCALED_K,
            alpha: DGTAL_ALPHA,
            radius: None,
            centering: BallCentering::default(),
            method: IiMethod::default(),
        }
    }
}

impl IiRule {
    /// The ball radius on `surface` (length units): `radius` when given (finite, > 0), else
    /// `k·ℓ·(h/ℓ)^α` with `h` the largest spacing and ℓ the surface's length scale — by
    /// default `ℓ·(h/ℓ)^0.33`, DGtal's `3·h^0.33` made dimensionless for objects of size 5–10
    /// ([`SCALED_K`]). Errors: [`Error::InvalidArgument`] for a bad radius, `k` or `α`.
    pub fn radius_on(&self, surface: &DigitalSurface) -> Result<f64> {
        self.radius_at(surface.h(), surface.length_scale())
    }

    /// The ball radius at grid step `h` for an object of length scale `length_scale` (both
    /// length units, > 0): [`radius_on`](Self::radius_on) without a surface.
    pub fn radius_at(&self, h: f64, length_scale: f64) -> Result<f64> {
        match self.radius {
            Some(r) if r.is_finite() && r > 0.0 => Ok(r),
            Some(r) => Err(Error::InvalidArgument(format!(
                "II radius must be finite and > 0, got {r}"
            ))),
            None => Ok(IntegralInvariant::scaled(self.k, self.alpha, h, length_scale)?.radius),
        }
    }

    /// The estimator at ball radius `radius` (length units).
    pub fn estimator(&self, radius: f64) -> IntegralInvariant {
        IntegralInvariant {
            radius,
            centering: self.centering,
            method: self.method,
        }
    }
}

/// The scales a prepared surface is processed at, each resolved once ([`Scales::resolve`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scales {
    /// The grid step `h`: the largest spacing (length units).
    pub h: f64,
    /// The object's length scale ℓ ([`DigitalSurface::length_scale`], length units).
    pub length_scale: f64,
    /// The heat kernel's time `t` (length²).
    pub t: f64,
    /// The integral-invariant ball radius (length units).
    pub ii_radius: f64,
}

impl Scales {
    /// The scales of `surface`, with each default's rule:
    /// - `t`: [`KernelTime::at`] — by default ([`KernelTime::Auto`]) `0.1·ℓ²·(h/ℓ)^{1/3}`, the
    ///   paper's `0.1·h^{1/3}` made dimensionless;
    /// - II radius: [`IiRule::radius_on`] — by default `ℓ·(h/ℓ)^0.33`.
    ///
    /// Errors: [`Error::InvalidArgument`] for a non-finite or non-positive `t`, radius, `k`, or an
    /// `α` outside `[0, 1]`. `O(n)` for the length scale.
    pub fn resolve(surface: &DigitalSurface, ii: &IiRule, t: KernelTime) -> Result<Scales> {
        let h = surface.h();
        let length_scale = surface.length_scale();
        let t = t.at(h, length_scale)?;
        let ii_radius = ii.radius_at(h, length_scale)?;
        Ok(Scales {
            h,
            length_scale,
            t,
            ii_radius,
        })
    }
}

/// The whole pipeline: input → volume → digital surface → normals → measures → operator.
/// Fields are public; [`Recipe::new`] gives the defaults.
pub struct Recipe {
    /// Where the voxels come from.
    pub input: Input,
    /// Surfel adjacency where two inside voxels share only an edge.
    pub adjacency: Adjacency,
    /// Where surfels sit.
    pub positions: Positions,
    /// How a digitized shape's voxels are stored; other inputs are converted to bricks under
    /// [`Storage::Sparse`].
    pub storage: Storage,
    /// Where normals and measures come from.
    pub normals: NormalSource,
    /// The integral-invariant ball.
    pub ii: IiRule,
    /// Operator parameters (kernel time rule, kernel sums, cotan areas, polygonal λ).
    pub operator: OperatorOptions,
}

impl Recipe {
    /// The recipe of `input` with every default: interior adjacency, automatic positions and
    /// storage, II normals with [`IiRule::default`], [`OperatorOptions::default`].
    pub fn new(input: Input) -> Recipe {
        Recipe {
            input,
            adjacency: Adjacency::default(),
            positions: Positions::default(),
            storage: Storage::default(),
            normals: NormalSource::default(),
            ii: IiRule::default(),
            operator: OperatorOptions::default(),
        }
    }

    /// Runs the recipe up to the digital surface, its surfels placed for the operators `kinds`
    /// (see [`Positions::Auto`]; empty: no operator), and resolves the scales.
    ///
    /// Errors: the input's own (an unreadable mesh, an empty selection, a box beyond the voxel
    /// limit: [`Error::TooLarge`]); [`Error::InvalidArgument`] for interpolated positions
    /// without a threshold-selected image, for normals the input cannot give (exact without a
    /// shape, gradient without a grey image), or bad scales; [`Error::Cancelled`] from the
    /// context. Cost: the digitization or selection (`O(voxels)`) and the extraction.
    pub fn prepare(self, kinds: &[OperatorKind]) -> Result<Prepared> {
        let Recipe {
            input,
            adjacency,
            positions,
            storage,
            normals,
            ii,
            operator,
        } = self;
        // Refused before any work: choices the input cannot serve.
        let has_grey = matches!(
            &input,
            Input::Image {
                selection: Selection::Threshold { .. },
                ..
            }
        );
        let has_shape = matches!(&input, Input::Shape { .. });
        if positions == Positions::Interpolated && !has_grey {
            return Err(needs_grey("interpolated positions"));
        }
        if normals == NormalSource::Exact && !has_shape {
            return Err(needs_shape());
        }
        if normals == NormalSource::Gradient && !has_grey {
            return Err(needs_grey("gradient normals"));
        }
        let heat_only = !kinds.is_empty()
            && kinds
                .iter()
                .all(|k| matches!(k, OperatorKind::Heat | OperatorKind::HeatExtrapolated));
        let mode = match positions {
            Positions::Interpolated => PositionMode::Interpolated,
            Positions::Auto if has_grey && heat_only => PositionMode::Interpolated,
            Positions::Auto | Positions::Centroid => PositionMode::Centroid,
        };
        let (voxels, source) = stage("volume", 0.0, 0.4, || load(input, storage))?;
        let surface = stage("surface", 0.4, 1.0, || {
            let surface = DigitalSurface::extract(voxels, adjacency)?;
            match &source.grey {
                Some((image, selection)) if mode == PositionMode::Interpolated => {
                    subvoxel::place(surface, image, selection, mode)
                }
                _ => Ok(surface),
            }
        })?;
        let scales = Scales::resolve(&surface, &ii, operator.t)?;
        Ok(Prepared {
            surface,
            shape: source.shape,
            mesh: source.mesh,
            selection: source.selection,
            grey: source.grey,
            scales,
            normal_source: normals,
            ii,
            operator: OperatorOptions {
                t: KernelTime::Value(scales.t),
                ..operator
            },
        })
    }
}

/// The refusal of `what` on an input without a threshold-selected grey image.
fn needs_grey(what: &str) -> Error {
    Error::InvalidArgument(format!("{what} need a grey image selected by a threshold"))
}

/// The refusal of exact normals on an input without an implicit shape.
fn needs_shape() -> Error {
    Error::InvalidArgument("exact normals need an implicit shape".into())
}

/// What an input keeps besides its voxels.
struct Source {
    shape: Option<Box<dyn ImplicitShape>>,
    mesh: Option<TriangleMesh>,
    selection: Option<SelectionReport>,
    grey: Option<(Image, Selection)>,
}

/// The voxels of `input` stored as `storage` asks, and what the input keeps.
fn load(input: Input, storage: Storage) -> Result<(Voxels, Source)> {
    let stored = |volume: Volume| -> Result<Voxels> {
        Ok(match storage {
            Storage::Sparse => Voxels::from(SparseVolume::from_volume(&volume)?),
            Storage::Auto | Storage::Dense => Voxels::from(volume),
        })
    };
    let mut source = Source {
        shape: None,
        mesh: None,
        selection: None,
        grey: None,
    };
    let voxels = match input {
        Input::Shape { shape, grid } => {
            let sparse = match storage {
                Storage::Auto => {
                    LatticeBox::of_shape(shape.as_ref(), &grid)?.voxel_count()?
                        > SPARSE_SHAPE_VOXELS
                }
                Storage::Dense => false,
                Storage::Sparse => true,
            };
            let how = Digitization {
                bricks: sparse,
                ..Digitization::on(grid)
            };
            let voxels = digitize(shape.as_ref(), &how)?;
            source.shape = Some(shape);
            voxels
        }
        Input::Mesh { mesh, grid } => {
            let voxels = stored(Volume::from_mesh(&mesh, grid)?)?;
            source.mesh = Some(mesh);
            voxels
        }
        Input::Image {
            image,
            selection,
            spacing,
        } => {
            let (mut volume, report) = image.to_volume(&selection)?;
            if let Some(spacing) = spacing {
                volume.set_grid(Grid {
                    spacing,
                    ..*volume.grid()
                })?;
            }
            source.selection = Some(report);
            // Only a threshold has an iso-level to interpolate and grey levels to differentiate.
            if let Selection::Threshold { .. } = selection {
                source.grey = Some((image, selection));
            }
            stored(volume)?
        }
        Input::Voxels(voxels) => match (storage, &voxels) {
            (Storage::Sparse, Voxels::Dense(_)) => Voxels::from(voxels.into_sparse()?),
            _ => voxels,
        },
    };
    Ok((voxels, source))
}

/// A recipe run up to the digital surface, with its scales resolved; makes normals, measures
/// and operators at those scales.
pub struct Prepared {
    /// The digital surface (surfels placed as the recipe asked).
    pub surface: DigitalSurface,
    /// The implicit shape of an [`Input::Shape`].
    pub shape: Option<Box<dyn ImplicitShape>>,
    /// The caller's mesh of an [`Input::Mesh`].
    pub mesh: Option<TriangleMesh>,
    /// What the selection of an [`Input::Image`] kept.
    pub selection: Option<SelectionReport>,
    grey: Option<(Image, Selection)>,
    /// The scales, resolved once.
    pub scales: Scales,
    normal_source: NormalSource,
    ii: IiRule,
    operator: OperatorOptions,
}

/// Normals and the measures μ made from them: what the heat operators (μ) and `polygonal`
/// (corrected normals) are built from.
pub struct Estimates {
    /// Unit normals, one per surfel.
    pub normals: NormalField,
    /// Surfel measures μ (area units).
    pub measures: SurfelMeasures,
}

impl Prepared {
    /// The grey image a threshold selected (`None` for masks, label maps, shapes and meshes).
    pub fn grey_image(&self) -> Option<&Image> {
        self.grey.as_ref().map(|(image, _)| image)
    }

    /// Where the surfels sit.
    pub fn position_mode(&self) -> PositionMode {
        match self.surface.crossings() {
            Some(_) => PositionMode::Interpolated,
            None => PositionMode::Centroid,
        }
    }

    /// The recipe's normal source.
    pub fn normal_source(&self) -> NormalSource {
        self.normal_source
    }

    /// The integral-invariant estimator at the resolved radius.
    pub fn integral_invariant(&self) -> IntegralInvariant {
        self.ii.estimator(self.scales.ii_radius)
    }

    /// The operator options with the kernel time resolved (`t` = [`Scales::t`]).
    pub fn operator_options(&self) -> OperatorOptions {
        self.operator
    }

    /// Surfel normals from the recipe's source.
    pub fn normals(&self) -> Result<NormalField> {
        self.normals_from(self.normal_source)
    }

    /// Surfel normals from `source` (`exact` needs the shape, `gradient` the grey image).
    /// Cost: II `O(n·(r/h)²)` or an FFT over the box; the others `O(n)`.
    pub fn normals_from(&self, source: NormalSource) -> Result<NormalField> {
        let surface = &self.surface;
        stage("normals", 0.0, 1.0, || match source {
            NormalSource::Trivial => Ok(NormalField::trivial(surface)),
            NormalSource::Exact => Ok(NormalField::exact(
                surface,
                self.shape.as_deref().ok_or_else(needs_shape)?,
            )),
            NormalSource::Ii => {
                NormalField::integral_invariant(surface, &self.integral_invariant())
            }
            NormalSource::Gradient => subvoxel::gradient_normals(
                surface,
                self.grey_image()
                    .ok_or_else(|| needs_grey("gradient normals"))?,
            ),
        })
    }

    /// Normals from the recipe's source and their measures μ.
    pub fn estimates(&self) -> Result<Estimates> {
        let normals = self.normals()?;
        let measures = SurfelMeasures::new(&self.surface, &normals)?;
        Ok(Estimates { normals, measures })
    }

    /// The operator inputs: this surface, the optional dual mesh and estimates, the shape.
    pub fn inputs<'a>(
        &'a self,
        mesh: Option<&'a DualMesh>,
        estimates: Option<&'a Estimates>,
    ) -> OperatorInputs<'a> {
        OperatorInputs {
            surface: &self.surface,
            mesh,
            measures: estimates.map(|e| &e.measures),
            shape: self.shape.as_deref(),
            normals: estimates.map(|e| &e.normals),
        }
    }

    /// The operator `kind` at the resolved scales (sign `Δ = div ∇`, `L·1 = 0`). `estimates`
    /// and `mesh` are computed when the kind needs them and they are `None`.
    pub fn operator(
        &self,
        kind: OperatorKind,
        mesh: Option<&DualMesh>,
        estimates: Option<&Estimates>,
    ) -> Result<Box<dyn LaplaceOperator>> {
        let owned;
        let estimates = match estimates {
            None if kind.needs_measures() || kind.needs_normals() => {
                owned = self.estimates()?;
                Some(&owned)
            }
            e => e,
        };
        stage("operator", 0.0, 1.0, || {
            build_operator(kind, &self.inputs(mesh, estimates), &self.operator)
        })
    }
}
