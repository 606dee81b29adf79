#!/usr/bin/env python3
"""digilap's block Krylov eigensolver against SciPy's `eigsh` (ARPACK, shift-invert) in the
same run, on the cotan operator of the same dual mesh: the baseline a Python user reaches for.

For each volume and k, digilap writes the operator `L` and the mass `M` (`digilap matrix
--operator cotan --mass`), SciPy solves `(−M·L) x = λ M x` with `eigsh(A, k, M, sigma=−σ)`
(SuperLU factorisation of `A + σM` included in its time), digilap solves the same problem with
`digilap spectral --operator cotan --k K --json` (operator construction, factorisation and the
final residual check included in its time). σ is digilap's default shift, `0.01·π·k·trace(S)/n²`
(a hundredth of Weyl's estimate of λ_k), and
both stop at the same criterion: a Ritz pair of the shift-inverted operator is converged when its
residual is ≤ 1e-10 times its Ritz value (ARPACK's `tol`, digilap's `--eig-tolerance`). ARPACK's
final residuals come out far below its criterion (its last restart overshoots), so digilap is also
run at `--eig-tolerance 1e-14`, which reaches the same residuals: both ratios are reported.

Prints one line per case and, with --json, one JSON object. Usage:
    python3 benches/eigsh_baseline.py [--digilap target/release/digilap] [--cases bunny-64:100,...]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import scipy
import scipy.io
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def run(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def case(digilap, volume, k, tmp):
    vol = os.path.join(ROOT, "data", f"{volume}.vol")
    lpath = os.path.join(tmp, "L.mtx")
    mpath = os.path.join(tmp, "M.mtx")
    run([digilap, "matrix", "--vol", vol, "--operator", "cotan", "--out", lpath,
         "--mass", mpath, "--json"])
    L = scipy.io.mmread(lpath).tocsr()
    w = scipy.io.mmread(mpath).diagonal()
    n = L.shape[0]
    M = sp.diags(w).tocsc()
    # A = −M·L, symmetric up to rounding: symmetrised as digilap does.
    A = -(sp.diags(w) @ L)
    A = (0.5 * (A + A.T)).tocsc()
    shift = 0.01 * np.pi * k * float(A.diagonal().dot(1.0 / w)) / n**2
    start = time.perf_counter()
    values, vectors = eigsh(A, k=k, M=M, sigma=-shift, which="LM", tol=1e-10)
    scipy_seconds = time.perf_counter() - start
    order = np.argsort(values)
    values, vectors = values[order], vectors[:, order]
    # Residuals ‖L x + λ x‖_M of M-normalised vectors, as digilap reports them.
    norms = np.sqrt((vectors * vectors * w[:, None]).sum(axis=0))
    x = vectors / norms
    r = L @ x + x * values
    scipy_residual = float(np.sqrt((r * r * w[:, None]).sum(axis=0)).max())

    out = os.path.join(tmp, "spectral")

    def digilap_run(tolerance):
        d = run([digilap, "spectral", "--vol", vol, "--operator", "cotan", "--k", str(k),
                 "--eig-tolerance", str(tolerance), "--out", out, "--json"])
        return d["operators"][0]

    o = digilap_run(1e-10)
    tight = digilap_run(1e-14)
    ours = np.array(o["eigenvalues"])
    scale = max(abs(values).max(), 1e-300)
    return {
        "volume": volume,
        "n": n,
        "k": k,
        "scipy_seconds": scipy_seconds,
        "scipy_residual_max": scipy_residual,
        "digilap_seconds": o["seconds"],
        "digilap_applications": o["applications"],
        "digilap_residual_max": o["residual_max"],
        "ratio_scipy_over_digilap": scipy_seconds / o["seconds"],
        "digilap_tight_seconds": tight["seconds"],
        "digilap_tight_applications": tight["applications"],
        "digilap_tight_residual_max": tight["residual_max"],
        "ratio_scipy_over_digilap_tight": scipy_seconds / tight["seconds"],
        "eigenvalue_difference_relative": float(abs(ours - values).max() / scale),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--digilap", default=os.path.join(ROOT, "target", "release", "digilap"))
    parser.add_argument("--cases", default="bunny-64:100,bunny-64:300,bunny-128:100,bunny-128:300")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for spec in args.cases.split(","):
            volume, k = spec.split(":")
            r = case(args.digilap, volume, int(k), tmp)
            results.append(r)
            print(f"{r['volume']} (n = {r['n']}), k = {r['k']}: digilap {r['digilap_seconds']:.2f} s "
                  f"({r['digilap_applications']} solves, residual {r['digilap_residual_max']:.1e}), "
                  f"SciPy eigsh {r['scipy_seconds']:.2f} s (residual {r['scipy_residual_max']:.1e}), "
                  f"SciPy/digilap {r['ratio_scipy_over_digilap']:.2f}; digilap at 1e-14 "
                  f"{r['digilap_tight_seconds']:.2f} s ({r['digilap_tight_applications']} solves, "
                  f"residual {r['digilap_tight_residual_max']:.1e}), SciPy/digilap "
                  f"{r['ratio_scipy_over_digilap_tight']:.2f}; eigenvalues agree to "
                  f"{r['eigenvalue_difference_relative']:.1e}", file=sys.stderr)
    if args.json:
        print(json.dumps({"cpu_count": os.cpu_count(), "scipy": scipy.__version__,
                          "cases": results}))


if __name__ == "__main__":
    main()
