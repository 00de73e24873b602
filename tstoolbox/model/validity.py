"""Where a TS model holds: its validity region in the state space.

A sector-nonlinearity TS model equals the nonlinear plant only where the premises stay in
their bounds; that is a set of *states* (e.g. ``|x1| ≤ 88°, |x2| ≤ 3 rad/s`` for the
cart-pendulum), which the premise bounds alone do not describe. A
[ValidityRegion][tstoolbox.ValidityRegion] is that set as a polytope ``{x : H x ≤ b}`` with
``b > 0`` (the origin, the equilibrium, strictly inside), given by the user as a box or as
half-spaces and attached to a model with ``TSModel(..., validity=...)``. Certificates hold
inside it; [domain_of_attraction][tstoolbox.domain_of_attraction] finds the largest Lyapunov
level set it contains.

An ellipsoid ``E = {x : xᵀ P x ≤ c}`` lies in the half-space ``hᵀ x ≤ b`` iff
``max_{x ∈ E} hᵀx = √(c · hᵀ P⁻¹ h) ≤ b``; so the largest level inside the polytope is
``c* = min_k b_k² / (h_kᵀ P⁻¹ h_k)`` and, for ``E = {xᵀ X⁻¹ x ≤ 1}``, the condition is the
LMI (linear in X) ``h_kᵀ X h_k ≤ b_k²`` (Boyd et al. 1994, §5.2.2).

**Checked against the premises** (issue 30). A validity region larger than the set where the
premises stay in their bounds would make every domain of attraction in it a false claim, so
``tstoolbox.model.validity.check_premise_bounds`` runs whenever a model with
premises gets a validity region (``TSModel(..., validity=...)``, ``replace``): a region on which
a premise leaves its bounds is refused, naming the premise, a point and the fix.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._validation import as_finite_array
from ..errors import InvalidInputError

__all__ = ["ValidityRegion", "as_validity", "check_premise_bounds"]


class ValidityRegion:
    """The polytope ``{x : H x ≤ b}`` (``b > 0``) where a TS model is exact.

    Parameters
    ----------
    H : array (k, n)
        One row per half-space (non-zero rows).
    b : array (k,)
        Right-hand sides, all ``> 0`` (the origin strictly inside).
    names : sequence of str, optional
        State names used in ``repr``.

    Examples
    --------
    >>> import numpy as np
    >>> v = ValidityRegion.box([(-1.0, 1.0), (-3.0, 3.0)])
    >>> v.contains(np.array([[0.5, 2.0], [1.5, 0.0]]))
    array([ True, False])
    >>> round(v.max_level(np.eye(2)), 6)          # the unit disk touches |x1| <= 1
    1.0
    """

    def __init__(self, H: Any, b: Any, *, names: Sequence[str] | None = None,
                 _box: np.ndarray | None = None) -> None:
        H = as_finite_array(H, "H", ndim=2)
        b = as_finite_array(b, "b", ndim=1)
        if H.shape[0] != b.shape[0] or H.shape[0] == 0:
            raise InvalidInputError(
                f"H (k, n) and b (k,) must have the same k >= 1 rows; received H {H.shape}, "
                f"b {b.shape}.")
        norms = np.linalg.norm(H, axis=1)
        if np.any(norms == 0):
            raise InvalidInputError(f"H has a zero row (row {int(np.argmin(norms))}): "
                                    "each row must define a half-space.")
        if np.any(b <= 0):
            k = int(np.argmin(b))
            raise InvalidInputError(
                f"b must be > 0 (the origin strictly inside the validity region); row {k} has "
                f"b = {b[k]!r}.")
        self.H = H.copy()
        self.b = b.copy()
        self.H.setflags(write=False)
        self.b.setflags(write=False)
        self.names = None if names is None else tuple(str(s) for s in names)
        self._box = _box

    @classmethod
    def box(cls, bounds: Any, *, names: Sequence[str] | None = None) -> ValidityRegion:
        """The box ``lo_i ≤ x_i ≤ hi_i``; ``±inf`` leaves that side unbounded.

        ``bounds`` is an (n, 2) array of ``(lo, hi)`` rows with ``lo < 0 < hi``.

        Examples
        --------
        >>> ValidityRegion.box([(-1, 1), (-np.inf, 2.0)]).H.shape
        (3, 2)
        >>> ValidityRegion.box([(-1, 1), (-np.inf, 2.0), (-np.inf, np.inf)])
        ValidityRegion(|x0| ≤ 1, x1 ≤ 2, x2 free)
        """
        try:
            bd = np.asarray(bounds, dtype=float)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"bounds must be an (n, 2) array of (lo, hi) rows; received {bounds!r}.") from None
        if bd.ndim != 2 or bd.shape[1] != 2 or bd.shape[0] == 0:
            raise InvalidInputError(
                f"bounds must be an (n, 2) array of (lo, hi) rows; received shape {bd.shape}.")
        if np.any(np.isnan(bd)):
            raise InvalidInputError("bounds must not contain NaN.")
        if np.any(bd[:, 0] >= 0) or np.any(bd[:, 1] <= 0):
            i = int(np.flatnonzero((bd[:, 0] >= 0) | (bd[:, 1] <= 0))[0])
            raise InvalidInputError(
                f"bounds row {i} = ({bd[i, 0]}, {bd[i, 1]}) must satisfy lo < 0 < hi (the "
                "equilibrium x = 0 strictly inside).")
        n = bd.shape[0]
        rows, rhs = [], []
        for i in range(n):
            if np.isfinite(bd[i, 1]):
                rows.append(np.eye(n)[i])
                rhs.append(bd[i, 1])
            if np.isfinite(bd[i, 0]):
                rows.append(-np.eye(n)[i])
                rhs.append(-bd[i, 0])
        if not rows:
            raise InvalidInputError("bounds are unbounded on every side: no region.")
        return cls(np.array(rows), np.array(rhs), names=names, _box=bd)

    @property
    def n_states(self) -> int:
        """State dimension n."""
        return int(self.H.shape[1])

    def bounding_box(self) -> np.ndarray:
        """``(n, 2)`` bounds ``(lo, hi)`` of the polytope per state (``±inf`` where it is
        unbounded): the box itself for `box`, else one LP per state and side.

        Examples
        --------
        >>> ValidityRegion(np.array([[1.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]),
        ...                np.array([1.0, 1.0, 1.0])).bounding_box().tolist()
        [[-1.0, 2.0], [-1.0, 2.0]]
        """
        if self._box is not None:
            return np.array(self._box, dtype=float)
        from scipy.optimize import linprog

        n = self.n_states
        out = np.empty((n, 2))
        for i in range(n):
            for k, sgn in enumerate((1.0, -1.0)):
                c = np.zeros(n)
                c[i] = sgn
                res = linprog(c, A_ub=self.H, b_ub=self.b, bounds=[(None, None)] * n,
                              method="highs")
                out[i, k] = sgn * res.fun if res.status == 0 else (-np.inf if k == 0 else np.inf)
        return out

    @property
    def bounded(self) -> bool:
        """True when every direction is bounded (the polytope is compact)."""
        # bounded iff no d != 0 with H d <= 0: check the cone by an LP on each axis sign
        from scipy.optimize import linprog

        n = self.n_states
        for i in range(n):
            for sgn in (1.0, -1.0):
                c = np.zeros(n)
                c[i] = -sgn
                res = linprog(c, A_ub=self.H, b_ub=self.b, bounds=[(None, None)] * n,
                              method="highs")
                if res.status == 3:  # unbounded
                    return False
        return True

    def contains(self, x: Any, tol: float = 0.0) -> np.ndarray | bool:
        """``H x ≤ b (1 + tol)`` for x of shape (n,) (bool) or (N, n) (bool array)."""
        x = as_finite_array(x, "x")
        if x.shape[-1] != self.n_states:
            raise InvalidInputError(f"x must have shape (n,) or (N, n) with n = "
                                    f"{self.n_states}; received {x.shape}.")
        ok = np.all(x @ self.H.T <= self.b * (1 + tol), axis=-1)
        return bool(ok) if x.ndim == 1 else ok

    def max_level(self, P: Any) -> float:
        """Largest ``c`` with ``{x : xᵀ P x ≤ c}`` inside the region: ``min_k b_k²/(h_kᵀP⁻¹h_k)``."""
        P = as_finite_array(P, "P", ndim=2)
        if P.shape != (self.n_states, self.n_states):
            raise InvalidInputError(f"P must be ({self.n_states}, {self.n_states}); received "
                                    f"{P.shape}.")
        Pi = np.linalg.inv(0.5 * (P + P.T))
        q = np.einsum("ki,ij,kj->k", self.H, Pi, self.H)
        return float(np.min(self.b**2 / q))

    def active(self, P: Any) -> int:
        """Index of the half-space the largest level set touches."""
        Pi = np.linalg.inv(np.asarray(P, dtype=float))
        q = np.einsum("ki,ij,kj->k", self.H, Pi, self.H)
        return int(np.argmin(self.b**2 / q))

    def ellipsoid_inside(self, S: Any, tol: float = 0.0) -> bool:
        """Whether ``{x : xᵀ S⁻¹ x ≤ 1}`` lies inside: ``h_kᵀ S h_k ≤ b_k² (1 + tol)``."""
        S = as_finite_array(S, "S", ndim=2)
        q = np.einsum("ki,ij,kj->k", self.H, S, self.H)
        return bool(np.all(q <= self.b**2 * (1 + tol)))

    def scale(self) -> float:
        """A length scale of the region: ``min_k b_k / ‖h_k‖`` (distance of the nearest face)."""
        return float(np.min(self.b / np.linalg.norm(self.H, axis=1)))

    def __repr__(self) -> str:
        if self._box is not None:
            names = self.names or tuple(f"x{i}" for i in range(self.n_states))
            parts = []  # a side at ±inf bounds nothing: it is left out (a free state: "x1 free")
            for nm, (lo, hi) in zip(names, self._box, strict=True):
                if np.isfinite(lo) and np.isfinite(hi):
                    parts.append(f"|{nm}| ≤ {hi:g}" if lo == -hi else f"{lo:g} ≤ {nm} ≤ {hi:g}")
                elif np.isfinite(lo) or np.isfinite(hi):
                    parts.append(f"{nm} ≥ {lo:g}" if np.isfinite(lo) else f"{nm} ≤ {hi:g}")
                else:
                    parts.append(f"{nm} free")
            return "ValidityRegion(" + ", ".join(parts) + ")"
        return f"ValidityRegion({self.H.shape[0]} half-spaces H x ≤ b in R^{self.n_states})"


def as_validity(value: Any, n: int) -> ValidityRegion | None:
    """``None``, a [ValidityRegion][tstoolbox.ValidityRegion] or an (n, 2) box → region."""
    if value is None:
        return None
    v = value if isinstance(value, ValidityRegion) else ValidityRegion.box(value)
    if v.n_states != n:
        raise InvalidInputError(
            f"validity must describe the {n} states of the model; it has {v.n_states}.")
    return v


#: premise values further than this fraction of the premise's width outside its bounds are out
#: of bounds (the tolerance of ``TSModel.memberships``)
_PREMISE_TOL = 1e-9
_N_SAMPLES = 2048
#: region → the premises `check_premise_bounds` has passed on it (by identity). Outside the
#: region's state: a copy or a pickled and loaded region starts with none (it is checked
#: again), and the memo neither pickles the premises' functions nor keeps a region alive.
_PREMISES_CHECKED: weakref.WeakKeyDictionary[ValidityRegion, list[Any]] = weakref.WeakKeyDictionary()


def _vertices(v: ValidityRegion, bbox: np.ndarray) -> np.ndarray:
    """The vertices of a bounded polytope (box corners, or a half-space intersection for
    n <= 6); empty when unbounded or too large to enumerate."""
    n = v.n_states
    if not np.all(np.isfinite(bbox)):
        return np.zeros((0, n))
    if v._box is not None:
        if n > 12:
            return np.zeros((0, n))
        idx = (np.arange(2**n)[:, None] >> np.arange(n)[::-1]) & 1
        return np.where(idx == 1, bbox[:, 1], bbox[:, 0])
    if n > 6:
        return np.zeros((0, n))
    from scipy.spatial import HalfspaceIntersection

    try:
        hs = HalfspaceIntersection(np.hstack([v.H, -v.b[:, None]]), np.zeros(n))
    except Exception:  # qhull: degenerate input; sampling still runs
        return np.zeros((0, n))
    return np.asarray(hs.intersections)


def _sample_points(v: ValidityRegion, seed: int = 0) -> np.ndarray:
    """Points of the polytope: its vertices, uniform points (rejection from the bounding box,
    unbounded sides truncated at 10× the largest finite extent) and points on its boundary
    (random directions from the origin, which is inside, scaled to the first face)."""
    rng = np.random.default_rng(seed)
    n = v.n_states
    bbox = v.bounding_box()
    fin = np.abs(bbox[np.isfinite(bbox)])
    big = 10.0 * (float(fin.max()) if fin.size else v.scale())
    lo, hi = np.maximum(bbox[:, 0], -big), np.minimum(bbox[:, 1], big)
    pts = [_vertices(v, bbox)]
    u = rng.uniform(lo, hi, size=(_N_SAMPLES, n))
    pts.append(u[np.all(u @ v.H.T <= v.b, axis=1)])
    d = rng.normal(size=(_N_SAMPLES // 2, n))
    hd = d @ v.H.T
    with np.errstate(divide="ignore"):
        t = np.where(hd > 0, v.b / np.where(hd > 0, hd, 1.0), np.inf).min(axis=1)
    t = np.minimum(t, big / np.abs(d).max(axis=1))
    pts.append(d * t[:, None])
    return np.vstack(pts)


def _linear_in(expr: Any, symbols: Sequence[Any]) -> tuple[np.ndarray, float] | None:
    """``(c, d)`` with ``expr = cᵀ x + d`` when the sympy expression is affine in ``symbols``."""
    import sympy as sp

    try:
        poly = sp.Poly(sp.expand(expr), *symbols)
    except (sp.PolynomialError, sp.GeneratorsNeeded):
        return None
    if poly.total_degree() > 1 or any(not c.is_number for c in poly.coeffs()):
        return None
    c = np.array([float(poly.coeff_monomial(s)) for s in symbols])
    return c, float(poly.coeff_monomial(1))


def _proven(p: Any, v: ValidityRegion, bbox: np.ndarray) -> tuple[bool, str]:
    """For a premise with a sympy expression of the states: ``(True, "")`` when its bounds are
    proven on ``v`` (the box they were proven on covers it, an exact LP for an affine premise,
    or an interval enclosure over the bounding box), else ``(False, why)``."""
    expr, states = p.expr, tuple(p.states)
    free = expr.free_symbols
    idx = [k for k, s in enumerate(states) if s in free]
    box = getattr(p, "box", None)
    if box is not None and all(s in box for s in free) and all(
            box[states[k]][0] <= bbox[k, 0] and bbox[k, 1] <= box[states[k]][1] for k in idx):
        return True, ""
    tol = _PREMISE_TOL * (p.hi - p.lo)
    lin = _linear_in(expr, states)
    if lin is not None:
        from scipy.optimize import linprog

        c, d0 = lin
        vals = []
        for sgn in (1.0, -1.0):
            res = linprog(sgn * c, A_ub=v.H, b_ub=v.b, bounds=[(None, None)] * len(c),
                          method="highs")
            vals.append(sgn * res.fun + d0 if res.status == 0 else -sgn * np.inf)
        if p.lo - tol <= vals[0] and vals[1] <= p.hi + tol:
            return True, ""
        return False, (f"it is affine in the states, with range [{vals[0]:.6g}, {vals[1]:.6g}] "
                       "on the validity region (exact, by LP)")
    if not np.all(np.isfinite(bbox[idx])):
        return False, "it depends on a state the validity region leaves unbounded"
    from .interval import enclose

    rb = enclose(expr, {states[k]: (float(bbox[k, 0]), float(bbox[k, 1])) for k in idx})
    if p.lo - tol <= rb.lo and rb.hi <= p.hi + tol:
        return True, ""
    return False, (f"its proven enclosure over the validity region's bounding box is "
                   f"[{rb.lo:.6g}, {rb.hi:.6g}]")


def check_premise_bounds(validity: ValidityRegion, premises: Sequence[Any],
                         what: str = "validity") -> None:
    """Refuse a validity region on which a premise leaves its bounds (issue 30).

    For each premise that is a known function of the state alone:

    * a sympy premise (``from_sympy``): proven — the box its bounds were proven on covers the
      region, or, for a premise affine in the states, the exact range by LP over the polytope,
      or an interval enclosure over its bounding box;
    * any other premise with ``func(x, e)``: evaluated at the polytope's vertices (box corners,
      or vertex enumeration for n ≤ 6 — exact for a premise affine in the states), at 2048
      seeded uniform points and 1024 boundary points. A sampled check proves nothing when it
      passes; it refuses when a value is out of bounds.

    Premises without ``func``, and those whose ``func`` needs exogenous signals (``e``), are not
    functions of the state: a state region cannot bound them and they are not checked.

    Raises
    ------
    InvalidInputError
        Naming the premise, a point of the region where it is out of bounds (or why its bounds
        are not proven there) and the fix: a smaller validity region, or premise bounds derived
        on this one.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import Premise
    >>> z = Premise("sin_x1", (-0.5, 0.5), func=lambda x, e: np.sin(x[..., 0]))
    >>> check_premise_bounds(ValidityRegion.box([(-0.5, 0.5)]), [z])     # sin(0.5) < 0.5
    >>> check_premise_bounds(ValidityRegion.box([(-1.0, 1.0)]), [z])
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    tstoolbox.errors.InvalidInputError: validity ValidityRegion(|x0| ≤ 1) leaves the bounds of premise 'sin_x1': ...
    """
    cache = _PREMISES_CHECKED.setdefault(validity, [])
    todo = [p for p in premises
            if getattr(p, "func", None) is not None and not any(q is p for q in cache)]
    if not todo:
        return
    pts: np.ndarray | None = None
    bbox = validity.bounding_box()
    for p in todo:
        why = ""
        if getattr(p, "expr", None) is not None and getattr(p, "states", None):
            if getattr(p, "exogenous", None):
                cache.append(p)
                continue
            ok, why = _proven(p, validity, bbox)
            if ok:
                cache.append(p)
                continue
        if pts is None:
            pts = _sample_points(validity)
        try:
            with np.errstate(all="ignore"):
                z = np.broadcast_to(np.asarray(p.func(pts, None), dtype=float), pts.shape[:1])
        except Exception:  # needs e (exogenous signals) or is not vectorized: not checkable
            if not why:
                cache.append(p)
                continue
            z = np.full(pts.shape[0], np.nan)
        tol = _PREMISE_TOL * (p.hi - p.lo)
        out = np.isfinite(z) & ((z < p.lo - tol) | (z > p.hi + tol))
        if not out.any() and not why:
            cache.append(p)
            continue
        fix = (f"Shrink the validity region to where {p.name!r} stays in [{p.lo:g}, {p.hi:g}], "
               "or derive the premise bounds on this region (then the model's vertices change)")
        if out.any():
            k = int(np.argmax(np.where(out, np.maximum(p.lo - z, z - p.hi), -np.inf)))
            frac = float(out.mean())
            s_ok = _shrink(p, pts, tol)
            hint = (f"; the same sampled check passes on the region scaled by {s_ok:.3g} "
                    "(H x ≤ s b)" if s_ok is not None else "")
            raise InvalidInputError(
                f"{what} {validity!r} leaves the bounds of premise {p.name!r}: at x = "
                f"{np.round(pts[k], 6).tolist()} (a point of the region) it is {z[k]:.6g}, "
                f"outside [{p.lo:g}, {p.hi:g}] ({100 * frac:.1f} % of the sampled points are). "
                "The TS model is not the plant there, so no certificate would hold on this "
                f"region. {fix}{hint}.")
        raise InvalidInputError(
            f"{what} {validity!r}: the bounds [{p.lo:g}, {p.hi:g}] of premise {p.name!r} are not "
            f"proven on it — {why} (no sampled point is out of bounds). {fix}.")


def _shrink(p: Any, pts: np.ndarray, tol: float) -> float | None:
    """The largest ``s`` (to 1 %) such that the sampled points scaled by ``s`` keep ``p`` in
    bounds, or None."""
    def ok(s: float) -> bool:
        try:
            with np.errstate(all="ignore"):
                z = np.broadcast_to(np.asarray(p.func(s * pts, None), dtype=float),
                                    pts.shape[:1])
        except Exception:
            return False
        return not bool(np.any(np.isfinite(z) & ((z < p.lo - tol) | (z > p.hi + tol))))

    lo, hi = 0.0, 1.0
    if not ok(1e-3):
        return None
    lo = 1e-3
    while hi - lo > 0.01 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo
