"""``tstoolbox`` (or ``python -m tstoolbox``): where to start, what is installed, and a small verified demo.

Commands
--------
``tstoolbox`` / ``tstoolbox --help`` (the same as ``python -m tstoolbox …``)
    Where to start: the guide pages, the examples, the case study.
``tstoolbox info``
    Version, Python, numpy/cvxpy/picos/control versions and the LMI solvers cvxpy can use.
``tstoolbox demo``
    A small design, checked: the exact TS model of x1' = x2, x2' = sin(x1) + u on |x1| <= 1 rad,
    a PDC design with decay rate 0.5, its certificate, and the closed-loop eigenvalues at random
    premise points checked against the decay rate. Exits with status 1 if anything fails.
"""

from __future__ import annotations

import argparse
import sys
from importlib import metadata

__all__ = ["main"]

START_HERE = """\
Where to start (pages under docs/, or browse them with `mkdocs serve`):
  1. Your first TS model  docs/modelling.md        nonlinear model -> exact TS model -> discretize
  2. Designing a PDC      docs/design.md           regions, relaxations, decay rate, input bounds,
                                                   reading a certificate, infeasible/inaccurate
  3. LQR then verify      docs/lqr-then-verify.md  per-vertex dlqr, then a common-Lyapunov check
  4. Theory               docs/theory.md           every LMI as an equation, next to its function
  5. Case study           docs/pendubot/           the pendubot, from model to firmware
  6. Microcontroller      docs/embedded.md         C99 header for the PDC law

  Browse the docs:  pip install -e '.[test]' && mkdocs serve   (open http://127.0.0.1:8000)
  Examples:         python examples/cart_pendulum_model.py   (each examples/*.py checks itself)
  Try it now:       tstoolbox demo   (or: python -m tstoolbox demo)

Conventions: vertex i = i in binary (the first premise = most significant bit, 0 = lower bound);
PDC law u = sum_j h_j(z) K_j x (a K from control.dlqr enters as -K); model.dt None = continuous.
"""


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


def _info() -> int:
    import tstoolbox

    print(f"tstoolbox {tstoolbox.__version__} (Python {sys.version.split()[0]})")
    for dist in ("numpy", "scipy", "cvxpy", "picos", "control", "clarabel", "scs", "cvxopt"):
        print(f"  {dist:<9} {_version(dist)}")
    from .lmi.backends import BACKENDS

    for be in BACKENDS.values():
        print(f"  back end {be.name:<8} solvers: {', '.join(be.solvers)}")
    return 0


def _demo() -> int:
    import numpy as np

    import tstoolbox as ts

    missing = [n for n in ("pdc_synthesis", "HalfPlane") if not hasattr(ts, n)]
    if missing:
        print(f"demo needs the LMI design functions {missing}, which this build does not have.")
        return 1
    print("Plant: x0' = x1, x1' = sin(x0) + u on |x0| <= 1 rad (states numbered from 0)")
    print("Premise z = sin(x0)/x0 in [sin(1), 1]  ->  x1' = z x0 + u (exact where |x0| <= 1)")
    z = ts.Premise(
        "sin_x0_over_x0", bounds=(np.sin(1.0), 1.0), func=lambda x, e: np.sinc(x[..., 0] / np.pi)
    )
    lpv = ts.QuasiLPV(A=lambda z: [[0.0, 1.0], [z[0], 0.0]], B=[[0.0], [1.0]], premises=[z])
    # where the premise stays in its bounds: |x0| <= 1, x1 free (the certificate says so)
    model = ts.sector_nonlinearity(lpv).replace(validity=[(-1.0, 1.0), (-np.inf, np.inf)])
    print(model)
    alpha = 0.5
    design = ts.pdc_synthesis(model, region=ts.HalfPlane(alpha))
    print(design.certificate.summary())
    ok = design.status == "feasible"
    if not ok:
        print("demo: FAILED (the design is not feasible)")
        return 1
    # Independent check: closed-loop eigenvalues of sum_i h_i (A_i + B_i K_i) at random premises
    # (common B here, so the closed loop is exactly this blend) must have real part < -alpha.
    rng = np.random.default_rng(0)
    h = model.memberships(rng.uniform(z.lo, z.hi, size=(200, 1)))
    Acl = np.einsum("nr,rij->nij", h, model.A + model.B @ np.asarray(design.K))
    worst = float(np.linalg.eigvals(Acl).real.max())
    P = np.asarray(design.P)
    lyap = float(np.linalg.eigvalsh(Acl.transpose(0, 2, 1) @ P + P @ Acl + 2 * alpha * P).max())
    print("gains K_i (u = sum_j h_j K_j x):", np.asarray(design.K)[:, 0, :].round(3).tolist())
    print(f"independent check at 200 random premise points: largest Re(eig) = {worst:.3f} "
          f"(< -{alpha}), largest eig of Acl'P + P Acl + 2*alpha*P = {lyap:.3g} (< 0)")
    ok = worst < -alpha and lyap < 0
    print("demo:", "verified" if ok else "FAILED")
    return 0 if ok else 1


def _prog() -> str:
    """The command as the user typed it: ``tstoolbox`` (the installed script) unless run as
    ``python -m tstoolbox``."""
    import os

    arg0 = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else ""
    return "python -m tstoolbox" if arg0 in ("__main__.py", "-m") else "tstoolbox"


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m tstoolbox`` (and the ``tstoolbox`` command)."""
    import tstoolbox

    parser = argparse.ArgumentParser(
        prog=_prog(),
        description=f"tstoolbox {tstoolbox.__version__}: Takagi-Sugeno convex modelling and "
        "PDC/LMI control design.",
        epilog=START_HERE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="{info,demo}")
    sub.add_parser("info", help="versions and installed LMI solvers")
    sub.add_parser("demo", help="a small PDC design with a checked certificate")
    args = parser.parse_args(argv)
    if args.command == "info":
        return _info()
    if args.command == "demo":
        return _demo()
    parser.print_help()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
