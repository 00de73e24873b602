"""Time of ``import tstoolbox`` in a fresh interpreter (issue 28: at most 0.3 s).

Each sample is a new process (nothing cached in ``sys.modules``); the table gives the median
and the minimum over the samples, next to the floor of what tstoolbox needs from its
dependencies (numpy, scipy.linalg, scipy.sparse), measured the same way::

    python benchmarks/bench_import.py            # 15 samples
    python benchmarks/bench_import.py --n 5

On the shared 2-core machine other jobs inflate every time; the difference to the floor is
what tstoolbox itself costs.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys

CODE = "import time; t = time.perf_counter(); import {mod}; print(time.perf_counter() - t)"


def sample(mod: str, n: int) -> list[float]:
    out = []
    for _ in range(n):
        p = subprocess.run([sys.executable, "-c", CODE.format(mod=mod)], capture_output=True,
                           text=True, check=True)
        out.append(float(p.stdout.strip()))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=15)
    args = ap.parse_args()
    rows = [("import tstoolbox", sample("tstoolbox", args.n)),
            ("import numpy, scipy.linalg, scipy.sparse (floor)",
             sample("numpy, scipy.linalg, scipy.sparse", args.n))]
    print(f"{'what':<52} {'median s':>9} {'min s':>7}")
    for what, ts_ in rows:
        print(f"{what:<52} {statistics.median(ts_):9.3f} {min(ts_):7.3f}")
    d = statistics.median(rows[0][1]) - statistics.median(rows[1][1])
    print(f"{'tstoolbox itself (median difference)':<52} {d:9.3f}")
    heavy = subprocess.run([sys.executable, "-c", "import sys, tstoolbox; print([m for m in "
                            "('sympy', 'mpmath', 'matplotlib', 'cvxpy') if m in sys.modules])"],
                           capture_output=True, text=True, check=True).stdout.strip()
    print(f"heavy modules imported by `import tstoolbox`: {heavy}")


if __name__ == "__main__":
    main()
