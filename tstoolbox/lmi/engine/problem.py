"""The problem layer: one LMI theorem = one [Problem][tstoolbox.lmi.engine.problem.Problem] subclass.

A theorem module declares

* its **data** — a [StateData][tstoolbox.lmi.engine.problem.StateData]: the model's vertex matrices
  plus any extra arrays (``Bw``, ``Cz``, given gains ``K`` …), each with the *role* that says how
  it transforms under the reductions ``x = T x̃`` (states), ``u = S ũ`` (inputs) and, for
  continuous models, the time scaling ``A, B → c A, c B``;
* its **variables and conditions** — ``build(prog, d)`` declares decision matrices by their
  *role* (``role="state"`` for ``X = T X̃ T``, ``"input_state"`` for ``M_j = K_j X``, …:
  ``tstoolbox.lmi.engine.program.VARIABLE_ROLES``) and adds the LMIs, written with the blocks
  of the theorem; the slack matrices of relaxations take the law of the blocks that create
  them, so a theorem writes no scale law;
* its **read-back** — ``read_back(values, d)`` turns the decision matrices (original
  coordinates) into what the user receives (gains, γ, …).

The shared pipeline ([solve_problem][tstoolbox.lmi.engine.pipeline.solve_problem]) does the rest:
scaling, solving, the numpy certificate, the Farkas check, the relative-margin re-solve, the
final check in the original coordinates and the timing. ``build`` is called on the *scaled* data
to solve and on the *original* data for the final check, so it must use only ``d``.

Roles of data arrays (``T = diag(t)``, ``S = diag(s)``, ``c`` the time scale; per-vertex arrays
have a leading axis):

| role | scaled value | typical arrays |
| --- | --- | --- |
| ``"A"`` | ``c T⁻¹ A T`` | ``A_i``, closed-loop ``A_i + B_i K_j`` |
| ``"Bu"`` | ``c T⁻¹ B S`` | the control-input matrices ``B_i`` (the model's ``B`` has it) |
| ``"B"`` | ``T⁻¹ B`` | ``Bw_i`` (not time-scalable), an observer gain ``L_i``, a point ``x0`` (a column) |
| ``"Bw"`` | ``c T⁻¹ B`` | a disturbance input ``Bw_i`` of a time-scalable problem (a rate, like ``B``) |
| ``"Du"`` | ``D S`` | an input feedthrough ``Dzu_i`` (``z = … + Dzu u``) |
| ``"K"`` | ``S⁻¹ K T`` | a state-feedback gain ``K_j`` |
| ``"C"`` | ``C T`` | ``C_i``, ``Cz_i``, half-space normals ``H`` |
| ``"X"`` | ``T⁻¹ S T⁻¹`` | matrices compared with ``X``: an ellipsoid ``S`` of initial states (``X ⪰ S``), the ``I`` of ``X ⪯ x̄ I`` |
| ``None`` | unchanged | ``Dzu``, ``Dzw``, scalars |

(A role-``"X"`` matrix ``S`` stands where ``X = T X̃ T`` stands, so ``X ⪰ S ⇔ X̃ ⪰ T⁻¹ S T⁻¹``: the
scaled LMI is congruent to the original one. A point ``x0`` in ``[[1, x0ᵀ], [x0, X]] ⪰ 0`` is
a column with role ``"B"``.)

The input scaling ``S`` and the time scale ``c`` are used only for problems that declare they
support them (``Problem.input_scalable``, ``Problem.time_scalable``); otherwise ``S = I``,
``c = 1`` and the roles ``"Bu"``/``"K"``/``"Bw"``/``"Du"`` act like ``"B"``/``"C"``/``"B"``/``None``.
Role ``"B"`` is not time-scaled: a time-scalable problem states a rate such as ``Bw`` with role
``"Bw"``.

Examples
--------
>>> import numpy as np
>>> from tstoolbox import TSModel
>>> from tstoolbox.lmi.engine.problem import StateData
>>> m = TSModel.from_vertices([[[0.0, 1.0], [-2.0, -1.0]]], [[[0.0], [1.0]]])
>>> d = StateData(m, Cz=(np.array([[1.0, 0.0]]), "C"))
>>> ds = d.scaled(np.array([2.0, 0.5]))
>>> ds.A[0]
array([[ 0.  ,  0.25],
       [-8.  , -1.  ]])
>>> ds["Cz"]
array([[2., 0.]])
>>> StateData(m, S=(np.eye(2), "X")).scaled(np.array([2.0, 0.5]))["S"]
array([[0.25, 0.  ],
       [0.  , 4.  ]])
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ...errors import InvalidInputError
from ...model.tsmodel import TSModel
from .program import LMIProgram

__all__ = ["ROLES", "Objective", "Problem", "StateData"]

ROLES = ("A", "B", "Bu", "Bw", "C", "Du", "K", "X", None)


def _scale(arr: np.ndarray, role: str | None, t: np.ndarray, s: np.ndarray | None = None,
           c: float = 1.0) -> np.ndarray:
    """``arr`` in scaled coordinates by its role (``t`` states, ``s`` inputs, ``c`` time)."""
    if role is None:
        return arr
    if role == "A":
        out = arr * t[None, :] / t[:, None] if arr.ndim == 2 else \
            arr * t[..., None, :] / t[..., :, None]
        return out * c if c != 1.0 else out
    if role == "B":
        return arr / t[:, None]
    if role == "Bu":
        out = arr / t[:, None]
        if s is not None:
            out = out * s
        return out * c if c != 1.0 else out
    if role == "Bw":
        out = arr / t[..., :, None]
        return out * c if c != 1.0 else out
    if role == "Du":
        return arr * s if s is not None else arr
    if role == "C":
        return arr * t
    if role == "K":
        out = arr * t
        return out / s[:, None] if s is not None else out
    if role == "X":
        return arr / t[..., :, None] / t[..., None, :]
    raise ValueError(f"unknown data role {role!r}; use one of {ROLES}")


class StateData:
    """A problem's numbers, in original or state-scaled coordinates.

    Parameters
    ----------
    model : TSModel
        Supplies ``A`` (role "A"), ``B`` (role "Bu") and ``C`` (role "C", may be None), ``dt``.
    **arrays : (array, role) pairs
        Extra data with their role (see the module docstring).

    Attributes
    ----------
    model : TSModel
        The original model (metadata: premises, dt, validity); its arrays are *not* scaled.
    A, B, C : arrays
        The vertex matrices in this data's coordinates.
    input_scale : array (m,)
        The input scaling ``s`` of ``u = S ũ`` (ones when there is none).
    region_scale : float
        The time scale ``c`` (continuous models: ``A, B → c A, c B`` and every region
        ``s → c s``; 1 for none). A time-scalable problem builds its region LMIs with it.

    The state scaling ``t`` these data are in is kept privately; ``repr`` says whether the
    data are scaled.
    """

    __slots__ = ("A", "B", "C", "_arrays", "_frame", "_input_diag", "_roles", "_state_diag",
                 "_time_factor", "model")

    def __init__(self, model: TSModel, **arrays: tuple[Any, str | None]) -> None:
        self.model = model
        self.A = np.asarray(model.A)
        self.B = np.asarray(model.B)
        self.C = None if model.C is None else np.asarray(model.C)
        self._state_diag: np.ndarray | None = None
        self._input_diag: np.ndarray | None = None
        self._time_factor: float = 1.0
        self._frame = False
        self._arrays: dict[str, np.ndarray | None] = {}
        self._roles: dict[str, str | None] = {}
        for name, (arr, role) in arrays.items():
            if role not in ROLES:
                raise ValueError(f"data {name!r}: unknown role {role!r}; use one of {ROLES}")
            self._arrays[name] = None if arr is None else np.asarray(arr, dtype=float)
            self._roles[name] = role

    # ------------------------------------------------------------------ access
    def __getitem__(self, name: str) -> Any:
        return self._arrays[name]

    def __contains__(self, name: str) -> bool:
        return name in self._arrays

    def get(self, name: str, default: Any = None) -> Any:
        """``self[name]`` or ``default``."""
        return self._arrays.get(name, default)

    @property
    def is_discrete(self) -> bool:
        """Whether the model is discrete (``dt`` set)."""
        return bool(self.model.is_discrete)

    @property
    def n(self) -> int:
        """Number of states."""
        return int(self.A.shape[-1])

    @property
    def m(self) -> int:
        """Number of inputs."""
        return int(self.B.shape[-1])

    @property
    def r(self) -> int:
        """Number of vertices."""
        return int(self.A.shape[0])

    @property
    def region_scale(self) -> float:
        """The factor of the regions' ``L`` in these coordinates (the time scale ``c``)."""
        return self._time_factor

    @property
    def solved_frame(self) -> bool:
        """True when these are the pipeline's *equivariant* coordinates (its units retry,
        `tstoolbox.lmi.engine.pipeline`): the same numbers in every unit of each state, of the
        inputs and of time. A problem states its normalizations (default bounds, no part of
        the theorem) in these coordinates then, so that they are the same for every unit;
        elsewhere in the user's coordinates, as documented."""
        return self._frame

    def in_solved_frame(self) -> StateData:
        """A copy marked `solved_frame`."""
        out = self.scaled(None)
        out._frame = True
        return out

    @property
    def input_scale(self) -> np.ndarray:
        """The input scaling ``s`` (ones when there is none)."""
        return np.ones(self.m) if self._input_diag is None else self._input_diag

    # ------------------------------------------------------------------ the reduction
    def scaled(self, t: np.ndarray | None, s: np.ndarray | None = None,
               c: float = 1.0) -> StateData:
        """The same data in ``x̃ = T⁻¹ x`` (``T = diag(t)``), ``ũ = S⁻¹ u`` (``S = diag(s)``) and
        time scale ``c``; ``t=None`` with ``s=None``, ``c=1``: a copy."""
        out = StateData.__new__(StateData)
        out.model = self.model
        out._roles = dict(self._roles)
        out._frame = self._frame
        if t is None and s is None and c == 1.0:
            out.A, out.B, out.C, out._state_diag = self.A, self.B, self.C, self._state_diag
            out._input_diag, out._time_factor = self._input_diag, self._time_factor
            out._arrays = dict(self._arrays)
            return out
        t = np.ones(self.n) if t is None else np.asarray(t, dtype=float)
        sv = None if s is None else np.asarray(s, dtype=float)
        c = float(c)
        base = np.ones_like(t) if self._state_diag is None else self._state_diag
        out._state_diag = base * t
        out._input_diag = sv if self._input_diag is None else (self._input_diag if sv is None else self._input_diag * sv)
        out._time_factor = self._time_factor * c
        out.A = _scale(self.A, "A", t, sv, c)
        out.B = _scale(self.B, "Bu", t, sv, c)
        out.C = None if self.C is None else _scale(self.C, "C", t)
        out._arrays = {k: (None if v is None else _scale(v, self._roles[k], t, sv, c))
                       for k, v in self._arrays.items()}
        return out

    def __repr__(self) -> str:
        extra = ", ".join(f"{k}[{r}]" for k, r in self._roles.items())
        sc = "original coordinates" if self._state_diag is None else "scaled"
        return (f"StateData(n={self.n}, m={self.m}, r={self.r}, "
                f"{'discrete' if self.is_discrete else 'continuous'}, {sc}"
                f"{', ' + extra if extra else ''})")


class Problem(ABC):
    """One LMI theorem: its data, decision variables, conditions and read-back.

    Subclasses set ``name`` (class attribute; it becomes ``Certificate.problem``) and, in
    ``__init__``, validate their inputs and set ``self.conditions`` (a label of the condition
    set, e.g. the relaxation's name), ``self.region`` and the data returned by `data`.

    Examples
    --------
    A minimal theorem — quadratic stability of the open-loop vertices, continuous time
    (``A_i X + X A_iᵀ ≺ 0``):

    >>> import numpy as np
    >>> from tstoolbox import TSModel
    >>> from tstoolbox.lmi.engine.problem import Problem, StateData
    >>> from tstoolbox.lmi.engine.pipeline import solve_problem
    >>> from tstoolbox.lmi.engine.options import SolveOptions
    >>> class Lyapunov(Problem):
    ...     name = "lyapunov_demo"
    ...     def __init__(self, model):
    ...         self._data = StateData(model)
    ...         self.conditions, self.region = "vertex", None
    ...     def data(self):
    ...         return self._data
    ...     def build(self, prog, d):
    ...         X = prog.symmetric("X", d.n, role="state")
    ...         prog.add("X > 0", -X, "strict")
    ...         prog.add("X <= I", X - np.eye(d.n), "normalization")
    ...         for i in range(d.r):
    ...             prog.add(f"vertex {i}", d.A[i] @ X + X @ d.A[i].T, "strict")
    >>> m = TSModel.from_vertices([[[-1.0, 2.0], [0.0, -3.0]]], np.zeros((2, 1)))
    >>> solve_problem(Lyapunov(m), SolveOptions()).certificate.status
    'feasible'
    """

    name: ClassVar[str] = ""
    conditions: str = ""
    region: Any = None
    #: False when the conditions are stated in the original coordinates in a way a diagonal
    #: state scaling would change (e.g. a ball ‖x0‖ ≤ φ): the pipeline then solves unscaled.
    scalable: bool = True
    #: True when the theorem is written for an input scaling ``u = S ũ``: every input-side
    #: array has role "Bu" or "K", every input-side variable the law ``"S"`` (e.g. ``M_j = S M̃_j T``)
    #: and any bound on such a variable is stated for its original value (``d.input_scale``).
    input_scalable: bool = False
    #: True when the theorem is invariant under the time scaling of a continuous model
    #: (``A, B → c A, c B``, rates such as ``Bw`` with role ``"Bw"``, regions and rate bounds
    #: built with ``d.region_scale``): every LMI is then a positive multiple of a congruent
    #: copy of itself at decision values related by the declared laws' powers of ``c`` (for
    #: most theorems: ``c`` times itself at the *same* values).
    time_scalable: bool = False

    @abstractmethod
    def data(self) -> StateData:
        """The problem's data in original coordinates."""

    @abstractmethod
    def build(self, prog: LMIProgram, d: StateData) -> None:
        """Declare the decision variables (by their roles) and add the LMIs."""

    def objective(self) -> Objective | None:
        """The one scalar this theorem optimizes, or None (a feasibility problem).

        Return an [Objective][tstoolbox.lmi.engine.optimize.Objective]: its name, "minimize"
        or "maximize", ``at(v)`` (this problem re-parameterised at ``v``), the necessary bound
        with its reason and ``certifies(values, outputs)`` (the exact value the decision matrices
        certify). [optimize][tstoolbox.lmi.engine.optimize.optimize] does the rest: the
        certified end carries a checked certificate, the other end a proof.
        """
        return None

    def read_back(self, values: Mapping[str, np.ndarray], d: StateData) -> dict[str, Any]:
        """What the user receives, from the decision matrices in original coordinates."""
        return {}

    def check_values(self, values: Mapping[str, np.ndarray],
                     outputs: Mapping[str, Any]) -> dict[str, np.ndarray]:
        """Decision values rebuilt from what the user receives, for the final check.

        Default: the values themselves. PDC synthesis returns ``M_j = K_j X`` from the gains
        the user gets, so an error in the gain extraction cannot pass the final check.
        """
        return dict(values)

    def description(self) -> str:
        """A plain sentence: what is checked and why it suffices."""
        return self.__doc__.strip().splitlines()[0] if self.__doc__ else self.name

    def state_size_in(self, d: StateData) -> float:
        """The size of the states the conditions speak of, in the coordinates of ``d`` (e.g.
        ``|x0|`` for an x0 point): the pipeline solves in states of that size (``X̃ ~ 1``).
        Default: the attribute ``state_size`` (1 when absent), the same in every coordinates;
        a problem whose size depends on the units of each state overrides this, so that the
        scaling the pipeline chooses is equivariant."""
        return float(getattr(self, "state_size", 1.0) or 1.0)

    def scaling_hint(self, d: StateData) -> np.ndarray | None:
        """A Lyapunov-like n×n SPD matrix whose diagonal suggests the state scaling, or None."""
        return None

    def lyapunov(self, values: Mapping[str, np.ndarray]) -> tuple[Any, Any]:
        """``(X, P)`` for the certificate's fields (default: ``values["X"]`` and its inverse)."""
        X = values.get("X")
        if X is None:
            return None, None
        try:
            P = np.linalg.inv(X)
        except np.linalg.LinAlgError:
            return X, None
        return X, 0.5 * (P + P.T)

    @staticmethod
    def lyapunov_of_p(values: Mapping[str, np.ndarray]) -> tuple[Any, Any]:
        """``(X, P)`` for a problem whose decision matrix is the Lyapunov matrix ``P`` itself
        (the observers: ``V = eᵀ P e``), ``X = P⁻¹`` symmetrized; ``(None, P)`` if ``P`` is
        singular, ``(None, None)`` without ``P``."""
        P = values.get("P")
        if P is None:
            return None, None
        try:
            X = np.linalg.inv(P)
        except np.linalg.LinAlgError:
            return None, P
        return 0.5 * (X + X.T), P

    def extra(self) -> dict[str, Any]:
        """Extra facts for ``Certificate.extra``."""
        return {}

    def notes(self) -> list[str]:
        """Notes collected while building (added to the description)."""
        return []

    def where_note(self) -> str:
        """What this problem's options change in where the certificate holds, in words ("" by
        default); the pipeline appends it to the certificate's ``extra["where"]`` sentence
        (after `tstoolbox.lmi.engine.results.validity_note`), so
        ``summary()`` states it too."""
        return ""


#: the senses of an [Objective][tstoolbox.lmi.engine.optimize.Objective]
SENSES = ("minimize", "maximize")


@dataclass(frozen=True)
class Objective:
    """The one scalar a theorem optimizes, as declared by ``Problem.objective()``.

    Parameters
    ----------
    name : str
        The scalar's symbol in messages ("γ", "λ", "s", "α").
    sense : {"minimize", "maximize"}
    at : callable
        ``at(v) -> Problem``: the same theorem re-parameterised at the value ``v``.
    bound : float
        The necessary end of the bracket (below which — above when maximizing — no certificate
        exists): a stated necessary condition; ``-inf`` (``+inf`` when maximizing) for none.
    bound_reason : str
        Why ``bound`` holds (reported with the bracket).
    certifies : callable, optional
        ``certifies(values, outputs) -> float``: the exact value the decision matrices
        ``values`` (original coordinates; ``outputs`` what the problem reads back from them,
        e.g. the gains) certify — a Schur complement, a generalized eigenvalue; the engine
        re-checks it. None: a feasible step certifies its own value only.
    certified : float
        A value at which the caller already holds a certificate (the certified end starts
        there; ``nan`` for none). When no step improves on it, the result's certificate is
        None: the caller's own.
    start : float, optional
        First value tried when nothing is certified yet (default: from ``bound`` and ``scale``).
    scale : float
        The scalar's natural size (the first step of the search from 0 or from an infinite end).
    factor : float
        Expansion factor of the search for a first certificate.
    atol : float
        Absolute tolerance of the bracket (with the caller's ``rtol``).
    steps : tuple of float
        Relative steps from the exact certified value to the easy side, tried in order
        (the first whose rebuilt problem passes the margin rule is the certified value).
    about : callable, optional
        ``about(v) -> float | None`` when ``at(v)`` must change the problem (e.g. a region
        intersected with the stability region): the value the solved problem is about, or
        None (no member of the family). Its "infeasible" proves its end there, or nothing.
    proof_reason : str, optional
        Why an end moved by "infeasible" steps holds (default: checked Farkas certificates,
        naming the bounds the user gave, `tstoolbox.lmi.engine.results.infeasible_reason`).
    as_variable : callable, optional
        ``as_variable(prog, v)``: turns the program of ``at(v)`` (built, nothing solved) into
        one whose margin ``t`` optimizes the scalar — the LMIs that hold ``v`` rewritten in a
        new scalar decision variable ``σ``, plus one strict 1×1 LMI ``±(σ − v) ⪯ −|v| t``
        (weight ``|v|``) — and returns the names of the variables it added. With it, the
        first feasible step's answer is improved by one solve of the conditions at a fixed
        margin with the scalar optimized (`tstoolbox.lmi.engine.optimize`); its decision
        matrices are a candidate only, certified (or not) by the same tightening rule.
    """

    name: str
    sense: str
    at: Callable[[float], Problem]
    bound: float = math.nan
    bound_reason: str = ""
    certifies: Callable[[Mapping[str, np.ndarray], Mapping[str, Any]], float] | None = None
    certified: float = math.nan
    start: float | None = None
    scale: float = 1.0
    factor: float = 4.0
    atol: float = 0.0
    steps: tuple[float, ...] = (1e-6, 1e-4, 1e-2)
    about: Callable[[float], float | None] | None = None
    proof_reason: str | None = None
    as_variable: Callable[[Any, float], tuple[str, ...]] | None = None

    def __post_init__(self) -> None:
        if self.sense not in SENSES:
            raise InvalidInputError(f"Objective.sense must be one of {SENSES}; received "
                                    f"{self.sense!r}.")
        if not callable(self.at):
            raise InvalidInputError(f"Objective.at must be callable (v -> Problem); received "
                                    f"{type(self.at).__name__}.")
        if not (self.scale > 0 and math.isfinite(self.scale)):
            raise InvalidInputError(f"Objective.scale must be a finite number > 0; received "
                                    f"{self.scale!r}.")

    @property
    def necessary(self) -> float:
        """``bound``, or the trivial one (``∓inf``) when none is stated."""
        if math.isnan(self.bound):
            return -math.inf if self.sense == "minimize" else math.inf
        return float(self.bound)
