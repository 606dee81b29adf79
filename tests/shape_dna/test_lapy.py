"""digilap's default spectral operator against LaPy (BrainPrint's route) on a ball of radius 20 mm
written by nibabel at 1 mm and at (1, 1, 1.5) mm, both against the sphere's exact eigenvalues (accuracy.py).
DIGILAP_REQUIRE_LAPY=1 (CI) turns a missing lapy/scikit-image into a failure."""

import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))
import accuracy  # noqa: E402

BIN = os.environ.get("DIGILAP_BIN", "target/release/digilap")


def require(module):
    try:
        return __import__(module)
    except ImportError:
        if os.environ.get("DIGILAP_REQUIRE_LAPY") == "1":
            raise
        pytest.skip(f"{module} is not installed")


@pytest.mark.parametrize("spacing, max_error", [((1.0, 1.0, 1.0), 0.01), ((1.0, 1.0, 1.5), 0.015)])
def test_the_default_operator_beats_lapy_on_the_ball(tmp_path, spacing, max_error):
    require("lapy")
    require("skimage")
    k, radius = 50, 20.0
    exact = accuracy.exact_sphere(radius, k)
    image = str(tmp_path / "ball.nii.gz")
    labels = accuracy.ball_map(radius, image, spacing)
    accuracy.STRUCTURES = str(tmp_path / "structures.tsv")
    with open(accuracy.STRUCTURES, "w") as f:
        f.write("ball\t17\n")
    # The shape-dna default operator (no --operator): polygonal.
    default, _ = accuracy.digilap_row(BIN, image, None, k)
    mean, worst = accuracy.errors(default, exact)
    lapy = accuracy.lapy_rows(labels, k, spacing)
    lapy_mean, _ = accuracy.errors(lapy["lapy (marching cubes)"][0], exact)
    smooth_mean, _ = accuracy.errors(lapy["lapy (marching cubes, smooth_(3))"][0], exact)
    assert mean <= 0.005, f"digilap mean error {mean:.4f}"
    assert worst <= max_error, f"digilap max error {worst:.4f}"
    assert mean < lapy_mean and mean < smooth_mean, (mean, lapy_mean, smooth_mean)
