"""digilap's intrinsic Delaunay Laplacian against an independent one: robust-laplacian
(Sharp & Crane's tufted intrinsic Delaunay Laplacian, geometry-central), without mollification,
on the same dual meshes. On a manifold mesh the tufted cover gives the intrinsic Delaunay
Laplacian itself, so the matrices must agree entry by entry.

Needs the `digilap` binary (DIGILAP_BIN), numpy, scipy and robust-laplacian; skipped without
robust-laplacian unless DIGILAP_REQUIRE_INDEPENDENT=1 (CI)."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

try:
    import robust_laplacian
    import scipy.io
except ImportError:  # pragma: no cover
    if os.environ.get("DIGILAP_REQUIRE_INDEPENDENT") == "1":
        raise
    pytest.skip("robust-laplacian or scipy missing", allow_module_level=True)

BIN = os.environ.get("DIGILAP_BIN", str(Path(__file__).resolve().parents[2] / "target/debug/digilap"))


def read_off(path):
    lines = Path(path).read_text().split("\n")
    nv, nf, _ = map(int, lines[1].split())
    v = np.array([[float(x) for x in lines[2 + i].split()] for i in range(nv)])
    f = np.array([[int(x) for x in lines[2 + nv + i].split()[1:4]] for i in range(nf)])
    return v, f


@pytest.mark.parametrize("shape,h", [("sphere", 0.2), ("sphere", 0.1), ("torus:R=1,r=0.4", 0.1)])
def test_entry_by_entry(tmp_path, shape, h):
    subprocess.run([BIN, "matrix", "--shape", shape, "--h", str(h), "--operator",
                    "intrinsic-delaunay", "--out", tmp_path / "L.mtx", "--mass",
                    tmp_path / "M.mtx", "--dual-mesh", tmp_path / "mesh.off"], check=True,
                   capture_output=True)
    v, f = read_off(tmp_path / "mesh.off")
    ours = scipy.io.mmread(tmp_path / "L.mtx").tocsr()
    w = scipy.io.mmread(tmp_path / "M.mtx").diagonal()
    L, M = robust_laplacian.mesh_laplacian(v, f, mollify_factor=0.0)
    # robust-laplacian: L = −(stiffness) (PSD), M = lumped barycentric areas of the intrinsic
    # triangulation; digilap: the strong form with weights w, so diag(w)·L_ours = −L.
    assert np.abs(M.diagonal() - w).max() <= 1e-12 * w.max()
    weak = scipy.sparse.diags(w) @ ours
    reference = -L.tocsr()
    scale = abs(reference).max()
    diff = abs(weak - reference).max()
    assert diff <= 1e-9 * scale, f"{shape}: max |diff| {diff:.3e} (scale {scale:.3e})"
    # The cotan Laplacian of the same mesh differs (the flips matter).
    subprocess.run([BIN, "matrix", "--shape", shape, "--h", str(h), "--operator", "cotan",
                    "--out", tmp_path / "C.mtx"], check=True, capture_output=True)
    cot = scipy.io.mmread(tmp_path / "C.mtx").tocsr()
    cweak = scipy.sparse.diags(w) @ cot
    assert abs(cweak - reference).max() > 1e-3 * scale
