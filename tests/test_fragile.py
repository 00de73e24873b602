"""Fragility is part of the verdict (issue 27 item 1): every design result carries ``warnings``,
shown by ``summary()`` under its own heading and issued once as ``FragileDesignWarning``; each
names the option that addresses it (docs/verdicts.md, "Fragile results")."""

from __future__ import annotations

import dataclasses
import re
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import tstoolbox as ts
from tstoolbox.lmi.engine.design import (
    FRAGILE_CONDITION,
    FRAGILE_GAIN,
    FRAGILE_MARGIN,
    Design,
    fragility,
    gain_scale,
)

ROOT = Path(__file__).resolve().parents[1]
A2 = [[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]]


def _fragile(record: list[warnings.WarningMessage]) -> list[str]:
    return [str(w.message) for w in record if issubclass(w.category, ts.FragileDesignWarning)]


def _x1(x: np.ndarray, e: object = None) -> np.ndarray:
    return np.sin(x[..., 0])


def _heading(x: np.ndarray, e: object = None) -> np.ndarray:
    return np.cos(np.asarray(e)[..., 0])


def _model(func: object = _x1, validity: object = None) -> ts.TSModel:
    return ts.TSModel.from_vertices(A2, [[0.0], [1.0]], validity=validity,
                                    premises=[ts.Premise("z", (-1.0, 1.0), func=func)])


@pytest.fixture(scope="module")
def cart_pendulum() -> ts.TSModel:
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import cart_pendulum_model  # the docs' model (docs/modelling.md)
    finally:
        sys.path.remove(str(ROOT / "examples"))
    return cart_pendulum_model.model


HINF = {"Bw": [[0.0], [1.0]], "Cz": [[1.0, 0.0], [0.0, 0.0]], "Dzu": [[0.0], [0.01]]}


def test_warning_class() -> None:
    assert issubclass(ts.FragileDesignWarning, UserWarning)
    assert ts.FragileDesignWarning.__module__ == "tstoolbox.errors"


def test_cart_pendulum_hinf_without_max_gain_is_flagged(cart_pendulum: ts.TSModel) -> None:
    """The done-when of issue 27: gains of ~10⁷ on the docs' model are flagged, and the summary
    points to max_gain=; the warning is issued once."""
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        h = ts.hinf_synthesis(cart_pendulum, **HINF)
    assert h.status == "feasible"
    assert gain_scale(h.K, cart_pendulum.A, cart_pendulum.B) > FRAGILE_GAIN
    gains = [w for w in h.warnings if w.startswith("gains large")]
    assert len(gains) == 1 and "max_gain=" in gains[0], h.warnings
    text = h.summary()
    head = text.index("Warnings (fragile result")
    assert "max_gain=" in text[head:] and text.index(h.certificate.summary()) < head
    issued = _fragile(record)
    assert len(issued) == 1 and "max_gain=" in issued[0] and "hinf_synthesis" in issued[0]
    assert f"warnings={len(h.warnings)}" in repr(h)


def test_cart_pendulum_hinf_with_max_gain_is_not(cart_pendulum: ts.TSModel) -> None:
    """The option the warning names removes it."""
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        h = ts.hinf_synthesis(cart_pendulum, **HINF, max_gain=1e4, gamma_rtol=1e-2)
    assert h.status == "feasible" and h.warnings == () and not _fragile(record)
    assert "Warnings" not in h.summary() and "warnings=" not in repr(h)


def test_gain_scale_is_the_same_in_any_units_of_each_input() -> None:
    """Two inputs in units 10¹⁰ and 10⁻¹⁰ (B → B S, K → S⁻¹ K): ‖B_i K_i‖ does not move;
    the former ‖K_i‖‖B_i‖ moved by 10²⁰ (a false warning on tests/test_soundness_units.py's
    model). One input: the two agree (‖b kᵀ‖ = ‖b‖‖k‖). Observers: ‖L_i C_i‖ likewise."""
    rng = np.random.default_rng(1)
    A, B, K = rng.normal(size=(2, 3, 3)), rng.normal(size=(2, 3, 2)), rng.normal(size=(2, 2, 3))
    S = np.diag([1e10, 1e-10])
    s = gain_scale(K, A, B)
    assert gain_scale(np.linalg.inv(S) @ K, A, B @ S) == pytest.approx(s, rel=1e-9)
    old = np.max(np.linalg.norm(np.linalg.inv(S) @ K, 2, axis=(1, 2))
                 * np.linalg.norm(B @ S, 2, axis=(1, 2)) / np.linalg.norm(A, 2, axis=(1, 2)))
    assert old > 1e15 * s
    b, k = B[:, :, :1], K[:, :1, :]
    np.testing.assert_allclose(gain_scale(k, A, b), np.max(
        np.linalg.norm(k, 2, axis=(1, 2)) * np.linalg.norm(b, 2, axis=(1, 2))
        / np.linalg.norm(A, 2, axis=(1, 2))), rtol=1e-12)
    C, L = rng.normal(size=(2, 2, 3)), rng.normal(size=(2, 3, 2))
    so = gain_scale(L, A, C, observer=True)
    assert gain_scale(L @ S, A, np.linalg.inv(S) @ C, observer=True) == pytest.approx(so, rel=1e-9)


def test_gain_scale_is_dimensionless() -> None:
    """‖K‖‖B‖/‖A‖ does not change with the units of the input or of time."""
    rng = np.random.default_rng(0)
    A, B, K = rng.normal(size=(2, 3, 3)), rng.normal(size=(2, 3, 1)), rng.normal(size=(2, 1, 3))
    s = gain_scale(K, A, B)
    assert gain_scale(K / 7.0, A, B * 7.0) == pytest.approx(s, rel=1e-12)  # input units
    assert gain_scale(K * 1e3, A * 1e3, B) == pytest.approx(s, rel=1e-12)  # time units
    assert np.isnan(gain_scale(K, np.zeros_like(A), B))


def _replace(d: Design, **kw: object) -> Design:
    return dataclasses.replace(d, **kw)


def test_each_rule_on_a_feasible_design() -> None:
    model = _model(validity=[(-1.0, 1.0), (-2.0, 2.0)])
    d = ts.pdc_synthesis(model)
    assert d.status == "feasible" and d.warnings == () and fragility(d, model) == ()
    # gains
    K = d.K * 2 * FRAGILE_GAIN * 2.0
    w = fragility(_replace(d, K=K), model)
    assert len(w) == 1 and "max_gain=" in w[0]
    # condition number of X (and so of P), balanced to a unit diagonal: a needle that no
    # choice of state units removes (κ = 2·FRAGILE_CONDITION)
    R = np.array([[1.0, -1.0], [1.0, 1.0]]) / np.sqrt(2.0)
    X = R @ np.diag([1.0, 0.5 / FRAGILE_CONDITION]) @ R.T
    w = fragility(_replace(d, X=X), model)
    assert len(w) == 1 and "κ(X)" in w[0] and "x_bound=" in w[0]
    # the certificate's margin
    cert = dataclasses.replace(d.certificate, margin=0.5 * FRAGILE_MARGIN)
    w = fragility(_replace(d, certificate=cert), model)
    assert len(w) == 1 and "margin" in w[0] and "max_gain=" in w[0] and "region" in w[0]
    # nothing is fragile about an infeasible result
    assert fragility(_replace(d, status="infeasible", K=K, X=X, certificate=cert), model) == ()


def test_validity_region_not_known() -> None:
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        d = ts.pdc_synthesis(_model())
    assert len(d.warnings) == 1 and "validity" in d.warnings[0]
    assert "validity=" in d.warnings[0] and len(_fragile(record)) == 1
    # premises of exogenous signals only: the model holds for every state
    assert ts.pdc_synthesis(_model(func=_heading)).warnings == ()
    # premises without a func: their relation to the state is not known
    assert len(ts.pdc_synthesis(_model(func=None)).warnings) == 1


def test_margin_rule_on_an_analysis() -> None:
    """Two vertices that have a common quadratic Lyapunov function iff a < 2 (margin ≈ (2 − a)/4):
    just inside the limit, the certificate holds by a hair."""

    def model(a: float) -> ts.TSModel:
        return ts.TSModel.from_vertices([[[-1.0, a], [0.0, -1.0]], [[-1.0, 0.0], [a, -1.0]]],
                                        [[0.0], [1.0]])

    ok = ts.quadratic_stability(model(1.9))
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        tight = ts.quadratic_stability(model(2.0 - 1e-5))
    assert ok.warnings == ()
    assert tight.status == "feasible" and tight.margin < FRAGILE_MARGIN
    assert len(tight.warnings) == 1 and "margin" in tight.warnings[0]
    assert "Warnings" in tight.summary() and len(_fragile(record)) == 1


def test_bracket_end_not_proved() -> None:
    m = ts.TSModel.from_vertices([[[-1.0]], [[-2.0]]], [[1.0]])
    h = ts.hinf_analysis(m, np.zeros((2, 1, 1)), Bw=[[1.0]], Cz=[[1.0]])
    assert h.lower_proved and h.warnings == ()
    w = fragility(_replace(h, lower_proved=False))
    assert len(w) == 1 and "NOT proved" in w[0] and "max_gain=" in w[0]
    d = ts.max_decay_rate(ts.TSModel.from_vertices([[[0.0, 1.0], [-2.0, -3.0]]], [[0.0], [1.0]]),
                          np.zeros((1, 1, 2)))
    assert d.status == "feasible" and d.warnings == ()
    assert d.other_proved
    w = fragility(_replace(d, other_proved=False))
    assert len(w) == 1 and "upper end" in w[0] and "solver=" in w[0]


def test_issued_once_by_the_outermost_front_end() -> None:
    """output_feedback_synthesis calls pdc_synthesis and observer_synthesis: one warning."""
    model = ts.TSModel.from_vertices(A2, [[[0.0], [1.0]], [[0.0], [0.8]]],
                                     premises=[ts.Premise("z", (-1.0, 1.0), func=_x1)])
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        d = ts.output_feedback_synthesis(model, [[1.0, 0.0]], controller={"decay_rate": 0.5},
                                         observer={"decay_rate": 2.0})
    assert d.status == "feasible" and len(d.warnings) == 1
    assert len(_fragile(record)) == 1
    assert len(d.controller.warnings) == 1  # the parts know it too, silently


def test_observer_gains_against_c() -> None:
    d = ts.observer_synthesis(_model(validity=[(-1.0, 1.0), (-2.0, 2.0)]), [[1.0, 0.0]],
                              decay_rate=1.0)
    assert d.status == "feasible" and d.warnings == ()
    model = _model(validity=[(-1.0, 1.0), (-2.0, 2.0)])
    w = fragility(_replace(d, L=d.L * 10 * FRAGILE_GAIN), model)
    assert len(w) == 1 and "‖L_i C_i‖" in w[0]


def test_warnings_survive_saving(tmp_path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ts.FragileDesignWarning)
        d = ts.pdc_synthesis(_model())
    assert d.warnings
    back = ts.load(d.save(tmp_path / "d"))
    assert back.warnings == d.warnings and back.summary() == d.summary()


def test_an_optimized_cost_bound_is_not_called_fragile_for_its_tight_margin() -> None:
    """guaranteed_cost_synthesis (like H∞'s γ, a decay rate, a domain size) tightens λ until
    the certificate just holds: its relative margin is tiny by construction and says how close
    λ is to this X's limit, not how robust the loop is — so no "holds by a hair" warning
    (the docs' example ran into it). The same certificate without the bracket is judged."""
    import dataclasses
    import warnings

    zlo = float(np.sinc(1.2 / np.pi))
    z = ts.Premise("z", (zlo, 1.0), func=lambda x, e: np.sinc(x[..., 0] / np.pi))
    A = [[[0.0, 1.0], [zv, -0.2]] for zv in (zlo, 1.0)]
    model = ts.TSModel.from_vertices(A, [[0.0], [1.0]], premises=[z],
                                     validity=[(-1.2, 1.2), (-4.0, 4.0)])
    with warnings.catch_warnings():
        warnings.simplefilter("error", ts.FragileDesignWarning)
        gc = ts.guaranteed_cost_synthesis(model, np.diag([1.0, 0.1]), [[0.5]], x0=[0.5, 0.0])
    assert gc.status == "feasible" and gc.bracket is not None and not gc.warnings
    assert gc.certificate.margin < 1e-5  # tight by construction
    plain = dataclasses.replace(gc, bracket=None).checked(model)
    assert any("holds by a hair" in w for w in plain.warnings)


def _units_free(warns: tuple[str, ...]) -> list[str]:
    """The warnings without the largest gain in the user's units (which they state too)."""
    return [re.sub(r"\(largest ‖K_i‖₂ = [^)]*\)", "", w) for w in warns]


def test_fragility_is_judged_in_any_state_units() -> None:
    """A diagonal change of the state units (x' = S x: X' = S X S, K' = K S⁻¹, A' = S A S⁻¹,
    B' = S B) changes no warning and none of its numbers: the gains and κ(X) are judged in the
    states that give X a unit diagonal. Before, κ(X) and ‖K‖‖B‖/‖A‖ were taken in the user's
    units: X = diag(1, 10⁻⁹) of a well-posed design in mixed units warned, and scaling one
    state by 10⁵ made a warning appear or vanish."""
    model = _model(validity=[(-1.0, 1.0), (-2.0, 2.0)])
    d = ts.pdc_synthesis(model)
    assert d.status == "feasible" and d.warnings == ()
    R = np.array([[1.0, -1.0], [1.0, 1.0]]) / np.sqrt(2.0)
    cases = [(d.X, d.K), (R @ np.diag([1.0, 1e-9]) @ R.T, d.K), (d.X, d.K * 3e4)]
    for X, K in cases:
        base = fragility(_replace(d, X=X, K=K), model)
        for s in ([1e-5, 1.0], [1.0, 1e5], [3e4, 2e-3]):
            S = np.diag(s)
            Si = np.diag(1.0 / np.asarray(s))
            m2 = model.replace(A=S @ model.A @ Si, B=S @ model.B,
                               validity=[(-s[0], s[0]), (-2.0 * s[1], 2.0 * s[1])])
            w = fragility(_replace(d, X=S @ X @ S, K=K @ Si), m2)
            assert _units_free(w) == _units_free(base), (s, base, w)
    assert fragility(_replace(d, X=np.diag([1.0, 1e-9])), model) == ()  # units, not a needle
    assert [len(fragility(_replace(d, X=X, K=K), model)) for X, K in cases] == [0, 1, 1]

