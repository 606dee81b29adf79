"""Inputs and surfaces: shapes, images, volumes, digital surfaces, their dual meshes, normals
and measures."""

from __future__ import annotations

from os import PathLike
from typing import Any, Callable, Optional, Sequence, Tuple, Union

from numpy.typing import ArrayLike, NDArray

from ._native import *  # noqa: F401,F403 (the binding's internals)


class Shape(_Handle):
    """A built-in implicit shape: ``Shape("sphere")``, ``Shape("torus:R=1,r=0.4")``, …"""

    _kind = "shape"

    def __init__(self, spec: str) -> None:
        super().__init__(_new(_F["shape_from_spec"], spec.encode()))


# These tables mirror include/digilap.h; crates/digilap-capi/tests/abi.rs fails when they differ.
_DTYPES = {"u8": 0, "i8": 1, "u16": 2, "i16": 3, "u32": 4, "i32": 5, "f32": 6, "f64": 7}
_SELECTIONS = {"nonzero": 0, "threshold": 1, "labels": 2}
_NUMPY_DTYPES = {"u8": _np.uint8, "i8": _np.int8, "u16": _np.uint16, "i16": _np.int16,
                 "u32": _np.uint32, "i32": _np.int32, "f32": _np.float32, "f64": _np.float64}


def _image_array(array: ArrayLike) -> NDArray:
    """``array`` as a 3-D array of one of the library's types, in native byte order."""
    a = _np.asarray(array)
    if a.ndim != 3:
        raise DigilapError(1, f"array must be 3-dimensional, indexed [x, y, z], got {a.shape}")
    if a.dtype == _np.bool_:
        return a.astype(_np.uint8)
    if a.dtype.byteorder not in ("=", "|"):
        a = a.astype(a.dtype.newbyteorder("="))
    if a.dtype in (_np.int64, _np.uint64):
        narrow = _np.int32 if a.dtype == _np.int64 else _np.uint32
        info = _np.iinfo(narrow)
        if a.size and (a.min() < info.min or a.max() > info.max):
            raise DigilapError(1, f"{a.dtype} values outside the range of {_np.dtype(narrow)}")
        return a.astype(narrow)
    if not any(a.dtype == t for t in _NUMPY_DTYPES.values()):
        raise DigilapError(1, f"unsupported dtype {a.dtype} (uint8 … float64, bool, 64-bit "
                              "integers within 32 bits)")
    return a


class Image(_Handle):
    """A scalar image: typed voxels with spacing, origin and direction (as the file says)."""

    _kind = "image"

    @classmethod
    def read(cls, path: Union[str, PathLike], apply_scaling: bool = False) -> "Image":
        """Reads ``.vol``, ``.longvol``, ``.pgm3d``, ``.nii``/``.nii.gz``/``.hdr``/``.img``,
        ``.nrrd``/``.nhdr``, ``.mha``/``.mhd`` or FreeSurfer's ``.mgh``/``.mgz`` (e.g.
        ``aseg.mgz``; world frame RAS); ``apply_scaling`` applies NIfTI's slope and intercept."""
        return cls(_new(_F["image_read"], str(path).encode(), int(bool(apply_scaling))))

    @classmethod
    def from_array(cls, array: ArrayLike, spacing: Optional[ArrayLike] = None,
                   origin: Optional[ArrayLike] = None,
                   direction: Optional[ArrayLike] = None) -> "Image":
        """An image from a 3-D array-like indexed ``array[x, y, z]`` (any memory order or byte
        order; copied once, into the library): uint8 … float64 keep their type, bool becomes
        uint8, 64-bit integers become 32-bit ones when every value fits (else an error);
        ``spacing`` (length units, default 1), ``origin`` (default 0) and ``direction``
        (3 × 3, column ``c`` the direction of index axis ``c``, orthonormal; default the
        identity) place voxel ``(i, j, k)`` at ``origin + direction @ (spacing * (i, j, k))``."""
        a = _image_array(array)
        name = next(k for k, t in _NUMPY_DTYPES.items() if a.dtype == t)
        flat = _np.ascontiguousarray(a.transpose(2, 1, 0)).ravel()
        dims = (_c.c_size_t * 3)(*a.shape)
        # The arrays stay alive (in `keep`) until the call has copied them.
        keep = [None if v is None else _vector(v, n)
                for v, n in ((spacing, 3), (origin, 3), (direction, 9))]
        ptrs = [None if k is None else _dptr(k) for k in keep]
        return cls(_new(_F["image_from_buffer"], _DTYPES[name], flat.ctypes.data, flat.size,
                        dims, *ptrs))

    @classmethod
    def from_nibabel(cls, img: Any, apply_scaling: bool = False) -> "Image":
        """An image from a nibabel image (``nibabel.load(...)``: NIfTI-1/2, MGH/MGZ such as
        FreeSurfer's ``aseg.mgz``, Analyze), as ``Image.read`` gives for the same file:
        the voxels ``img.dataobj`` indexed ``[i, j, k]`` (unscaled unless ``apply_scaling``,
        then float64 as ``img.get_fdata()``), and the geometry from ``img.affine``, the
        voxel-to-world map in nibabel's RAS+ frame (millimetres): spacing ``s_j = |A[:3, j]|``,
        direction ``A[:3, j] / s_j`` (must be orthonormal: sheared affines are refused),
        origin ``A[:3, 3]``. A fourth axis of length 1 is dropped."""
        if apply_scaling:
            data = _np.asarray(img.get_fdata(dtype=_np.float64))
        else:
            proxy = img.dataobj
            data = _np.asarray(proxy.get_unscaled() if hasattr(proxy, "get_unscaled") else proxy)
        if data.ndim == 4 and data.shape[3] == 1:
            data = data[..., 0]
        affine = _np.asarray(img.affine, dtype=_np.float64)
        if affine.shape != (4, 4):
            raise DigilapError(1, f"the affine must be 4 × 4, got {affine.shape}")
        spacing = _np.linalg.norm(affine[:3, :3], axis=0)
        if not _np.all(spacing > 0):
            raise DigilapError(1, f"the affine has a zero column: {affine[:3, :3].tolist()}")
        direction = affine[:3, :3] / spacing
        return cls.from_array(data, spacing=spacing, origin=affine[:3, 3],
                              direction=direction)

    @classmethod
    def from_sitk(cls, img: Any) -> "Image":
        """An image from a SimpleITK image, as ``Image.read`` gives for the ``.mha``/``.nrrd``
        file SimpleITK writes: the voxels (SimpleITK's array ``[z, y, x]`` transposed to
        ``[x, y, z]``), ``GetSpacing()``, ``GetOrigin()`` and ``GetDirection()`` (row-major,
        column ``c`` the direction of index axis ``c``) in ITK's physical frame, LPS+
        (millimetres). The frames differ from nibabel's: SimpleITK reports a NIfTI file in
        LPS, nibabel (and ``Image.read`` of the ``.nii``) in RAS, x and y negated."""
        import SimpleITK as sitk
        if img.GetDimension() != 3 or img.GetNumberOfComponentsPerPixel() != 1:
            raise DigilapError(1, "a 3-D scalar SimpleITK image is required")
        data = sitk.GetArrayViewFromImage(img).transpose(2, 1, 0)
        return cls.from_array(data, spacing=img.GetSpacing(), origin=img.GetOrigin(),
                              direction=_np.asarray(img.GetDirection(), dtype=_np.float64))

    def info(self) -> dict:
        """``dict(dims, dtype, spacing, origin, direction)`` (direction 3 × 3)."""
        dims = (_c.c_size_t * 3)()
        dtype = _c.c_int()
        spacing, origin, direction = _np.empty(3), _np.empty(3), _np.empty(9)
        _check(_F["image_info"](self.handle, dims, _c.byref(dtype), _dptr(spacing),
                                _dptr(origin), _dptr(direction)))
        name = {v: k for k, v in _DTYPES.items()}[dtype.value]
        return {"dims": tuple(dims), "dtype": name, "spacing": spacing, "origin": origin,
                "direction": direction.reshape(3, 3)}

    def range(self) -> Tuple[float, float, int]:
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


class Volume(_Handle):
    """A binary volume with its grid step."""

    _kind = "volume"

    @classmethod
    def from_shape(cls, shape: Shape, h: float) -> "Volume":
        """Gauss digitization of ``shape`` at grid step ``h``."""
        v = cls(_new(_F["volume_from_shape"], shape.handle, float(h)))
        v._keep = shape
        return v

    @classmethod
    def from_mask(cls, mask: ArrayLike, h: float = 1.0, spacing: Optional[ArrayLike] = None,
                  origin: Optional[ArrayLike] = None,
                  direction: Optional[ArrayLike] = None) -> "Volume":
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
    def from_image(cls, image: Image,
                   threshold: Optional[Tuple[Optional[float], Optional[float]]] = None,
                   labels: Optional[Sequence[int]] = None) -> Tuple["Volume", int]:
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
    def from_mesh(cls, V: Any, F: Optional[ArrayLike] = None, h: float = 0.0,
                  resolution: int = 0) -> "Volume":
        """Voxelizes the triangle mesh ``V`` (``(n, 3)`` floats) / ``F`` (``(m, 3)`` vertex
        indices), or the trimesh / pyvista mesh ``V`` (``F`` None), by its generalized winding number (≥ ½ inside; holes, flipped or duplicated
        faces allowed): voxel size ``h`` when > 0, else the longest side over ``resolution``
        (0: 256)."""
        v, f = _mesh_arrays(V, F)
        return cls(_new(_F["volume_from_mesh"], _dptr(v), v.shape[0],
                        f.ctypes.data_as(_U32), f.shape[0], int(resolution), float(h)))

    @classmethod
    def from_function(cls, f: Callable[[NDArray[_np.float64]], ArrayLike], lo: ArrayLike,
                      hi: ArrayLike, h: float) -> "Volume":
        """Gauss digitization of a vectorized implicit function over the box ``lo..hi``
        (length units, padded by 2 voxels) at grid step ``h``: voxel ``p`` is inside where
        ``f(h·p) ≤ 0``. ``f`` gets an ``(m, 3)`` read-only float64 array (one row of x of the
        box per call) and returns ``m`` values; an exception it raises stops the call and is
        re-raised. ``O(box)`` evaluations; ``Surface.from_function`` follows the surface."""
        fn = _CallerFunction(f)
        a, b = _vector(lo, 3, "lo"), _vector(hi, 3, "hi")
        out = _P()
        fn.check(_F["volume_from_points_function"](fn.points_fn, None, _dptr(a), _dptr(b),
                                                   float(h), _c.byref(out)))
        return cls(out)

    @classmethod
    def read_vol(cls, path: Union[str, PathLike]) -> "Volume":
        """Reads a DGtal ``.vol`` file (grid step 1)."""
        return cls(_new(_F["volume_read_vol"], str(path).encode()))

    def info(self) -> Tuple[Tuple[int, int, int], int]:
        """``(dims, inside_count)``."""
        dims = (_c.c_size_t * 3)()
        inside = _c.c_size_t()
        _check(_F["volume_info"](self.handle, dims, _c.byref(inside)))
        return tuple(dims), inside.value

    def mask(self) -> NDArray[_np.uint8]:
        """The voxels as a ``uint8`` array indexed ``[x, y, z]`` (1 inside)."""
        (nx, ny, nz), _ = self.info()
        flat = _np.empty(nx * ny * nz, dtype=_np.uint8)
        _check(_F["volume_mask"](self.handle, flat.ctypes.data_as(_c.POINTER(_c.c_uint8)),
                                 flat.size))
        return flat.reshape(nz, ny, nx).transpose(2, 1, 0).copy()

    def grid(self) -> dict:
        """``dict(spacing, origin, direction)`` (direction 3 × 3): where the voxels are."""
        spacing, origin, direction = _np.empty(3), _np.empty(3), _np.empty(9)
        _check(_F["volume_grid"](self.handle, _dptr(spacing), _dptr(origin), _dptr(direction)))
        return {"spacing": spacing, "origin": origin, "direction": direction.reshape(3, 3)}


class Surface(_Handle):
    """The digital surface (boundary surfels) of a volume."""

    _kind = "surface"

    def __init__(self, volume: Optional[Volume], adjacency: str = "interior",
                 _ptr: Any = None) -> None:
        code = {"interior": 0, "exterior": 1}[adjacency]
        super().__init__(_ptr or _new(_F["surface_extract"], volume.handle, code))
        n = _c.c_size_t()
        _check(_F["surface_size"](self.handle, _c.byref(n)))
        self.size = n.value

    @classmethod
    def from_shape(cls, shape: Shape, h: float, adjacency: str = "interior") -> "Surface":
        """The surface of ``shape`` digitized at grid step ``h`` by bricks, without a byte per
        voxel of the box (boxes beyond the 4 GiB voxel limit): the same surfels as
        ``Surface(Volume.from_shape(shape, h))``."""
        code = {"interior": 0, "exterior": 1}[adjacency]
        ptr = _new(_F["surface_from_shape"], shape.handle, float(h), code)
        return cls(None, adjacency, _ptr=ptr)

    @classmethod
    def from_function(cls, f: Callable[[NDArray[_np.float64]], ArrayLike], lo: ArrayLike,
                      hi: ArrayLike, h: float,
                      interval: Optional[Callable[[NDArray[_np.float64], NDArray[_np.float64]],
                                                  Tuple[float, float]]] = None,
                      adjacency: str = "interior") -> "Surface":
        """The surface of a vectorized implicit function digitized by bricks over the box
        ``lo..hi`` (length units, padded by 2 voxels) at grid step ``h`` (inside where
        ``f ≤ 0``): ``f`` gets an ``(m, 3)`` read-only float64 array (at most 64 points per
        call) and returns ``m`` values. ``interval(lo, hi)``, when given, returns certain
        ``(lower, upper)`` bounds of ``f`` over a box (±inf are fine): boxes it proves inside
        or outside are decided whole, so ``f`` is asked only near the surface. An exception
        either raises stops the call and is re-raised; Ctrl-C cancels it."""
        code = {"interior": 0, "exterior": 1}[adjacency]
        fn = _CallerFunction(f, interval)
        a, b = _vector(lo, 3, "lo"), _vector(hi, 3, "hi")
        out = _P()
        fn.check(_F["surface_from_points_function"](fn.points_fn, fn.interval_fn, None,
                                                    _dptr(a), _dptr(b), float(h), code,
                                                    _c.byref(out)))
        return cls(None, adjacency, _ptr=out)

    def voxels(self) -> Tuple[NDArray[_np.int64], NDArray[_np.int64]]:
        """The voxels of each surfel as indices of the volume's box (``[i, j, k]``, as
        ``Volume.mask()``): ``(inner, outer)``, each ``(n, 3)`` int64, the inside voxel and the
        outside one (which may lie one step outside the box: −1 or the dimension). To read
        values of the caller's own image at the surfels."""
        inner = _np.empty((self.size, 3), dtype=_np.int64)
        outer = _np.empty((self.size, 3), dtype=_np.int64)
        p = _c.POINTER(_c.c_int64)
        _check(_F["surface_voxels"](self.handle, inner.ctypes.data_as(p),
                                    outer.ctypes.data_as(p), inner.size))
        return inner, outer

    def _copy3(self, fn, cols=3, dtype=_np.float64, ptr_type=_D):
        out = _np.empty((self.size, cols), dtype=dtype)
        _check(fn(self.handle, out.ctypes.data_as(ptr_type), out.size))
        return out

    def length_scale(self) -> float:
        """The object's length scale ℓ (length units) the default ``t`` and II radius follow:
        ``sqrt(area/4π)``, the area from the surfel faces / 1.5 (about 1 for the unit sphere)."""
        v = _c.c_double()
        _check(_F["surface_length_scale"](self.handle, _c.byref(v)))
        return v.value

    def nearest(self, points: ArrayLike) -> NDArray[_np.uint32]:
        """The surfel nearest to each of ``points`` (``(p, 3)``), as ``(p,)`` uint32 ids."""
        pts = _np.ascontiguousarray(points, dtype=_np.float64).reshape(-1, 3)
        ids = _np.empty(pts.shape[0], dtype=_np.uint32)
        _check(_F["surface_nearest"](self.handle, _dptr(pts), pts.shape[0],
                                     ids.ctypes.data_as(_U32), ids.size))
        return ids

    def centroids(self) -> NDArray[_np.float64]:
        """Surfel centroids, shape ``(n, 3)``."""
        return self._copy3(_F["surface_centroids"])

    def pointel_values_at_surfels(self, values: ArrayLike) -> NDArray[_np.float64]:
        """Values on the pointels (``(p,)`` or ``(p, k)``: the degrees of freedom of the
        ``polygonal`` operator, in ``Operator.points()`` order, e.g. its eigenvectors) carried
        to the surfels, each the mean of its four corners (exact for functions linear on the
        face): ``(n,)`` or ``(n, k)``, ready for ``transfer_to_points``."""
        vals = _np.asarray(values, dtype=_np.float64)
        if vals.ndim not in (1, 2) or vals.shape[0] == 0:
            raise DigilapError(9, f"values must be (p,) or (p, k), got {vals.shape}")
        single = vals.ndim == 1
        fields = vals.reshape(vals.shape[0], -1)
        k = fields.shape[1]
        flat = _np.ascontiguousarray(fields.T).ravel()  # field-major, as the C ABI takes them
        out = _np.empty(k * self.size)
        _check(_F["surface_pointel_values_at_surfels"](self.handle, _dptr(flat), flat.size, k,
                                                       _dptr(out), out.size))
        result = out.reshape(k, self.size).T
        return result[:, 0].copy() if single else result.copy()

    def trivial_normals(self) -> NDArray[_np.float64]:
        """Axis normals, shape ``(n, 3)``."""
        return self._copy3(_F["surface_trivial_normals"])

    def adjacency(self) -> NDArray[_np.uint32]:
        """The 4 neighbours of each surfel (counter-clockwise), shape ``(n, 4)``."""
        return self._copy3(_F["surface_adjacency"], 4, _np.uint32, _U32)

    def at_crossings(self, image: Image,
                     threshold: Tuple[Optional[float], Optional[float]]) -> "Surface":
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

    def __init__(self, surface: Surface) -> None:
        super().__init__(_new(_F["mesh_from_surface"], surface.handle))
        v, t = _c.c_size_t(), _c.c_size_t()
        _check(_F["mesh_size"](self.handle, _c.byref(v), _c.byref(t)))
        self.vertex_count, self.triangle_count = v.value, t.value

    def to_trimesh(self, values: Optional[dict] = None) -> Any:
        """The mesh as a ``trimesh.Trimesh`` (trimesh must be installed), with ``values``
        (``{name: (vertex_count,) or (vertex_count, k) array}``) as ``vertex_attributes``."""
        import trimesh
        mesh = trimesh.Trimesh(self.vertices(), self.triangles(), process=False)
        for name, v in (values or {}).items():
            mesh.vertex_attributes[name] = self._point_values(name, v)
        return mesh

    def to_pyvista(self, values: Optional[dict] = None) -> Any:
        """The mesh as a ``pyvista.PolyData`` (pyvista must be installed), with ``values``
        (``{name: (vertex_count,) or (vertex_count, k) array}``) as point data."""
        import pyvista
        t = self.triangles().astype(_np.int64)
        faces = _np.hstack([_np.full((t.shape[0], 1), 3, dtype=_np.int64), t]).ravel()
        mesh = pyvista.PolyData(self.vertices(), faces)
        for name, v in (values or {}).items():
            mesh.point_data[name] = self._point_values(name, v)
        return mesh

    def _point_values(self, name: str, values: ArrayLike) -> NDArray:
        a = _np.asarray(values)
        if a.shape[:1] != (self.vertex_count,):
            raise DigilapError(9, f"values {name!r} have shape {a.shape}, "
                                  f"({self.vertex_count}, …) required")
        return a

    def vertices(self) -> NDArray[_np.float64]:
        """Vertex positions (length units), shape ``(vertex_count, 3)``."""
        out = _np.empty((self.vertex_count, 3))
        _check(_F["mesh_vertices"](self.handle, _dptr(out), out.size))
        return out

    def triangles(self) -> NDArray[_np.uint32]:
        """Vertex indices of each triangle (counter-clockwise seen from outside), shape
        ``(triangle_count, 3)``."""
        out = _np.empty((self.triangle_count, 3), dtype=_np.uint32)
        _check(_F["mesh_triangles"](self.handle, out.ctypes.data_as(_U32), out.size))
        return out


class Normals(_Handle):
    """A unit normal per surfel."""

    _kind = "normals"

    @classmethod
    def from_image_gradient(cls, surface: Surface, image: Image) -> "Normals":
        """Normals from ``image``'s grey-level gradient (the surface must come from a volume of
        it); most accurate on float images."""
        n = cls(_new(_F["normals_from_image_gradient"], surface.handle, image.handle))
        n.size = surface.size
        return n

    @classmethod
    def estimate(cls, surface: Surface, estimator: str = "ii", radius: float = 0.0,
                 shape: Optional[Shape] = None) -> "Normals":
        """``estimator``: ``"trivial"``, ``"exact"`` (needs ``shape``) or ``"ii"``
        (``radius`` in length units; ≤ 0: DGtal's default)."""
        code = {"trivial": 0, "exact": 1, "ii": 2}[estimator]
        n = cls(_new(_F["normals_estimate"], surface.handle, code, float(radius),
                     shape.handle if shape else None))
        n.size = surface.size
        return n

    @classmethod
    def from_array(cls, surface: Optional[Surface], normals: ArrayLike) -> "Normals":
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

    def values(self) -> NDArray[_np.float64]:
        """The unit normals, shape ``(n, 3)``."""
        out = _np.empty((self.size, 3))
        _check(_F["normals_copy"](self.handle, _dptr(out), out.size))
        return out


class Measures(_Handle):
    """Surfel measures ``μ = h²·|n·n_trivial|``."""

    _kind = "measures"

    def __init__(self, surface: Surface, normals: Normals) -> None:
        super().__init__(_new(_F["measures_new"], surface.handle, normals.handle))
        self.size = surface.size

    def values(self) -> NDArray[_np.float64]:
        """The measures μ (area units; ``Σμ`` is the surface's area), shape ``(n,)``."""
        out = _np.empty(self.size)
        _check(_F["measures_copy"](self.handle, _dptr(out), out.size))
        return out
