"""Spectra of implicit shapes digitized into label maps, digilap against BrainPrint's route,
both against an independent reference, in the same run.

    python3 tests/shape_dna/shapes.py [--shapes ball,ellipsoid,torus,peanut]
        [--spacings 1,1,1:1,1,1.5] [--k 50] [--fine 3] [--digilap target/release/digilap]
        [--json]

Each shape is an implicit function f (inside where f ≤ 0, lengths in mm). nibabel writes the
label map of the voxel centres inside at each spacing; `digilap shape-dna` computes its
spectrum (its default operator, polygonal, and cotan); LaPy computes BrainPrint's route on the
same mask (scikit-image marching cubes at 0.5, `Solver(lump=False).eigs`, raw and after
`smooth_(3)`). The reference is LaPy's linear FEM on a marching-cubes mesh of f itself, sampled
`--fine` times finer than 1 mm (its vertices placed by f's values, not by the mask): an
independent code on a surface much closer to the shape than either digitization. For the ball
the exact l(l+1)/R² is the reference and the fine mesh's own error is reported. Errors are
relative over λ1 … λ(k−1). Needs nibabel, lapy and scikit-image.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import nibabel as nib

sys.path.insert(0, os.path.dirname(__file__))
import accuracy  # noqa: E402

# name → (f(x, y, z) on arrays, half extent of its bounding box in mm, exact spectrum or None)
SHAPES = {
    "ball": (lambda x, y, z: np.sqrt(x**2 + y**2 + z**2) - 20.0, 20.0,
             lambda k: accuracy.exact_sphere(20.0, k)),
    "ellipsoid": (lambda x, y, z: np.sqrt((x / 24.0) ** 2 + (y / 16.0) ** 2 + (z / 12.0) ** 2) - 1.0,
                  24.0, None),
    "torus": (lambda x, y, z: np.sqrt((np.sqrt(x**2 + y**2) - 18.0) ** 2 + z**2) - 7.0, 25.0, None),
    # A Cassini surface of revolution (foci ±14 mm on x, product 15²): a peanut, concave at its
    # waist (radius 5.4 mm against 8.0 mm at the lobes).
    "peanut": (lambda x, y, z: np.sqrt(np.sqrt(((x - 14.0) ** 2 + y**2 + z**2)
                                               * ((x + 14.0) ** 2 + y**2 + z**2))) - 15.0,
               21.0, None),
}
OFFSET = np.array([0.31, -0.17, 0.23])  # the shape's centre off the lattice


def label_map(shape, spacing, path):
    """The mask of the voxel centres inside `shape` at `spacing` (mm), label 17, written by
    nibabel to `path`; returns the labels."""
    f, extent, _ = SHAPES[shape]
    spacing = np.asarray(spacing, dtype=float)
    n = [int(2 * extent / s + 8) for s in spacing]
    centre = np.array(n) * spacing / 2 + OFFSET
    idx = np.indices(n).astype(float)
    x, y, z = (idx[a] * spacing[a] - centre[a] for a in range(3))
    labels = (f(x, y, z) <= 0).astype(np.int32) * 17
    nib.save(nib.Nifti1Image(labels, np.diag([*spacing, 1.0])), path)
    return labels


def reference(shape, k, fine):
    """LaPy's spectrum on the marching-cubes mesh of f sampled at 1/fine mm, and its vertex
    count."""
    from lapy import Solver, TriaMesh
    from skimage.measure import marching_cubes

    f, extent, _ = SHAPES[shape]
    h = 1.0 / fine
    axis = np.arange(-extent - 2, extent + 2 + h, h)
    x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
    v, t, _, _ = marching_cubes(f(x, y, z).astype(np.float64), level=0.0, spacing=(h, h, h),
                                allow_degenerate=False)
    values, _ = Solver(TriaMesh(v, t), lump=False).eigs(k=k)
    return np.asarray(values), len(v)


def compare(shape, spacings, k, fine, binary, work):
    """Rows {shape, spacing, method, mean, max, seconds} for one shape."""
    _, _, exact = SHAPES[shape]
    start = time.perf_counter()
    fine_values, fine_vertices = reference(shape, k, fine)
    fine_seconds = time.perf_counter() - start
    ref = exact(k) if exact else fine_values
    rows = []
    if exact:
        mean, worst = accuracy.errors(fine_values, ref)
        rows.append({"shape": shape, "spacing": "-", "method": f"LaPy, f's mesh at {1 / fine:.2g} mm "
                     f"({fine_vertices} vertices)", "mean": mean, "max": worst,
                     "seconds": fine_seconds})
    accuracy.STRUCTURES = os.path.join(work, "structures.tsv")
    with open(accuracy.STRUCTURES, "w") as out:
        out.write(f"{shape}\t17\n")
    for spacing in spacings:
        image = os.path.join(work, f"{shape}.nii.gz")
        labels = label_map(shape, spacing, image)
        label = ",".join(f"{s:g}" for s in spacing)
        for operator in [None, "cotan"]:
            values, seconds = accuracy.digilap_row(binary, image, operator, k)
            mean, worst = accuracy.errors(values, ref)
            rows.append({"shape": shape, "spacing": label,
                         "method": f"digilap {operator or 'default (polygonal)'}",
                         "mean": mean, "max": worst, "seconds": seconds})
        for name, (values, seconds) in accuracy.lapy_rows(labels, k, spacing).items():
            mean, worst = accuracy.errors(values, ref)
            rows.append({"shape": shape, "spacing": label, "method": name, "mean": mean,
                         "max": worst, "seconds": seconds})
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--shapes", default=",".join(SHAPES))
    parser.add_argument("--spacings", default="1,1,1:1,1,1.5")
    parser.add_argument("--k", type=int, default=50)
    parser.add_argument("--fine", type=int, default=3)
    parser.add_argument("--digilap", default=os.environ.get("DIGILAP_BIN", "target/release/digilap"))
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    spacings = [tuple(float(v) for v in s.split(",")) for s in args.spacings.split(":")]
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for shape in args.shapes.split(","):
            rows += compare(shape, spacings, args.k, args.fine, args.digilap, work)
    if args.json:
        print(json.dumps({"k": args.k, "fine": args.fine, "rows": rows}))
        return
    print(f"λ1…λ{args.k - 1}, relative difference from the reference (exact for the ball)")
    print("| shape | spacing (mm) | method | mean % | max % | s |\n|---|---|---|---:|---:|---:|")
    for r in rows:
        print(f"| {r['shape']} | {r['spacing']} | {r['method']} | {100 * r['mean']:.2f} | "
              f"{100 * r['max']:.2f} | {r['seconds']:.2f} |")


if __name__ == "__main__":
    sys.exit(main())
