"""One spelling per concept (issue 21 item 3): the renamed names keep working for one release,
each with a DeprecationWarning, and give the same object."""

from __future__ import annotations

import importlib
import warnings

import numpy as np
import pytest

import tstoolbox as ts

#: (module, old name, new name)
CLASSES = [
    ("tstoolbox", "HinfResult", "HinfDesign"),
    ("tstoolbox", "DecayRateResult", "DecayRateDesign"),
    ("tstoolbox", "LQRVerifyResult", "LQRVerifyDesign"),
    ("tstoolbox.lmi", "HinfResult", "HinfDesign"),
    ("tstoolbox.lmi", "DecayRateResult", "DecayRateDesign"),
    ("tstoolbox.lmi", "LQRVerifyResult", "LQRVerifyDesign"),
    ("tstoolbox.lmi", "NonQuadraticSynthesis", "NonQuadraticProblem"),
    ("tstoolbox.lmi", "FuzzyLyapunovSynthesis", "FuzzyLyapunovProblem"),
    ("tstoolbox.lmi.problems.hinf", "HinfResult", "HinfDesign"),
    ("tstoolbox.lmi.problems.decay", "DecayRateResult", "DecayRateDesign"),
    ("tstoolbox.lmi.problems.lqr_verify", "LQRVerifyResult", "LQRVerifyDesign"),
    ("tstoolbox.lmi.problems.stability", "QuadraticStability", "QuadraticStabilityProblem"),
    ("tstoolbox.lmi.problems.verify", "VerifyPDC", "VerifyPDCProblem"),
    ("tstoolbox.lmi.problems.pdc", "PDCSynthesis", "PDCProblem"),
    ("tstoolbox.lmi.problems.nonquadratic", "NonQuadraticSynthesis", "NonQuadraticProblem"),
    ("tstoolbox.lmi.problems.fuzzy_lyapunov", "FuzzyLyapunovSynthesis", "FuzzyLyapunovProblem"),
    ("tstoolbox.lmi.hinf", "HinfResult", "HinfDesign"),
    ("tstoolbox.lmi.decay", "DecayRateResult", "DecayRateDesign"),
    ("tstoolbox.lmi.lqr", "LQRVerifyResult", "LQRVerifyDesign"),
    ("tstoolbox.lmi.analysis", "QuadraticStability", "QuadraticStabilityProblem"),
    ("tstoolbox.lmi.analysis", "VerifyPDC", "VerifyPDCProblem"),
    ("tstoolbox.lmi.synthesis", "PDCSynthesis", "PDCProblem"),
    ("pendubot.certified", "DomainOfAttraction", "CertifiedDomain"),
]


@pytest.mark.parametrize(("module", "old", "new"), CLASSES,
                         ids=[f"{m}.{o}" for m, o, _ in CLASSES])
def test_old_class_name_warns_and_is_the_new_one(module: str, old: str, new: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the shim modules warn on import
        mod = importlib.import_module(module)
    with pytest.warns(DeprecationWarning, match=rf"{old} is deprecated: use .*{new}"):
        obj = getattr(mod, old)
    assert obj is getattr(mod, new)
    assert old not in getattr(mod, "__all__", [])


def test_unknown_names_still_raise() -> None:
    with pytest.raises(AttributeError, match="no attribute 'NoSuchName'"):
        ts.NoSuchName  # noqa: B018
    with pytest.raises(AttributeError):
        ts.lmi.problems.pdc.NoSuchName  # noqa: B018


def test_nonquadratic_p_is_x_and_rate_is_radius() -> None:
    """``P`` was the *inverse* Lyapunov matrix: now ``X``; ``rate`` was a disk radius."""
    A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
    B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
    d = ts.nonquadratic_synthesis(ts.TSModel.from_vertices(A, B, dt=0.1), ts.Disk(0.0, 0.99))
    assert d.status == "feasible" and d.radius == 0.99
    with pytest.warns(DeprecationWarning, match="inverse Lyapunov matrix"):
        P = d.P
    assert P is d.X
    with pytest.warns(DeprecationWarning, match="radius"):
        assert d.rate == d.radius
    # the Lyapunov matrix of V = xᵀ P(h) x
    h = np.array([0.3, 0.7])
    x = np.array([0.4, -1.0])
    Ph = d.lyapunov_matrix(h)
    np.testing.assert_allclose(Ph, np.linalg.inv(0.3 * d.X[0] + 0.7 * d.X[1]), rtol=1e-12)
    assert float(x @ Ph @ x) == pytest.approx(float(d.lyapunov(x, h)), rel=1e-12)
    assert set(d.variables) >= {"X0", "X1", "G0", "G1", "F0", "F1"}


def test_variables_numbered_from_zero() -> None:
    m = ts.TSModel.from_vertices([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]],
                                 [[0.0], [1.0]], validity=[(-1.0, 1.0), (-2.0, 2.0)])
    h = ts.hinf_synthesis(m, Bw=[[0.0], [1.0]], Cz=[[1.0, 0.0], [0.0, 0.0]], Dzu=[[0.0], [0.1]],
                          gamma_rtol=1e-1)
    assert {"M0", "M1"} <= set(h.variables) and "M2" not in h.variables
    o = ts.observer_synthesis(m, [[1.0, 0.0]], decay_rate=1.0)
    assert {"N0", "N1"} <= set(o.variables) and "N2" not in o.variables
    d = ts.domain_synthesis(m, input_bound=10.0, rtol=1e-1)
    assert {"M0", "M1"} <= set(d.variables) and "M2" not in d.variables
