"""A synthetic FreeSurfer-like aseg: 256³ voxels of 1 mm, an ellipsoid (rotated, centred off the
lattice) for each label BrainPrint's structures use, at about the volumes of an adult brain
(mm³), written by nibabel as .mgz. Then digilap's whole table (`digilap shape-dna --preset aseg`)
and BrainPrint's route (scikit-image marching cubes and LaPy's linear FEM per structure, as
brainprint.surfaces and brainprint.brainprint do it, in-process without their file I/O) in the
same run, with their times; with --brainprint also BrainPrint itself (PyPI's `brainprint`,
`run_brainprint(..., skip_cortex=True, asymmetry=True)` on a subject directory holding the
same aseg.mgz), end to end as its users run it.

    python3 tests/shape_dna/synthetic_aseg.py [--out DIR] [--digilap target/release/digilap]
        [--k 50] [--no-lapy] [--brainprint] [--json]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import nibabel as nib

# label: approximate volume (mm³) of an adult's structure.
VOLUMES = {
    4: 9000, 5: 400, 31: 600, 43: 9000, 44: 400, 63: 600,          # lateral ventricles
    7: 14000, 8: 52000, 46: 14000, 47: 52000,                      # cerebellum WM, cortex
    10: 7500, 49: 7500, 11: 3600, 50: 3600, 12: 5000, 51: 5000,    # thalamus, caudate, putamen
    13: 1800, 52: 1800, 17: 4000, 53: 4000, 18: 1600, 54: 1600,    # pallidum, hippocampus, amygdala
    26: 500, 58: 500, 28: 4000, 60: 4000,                          # accumbens, ventral DC
    14: 900, 15: 1600, 16: 21000, 24: 1000,                        # ventricles, brain stem, CSF
    251: 500, 252: 250, 253: 250, 254: 250, 255: 600,              # corpus callosum
}


def synthetic_aseg(n=256, seed=7):
    """Labels as disjoint ellipsoids on a loose lattice of cells (each in its own cell)."""
    rng = np.random.default_rng(seed)
    labels = np.zeros((n, n, n), dtype=np.int32)
    cells = int(np.ceil(len(VOLUMES) ** (1 / 3)))
    size = n // cells
    idx = np.indices((size, size, size)).reshape(3, -1).T.astype(float)
    for i, (label, volume) in enumerate(sorted(VOLUMES.items())):
        cx, cy, cz = i % cells, (i // cells) % cells, i // (cells * cells)
        axes = rng.uniform(0.6, 1.4, 3)
        axes *= (3 * volume / (4 * np.pi * axes.prod())) ** (1 / 3)
        axes = np.minimum(axes, size / 2 - 2)
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        centre = np.full(3, size / 2) + rng.uniform(-0.5, 0.5, 3)
        local = (idx - centre) @ q / axes
        inside = (local**2).sum(axis=1) <= 1
        block = labels[cx * size:(cx + 1) * size, cy * size:(cy + 1) * size, cz * size:(cz + 1) * size]
        block[inside.reshape(size, size, size)] = label
    return labels


def lapy_route(labels, affine, k):
    """BrainPrint's per-structure route: binarize, marching cubes (0.5, Lorensen), largest
    component, LaPy Solver(lump=False).eigs(k)."""
    from lapy import Solver, TriaMesh
    from scipy import sparse
    from skimage.measure import marching_cubes

    sys.path.insert(0, os.path.dirname(__file__))
    out = {}
    from brainprint_structures import ASEG
    for name, ids in ASEG.items():
        mask = np.isin(labels, ids).astype(np.float32)
        if not mask.any():
            continue
        v, t, _, _ = marching_cubes(mask, level=0.5, allow_degenerate=False, method="lorensen")
        v = (affine[:3, :3] @ v.T).T + affine[:3, 3]
        mesh = TriaMesh(v, t)
        n_comp, comp = sparse.csgraph.connected_components(mesh.adj_sym, directed=False)
        if n_comp > 1:
            largest = np.argmax(np.bincount(comp))
            keep = np.all(comp[mesh.t] == largest, axis=1)
            mesh = TriaMesh(mesh.v, mesh.t[keep])
            mesh.rm_free_vertices_()
        values, _ = Solver(mesh, lump=False).eigs(k=k)
        out[name] = values
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=None)
    parser.add_argument("--digilap", default=os.environ.get("DIGILAP_BIN", "target/release/digilap"))
    parser.add_argument("--k", type=int, default=50)
    parser.add_argument("--no-lapy", action="store_true")
    parser.add_argument("--brainprint", action="store_true")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    work = args.out or tempfile.mkdtemp()
    os.makedirs(work, exist_ok=True)
    labels = synthetic_aseg()
    affine = np.eye(4)
    image = os.path.join(work, "aseg.mgz")
    nib.save(nib.MGHImage(labels, affine), image)
    start = time.perf_counter()
    run = subprocess.run([args.digilap, "shape-dna", image, "--preset", "aseg", "--k", str(args.k),
                          "--out", os.path.join(work, "digilap"), "--json"],
                         check=True, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    report = json.loads(run.stdout)
    result = {"digilap_seconds": seconds, "failed": report["failed"],
              "surfels": {s["name"]: s["surfels"] for s in report["structures"]}}
    if not args.no_lapy:
        start = time.perf_counter()
        lapy = lapy_route(labels, affine, args.k)
        result["lapy_seconds"] = time.perf_counter() - start
        ours = {s["name"]: np.array(s["eigenvalues"], dtype=float) for s in report["structures"]}
        diffs = [float(np.mean(np.abs(ours[n][1:] - v[1:]) / v[1:])) for n, v in lapy.items()]
        result["mean_relative_difference_from_lapy"] = float(np.mean(diffs))
    if args.brainprint:
        import contextlib
        import io

        from brainprint.brainprint import run_brainprint

        subjects = os.path.join(work, "subjects")
        os.makedirs(os.path.join(subjects, "synth", "mri"), exist_ok=True)
        nib.save(nib.MGHImage(labels, affine), os.path.join(subjects, "synth", "mri", "aseg.mgz"))
        start = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            values, _, _ = run_brainprint(subjects_dir=Path(subjects), subject_id="synth",
                                          destination=Path(work) / "brainprint",
                                          num=args.k, skip_cortex=True, asymmetry=True)
        result["brainprint_seconds"] = time.perf_counter() - start
        ours = {s["name"]: np.array(s["eigenvalues"], dtype=float) for s in report["structures"]}
        theirs = {n: np.asarray(v, dtype=float) for n, v in values.items() if "NaN" not in v}
        diffs = [float(np.mean(np.abs(ours[n][1:] - v[3:]) / v[3:]))
                 for n, v in theirs.items() if n in ours]
        result["brainprint_structures"] = len(theirs)
        result["mean_relative_difference_from_brainprint"] = float(np.mean(diffs))
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            if key != "surfels":
                print(f"{key}: {value}")
        print(f"surfels: {sum(result['surfels'].values())} in {len(result['surfels'])} structures")


if __name__ == "__main__":
    sys.exit(main())
