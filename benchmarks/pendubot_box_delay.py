"""Box robots with one sample of computation delay: `pendubot.delay_design.box_delay_design`.

For each point (robots of `BOX_ROBOTS`, pitch model, radius): the certificate's status and
margin, the torque-level plant with the motors' reaction torque from the Figure 3 state with one
and two samples of delay (7 s, no noise; settled = |θ1|, |θ2| < 1° and position < 10 mm from then
on, as in ``pendubot all``), and Figure 3 on the nonlinear plant (Figure 4 velocity scheme,
input noise 10 rad/s², seed 0: position at 5 s). Prints a markdown table (docs/pendubot/beyond.md).

Run: ``python benchmarks/pendubot_box_delay.py`` (about 3 min on the shared machine).
``--pdlf``: the same family with a robot-dependent Lyapunov function
(`pendubot.delay_design.box_pdlf_design`, `tstoolbox.robust_pdlf_synthesis`) at the points
`PDLF_POINTS` (both pitch models), plus the Monte Carlo success (1000 robots, ±15 %, seed 0, the
nonlinear plant without delay, as in ``pendubot all``).
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "cases")]

from pendubot.delay_design import box_delay_design, box_pdlf_design  # noqa: E402
from pendubot.robust import monte_carlo  # noqa: E402
from pendubot.robust_design import BOX_ROBOTS  # noqa: E402
from pendubot.simulate import initial_state, simulate_plant  # noqa: E402
from pendubot.torque import TorquePlant, run_torque_plant  # noqa: E402

import tstoolbox  # noqa: E402

#: (number of robots of BOX_ROBOTS, pitch, radius)
POINTS = (
    (27, "both", 0.998), (27, "reaction", 0.998), (8, "both", 0.998), (4, "both", 0.998),
    (27, "paper", 0.998), (27, "paper", 0.996), (27, "paper", 0.9955), (27, "paper", 0.995),
    (2, "both", 0.998), (2, "both", 0.997), (2, "both", 0.996), (2, "both", 0.995),
    (1, "both", 0.9948),
)

#: The first two robots of BOX_ROBOTS and the σ6-minimum corner's direction at half the
#: spread (``----++++--`` at ±7.5 %: the corner itself has no certificate with them)
SIGMA6_SET = ("0000000000", "----------", (0.925,) * 4 + (1.075,) * 4 + (0.925,) * 2)

#: (number of robots of BOX_ROBOTS or the robots, radius, heading_rate_max Ω) for ``--pdlf``
#: (both pitch models)
PDLF_POINTS = (
    (2, 0.998, 1.0), (2, 0.995, 1.0), (3, 0.995, 1.0), (3, 0.996, 1.0), (3, 0.998, 1.0),
    (4, 0.995, 1.0), (4, 0.996, 1.0), (4, 0.997, 1.0), (4, 0.998, 1.0), (8, 0.998, 1.0),
    (2, 0.994, 1.5), (2, 0.995, 1.5), (2, 0.996, 1.5), (3, 0.995, 1.5), (2, 0.995, 2.0),
    (3, 0.995, 2.0), (SIGMA6_SET, 0.995, 1.5),
)


def torque_cells(ctrl: object, T: float = 7.0) -> list[str]:
    x0 = initial_state()
    law_ = ctrl.for_regulation(np.full(2, x0[8]))  # type: ignore[attr-defined]

    def law(step: int, s: np.ndarray) -> np.ndarray:
        sub = np.where(np.isfinite(s), s, 0.0)
        return law_(sub[:, :8], sub[:, 8])

    sim = run_torque_plant(law, np.repeat(x0[None], 2, axis=0), T=T, plant=TorquePlant(reaction=True),
                           delay=np.array([1.0, 2.0]), seed=0)
    out = []
    for st in sim.states:
        ang = np.rad2deg(np.abs(st[:, 2:4]).max(axis=1))
        if not np.all(np.isfinite(ang)) or ang.max() > 30:
            out.append("falls")
            continue
        pos = 1e3 * np.hypot(st[:, 0], st[:, 1])
        bad = np.nonzero((ang >= 1.0) | (pos >= 10.0))[0]
        out.append("not settled" if bad.size and bad[-1] == len(ang) - 1
                   else f"settled at {sim.t[bad[-1] + 1] if bad.size else 0.0:.2f} s")
    return out


def mc_cells(ctrl: object) -> str:
    """Monte Carlo success (1000 robots, ±15 %, seed 0) without and with one sample of delay."""
    out = []
    for delay in (0, 1):  # the plant's computation delay (pendubot.simulate's Delay block)
        mc = monte_carlo(ctrl, n=1000, spread=0.15, seed=0, noise_std=10.0, tau=0.002, T=5.0, delay=delay)
        out.append(f"{100 * float(np.mean(mc.success)):.1f} %")
    return " / ".join(out)


def pdlf_main() -> int:
    warnings.simplefilter("ignore")
    print("| robots | radius | Ω [rad/s] | certificate (margin) | CPU [s] | torque plant, 1 / 2-sample "
          "delay | Fig. 3 position at 5 s [mm] | Monte Carlo, no delay / 1-sample delay |")
    print("|---|---|---|---|---|---|---|---|")
    for robots, radius, om in PDLF_POINTS:
        t0 = time.process_time()
        n = f"{len(robots)} (σ6)" if isinstance(robots, tuple) else str(robots)
        rows = robots if isinstance(robots, tuple) else BOX_ROBOTS[:robots]
        try:
            d = box_pdlf_design(robots=rows, radius=radius, heading_rate_max=om)
        except tstoolbox.SolverError as e:
            msg = str(e)
            why = msg[msg.find("returned"):][:40]
            print(f"| {n} | {radius:g} | {om:g} | none: {why} | {time.process_time() - t0:.1f} | — | — "
                  "| — |", flush=True)
            continue
        cpu = time.process_time() - t0
        tq = torque_cells(d.controller)
        s = simulate_plant(d.controller, initial_state(), T=5.0, noise_std=10.0, seed=0,
                           scheme="velocity", tau=0.002)
        pos = 1e3 * float(np.hypot(*s.states[0, -1, :2]))
        print(f"| {n} | {radius:g} | {om:g} | feasible ({d.design.certificate.margin:.2g}) | {cpu:.1f} | "
              f"{tq[0]} / {tq[1]} | {'falls' if not np.isfinite(pos) else f'{pos:.0f}'} | "
              f"{mc_cells(d.controller)} |", flush=True)
    return 0


def main() -> int:
    if "--pdlf" in sys.argv[1:]:
        return pdlf_main()
    warnings.simplefilter("ignore")
    print("| robots | pitch | radius | certificate (margin) | CPU [s] | torque plant, 1 / 2-sample delay "
          "| Fig. 3 position at 5 s [mm] |")
    print("|---|---|---|---|---|---|---|")
    for n, pitch, radius in POINTS:
        t0 = time.process_time()
        try:
            d = box_delay_design(robots=BOX_ROBOTS[:n], pitch=pitch, radius=radius)
        except tstoolbox.SolverError as e:
            msg = str(e)
            why = msg[msg.find("solver status"):][:90] if "solver status" in msg else msg[:90]
            print(f"| {n} | {pitch} | {radius:g} | none: {why} | {time.process_time() - t0:.1f} | — | — |",
                  flush=True)
            continue
        cpu = time.process_time() - t0
        tq = torque_cells(d.controller)
        s = simulate_plant(d.controller, initial_state(), T=5.0, noise_std=10.0, seed=0, scheme="velocity",
                           tau=0.002)
        pos = 1e3 * float(np.hypot(*s.states[0, -1, :2]))
        print(f"| {n} | {pitch} | {radius:g} | feasible ({d.design.certificate.margin:.2g}) | {cpu:.1f} | "
              f"{tq[0]} / {tq[1]} | {'falls' if not np.isfinite(pos) else f'{pos:.0f}'} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
