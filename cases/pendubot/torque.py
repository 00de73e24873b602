"""A torque-level plant: wheels with mass and inertia, DC motors, an inner PI speed loop.

The paper's model (and `pendubot.plant`) prescribes the wheel *accelerations*; the wheels' mass
m_w and inertia I_w then drop out. Here the inputs are the motor torques, and the Figure 4
scheme is closed around them the way the robot does it: the PDC's acceleration is integrated
into a speed reference for each motor's own PI speed loop, which produces a torque limited by
the motor. **The paper gives no motor, wheel or speed-loop data: every number of
[TorquePlant][pendubot.torque.TorquePlant] is an assumption of ours, not the paper's** (stated
with each field).

Derivation (Lagrange; our own)
------------------------------
Generalised coordinates ``q = (φ_R, φ_L, θ1, θ2)``: the wheels' absolute rotation angles
(ground-referenced, positive rolling forward — the same sense as a forward pitch) and the
paper's pitch angles. The axle moves by ``s = (r/2)(φ_R + φ_L)`` (rolling without slip), the
heading by ``θ3' = (r/w)(φ_R' − φ_L')``. Kinetic energy, with ``a = r/2``, ``m_t = m1 + m2``,
``c1 = m1 l1 + m2 L1``, ``c2 = m2 l2``, ``M11 = m1 l1² + m2 L1² + I1``, ``M22 = m2 l2² + I2``,
``m12 = m2 L1 l2`` (`pendubot.mass_matrix`):

    T = ½ m_t s'² + s' (c1 cos θ1 θ1' + c2 cos θ2 θ2')                      (cart and pendulum)
        + ½ (M11 θ1'² + 2 m12 cos(θ1 − θ2) θ1' θ2' + M22 θ2'²)
        + ½ (m_w r² + I_w)(φ_R'² + φ_L'²)                   (wheels: translation and rotation)
        + ½ J_z θ3'²                                          (yaw of the body, assumed J_z)

and ``U = g (c1 cos θ1 + c2 cos θ2)``. The motor torques τ_R, τ_L act between body and
wheel: their virtual work is ``τ_R (δφ_R − δθ1) + τ_L (δφ_L − δθ1)``, so the body receives
the **reaction torque** ``−(τ_R + τ_L)``. With ``I_a = m_w r² + I_w`` and ``J = J_z (r/w)²`` the
Euler–Lagrange equations are ``M(q) q'' = f(q, q', τ)`` with

    M = [[a² m_t + I_a + J,  a² m_t − J,        a c1 cos θ1,      a c2 cos θ2     ],
         [a² m_t − J,        a² m_t + I_a + J,  a c1 cos θ1,      a c2 cos θ2     ],
         [a c1 cos θ1,       a c1 cos θ1,       M11,              m12 cos(θ1 − θ2)],
         [a c2 cos θ2,       a c2 cos θ2,       m12 cos(θ1 − θ2), M22             ]]

    f = [τ_R + a (c1 sin θ1 θ1'² + c2 sin θ2 θ2'²),
         τ_L + a (c1 sin θ1 θ1'² + c2 sin θ2 θ2'²),
         −κ (τ_R + τ_L) + g c1 sin θ1 − m12 sin(θ1 − θ2) θ2'²,
         g c2 sin θ2 + m12 sin(θ1 − θ2) θ1'²]

where ``κ = 1`` (the physical robot, ``reaction=True``). The θ rows with the wheel
accelerations prescribed and ``κ = 0`` are exactly the paper's (6)–(7) (`pendubot.plant`): the
paper's model leaves out the motors' reaction on the body (the tests check both facts, and that
``E = T + U`` is conserved with zero torque and changes at the rate
``τ_R (φ_R' − κ θ1') + τ_L (φ_L' − κ θ1')`` otherwise).

With κ = 1 the reaction torque is large. Eliminating the torques with the wheel rows (wheel
accelerations prescribed, linearized at the upright) the body row becomes

    (M11 + r c1) θ1'' + (m12 + r c2) θ2'' − g c1 θ1 = −(c1 + r m_t + 2 I_a / r) s''

instead of the paper's ``M11 θ1'' + m12 θ2'' − g c1 θ1 = −c1 s''``: for Table 2 and the assumed
wheel, the input gain is 1.54 times and the inertia 1.37 times the paper's. The designs are not
re-made for it: the point of this module is to show how the paper's and the certified design
cope with it.

The motor and its speed loop (assumptions)
------------------------------------------
* DC motor with voltage limit, inductance neglected: at relative (encoder) speed
  ``ω_m = φ' − θ1'`` the available torque is ``τ_s (−1 − ω_m/ω_0) ≤ τ ≤ τ_s (1 − ω_m/ω_0)`` —
  stall torque ``τ_s`` (at the wheel, after the gearbox), no-load speed ``ω_0``. This limits
  both the torque and the wheel speed.
* The manufacturer's PI speed loop runs much faster than 10 ms: modelled in continuous time,
  ``τ = clip(k_p e + k_i ξ)``, ``ξ' = e`` (integration stopped while saturated), ``e = ω_ref − ω``,
  with ``ω`` the encoder speed ω_m (``loop="relative"``, the robot) or the absolute wheel speed
  (``loop="absolute"``). ``k_p = I_eff / τ_loop`` with ``I_eff = I_a + a² m_t`` (one wheel's share of
  the translating mass), ``k_i = k_p / (4 τ_loop)``. ``loop="ideal"`` instead computes the torque
  that makes the wheel acceleration equal the command exactly (computed torque, no limits):
  the acceleration-level plant, with or without the reaction torque.
* The Figure 4 integrator: ``ω_ref[k] = ω[k] + Ts α[k]`` with ω what the loop measures.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tstoolbox._validation import as_finite_array, as_positive_scalar
from tstoolbox.errors import InvalidInputError

from .mass_matrix import _check_params, mass_matrix
from .parameters import Parameters
from .simulate import StateSignals

__all__ = [
    "ASSUMED",
    "BALANCED_DEG",
    "SENSOR_NOISE",
    "SWEEPS",
    "UPRIGHT_DEG",
    "TorqueMargins",
    "TorquePlant",
    "TorqueSimulation",
    "energy",
    "ideal_torque",
    "reaction_sigmas",
    "run_torque_plant",
    "simulate_torque_plant",
    "torque_margins",
    "torque_rhs",
]

#: The assumed values (none is given by the paper), in SI units. Wheel: a 67 mm kit wheel of
#: 40 g as a uniform disc; body yaw inertia: the cart as a 0.178 m × 0.05 m box of 0.9 kg;
#: motor: a 12 V gear motor with 0.6 N·m stall torque at the wheel and 40 rad/s no-load
#: speed; speed loop: 2 ms time constant (the "virtually negligible dynamics" of the paper,
#: the ``tau`` of `pendubot.simulate`).
ASSUMED = {
    "m_w": 0.04,
    "I_w": 0.5 * 0.04 * 0.0335**2,
    "yaw_inertia": 0.9 * (0.178**2 + 0.05**2) / 12,
    "stall_torque": 0.6,
    "no_load_speed": 40.0,
    "tau_loop": 0.002,
}

_LOOPS = ("relative", "absolute", "ideal")


@dataclass(frozen=True)
class TorquePlant:
    """The torque-level plant's extra data (module docstring). **All defaults are assumptions.**

    Numeric fields may be arrays of shape (N,) — one value per simulated run (sweeps).

    Attributes
    ----------
    m_w, I_w : float or None
        Wheel mass [kg] and inertia about the axle [kg·m²]; None: ``params.m_w`` / ``params.I_w``
        when given, else `ASSUMED`.
    yaw_inertia : float
        Body yaw inertia J_z [kg·m²] (assumed 2.6e-3).
    stall_torque : float or None
        τ_s per wheel [N·m] (assumed 0.6); None: no torque limit (ideal torque source).
    no_load_speed : float or None
        ω_0 [rad/s] (assumed 40); None: no back-EMF limit.
    tau_loop : float
        Speed-loop time constant [s] that sets k_p, k_i (assumed 2 ms).
    loop : {"relative", "absolute", "ideal"}
        What the speed loop regulates (module docstring).
    reaction : bool
        Whether the body receives the motors' reaction torque (True: physics; False: the
        paper's modelling assumption).

    Examples
    --------
    >>> TorquePlant().loop, TorquePlant(stall_torque=None).stall_torque is None
    ('relative', True)
    """

    m_w: Any = None
    I_w: Any = None
    yaw_inertia: Any = ASSUMED["yaw_inertia"]
    stall_torque: Any = ASSUMED["stall_torque"]
    no_load_speed: Any = ASSUMED["no_load_speed"]
    tau_loop: Any = ASSUMED["tau_loop"]
    loop: str = "relative"
    reaction: bool = True
    _checked: bool = field(default=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.loop not in _LOOPS:
            raise InvalidInputError(f"TorquePlant.loop must be one of {_LOOPS}; received {self.loop!r}.")
        if not isinstance(self.reaction, bool):
            raise InvalidInputError(f"TorquePlant.reaction must be a bool; received {self.reaction!r}.")
        for name in ("m_w", "I_w", "stall_torque", "no_load_speed"):
            v = getattr(self, name)
            if v is not None:
                self._positive(name, v, allow_zero=name in ("m_w", "I_w"))
        self._positive("yaw_inertia", self.yaw_inertia, allow_zero=True)
        self._positive("tau_loop", self.tau_loop, allow_zero=False)

    @staticmethod
    def _positive(name: str, v: Any, allow_zero: bool) -> None:
        a = np.asarray(v, dtype=float)
        if a.ndim > 1 or not np.all(np.isfinite(a)) or np.any(a < 0) or (not allow_zero and np.any(a == 0)):
            raise InvalidInputError(
                f"TorquePlant.{name} must be a finite number (or (N,) array) "
                f"{'>= 0' if allow_zero else '> 0'}; received {v!r}.")

    def constants(self, params: Parameters | None = None) -> dict[str, Any]:
        """The constants of the equations of motion (scalars or (N,) arrays)."""
        p = _check_params(params)
        m_w = self.m_w if self.m_w is not None else (p.m_w if p.m_w is not None else ASSUMED["m_w"])
        I_w = self.I_w if self.I_w is not None else (p.I_w if p.I_w is not None else ASSUMED["I_w"])
        M0 = mass_matrix(0.0, 0.0, p)
        a = p.r / 2
        m_t = p.m1 + p.m2
        I_a = np.asarray(m_w, float) * p.r**2 + np.asarray(I_w, float)
        return {
            "a": a, "r_w": p.r / p.w, "P": p.P, "g": p.g, "m_t": m_t,
            "c1": p.m1 * p.l1 + p.m2 * p.L1, "c2": p.m2 * p.l2,
            "M11": float(M0[0, 0]), "M22": float(M0[1, 1]), "m12": float(M0[0, 1]),
            "I_a": I_a, "J": np.asarray(self.yaw_inertia, float) * (p.r / p.w) ** 2,
            "kappa": 1.0 if self.reaction else 0.0,
        }


def _mass(th1: np.ndarray, th2: np.ndarray, k: dict[str, Any]) -> np.ndarray:
    a, m_t, I_a, J = k["a"], k["m_t"], k["I_a"], k["J"]
    c1c, c2c = a * k["c1"] * np.cos(th1), a * k["c2"] * np.cos(th2)
    m12c = k["m12"] * np.cos(th1 - th2)
    M = np.empty((*th1.shape, 4, 4))
    M[..., 0, 0] = M[..., 1, 1] = a * a * m_t + I_a + J
    M[..., 0, 1] = M[..., 1, 0] = a * a * m_t - J
    M[..., 0, 2] = M[..., 1, 2] = M[..., 2, 0] = M[..., 2, 1] = c1c
    M[..., 0, 3] = M[..., 1, 3] = M[..., 3, 0] = M[..., 3, 1] = c2c
    M[..., 2, 2] = k["M11"]
    M[..., 3, 3] = k["M22"]
    M[..., 2, 3] = M[..., 3, 2] = m12c
    return M


def _bias(s: np.ndarray, k: dict[str, Any]) -> np.ndarray:
    """f(q, q', τ = 0): the torque-free right-hand side of M q'' = f."""
    t1, t2, w1, w2 = s[..., 2], s[..., 3], s[..., 6], s[..., 7]
    sd = np.sin(t1 - t2)
    cen = k["a"] * (k["c1"] * np.sin(t1) * w1 * w1 + k["c2"] * np.sin(t2) * w2 * w2)
    f = np.empty((*s.shape[:-1], 4))
    f[..., 0] = f[..., 1] = cen
    f[..., 2] = k["g"] * k["c1"] * np.sin(t1) - k["m12"] * sd * w2 * w2
    f[..., 3] = k["g"] * k["c2"] * np.sin(t2) + k["m12"] * sd * w1 * w1
    return f


def _torque_map(k: dict[str, Any]) -> np.ndarray:
    """Generalised force per unit (τ_R, τ_L): (4, 2)."""
    kap = k["kappa"]
    return np.array([[1.0, 0.0], [0.0, 1.0], [-kap, -kap], [0.0, 0.0]])


def _solve_pitch(m_ss: Any, m_s1: Any, m_s2: Any, m11: Any, m12: Any, m22: Any,
                 b1: Any, b2: Any, b3: Any) -> tuple[Any, Any, Any]:
    """``(φ_s'', θ1'', θ2'')`` from the symmetric 3×3 system
    ``[[m_ss, m_s1, m_s2], [m_s1, m11, m12], [m_s2, m12, m22]] q'' = b`` by its adjugate."""
    c00 = m11 * m22 - m12 * m12
    c01 = m_s2 * m12 - m_s1 * m22
    c02 = m_s1 * m12 - m_s2 * m11
    c11 = m_ss * m22 - m_s2 * m_s2
    c12 = m_s1 * m_s2 - m_ss * m12
    c22 = m_ss * m11 - m_s1 * m_s1
    inv_det = 1.0 / (m_ss * c00 + m_s1 * c01 + m_s2 * c02)
    return ((c00 * b1 + c01 * b2 + c02 * b3) * inv_det, (c01 * b1 + c11 * b2 + c12 * b3) * inv_det,
            (c02 * b1 + c12 * b2 + c22 * b3) * inv_det)


def _accelerations(s: np.ndarray, tau: np.ndarray, k: dict[str, Any]) -> np.ndarray:
    """Solve ``M q'' = f`` in closed form (the inner loop of every simulation).

    In common and differential wheel coordinates ``φ_R = φ_s + φ_d``, ``φ_L = φ_s − φ_d`` the
    differential mode decouples, ``2 (I_a + 2J) φ_d'' = τ_R − τ_L``, and ``(φ_s, θ1, θ2)`` obey a
    symmetric 3×3 system (``M_ss = 4a² m_t + 2 I_a``, ``M_s1 = 2a c1 cos θ1``, ``M_s2 = 2a c2
    cos θ2``), solved by its adjugate. (The tests compare with ``np.linalg.solve`` on `_mass`.)
    """
    t1, t2 = s[..., 2], s[..., 3]
    f0 = _bias(s, k)
    tR, tL = tau[..., 0], tau[..., 1]
    a, kap = k["a"], k["kappa"]
    b1 = tR + tL + f0[..., 0] + f0[..., 1]
    b2 = f0[..., 2] - kap * (tR + tL)
    b3 = f0[..., 3]
    m_ss = 4 * a * a * k["m_t"] + 2 * k["I_a"]
    m_s1 = 2 * a * k["c1"] * np.cos(t1)
    m_s2 = 2 * a * k["c2"] * np.cos(t2)
    m11, m22 = k["M11"], k["M22"]
    m12 = k["m12"] * np.cos(t1 - t2)
    acc_s, acc_1, acc_2 = _solve_pitch(m_ss, m_s1, m_s2, m11, m12, m22, b1, b2, b3)
    acc_d = (tR - tL) / (2 * (k["I_a"] + 2 * k["J"]))
    return np.stack([acc_s + acc_d, acc_s - acc_d, acc_1, acc_2], axis=-1)


def _kinematics(s: np.ndarray, qdd: np.ndarray, k: dict[str, Any]) -> np.ndarray:
    wR, wL, t3 = s[..., 4], s[..., 5], s[..., 8]
    v = k["a"] * (wR + wL)
    om = k["r_w"] * (wR - wL)
    c3, s3 = np.cos(t3), np.sin(t3)
    out = np.empty(s.shape)
    out[..., 0] = v * c3 - k["P"] * om * s3
    out[..., 1] = v * s3 + k["P"] * om * c3
    out[..., 2] = s[..., 6]
    out[..., 3] = s[..., 7]
    out[..., 4] = qdd[..., 0]
    out[..., 5] = qdd[..., 1]
    out[..., 6] = qdd[..., 2]
    out[..., 7] = qdd[..., 3]
    out[..., 8] = om
    return out


def _rhs(s: np.ndarray, tau: np.ndarray, k: dict[str, Any]) -> np.ndarray:
    """State derivative under torques: `_accelerations` and `_kinematics` in one pass (the
    inner loop of every simulation; the tests compare it with the two)."""
    t1, t2, w1, w2 = s[..., 2], s[..., 3], s[..., 6], s[..., 7]
    c1_, s1_, c2_, s2_ = np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2)
    cd, sd = np.cos(t1 - t2), np.sin(t1 - t2)
    a, kap, g = k["a"], k["kappa"], k["g"]
    ac1, ac2 = a * k["c1"], a * k["c2"]
    tR, tL = tau[..., 0], tau[..., 1]
    tsum = tR + tL
    b1 = tsum + 2 * (ac1 * s1_ * w1 * w1 + ac2 * s2_ * w2 * w2)
    m12 = k["m12"]
    b2 = g * k["c1"] * s1_ - m12 * sd * w2 * w2 - kap * tsum
    b3 = g * k["c2"] * s2_ + m12 * sd * w1 * w1
    m_ss = 4 * a * a * k["m_t"] + 2 * k["I_a"]
    m_s1, m_s2 = 2 * ac1 * c1_, 2 * ac2 * c2_
    m11, m22 = k["M11"], k["M22"]
    acc_s, acc_1, acc_2 = _solve_pitch(m_ss, m_s1, m_s2, m11, m12 * cd, m22, b1, b2, b3)
    acc_d = (tR - tL) / (2 * (k["I_a"] + 2 * k["J"]))
    wR, wL, t3 = s[..., 4], s[..., 5], s[..., 8]
    v = a * (wR + wL)
    om = k["r_w"] * (wR - wL)
    c3, s3 = np.cos(t3), np.sin(t3)
    P = k["P"]
    out = np.empty(s.shape)
    out[..., 0] = v * c3 - P * om * s3
    out[..., 1] = v * s3 + P * om * c3
    out[..., 2] = w1
    out[..., 3] = w2
    out[..., 4] = acc_s + acc_d
    out[..., 5] = acc_s - acc_d
    out[..., 6] = acc_1
    out[..., 7] = acc_2
    out[..., 8] = om
    return out


def torque_rhs(state: Any, tau: Any, params: Parameters | None = None,
               plant: TorquePlant | None = None) -> np.ndarray:
    """Time derivative of the plant state under motor torques ``tau = [τ_R, τ_L]`` [N·m].

    The state layout is `pendubot.plant`'s ``[x, y, θ1, θ2, ω_R, ω_L, ω1, ω2, θ3]`` (ω_R, ω_L the
    absolute wheel speeds φ'). Vectorized over leading axes.

    Examples
    --------
    >>> import numpy as np
    >>> d = torque_rhs(np.zeros(9), [0.1, 0.1])      # forward torque, upright at rest
    >>> bool(d[4] > 0 and d[6] < 0)                   # wheels speed up, the body tips back
    True
    """
    k = (plant or TorquePlant()).constants(params)
    s = as_finite_array(state, "state")
    t = as_finite_array(tau, "tau")
    if s.shape[-1:] != (9,) or t.shape[-1:] != (2,):
        raise InvalidInputError(
            f"state must have shape (..., 9) and tau (..., 2); received {s.shape} and {t.shape}.")
    lead = np.broadcast_shapes(s.shape[:-1], t.shape[:-1])
    s, t = np.broadcast_to(s, (*lead, 9)), np.broadcast_to(t, (*lead, 2))
    return _rhs(s, t, k)


def energy(state: Any, params: Parameters | None = None, plant: TorquePlant | None = None
           ) -> np.ndarray:
    """Mechanical energy ``T + U`` [J] of the torque-level model (module docstring), (...,).

    Examples
    --------
    >>> import numpy as np
    >>> float(energy(np.zeros(9))) > 0                 # upright: potential energy only
    True
    """
    k = (plant or TorquePlant()).constants(params)
    s = as_finite_array(state, "state")
    if s.shape[-1:] != (9,):
        raise InvalidInputError(f"state must have shape (..., 9); received {s.shape}.")
    qd = s[..., [4, 5, 6, 7]]
    M = _mass(s[..., 2], s[..., 3], k)
    T = 0.5 * np.einsum("...i,...ij,...j->...", qd, M, qd)
    U = k["g"] * (k["c1"] * np.cos(s[..., 2]) + k["c2"] * np.cos(s[..., 3]))
    return T + U


def ideal_torque(state: np.ndarray, alpha: np.ndarray, k: dict[str, Any]) -> np.ndarray:
    """The torques that give the wheels the accelerations ``alpha`` exactly (computed torque).

    With ``q'' = (α_R, α_L, θ1'', θ2'')`` the four equations ``M q'' = f_0 + Bτ τ`` have the four
    unknowns ``(τ_R, τ_L, θ1'', θ2'')``: ``[−Bτ, M[:, 2:]] [τ; θ''] = f_0 − M[:, :2] α``.
    """
    M = _mass(state[..., 2], state[..., 3], k)
    rhs = _bias(state, k) - np.einsum("...ij,...j->...i", M[..., :, :2], alpha)
    A = np.concatenate([-np.broadcast_to(_torque_map(k), (*state.shape[:-1], 4, 2)), M[..., :, 2:]], axis=-1)
    return np.linalg.solve(A, rhs[..., None])[..., :2, 0]


@dataclass(frozen=True, eq=False)
class TorqueSimulation(StateSignals):
    """A closed-loop run on the torque-level plant over ``N`` runs.

    Attributes
    ----------
    t : array (K+1,)
    states : array (N, K+1, 9)
        Plant states at the samples (`pendubot.plant` layout).
    u : array (N, K, 2)
        The controller's wheel-acceleration commands [rad/s²].
    tau : array (N, K, 2)
        Motor torques at the end of each sample [N·m]; ``peak_tau`` is the largest |τ| over all
        integration steps.
    peak_tau : array (N,)
    plant : TorquePlant
    """

    t: np.ndarray
    states: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    peak_tau: np.ndarray
    plant: TorquePlant

    def __repr__(self) -> str:
        N, K1, _ = self.states.shape
        return (f"TorqueSimulation(N={N}, samples={K1}, loop={self.plant.loop!r}, "
                f"reaction={self.plant.reaction}, peak|tau|={self.peak_tau.max():.3g} N·m)")



def _per_run(v: Any, N: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(v, dtype=float), (N,)).copy()


def run_torque_plant(
    law: Callable[[int, np.ndarray], np.ndarray],
    x0: Any,
    *,
    T: float,
    Ts: float = 0.01,
    params: Parameters | None = None,
    plant: TorquePlant | None = None,
    delay: Any = 0,
    sensor_noise: Any = None,
    alpha_max: float | None = None,
    omega_max: float | None = None,
    noise_std: float = 0.0,
    seed: int = 0,
    n_sub: int | None = None,
) -> TorqueSimulation:
    """Sampled-data loop on the torque-level plant with a law ``law(k, measured_state)``.

    Parameters
    ----------
    law : callable
        ``(k, state (N, 9)) -> (N, 2)`` wheel-acceleration commands [rad/s²].
    x0 : array (9,) or (N, 9)
    T, Ts : float
    params : Parameters, optional
    plant : TorquePlant, optional
        Numeric fields may be (N,) arrays (one value per run).
    delay : float or array (N,)
        Computation delay in samples, ≥ 0: the command computed from the sample at k is applied
        from ``(k + delay) Ts`` (the fractional part rounded to the RK4 step ``Ts / n_sub``);
        then the Figure 4 integrator forms ``ω_ref = ω + Ts α`` from the speed at that moment.
    sensor_noise : array (9,) or (N, 9), optional
        Standard deviations added to the measured state (e.g. θ1, θ2, ω1, ω2 entries). One
        standard-normal draw per sample and state is shared by all runs (scaled by each run's
        levels), so that runs that differ in one level see the same noise sequence.
    alpha_max, omega_max : float, optional
        Firmware clamps of the commanded acceleration and speed reference.
    noise_std, seed
        Gaussian noise on the acceleration command [rad/s²]; the seed of every draw.
    n_sub : int, optional
        RK4 steps per sample (default: ``τ_loop / 2`` or finer, at least 10).
    """
    p = _check_params(params)
    pl = plant or TorquePlant()
    s = as_finite_array(x0, "x0")
    if s.ndim == 1:
        s = s[None]
    if s.ndim != 2 or s.shape[1] != 9:
        raise InvalidInputError(f"x0 must have shape (9,) or (N, 9); received {np.shape(x0)}.")
    N = s.shape[0]
    T = as_positive_scalar(T, "T")
    Ts = as_positive_scalar(Ts, "Ts")
    n_steps = round(T / Ts)
    if n_steps < 1 or abs(n_steps * Ts - T) > 1e-9 * max(1.0, T):
        raise InvalidInputError(f"T = {T} must be a positive multiple of Ts = {Ts}.")
    dl = np.broadcast_to(as_finite_array(delay, "delay"), (N,))
    if np.any(dl < 0):
        raise InvalidInputError(f"delay must be >= 0 (samples); received {delay!r}.")
    sig = np.zeros((N, 9)) if sensor_noise is None else np.broadcast_to(
        as_finite_array(sensor_noise, "sensor_noise"), (N, 9))
    k = pl.constants(p)
    k = {n: (v if np.ndim(v) == 0 else _per_run(v, N)) for n, v in k.items()}
    I_eff = k["I_a"] + k["a"] ** 2 * k["m_t"]
    tl = _per_run(pl.tau_loop, N)
    kp, ki = I_eff / tl, I_eff / tl / (4 * tl)
    ts_ = None if pl.stall_torque is None else _per_run(pl.stall_torque, N)
    w0 = None if pl.no_load_speed is None else _per_run(pl.no_load_speed, N)
    if n_sub is None:
        n_sub = max(10, int(np.ceil(2 * Ts / tl.min())))
    h = Ts / n_sub
    d_int = np.floor(dl + 0.5 / n_sub).astype(int)  # whole samples, then the switch substep
    d_sub = np.rint((dl - d_int) * n_sub).astype(int).clip(0, n_sub - 1)
    rng = np.random.default_rng(seed)
    cmd_noise = as_positive_scalar(noise_std, "noise_std", allow_zero=True) * rng.standard_normal((N, n_steps, 2))
    meas_rng = np.random.default_rng([seed, 11])
    states = np.empty((N, n_steps + 1, 9))
    states[:, 0] = s
    u_log = np.zeros((N, n_steps, 2))
    tau_log = np.zeros((N, n_steps, 2))
    peak_tau = np.zeros(N)
    hist = np.zeros((int(d_int.max()) + 1, N, 2))  # hist[j] = command from j samples ago
    # the speed reference in force (the loop starts holding the current speed) and the
    # acceleration command in force, both set when a run's new command takes over
    wref = (s[:, 4:6] - s[:, 6:7]) if pl.loop == "relative" else s[:, 4:6].copy()
    held = np.zeros((N, 2))
    xi = np.zeros((N, 2))  # PI integrator states
    rows = np.arange(N)

    relative = pl.loop == "relative"
    lim_lo = lim_hi = None
    if ts_ is not None:
        lim_lo, lim_hi = -ts_[:, None], ts_[:, None]
    slope = None if (ts_ is None or w0 is None) else (ts_ / w0)[:, None]
    kp_, ki_ = kp[:, None], ki[:, None]

    def measured_speed(st: np.ndarray) -> np.ndarray:
        return st[:, 4:6] - st[:, 6:7] if relative else st[:, 4:6]

    def torque(st: np.ndarray, xi_: np.ndarray, wref: np.ndarray, alpha: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
        if pl.loop == "ideal":
            return ideal_torque(st, alpha, k), np.zeros_like(xi_)
        e = wref - measured_speed(st)
        raw = kp_ * e + ki_ * xi_
        if lim_lo is None or lim_hi is None:  # both set or neither
            return raw, e
        lo, hi = lim_lo, lim_hi
        if slope is not None:  # DC motor line: τ_s (±1 − ω_m/ω_0), ω_m the encoder speed
            back = slope * (st[:, 4:6] - st[:, 6:7])
            lo, hi = lo - back, hi - back
        tq = np.minimum(np.maximum(raw, lo), hi)
        # conditional integration: no integration while saturated in the direction of e
        sat = ((raw > hi) & (e > 0)) | ((raw < lo) & (e < 0))
        return tq, np.where(sat, 0.0, e)

    def deriv(st: np.ndarray, xi_: np.ndarray, wref: np.ndarray, alpha: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tq, dxi = torque(st, xi_, wref, alpha)
        return _rhs(st, tq, k), dxi, tq

    for step in range(n_steps):
        meas = s + sig * meas_rng.standard_normal(9)
        u = np.asarray(law(step, meas), dtype=float)
        hist = np.roll(hist, 1, axis=0)
        hist[0] = u
        new = hist[d_int, rows] + cmd_noise[:, step]  # (zero before the first delayed command)
        if alpha_max is not None:
            new = np.clip(new, -alpha_max, alpha_max)
        for j in range(n_sub):
            switch = d_sub == j
            if switch.any():  # the new command takes over: Figure 4 integrator from the speed now
                w_new = measured_speed(s) + Ts * new
                if omega_max is not None:
                    w_new = np.clip(w_new, -omega_max, omega_max)
                wref = np.where(switch[:, None], w_new, wref)
                held = np.where(switch[:, None], new, held)
            k1, d1, t1 = deriv(s, xi, wref, held)
            k2, d2, _t = deriv(s + 0.5 * h * k1, xi + 0.5 * h * d1, wref, held)
            k3, d3, _t = deriv(s + 0.5 * h * k2, xi + 0.5 * h * d2, wref, held)
            k4, d4, _t = deriv(s + h * k3, xi + h * d3, wref, held)
            s = s + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
            xi = xi + (h / 6) * (d1 + 2 * d2 + 2 * d3 + d4)
            peak_tau = np.maximum(peak_tau, np.abs(t1).max(axis=1))
            bad = ~np.all(np.isfinite(s), axis=1)
            if bad.any():  # a run that blew up stays frozen at NaN
                s[bad] = np.nan
        u_log[:, step] = u
        tau_log[:, step] = torque(s, xi, wref, held)[0]
        states[:, step + 1] = s
    return TorqueSimulation(np.arange(n_steps + 1) * Ts, states, u_log, tau_log, peak_tau, pl)


def simulate_torque_plant(
    controller: Any,
    x0: Any,
    *,
    T: float = 5.0,
    Ts: float = 0.01,
    params: Parameters | None = None,
    plant: TorquePlant | None = None,
    **options: Any,
) -> TorqueSimulation:
    """Regulation of a controller (``controller(x, theta3)``, the paper's interface) on the
    torque-level plant. A reference-aware controller (with ``for_regulation``) parks at the
    initial heading. ``options`` go to [run_torque_plant][pendubot.torque.run_torque_plant].

    Examples
    --------
    >>> import pendubot
    >>> c = pendubot.certified_design().controller
    >>> sim = simulate_torque_plant(c, pendubot.initial_state(0.05, 0.05), T=0.5)
    >>> bool(sim.peak("theta1")[0] < 0.2)
    True
    """
    s0 = as_finite_array(x0, "x0")
    s0 = s0.reshape(-1, 9) if s0.shape[-1:] == (9,) else s0
    law = controller
    if hasattr(controller, "for_regulation"):
        law = controller.for_regulation(s0[:, 8])
    return run_torque_plant(lambda k, s: law(s[:, :8], s[:, 8]), s0, T=T, Ts=Ts, params=params,
                            plant=plant, **options)


#: Standard deviations of the measured state at multiplier 1 (θ1 0.3° — an IMU —, θ2 0.1° — a
#: potentiometer —, pitch rates 0.02 rad/s): `pendubot.Realism`'s levels, an assumption.
SENSOR_NOISE = np.array([0, 0, np.deg2rad(0.3), np.deg2rad(0.1), 0, 0, 0.02, 0.02, 0.0])

#: A Figure 3 run (8.6° initial tilts, 17–19° peak) has fallen beyond this tilt [deg].
UPRIGHT_DEG = 30.0

#: Balanced at the end: both angles within this [deg] over the last second (sensor noise makes
#: the tilt jitter by about 1° at multiplier 1; a limit cycle or a slow fall exceeds it).
BALANCED_DEG = 2.0

#: The levels each margin sweep tries (ascending severity).
SWEEPS: dict[str, tuple[float, ...]] = {
    "delay": (0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.5, 2.0, 3.0),
    "sensor_noise": (0.0, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0),
    "stall_torque": (0.6, 0.4, 0.3, 0.2, 0.15, 0.1, 0.07, 0.05),
    "tau_loop": (0.002, 0.005, 0.01, 0.02, 0.05, 0.1),
}


@dataclass(frozen=True)
class TorqueMargins:
    """How far each imperfection of the torque-level plant can go before the Figure 3 run fails.

    Every sweep changes one thing from the nominal case (the assumed `ASSUMED` motor and loop,
    one sample of delay, sensor noise ×1); a run succeeds when it stays upright (|θ1|, |θ2| ≤
    `UPRIGHT_DEG`) and, for a certified controller, inside its validity region, and is balanced at
    the end (within `BALANCED_DEG` over the last second). ``limits[name]`` is the most severe level of ``SWEEPS[name]`` up to which *every*
    level succeeds (None: even the mildest fails); ``success[name]`` the per-level outcomes.

    Attributes
    ----------
    label : str
    reaction : bool
    nominal_success : bool
    nominal_position : float
        Distance of the paper's point from the origin at the end [m].
    nominal_final_angle : float
        max(|θ1|, |θ2|) over the last second [rad].
    nominal_peak_torque : float
        [N·m]
    limits : dict
    success : dict
    """

    label: str
    reaction: bool
    nominal_success: bool
    nominal_position: float
    nominal_final_angle: float
    nominal_peak_torque: float
    limits: dict[str, Any] = field(repr=False)
    success: dict[str, np.ndarray] = field(repr=False)

    def __repr__(self) -> str:
        lim = ", ".join(f"{k} {v}" for k, v in self.limits.items())
        return (f"TorqueMargins({self.label!r}, reaction={self.reaction}, nominal "
                f"{'ok' if self.nominal_success else 'FAILS'}, {lim})")


def _judge(sim: TorqueSimulation, controller: Any, params: Parameters) -> np.ndarray:
    st = np.where(np.isfinite(sim.states), sim.states, np.inf)
    up = np.abs(st[:, :, 2:4]).max(axis=(1, 2)) <= np.deg2rad(UPRIGHT_DEG)
    last = max(1, round(1.0 / float(sim.t[1] - sim.t[0])))  # the last second
    balanced = np.abs(st[:, -last:, 2:4]).max(axis=(1, 2)) < np.deg2rad(BALANCED_DEG)
    rate = np.abs(params.r / params.w * (st[:, :, 4] - st[:, :, 5])).max(axis=1)
    valid = rate <= getattr(controller, "heading_rate_max", np.inf)
    return np.asarray(up & balanced & valid)


def torque_margins(
    controller: Any,
    *,
    label: str = "",
    reaction: bool = True,
    T: float = 5.0,
    params: Parameters | None = None,
    sweeps: dict[str, tuple[float, ...]] | None = None,
    seed: int = 0,
) -> TorqueMargins:
    """The Figure 3 run on the torque-level plant, nominal and swept (see `TorqueMargins`).

    All levels of all sweeps and the nominal case are the runs of one vectorized simulation.

    Examples
    --------
    >>> import pendubot
    >>> m = torque_margins(pendubot.certified_design().controller, reaction=False, T=2.0,
    ...                    sweeps={"delay": (1.0,)})
    >>> m.nominal_success, m.limits["delay"]
    (True, 1.0)
    """
    from .simulate import initial_state

    p = _check_params(params)
    sw = SWEEPS if sweeps is None else sweeps
    unknown = set(sw) - set(SWEEPS)
    if unknown:
        raise InvalidInputError(f"sweeps: unknown names {sorted(unknown)}; use {sorted(SWEEPS)}.")
    x0 = initial_state()
    # every level of every sweep is one run of a single vectorized simulation; run 0 is nominal
    nominal = {"delay": 1, "sensor_noise": 1.0, "stall_torque": ASSUMED["stall_torque"],
               "tau_loop": ASSUMED["tau_loop"]}
    cols: dict[str, list[float]] = {name: [v] for name, v in nominal.items()}
    owner: list[str] = ["nominal"]
    for name, levels in sw.items():
        for lv in levels:
            for other in nominal:
                cols[other].append(lv if other == name else nominal[other])
            owner.append(name)
    n = len(owner)
    plant = TorquePlant(reaction=reaction, stall_torque=np.array(cols["stall_torque"]),
                        tau_loop=np.array(cols["tau_loop"]))
    sim = simulate_torque_plant(
        controller, np.repeat(x0[None], n, axis=0), T=T, params=p, plant=plant,
        delay=np.array(cols["delay"]).astype(int),
        sensor_noise=np.array(cols["sensor_noise"])[:, None] * SENSOR_NOISE, seed=seed)
    ok_all = _judge(sim, controller, p)
    who = np.array(owner)
    ok_nom = bool(ok_all[0])
    success = {name: ok_all[who == name] for name in sw}
    limits: dict[str, Any] = {}
    for name, ok in success.items():
        levels = sw[name]
        first_bad = int(np.argmin(ok)) if not ok.all() else len(levels)
        limits[name] = None if first_bad == 0 else levels[first_bad - 1]
    st = sim.states[0]
    return TorqueMargins(
        label=label, reaction=reaction, nominal_success=ok_nom,
        nominal_position=float(np.hypot(st[-1, 0], st[-1, 1])),
        nominal_final_angle=float(np.abs(st[-round(1.0 / 0.01):, 2:4]).max()),
        nominal_peak_torque=float(sim.peak_tau[0]), limits=limits, success=success)


def reaction_sigmas(params: Parameters | None = None, plant: TorquePlant | None = None
                    ) -> dict[str, float]:
    """σ1…σ6 of the pitch rows (11) *with* the motors' reaction torque (module docstring).

    The wheels prescribed, linearized at the upright: ``M_r θ'' = G θ − b s''`` with
    ``M_r = M0 + κ [[r c1, r c2], [0, 0]]``, ``G = diag(g c1, g c2)``,
    ``b = [c1 + κ (r m_t + 2 I_a / r), c2]`` and ``s'' = (r/2)(α_R + α_L)`` — the same keys and
    meaning as [pendubot.sigmas][pendubot.sigmas], which it equals with ``reaction=False``.

    Examples
    --------
    >>> s = reaction_sigmas()
    >>> round(s["sigma1"], 2), round(s["sigma3"], 4)
    (94.79, -0.2218)
    """
    p = _check_params(params)
    k = (plant or TorquePlant()).constants(p)
    kap = k["kappa"]
    M0 = mass_matrix(0.0, 0.0, p)
    c1, c2, r = k["c1"], k["c2"], p.r
    Mr = M0 + kap * np.array([[r * c1, r * c2], [0.0, 0.0]])
    G = np.diag([p.g * c1, p.g * c2])
    b = np.array([c1 + kap * (r * k["m_t"] + 2 * float(k["I_a"]) / r), c2])
    Ai = np.linalg.solve(Mr, G)
    Bi = -np.linalg.solve(Mr, b) * (r / 2)
    return {"sigma1": float(Ai[0, 0]), "sigma2": float(Ai[0, 1]), "sigma3": float(Bi[0]),
            "sigma4": float(Ai[1, 0]), "sigma5": float(Ai[1, 1]), "sigma6": float(Bi[1])}
