"""digilap for Python: a ctypes binding over the C ABI (include/digilap.h), numpy in and out.

The shared library is found through ``DIGILAP_LIBRARY`` (a path), else next to this package,
else in ``target/release`` of the source tree, else by the system loader (``libdigilap.so.0.2``).
Every failing call raises :class:`DigilapError` with the C status and the library's message.
Conventions are the library's: Laplacians ``Δ = div ∇`` (``L·1 = 0``), eigenvalues of ``−L``
increasing, eigenvectors M-orthonormal (``xᵀ diag(w) x = 1``).
"""

import contextvars as _contextvars
import ctypes as _c
import os as _os
from pathlib import Path as _Path

import numpy as _np

__all__ = [
    "DigilapError", "version", "Shape", "Image", "Volume", "Surface", "Mesh", "Normals",
    "Measures", "Operator", "eigenpairs", "Context", "transfer_to_points", "transfer_to_surface",
]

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


class Context(_Handle):
    """Where calls run: ``threads`` worker threads (0: one per core; 1: one core), a
    ``progress(fraction, stage)`` callable and a ``memory_budget`` in bytes (0: none).

    Calls made inside ``with ctx:`` run on the context's threads; ``progress`` is called from
    the calling thread (at the start with 0, about every 40 ms, and with 1 on success).
    Returning ``False`` from it cancels the call (``DigilapError`` ``CANCELLED``); an exception
    it raises (``KeyboardInterrupt`` included) cancels the call and is re-raised by it. A
    large allocation above the budget raises ``TOO_LARGE`` before anything is allocated. One
    call at a time per context; contexts nest (the innermost applies).
    """

    _kind = "context"

    def __init__(self, threads=0, progress=None, memory_budget=0):
        options = _ContextOptions()
        _check(_F["context_options_default"](_c.byref(options), _c.sizeof(options)))
        options.threads = int(threads)
        options.memory_budget = int(memory_budget)
        self._raised = None
        self._tokens = []
        if progress is not None:
            self._callback = progress
            # Kept alive as long as the C context, which calls it.
            self._trampoline = _PROGRESS(self._report)
            options.progress = self._trampoline
        super().__init__(_new(_F["context_new"], _c.byref(options)))

    def _report(self, _user, fraction, stage):
        try:
            go_on = self._callback(fraction, stage.decode("utf-8", "replace"))
        except BaseException as e:  # noqa: B036 — KeyboardInterrupt must cancel too
            if self._raised is None:
                self._raised = e
            return 1
        return 1 if go_on is False else 0

    @property
    def threads(self):
        """The number of worker threads of the context's pool."""
        n = _c.c_size_t()
        _check(_F["context_threads"](self.handle, _c.byref(n)))
        return n.value

    def __enter__(self):
        self._tokens.append(_CURRENT.set(self))
        return self

    def __exit__(self, *exc):
        _CURRENT.reset(self._tokens.pop())
        return False


class Shape(_Handle):
    """A built-in implicit shape: ``Shape("sphere")``, ``Shape("torus:R=1,r=0.4")``, …"""

    _kind = "shape"

    def __init__(self, spec):
        super().__init__(_new(_F["shape_from_spec"], spec.encode()))


# These tables mirror include/digilap.h; crates/digilap-capi/tests/abi.rs fails when they differ.
_DTYPES = {"u8": 0, "i8": 1, "u16": 2, "i16": 3, "u32": 4, "i32": 5, "f32": 6, "f64": 7}
_SELECTIONS = {"nonzero": 0, "threshold": 1, "labels": 2}
_NUMPY_DTYPES = {"u8": _np.uint8, "i8": _np.int8, "u16": _np.uint16, "i16": _np.int16,
                 "u32": _np.uint32, "i32": _np.int32, "f32": _np.float32, "f64": _np.float64}


class Image(_Handle):
    """A scalar image: typed voxels with spacing, origin and direction (as the file says)."""

    _kind = "image"

    @classmethod
    def read(cls, path, apply_scaling=False):
        """Reads ``.vol``, ``.longvol``, ``.pgm3d``, ``.nii``/``.nii.gz``/``.hdr``/``.img``,
        ``.nrrd``/``.nhdr`` or ``.mha``/``.mhd``; ``apply_scaling`` applies NIfTI's slope and intercept."""
        return cls(_new(_F["image_read"], str(path).encode(), int(bool(apply_scaling))))

    @classmethod
    def from_array(cls, array, spacing=None, origin=None, direction=None):
        """An image from a 3-D array indexed ``array[x, y, z]`` of a supported type (uint8 …
        float64); ``direction`` is 3 × 3, column ``c`` the direction of index axis ``c``."""
        a = _np.asarray(array)
        if a.ndim != 3:
            raise DigilapError(1, "array must be 3-dimensional, indexed [x, y, z]")
        name = next((k for k, t in _NUMPY_DTYPES.items() if a.dtype == t), None)
        if name is None:
            raise DigilapError(1, f"unsupported dtype {a.dtype}")
        flat = _np.ascontiguousarray(a.transpose(2, 1, 0)).ravel()
        dims = (_c.c_size_t * 3)(*a.shape)
        # The arrays stay alive (in `keep`) until the call has copied them.
        keep = [None if v is None else _vector(v, n)
                for v, n in ((spacing, 3), (origin, 3), (direction, 9))]
        ptrs = [None if k is None else _dptr(k) for k in keep]
        return cls(_new(_F["image_from_buffer"], _DTYPES[name], flat.ctypes.data, flat.size,
                        dims, *ptrs))

    def info(self):
        """``dict(dims, dtype, spacing, origin, direction)`` (direction 3 × 3)."""
        dims = (_c.c_size_t * 3)()
        dtype = _c.c_int()
        spacing, origin, direction = _np.empty(3), _np.empty(3), _np.empty(9)
        _check(_F["image_info"](self.handle, dims, _c.byref(dtype), _dptr(spacing),
                                _dptr(origin), _dptr(direction)))
        name = {v: k for k, v in _DTYPES.items()}[dtype.value]
        return {"dims": tuple(dims), "dtype": name, "spacing": spacing, "origin": origin,
                "direction": direction.reshape(3, 3)}

    def range(self):
        """``(min, max, nan_count)`` over the voxels."""
        lo, hi, nan = _c.c_double(), _c.c_double(), _c.c_size_t()
        _check(_F["image_range"](self.handle, _c.byref(lo), _c.byref(hi), _c.byref(nan)))
        return lo.value, hi.value, nan.value


def _selection(threshold, labels):
    """A C selection (and the label array it points to, to keep alive)."""
    sel = _Selection()
    _check(_F["selection_default"](_c.byref(sel), _c.sizeof(sel)))
    keep = None
    if threshold is not None and labels is not None:
        raise DigilapError(1, "give threshold or labels, not both")
    if threshold is not None:
        lo, hi = threshold
        sel.kind = _SELECTIONS["threshold"]
        sel.lo = float("-inf") if lo is None else float(lo)
        sel.hi = float("inf") if hi is None else float(hi)
    elif labels is not None:
        keep = _np.ascontiguousarray(labels, dtype=_np.int64)
        sel.kind = _SELECTIONS["labels"]
        sel.labels = keep.ctypes.data_as(_c.POINTER(_c.c_int64))
        sel.label_count = keep.size
    return sel, keep


def _mesh_arrays(V, F):
    """``V`` as C-contiguous ``(n, 3)`` float64, ``F`` as ``(m, 3)`` uint32 (checked)."""
    v = _np.ascontiguousarray(V, dtype=_np.float64)
    f_in = _np.asarray(F)
    if v.ndim != 2 or v.shape[1] != 3 or f_in.ndim != 2 or f_in.shape[1] != 3:
        raise DigilapError(9, "V must be (n, 3) and F (m, 3)")
    if f_in.size and (f_in.min() < 0 or f_in.max() >= 2**32):
        raise DigilapError(1, "F holds indices outside 0 … 2^32 − 1")
    return v, _np.ascontiguousarray(f_in, dtype=_np.uint32)


class Volume(_Handle):
    """A binary volume with its grid step."""

    _kind = "volume"

    @classmethod
    def from_shape(cls, shape, h):
        """Gauss digitization of ``shape`` at grid step ``h``."""
        v = cls(_new(_F["volume_from_shape"], shape.handle, float(h)))
        v._keep = shape
        return v

    @classmethod
    def from_mask(cls, mask, h=1.0, spacing=None, origin=None, direction=None):
        """A volume from a 3-D array indexed ``mask[x, y, z]`` (non-zero = inside), at grid
        step ``h``, or on a physical grid: voxel ``(i, j, k)`` at ``origin + D @ (spacing *
        (i, j, k))`` with ``direction`` ``D`` 3 × 3 orthonormal (column ``c`` the direction of
        index axis ``c``). Operators use physical distances; positions and normals come back in
        the world."""
        m = _np.asarray(mask)
        if m.ndim != 3:
            raise DigilapError(1, "mask must be 3-dimensional, indexed [x, y, z]")
        nx, ny, nz = m.shape
        flat = _np.ascontiguousarray((m != 0).astype(_np.uint8).transpose(2, 1, 0)).ravel()
        ptr = flat.ctypes.data_as(_c.POINTER(_c.c_uint8))
        if spacing is None and origin is None and direction is None:
            return cls(_new(_F["volume_from_mask"], ptr, flat.size, nx, ny, nz, float(h)))
        keep = [None if v is None else _vector(v, n)
                for v, n in ((spacing, 3), (origin, 3), (direction, 9))]
        ptrs = [None if k is None else _dptr(k) for k in keep]
        dims = (_c.c_size_t * 3)(nx, ny, nz)
        return cls(_new(_F["volume_from_mask_on_grid"], ptr, flat.size, dims, *ptrs))

    @classmethod
    def from_image(cls, image, threshold=None, labels=None):
        """The voxels of ``image`` that a selection keeps: ``threshold=(lo, hi)`` is DGtal's
        ``]lo, hi]`` (``None`` for an open side), ``labels=[...]`` a label set, neither:
        non-zero. Returns ``(volume, selected_count)``."""
        sel, keep = _selection(threshold, labels)
        selected = _c.c_size_t()
        out = _P()
        _check(_F["volume_from_image"](image.handle, _c.byref(sel), _c.byref(out),
                                       _c.byref(selected)))
        return cls(out), selected.value

    @classmethod
    def from_mesh(cls, V, F, h=0.0, resolution=0):
        """Voxelizes the triangle mesh ``V`` (``(n, 3)`` floats) / ``F`` (``(m, 3)`` vertex
        indices) by its generalized winding number (≥ ½ inside; holes, flipped or duplicated
        faces allowed): voxel size ``h`` when > 0, else the longest side over ``resolution``
        (0: 256)."""
        v, f = _mesh_arrays(V, F)
        return cls(_new(_F["volume_from_mesh"], _dptr(v), v.shape[0],
                        f.ctypes.data_as(_U32), f.shape[0], int(resolution), float(h)))

    @classmethod
    def read_vol(cls, path):
        """Reads a DGtal ``.vol`` file (grid step 1)."""
        return cls(_new(_F["volume_read_vol"], str(path).encode()))

    def info(self):
        """``(dims, inside_count)``."""
        dims = (_c.c_size_t * 3)()
        inside = _c.c_size_t()
        _check(_F["volume_info"](self.handle, dims, _c.byref(inside)))
        return tuple(dims), inside.value

    def mask(self):
        """The voxels as a ``uint8`` array indexed ``[x, y, z]`` (1 inside)."""
        (nx, ny, nz), _ = self.info()
        flat = _np.empty(nx * ny * nz, dtype=_np.uint8)
        _check(_F["volume_mask"](self.handle, flat.ctypes.data_as(_c.POINTER(_c.c_uint8)),
                                 flat.size))
        return flat.reshape(nz, ny, nx).transpose(2, 1, 0).copy()

    def grid(self):
        """``dict(spacing, origin, direction)`` (direction 3 × 3): where the voxels are."""
        spacing, origin, direction = _np.empty(3), _np.empty(3), _np.empty(9)
        _check(_F["volume_grid"](self.handle, _dptr(spacing), _dptr(origin), _dptr(direction)))
        return {"spacing": spacing, "origin": origin, "direction": direction.reshape(3, 3)}


class Surface(_Handle):
    """The digital surface (boundary surfels) of a volume."""

    _kind = "surface"

    def __init__(self, volume, adjacency="interior", _ptr=None):
        code = {"interior": 0, "exterior": 1}[adjacency]
        super().__init__(_ptr or _new(_F["surface_extract"], volume.handle, code))
        n = _c.c_size_t()
        _check(_F["surface_size"](self.handle, _c.byref(n)))
        self.size = n.value

    @classmethod
    def from_shape(cls, shape, h, adjacency="interior"):
        """The surface of ``shape`` digitized at grid step ``h`` by bricks, without a byte per
        voxel of the box (boxes beyond the 4 GiB voxel limit): the same surfels as
        ``Surface(Volume.from_shape(shape, h))``."""
        code = {"interior": 0, "exterior": 1}[adjacency]
        ptr = _new(_F["surface_from_shape"], shape.handle, float(h), code)
        return cls(None, adjacency, _ptr=ptr)

    def _copy3(self, fn, cols=3, dtype=_np.float64, ptr_type=_D):
        out = _np.empty((self.size, cols), dtype=dtype)
        _check(fn(self.handle, out.ctypes.data_as(ptr_type), out.size))
        return out

    def length_scale(self):
        """The object's length scale ℓ (length units) the default ``t`` and II radius follow:
        ``sqrt(area/4π)``, the area from the surfel faces / 1.5 (about 1 for the unit sphere)."""
        v = _c.c_double()
        _check(_F["surface_length_scale"](self.handle, _c.byref(v)))
        return v.value

    def nearest(self, points):
        """The surfel nearest to each of ``points`` (``(p, 3)``), as ``(p,)`` uint32 ids."""
        pts = _np.ascontiguousarray(points, dtype=_np.float64).reshape(-1, 3)
        ids = _np.empty(pts.shape[0], dtype=_np.uint32)
        _check(_F["surface_nearest"](self.handle, _dptr(pts), pts.shape[0],
                                     ids.ctypes.data_as(_U32), ids.size))
        return ids

    def centroids(self):
        """Surfel centroids, shape ``(n, 3)``."""
        return self._copy3(_F["surface_centroids"])

    def trivial_normals(self):
        """Axis normals, shape ``(n, 3)``."""
        return self._copy3(_F["surface_trivial_normals"])

    def adjacency(self):
        """The 4 neighbours of each surfel (counter-clockwise), shape ``(n, 4)``."""
        return self._copy3(_F["surface_adjacency"], 4, _np.uint32, _U32)

    def at_crossings(self, image, threshold):
        """A copy with the surfels at the iso-surface crossings of ``image``'s grey levels under
        ``threshold=(lo, hi)`` (DGtal's ``]lo, hi]``); this surface must come from a volume of
        ``image``. Its dual mesh (``Mesh``) and operators use the crossings."""
        sel, _ = _selection(threshold, None)
        out = _P()
        _check(_F["surface_at_crossings"](self.handle, image.handle, _c.byref(sel),
                                          _c.byref(out)))
        placed = Surface.__new__(Surface)
        _Handle.__init__(placed, out)
        placed.size = self.size
        return placed


class Mesh(_Handle):
    """The dual mesh (vertex i = centroid of surfel i)."""

    _kind = "mesh"

    def __init__(self, surface):
        super().__init__(_new(_F["mesh_from_surface"], surface.handle))
        v, t = _c.c_size_t(), _c.c_size_t()
        _check(_F["mesh_size"](self.handle, _c.byref(v), _c.byref(t)))
        self.vertex_count, self.triangle_count = v.value, t.value

    def vertices(self):
        out = _np.empty((self.vertex_count, 3))
        _check(_F["mesh_vertices"](self.handle, _dptr(out), out.size))
        return out

    def triangles(self):
        out = _np.empty((self.triangle_count, 3), dtype=_np.uint32)
        _check(_F["mesh_triangles"](self.handle, out.ctypes.data_as(_U32), out.size))
        return out


class Normals(_Handle):
    """A unit normal per surfel."""

    _kind = "normals"

    @classmethod
    def from_image_gradient(cls, surface, image):
        """Normals from ``image``'s grey-level gradient (the surface must come from a volume of
        it); most accurate on float images."""
        n = cls(_new(_F["normals_from_image_gradient"], surface.handle, image.handle))
        n.size = surface.size
        return n

    @classmethod
    def estimate(cls, surface, estimator="ii", radius=0.0, shape=None):
        """``estimator``: ``"trivial"``, ``"exact"`` (needs ``shape``) or ``"ii"``
        (``radius`` in length units; ≤ 0: DGtal's default)."""
        code = {"trivial": 0, "exact": 1, "ii": 2}[estimator]
        n = cls(_new(_F["normals_estimate"], surface.handle, code, float(radius),
                     shape.handle if shape else None))
        n.size = surface.size
        return n

    @classmethod
    def from_array(cls, surface, normals):
        """One normal per surfel of ``surface``; or, with ``surface`` None, one per vertex of a
        caller's mesh (for ``Operator.from_mesh(...).geodesic``), shape ``(n, 3)``."""
        if surface is None:
            a = _np.ascontiguousarray(normals, dtype=_np.float64).ravel()
            n = cls(_new(_F["normals_from_array"], None, _dptr(a), a.size))
            n.size = a.size // 3
            return n
        a = _vector(normals, 3 * surface.size, "normals")
        n = cls(_new(_F["normals_from_array"], surface.handle, _dptr(a), a.size))
        n.size = surface.size
        return n

    def values(self):
        out = _np.empty((self.size, 3))
        _check(_F["normals_copy"](self.handle, _dptr(out), out.size))
        return out


class Measures(_Handle):
    """Surfel measures ``μ = h²·|n·n_trivial|``."""

    _kind = "measures"

    def __init__(self, surface, normals):
        super().__init__(_new(_F["measures_new"], surface.handle, normals.handle))
        self.size = surface.size

    def values(self):
        out = _np.empty(self.size)
        _check(_F["measures_copy"](self.handle, _dptr(out), out.size))
        return out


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

    def __init__(self, surface, kind="heat", t="auto", evaluation="fast", tolerance=1e-9,
                 mesh=None, measures=None, shape=None, mixed_voronoi=False,
                 polygonal_lambda=1.0):
        p = _operator_params(kind, t, evaluation, tolerance, mixed_voronoi, polygonal_lambda)
        h = lambda x: x.handle if x is not None else None  # noqa: E731
        super().__init__(_new(_F["operator_new"], surface.handle, h(mesh), h(measures),
                              h(shape), _c.byref(p)))
        self._sized()

    @classmethod
    def from_mesh(cls, V, F, kind="cotan", t="auto", evaluation="fast", tolerance=1e-9,
                  mixed_voronoi=False):
        """An operator on the caller's own mesh ``V`` (``(n, 3)``), ``F`` (``(m, 3)``):
        ``cotan`` (oriented manifolds only; broken meshes go through ``Volume.from_mesh``),
        ``mesh``, ``heat``, ``heat-extrapolated``; vertex ``i`` is ``V[i]``."""
        v, f = _mesh_arrays(V, F)
        p = _operator_params(kind, t, evaluation, tolerance, mixed_voronoi)
        op = cls.__new__(cls)
        _Handle.__init__(op, _new(_F["operator_from_mesh"], _dptr(v), v.shape[0],
                                  f.ctypes.data_as(_U32), f.shape[0], _c.byref(p)))
        op._sized()
        return op

    def _sized(self):
        n = _c.c_size_t()
        _check(_F["operator_size"](self.handle, _c.byref(n)))
        self.size = n.value

    @property
    def time(self):
        """The kernel time ``t`` (length²) of a heat or heat-extrapolated operator."""
        t = _c.c_double()
        _check(_F["operator_time"](self.handle, _c.byref(t)))
        return t.value

    def points(self):
        """The ``(n, 3)`` positions of the degrees of freedom when they are not the surfels
        (``polygonal``: the pointels), else ``None`` (entry ``i`` is surfel ``i``)."""
        count = _c.c_size_t()
        _check(_F["operator_points"](self.handle, None, 0, _c.byref(count)))
        if count.value == 0:
            return None
        out = _np.empty((count.value, 3))
        _check(_F["operator_points"](self.handle, _dptr(out), out.size, _c.byref(count)))
        return out

    def weights(self):
        out = _np.empty(self.size)
        _check(_F["operator_weights"](self.handle, _dptr(out), out.size))
        return out

    def apply(self, u):
        """``L·u``."""
        a = _vector(u, self.size, "u")
        out = _np.empty(self.size)
        _check(_F["operator_apply"](self.handle, _dptr(a), a.size, _dptr(out), out.size))
        return out

    def apply_block(self, u):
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

    def csr(self, drop_tolerance=0.0):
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

    def diffusion_step(self, g0, tau, tolerance=1e-10, max_iterations=10000):
        """One implicit step ``(I − τL) g = g0``: ``(g, cg_iterations)``."""
        a = _vector(g0, self.size, "g0")
        out = _np.empty(self.size)
        its = _c.c_size_t()
        _check(_F["diffusion_step"](self.handle, _dptr(a), a.size, float(tau), float(tolerance),
                                    max_iterations, _dptr(out), out.size, _c.byref(its)))
        return out, its.value

    def geodesic(self, normals, sources, tau=0.0):
        """Heat-method distance from surfel ids ``sources`` (heat operators)."""
        s = _np.ascontiguousarray(sources, dtype=_np.uint32).ravel()
        out = _np.empty(self.size)
        _check(_F["geodesic_distance"](self.handle, normals.handle, s.ctypes.data_as(_U32),
                                       s.size, float(tau), _dptr(out), out.size))
        return out


def transfer_to_points(surface, points, values, measures=None, width=0.0):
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


def transfer_to_surface(surface, points, values, width=0.0):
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


def eigenpairs(op, k, dense=False, tolerance=1e-10):
    """First ``k`` pairs of ``(−M·L)x = λMx``: ``(values (k,), vectors (n, k), residual_max)``."""
    pairs = _new(_F["eigenpairs_compute"], op.handle, int(k), int(bool(dense)), float(tolerance))
    try:
        kk, n, res = _c.c_size_t(), _c.c_size_t(), _c.c_double()
        _check(_F["eigenpairs_info"](pairs, _c.byref(kk), _c.byref(n), _c.byref(res)))
        values = _np.empty(kk.value)
        _check(_F["eigenpairs_values"](pairs, _dptr(values), values.size))
        vectors = _np.empty((kk.value, n.value))
        for i in range(kk.value):
            _check(_F["eigenpairs_vector"](pairs, i, _dptr(vectors[i]), n.value))
        return values, vectors.T.copy(), res.value
    finally:
        _FREE["eigenpairs"](pairs)
