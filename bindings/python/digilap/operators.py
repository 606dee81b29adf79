"""Operators, eigenpairs and the transfer of per-surfel values to other points."""

from __future__ import annotations

from typing import Any, Optional, Sequence, Tuple, Union

from numpy.typing import ArrayLike, NDArray

from ._native import *  # noqa: F401,F403 (the binding's internals)
from .geometry import Measures, Mesh, Normals, Shape, Surface


def _operator_kinds():
    """The library's operator kinds, ``{name: C value}``, asked from the library itself
    (``digilap_operator_kind_info`` for 0, 1, … until it refuses a value)."""
    info = _lib.digilap_operator_kind_info
    info.restype = _c.c_int
    info.argtypes = [_c.c_int, _P, _P, _P, _c.POINTER(_c.c_char_p)]
    kinds, name = {}, _c.c_char_p()
    while info(len(kinds), None, None, None, _c.byref(name)) == 0:
        kinds[name.value.decode()] = len(kinds)
    return kinds


# The operator kinds come from the library: a new kind needs no change here.
_KINDS = _operator_kinds()
# These tables mirror include/digilap.h; crates/digilap-capi/tests/abi.rs fails when they differ.
_TIMES = {"paper": 0, "dgtal": 1, "value": 2, "auto": 3}
_EVALUATIONS = {"fast": 0, "truncated": 1, "exact": 2}


def _operator_params(kind, t, evaluation, tolerance, mixed_voronoi, polygonal_lambda=1.0):
    p = _OperatorParams()
    _check(_F["operator_params_default"](_c.byref(p), _c.sizeof(p)))
    p.kind = _KINDS[kind]
    if isinstance(t, str):
        if t not in ("auto", "paper", "dgtal"):
            raise ValueError(f"t must be 'auto', 'paper', 'dgtal' or a number, got {t!r}")
        p.time = _TIMES[t]
    else:
        p.time, p.time_value = _TIMES["value"], float(t)
    p.evaluation = _EVALUATIONS[evaluation]
    p.tolerance = float(tolerance)
    p.mixed_voronoi = int(bool(mixed_voronoi))
    p.polygonal_lambda = float(polygonal_lambda)
    return p


class Operator(_Handle):
    """A Laplace–Beltrami operator: ``kind`` in combi, cotan, mesh, mesh-projected, heat,
    heat-extrapolated, mean-value, intrinsic-delaunay, polygonal; ``t`` = ``"auto"`` (the
    default, ``0.1·ℓ²·(h/ℓ)^(1/3)`` with ``ℓ = surface.length_scale()``), ``"paper"``,
    ``"dgtal"`` or a value (length²). ``polygonal`` needs ``measures`` (it reads the normals
    they were made from) and acts on pointels: see ``points()``."""

    _kind = "operator"

    def __init__(self, surface: Surface, kind: str = "heat", t: Union[str, float] = "auto",
                 evaluation: str = "fast", tolerance: float = 1e-9, mesh: Optional[Mesh] = None,
                 measures: Optional[Measures] = None, shape: Optional[Shape] = None,
                 mixed_voronoi: bool = False, polygonal_lambda: float = 1.0) -> None:
        p = _operator_params(kind, t, evaluation, tolerance, mixed_voronoi, polygonal_lambda)
        h = lambda x: x.handle if x is not None else None  # noqa: E731
        super().__init__(_new(_F["operator_new"], surface.handle, h(mesh), h(measures),
                              h(shape), _c.byref(p)))
        self.kind = kind
        self._sized()

    @classmethod
    def from_mesh(cls, V: Any, F: Optional[ArrayLike] = None, kind: str = "cotan",
                  t: Union[str, float] = "auto", evaluation: str = "fast",
                  tolerance: float = 1e-9, mixed_voronoi: bool = False) -> "Operator":
        """An operator on the caller's own mesh ``V`` (``(n, 3)``), ``F`` (``(m, 3)``), or the
        trimesh / pyvista mesh ``V`` (``F`` None):
        ``cotan`` (oriented manifolds only; broken meshes go through ``Volume.from_mesh``),
        ``mesh``, ``heat``, ``heat-extrapolated``; vertex ``i`` is ``V[i]``."""
        v, f = _mesh_arrays(V, F)
        p = _operator_params(kind, t, evaluation, tolerance, mixed_voronoi)
        op = cls.__new__(cls)
        _Handle.__init__(op, _new(_F["operator_from_mesh"], _dptr(v), v.shape[0],
                                  f.ctypes.data_as(_U32), f.shape[0], _c.byref(p)))
        op.kind = kind
        op._sized()
        return op

    def _sized(self):
        n = _c.c_size_t()
        _check(_F["operator_size"](self.handle, _c.byref(n)))
        self.size = n.value

    @property
    def time(self) -> float:
        """The kernel time ``t`` (length²) of a heat or heat-extrapolated operator."""
        t = _c.c_double()
        _check(_F["operator_time"](self.handle, _c.byref(t)))
        return t.value

    def points(self) -> Optional[NDArray[_np.float64]]:
        """The ``(n, 3)`` positions of the degrees of freedom when they are not the surfels
        (``polygonal``: the pointels), else ``None`` (entry ``i`` is surfel ``i``)."""
        count = _c.c_size_t()
        _check(_F["operator_points"](self.handle, None, 0, _c.byref(count)))
        if count.value == 0:
            return None
        out = _np.empty((count.value, 3))
        _check(_F["operator_points"](self.handle, _dptr(out), out.size, _c.byref(count)))
        return out

    def weights(self) -> NDArray[_np.float64]:
        """The weights ``w`` (area units: measures, vertex areas; 1 for ``combi``) for which
        ``diag(w)·L`` is symmetric, shape ``(n,)``."""
        out = _np.empty(self.size)
        _check(_F["operator_weights"](self.handle, _dptr(out), out.size))
        return out

    def apply(self, u: ArrayLike) -> NDArray[_np.float64]:
        """``L·u`` (``u``: ``n`` values; the result in units of ``u`` per length²; sign
        ``Δ = div ∇``, so ``L·1 = 0`` and ``L`` is negative semi-definite)."""
        a = _vector(u, self.size, "u")
        out = _np.empty(self.size)
        _check(_F["operator_apply"](self.handle, _dptr(a), a.size, _dptr(out), out.size))
        return out

    def apply_block(self, u: ArrayLike) -> NDArray[_np.float64]:
        """``L·u`` for each row of the ``(count, n)`` array ``u``, in one block application
        (the kernel operators' lattice passes share their work across the rows); the same
        values as ``apply`` row by row."""
        a = _np.ascontiguousarray(u, dtype=_np.float64)
        if a.ndim != 2 or a.shape[1] != self.size:
            raise DigilapError(9, f"u has shape {a.shape}, (count, {self.size}) required")
        out = _np.empty_like(a)
        _check(_F["operator_apply_block"](self.handle, a.shape[0], _dptr(a), a.size, _dptr(out),
                                          out.size))
        return out

    def csr(self, drop_tolerance: float = 0.0) -> Tuple[NDArray[_np.uintp], NDArray[_np.uint32], NDArray[_np.float64]]:
        """``(row_ptr, cols, vals)``; ``scipy.sparse.csr_matrix((vals, cols, row_ptr))``."""
        nnz = _c.c_size_t()
        _check(_F["operator_csr"](self.handle, drop_tolerance, _c.byref(nnz), None, 0, None,
                                  None, 0))
        row_ptr = _np.empty(self.size + 1, dtype=_np.uintp)
        cols = _np.empty(nnz.value, dtype=_np.uint32)
        vals = _np.empty(nnz.value)
        _check(_F["operator_csr"](self.handle, drop_tolerance, _c.byref(nnz),
                                  row_ptr.ctypes.data_as(_SZ), row_ptr.size,
                                  cols.ctypes.data_as(_U32), _dptr(vals), nnz.value))
        return row_ptr, cols, vals

    def diffusion_step(self, g0: ArrayLike, tau: float, tolerance: float = 1e-10,
                       max_iterations: int = 10000) -> Tuple[NDArray[_np.float64], int]:
        """One implicit step ``(I − τL) g = g0`` (``τ`` in length²): ``(g, cg_iterations)``."""
        a = _vector(g0, self.size, "g0")
        out = _np.empty(self.size)
        its = _c.c_size_t()
        _check(_F["diffusion_step"](self.handle, _dptr(a), a.size, float(tau), float(tolerance),
                                    max_iterations, _dptr(out), out.size, _c.byref(its)))
        return out, its.value

    def geodesic(self, normals: Normals, sources: Sequence[int],
                 tau: float = 0.0) -> NDArray[_np.float64]:
        """Heat-method distance (length units) from surfel ids ``sources`` (heat operators;
        ``tau`` ≤ 0: the operator's ``t``), shape ``(n,)``."""
        s = _np.ascontiguousarray(sources, dtype=_np.uint32).ravel()
        out = _np.empty(self.size)
        _check(_F["geodesic_distance"](self.handle, normals.handle, s.ctypes.data_as(_U32),
                                       s.size, float(tau), _dptr(out), out.size))
        return out


def transfer_to_points(surface: Surface, points: ArrayLike, values: ArrayLike,
                       measures: Optional[Measures] = None,
                       width: float = 0.0) -> NDArray[_np.float64]:
    """Per-surfel ``values`` (``(n,)`` or ``(n, k)``: ``k`` fields, e.g. eigenvectors) carried to
    ``points`` (``(p, 3)``, e.g. the input mesh's vertices): a normalized Gaussian of width
    ``width`` (≤ 0: ``h/√2``) over nearby surfels weighted by ``measures``, with one Richardson
    step against its smoothing; returns ``(p,)`` or ``(p, k)``."""
    pts = _np.ascontiguousarray(points, dtype=_np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise DigilapError(9, "points must be (p, 3)")
    vals = _np.asarray(values, dtype=_np.float64)
    single = vals.ndim == 1
    if vals.ndim not in (1, 2) or vals.shape[0] != surface.size:
        raise DigilapError(9, f"values must be ({surface.size},) or ({surface.size}, k), "
                              f"got {vals.shape}")
    fields = vals.reshape(surface.size, -1)
    k = fields.shape[1]
    flat = _np.ascontiguousarray(fields.T).ravel()  # field-major, as the C ABI takes them
    out = _np.empty(k * pts.shape[0])
    _check(_F["transfer_to_points"](surface.handle, measures.handle if measures else None,
                                    _dptr(pts), pts.shape[0], float(width), _dptr(flat), k,
                                    _dptr(out), out.size))
    result = out.reshape(k, pts.shape[0]).T
    return result[:, 0].copy() if single else result.copy()


def transfer_to_surface(surface: Surface, points: ArrayLike, values: ArrayLike,
                        width: float = 0.0) -> NDArray[_np.float64]:
    """``values`` given at ``points`` (``(p,)`` or ``(p, k)``; ``points`` ``(p, 3)``, e.g. a
    mesh's vertices) carried to the surfels: the same Gaussian average as
    ``transfer_to_points`` with the points in the surfels' place (width ≤ 0:
    ``max(h/√2, √2·rms nearest-point distance)``); returns ``(n,)`` or ``(n, k)``."""
    pts = _np.ascontiguousarray(points, dtype=_np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise DigilapError(9, "points must be (p, 3)")
    vals = _np.asarray(values, dtype=_np.float64)
    single = vals.ndim == 1
    if vals.ndim not in (1, 2) or vals.shape[0] != pts.shape[0]:
        raise DigilapError(9, f"values must be ({pts.shape[0]},) or ({pts.shape[0]}, k), "
                              f"got {vals.shape}")
    fields = vals.reshape(pts.shape[0], -1)
    k = fields.shape[1]
    flat = _np.ascontiguousarray(fields.T).ravel()
    out = _np.empty(k * surface.size)
    _check(_F["transfer_to_surface"](surface.handle, _dptr(pts), pts.shape[0], float(width),
                                     _dptr(flat), k, _dptr(out), out.size))
    result = out.reshape(k, surface.size).T
    return result[:, 0].copy() if single else result.copy()


class AccuracyWarning(UserWarning):
    """A result expected to be less accurate than asked (e.g. heat eigenvalues at a large t)."""


def heat_eigenvalue_bias(computed: float, t: float) -> float:
    """How much the heat operator at time ``t`` (length²) underestimates an eigenvalue it
    computed as ``computed`` (length⁻²), as a fraction of the true one: on a plane it maps λ to
    ``(1 − e^(−λt))/t``, so ``λ = −ln(1 − computed·t)/t`` and the error is ``1 − computed/λ``
    (about ``λt/2``); 1 when ``computed·t ≥ 1``, 0 for ``computed ≤ 0`` (the library's
    ``spectral::heat_eigenvalue_bias``)."""
    x = computed * t
    if not x > 0:
        return 0.0
    if x >= 1:
        return 1.0
    return 1.0 - x / -_np.log1p(-x)


def _warn_heat_bias(op: "Operator", values) -> None:
    if getattr(op, "kind", None) != "heat" or len(values) == 0:
        return
    t = op.time
    bias = heat_eigenvalue_bias(float(values[-1]), t)
    if bias > 0.01:
        import warnings
        warnings.warn(f"heat at t = {t:.4g}: λ{len(values) - 1} = {values[-1]:.6g} is expected "
                      f"{100 * bias:.1f} % too low (on a plane the heat operator gives "
                      "(1 − e^(−λt))/t); the polygonal operator is accurate for spectra, or "
                      "lower t", AccuracyWarning, stacklevel=3)


def eigenpairs(op: Operator, k: int, dense: bool = False, tolerance: float = 1e-10
               ) -> Tuple[NDArray[_np.float64], NDArray[_np.float64], float]:
    """First ``k`` pairs of ``(−M·L)x = λMx`` (``M = diag(w)``): ``(values (k,), vectors (n, k),
    residual_max)``; values ascending in length⁻², vectors M-orthonormal (``xᵀMx = 1``). A
    heat operator whose ``t`` is too large for the largest eigenvalue asked (expected error
    above 1 %, ``heat_eigenvalue_bias``) emits an ``AccuracyWarning``."""
    pairs = _new(_F["eigenpairs_compute"], op.handle, int(k), int(bool(dense)), float(tolerance))
    try:
        kk, n, res = _c.c_size_t(), _c.c_size_t(), _c.c_double()
        _check(_F["eigenpairs_info"](pairs, _c.byref(kk), _c.byref(n), _c.byref(res)))
        values = _np.empty(kk.value)
        _check(_F["eigenpairs_values"](pairs, _dptr(values), values.size))
        vectors = _np.empty((kk.value, n.value))
        for i in range(kk.value):
            _check(_F["eigenpairs_vector"](pairs, i, _dptr(vectors[i]), n.value))
        _warn_heat_bias(op, values)
        return values, vectors.T.copy(), res.value
    finally:
        _FREE["eigenpairs"](pairs)
