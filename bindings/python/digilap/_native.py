"""The binding's internals: the library loaded, every C signature declared once, errors,
handles and the array helpers the public modules share (``from ._native import *``)."""

import contextvars as _contextvars
import ctypes as _c
import os as _os
from pathlib import Path as _Path

import numpy as _np

_STATUS = {
    0: "OK", 1: "INVALID_ARGUMENT", 2: "NULL_POINTER", 3: "BUFFER_TOO_SMALL", 4: "PARSE_ERROR",
    5: "IO_ERROR", 6: "TOO_LARGE", 7: "OUT_OF_MEMORY", 8: "CALLBACK_FAILED", 9: "WRONG_LENGTH",
    10: "NOT_CONVERGED", 11: "CANCELLED", 99: "PANIC",
}


class DigilapError(Exception):
    """A failed C call: ``status`` (int), ``name`` (e.g. ``"INVALID_ARGUMENT"``), message."""

    def __init__(self, status, message):
        self.status = status
        self.name = _STATUS.get(status, str(status))
        super().__init__(f"{self.name}: {message}")


def _find_library():
    env = _os.environ.get("DIGILAP_LIBRARY")
    candidates = [env] if env else []
    here = _Path(__file__).resolve().parent
    candidates += [here / "libdigilap.so", here.parents[2] / "target" / "release" / "libdigilap.so"]
    for c in candidates:
        if c and _Path(c).exists():
            return str(c)
    return "libdigilap.so.0.2"


_lib = _c.CDLL(_find_library())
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


# The context of the calls in a ``with Context(...):`` block (None: the library's defaults).
_CURRENT = _contextvars.ContextVar("digilap_context", default=None)


def _sig_ctx(name, *args):
    """A function whose C signature starts with a ``digilap_context *``: the current context
    is passed first, and an exception its progress callback raised is re-raised here."""
    f = _sig(name, _P, *args)

    def call(*a):
        ctx = _CURRENT.get()
        status = f(ctx.handle if ctx is not None else None, *a)
        if ctx is not None and ctx._raised is not None:
            raised, ctx._raised = ctx._raised, None
            raise raised
        return status

    return call


_PROGRESS = _c.CFUNCTYPE(_c.c_int, _c.c_void_p, _c.c_double, _c.c_char_p)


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
    "surface_size": _sig("digilap_surface_size", _P, _SZ),
    "surface_length_scale": _sig("digilap_surface_length_scale", _P, _D),
    "surface_centroids": _sig("digilap_surface_centroids", _P, _D, _c.c_size_t),
    "surface_trivial_normals": _sig("digilap_surface_trivial_normals", _P, _D, _c.c_size_t),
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
}
_FREE = {}
for _name in ["shape", "image", "volume", "surface", "mesh", "normals", "measures",
              "operator", "eigenpairs", "context"]:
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


def version():
    """The library version string."""
    return _lib.digilap_version().decode()


class _Handle:
    _kind = ""

    def __init__(self, ptr):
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



def _mesh_arrays(V, F):
    """``V`` as C-contiguous ``(n, 3)`` float64, ``F`` as ``(m, 3)`` uint32 (checked)."""
    v = _np.ascontiguousarray(V, dtype=_np.float64)
    f_in = _np.asarray(F)
    if v.ndim != 2 or v.shape[1] != 3 or f_in.ndim != 2 or f_in.shape[1] != 3:
        raise DigilapError(9, "V must be (n, 3) and F (m, 3)")
    if f_in.size and (f_in.min() < 0 or f_in.max() >= 2**32):
        raise DigilapError(1, "F holds indices outside 0 … 2^32 − 1")
    return v, _np.ascontiguousarray(f_in, dtype=_np.uint32)


# Everything above, underscored names included, for the binding's own modules.
__all__ = [_n for _n in dir() if not _n.startswith("__")]
