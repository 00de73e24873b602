"""Certified bisection over one scalar of an LMI problem (γ, a decay rate, a disk radius).

Many design questions ask for the best value of one scalar ``v`` for which an LMI problem is
feasible: the smallest L2 gain γ, the smallest disk radius ρ, the largest decay rate α. For
fixed ``v`` each is a feasibility problem whose verdict is *checked* (see
[Certificate][tstoolbox.Certificate]), and feasibility is monotone in ``v``: for a minimized
scalar, feasible at ``v`` ⇒ feasible at every ``v' > v`` (the same decision matrices work).
[bisect_certified][tstoolbox.lmi.engine.bisect.bisect_certified] keeps a bracket ``[lower, upper]`` whose
ends say *why* they hold:

* the certified end (``upper`` when minimizing, ``lower`` when maximizing) is always a value at
  which a checked certificate exists — a "feasible" verdict, or the exact value a feasible
  answer's decision matrices certify (``tighten``), itself re-checked by the margin rule;
* the other end is *proved* only by a proof about that very problem: a necessary bound
  given by the caller (e.g. the H∞ norm of one frozen vertex) or a checked Farkas certificate
  ("infeasible" verdict) of the problem at the value it was asked about. ``solve`` may return
  a third item, the value its solved problem is really about (``about``): a step whose
  problem was changed (a region intersected with the stability region, so ``HalfPlane(α < 0)``
  was solved as ``HalfPlane(0)``) proves its end at ``about`` only, and nothing (``None``)
  when the changed problem is no member of the family.

One tightening rule (issue 27 item 7): the bracket the search works in has a *working* end
that "inaccurate" and changed-problem steps move (the bisection must go on) and a *proved*
end (``proved_bound``) that only proofs move — an inaccurate step never moves a proved end.
``other_proved`` says whether the two agree; ``converged`` is True only when the certified
value is within the tolerance of the *proved* end, so a bracket closed on an unproved end is
not "converged" (the result says how far the proof reaches).

The midpoint is geometric when both ends have the same sign and differ by more than a factor
4 (a scalar known to a few decades is found in a few steps), arithmetic otherwise. When the
certified end is not known at the start the search first expands from ``start`` by ``factor``
until a certificate is found (or ``max_solves`` runs out).

Examples
--------
>>> res = bisect_certified(lambda v: ("feasible" if v >= 2.0 else "infeasible", None),
...                        lower=0.0, upper=10.0, sense="min", rtol=1e-3)
>>> round(res.value, 2), res.other_proved, res.inaccurate_steps
(2.0, True, 0)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ...errors import InvalidInputError
from .design import Design

__all__ = ["BisectionResult", "BisectionStep", "bisect_certified"]

STATUSES = ("feasible", "infeasible", "inaccurate")
#: where the step after an optimum's certificate goes (`bisect_certified`'s ``close_after``):
#: this share of the bracket's tolerance beyond the certified value, so that a proof there
#: closes the bracket (below 1: the width test holds with rounding to spare)
CLOSE = 0.95


@dataclass(frozen=True)
class BisectionStep:
    """One feasibility solve of the bisection: the value tried, the verdict, what it gave."""

    value: float
    status: str
    certified: float = float("nan")  # value certified by this step (after tightening)
    about: float | None = None  # the value the solved problem is about, when not ``value``

    def __repr__(self) -> str:
        c = "" if math.isnan(self.certified) else f", certified={self.certified:.6g}"
        a = "" if self.about is None else f", about={self.about:.6g}"
        return f"BisectionStep(value={self.value:.6g}, status={self.status!r}{c}{a})"


@dataclass(frozen=True, repr=False)
class BisectionResult(Design):
    """Outcome of [bisect_certified][tstoolbox.lmi.engine.bisect.bisect_certified].

    Attributes
    ----------
    value : float
        The best *certified* value (``upper`` when minimizing, ``lower`` when maximizing);
        ``nan`` when no step was feasible.
    lower, upper : float
        The final (working) bracket: where the search stopped.
    sense : {"min", "max"}
    other_proved : bool
        Whether the uncertified end of the bracket is proved (by the caller's necessary bound
        or by checked Farkas certificates about the problem at that value). False when an
        "inaccurate" or changed-problem step moved it at some point (then ``proved_bound`` is
        what is proved, possibly re-established there by later Farkas certificates).
    other_reason : str
        Why the proved bound holds.
    proved_bound : float
        The proved end: no value beyond it (below when minimizing, above when maximizing) is
        certifiable; ``∓inf`` when nothing is proved. Only proofs move it.
    payload : Any
        What the solve returned with the certifying step (e.g. its design), or None.
    steps : tuple of BisectionStep
    n_solves : int
    inaccurate_steps : int
    converged : bool
        True when the bracket met the tolerance.
    note : str
    """

    value: float
    lower: float
    upper: float
    sense: str
    other_proved: bool
    other_reason: str
    payload: Any
    steps: tuple[BisectionStep, ...]
    n_solves: int
    inaccurate_steps: int
    converged: bool
    note: str = ""
    proved_bound: float = float("nan")
    changed_steps: int = 0

    @property
    def found(self) -> bool:
        """True when some value is certified."""
        return not math.isnan(self.value)

    def describe(self, name: str = "value") -> str:
        """One sentence: the certified value, the bracket and whether its other end is proved."""
        if not self.found:
            pb = self.proved_bound
            proof = ("" if math.isnan(pb) or math.isinf(pb) else
                     f"; proved: no certificate {'below' if self.sense == 'min' else 'above'} "
                     f"{pb:.6g} ({self.other_reason})")
            return (f"no certified {name} found in {self.n_solves} solves "
                    f"(bracket [{self.lower:.6g}, {self.upper:.6g}]{proof}). {self.note}").strip()
        side = "upper" if self.sense == "min" else "lower"
        other = self.lower if self.sense == "min" else self.upper
        if math.isinf(other):
            proof = "not found (no solve beyond the certified value failed)"
        elif self.other_proved:
            proof = "proved: " + self.other_reason
        else:
            why = []
            if self.inaccurate_steps:
                why.append(f"{self.inaccurate_steps} inaccurate solve(s)")
            if self.changed_steps:
                why.append(f"{self.changed_steps} solve(s) of a changed problem")
            pb = self.proved_bound
            proved = ("nothing beyond it is proved" if math.isinf(pb) or math.isnan(pb)
                      else f"proved bound {pb:.6g}: {self.other_reason}")
            proof = f"NOT proved ({' and '.join(why) or 'no proof'} moved it; {proved})"
        return (
            f"certified {name} {self.value:.6g} (the {side} end of the bracket "
            f"[{self.lower:.6g}, {self.upper:.6g}]; other end {proof}; {self.n_solves} solves"
            f"{'' if self.converged else ', tolerance NOT reached'}). {self.note}"
        ).strip()

    def _summary_lines(self) -> list[str]:
        return [self.describe()]

    def _repr_body(self) -> str:
        return (
            f"value={self.value:.6g}, bracket=[{self.lower:.6g}, "
            f"{self.upper:.6g}], sense={self.sense!r}, other_proved={self.other_proved}, "
            f"n_solves={self.n_solves}, converged={self.converged}"
        )


def _mid(a: float, b: float) -> float:
    if a > 0 and b > 0 and b / a > 4.0:
        return math.sqrt(a * b)
    if a < 0 and b < 0 and a / b > 4.0:
        return -math.sqrt(a * b)
    return 0.5 * (a + b)


def _next(ulo: float, uhi: float, steps: list[BisectionStep],
          close_after: Callable[[float], bool] | None, rtol: float, atol: float) -> float:
    """The next value (in ``u = s·v``) of the bisection: the midpoint — or, after a feasible
    step whose certified value ``close_after`` calls (near) the optimum (e.g. the answer of
    a solve that optimized the scalar), the value `CLOSE` × the tolerance beyond it, where a
    proof converges the search in that one step (any other verdict moves the ends as usual)."""
    if close_after is not None and steps and steps[-1].status == "feasible" and \
            close_after(steps[-1].certified):
        uc = uhi - CLOSE * (atol + rtol * abs(uhi))
        if ulo < uc < uhi:
            return uc
    return _mid(ulo, uhi)


def _check_arguments(sense: str, factor: float, max_solves: int, rtol: float, atol: float,
                     lower: float, upper: float) -> tuple[float, float]:
    """The checks of `bisect_certified`'s arguments; the bracket as floats."""
    if sense not in ("min", "max"):
        raise InvalidInputError(f"sense must be 'min' or 'max'; received {sense!r}.")
    if not (factor > 1.0):
        raise InvalidInputError(f"factor must be > 1; received {factor!r}.")
    if not isinstance(max_solves, int) or max_solves < 0:
        raise InvalidInputError(f"max_solves must be an int >= 0; received {max_solves!r}.")
    if not (rtol >= 0 and atol >= 0 and (rtol > 0 or atol > 0)):
        raise InvalidInputError(f"need rtol >= 0, atol >= 0, not both 0; got {rtol!r}, {atol!r}.")
    lo, hi = float(lower), float(upper)
    if math.isnan(lo) or math.isnan(hi) or lo > hi:
        raise InvalidInputError(f"need lower <= upper (no NaN); received [{lower}, {upper}].")
    return lo, hi


def _width_ok(ulo: float, uhi: float, rtol: float, atol: float) -> bool:
    """Is the bracket ``[ulo, uhi]`` closed: finite and ``≤ atol + rtol · max(|ulo|, |uhi|)``?"""
    if math.isinf(ulo) or math.isinf(uhi):
        return False
    return uhi - ulo <= atol + rtol * max(abs(ulo), abs(uhi))


def _reopened(s: float, uhi: float, uproved: float, steps: list[BisectionStep]) -> float:
    """The working end (in ``u = s·v``) after a certificate at ``uhi`` landed beyond it.

    The certificate lies on the easy side of non-feasible steps (inaccurate ones, met while
    expanding towards the easy side): those are known feasible now, so the working end goes
    back to the last non-feasible value on the hard side of the certificate (or the proved
    end), and the bisection goes on between them.
    """
    return max([uproved] + [s * st.value for st in steps
                            if st.status != "feasible" and s * st.value < uhi])


def _start_point(start: float | None, s: float, ulo: float, scale: float) -> float:
    """First point ``u_0`` (in ``u = s·v``) of `bisect_certified`'s expansion ``u_k = u_0 +
    |u_0| (factor^k − 1)``: geometric for ``u_0 > 0``, crossing zero and then geometric for
    ``u_0 < 0`` (scale-covariant)."""
    if start is not None:
        u0 = s * float(start)
    elif math.isfinite(ulo):
        u0 = ulo + max(abs(ulo), scale)
    else:
        u0 = scale
    return u0


def bisect_certified(
    solve: Callable[[float], tuple[Any, ...]],
    *,
    lower: float,
    upper: float,
    sense: str = "min",
    rtol: float = 1e-3,
    atol: float = 0.0,
    max_solves: int = 40,
    tighten: Callable[[Any, float], float | None] | None = None,
    start: float | None = None,
    factor: float = 4.0,
    scale: float = 1.0,
    max_expand: int = 12,
    lower_reason: str = "",
    upper_reason: str = "",
    infeasible_reason: str = "checked Farkas certificates (infeasible solves)",
    close_after: Callable[[float], bool] | None = None,
) -> BisectionResult:
    """Bisect a monotone, certified feasibility question over one scalar.

    Parameters
    ----------
    solve : callable
        ``solve(v) -> (status, payload)`` or ``(status, payload, about)`` with status
        "feasible", "infeasible" or "inaccurate" (a [Certificate][tstoolbox.Certificate]'s
        verdict). Monotone: when minimizing, feasible at ``v`` must imply feasible above ``v``
        (mirrored when maximizing). ``about`` (default ``v``) is the value the problem solved
        is really about, when ``solve`` had to change it (it must be on the harder side of
        ``v``: its "feasible" certifies ``v`` too), or None when the changed problem is none
        of the family: its "infeasible" then proves its end at ``about``, or nothing.
    lower, upper : float
        Initial bracket. The *uncertified* end (``lower`` when minimizing) must be a necessary
        bound (a value below which no certificate exists; ``-inf`` allowed); the certified end
        may be ``±inf`` (unknown: the search expands from ``start``), or a value at which the
        caller holds a certificate.
    sense : {"min", "max"}
    rtol, atol : float
        Stop when ``upper − lower ≤ atol + rtol · max(|lower|, |upper|)``.
    max_solves : int
    tighten : callable, optional
        ``tighten(payload, v) -> w`` after a feasible step: a better value (``w ≤ v`` when
        minimizing) certified by checked decision matrices; ``None`` to keep ``v``.
    start : float, optional
        First value tried when the certified end is infinite (default: from the other end).
    factor : float
        Expansion factor (> 1) of that search: ``v_k = v_0 + |v_0| (factor^k − 1)``
        (geometric, so the search is scale-covariant).
    scale : float
        Step of the expansion when it starts at 0 (or from an infinite end).
    max_expand : int
        At most this many expansion steps (``factor^max_expand`` beyond ``start``).
    lower_reason, upper_reason : str
        Why the initial ends hold (reported).
    infeasible_reason : str
        Why an end moved by "infeasible" steps holds (reported): checked Farkas certificates, or
        the bounds the user gave (``m_bound``, ``max_gain``) that the proofs use. "infeasible"
        only for a checked certificate (`tstoolbox.lmi.engine.results.bracket_status`).
    close_after : callable, optional
        ``close_after(w)`` True: ``w``, certified, is (near) the optimum; closed next (`_next`).

    Returns
    -------
    BisectionResult

    Examples
    --------
    >>> r = bisect_certified(lambda a: ("feasible" if a <= 0.7 else "infeasible", a),
    ...                      lower=-1.0, upper=float("inf"), sense="max", rtol=1e-4, start=1.0)
    >>> round(r.value, 3), r.found, r.converged
    (0.7, True, True)
    """
    lo, hi = _check_arguments(sense, factor, max_solves, rtol, atol, lower, upper)
    # Work as a minimization of s·v (s = −1 for "max"): "good" side is the upper end of u.
    s = 1.0 if sense == "min" else -1.0
    ulo, uhi = (lo, hi) if s > 0 else (-hi, -lo)  # u = s·v: certified end is uhi
    reason_other = lower_reason if s > 0 else upper_reason
    proved = True   # the working end ulo is the proved end uproved
    uproved = ulo   # only proofs about the problem at that very value move it
    steps: list[BisectionStep] = []
    payload: Any = None
    certified = not math.isinf(uhi)
    n_inacc = 0
    n_changed = 0

    def run(u: float) -> str:
        nonlocal uhi, ulo, payload, proved, n_inacc, n_changed, reason_other, certified, uproved
        v = s * u
        out = solve(v)
        status, pl = out[0], out[1]
        about = out[2] if len(out) > 2 else v
        if status not in STATUSES:
            raise ValueError(f"solve() returned status {status!r}; expected one of {STATUSES}")
        exact = about is not None and float(about) == v
        if about is not None and s * float(about) > u:
            raise ValueError(f"solve({v:.6g}) says it solved the problem at {about!r}, on the "
                             "easier side of the value asked: its verdict would not carry over")
        cert_u = float("nan")
        if status == "feasible":
            best = u
            if tighten is not None:
                w = tighten(pl, v)
                if w is not None and math.isfinite(w) and s * w <= u:
                    best = s * w
            if best < uhi or not certified:
                uhi, payload, certified = best, pl, True
            cert_u = best
            if ulo >= uhi:  # a certificate beyond non-feasible steps: reopen the bracket
                ulo = _reopened(s, uhi, uproved, steps)
                proved = proved and uproved == ulo
        else:
            if status == "infeasible" and about is not None:
                ua = s * float(about)  # the proof is about this value (and all beyond it)
                if ua > uproved:
                    uproved, reason_other = ua, infeasible_reason
            if u > ulo:
                ulo = u
                # sticky once an unproved step moved it (``proved_bound`` keeps the proofs)
                proved = proved and ulo == uproved
            if status == "inaccurate":
                n_inacc += 1
            elif not exact:
                n_changed += 1
        steps.append(BisectionStep(v, status, s * cert_u if not math.isnan(cert_u) else cert_u,
                                   None if exact else (None if about is None else float(about))))
        return status

    # 1. expansion until a certificate exists: u_k = u_0 + d (factor^k − 1), d = |u_0|
    if not certified:
        u0 = _start_point(start, s, ulo, scale)
        d = max(abs(u0), scale if u0 == 0 else 0.0)
        k = 0
        while len(steps) < max_solves and k <= max_expand:
            if run(u0 + d * (factor**k - 1.0)) == "feasible":
                break
            k += 1
    # 2. lower end unknown: expand downwards from the certified end the same way
    if certified and math.isinf(ulo):
        d = max(abs(uhi), scale if uhi == 0 else 0.0)
        k = 0
        while len(steps) < max_solves and math.isinf(ulo) and k <= max_expand:
            top = uhi
            run(top - d * factor**k)
            k += 1
    # 3. bisection (only between two finite ends)
    while (certified and math.isfinite(ulo) and len(steps) < max_solves
           and not _width_ok(ulo, uhi, rtol, atol)):
        run(_next(ulo, uhi, steps, close_after, rtol, atol))
    return _finish(s, sense, ulo, uhi, uproved, proved, certified, payload, steps, n_inacc,
                   n_changed, reason_other, rtol, atol, max_solves)


def _finish(s: float, sense: str, ulo: float, uhi: float, uproved: float, proved: bool,
            certified: bool, payload: Any, steps: list[BisectionStep], n_inacc: int,
            n_changed: int, reason_other: str, rtol: float, atol: float,
            max_solves: int) -> BisectionResult:
    """`bisect_certified`'s result from its final bracket (in ``u = s·v``), with the notes on
    an unbounded search, an end closed without proof, or a bracket left open."""
    # not certified: only the expansion ran (a finite certified end stays certified)
    note = "" if certified else "no feasible value found while expanding the search."
    if certified and math.isinf(ulo):
        note = (note + f" Every value tried up to {s * uhi:.6g} was certified: no end of the "
                "bracket beyond it was found (the scalar may be unbounded).").strip()
    converged = certified and _width_ok(uproved, uhi, rtol, atol)
    if certified and _width_ok(ulo, uhi, rtol, atol) and not converged:
        pb = s * uproved
        note = (note + f" The bracket closed only on an unproved end ({n_inacc} inaccurate, "
                f"{n_changed} changed-problem solve(s)); the proof reaches "
                f"{pb:.6g}: NOT converged.").strip()
    elif certified and not converged:
        note = (note + f" Bracket not closed to rtol={rtol:g}, atol={atol:g} within "
                f"max_solves={max_solves}.").strip()
    lo_v, hi_v = (ulo, uhi) if s > 0 else (-uhi, -ulo)
    value = (hi_v if s > 0 else lo_v) if certified else float("nan")
    return BisectionResult(
        value=float(value), lower=float(lo_v), upper=float(hi_v), sense=sense,
        other_proved=bool(proved and not math.isinf(ulo)),
        other_reason=reason_other or ("necessary bound" if math.isfinite(uproved) else ""),
        payload=payload, steps=tuple(steps), n_solves=len(steps), inaccurate_steps=n_inacc,
        converged=bool(converged), note=note, proved_bound=float(s * uproved) + 0.0,
        changed_steps=n_changed,
    )
