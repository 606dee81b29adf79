"""digilap for Python: a ctypes binding over the C ABI (include/digilap.h), numpy in and out.

``pip install .`` (from the repository root) builds the C library and installs it inside the
package (``digilap/_lib/``). The library is opened from ``DIGILAP_LIBRARY`` (a path) if set, else
from inside the package, else from ``target/release`` of a source tree, else by the system loader
(``libdigilap.so.0.<minor>``, an installed prefix); ``import digilap`` raises ImportError naming
every path tried when none loads, or when the library's ABI version is not the package's.
``digilap.__version__`` is the package's version, ``digilap.library_path`` the library opened.
Every failing call raises :class:`DigilapError` with the C status and the library's message.
Conventions are the library's: Laplacians ``Δ = div ∇`` (``L·1 = 0``), eigenvalues of ``−L``
increasing, eigenvectors M-orthonormal (``xᵀ diag(w) x = 1``).
"""

from ._native import DigilapError, __version__, library_path, version
from .context import Context
from .geometry import Image, Measures, Mesh, Normals, Shape, Surface, Volume
from .operators import (AccuracyWarning, Operator, eigenpairs, heat_eigenvalue_bias,
                        transfer_to_points, transfer_to_surface)
from .descriptors import Eigenpairs, ShapeDNA, Structure, aseg_structures, shape_dna

__all__ = [
    "DigilapError", "__version__", "library_path", "version", "Shape", "Image", "Volume", "Surface", "Mesh", "Normals",
    "Measures", "Operator", "eigenpairs", "Context", "transfer_to_points", "transfer_to_surface",
    "Eigenpairs", "ShapeDNA", "Structure", "aseg_structures", "shape_dna", "AccuracyWarning",
    "heat_eigenvalue_bias",
]
