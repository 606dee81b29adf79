//! Diffusion and geodesic distance over an operator.

use super::context::{digilap_context, guard_in, run};
use super::input_exact;
use super::normals::digilap_normals;
use super::operator::digilap_operator;
use super::{digilap_status, finite, handle, input_slice, output_slice, write_out, FfiError};
use digilap::diffusion::implicit_step;
use digilap::geodesic::GeodesicOptions;
use digilap::operators::LaplaceOperator;

/// One implicit diffusion step `(I − τL) g = g0` by CG on `(M − τML)` to relative residual
/// `tolerance`; `g[n]` receives the result, `*iterations` the CG iterations (may be NULL).
/// A wrong `g0_len` is `DIGILAP_WRONG_LENGTH`; CG without convergence in `max_iterations` is
/// `DIGILAP_NOT_CONVERGED`. On failure `g` and `*iterations` are untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_WRONG_LENGTH` (an input array is not of the stated length);
/// `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length);
/// `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory budget);
/// `DIGILAP_NOT_CONVERGED` (the iterative solver ran out of iterations); `DIGILAP_CANCELLED`
/// (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_diffusion_step(
    ctx: *mut digilap_context,
    op: *const digilap_operator,
    g0: *const f64,
    g0_len: usize,
    tau: f64,
    tolerance: f64,
    max_iterations: usize,
    g: *mut f64,
    g_len: usize,
    iterations: *mut usize,
) -> digilap_status {
    guard_in(ctx, || {
        let o = &handle(op, "op")?.inner;
        let n = o.len();
        let g0 = input_exact(g0, g0_len, n, "g0", "")?;
        if g0.iter().any(|v| !v.is_finite()) {
            return Err(FfiError::invalid("g0 must be finite"));
        }
        let out = output_slice(g, g_len, n, "g")?;
        let (result, report) = run(ctx, "diffusion", || {
            implicit_step(o.as_ref(), g0, tau, tolerance, max_iterations)
        })?;
        out.copy_from_slice(&result);
        if !iterations.is_null() {
            write_out(iterations, report.iterations, "iterations")?;
        }
        Ok(())
    })
}

/// Geodesic distance from the surfels `sources[count]` by the heat method; `normals` for the
/// tangent projections; `tau ≤ 0` picks `t`. `op` must be a heat operator
/// (`DIGILAP_OP_HEAT`) or a heat-extrapolated one: the latter runs the heat method at `t` and
/// `t/2` and extrapolates, `2·d_{t/2} − d_t`, which removes the kernels' O(t) bias (unit sphere:
/// ≤ 0.44 % per distance quarter at h = 0.05 against 2.1–4.5 % for the heat operator), at twice
/// the cost; near a source (within 2–4√t) it blends into `d_{t/2}`. Other kinds:
/// `DIGILAP_INVALID_ARGUMENT`. Non-convergence of the Poisson solve: `DIGILAP_NOT_CONVERGED`.
/// Far from the sources the heat flow is repeated at `4τ, 16τ, …` until every point's heat is
/// resolved (each point takes the shortest flow's direction that resolves it), so the distance
/// stays accurate at any range (t = 3 voxel²: 0.3 % per distance quarter on a sphere of radius
/// 40 voxels, 0.1 % at 80, 0.04 % at 160; 267 s for its 482 286 surfels on 2 cores). The value
/// at a source is the kernel-smoothed cone's `1.2942·√t`, not 0 (it removes an `O(√t)` offset
/// from every other point, which are unbiased as they are: subtract it from the sources'
/// own values only, if a zero there matters).
/// On failure `distance` is untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length);
/// `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory budget);
/// `DIGILAP_NOT_CONVERGED` (the iterative solver ran out of iterations); `DIGILAP_CANCELLED`
/// (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_geodesic_distance(
    ctx: *mut digilap_context,
    op: *const digilap_operator,
    normals: *const digilap_normals,
    sources: *const u32,
    count: usize,
    tau: f64,
    distance: *mut f64,
    len: usize,
) -> digilap_status {
    guard_in(ctx, || {
        let o = handle(op, "op")?;
        let kernel = o.inner.heat_kernel().ok_or_else(|| {
            FfiError::invalid(
                "the heat method needs a heat operator (DIGILAP_OP_HEAT or DIGILAP_OP_HEAT_EXTRAPOLATED)",
            )
        })?;
        let normals = &handle(normals, "normals")?.inner;
        let sources: Vec<usize> = input_slice(sources, count, "sources")?
            .iter()
            .map(|&s| s as usize)
            .collect();
        let out = output_slice(distance, len, kernel.len(), "distance")?;
        let options = GeodesicOptions {
            tau: (finite(tau, "tau")? > 0.0).then_some(tau),
            ..GeodesicOptions::default()
        };
        let result = run(ctx, "geodesic", || {
            digilap::geodesic::distance(o.inner.as_ref(), normals.as_slice(), &sources, &options)
        })?;
        out.copy_from_slice(&result.distance);
        Ok(())
    })
}
