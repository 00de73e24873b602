"""The pendubot's TS models carry their validity region (issue 24): the slab |ζ| ≤ Ω in design
coordinates, checked against the premise itself, and every design states it (no
"validity region is not known" among its fragility reasons)."""

from __future__ import annotations

import warnings

import numpy as np
import pendubot
import pytest
from pendubot.certified import certified_lpv, validity_slab

import tstoolbox


def test_the_slab_is_where_the_premise_is_in_its_bounds() -> None:
    # independent of the slab's code: the premise function of certified_lpv, on random states
    # (regulation: no exogenous heading rate)
    v = validity_slab(heading_rate_max=0.7)
    prem = certified_lpv(heading_rate_max=0.7).premises[0]
    z = np.random.default_rng(0).normal(scale=2.0, size=(400, 8))
    zeta = prem.func(z, None)
    inside = (zeta >= prem.lo) & (zeta <= prem.hi)
    assert 0 < inside.sum() < len(z)
    np.testing.assert_array_equal(v.contains(z), inside)
    assert validity_slab(n_states=10).H.shape == (2, 10)
    with pytest.raises(tstoolbox.InvalidInputError, match="n_states"):
        validity_slab(n_states=7)


def states_its_validity_region(res: object) -> None:
    """``res`` (a design's toolbox result) records the slab and is not called fragile for a
    missing validity region (also used by the robust and delay design tests)."""
    assert res.status == "feasible"
    v = res.model.validity
    assert v is not None
    np.testing.assert_array_equal(v.H, validity_slab(n_states=res.model.n_states).H)
    assert not any("validity region is not known" in w for w in res.warnings), res.warnings
    text = res.summary()
    assert "the model's validity region" in text and "no validity region" not in text, text
    # the input bound's invariant ellipsoid is not kept inside the slab (infeasible with the
    # Figure 3 state): the front end's option, whose weaker guarantee the engine states
    assert res.call_options["invariant_ellipsoid"] == "unconstrained"
    assert 'was not kept inside the validity region (invariant_ellipsoid="unconstrained")' in text


def test_the_certified_design_states_its_validity_region() -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        d = pendubot.certified_design()
    states_its_validity_region(d.design)
    assert not any("validity region is not known" in str(w.message) for w in caught)
    # the fragility that remains (the margin) is still issued, once, naming the design
    frag = [str(w.message) for w in caught if issubclass(w.category, tstoolbox.FragileDesignWarning)]
    assert len(frag) == 1 and frag[0].startswith("certified_design: the result is fragile")
    assert d.design.warnings and "by a hair" in d.design.warnings[0]


def test_the_certified_design_is_the_problem_without_the_slab_constraint(
        certified: pendubot.CertifiedDesign) -> None:
    """``invariant_ellipsoid="unconstrained"`` solves the LMIs of the model without its slab
    (the path before the option: the gains and X are bit for bit the same)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="input_bound/output_bound hold")  # no slab
        warnings.simplefilter("ignore", tstoolbox.FragileDesignWarning)
        old = tstoolbox.pdc_synthesis(certified.model.replace(validity=None),
                                      tstoolbox.Disk(0.0, certified.radius), x0=certified.x0,
                                      input_bound=certified.input_bound, objective="margin")
    np.testing.assert_array_equal(old.K, certified.K)
    np.testing.assert_array_equal(old.X, certified.X)
    # judged on the model with its slab: the same fragility, less the unknown region
    assert certified.design.warnings == tuple(
        w for w in old.warnings if "validity region is not known" not in w)


def test_domain_of_attraction_of_the_certified_design_is_in_the_slab(
        certified: pendubot.CertifiedDesign) -> None:
    doa = tstoolbox.domain_of_attraction(certified.design)
    assert doa.level > 0
    # its largest heading rate sqrt(level hᵀP⁻¹h) equals Ω on the binding face
    h = validity_slab().H[0]
    assert np.sqrt(doa.level * h @ np.linalg.solve(doa.P, h)) == pytest.approx(1.0, rel=1e-6)
