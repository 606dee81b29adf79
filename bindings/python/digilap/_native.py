"""The binding's internals: the library loaded, every C signature declared once, errors,
handles and the array helpers the public modules share (``from ._native import *``)."""

import contextvars as _contextvars
import ctypes as _c
import os as _os
import signal as _signal
import threading as _threading
from pathlib import Path as _Path

import numpy as _np

_STATUS = {
    0: "OK", 1: "INVALID_ARGUMENT", 2: "NULL_POINTER", 3: "BUFFER_TOO_SMALL", 4: "PARSE_ERROR",
    5: "IO_ERROR", 6: "TOO_LARGE", 7: "OUT_OF_MEMORY", 8: "CALLBACK_FAILED", 9: "WRONG_LENGTH",
    10: "NOT_CONVERGED", 11: "CANCELLED", 99: "PANIC",
}


class DigilapError(Exception):
    """A failed C call: ``status`` (int), ``name`` (e.g. ``"INVALID_ARGUMENT"``), message."""

    def __init__(self, status: int, message: str) -> None:
        self.status = status
        self.name = _STATUS.get(status, str(status))
        super().__init__(f"{self.name}: {message}")


def _package_version():
    """The package's version: the installed distribution's (Cargo.toml's, through maturin),
    else, in a source tree, the workspace's in Cargo.toml; None if neither is found."""
    try:
        from importlib.metadata import PackageNotFoundError, version as _v
    except ImportError:  # pragma: no cover (Python < 3.8)
        return None
    try:
        return _v("digilap")
    except PackageNotFoundError:
        pass
    # A source tree: the workspace's version.
    cargo = _Path(__file__).resolve().parents[3] / "Cargo.toml"
    if cargo.exists():
        import re
        m = re.search(r'\[workspace\.package\][^\[]*?\nversion = "([^"]+)"', cargo.read_text())
        if m:
            return m.group(1)
    return None


__version__ = _package_version()


def _soname(version):
    """The SONAME of the C library of ``version``: ``libdigilap.so.0.<minor>`` while 0.x,
    ``libdigilap.so.<major>`` from 1.0 (crates/digilap-capi/build.rs has the same rule)."""
    major, minor = version.split(".")[:2]
    return f"libdigilap.so.0.{minor}" if major == "0" else f"libdigilap.so.{major}"


def _candidates():
    """Where the library is looked for, in order: ``$DIGILAP_LIBRARY``; the copy inside the
    package (``pip install .``); ``target/release`` of a source tree; the system loader."""
    env = _os.environ.get("DIGILAP_LIBRARY")
    if env:
        return [env]
    here = _Path(__file__).resolve().parent
    found = [str(here / "_lib" / "lib_lib.so"), str(here.parents[2] / "target" / "release" / "libdigilap.so")]
    if __version__ is not None:
        found.append(_soname(__version__))
    return found


def _load():
    """The C library, checked: its ABI (major.minor while 0.x, major from 1.0) must be the
    package's. Raises ImportError naming every path tried."""
    tried = []
    for c in _candidates():
        is_path = _os.sep in c
        if is_path and not _Path(c).exists():
            tried.append(f"{c} (no such file)")
            continue
        try:
            lib = _c.CDLL(c)
        except OSError as e:
            tried.append(f"{c} ({e})")
            continue
        lib.digilap_version.restype = _c.c_char_p
        found = lib.digilap_version().decode()
        if __version__ is not None and _soname(found) != _soname(__version__):
            raise ImportError(
                f"digilap: the C library {c} is version {found}, whose ABI differs from this "
                f"package's ({__version__}); reinstall the package (pip install .) or point "
                "DIGILAP_LIBRARY at a matching libdigilap.so")
        return lib, c
    raise ImportError(
        "digilap: the C library was not found; tried " + "; ".join(tried) +
        ". Install the package with `pip install .` from the repository (it builds and bundles "
        "the library), or set DIGILAP_LIBRARY to a libdigilap.so")


_lib, library_path = _load()
_P = _c.c_void_p
_D = _c.POINTER(_c.c_double)
_U32 = _c.POINTER(_c.c_uint32)
_SZ = _c.POINTER(_c.c_size_t)


class _OperatorParams(_c.Structure):
    # The header's layout (crates/digilap-capi/tests/abi.rs compares them); struct_size is set by the _default call.
    _fields_ = [("struct_size", _c.c_size_t), ("time_value", _c.c_double),
                ("tolerance", _c.c_double), ("kind", _c.c_int), ("time", _c.c_int),
                ("evaluation", _c.c_int), ("mixed_voronoi", _c.c_int),
                ("polygonal_lambda", _c.c_double)]


class _ShapeDnaOptions(_c.Structure):
    _fields_ = [("struct_size", _c.c_size_t), ("k", _c.c_size_t), ("tolerance", _c.c_double),
                ("operator_kind", _c.c_int), ("components", _c.c_int),
                ("eigenvectors", _c.c_int), ("mass", _c.c_int)]


class _Selection(_c.Structure):
    _fields_ = [("struct_size", _c.c_size_t), ("lo", _c.c_double), ("hi", _c.c_double),
                ("labels", _c.POINTER(_c.c_int64)), ("label_count", _c.c_size_t),
                ("kind", _c.c_int), ("lo_closed", _c.c_int), ("hi_closed", _c.c_int),
                ("reserved", _c.c_int)]


def _sig(name, *args):
    f = getattr(_lib, name)
    f.argtypes = list(args)
    f.restype = _c.c_int
    return f


# The context of the calls in a ``with Context(...):`` block (None: the thread's default).
_CURRENT = _contextvars.ContextVar("digilap_context", default=None)
# Each thread's default context (made on its first call outside any ``with Context``): all
# cores, and a progress callback that does nothing but give the interpreter the hand about every
# 40 ms, so that Ctrl-C (KeyboardInterrupt, raised in the main thread's callback) cancels a
# long call; the C library releases the GIL in between (ctypes drops it around every call).
_DEFAULT = _threading.local()


def _default_context():
    ctx = getattr(_DEFAULT, "context", None)
    if ctx is None:
        from .context import Context
        ctx = _DEFAULT.context = Context(progress=_keep_going)
    return ctx


def _keep_going(_fraction, _stage):
    return True


# Set by the SIGINT handler a call installs in the main thread: the progress callbacks then
# cancel the call, which raises KeyboardInterrupt once the library has returned. (The Python
# handler runs at the next callback's entry, before any ``try`` of ours could catch what it
# raises, and ctypes drops exceptions that leave a callback: so it only sets this flag.)
_INTERRUPTED = _threading.Event()


def _on_sigint(_signum, _frame):
    _INTERRUPTED.set()


class _Callbacks:
    """The owner of C callbacks (a context's progress, a caller's function): each runs through
    ``_guard``, which returns 1 (stop) once Ctrl-C was pressed during the call or when the
    callback raises, keeping the first exception for the call to re-raise (``_reraise``):
    ctypes would drop an exception that leaves a callback."""

    _raised = None

    def _guard(self, body, *args):
        if _INTERRUPTED.is_set():
            return 1
        try:
            return body(*args)
        except BaseException as e:  # noqa: B036 — KeyboardInterrupt must stop it too
            if self._raised is None:
                self._raised = e
            return 1

    def _reraise(self):
        if self._raised is not None:
            raised, self._raised = self._raised, None
            raise raised


def _sig_ctx(name, *args):
    """A function whose C signature starts with a ``digilap_context *``: the current context
    (else the thread's default one) is passed first; Ctrl-C during the call cancels it and
    raises KeyboardInterrupt (in the main thread, unless the program installed its own SIGINT
    handler); an exception the context's progress callback raised is re-raised here."""
    f = _sig(name, _P, *args)

    def call(*a):
        ctx = _CURRENT.get() or _default_context()
        previous = None
        if (_threading.current_thread() is _threading.main_thread()
                and _signal.getsignal(_signal.SIGINT) is _signal.default_int_handler):
            _INTERRUPTED.clear()
            previous = _signal.signal(_signal.SIGINT, _on_sigint)
        try:
            status = f(ctx.handle, *a)
        finally:
            if previous is not None:
                _signal.signal(_signal.SIGINT, previous)
        if previous is not None and _INTERRUPTED.is_set():
            _INTERRUPTED.clear()
            ctx._raised = None
            raise KeyboardInterrupt
        ctx._reraise()
        return status

    return call


_PROGRESS = _c.CFUNCTYPE(_c.c_int, _c.c_void_p, _c.c_double, _c.c_char_p)


# A caller's vectorized function and its enclosure (include/digilap.h: digilap_points_fn,
# digilap_interval_fn).
_POINTS_FN = _c.CFUNCTYPE(_c.c_int, _c.c_void_p, _D, _c.c_size_t, _D)
_INTERVAL_FN = _c.CFUNCTYPE(_c.c_int, _c.c_void_p, _D, _D, _D)


class _ContextOptions(_c.Structure):
    _fields_ = [("struct_size", _c.c_size_t), ("threads", _c.c_size_t),
                ("memory_budget", _c.c_uint64), ("progress", _PROGRESS),
                ("progress_user", _c.c_void_p)]


_lib.digilap_last_error.restype = _c.c_char_p
_lib.digilap_version.restype = _c.c_char_p
_F = {
    "shape_from_spec": _sig("digilap_shape_from_spec", _c.c_char_p, _c.POINTER(_P)),
    "volume_from_shape": _sig_ctx("digilap_volume_from_shape", _P, _c.c_double, _c.POINTER(_P)),
    "volume_from_mask": _sig("digilap_volume_from_mask", _c.POINTER(_c.c_uint8), _c.c_size_t,
                             _c.c_size_t, _c.c_size_t, _c.c_size_t, _c.c_double, _c.POINTER(_P)),
    "volume_from_mask_on_grid": _sig("digilap_volume_from_mask_on_grid",
                                     _c.POINTER(_c.c_uint8), _c.c_size_t, _SZ, _D, _D, _D,
                                     _c.POINTER(_P)),
    "volume_grid": _sig("digilap_volume_grid", _P, _D, _D, _D),
    "volume_read_vol": _sig_ctx("digilap_volume_read_vol", _c.c_char_p, _c.POINTER(_P)),
    "volume_info": _sig("digilap_volume_info", _P, _SZ, _SZ),
    "volume_mask": _sig("digilap_volume_mask", _P, _c.POINTER(_c.c_uint8), _c.c_size_t),
    "volume_from_mesh": _sig_ctx("digilap_volume_from_mesh", _D, _c.c_size_t, _U32, _c.c_size_t,
                                 _c.c_size_t, _c.c_double, _c.POINTER(_P)),
    "operator_from_mesh": _sig_ctx("digilap_operator_from_mesh", _D, _c.c_size_t, _U32,
                                   _c.c_size_t, _c.POINTER(_OperatorParams), _c.POINTER(_P)),
    "transfer_to_surface": _sig_ctx("digilap_transfer_to_surface", _P, _D, _c.c_size_t,
                                    _c.c_double, _D, _c.c_size_t, _D, _c.c_size_t),
    "surface_nearest": _sig_ctx("digilap_surface_nearest", _P, _D, _c.c_size_t, _U32,
                                _c.c_size_t),
    "transfer_to_points": _sig_ctx("digilap_transfer_to_points", _P, _P, _D, _c.c_size_t,
                                   _c.c_double, _D, _c.c_size_t, _D, _c.c_size_t),
    "image_read": _sig_ctx("digilap_image_read", _c.c_char_p, _c.c_int, _c.POINTER(_P)),
    "image_from_buffer": _sig("digilap_image_from_buffer", _c.c_int, _c.c_void_p, _c.c_size_t,
                              _SZ, _D, _D, _D, _c.POINTER(_P)),
    "image_info": _sig("digilap_image_info", _P, _SZ, _c.POINTER(_c.c_int), _D, _D, _D),
    "image_range": _sig("digilap_image_range", _P, _D, _D, _SZ),
    "selection_default": _sig("digilap_selection_default", _c.POINTER(_Selection),
                              _c.c_size_t),
    "volume_from_image": _sig_ctx("digilap_volume_from_image", _P, _c.POINTER(_Selection),
                              _c.POINTER(_P), _SZ),
    "surface_extract": _sig_ctx("digilap_surface_extract", _P, _c.c_int, _c.POINTER(_P)),
    "surface_from_shape": _sig_ctx("digilap_surface_from_shape", _P, _c.c_double, _c.c_int,
                                   _c.POINTER(_P)),
    "surface_at_crossings": _sig_ctx("digilap_surface_at_crossings", _P, _P, _c.POINTER(_Selection),
                                 _c.POINTER(_P)),
    "normals_from_image_gradient": _sig_ctx("digilap_normals_from_image_gradient", _P, _P,
                                        _c.POINTER(_P)),
    "surface_from_points_function": _sig_ctx("digilap_surface_from_points_function", _POINTS_FN,
                                             _INTERVAL_FN, _P, _D, _D, _c.c_double, _c.c_int,
                                             _c.POINTER(_P)),
    "volume_from_points_function": _sig_ctx("digilap_volume_from_points_function", _POINTS_FN,
                                            _P, _D, _D, _c.c_double, _c.POINTER(_P)),
    "surface_voxels": _sig("digilap_surface_voxels", _P, _c.POINTER(_c.c_int64),
                           _c.POINTER(_c.c_int64), _c.c_size_t),
    "surface_size": _sig("digilap_surface_size", _P, _SZ),
    "surface_length_scale": _sig("digilap_surface_length_scale", _P, _D),
    "surface_centroids": _sig("digilap_surface_centroids", _P, _D, _c.c_size_t),
    "surface_trivial_normals": _sig("digilap_surface_trivial_normals", _P, _D, _c.c_size_t),
    "surface_pointel_values_at_surfels": _sig("digilap_surface_pointel_values_at_surfels", _P, _D,
                                              _c.c_size_t, _c.c_size_t, _D, _c.c_size_t),
    "surface_adjacency": _sig("digilap_surface_adjacency", _P, _U32, _c.c_size_t),
    "mesh_from_surface": _sig_ctx("digilap_mesh_from_surface", _P, _c.POINTER(_P)),
    "mesh_size": _sig("digilap_mesh_size", _P, _SZ, _SZ),
    "mesh_vertices": _sig("digilap_mesh_vertices", _P, _D, _c.c_size_t),
    "mesh_triangles": _sig("digilap_mesh_triangles", _P, _U32, _c.c_size_t),
    "normals_estimate": _sig_ctx("digilap_normals_estimate", _P, _c.c_int, _c.c_double, _P,
                             _c.POINTER(_P)),
    "normals_from_array": _sig("digilap_normals_from_array", _P, _D, _c.c_size_t,
                               _c.POINTER(_P)),
    "normals_copy": _sig("digilap_normals_copy", _P, _D, _c.c_size_t),
    "measures_new": _sig_ctx("digilap_measures_new", _P, _P, _c.POINTER(_P)),
    "measures_copy": _sig("digilap_measures_copy", _P, _D, _c.c_size_t),
    "operator_params_default": _sig("digilap_operator_params_default",
                                    _c.POINTER(_OperatorParams), _c.c_size_t),
    "operator_new": _sig_ctx("digilap_operator_new", _P, _P, _P, _P, _c.POINTER(_OperatorParams),
                         _c.POINTER(_P)),
    "operator_size": _sig("digilap_operator_size", _P, _SZ),
    "operator_weights": _sig("digilap_operator_weights", _P, _D, _c.c_size_t),
    "operator_points": _sig("digilap_operator_points", _P, _D, _c.c_size_t, _SZ),
    "operator_time": _sig("digilap_operator_time", _P, _D),
    "operator_apply": _sig_ctx("digilap_operator_apply", _P, _D, _c.c_size_t, _D, _c.c_size_t),
    "operator_apply_block": _sig_ctx("digilap_operator_apply_block", _P, _c.c_size_t, _D,
                                     _c.c_size_t, _D, _c.c_size_t),
    "operator_csr": _sig_ctx("digilap_operator_csr", _P, _c.c_double, _SZ, _SZ, _c.c_size_t, _U32,
                         _D, _c.c_size_t),
    "diffusion_step": _sig_ctx("digilap_diffusion_step", _P, _D, _c.c_size_t, _c.c_double,
                           _c.c_double, _c.c_size_t, _D, _c.c_size_t, _SZ),
    "geodesic_distance": _sig_ctx("digilap_geodesic_distance", _P, _P, _U32, _c.c_size_t,
                              _c.c_double, _D, _c.c_size_t),
    "eigenpairs_compute": _sig_ctx("digilap_eigenpairs_compute", _P, _c.c_size_t, _c.c_int,
                               _c.c_double, _c.POINTER(_P)),
    "context_options_default": _sig("digilap_context_options_default",
                                    _c.POINTER(_ContextOptions), _c.c_size_t),
    "context_new": _sig("digilap_context_new", _c.POINTER(_ContextOptions), _c.POINTER(_P)),
    "context_threads": _sig("digilap_context_threads", _P, _SZ),
    "eigenpairs_info": _sig("digilap_eigenpairs_info", _P, _SZ, _SZ, _D),
    "eigenpairs_values": _sig("digilap_eigenpairs_values", _P, _D, _c.c_size_t),
    "eigenpairs_vector": _sig("digilap_eigenpairs_vector", _P, _c.c_size_t, _D, _c.c_size_t),
    "heat_times_default": _sig("digilap_heat_times_default", _P, _c.c_size_t, _D, _c.c_size_t),
    "heat_kernel_signature": _sig_ctx("digilap_heat_kernel_signature", _P, _D, _c.c_size_t,
                                      _c.c_int, _D, _c.c_size_t),
    "wave_energies_default": _sig("digilap_wave_energies_default", _P, _c.c_size_t, _D,
                                  _c.c_size_t, _D),
    "wave_kernel_signature": _sig_ctx("digilap_wave_kernel_signature", _P, _D, _c.c_size_t,
                                      _c.c_double, _D, _c.c_size_t),
    "shape_dna_options_default": _sig("digilap_shape_dna_options_default",
                                      _c.POINTER(_ShapeDnaOptions), _c.c_size_t),
    "shape_dna_aseg_count": _sig("digilap_shape_dna_aseg_count", _SZ),
    "shape_dna_aseg": _sig("digilap_shape_dna_aseg", _c.c_size_t, _c.POINTER(_c.c_char_p),
                           _c.POINTER(_c.POINTER(_c.c_int64)), _SZ),
    "shape_dna_compute": _sig_ctx("digilap_shape_dna_compute", _P, _c.c_size_t,
                                  _c.POINTER(_c.c_char_p), _c.POINTER(_c.c_int64), _SZ,
                                  _c.POINTER(_ShapeDnaOptions), _c.POINTER(_P)),
    "shape_dna_compute_meshes": _sig_ctx("digilap_shape_dna_compute_meshes", _P, _c.c_size_t,
                                         _c.POINTER(_c.c_char_p), _c.POINTER(_D), _SZ,
                                         _c.POINTER(_U32), _SZ, _c.POINTER(_ShapeDnaOptions),
                                         _c.POINTER(_P)),
    "shape_dna_compute_surfaces": _sig_ctx("digilap_shape_dna_compute_surfaces", _P,
                                           _c.c_char_p, _c.POINTER(_ShapeDnaOptions),
                                           _c.POINTER(_P)),
    "shape_dna_info": _sig("digilap_shape_dna_info", _P, _SZ, _SZ),
    "shape_dna_name": _sig("digilap_shape_dna_name", _P, _c.c_size_t, _c.POINTER(_c.c_char_p),
                           _c.POINTER(_c.c_char_p)),
    "shape_dna_measures": _sig("digilap_shape_dna_measures", _P, _c.c_size_t, _SZ, _SZ, _SZ,
                               _D, _D),
    "shape_dna_eigenvalues": _sig("digilap_shape_dna_eigenvalues", _P, _c.c_size_t, _D,
                                  _c.c_size_t),
    "shape_dna_eigenpairs": _sig("digilap_shape_dna_eigenpairs", _P, _c.c_size_t,
                                 _c.POINTER(_P)),
    "shape_dna_write_brainprint": _sig("digilap_shape_dna_write_brainprint", _P, _c.c_char_p,
                                       _c.c_char_p, _c.c_int, _c.c_int),
}
_FREE = {}
for _name in ["shape", "image", "volume", "surface", "mesh", "normals", "measures",
              "operator", "eigenpairs", "context", "shape_dna"]:
    _f = getattr(_lib, f"digilap_{_name}_free")
    _f.argtypes = [_P]
    _f.restype = None
    _FREE[_name] = _f


def _check(status):
    if status != 0:
        raise DigilapError(status, _lib.digilap_last_error().decode("utf-8", "replace"))


def _dptr(a):
    return a.ctypes.data_as(_D)


def _vector(values, n=None, name="array"):
    a = _np.ascontiguousarray(values, dtype=_np.float64).ravel()
    if n is not None and a.size != n:
        raise DigilapError(9, f"{name} has {a.size} values, {n} required")
    return a


def version() -> str:
    """The library version string."""
    return _lib.digilap_version().decode()


class _Handle:
    """An owned C handle, freed with its ``digilap_<kind>_free`` when the object goes."""

    _kind = ""

    def __init__(self, ptr: "_c.c_void_p") -> None:
        self._ptr = ptr

    def __del__(self):
        ptr, self._ptr = getattr(self, "_ptr", None), None
        if ptr:
            _FREE[self._kind](ptr)

    @property
    def handle(self):
        return self._ptr


def _new(fn, *args):
    out = _P()
    _check(fn(*args, _c.byref(out)))
    return out



class _CallerFunction(_Callbacks):
    """A Python implicit function (and optional enclosure) as the C callbacks: ``f`` gets an
    ``(m, 3)`` float64 array of points (read-only) and returns ``m`` values (inside where
    ``≤ 0``); ``interval(lo, hi)`` returns certain ``(lower, upper)`` bounds of ``f`` over the
    box. An exception either raises stops the call and is re-raised by it."""

    def __init__(self, f, interval=None):
        self.f, self.interval = f, interval
        self.points_fn = _POINTS_FN(lambda _u, p, n, v: self._guard(self._points, p, n, v))
        self.interval_fn = (_INTERVAL_FN(lambda _u, lo, hi, r: self._guard(self._interval, lo, hi, r))
                            if interval else _c.cast(None, _INTERVAL_FN))

    def _points(self, points, count, values):
        pts = _np.ctypeslib.as_array(points, shape=(count, 3))
        pts.flags.writeable = False
        v = _np.asarray(self.f(pts), dtype=_np.float64).reshape(-1)
        if v.size != count:
            raise ValueError(f"the function returned {v.size} values for {count} points")
        _np.ctypeslib.as_array(values, shape=(count,))[:] = v
        return 0

    def _interval(self, lo, hi, out):
        lower, upper = self.interval(_np.ctypeslib.as_array(lo, shape=(3,)).copy(),
                                     _np.ctypeslib.as_array(hi, shape=(3,)).copy())
        out[0], out[1] = float(lower), float(upper)
        return 0

    def check(self, status):
        """Raises what a callback raised, else the status's error."""
        self._reraise()
        _check(status)


def _mesh_arrays(V, F=None):
    """``V`` as C-contiguous ``(n, 3)`` float64, ``F`` as ``(m, 3)`` uint32 (checked). With
    ``F`` None, ``V`` is a mesh object: a trimesh ``Trimesh`` (``vertices``, ``faces``) or a
    pyvista ``PolyData`` (``points``, ``faces``; triangulated first when it has other
    polygons)."""
    if F is None:
        V, F = _mesh_object_arrays(V)
    v = _np.ascontiguousarray(V, dtype=_np.float64)
    f_in = _np.asarray(F)
    if v.ndim != 2 or v.shape[1] != 3 or f_in.ndim != 2 or f_in.shape[1] != 3:
        raise DigilapError(9, "V must be (n, 3) and F (m, 3)")
    if f_in.size and (f_in.min() < 0 or f_in.max() >= 2**32):
        raise DigilapError(1, "F holds indices outside 0 … 2^32 − 1")
    return v, _np.ascontiguousarray(f_in, dtype=_np.uint32)


def _mesh_object_arrays(mesh):
    """``(V, F)`` of a trimesh or pyvista mesh object."""
    if hasattr(mesh, "vertices") and hasattr(mesh, "faces"):  # trimesh
        return _np.asarray(mesh.vertices), _np.asarray(mesh.faces)
    if hasattr(mesh, "points") and hasattr(mesh, "faces") and hasattr(mesh, "triangulate"):
        if not mesh.is_all_triangles:  # pyvista: faces are [3, a, b, c, 3, …]
            mesh = mesh.triangulate()
        faces = _np.asarray(mesh.faces).reshape(-1, 4)
        return _np.asarray(mesh.points), faces[:, 1:]
    raise DigilapError(1, f"a mesh is (V, F) arrays, a trimesh.Trimesh or a pyvista.PolyData, "
                          f"not {type(mesh).__name__}")


# Everything above, underscored names included, for the binding's own modules.
__all__ = [_n for _n in dir() if not _n.startswith("__")]
