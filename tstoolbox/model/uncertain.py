"""Uncertain parameters as premises: a TS model for every parameter value in a box.

A plant whose vertex matrices depend on physical parameters ``θ ∈ Θ = Π_k [lo_k, hi_k]`` that the
controller does not know is, for each ``θ``, a TS model ``Σ_i h_i(z) (A_i(θ), B_i(θ))``. When
``A_i, B_i, C_i`` are *multi-affine* in ``θ`` (affine in each ``θ_k`` with the others fixed —
e.g. a mass ``m`` entering as ``1/m`` is affine in the parameter ``σ = 1/m``), the multilinear
interpolation between the box's ``2^q`` corners is exact:

    A_i(θ) = Σ_c w_c(θ) A_i(θ_c),   w_c(θ) = Π_k w_k^{c_k}(θ_k),
    w_k^0 = (hi_k − θ_k)/(hi_k − lo_k),  w_k^1 = 1 − w_k^0,

which are exactly the sector weights of a premise ``θ_k`` with bounds ``(lo_k, hi_k)``
(`tstoolbox.premise`). So the family is one TS model with ``q`` more premises, the parameters,
whose bounds are the box itself (nothing to prove: ``θ ∈ Θ`` is the assumption), and whose
vertex ``(i, c)`` is ``(A_i(θ_c), B_i(θ_c))`` — product memberships, the parameters as
additional rules the controller does not use (the polytopic form of the robust fuzzy control of
Tanaka & Wang, *Fuzzy Control Systems Design and Analysis*, Wiley 2001). A design certified on it with the parameter
premises unscheduled ([robust_pdc_synthesis][tstoolbox.robust_pdc_synthesis]) holds for every
``θ ∈ Θ``, also slowly or quickly time-varying.

The factory may be [from_sympy][tstoolbox.from_sympy] on the equations with the parameter values
substituted (``lambda **th: from_sympy([f.subs(th) for f in rhs], …)``): its premises' bounds are
then proven by interval arithmetic over the state box, for every parameter value alike (the
structure check below refuses a factory whose premises or bounds change with the parameters).

Multi-affinity is a property of the user's ``factory``; [with_parameters][tstoolbox.with_parameters]
checks it numerically (at the box's centre, at seeded random points and per parameter at the
centre of each edge direction, relative to the size of the data) and refuses a factory that is not,
naming the parameter — a sample check, not a proof. A parameter entering nonlinearly must be
reparametrized (``σ = 1/m``, ``σ = m l²``, …) with the box of the new parameter derived by
interval arithmetic.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from .premise import Premise, _Constant
from .tsmodel import TSModel, vertex_bits

__all__ = ["with_parameters"]


def _box(parameters: Any) -> dict[str, tuple[float, float]]:
    if not isinstance(parameters, Mapping) or not parameters:
        raise InvalidInputError(
            "parameters must be a non-empty mapping {name: (lo, hi)}; received "
            f"{parameters!r}.")
    out: dict[str, tuple[float, float]] = {}
    for name, b in parameters.items():
        if not isinstance(name, str) or not name:
            raise InvalidInputError(f"parameter names must be non-empty str; received {name!r}.")
        try:
            lo, hi = (float(v) for v in b)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"parameters[{name!r}] must be a pair (lo, hi) of numbers; received {b!r}."
            ) from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise InvalidInputError(
                f"parameters[{name!r}] must be finite with lo < hi; received ({lo}, {hi}).")
        out[name] = (lo, hi)
    return out


def _call(factory: Callable[..., TSModel], theta: dict[str, float]) -> TSModel:
    try:
        model = factory(**theta)
    except Exception as exc:  # the user's factory: report what it was called with
        raise InvalidInputError(
            f"factory(**{theta}) raised {type(exc).__name__}: {exc}") from exc
    if not isinstance(model, TSModel):
        raise InvalidInputError(
            f"factory must return a TSModel; factory(**{theta}) returned {type(model).__name__}.")
    return model


def _same_structure(m0: TSModel, m: TSModel, theta: dict[str, float]) -> None:
    def sig(md: TSModel) -> tuple[Any, ...]:
        prem = tuple((p.name, p.bounds) for p in md.premises or ())
        v = md.validity
        val = None if v is None else (v.H.tobytes(), v.b.tobytes())
        return (md.A.shape, md.B.shape, None if md.C is None else md.C.shape, md.dt, prem, val)

    if sig(m) != sig(m0):
        raise InvalidInputError(
            f"factory(**{theta}) returns a model of another structure than at the first corner "
            "(shapes, dt, premise names and bounds, validity region must not depend on the "
            "parameters; premise bounds that do should be taken over the whole box).")


def _stack(models: list[TSModel], attr: str) -> np.ndarray | None:
    arrs = [getattr(md, attr) for md in models]
    if arrs[0] is None:
        return None
    a = np.stack(arrs, axis=1)  # (r, 2^q, ...): vertex (i, c) at index i·2^q + c
    return a.reshape(-1, *a.shape[2:])


def _check_multiaffine(factory: Callable[..., TSModel], box: dict[str, tuple[float, float]],
                       corners: list[TSModel], n_points: int, seed: int, tol: float) -> None:
    names = list(box)
    lo = np.array([box[k][0] for k in names])
    hi = np.array([box[k][1] for k in names])
    bits = vertex_bits(len(names))
    attrs = [a for a in ("A", "B", "C") if getattr(corners[0], a) is not None]
    stacks = {a: np.stack([getattr(md, a) for md in corners]) for a in attrs}  # (2^q, r, ·, ·)
    scale = {a: float(np.abs(stacks[a]).max()) for a in attrs}

    def interp(theta: np.ndarray) -> dict[str, np.ndarray]:
        w1 = (theta - lo) / (hi - lo)
        w = np.prod(np.where(bits == 1, w1, 1.0 - w1), axis=1)  # (2^q,)
        return {a: np.tensordot(w, stacks[a], axes=(0, 0)) for a in attrs}

    def error(theta: np.ndarray) -> float:
        md = _call(factory, dict(zip(names, theta.tolist(), strict=True)))
        ref = interp(theta)
        return max(float(np.abs(getattr(md, a) - ref[a]).max()) / max(scale[a], 1e-300)
                   if scale[a] > 0 else float(np.abs(getattr(md, a)).max() > 0)
                   for a in attrs)

    rng = np.random.default_rng(seed)
    points = [0.5 * (lo + hi)] + [lo + (hi - lo) * rng.random(len(names))
                                  for _ in range(n_points)]
    worst = max(error(t) for t in points)
    if worst <= tol:
        return
    # name the parameters along which the model is not affine: at the centre, the midpoint of
    # the edge through it in direction k is not the mean of the edge's ends
    def at(theta: np.ndarray) -> dict[str, np.ndarray]:
        md = _call(factory, dict(zip(names, theta.tolist(), strict=True)))
        return {a: getattr(md, a) for a in attrs}

    bad = []
    centre = at(0.5 * (lo + hi))
    for k, nm in enumerate(names):
        ends = []
        for v in (lo[k], hi[k]):
            t = 0.5 * (lo + hi)
            t[k] = v
            ends.append(at(t))
        dev = max(float(np.abs(ends[0][a] + ends[1][a] - 2.0 * centre[a]).max())
                  / max(scale[a], 1e-300) for a in attrs)
        if dev > tol:
            bad.append(nm)
    raise InvalidInputError(
        f"the factory's matrices are not multi-affine in the parameters {bad or names} "
        f"(relative deviation {worst:.3g} from the interpolation between the box's corners, "
        f"tolerance {tol:g}): the TS model over the box would not contain the plant. "
        "Reparametrize (e.g. σ = 1/m for a mass in a denominator) and give the new "
        "parameter's box, derived by interval arithmetic from the physical one.")


def with_parameters(
    factory: Callable[..., TSModel],
    parameters: Mapping[str, tuple[float, float]],
    *,
    nominal: Mapping[str, float] | None = None,
    n_check: int = 8,
    seed: int = 0,
    tol: float = 1e-9,
) -> TSModel:
    """The TS model of a plant family over a parameter box, the parameters as extra premises.

    Parameters
    ----------
    factory : callable
        ``factory(**theta) -> TSModel``: the model at parameter values ``theta`` (same vertex
        structure, premises, validity region for every ``theta``); its matrices must be
        multi-affine in the parameters (module docstring).
    parameters : mapping {name: (lo, hi)}
        The box. The names become premises (appended after the model's own, so vertex
        ``(i, c)`` is ``i · 2^q + c``) and must differ from the model's premise names.
    nominal : mapping {name: value}, optional
        What each parameter premise's ``func`` returns (default the box's centre): the value a
        simulation of the model and a controller evaluating every premise use. A design with
        the parameters unscheduled does not depend on it.
    n_check : int
        Random points (besides the centre) where multi-affinity is checked.
    seed : int
        Seed of those points.
    tol : float
        Relative tolerance of the check (deviation / largest entry of the corner matrices).

    Returns
    -------
    TSModel
        ``r · 2^q`` vertices; the parameter premises' notes say "uncertain parameter".

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import Premise, TSModel, with_parameters
    >>> def plant(k):            # x1' = x2, x2' = -k x1 + z x2 + u, z = sin-like premise
    ...     A = [[[0.0, 1.0], [-k, z]] for z in (-1.0, 1.0)]
    ...     return TSModel.from_vertices(A, [[0.0], [1.0]], premises=[Premise("z", (-1, 1))])
    >>> fam = with_parameters(plant, {"k": (0.5, 2.0)})
    >>> fam.n_vertices, [p.name for p in fam.premises], fam.A[1, 1, 0]
    (4, ['z', 'k'], np.float64(-2.0))
    """
    if not callable(factory) or isinstance(factory, TSModel):
        raise InvalidInputError(
            "factory must be a callable factory(**theta) -> TSModel (a fixed TSModel has no "
            f"parameters to vary); received {type(factory).__name__}.")
    box = _box(parameters)
    names = list(box)
    nom = {k: 0.5 * (lo + hi) for k, (lo, hi) in box.items()}
    if nominal is not None:
        extra = sorted(set(nominal) - set(box))
        if extra:
            raise InvalidInputError(f"nominal names {extra}, which are not in parameters {names}.")
        for k, v in nominal.items():
            lo, hi = box[k]
            if not lo <= float(v) <= hi:
                raise InvalidInputError(
                    f"nominal[{k!r}] = {v} is outside its box ({lo}, {hi}).")
            nom[k] = float(v)
    bits = vertex_bits(len(names))
    corners: list[TSModel] = []
    for row in bits:
        theta = {k: box[k][b] for k, b in zip(names, row, strict=True)}
        md = _call(factory, theta)
        if corners:
            _same_structure(corners[0], md, theta)
        corners.append(md)
    m0 = corners[0]
    if m0.membership is not None:
        raise InvalidInputError(
            "with_parameters: the factory's model has general memberships h(x) "
            "(TSModel.from_vertices(..., memberships=...)), to which parameter premises cannot "
            "be appended (the rules are not a product of premise levels); give the factory "
            "sector premises, or write the parameters into h.")
    clash = sorted({p.name for p in m0.premises or ()} & set(names))
    if clash:
        raise InvalidInputError(f"parameter names {clash} are premise names of the model already.")
    if m0.n_vertices > 1 and m0.premises is None:
        raise InvalidInputError(
            "the factory's model has several vertices but no premises; give it premises so that "
            "the parameter premises can be appended.")
    _check_multiaffine(factory, box, corners, int(n_check), int(seed), float(tol))
    premises = list(m0.premises or ()) + [
        Premise(k, box[k], func=_Constant(nom[k]),
                note=f"uncertain parameter in [{box[k][0]:g}, {box[k][1]:g}] (nominal "
                     f"{nom[k]:g}); the func returns the nominal value")
        for k in names]
    A, B, C = (_stack(corners, a) for a in ("A", "B", "C"))
    assert A is not None and B is not None
    return TSModel(A, B, C, m0.dt, premises=tuple(premises), state_names=m0.state_names,
                   input_names=m0.input_names, output_names=m0.output_names,
                   validity=m0.validity)
