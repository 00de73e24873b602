"""Can any reading of Table 2 reproduce the paper's pitch gains? (pendubot case study)

The paper prints |K1| = [5, 60, 7902, 17945, 55, 3, 201, 3760] (row α_R). Our design from
Table 2 gives the x, y and wheel-speed gains within ~30 % but the pitch gains (θ1, θ2, ω1, ω2)
are 0.46–0.85 times the paper's. This script tries the obvious alternative readings of the
centre-of-mass distances and inertias (l = L/2 or L; I = m L²/12, m L²/3 or 0), the four
discretisations (ZOH, Euler, continuous LQR) and every sign pattern of σ1…σ6, and reports the
best match. Run: ``python examples/pendubot_parameter_readings.py``.
"""

from __future__ import annotations

import itertools

import control
import numpy as np
from pendubot import PAPER_K_MAGNITUDE, PAPER_Q, PAPER_R, Parameters, sigmas

from tstoolbox import zoh

PAPER = PAPER_K_MAGNITUDE[0, 0, [2, 3, 6, 7]]  # θ1, θ2, ω1, ω2 gains of K1, row α_R


def pitch_gains(s: dict[str, float], p: Parameters, method: str) -> np.ndarray:
    A = np.zeros((8, 8))
    A[2, 6] = A[3, 7] = 1.0
    A[6, 2], A[6, 3], A[7, 2], A[7, 3] = s["sigma1"], s["sigma2"], s["sigma4"], s["sigma5"]
    a, b = p.r / 2, p.r * p.P / p.w  # kinematic rows at vertex 1, ρ = (−1, −1)
    A[0, 4:6] = [-a + b, -a - b]
    A[1, 4:6] = [-a - b, -a + b]
    B = np.zeros((8, 2))
    B[4, 0] = B[5, 1] = 1.0
    B[6], B[7] = s["sigma3"], s["sigma6"]
    if method == "zoh":
        K = control.dlqr(*zoh(A, B, 0.01), PAPER_Q, PAPER_R, method="scipy")[0]
    elif method == "euler":
        K = control.dlqr(np.eye(8) + 0.01 * A, 0.01 * B, PAPER_Q, PAPER_R, method="scipy")[0]
    else:
        K = control.lqr(A, B, PAPER_Q, PAPER_R)[0]
    return np.abs(K[0, [2, 3, 6, 7]])


def worst_log_error(g: np.ndarray) -> float:
    return float(np.max(np.abs(np.log(g / PAPER))))


base = Parameters()
rows = []
for l1f, l2f, i1f, i2f in itertools.product([0.5, 1.0], [0.5, 1.0], [1 / 12, 1 / 3, 1e-9], [1 / 12, 1 / 3, 1e-9]):
    p = base.replace(l1=l1f * base.L1, l2=l2f * base.L2, I1=i1f * base.m1 * base.L1**2, I2=i2f * base.m2 * base.L2**2)
    for method in ("zoh", "euler", "continuous"):
        g = pitch_gains(sigmas(p), p, method)
        rows.append((worst_log_error(g), f"l1={l1f:g}·L1 l2={l2f:g}·L2 I1={i1f:.3g}·m1L1² I2={i2f:.3g}·m2L2² {method}", g))
signs = []
for flips in itertools.product([1, -1], repeat=6):
    s = {k: v * f for (k, v), f in zip(sigmas(base).items(), flips, strict=True)}
    try:
        g = pitch_gains(s, base, "zoh")
    except Exception:  # an unstabilizable sign pattern
        continue
    signs.append((worst_log_error(g), flips, g))

rows.sort(key=lambda r: r[0])
signs.sort(key=lambda r: r[0])
table2 = next(r for r in rows if r[1].startswith("l1=0.5·L1 l2=0.5·L2 I1=0.0833") and "I2=0.0833" in r[1] and r[1].endswith("zoh"))
print(f"paper |K1| pitch gains:           {PAPER.round(0)}")
print(f"Table 2 as read (ZOH):            {table2[2].round(0)}  worst ratio error {np.exp(table2[0]):.2f}x")
print("best alternative readings:")
for err, name, g in rows[:3]:
    print(f"  {name:<60s} {g.round(0)}  worst ratio error {np.exp(err):.2f}x")
print(f"best sign pattern of sigma1..6:   {signs[0][1]} {signs[0][2].round(0)}  worst ratio error {np.exp(signs[0][0]):.2f}x")

# The conclusion the case-study docs draw: Table 2 as printed does not reproduce the pitch
# gains (off by up to ~2.2x), no simple alternative reading reproduces them to better than
# ~9 %, and no sign error in σ1…σ6 explains them.
assert np.exp(table2[0]) > 2.0
assert 1.05 < np.exp(rows[0][0]) < 1.2
assert np.exp(signs[0][0]) > 1.5
