"""Fuzz: random small TS models in random units through the analysis and design front ends.

Invariants (issue 27, item 6): nothing but a toolbox error escapes; every "feasible" passes the
independent check of ``fuzz_support`` (region LMI of the blended loop with the returned X, at
the vertices and at sampled memberships, numpy eigenvalues); every "infeasible" carries a passed
Farkas check (``certificate.dual``); the unit-free problems give no contradicting verdicts in
two unit systems of the same plant.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from fuzz_support import FUZZ, ScaledModel, independent_region_check, scaled_models, toolbox_call
from hypothesis import given
from hypothesis import strategies as st

import tstoolbox as ts


def _certificate(res: Any) -> Any:
    return getattr(res, "certificate", res)


def _check_verdict(model: ts.TSModel, res: Any, region: Any, K: Any = "design") -> str:
    """The invariants of one result; returns its status (or "error")."""
    if isinstance(res, ts.TSToolboxError):
        return "error"
    cert = _certificate(res)
    assert cert.status in ("feasible", "infeasible", "inaccurate"), cert.status
    if cert.status == "feasible":
        gains = cert.K if isinstance(K, str) else K
        worst = independent_region_check(model, cert.X, gains, region)
        assert worst < 0, (f"'feasible' fails the independent check: largest equilibrated "
                           f"eigenvalue {worst:.3g} ({cert.message[:300]})")
    elif cert.status == "infeasible":
        assert cert.dual is not None and cert.dual.passed, (
            f"'infeasible' without a passed Farkas check: {cert.dual!r} ({cert.message[:300]})")
        assert cert.dual.margin_bound <= cert.required_margin * (1 + 1e-12)
    return str(cert.status)


def _decisive(a: str, b: str) -> bool:
    return {a, b} <= {"feasible", "infeasible"}


@FUZZ(max_examples=14)
@given(scaled_models())
def test_quadratic_stability_and_pdc_synthesis_on_random_models(case: ScaledModel) -> None:
    region = ts.Disk(0.0, 1.0) if case.base.is_discrete else ts.HalfPlane(0.0)
    verdicts = {}
    for name, model in (("base", case.base), ("scaled", case.scaled)):
        qs = toolbox_call(ts.quadratic_stability, model)
        st_qs = _check_verdict(model, qs, region, K=None)
        pdc = toolbox_call(ts.pdc_synthesis, model)
        st_pdc = _check_verdict(model, pdc, region)
        verdicts[name] = (st_qs, st_pdc)
        # an open loop that is quadratically stable needs no gain: K = 0 is a PDC design
        assert not (st_qs == "feasible" and st_pdc == "infeasible"), (name, st_qs, st_pdc)
    # units do not change the problem (state, input and time scalings map X, M exactly)
    for k in range(2):
        a, b = verdicts["base"][k], verdicts["scaled"][k]
        assert not _decisive(a, b) or a == b, (
            f"{['quadratic_stability', 'pdc_synthesis'][k]}: {a} in the base units, {b} in "
            f"states x{case.tx}, inputs x{case.su}, time x{case.c}")


@st.composite
def _design_options(draw: Any, model: ts.TSModel, c: float) -> tuple[dict[str, Any], Any]:
    """Options of a pdc_synthesis call and the region its "feasible" must satisfy."""
    kind = draw(st.sampled_from(["decay", "disk", "max_gain", "liu-zhang", "m_bound"]))
    if model.is_discrete:
        rho = draw(st.floats(0.3, 1.0))
        centre = draw(st.floats(-0.5, 0.5)) * (1 - rho)
        region = ts.Disk(centre, rho)
    else:
        alpha = draw(st.floats(0.0, 2.0)) * c
        region = ts.HalfPlane(alpha)
    if kind == "decay" and not model.is_discrete:
        return {"decay_rate": region.alpha}, region
    if kind == "disk":
        if model.is_discrete:
            return {"region": region}, region
        rad = draw(st.floats(0.5, 20.0)) * c
        disk = ts.Disk(-rad - draw(st.floats(0.0, 2.0)) * c, rad)
        return {"region": disk}, disk
    stab = ts.Disk(0.0, 1.0) if model.is_discrete else ts.HalfPlane(0.0)
    if kind == "max_gain":
        return {"max_gain": 10.0 ** draw(st.floats(-1.0, 5.0))}, stab
    if kind == "m_bound":
        return {"m_bound": 10.0 ** draw(st.floats(-1.0, 5.0))}, stab
    return {"relaxation": "liu-zhang"}, stab


@FUZZ(max_examples=16)
@given(st.data())
def test_pdc_synthesis_options_on_random_models(data: Any) -> None:
    case = data.draw(scaled_models(max_states=3))
    model = case.scaled
    opts, region = data.draw(_design_options(model, case.c))
    res = toolbox_call(ts.pdc_synthesis, model, **opts)
    status = _check_verdict(model, res, region)
    if status == "feasible" and "max_gain" in opts:
        norms = [float(np.linalg.norm(Ki, 2)) for Ki in res.K]
        assert max(norms) <= opts["max_gain"] * (1 + 1e-6), (norms, opts)
    if status == "feasible" and "m_bound" in opts:
        M = np.einsum("imn,nk->imk", res.K, res.X)
        assert max(float(np.linalg.norm(Mi, 2)) for Mi in M) <= opts["m_bound"] * (1 + 1e-6)
    if status == "feasible" and ("m_bound" in opts or "max_gain" in opts):
        # a bound only adds constraints: the problem without it cannot be proved infeasible
        free = toolbox_call(ts.pdc_synthesis, model)
        assert _check_verdict(model, free, region) != "infeasible", (
            f"feasible with {opts}, proved infeasible without")


@FUZZ(max_examples=12)
@given(scaled_models(max_states=3), st.integers(0, 2**32 - 1), st.floats(-6.0, 0.0))
def test_verify_pdc_of_perturbed_gains(case: ScaledModel, seed: int, log_noise: float) -> None:
    """verify_pdc of a design's gains, mapped to other units and perturbed (10⁻⁶…100 %)."""
    design = toolbox_call(ts.pdc_synthesis, case.base)
    if isinstance(design, ts.TSToolboxError) or design.K is None:
        return
    rng = np.random.default_rng(seed)
    # u = S ũ, x = T x̃: K̃ = S⁻¹ K T
    K = design.K / case.su[None, :, None] * case.tx[None, None, :]
    K = K * (1.0 + 10.0**log_noise * rng.normal(size=K.shape))
    model = case.scaled
    region = ts.Disk(0.0, 1.0) if model.is_discrete else ts.HalfPlane(0.0)
    res = toolbox_call(ts.verify_pdc, model, K)
    _check_verdict(model, res, region, K=K)


def _rate_region(model: ts.TSModel, alpha: float) -> Any:
    if model.is_discrete:
        return ts.Disk(0.0, float(np.exp(-alpha * model.dt)))
    return ts.HalfPlane(alpha)


@FUZZ(max_examples=5)
@given(scaled_models(max_states=3, max_premises=1, decades=3.0))
def test_max_decay_rate_brackets_hold(case: ScaledModel) -> None:
    """The certified rate passes the independent check with its X and K; the *proved* end of
    the synthesis bracket (continuous: the upper α; discrete: a disk about 0, the lower ρ) is
    not beaten by the open loop (K = 0) — the false proof of issue 27 (steps at α < 0 designed
    for HalfPlane(0))."""
    model = case.scaled
    res = toolbox_call(ts.max_decay_rate, model, rtol=1e-2, max_solves=14)
    if isinstance(res, ts.TSToolboxError):
        return
    if res.status == "feasible":
        worst = independent_region_check(model, res.X, res.K, _rate_region(model, res.decay_rate))
        assert worst < 0, f"certified α = {res.decay_rate:.4g} fails the independent check"
        assert res.lower <= res.upper
    if not res.other_proved:
        return
    zero = np.zeros((model.n_vertices, model.n_inputs, model.n_states))
    open_loop = toolbox_call(ts.max_decay_rate, model, zero, rtol=1e-2, max_solves=14)
    if isinstance(open_loop, ts.TSToolboxError) or open_loop.status != "feasible":
        return
    if model.is_discrete:  # proved: no design reaches a radius below res.lower
        assert open_loop.radius >= res.lower * (1 - 1e-9), (
            f"proved lower radius {res.lower:.6g} beaten by K = 0: ρ = {open_loop.radius:.6g}")
    else:  # proved: no design reaches a rate above res.upper
        assert open_loop.decay_rate <= res.upper + 1e-9 * max(1.0, abs(res.upper)), (
            f"proved upper end {res.upper:.6g} beaten by K = 0: α = {open_loop.decay_rate:.6g}")
