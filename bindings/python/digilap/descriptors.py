"""Shape descriptors: ShapeDNA spectra of every structure of a label map and of a subject's
cortical surfaces in BrainPrint's layout (``shape_dna``), and the heat and wave kernel signatures of eigenpairs (``Eigenpairs``).

Units are the image's (mm for FreeSurfer): areas mm², volumes mm³, eigenvalues mm⁻² (of
``−Δ``, ascending, the first ≈ 0, as LaPy and BrainPrint list them).
"""

from __future__ import annotations

from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

from numpy.typing import ArrayLike, NDArray

from ._native import *  # noqa: F401,F403 (the binding's internals)
from .geometry import Image
from .operators import Operator, _KINDS, _warn_heat_bias

# These tables mirror include/digilap.h; crates/digilap-capi/tests/abi.rs fails when they differ.
_COMPONENTS = {"largest": 0, "all": 1}
_NORMALIZATIONS = {"none": 0, "surface": 1, "volume": 2, "geometry": 3}
_MASS = {"consistent": 0, "lumped": 1}


class Eigenpairs(_Handle):
    """Eigenpairs of ``(−M·L)x = λMx``: ``values`` (k,) ascending (length⁻²), ``vectors``
    (n, k) M-orthonormal (``xᵀ diag(weights) x = 1``), and their kernel signatures."""

    _kind = "eigenpairs"

    @classmethod
    def compute(cls, op: Operator, k: int, dense: bool = False,
                tolerance: float = 1e-10) -> "Eigenpairs":
        """The first ``k`` pairs of ``op`` (block Krylov; ``dense``: dense diagonalisation);
        an ``AccuracyWarning`` when ``op`` is a heat operator whose ``t`` is too large for them
        (as ``eigenpairs``)."""
        pairs = cls(_new(_F["eigenpairs_compute"], op.handle, int(k), int(bool(dense)),
                         float(tolerance)))
        _warn_heat_bias(op, pairs.values)
        return pairs

    def _info(self):
        k, n, res = _c.c_size_t(), _c.c_size_t(), _c.c_double()
        _check(_F["eigenpairs_info"](self.handle, _c.byref(k), _c.byref(n), _c.byref(res)))
        return k.value, n.value, res.value

    @property
    def values(self) -> NDArray[_np.float64]:
        """Eigenvalues ``λ_0 ≤ … ≤ λ_{k−1}`` of ``−L`` (length⁻²), shape (k,)."""
        k, _, _ = self._info()
        values = _np.empty(k)
        _check(_F["eigenpairs_values"](self.handle, _dptr(values), k))
        return values

    @property
    def vectors(self) -> NDArray[_np.float64]:
        """Eigenvectors as columns, shape (n, k), M-orthonormal."""
        k, n, _ = self._info()
        vectors = _np.empty((k, n))
        for i in range(k):
            _check(_F["eigenpairs_vector"](self.handle, i, _dptr(vectors[i]), n))
        return vectors.T.copy()

    @property
    def residual_max(self) -> float:
        """The largest residual ``‖Lx + λx‖_M``."""
        return self._info()[2]

    def heat_times(self, count: int = 16) -> NDArray[_np.float64]:
        """``count`` times (length²) geometric from ``4 ln10/λ_max`` to ``4 ln10/λ_1``."""
        times = _np.empty(int(count))
        _check(_F["heat_times_default"](self.handle, int(count), _dptr(times), times.size))
        return times

    def heat_kernel_signature(self, times: Union[int, ArrayLike] = 16, scaled: bool = False
                              ) -> Tuple[NDArray[_np.float64], NDArray[_np.float64]]:
        """``(times, hks)``: ``HKS(x, t) = Σᵢ e^(−λᵢt) φᵢ(x)²`` (length⁻²) at each degree of
        freedom ``x`` and time (an int: that many standard times, ``heat_times``), shape
        (n, len(times)); ``scaled`` divides by the heat trace ``Σᵢ e^(−λᵢt)``."""
        t = self.heat_times(times) if isinstance(times, int) else _vector(times, name="times")
        _, n, _ = self._info()
        out = _np.empty(t.size * n)
        _check(_F["heat_kernel_signature"](self.handle, _dptr(t), t.size, int(bool(scaled)),
                                           _dptr(out), out.size))
        return t, out.reshape(t.size, n).T.copy()

    def wave_energies(self, count: int = 16) -> Tuple[NDArray[_np.float64], float]:
        """``(energies, sigma)``: ``count`` log-eigenvalue energies and the band width σ =
        7·(log λ_max − log λ_1)/count (energies from ``log λ_1 + 2σ`` to ``log λ_max − 2σ``)."""
        energies, sigma = _np.empty(int(count)), _c.c_double()
        _check(_F["wave_energies_default"](self.handle, int(count), _dptr(energies),
                                           energies.size, _c.byref(sigma)))
        return energies, sigma.value

    def wave_kernel_signature(self, energies: Union[int, ArrayLike] = 16,
                              sigma: Optional[float] = None
                              ) -> Tuple[NDArray[_np.float64], float, NDArray[_np.float64]]:
        """``(energies, sigma, wks)``: ``WKS(x, e) = Σᵢ φᵢ(x)² g(e − log λᵢ)/Σᵢ g(e − log λᵢ)``
        (``g`` a Gaussian of width σ; ``Σₓ Mₓ·WKS(x, e) = 1``), shape (n, len(energies));
        an int asks for that many standard energies (and their σ unless given)."""
        if isinstance(energies, int):
            e, default_sigma = self.wave_energies(energies)
            sigma = default_sigma if sigma is None else sigma
        else:
            e = _vector(energies, name="energies")
            if sigma is None:
                raise ValueError("sigma is needed with explicit energies")
        _, n, _ = self._info()
        out = _np.empty(e.size * n)
        _check(_F["wave_kernel_signature"](self.handle, _dptr(e), e.size, float(sigma),
                                           _dptr(out), out.size))
        return e, float(sigma), out.reshape(e.size, n).T.copy()


def aseg_structures() -> Dict[str, Tuple[int, ...]]:
    """BrainPrint's structures of a FreeSurfer ``aseg`` segmentation, ``{name: label ids}``,
    in its order (from the library)."""
    count = _c.c_size_t()
    _check(_F["shape_dna_aseg_count"](_c.byref(count)))
    out = {}
    for i in range(count.value):
        name, labels, n = _c.c_char_p(), _c.POINTER(_c.c_int64)(), _c.c_size_t()
        _check(_F["shape_dna_aseg"](i, _c.byref(name), _c.byref(labels), _c.byref(n)))
        out[name.value.decode()] = tuple(labels[j] for j in range(n.value))
    return out


@dataclass
class Structure:
    """One structure's descriptor. NaN values and ``error`` set when it could not be computed
    (absent labels, too small, no convergence)."""

    name: str
    voxels: int
    components: int
    surfels: int
    area: float
    volume: float
    eigenvalues: NDArray[_np.float64]
    error: Optional[str]
    eigenpairs: Optional[Eigenpairs]


def _structure_list(structures):
    if structures == "aseg":
        return list(aseg_structures().items())
    if isinstance(structures, Mapping):
        items = list(structures.items())
    else:
        items = list(structures)
    out = []
    for name, labels in items:
        ids = (int(labels),) if _np.ndim(labels) == 0 else tuple(int(v) for v in labels)
        out.append((str(name), ids))
    return out


class ShapeDNA(_Handle):
    """The descriptors of a label map's structures (``shape_dna``): ``structures`` in the order
    asked, ``k`` eigenvalues each."""

    _kind = "shape_dna"

    def __init__(self, ptr: Any, eigenvectors: bool) -> None:
        super().__init__(ptr)
        count, k = _c.c_size_t(), _c.c_size_t()
        _check(_F["shape_dna_info"](ptr, _c.byref(count), _c.byref(k)))
        self.k = k.value
        self.structures: List[Structure] = [self._row(i, eigenvectors) for i in range(count.value)]

    def _row(self, i, eigenvectors):
        name, error = _c.c_char_p(), _c.c_char_p()
        _check(_F["shape_dna_name"](self.handle, i, _c.byref(name), _c.byref(error)))
        voxels, components, surfels = _c.c_size_t(), _c.c_size_t(), _c.c_size_t()
        area, volume = _c.c_double(), _c.c_double()
        _check(_F["shape_dna_measures"](self.handle, i, _c.byref(voxels), _c.byref(components),
                                        _c.byref(surfels), _c.byref(area), _c.byref(volume)))
        values = _np.empty(self.k)
        _check(_F["shape_dna_eigenvalues"](self.handle, i, _dptr(values), values.size))
        pairs = None
        if eigenvectors and error.value is None:
            pairs = Eigenpairs(_new(_F["shape_dna_eigenpairs"], self.handle, i))
        return Structure(name.value.decode(), voxels.value, components.value, surfels.value,
                         area.value, volume.value, values,
                         None if error.value is None else error.value.decode(), pairs)

    def __getitem__(self, name: str) -> Structure:
        for s in self.structures:
            if s.name == name:
                return s
        raise KeyError(name)

    @property
    def failed(self) -> List[str]:
        """Names of the structures that could not be described."""
        return [s.name for s in self.structures if s.error is not None]

    def table(self, normalize: str = "none", reweight: bool = False
              ) -> Dict[str, NDArray[_np.float64]]:
        """BrainPrint's columns, ``{name: [area, volume, ev0, …]}``, names sorted, eigenvalues
        normalized (LaPy's ``none``, ``surface``: λ·A, ``volume``: λ·V^(2/3), ``geometry``:
        surface) and, with ``reweight``, divided by their 1-based index."""
        if normalize not in _NORMALIZATIONS:
            raise ValueError(f"normalize must be one of {sorted(_NORMALIZATIONS)}")
        out = {}
        for s in sorted(self.structures, key=lambda s: s.name):
            ev = s.eigenvalues.copy()
            if normalize in ("surface", "geometry"):
                ev *= s.area
            elif normalize == "volume":
                ev *= s.volume ** (2.0 / 3.0)
            if reweight:
                ev /= _np.arange(1, ev.size + 1)
            out[s.name] = _np.concatenate([[s.area, s.volume], ev])
        return out

    def write_brainprint(self, folder: Union[str, PathLike], subject: str,
                         normalize: str = "none", reweight: bool = False) -> List[Path]:
        """Writes BrainPrint's files into ``folder``: ``<subject>.brainprint.csv`` (columns the
        structures sorted, rows area, volume, ev0 …; NaN for a failure), the Left/Right
        ``<subject>.brainprint.asymmetry.csv`` and, for kept eigenvectors,
        ``eigenvectors/<subject>.brainprint.evecs-<name>.csv``; each written whole (temporary
        name, then renamed). Returns the paths written."""
        if normalize not in _NORMALIZATIONS:
            raise ValueError(f"normalize must be one of {sorted(_NORMALIZATIONS)}")
        _check(_F["shape_dna_write_brainprint"](self.handle, str(folder).encode(),
                                                str(subject).encode(), _NORMALIZATIONS[normalize],
                                                int(bool(reweight))))
        folder = Path(folder)
        paths = [folder / f"{subject}.brainprint.csv"]
        asym = folder / f"{subject}.brainprint.asymmetry.csv"
        if asym.exists():
            paths.append(asym)
        paths += [folder / "eigenvectors" / f"{subject}.brainprint.evecs-{s.name}.csv"
                  for s in self.structures if s.eigenpairs is not None]
        return paths


class _Rows(_Handle):
    """A ``digilap_shape_dna`` handle between two appending calls."""

    _kind = "shape_dna"


def _mesh_inputs(meshes):
    """Names and C arrays of ``{name: (V, F) or mesh object}``; the arrays are returned too,
    so that they outlive the call."""
    items = list(meshes.items()) if isinstance(meshes, Mapping) else list(meshes)
    if not items:
        raise ValueError("meshes is empty")
    names, arrays = [], []
    for name, mesh in items:
        v, f = _mesh_arrays(*mesh) if isinstance(mesh, (tuple, list)) else _mesh_arrays(mesh)
        names.append(str(name).encode())
        arrays.append((v, f))
    n = len(items)
    c_names = (_c.c_char_p * n)(*names)
    c_vertices = (_D * n)(*[_dptr(v) for v, _ in arrays])
    c_vertex_counts = (_c.c_size_t * n)(*[v.shape[0] for v, _ in arrays])
    c_triangles = (_U32 * n)(*[f.ctypes.data_as(_U32) for _, f in arrays])
    c_triangle_counts = (_c.c_size_t * n)(*[f.shape[0] for _, f in arrays])
    return n, (c_names, c_vertices, c_vertex_counts, c_triangles, c_triangle_counts), arrays


def shape_dna(image: Union[Image, str, PathLike, Any, None] = None,
              structures: Union[str, Mapping[str, Union[int, Sequence[int]]],
                                Sequence[Tuple[str, Union[int, Sequence[int]]]]] = "aseg",
              k: int = 50, operator: str = "polygonal", components: str = "largest",
              eigenvectors: bool = False, tolerance: float = 1e-10, *,
              surfaces: Union[str, PathLike, None] = None,
              meshes: Optional[Mapping[str, Any]] = None,
              mass: str = "consistent") -> ShapeDNA:
    """The ShapeDNA descriptor of every structure of a label map, of a FreeSurfer subject's
    cortical surfaces and of the caller's meshes, in one table (rows in that order).

    Label map ``image`` (an ``Image``, a path such as ``aseg.mgz`` or ``.nii.gz``, or a nibabel
    image; optional when ``surfaces`` or ``meshes`` is given): each structure's digital surface
    (the largest connected component by default, as BrainPrint), area (length²), enclosed volume
    (length³) and first ``k`` eigenvalues (length⁻², of −Δ, ascending, the first ≈ 0) by
    ``operator`` (default ``polygonal``, the most accurate for spectra). ``structures``:
    ``"aseg"`` (BrainPrint's 25), ``{name: label or labels}`` or ``[(name, labels), …]``.

    ``surfaces``: a FreeSurfer subject directory (or its ``surf`` folder) whose ``lh.white``,
    ``rh.white``, ``lh.pial``, ``rh.pial`` become the rows ``lh-white-2d`` … (BrainPrint's
    names); a missing file gives a NaN row with its message. ``meshes``: ``{name: (V, F)}``
    (``V`` (n, 3) float, ``F`` (m, 3) vertex indices) or ``{name: trimesh/pyvista mesh}``. Both
    use linear FEM, ``K x = λ B x``, with ``B`` the ``mass`` matrix: ``"consistent"`` (LaPy's
    and BrainPrint's default) or ``"lumped"``; a mesh's volume is NaN unless it is closed.

    Structures run in parallel on the current context's threads; one that fails is kept with
    NaN values and its ``error``. Raises ``DigilapError`` for a usage error (an unreadable
    image, a directory without any surface, a repeated name)."""
    if image is None and surfaces is None and meshes is None:
        raise ValueError("nothing to describe: give an image, surfaces or meshes")
    if components not in _COMPONENTS:
        raise ValueError(f"components must be one of {sorted(_COMPONENTS)}")
    if operator not in _KINDS:
        raise ValueError(f"operator must be one of {sorted(_KINDS)}")
    if mass not in _MASS:
        raise ValueError(f"mass must be one of {sorted(_MASS)}")
    options = _ShapeDnaOptions()
    _check(_F["shape_dna_options_default"](_c.byref(options), _c.sizeof(options)))
    options.k = int(k)
    options.tolerance = float(tolerance)
    options.operator_kind = _KINDS[operator]
    options.components = _COMPONENTS[components]
    options.eigenvectors = int(bool(eigenvectors))
    options.mass = _MASS[mass]
    rows: Optional[_Rows] = None
    if image is not None:
        if isinstance(image, (str, PathLike)):
            image = Image.read(image)
        elif not isinstance(image, Image):
            image = Image.from_nibabel(image)
        items = _structure_list(structures)
        count = len(items)
        names = (_c.c_char_p * max(count, 1))(*[n.encode() for n, _ in items])
        flat = [label for _, labels in items for label in labels]
        labels = (_c.c_int64 * max(len(flat), 1))(*flat)
        counts = (_c.c_size_t * max(count, 1))(*[len(l) for _, l in items])
        rows = _Rows(_new(_F["shape_dna_compute"], image.handle, count, names, labels, counts,
                          _c.byref(options)))
    if surfaces is not None:
        rows = _Rows(_new(_F["shape_dna_compute_surfaces"], rows and rows.handle,
                          str(surfaces).encode(), _c.byref(options)))
    if meshes is not None:
        n, c_arrays, _keep = _mesh_inputs(meshes)
        rows = _Rows(_new(_F["shape_dna_compute_meshes"], rows and rows.handle, n, *c_arrays,
                          _c.byref(options)))
    ptr, rows._ptr = rows._ptr, None  # the table takes the handle over
    return ShapeDNA(ptr, bool(eigenvectors))
