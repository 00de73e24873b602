"""TORA (translational oscillator with a rotational actuator) from sympy equations to a PDC design.

The benchmark of Bupp, Bernstein & Coppola (1998): a cart on a spring (position x1, velocity x2)
carries an eccentric rotor (angle x3, rate x4) driven by the torque u. With the coupling
ε = 0.2 and D(x3) = 1 − ε² cos² x3,

    x1' = x2
    x2' = (−x1 + ε x4² sin x3 − ε cos(x3) u) / D
    x3' = x4
    x4' = (ε cos x3 (x1 − ε x4² sin x3) + u) / D

This script

1. builds the exact TS model with ``tstoolbox.from_sympy`` on |x1|, |x2| <= 1, |x3| <= 1 rad,
   |x4| <= 2 rad/s and prints its report: premises with proven and sampled bounds, and the four
   factorizations (the ``x4² sin x3`` terms can go into column x3 as ``x4² sinc(x3) · x3`` or
   into column x4 as ``x4 sin(x3) · x4``);
2. designs a PDC controller (feasible) and simulates the *nonlinear* plant under it;
3. reproduces the new user's trap: premises chosen by hand with ``x4 sin(x3)`` (which changes
   sign) make the LMIs infeasible, and ``diagnose`` says which premise is to blame;
4. widens the box to |x3| <= π/2, where the design is infeasible for another reason: at
   cos x3 = 0 the oscillator is not controllable, and ``diagnose`` names those vertices.

Run it: ``python examples/tora_sympy.py``. docs/modelling.md discusses it.
"""

from __future__ import annotations

# --8<-- [start:model]
import numpy as np
import sympy as sp

import tstoolbox as ts

x1, x2, x3, x4, u = sp.symbols("x1 x2 x3 x4 u")
eps = sp.Rational(1, 5)
D = 1 - eps**2 * sp.cos(x3) ** 2
rhs = [
    x2,
    (-x1 + eps * x4**2 * sp.sin(x3) - eps * sp.cos(x3) * u) / D,
    x4,
    (eps * sp.cos(x3) * (x1 - eps * x4**2 * sp.sin(x3)) + u) / D,
]
box = {x1: (-1, 1), x2: (-1, 1), x3: (-1, 1), x4: (-2, 2)}
model = ts.from_sympy(rhs, [x1, x2, x3, x4], [u], box)
print(model)
print(model.report())
# --8<-- [end:model]

# --8<-- [start:design]
design = ts.pdc_synthesis(model, decay_rate=0.05)
print(design)
f = sp.lambdify([x1, x2, x3, x4, u], rhs, "numpy")




def plant(x: np.ndarray, uu: np.ndarray) -> np.ndarray:
    """The nonlinear plant on a batch: x (N, 4), u (N, 1)."""
    return np.stack(np.broadcast_arrays(*f(*x.T, uu[:, 0])), axis=1).astype(float)


# the PDC law u = Σ h_j(z(x)) K_j x with the premises of the state (leaving their box is reported)
sim = ts.simulate(plant, ts.PDCController(model, design), [0.6, 0.0, 0.0, 0.0], T=60.0,
                  output_dt=0.05, method="solve_ivp", rtol=1e-8)
peak = np.abs(sim.x[0]).max(axis=0)
print(f"nonlinear plant under the PDC law: |x(60 s)| = {np.linalg.norm(sim.x[0, -1]):.2e}, "
      f"peaks {np.round(peak, 3).tolist()} (box half-widths [1, 1, 1, 2])")
# --8<-- [end:design]

# --8<-- [start:trap]
# The trap: premises chosen by hand, x4·sin(x3)/D in column x4 (it changes sign on the box).
bad = [sp.cos(x3) / D, 1 / D, x4 * sp.sin(x3) / D, x4 * sp.sin(x3) * sp.cos(x3) / D]
trap = ts.from_sympy(rhs, [x1, x2, x3, x4], [u], box, premises=bad)
diagnosis = trap.diagnose()
print(diagnosis)
# --8<-- [end:trap]

# --8<-- [start:widebox]
wide = ts.from_sympy(rhs, [x1, x2, x3, x4], [u], {**box, x3: (-sp.pi / 2, sp.pi / 2)})
wide_diagnosis = wide.diagnose(alternatives=False)
print(wide_diagnosis)
# --8<-- [end:widebox]

if __name__ == "__main__":
    info = model.symbolic
    assert model.n_premises == 4 and model.n_vertices == 16
    assert info.reconstruction_error < 1e-12
    assert len(info.alternatives) == 4 and not info.factorization.sign_changing
    for q in model.premises:  # proven bounds enclose the sampled range, and are close to it
        assert q.lo <= q.range.sampled_lo and q.range.sampled_hi <= q.hi
        assert q.range.gap < 5e-3
    assert design.status == "feasible"
    assert not sim.left_box.any() and np.linalg.norm(sim.x[0, -1]) < 0.05
    assert np.all(peak <= np.array([1.0, 1.0, 1.0, 2.0])), "the state left the model's box"
    assert diagnosis.status != "feasible"
    assert diagnosis.culprits == (trap.premises[2].name,)  # x4 sin(x3)/D, the sign-changing one
    assert diagnosis.alternatives[0][2] == "feasible"  # the automatic factorization
    assert wide_diagnosis.status != "feasible"
    assert any(not v.stabilizable for v in wide_diagnosis.vertices)
    blamed = [q.expr for q in wide.premises if q.name in wide_diagnosis.culprits]
    assert any(str(e).startswith("cos(x3)") for e in blamed)
