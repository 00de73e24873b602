"""Feasibility map of PDC relaxations on a three-rule (a, b) family, drawn to a PNG.

    python benchmarks/sweep_relaxations.py --out feasibility_map.png [--n 13] [--workers 2]

The family (continuous time, three vertices, one input; the third vertex carries the parameters):

    A_3 = [[−a, −4.33], [0, 0.05]],   B_3 = [6 − b, −1]ᵀ,

the other two vertices fixed. Every grid point runs ``pdc_synthesis`` with each relaxation
(unrelaxed, Tanaka–Wang, Tuan, Pólya of degree 1, Liu–Zhang) in a process pool; a marker means a
verified certificate. Nesting none ⊆ Tanaka–Wang ⊆ {Tuan, Pólya} and Tuan ⊆ Liu–Zhang is visible on
the map.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import tstoolbox as ts


def three_rule(a: float, b: float) -> ts.TSModel:
    A = [[[1.59, -7.29], [0.01, 0.0]], [[0.02, -4.64], [0.35, 0.21]], [[-a, -4.33], [0.0, 0.05]]]
    B = [[[1.0], [0.0]], [[8.0], [0.0]], [[-b + 6.0], [-1.0]]]
    return ts.TSModel.from_vertices(A, B)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("feasibility_map.png"))
    ap.add_argument("--n", type=int, default=13, help="grid points per axis")
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args(argv)
    grid = {"a": np.linspace(-2.0, 4.0, args.n), "b": np.linspace(-200.0, 100.0, args.n)}
    methods = {
        "unrelaxed": "none",
        "Tanaka–Wang": "tanaka-wang",
        "Tuan": "tuan",
        "Pólya d=1": ts.lmi.Polya(1),
        "Liu–Zhang": "liu-zhang",
    }
    fmap = ts.feasibility_map(three_rule, grid, methods, max_workers=args.workers)
    print(fmap)
    ax = fmap.plot(title="PDC synthesis, Re s < 0: verified feasible points")
    ax.figure.tight_layout()
    ax.figure.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
