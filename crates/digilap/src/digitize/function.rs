//! A caller's function (and optional enclosure) as a solid: serialised callbacks for the
//! brick digitizer, one-thread evaluation for the dense one. The function is asked for many
//! points at once (a leaf box of up to `LEAF_VOXELS`, a row of the dense box), so that a
//! caller's vectorized function (numpy, a GPU) pays its call overhead once per batch.

use super::*;

/// A caller's implicit function: `f(x)` (inside where `≤ 0`) or an error that stops the work.
pub type PointFunction<'a> = dyn FnMut([f64; 3]) -> Result<f64> + Send + 'a;
/// A caller's vectorized implicit function: writes `f(points[i])` into `values[i]` (same
/// length) or returns an error that stops the work.
pub type PointsFunction<'a> = dyn FnMut(&[[f64; 3]], &mut [f64]) -> Result<()> + Send + 'a;
/// A caller's enclosure of its function over the box `[lo, hi]`.
pub type BoxEnclosure<'a> = dyn FnMut([f64; 3], [f64; 3]) -> Result<Interval> + Send + 'a;

/// The brick digitization of `f` (with the optional enclosure `bound`) on `grid` over
/// `domain`: see [`digitize_function`].
pub(super) fn bricks_of_function(
    f: &mut PointsFunction<'_>,
    bound: Option<&mut BoxEnclosure<'_>>,
    grid: &Grid,
    domain: LatticeBox,
) -> Result<SparseVolume> {
    let solid = Serialized {
        state: std::sync::Mutex::new(SerializedState {
            f,
            bound,
            error: None,
        }),
    };
    let volume = digitize_bricks(&solid, grid, domain);
    let error = solid
        .state
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .error;
    match error {
        Some(e) => Err(e),
        None => volume,
    }
}

pub(super) fn check_bounds(bounds: &Aabb) -> Result<()> {
    for a in 0..3 {
        if !(bounds.min[a].is_finite()
            && bounds.max[a].is_finite()
            && bounds.min[a] <= bounds.max[a])
        {
            return Err(Error::InvalidArgument(format!(
                "bounds must be finite with min ≤ max, got {:?}..{:?}",
                bounds.min, bounds.max
            )));
        }
    }
    Ok(())
}

/// A caller's callbacks behind one lock, with the first error they reported.
pub(super) struct Serialized<'s, 'f, 'b> {
    state: std::sync::Mutex<SerializedState<'s, 'f, 'b>>,
}

pub(super) struct SerializedState<'s, 'f, 'b> {
    f: &'s mut PointsFunction<'f>,
    bound: Option<&'s mut BoxEnclosure<'b>>,
    error: Option<Error>,
}

/// After an error everything is "certainly outside", which ends the recursion quickly.
const AFTER_ERROR: Interval = Interval { lo: 1.0, hi: 1.0 };

/// `f` at `xs` into `out`: its error, or one naming the first point where it is NaN.
fn evaluate(f: &mut PointsFunction<'_>, xs: &[[f64; 3]], out: &mut [f64]) -> Result<()> {
    f(xs, out)?;
    match out.iter().position(|v| v.is_nan()) {
        Some(i) => Err(Error::InvalidArgument(format!(
            "the implicit function is NaN at {:?}",
            xs[i]
        ))),
        None => Ok(()),
    }
}

impl SerializedState<'_, '_, '_> {
    /// `f` at `xs` into `out`; after an error (now or before) every value is "outside".
    fn evaluate(&mut self, xs: &[[f64; 3]], out: &mut [f64]) {
        if self.error.is_none() {
            if let Err(e) = evaluate(self.f, xs, out) {
                self.error = Some(e);
            }
        }
        if self.error.is_some() {
            out.fill(1.0);
        }
    }
}

impl Membership for Serialized<'_, '_, '_> {
    fn value(&self, x: [f64; 3]) -> f64 {
        let mut v = [f64::NAN];
        self.values(&[x], &mut v);
        v[0]
    }

    fn values(&self, xs: &[[f64; 3]], out: &mut [f64]) {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        s.evaluate(xs, out);
    }

    fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if s.error.is_some() {
            return AFTER_ERROR;
        }
        let Some(bound) = s.bound.as_mut() else {
            return Interval::ENTIRE;
        };
        match bound(lo, hi) {
            Ok(i) if i.lo <= i.hi => i,
            Ok(i) => {
                s.error = Some(Error::InvalidArgument(format!(
                    "the enclosure [{}, {}] over {lo:?}..{hi:?} is not an interval",
                    i.lo, i.hi
                )));
                AFTER_ERROR
            }
            Err(e) => {
                s.error = Some(e);
                AFTER_ERROR
            }
        }
    }
}

/// The dense digitization of `f` on `grid` over `domain`, from the calling thread, one call
/// per row of x in storage order: see [`digitize_function`].
pub(super) fn dense_of_function(
    f: &mut PointsFunction<'_>,
    grid: &Grid,
    domain: LatticeBox,
) -> Result<Volume> {
    let mut vol = domain_volume(grid, domain)?;
    let [nx, ny, nz] = vol.dims();
    let mut points = vec![[0.0; 3]; nx];
    let mut values = vec![f64::NAN; nx];
    for k in 0..nz {
        for j in 0..ny {
            for (i, x) in points.iter_mut().enumerate() {
                *x = grid_point(
                    grid,
                    [
                        domain.min[0] + i as i64,
                        domain.min[1] + j as i64,
                        domain.min[2] + k as i64,
                    ],
                );
            }
            evaluate(f, &points, &mut values)?;
            for (i, v) in values.iter().enumerate() {
                if *v <= 0.0 {
                    vol.set_local(i, j, k, true)?;
                }
            }
        }
    }
    Ok(vol)
}
