"""LMI regions: characteristic matrices, membership, intersections, bad parameters."""

import math

import numpy as np
import pytest

from tstoolbox import (
    ConicSector,
    Disk,
    HalfPlane,
    Intersection,
    InvalidInputError,
    Region,
    VerticalStrip,
)

RNG = np.random.default_rng(42)
PTS = RNG.uniform(-3, 3, 4000) + 1j * RNG.uniform(-3, 3, 4000)


@pytest.mark.parametrize(
    ("region", "inside"),
    [
        (Disk(0.3, 0.7), lambda s: np.abs(s - 0.3) < 0.7),
        (HalfPlane(0.5), lambda s: s.real < -0.5),
        (ConicSector(math.pi / 6), lambda s: np.abs(s.imag) < math.tan(math.pi / 6) * -s.real),
        (VerticalStrip(-2.0, -0.5), lambda s: (s.real > -2.0) & (s.real < -0.5)),
    ],
)
def test_membership_matches_geometry(region, inside):
    # f_D(s) = L + M s + Mᵀ s̄ ≺ 0 built generically from (L, M) must describe the set
    d = region.distance(PTS)
    np.testing.assert_array_equal(d < 0, inside(PTS))
    L, M = region.characteristic_matrices()
    np.testing.assert_array_equal(L, L.T)
    assert L.shape == M.shape


def test_distances_are_euclidean_for_disk_halfplane_strip():
    s = np.array([1.0 + 0j, 0.3 + 2j])
    np.testing.assert_allclose(Disk(0.3, 0.7).distance(s), np.abs(s - 0.3) - 0.7)
    np.testing.assert_allclose(HalfPlane(0.5).distance(s), s.real + 0.5)
    np.testing.assert_allclose(VerticalStrip(-1, 0).distance(s), s.real - 0.0)


def test_intersection_flattens_and_contains_all():
    D = Disk(0, 0.9) & HalfPlane(-0.2) & Disk(0, 0.9)
    assert isinstance(D, Intersection)
    assert len(D.parts) == 2  # duplicate disk dropped
    inside = (np.abs(PTS) < 0.9) & (PTS.real < 0.2)
    np.testing.assert_array_equal(D.distance(PTS) < 0, inside)
    L, M = D.characteristic_matrices()
    assert L.shape == (3, 3) and M.shape == (3, 3)
    assert D.contains([0.1 + 0.1j, 0.1 - 0.1j])
    assert not D.contains([0.5])
    assert "Disk" in repr(D) and "HalfPlane" in repr(D)


def test_contains_tolerance_and_stability_region():
    assert Disk().contains([0.9999])
    assert not Disk().contains([1.0])  # strict
    assert Disk().contains([1.0], tol=1e-9)
    assert not Disk().contains([0.95], tol=-0.1)  # demand 0.1 inside
    assert Disk(0, 0.95).within_stability_region(discrete=True)
    assert not Disk(0.5, 0.7).within_stability_region(discrete=True)
    assert HalfPlane(0.1).within_stability_region(discrete=False)
    assert not HalfPlane(-0.1).within_stability_region(discrete=False)
    assert (HalfPlane(-1) & ConicSector(0.5)).within_stability_region(discrete=False)
    assert isinstance(Disk(), Region)


def test_bad_parameters():
    with pytest.raises(InvalidInputError, match="radius"):
        Disk(0, 0)
    with pytest.raises(InvalidInputError, match="radius"):
        Disk(0, -1)
    with pytest.raises(InvalidInputError, match="center"):
        Disk(0.5j, 1)
    with pytest.raises(InvalidInputError, match="center"):
        Disk(float("nan"), 1)
    with pytest.raises(InvalidInputError, match="theta"):
        ConicSector(math.pi / 2)
    with pytest.raises(InvalidInputError, match="theta"):
        ConicSector(-0.1)
    with pytest.raises(InvalidInputError, match="lo < hi"):
        VerticalStrip(1.0, 1.0)
    with pytest.raises(InvalidInputError, match="alpha"):
        HalfPlane("fast")
    with pytest.raises(InvalidInputError, match="Region"):
        Intersection(Disk(), "disk")
    with pytest.raises(TypeError):
        Disk() & 3
    with pytest.raises(InvalidInputError, match="finite"):
        Disk().contains([np.nan])


def test_nested_parts_are_simplified_away():
    assert HalfPlane(0.0) & HalfPlane(0.5) == HalfPlane(0.5)
    assert HalfPlane(0.5) & HalfPlane(0.0) == HalfPlane(0.5)
    assert Disk(0, 1) & Disk(0, 0.9) == Disk(0, 0.9)
    assert Disk(0, 1) & Disk(0.2, 0.5) == Disk(0.2, 0.5)  # nested, different centres
    assert VerticalStrip(-5, 0) & VerticalStrip(-3, -1) == VerticalStrip(-3, -1)
    assert HalfPlane(0.1) & VerticalStrip(-3, -1) == VerticalStrip(-3, -1)
    assert ConicSector(0.5) & ConicSector(0.3) == ConicSector(0.3)
    assert HalfPlane(0.0) & HalfPlane(-0.0) == HalfPlane(0.0)  # ±0 keys differ; one kept
    # not nested: both stay, and the simplified region is the same set
    D = Disk(0, 0.5) & Disk(0.3, 0.5) & HalfPlane(-1.0)
    assert isinstance(D, Intersection) and len(D.parts) == 2
    full = np.max(np.stack([Disk(0, 0.5).distance(PTS), Disk(0.3, 0.5).distance(PTS),
                            HalfPlane(-1.0).distance(PTS)]), axis=0) < 0
    np.testing.assert_array_equal(D.distance(PTS) < 0, full)
    assert Disk(0, 0.5).includes(Disk(0.3, 0.5)) is False


def test_decay_rate_adds_no_redundant_region_lmis():
    from tstoolbox import TSModel, pdc_synthesis

    A = np.array([[[0.0, 1.0], [1.0, -0.5]], [[0.0, 1.0], [2.0, -0.2]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [1.3]]])
    m = TSModel.from_vertices(A, B)
    plain = pdc_synthesis(m)
    d = pdc_synthesis(m, decay_rate=0.5)
    assert d.status == "feasible" and d.region == HalfPlane(0.5)
    assert len(d.certificate.lmis) == len(plain.certificate.lmis)
    assert np.linalg.eigvals(m.A + m.B @ d.K).real.max() < -0.5
    md = TSModel.from_vertices(np.eye(2) + 0.1 * A, 0.1 * B, dt=0.1)
    dd = pdc_synthesis(md, decay_rate=0.5)
    assert dd.region == Disk(0, np.exp(-0.05))
    assert len(dd.certificate.lmis) == len(pdc_synthesis(md).certificate.lmis)
    # a given stricter region absorbs the decay-rate region, a weaker one does not
    assert pdc_synthesis(m, HalfPlane(1.0), decay_rate=0.5).region == HalfPlane(1.0)
