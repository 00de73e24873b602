"""Physical parameters of the prototype (the paper's Table 2).

Everything else in the case study is computed from a [`Parameters`][pendubot.Parameters] instance,
so a different robot is one ``Parameters(m1=..., L1=...)`` away.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from tstoolbox.errors import InvalidInputError

__all__ = ["Parameters"]


@dataclass(frozen=True)
class Parameters:
    """Parameters of the inverted pendulum on a two-wheeled self-balancing car (Table 2).

    All quantities are in SI units. Defaults are the paper's Table 2.

    Attributes
    ----------
    g : float
        Gravitational acceleration [m/s²] (9.8).
    m1 : float
        Mass of the cart (the self-balancing body, joint J1) [kg] (0.9).
    m2 : float
        Mass of the pendulum (joint J2) [kg] (0.1).
    r : float
        Wheel radius [m] (0.0335).
    L1 : float
        Distance from the wheel axle to the pendulum pivot [m] (0.126).
    L2 : float
        Length of the pendulum [m] (0.390).
    w : float
        Distance between the wheels (track width) [m] (0.178).
    P : float
        Distance of the displaced (controlled) point ahead of the axle centre [m] (0.001).
    l1 : float
        Axle to the centre of mass of the cart [m]; default ``L1 / 2``.
    l2 : float
        Pivot to the centre of mass of the pendulum [m]; default ``L2 / 2``.
    I1 : float
        Moment of inertia of the cart about its centre of mass [kg·m²]; default ``m1 L1² / 12``.
    I2 : float
        Moment of inertia of the pendulum about its centre of mass [kg·m²]; default
        ``m2 L2² / 12``.
    m_w, I_w : float or None
        Wheel mass [kg] and wheel inertia [kg·m²]. Table 2 gives neither, and the model does not
        need them: the inputs are the wheel *accelerations* (each motor has its own speed loop),
        so the wheels' kinetic energy (1) drops out of the Euler–Lagrange equations for θ1, θ2.
        They are kept so that a torque-level model can be added later.

    Examples
    --------
    >>> from pendubot import Parameters
    >>> p = Parameters()
    >>> p.l1, round(p.I2, 7)
    (0.063, 0.0012675)
    >>> Parameters(m2=0.2).m2
    0.2
    """

    g: float = 9.8
    m1: float = 0.9
    m2: float = 0.1
    r: float = 0.0335
    L1: float = 0.126
    L2: float = 0.390
    w: float = 0.178
    P: float = 0.001
    l1: float = field(default=None)  # type: ignore[assignment]
    l2: float = field(default=None)  # type: ignore[assignment]
    I1: float = field(default=None)  # type: ignore[assignment]
    I2: float = field(default=None)  # type: ignore[assignment]
    m_w: float | None = None
    I_w: float | None = None

    def __post_init__(self) -> None:
        defaults = {
            "l1": lambda: self.L1 / 2,
            "l2": lambda: self.L2 / 2,
            "I1": lambda: self.m1 * self.L1**2 / 12,
            "I2": lambda: self.m2 * self.L2**2 / 12,
        }
        for name in ("g", "m1", "m2", "r", "L1", "L2", "w", "P"):
            self._check(name, getattr(self, name))
        for name, make in defaults.items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, float(make()))
            self._check(name, getattr(self, name))
        for name in ("m_w", "I_w"):
            if getattr(self, name) is not None:
                self._check(name, getattr(self, name))

    def _check(self, name: str, value: Any) -> None:
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"Parameters.{name} must be a real number; received {value!r}."
            ) from None
        if not math.isfinite(v) or v <= 0:
            raise InvalidInputError(
                f"Parameters.{name} must be a finite number > 0 (SI units); received {value!r}."
            )
        object.__setattr__(self, name, v)

    def replace(self, **changes: Any) -> Parameters:
        """Copy with some fields changed; derived defaults (l1, l2, I1, I2) are recomputed
        unless given explicitly.

        Examples
        --------
        >>> Parameters().replace(L1=0.2).l1
        0.1
        """
        base = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for derived, source in (("l1", "L1"), ("l2", "L2"), ("I1", ("m1", "L1")), ("I2", ("m2", "L2"))):
            srcs = (source,) if isinstance(source, str) else source
            if derived not in changes and any(s in changes for s in srcs):
                base[derived] = None
        base.update(changes)
        return Parameters(**base)
