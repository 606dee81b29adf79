"""pytest for array arguments: any array-like (lists, memoryviews, other dtypes, Fortran
order, non-contiguous views) gives what the float64 C-contiguous array gives; that one is
passed as it is (no copy)."""

import numpy as np
import pytest

import digilap
from digilap import _native


@pytest.fixture(scope="module")
def heat():
    shape = digilap.Shape("sphere")
    surface = digilap.Surface(digilap.Volume.from_shape(shape, 0.2))
    mu = digilap.Measures(surface, digilap.Normals.estimate(surface, "exact", shape=shape))
    return surface, digilap.Operator(surface, "heat", measures=mu)


def test_every_array_like_gives_the_same_result(heat):
    surface, op = heat
    z = np.ascontiguousarray(surface.centroids()[:, 2])
    expected = op.apply(z)
    wide = np.stack([z, z], axis=1)  # column 0 is a strided view
    for like in [z.tolist(), tuple(z), memoryview(z), wide[:, 0], np.asfortranarray(z)]:
        assert np.array_equal(op.apply(like), expected)
    # Other dtypes are converted once (float32 rounds z first).
    assert np.allclose(op.apply(z.astype(np.float32)), op.apply(z.astype(np.float32).astype(float)))
    points = surface.centroids()[:5]
    ids = surface.nearest(points)
    assert np.array_equal(surface.nearest(points.tolist()), ids)
    assert np.array_equal(surface.nearest(np.asfortranarray(points)), ids)
    assert np.array_equal(ids, np.arange(5))


def test_float64_c_contiguous_input_is_passed_without_a_copy():
    a = np.linspace(0.0, 1.0, 12)
    assert _native._vector(a) is a or np.shares_memory(_native._vector(a), a)
    assert not np.shares_memory(_native._vector(a.astype(np.float32)), a)


def test_wrong_lengths_are_errors_naming_both(heat):
    _, op = heat
    with pytest.raises(digilap.DigilapError, match=f"{op.size - 1} values, {op.size} required"):
        op.apply(np.zeros(op.size - 1))


def test_masks_and_images_take_any_integer_or_bool_array():
    i, j, k = np.indices((12, 12, 12))
    ball = (i - 5.5) ** 2 + (j - 5.5) ** 2 + (k - 5.5) ** 2 <= 16
    counts = {digilap.Volume.from_mask(m).info()[1]
              for m in [ball, ball.astype(np.uint8), ball.astype(np.int64),
                        np.asfortranarray(ball.astype(np.float32)), ball.tolist()]}
    assert counts == {int(ball.sum())}
    images = [digilap.Image.from_array(a) for a in
              [ball.astype(np.int64) * 17, (ball * 17).astype(">i4"), ball]]
    assert [im.info()["dtype"] for im in images] == ["i32", "i32", "u8"]
    with pytest.raises(digilap.DigilapError, match="outside the range"):
        digilap.Image.from_array(np.full((2, 2, 2), 2**40, dtype=np.int64))
