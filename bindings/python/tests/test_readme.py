"""The README's Python example runs as written, on a label map written by nibabel (label 17:
a ball of radius 10 mm at 1 mm), and gives the sphere's spectrum. Skipped without nibabel,
unless ``DIGILAP_REQUIRE_NIBABEL=1``."""

import os
import re
from pathlib import Path

import numpy as np
import pytest

if os.environ.get("DIGILAP_REQUIRE_NIBABEL") == "1":
    import nibabel as nib
else:
    nib = pytest.importorskip("nibabel")

README = Path(__file__).resolve().parents[3] / "README.md"


def test_the_readme_python_example_runs_and_gives_the_spheres_spectrum(tmp_path, monkeypatch):
    code = re.search(r"\*\*Python\*\*.*?```python\n(.*?)```", README.read_text(), re.S).group(1)
    assert 'Image.read("labels.nii.gz")' in code
    i, j, k = np.indices((32, 32, 32))
    labels = np.where((i - 15.5) ** 2 + (j - 15.5) ** 2 + (k - 15.5) ** 2 <= 100, 17, 0)
    nib.save(nib.Nifti1Image(labels.astype(np.int16), np.eye(4)), str(tmp_path / "labels.nii.gz"))
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(compile(code, str(README), "exec"), scope)
    values, vectors, residual = scope["values"], scope["vectors"], scope["residual"]
    n = scope["surface"].size
    p = scope["poly"].size  # the pointels: two more than the surfels on a sphere
    assert p == n + 2
    assert values.shape == (50,) and vectors.shape == (p, 50) and residual < 1e-6
    assert scope["count"] == int((labels == 17).sum())
    # λ_l = l(l+1)/r² on a ball of radius 10: λ1..λ3 = 0.02, λ4..λ8 = 0.06 (polygonal within
    # 2 % there), λ0 = 0.
    assert abs(values[0]) < 1e-8
    assert np.all(np.abs(values[1:4] / 0.02 - 1) < 0.02), values[:4]
    assert np.all(np.abs(values[4:9] / 0.06 - 1) < 0.02), values[4:9]
    assert scope["lu"].shape == (n,)
    # The structure's ShapeDNA by the default (polygonal) operator: within 2 % of 0.02, and
    # BrainPrint's table written.
    hippocampus = scope["dna"]["Left-Hippocampus"]
    assert np.all(np.abs(hippocampus.eigenvalues[1:4] / 0.02 - 1) < 0.02), hippocampus.eigenvalues[:4]
    assert (tmp_path / "dna" / "sub-01.brainprint.csv").exists()
