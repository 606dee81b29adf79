"""Spectra of a digitized ball against the sphere's exact eigenvalues, digilap's operators
through `digilap shape-dna` and BrainPrint's route through LaPy (marching cubes, linear FEM with
the consistent mass matrix), in the same run.

    python3 tests/shape_dna/accuracy.py [--radius 20] [--k 50] [--operators polygonal,heat,…]
        [--digilap target/release/digilap] [--json]

The label map (1 mm voxels, a ball of radius R centred off the lattice) is written by nibabel;
the exact eigenvalues of −Δ on the sphere of radius R are l(l+1)/R² with multiplicity 2l + 1.
Errors are relative, over λ1 … λ(k−1) (λ0 = 0). LaPy rows need lapy and scikit-image.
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


def exact_sphere(radius, k):
    values = []
    l = 0
    while len(values) < k:
        values += [l * (l + 1) / radius**2] * (2 * l + 1)
        l += 1
    return np.array(values[:k])


def errors(values, exact):
    rel = np.abs(np.asarray(values[1:]) - exact[1:]) / exact[1:]
    return float(rel.mean()), float(rel.max())


def ball_map(radius, path, spacing=(1.0, 1.0, 1.0)):
    """A ball of radius `radius` (length units) on a grid of `spacing`, label 17; the labels."""
    spacing = np.asarray(spacing, dtype=float)
    n = [int(2 * radius / s + 8) for s in spacing]
    c = np.array(n) * spacing / 2 + np.array([0.31, -0.17, 0.23])
    idx = np.indices(n).astype(float)
    d2 = sum((idx[a] * spacing[a] - c[a]) ** 2 for a in range(3))
    labels = (d2 <= radius**2).astype(np.int32) * 17
    nib.save(nib.Nifti1Image(labels, np.diag([*spacing, 1.0])), path)
    return labels


def digilap_row(binary, image, operator, k):
    """The eigenvalues of `digilap shape-dna` with `operator` (None: its default) and seconds."""
    start = time.perf_counter()
    out = subprocess.run(
        [binary, "shape-dna", image, "--structures", STRUCTURES, "--k", str(k),
         "--out", os.path.dirname(image), "--json"]
        + (["--operator", operator] if operator else []),
        check=True, capture_output=True, text=True,
    )
    seconds = time.perf_counter() - start
    row = json.loads(out.stdout)["structures"][0]
    return row["eigenvalues"], seconds


def lapy_rows(labels, k, spacing=(1.0, 1.0, 1.0)):
    from lapy import Solver, TriaMesh
    from skimage.measure import marching_cubes

    rows = {}
    start = time.perf_counter()
    v, t, _, _ = marching_cubes((labels > 0).astype(np.float32), level=0.5,
                                allow_degenerate=False, method="lorensen")
    mesh = TriaMesh(v * np.asarray(spacing, dtype=float), t)
    for name, smooth in [("lapy (marching cubes)", 0), ("lapy (marching cubes, smooth_(3))", 3)]:
        if smooth:
            mesh.smooth_(smooth)
        values, _ = Solver(mesh, lump=False).eigs(k=k)
        rows[name] = (values, time.perf_counter() - start)
        start = time.perf_counter()
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--radius", type=float, default=20.0)
    parser.add_argument("--k", type=int, default=50)
    parser.add_argument("--operators", default="polygonal,heat,heat-extrapolated,cotan,intrinsic-delaunay")
    parser.add_argument("--digilap", default=os.environ.get("DIGILAP_BIN", "target/release/digilap"))
    parser.add_argument("--spacing", default="1,1,1", help="voxel spacing, e.g. 1,1,1.5")
    parser.add_argument("--no-lapy", action="store_true")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    exact = exact_sphere(args.radius, args.k)
    results = []
    with tempfile.TemporaryDirectory() as work:
        global STRUCTURES
        STRUCTURES = os.path.join(work, "structures.tsv")
        with open(STRUCTURES, "w") as f:
            f.write("ball\t17\n")
        image = os.path.join(work, "ball.nii.gz")
        spacing = tuple(float(v) for v in args.spacing.split(","))
        labels = ball_map(args.radius, image, spacing)
        for operator in args.operators.split(","):
            values, seconds = digilap_row(args.digilap, image, operator, args.k)
            mean, worst = errors(values, exact)
            results.append({"method": f"digilap {operator}", "mean": mean, "max": worst,
                            "seconds": seconds})
        if not args.no_lapy:
            for name, (values, seconds) in lapy_rows(labels, args.k, spacing).items():
                mean, worst = errors(values, exact)
                results.append({"method": name, "mean": mean, "max": worst, "seconds": seconds})
    if args.json:
        print(json.dumps({"radius": args.radius, "spacing": args.spacing, "k": args.k,
                          "rows": results}))
        return
    print(f"ball of radius {args.radius} at spacing {args.spacing}, λ1…λ{args.k - 1} against l(l+1)/r²")
    print(f"{'method':40} {'mean %':>8} {'max %':>8} {'s':>7}")
    for r in results:
        print(f"{r['method']:40} {100 * r['mean']:8.2f} {100 * r['max']:8.2f} {r['seconds']:7.2f}")


if __name__ == "__main__":
    sys.exit(main())
