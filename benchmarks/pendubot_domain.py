"""Experiment: can a certified domain of attraction of the pendubot contain the Figure 3 state?

For the certified design's TS model (body-frame look-ahead coordinates, premise ζ = θ3' with
|ζ| ≤ Ω = 1 rad/s, ZOH 10 ms) `tstoolbox.domain_synthesis` maximizes ``s`` with ``X ⪰ s R``,
the invariant ellipsoid ``{zᵀ X⁻¹ z ≤ 1}`` inside the validity slab ``|(r/w)(ε_R − ε_L)| ≤ Ω``
(ζ in regulation), the PDC conditions on ``Disk(0, radius)`` and optionally ``‖u‖ ≤ μ`` on the
ellipsoid. ``R = z₃ z₃ᵀ + diag(1e-3 (×4), 1e-2 (×4))²`` points along the Figure 3 state
``z₃`` (θ1 = θ2 = 0.15 rad): ``s ≥ 1`` means the Figure 3 state is certified (``V(z₃) ≤ 1``).

Run: ``python benchmarks/pendubot_domain.py`` (about 30 s per radius; results in
``docs/pendubot/beyond.md``, "The certificate"); ``--saturation 1000`` lets the
wheels saturate at 1000 rad/s² each (results in ``docs/catalog.md``, "Saturating actuators");
``--lookahead 0.2 --angle-limit 0.5`` is the model and region of ``pendubot.figure3_domain``
(``docs/pendubot/beyond.md``, "Can a certified domain contain the Figure 3 state?").
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "cases")]

import pendubot  # noqa: E402
from pendubot.certified import body_frame_model  # noqa: E402
from pendubot.domain import FIGURE3_STATE, _domain_region, domain_shape  # noqa: E402

import tstoolbox  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--radii", type=float, nargs="+", default=[0.996, 0.999, 0.9995, 0.9999])
    ap.add_argument("--input-bound", type=float, default=1000.0)
    ap.add_argument("--saturation", type=float, default=None,
                    help="allow the wheels to saturate at this |u_k| instead of --input-bound "
                         "(the generalized sector condition, tstoolbox.lmi.problems.saturation)")
    ap.add_argument("--solver", default=None, help="e.g. cvxopt (default: the solver chain)")
    ap.add_argument("--lookahead", type=float, default=0.05,
                    help="look-ahead distance d [m] of the body-frame model (default 0.05, the "
                         "certified design's)")
    ap.add_argument("--heading-rate-max", type=float, default=1.0,
                    help="Ω [rad/s]: premise bound and validity slab (default 1)")
    ap.add_argument("--angle-limit", type=float, default=None,
                    help="also keep the domain inside |θ1|, |θ2| <= this [rad]")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    p = pendubot.Parameters()
    model = body_frame_model(p, lookahead=args.lookahead, heading_rate_max=args.heading_rate_max)
    box = _domain_region(model, args.angle_limit)
    z3 = FIGURE3_STATE
    R = domain_shape()
    print(f"{'radius':>8} {'time const':>10} {'status':>11} {'s':>8} {'V(z3)':>8} {'time':>6}")
    for radius in args.radii:
        t0 = time.perf_counter()
        limit = ({"input_bound": args.input_bound} if args.saturation is None
                 else {"saturation": args.saturation})
        more = {} if args.solver is None else {"solver": args.solver}
        d = tstoolbox.domain_synthesis(model, box, tstoolbox.Disk(0.0, radius), shape=R,
                                       rtol=1e-2, **limit, **more)
        v = float(z3 @ d.P @ z3) if d.P is not None else float("nan")
        print(f"{radius:8.4f} {-0.01 / np.log(radius):9.1f}s {d.status:>11} {d.scale:8.3g} "
              f"{v:8.3g} {time.perf_counter() - t0:5.0f}s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
