"""digilap for Python: a ctypes binding over the C ABI (include/digilap.h), numpy in and out.

The shared library is found through ``DIGILAP_LIBRARY`` (a path), else next to this package,
else in ``target/release`` of the source tree, else by the system loader (``libdigilap.so.0.2``).
Every failing call raises :class:`DigilapError` with the C status and the library's message.
Conventions are the library's: Laplacians ``Δ = div ∇`` (``L·1 = 0``), eigenvalues of ``−L``
increasing, eigenvectors M-orthonormal (``xᵀ diag(w) x = 1``).
"""

from ._native import DigilapError, version
from .context import Context
from .geometry import Image, Measures, Mesh, Normals, Shape, Surface, Volume
from .operators import Operator, eigenpairs, transfer_to_points, transfer_to_surface

__all__ = [
    "DigilapError", "version", "Shape", "Image", "Volume", "Surface", "Mesh", "Normals",
    "Measures", "Operator", "eigenpairs", "Context", "transfer_to_points", "transfer_to_surface",
]
