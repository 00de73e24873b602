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


# ---------------------------------------------------------------- predicates vs sampled points
# (issue 30 item 7: `Disk._within_stability` without the `abs` and `VerticalStrip.includes` with
# `or` for `and` survived the suite; every closed-form predicate is now compared with sampled
# points of the plane, at edges and at scales 1e±13.)

from tstoolbox import LMIRegion  # noqa: E402
from tstoolbox.model.regions import decay_rate_of, stability_note, stabilizing_region  # noqa: E402

SCALES = (1e-13, 1.0, 1e13)


def _boundary(reg, s, k=721, window=60.0):
    """Points on the boundary of a primitive region (and inside it, just off the boundary)."""
    t = np.linspace(-1.0, 1.0, k)
    if isinstance(reg, Disk):
        th = np.linspace(0.0, 2 * np.pi, k)
        pts = reg.center + reg.radius * np.exp(1j * th)
    elif isinstance(reg, HalfPlane):
        pts = -reg.alpha + 1j * window * s * t
    elif isinstance(reg, VerticalStrip):
        pts = np.concatenate([reg.lo + 1j * window * s * t, reg.hi + 1j * window * s * t])
    elif isinstance(reg, ConicSector):
        r = window * s * (t + 1) / 2
        pts = np.concatenate([-r * np.exp(1j * reg.theta), -r * np.exp(-1j * reg.theta)])
    else:
        raise TypeError(reg)
    return pts


def _inside_points(reg, s, rng, k=3000, window=60.0):
    """Sampled points of an (open) region, at least 1e-9 of the scale inside it."""
    pts = s * window * (rng.uniform(-1, 1, k) + 1j * rng.uniform(-1, 1, k))
    near = np.concatenate([_boundary(p, s) for p in reg.parts])
    c = np.concatenate([pts, near * (1 - 1e-7), near - 1e-7 * s, near + 1e-7 * s])
    return c[reg.distance(c) < -1e-9 * s]


def _in_stability(z, discrete, s):
    return np.abs(z) < 1.0 if discrete else z.real < 0.0 * s


def _random_primitive(rng, s, discrete):
    if discrete:
        return Disk(rng.choice([-1, 1]) * rng.uniform(0.0, 0.9), rng.uniform(0.05, 1.2))
    k = rng.integers(4)
    if k == 0:
        return Disk(s * rng.uniform(-5, 2), s * rng.uniform(0.1, 5))
    if k == 1:
        return HalfPlane(s * rng.uniform(-2, 2))
    if k == 2:
        lo = rng.uniform(-6, 1)
        return VerticalStrip(s * lo, s * (lo + rng.uniform(0.2, 6)))
    return ConicSector(rng.uniform(0.1, 1.5))


# edge cases: (region, discrete, is it inside the stability region)
STABILITY_EDGES = [
    (Disk(0.5, 0.5), True, True), (Disk(-0.5, 0.5), True, True),  # touch z = ±1 (open)
    (Disk(-0.9, 0.5), True, False), (Disk(0.9, 0.5), True, False),  # the `abs` mutant
    (Disk(-0.3, 0.5), True, True), (Disk(-0.3, 0.5), False, False),  # issue 30 item 4(a)
    (Disk(-3.0, 2.0), False, True), (Disk(-3.0, 3.0), False, True), (Disk(-3.0, 3.1), False, False),
    (Disk(0.0, 1.0), False, False), (HalfPlane(0.0), False, True), (HalfPlane(-1e-300), False, False),
    (VerticalStrip(-2.0, 0.0), False, True), (VerticalStrip(-2.0, 1e-300), False, False),
    (VerticalStrip(0.5, 2.0), False, False), (ConicSector(1.5), False, True),
    (HalfPlane(-1.0) & ConicSector(0.5), False, True), (Disk(0, 2) & Disk(0.5, 0.5), True, True),
    (Disk(0, 2) & HalfPlane(-1.0), False, False),  # inside nothing shown: conservative False
    (ConicSector(0.5), True, False), (HalfPlane(1.0), True, False),  # s-plane regions are
    (VerticalStrip(-2.0, -1.0), True, False),  # never inside the unit disk
]


@pytest.mark.parametrize(("region", "discrete", "inside"), STABILITY_EDGES)
@pytest.mark.parametrize("s", SCALES)
def test_within_stability_region_at_edges(region, discrete, inside, s):
    def scaled(p):
        if discrete or s == 1.0:
            return p
        if isinstance(p, Disk):
            return Disk(s * p.center, s * p.radius)
        if isinstance(p, HalfPlane):
            return HalfPlane(s * p.alpha)
        if isinstance(p, VerticalStrip):
            return VerticalStrip(s * p.lo, s * p.hi)
        return p

    parts = [scaled(p) for p in region.parts]
    reg = parts[0] if len(parts) == 1 else Intersection(*parts)
    sc = 1.0 if discrete else s
    assert reg.within_stability_region(discrete) is inside
    assert (stability_note(reg, discrete) == "") is inside
    pts = _inside_points(reg, sc, np.random.default_rng(7))
    assert pts.size > 0
    if inside:  # sound: every sampled point of the region is stable
        assert np.all(_in_stability(pts, discrete, sc))
    # the design rule always returns a region inside the stability region, and equal to the
    # request on its stable points
    out, note = stabilizing_region(reg, discrete)
    assert out.within_stability_region(discrete)
    assert (note == "") is inside
    np.testing.assert_array_equal(out.distance(pts) < 0, _in_stability(pts, discrete, sc))


@pytest.mark.parametrize(("s", "discrete"), [(1e-13, False), (1.0, False), (1e13, False),
                                              (1.0, True)])
def test_within_stability_region_is_sound_on_random_regions(s, discrete):
    rng = np.random.default_rng(11 + int(discrete))
    n_true = 0
    for _ in range(80):
        reg = _random_primitive(rng, s, discrete)
        if rng.random() < 0.3:
            reg = reg & _random_primitive(rng, s, discrete)
        if reg.within_stability_region(discrete):
            n_true += 1
            pts = _inside_points(reg, s, rng, k=800)
            assert np.all(_in_stability(pts, discrete, s)), reg
    assert n_true >= 10  # the test exercises the True branch


# (outer, inner, includes): nested at edges, and near misses
INCLUDES_EDGES = [
    (Disk(0, 1), Disk(0.25, 0.75), True), (Disk(0, 1), Disk(-0.25, 0.75), True),
    (Disk(0, 1), Disk(0.25, 0.76), False), (Disk(0, 1), Disk(-0.25, 0.76), False),
    (Disk(0, 1), Disk(0, 1), True),
    (HalfPlane(0.0), HalfPlane(0.0), True), (HalfPlane(0.0), HalfPlane(0.5), True),
    (HalfPlane(0.5), HalfPlane(0.0), False),
    (HalfPlane(1.0), VerticalStrip(-3.0, -1.0), True), (HalfPlane(1.0), VerticalStrip(-3.0, -0.9), False),
    (HalfPlane(1.0), Disk(-2.0, 1.0), True), (HalfPlane(1.0), Disk(-2.0, 1.1), False),
    (ConicSector(0.5), ConicSector(0.5), True), (ConicSector(0.5), ConicSector(0.3), True),
    (ConicSector(0.3), ConicSector(0.5), False),
    (VerticalStrip(-2.0, 0.0), VerticalStrip(-2.0, 0.0), True),
    (VerticalStrip(-2.0, 0.0), VerticalStrip(-1.0, -0.5), True),
    (VerticalStrip(-1.0, 1.0), VerticalStrip(-2.0, 0.0), False),  # the `or` mutant: lo fails
    (VerticalStrip(-1.0, 1.0), VerticalStrip(0.0, 2.0), False),  # ... hi fails
    (VerticalStrip(-1.0, 1.0), VerticalStrip(-2.0, 2.0), False),
    (VerticalStrip(-3.0, 0.0), Disk(-1.5, 1.5), True), (VerticalStrip(-3.0, 0.0), Disk(-1.5, 1.6), False),
    (VerticalStrip(-3.0, 0.0), Disk(-0.5, 0.6), False), (VerticalStrip(-3.0, 0.0), Disk(-2.5, 0.6), False),
]


def _contained(outer, inner, s):
    """Sampled: every point on and just inside the boundary of ``inner`` is in the closure of
    ``outer`` (within 1e-9 of the scale)."""
    b = _boundary(inner, s)
    return bool(np.all(outer.distance(b) <= 1e-9 * s))


@pytest.mark.parametrize(("outer", "inner", "inc"), INCLUDES_EDGES)
def test_includes_at_edges_matches_sampled_containment(outer, inner, inc):
    assert outer.includes(inner) is inc
    assert _contained(outer, inner, 1.0) is inc
    # the simplified intersection is the same set as the AND of its parts
    pts = np.concatenate([_boundary(inner, 1.0), _boundary(outer, 1.0)])
    pts = np.concatenate([pts * (1 + 1e-3), pts * (1 - 1e-3), pts + 1e-3, pts - 1e-3, PTS])
    both = np.maximum(outer.distance(pts), inner.distance(pts)) < 0
    np.testing.assert_array_equal((outer & inner).distance(pts) < 0, both)


@pytest.mark.parametrize("s", SCALES)
def test_includes_is_sound_and_exact_where_decided_on_random_pairs(s):
    rng = np.random.default_rng(23)
    exact = {(Disk, Disk), (HalfPlane, HalfPlane), (ConicSector, ConicSector),
             (VerticalStrip, VerticalStrip), (HalfPlane, Disk), (HalfPlane, VerticalStrip),
             (VerticalStrip, Disk)}
    n_true = 0
    for _ in range(400):
        a, b = _random_primitive(rng, s, False), _random_primitive(rng, s, False)
        inc = a.includes(b)
        n_true += inc
        if inc:  # sound: contained
            assert _contained(a, b, s), (a, b)
        elif (type(a), type(b)) in exact:  # decided in closed form: exact (away from edges)
            assert not bool(np.all(a.distance(_boundary(b, s)) <= -1e-6 * s)), (a, b)
    assert n_true >= 20


def test_lmi_region_predicates_are_conservative_and_membership_exact():
    """An LMIRegion decides membership exactly from (L, M) but shows no inclusion or stability:
    designs then intersect it with the stability region."""
    L, M = Disk(-3, 2).characteristic_matrices()
    D = LMIRegion(L, M, name="disk")
    edge = _boundary(Disk(-3, 2), 1.0)
    for pts in (PTS, edge * (1 - 1e-9), edge * (1 + 1e-9)):
        np.testing.assert_array_equal(D.distance(pts) < 0, Disk(-3, 2).distance(pts) < 0)
    assert D.within_stability_region(False) is False and not D.includes(Disk(-3, 1))
    out, note = stabilizing_region(D, False)
    assert out == D & HalfPlane(0.0) and note


def _nudge(reg, z, eps, s):
    """Move boundary points ``z`` of a primitive region by ``eps`` (relative) outward (eps > 0)
    or inward (eps < 0)."""
    if isinstance(reg, Disk):
        return reg.center + (z - reg.center) * (1 + eps)
    if isinstance(reg, HalfPlane):
        return z + eps * s
    if isinstance(reg, VerticalStrip):
        near_lo = np.abs(z.real - reg.lo) < np.abs(z.real - reg.hi)
        return np.where(near_lo, z - eps * s, z + eps * s)
    return z.real + 1j * z.imag * (1 + eps)  # sector: away from / towards the real axis


@pytest.mark.parametrize("s", SCALES)
def test_membership_at_edges_and_scales(s):
    """distance < 0 exactly inside (strict) for every primitive, just inside/outside the edge."""
    for reg in (Disk(-2 * s, s), HalfPlane(0.5 * s), VerticalStrip(-3 * s, -s),
                ConicSector(0.7)):
        b = _boundary(reg, s)
        b = b[np.abs(b) > 1e-3 * s]  # away from the sector's apex
        assert np.all(reg.distance(_nudge(reg, b, -1e-9, s)) < 0), reg
        assert np.all(reg.distance(_nudge(reg, b, 1e-6 if isinstance(reg, ConicSector)
                                          else 1e-9, s)) > 0), reg


@pytest.mark.parametrize("dt", [None, 1e-13, 1.0, 1e13])
def test_decay_rate_of_matches_sampled_extremes(dt):
    """The rate a region proves is minus its largest real part (continuous) or
    −ln(largest modulus)/dt (discrete), per part, the best part winning; 0 when none."""
    rng = np.random.default_rng(31)
    s = 1.0
    for _ in range(60):
        if dt is None:
            reg = _random_primitive(rng, s, False)
            pts = _boundary(reg, s)
            sup = float(pts.real.max()) if not isinstance(reg, ConicSector) else 0.0
            want = max(0.0, -sup)
        else:
            reg = _random_primitive(rng, 1.0, True)
            rho = float(np.abs(_boundary(reg, 1.0)).max())
            want = max(0.0, -math.log(rho) / dt) if rho < 1 else 0.0
        got = decay_rate_of(reg, dt)
        assert got == pytest.approx(want, rel=1e-9, abs=1e-12 * (1.0 if dt is None else 1 / dt))
    both = Disk(-0.5, 0.3) & Disk(0.2, 0.5)  # |z| < 0.8 and |z| < 0.7: the best part
    assert decay_rate_of(both, 1.0) == pytest.approx(-math.log(0.7))
    assert decay_rate_of(HalfPlane(1.0) & VerticalStrip(-9.0, -2.0), None) == 2.0
