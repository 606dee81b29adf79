"""A cortical surface's spectrum: `digilap shape-dna --surfaces` against LaPy on the same mesh,
in the same run.

    python3 tests/shape_dna/surfaces_speed.py [--rings 300 --segments 450] [--k 50]
        [--digilap target/release/digilap]

nibabel writes a latitude–longitude ellipsoid 70 × 50 × 40 mm (300 × 450: 134 552 vertices, a
hemisphere's white surface has 120 000–160 000) as `lh.white`; digilap reads it and computes the
four surfaces' table (three missing: NaN rows) end to end; LaPy 1.7 computes
`Solver(TriaMesh, lump=False).eigs(k)` in-process (no file I/O). Prints both times, their
ratio and the largest relative difference of λ1 … λ(k−1).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import nibabel.freesurfer as fs

sys.path.insert(0, os.path.dirname(__file__))
from test_lapy import ellipsoid_mesh  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rings", type=int, default=300)
    parser.add_argument("--segments", type=int, default=450)
    parser.add_argument("--k", type=int, default=50)
    parser.add_argument("--digilap", default=os.environ.get("DIGILAP_BIN", "target/release/digilap"))
    args = parser.parse_args()
    from lapy import Solver, TriaMesh

    v, f = ellipsoid_mesh(70.0, 50.0, 40.0, args.rings, args.segments)
    with tempfile.TemporaryDirectory() as work:
        fs.write_geometry(os.path.join(work, "lh.white"), v, f)
        v32 = fs.read_geometry(os.path.join(work, "lh.white"))[0].astype(np.float64)
        start = time.perf_counter()
        out = subprocess.run([args.digilap, "shape-dna", "--surfaces", work, "--k", str(args.k),
                              "--out", work, "--json"], check=True, capture_output=True, text=True)
        ours_s = time.perf_counter() - start
        ours = np.array(json.loads(out.stdout)["structures"][0]["eigenvalues"])
    start = time.perf_counter()
    theirs, _ = Solver(TriaMesh(v32, f), lump=False).eigs(k=args.k)
    theirs_s = time.perf_counter() - start
    rel = np.abs(ours[1:] - theirs[1:]) / theirs[1:]
    print(f"{len(v)} vertices, k = {args.k}: digilap {ours_s:.2f} s (end to end), "
          f"LaPy {theirs_s:.2f} s (solver only), {theirs_s / ours_s:.1f}x; "
          f"max relative difference {rel.max():.1e}")


if __name__ == "__main__":
    sys.exit(main())
