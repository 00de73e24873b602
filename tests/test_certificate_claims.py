"""What a summary claims: a region certificate places the poles of the *frozen* loops, and it
certifies stability only for a region inside the stability region (docs/verdicts.md, "What a
certificate does not say"; issue 30 item 5)."""

from __future__ import annotations

import pytest

import tstoolbox as ts
from tstoolbox.lmi.engine.results import region_note

CONT = ts.TSModel.from_vertices([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]],
                                [[0.0], [1.0]])


@pytest.mark.parametrize("region, discrete", [
    (ts.HalfPlane(0.0), False), (ts.HalfPlane(2.0), False), (ts.Disk(0.0, 1.0), True),
    (ts.Disk(0.0, 0.5), True)])
def test_decay_regions_need_no_note(region, discrete):
    assert region_note(region, discrete) == ""


@pytest.mark.parametrize("region, discrete", [
    (ts.HalfPlane(1.0) & ts.ConicSector(0.7), False),
    (ts.HalfPlane(0.0) & ts.Disk(-2.0, 1.5), False),
    (ts.VerticalStrip(-5.0, -1.0), False),
    (ts.Disk(0.5, 0.4), True)])
def test_shape_constrains_frozen_loops_only(region, discrete):
    note = region_note(region, discrete)
    assert "frozen loop" in note and "time-varying membership has no eigenvalues" in note
    assert "no stability" not in note


@pytest.mark.parametrize("region, discrete", [
    (ts.Disk(-0.3, 0.5), False), (ts.VerticalStrip(-1.0, 0.5), False),
    (ts.HalfPlane(-0.5), False), (ts.Disk(0.0, 1.2), True), (ts.Disk(0.5, 0.6), True)])
def test_region_outside_the_stability_region_certifies_no_stability(region, discrete):
    assert "no stability is certified" in region_note(region, discrete)


def test_summary_says_the_sector_is_for_frozen_memberships():
    d = ts.pdc_synthesis(CONT, ts.HalfPlane(1.0) & ts.ConicSector(0.7))
    assert d.status == "feasible"
    text = d.summary()
    assert "ConicSector(theta=0.7) places the eigenvalues of every frozen loop" in text
    # the plain stability design gets no such note
    assert "frozen loop" not in ts.pdc_synthesis(CONT).summary()


def test_summary_of_a_pole_location_answer_outside_the_stability_region():
    """The LMI of Disk(−0.3, 0.5) has solutions for an unstable model (the disk reaches Re s = 0.2):
    whatever the front end answers, a feasible certificate must not read as stability."""
    m = ts.TSModel.from_vertices([[[0.1]], [[0.05]]], [[[1.0]], [[1.0]]])
    try:
        c = ts.quadratic_stability(m, ts.Disk(-0.3, 0.5))
    except ts.InvalidInputError:
        return  # refused: nothing is claimed
    if c.status == "feasible":
        assert "no stability is certified" in c.summary()
