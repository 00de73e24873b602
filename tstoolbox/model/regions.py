"""LMI regions of the complex plane (D-stability, Chilali & Gahinet 1996).

A region is ``D = {s ∈ C : f_D(s) = L + M s + Mᵀ s̄ ≺ 0}`` with a real symmetric ``L`` and a real
``M`` (its *characteristic matrices*). Chilali & Gahinet (IEEE TAC 41(3), 1996, Thm. 2.2): all
eigenvalues of ``A`` lie in ``D`` iff there is ``X ≻ 0`` with

    M_D(A, X) = L ⊗ X + M ⊗ (A X) + Mᵀ ⊗ (A X)ᵀ ≺ 0.

The LMI is affine in ``A`` for fixed ``X``, so one ``X`` that works at every vertex of a polytope
works on its convex hull (quadratic D-stability). It is built once, generically, from ``(L, M)``
(see [`tstoolbox.lmi.blocks.conditions.region_lmi`][tstoolbox.lmi.blocks.conditions.region_lmi]); an intersection
``D1 & D2`` has the block-diagonal matrices ``(diag(L1, L2), diag(M1, M2))`` and is handled part by
part.

| region | set | (L, M) |
| --- | --- | --- |
| ``Disk(c, ρ)`` | ``|s − c| < ρ`` | ``[[−ρ, −c], [−c, −ρ]]``, ``[[0, 1], [0, 0]]`` |
| ``HalfPlane(α)`` | ``Re s < −α`` | ``[[2α]]``, ``[[1]]`` |
| ``ConicSector(θ)`` | ``|Im s| < tan θ · (−Re s)`` | ``[[0, 0], [0, 0]]``, ``[[sin θ, cos θ], [−cos θ, sin θ]]`` |
| ``VerticalStrip(a, b)`` | ``a < Re s < b`` | ``[[2a, 0], [0, −2b]]``, ``[[−1, 0], [0, 1]]`` |

Disks serve discrete time (the unit disk, a disk of radius ``1 + Δr``, or a smaller one);
half-planes, sectors and strips serve continuous time.

Examples
--------
>>> import numpy as np
>>> from tstoolbox import Disk, HalfPlane
>>> D = Disk(0.0, 0.9) & HalfPlane(-0.5)       # |z| < 0.9 and Re z < 0.5
>>> D.contains(np.array([0.3 + 0.2j, 0.3 - 0.2j]))
True
>>> D.contains(np.array([0.6]))
False
>>> Disk(0.0, 0.9).characteristic_matrices()[0]
array([[-0.9, -0. ],
       [-0. , -0.9]])
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from .._validation import as_finite_scalar, as_positive_scalar
from ..errors import InvalidInputError

__all__ = [
    "ConicSector", "Disk", "HalfPlane", "Intersection", "LMIRegion", "Region", "VerticalStrip",
    "as_region", "decay_rate_of", "decay_region", "default_region", "stability_note",
    "stabilizing_region"]


class Region(ABC):
    """Abstract LMI region ``{s : L + M s + Mᵀ s̄ ≺ 0}``; combine regions with ``&``.

    Subclasses give [`characteristic_matrices`][tstoolbox.Region.characteristic_matrices] and the
    factor ``_eig_per_distance`` relating the largest eigenvalue of ``f_D(s)`` to the signed
    Euclidean distance of ``s`` to the boundary (so that [`distance`][tstoolbox.Region.distance] and
    [`contains`][tstoolbox.Region.contains] are computed generically from ``(L, M)``).
    """

    _eig_per_distance: float = 1.0

    @abstractmethod
    def characteristic_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(L, M)`` with ``L`` symmetric, both real and of the same square size."""

    @property
    def parts(self) -> tuple[Region, ...]:
        """The primitive regions whose intersection this is (``(self,)`` for a primitive one)."""
        return (self,)

    def __and__(self, other: Region) -> Region:
        """Intersection, simplified: a part containing another part is redundant and dropped
        (see `Intersection.__init__`); when one part remains, that part is returned.

        Examples
        --------
        >>> HalfPlane(0.0) & HalfPlane(0.5)
        HalfPlane(alpha=0.5)
        """
        if not isinstance(other, Region):
            return NotImplemented
        inter = Intersection(*self.parts, *other.parts)
        return inter.parts[0] if len(inter.parts) == 1 else inter

    def includes(self, other: Region) -> bool:
        """Whether this primitive region provably contains the primitive region ``other``.

        Decided in closed form for nested regions: disks (``|c₁ − c₂| + r₂ ≤ r₁``), half-planes
        (``α₂ ≥ α₁``), sectors (``θ₂ ≤ θ₁``), strips (``[lo₂, hi₂] ⊆ [lo₁, hi₁]``) and a disk in
        a half-plane or strip. ``False`` means "not shown", not "not contained".

        Examples
        --------
        >>> Disk(0, 1).includes(Disk(0.2, 0.5)), HalfPlane(0.5).includes(HalfPlane(0.0))
        (True, False)
        """
        return False

    def characteristic_function(self, s: Any) -> np.ndarray:
        """``f_D(s) = L + M s + Mᵀ s̄`` for an array of points: shape (..., k, k), Hermitian."""
        L, M = self.characteristic_matrices()
        s = np.asarray(s, dtype=complex)[..., None, None]
        return L + M * s + M.T * np.conj(s)

    def distance(self, s: Any) -> np.ndarray:
        """Signed distance-like margin of each point: negative inside, positive outside.

        For disks, half-planes and strips it is the exact signed Euclidean distance to the
        boundary; for a sector it is the signed distance to the nearer edge line. For an
        intersection it is the largest over the parts.
        """
        vals = [
            np.linalg.eigvalsh(p.characteristic_function(s))[..., -1] / p._eig_per_distance
            for p in self.parts
        ]
        return np.max(np.stack(vals), axis=0)

    def contains(self, eigs: Any, tol: float = 0.0) -> bool:
        """True when every point of ``eigs`` has [`distance`][tstoolbox.Region.distance] ``< tol``.

        ``tol = 0`` asks for strict membership; ``tol > 0`` accepts points up to ``tol`` outside
        (e.g. rounding), ``tol < 0`` demands a margin ``|tol|`` inside.
        """
        eigs = np.asarray(eigs)
        if eigs.size == 0:
            return True
        if not np.all(np.isfinite(eigs)):
            raise InvalidInputError("eigs must be finite numbers; received NaN or inf.")
        return bool(np.all(self.distance(eigs.ravel()) < float(tol)))

    def within_stability_region(self, discrete: bool) -> bool:
        """Whether this region is provably inside the open unit disk / open left half-plane."""
        return any(p._within_stability(discrete) for p in self.parts)

    def _within_stability(self, discrete: bool) -> bool:
        return False

    def _key(self) -> tuple:
        L, M = self.characteristic_matrices()
        return (type(self).__name__, L.tobytes(), M.tobytes())

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Region) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())


class Disk(Region):
    """Open disk ``|s − center| < radius`` (real center); discrete-time pole placement.

    ``Disk()`` is the unit disk (discrete-time stability); ``Disk(0, 1 + Δr)`` the slightly
    larger disk used by [`tstoolbox.lqr_then_verify`][tstoolbox.lqr_then_verify].

    LMI (``X ≻ 0``): ``[[−ρ X, A X − c X], [(A X − c X)ᵀ, −ρ X]] ≺ 0``  ⇔
    ``(A − cI) X (A − cI)ᵀ ≺ ρ² X``.

    Examples
    --------
    >>> Disk(0.5, 0.25).contains([0.6 + 0.1j])
    True
    """

    _eig_per_distance = 1.0

    def __init__(self, center: float = 0.0, radius: float = 1.0) -> None:
        if isinstance(center, complex) and center.imag != 0:
            raise InvalidInputError(
                f"center must be real (LMI regions are symmetric about the real axis); "
                f"received {center!r}."
            )
        self.center = as_finite_scalar(center, "center")
        self.radius = as_positive_scalar(radius, "radius")

    def characteristic_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        c, r = self.center, self.radius
        return np.array([[-r, -c], [-c, -r]]), np.array([[0.0, 1.0], [0.0, 0.0]])

    def _within_stability(self, discrete: bool) -> bool:
        if discrete:
            return abs(self.center) + self.radius <= 1.0
        return self.center + self.radius <= 0.0

    def includes(self, other: Region) -> bool:
        return isinstance(other, Disk) and (
            abs(other.center - self.center) + other.radius <= self.radius)

    def __repr__(self) -> str:
        return f"Disk(center={self.center:g}, radius={self.radius:g})"


class HalfPlane(Region):
    """Open half-plane ``Re s < −alpha`` (``alpha > 0``: decay rate α in continuous time).

    LMI: ``A X + X Aᵀ + 2 α X ≺ 0``.

    Examples
    --------
    >>> HalfPlane(1.0).contains([-1.5, -2.0 + 3j])
    True
    """

    _eig_per_distance = 2.0

    def __init__(self, alpha: float = 0.0) -> None:
        self.alpha = as_finite_scalar(alpha, "alpha")

    def characteristic_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([[2.0 * self.alpha]]), np.array([[1.0]])

    def _within_stability(self, discrete: bool) -> bool:
        return (not discrete) and self.alpha >= 0.0

    def includes(self, other: Region) -> bool:
        if isinstance(other, HalfPlane):
            return other.alpha >= self.alpha
        if isinstance(other, VerticalStrip):
            return other.hi <= -self.alpha
        if isinstance(other, Disk):
            return other.center + other.radius <= -self.alpha
        return False

    def __repr__(self) -> str:
        return f"HalfPlane(alpha={self.alpha:g})"


class ConicSector(Region):
    """Open sector ``|Im s| < tan(theta) · (−Re s)`` around the negative real axis.

    ``theta`` in radians, ``0 < theta < π/2``; poles inside have damping ratio ``> cos(theta)``.

    LMI: ``[[sin θ (A X + X Aᵀ), cos θ (A X − X Aᵀ)], [cos θ (X Aᵀ − A X), sin θ (A X + X Aᵀ)]] ≺ 0``.

    Examples
    --------
    >>> import math
    >>> ConicSector(math.pi / 4).contains([-1 + 0.5j, -1 - 0.5j])
    True
    """

    _eig_per_distance = 2.0

    def __init__(self, theta: float) -> None:
        theta = as_finite_scalar(theta, "theta")
        if not 0.0 < theta < math.pi / 2:
            raise InvalidInputError(
                f"theta must be an angle in radians with 0 < theta < pi/2; received {theta!r}."
            )
        self.theta = theta

    def characteristic_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        s, c = math.sin(self.theta), math.cos(self.theta)
        return np.zeros((2, 2)), np.array([[s, c], [-c, s]])

    def _within_stability(self, discrete: bool) -> bool:
        return not discrete

    def includes(self, other: Region) -> bool:
        return isinstance(other, ConicSector) and other.theta <= self.theta

    def __repr__(self) -> str:
        return f"ConicSector(theta={self.theta:g})"


class VerticalStrip(Region):
    """Open vertical strip ``lo < Re s < hi``.

    LMI: ``diag(2 lo X − A X − X Aᵀ, A X + X Aᵀ − 2 hi X) ≺ 0``.

    Examples
    --------
    >>> VerticalStrip(-3.0, -1.0).contains([-2.0 + 10j])
    True
    """

    _eig_per_distance = 2.0

    def __init__(self, lo: float, hi: float) -> None:
        lo, hi = as_finite_scalar(lo, "lo"), as_finite_scalar(hi, "hi")
        if not lo < hi:
            raise InvalidInputError(f"VerticalStrip needs lo < hi; received lo={lo}, hi={hi}.")
        self.lo, self.hi = lo, hi

    def characteristic_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        return np.diag([2.0 * self.lo, -2.0 * self.hi]), np.diag([-1.0, 1.0])

    def _within_stability(self, discrete: bool) -> bool:
        return (not discrete) and self.hi <= 0.0

    def includes(self, other: Region) -> bool:
        if isinstance(other, VerticalStrip):
            return self.lo <= other.lo and other.hi <= self.hi
        if isinstance(other, Disk):
            return self.lo <= other.center - other.radius and other.center + other.radius <= self.hi
        return False

    def __repr__(self) -> str:
        return f"VerticalStrip(lo={self.lo:g}, hi={self.hi:g})"


class Intersection(Region):
    """Intersection of regions (``D1 & D2``): ``L = diag(L1, L2)``, ``M = diag(M1, M2)``.

    Duplicate parts and parts that include another part
    ([`Region.includes`][tstoolbox.Region.includes], e.g. the weaker of two nested half-planes) are
    dropped, so no redundant LMI is built.

    Examples
    --------
    >>> (HalfPlane(1.0) & VerticalStrip(-5.0, 0.0)).contains([-2.0])
    True
    """

    def __init__(self, *regions: Region) -> None:
        flat: list[Region] = []
        for k, reg in enumerate(regions):
            if not isinstance(reg, Region):
                raise InvalidInputError(
                    f"Intersection arguments must be tstoolbox Regions; argument {k} is "
                    f"{type(reg).__name__}."
                )
            for p in reg.parts:
                if p not in flat:
                    flat.append(p)
        if not flat:
            raise InvalidInputError("Intersection needs at least one region.")
        # a part that includes another one is redundant (its LMIs are implied): drop it
        keep: list[Region] = []
        for p in flat:
            if any(p.includes(q) for q in keep):
                continue
            keep = [q for q in keep if not q.includes(p)] + [p]
        self._parts = tuple(keep)

    @property
    def parts(self) -> tuple[Region, ...]:
        return self._parts

    def _key(self) -> tuple:
        return ("Intersection", *sorted(p._key() for p in self._parts))

    def characteristic_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        from scipy.linalg import block_diag

        mats = [p.characteristic_matrices() for p in self._parts]
        return block_diag(*[m[0] for m in mats]), block_diag(*[m[1] for m in mats])

    def __repr__(self) -> str:
        return " & ".join(repr(p) for p in self._parts)


class LMIRegion(Region):
    """A general Chilali–Gahinet LMI region ``{s : L + M s + Mᵀ s̄ ≺ 0}`` from its matrices.

    Any convex region symmetric about the real axis that an LMI describes: ellipses, parabolas,
    their intersections (Chilali & Gahinet, IEEE TAC 41(3), 1996). ``L`` must be real symmetric,
    ``M`` real and of the same size. Whether it lies in the stability region is not decided in
    closed form (so designs that need invariance add the stability LMIs), and
    [distance][tstoolbox.Region.distance] is the largest eigenvalue of ``f_D(s)`` — its sign is
    exact, its size is not a Euclidean distance.

    Parameters
    ----------
    L, M : array (k, k)
    name : str, optional
        Shown in ``repr``.

    Examples
    --------
    The disk of radius 2 about −3, given by its matrices (the same LMIs as ``Disk(-3, 2)``):

    >>> import numpy as np
    >>> from tstoolbox import LMIRegion, Disk
    >>> D = LMIRegion([[-2.0, 3.0], [3.0, -2.0]], [[0.0, 1.0], [0.0, 0.0]], name="disk")
    >>> D.contains([-3.0, -1.5 + 1.0j]), D.contains([0.0])
    (True, False)
    >>> [np.allclose(a, b) for a, b in zip(D.characteristic_matrices(),
    ...                                    Disk(-3, 2).characteristic_matrices())]
    [True, True]
    """

    def __init__(self, L: Any, M: Any, name: str = "") -> None:
        L = np.asarray(L)
        M = np.asarray(M)
        for nm, a in (("L", L), ("M", M)):
            if np.iscomplexobj(a):
                raise InvalidInputError(f"{nm} must be real; received a complex array.")
            if a.ndim != 2 or a.shape[0] != a.shape[1] or a.size == 0:
                raise InvalidInputError(
                    f"{nm} must be a square (k, k) array; received shape {a.shape}.")
            if not np.all(np.isfinite(a.astype(float))):
                raise InvalidInputError(f"{nm} must contain only finite numbers.")
        L = L.astype(float)
        M = M.astype(float)
        if L.shape != M.shape:
            raise InvalidInputError(
                f"L and M must have the same shape; received {L.shape} and {M.shape}.")
        if not np.allclose(L, L.T, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(L).max()))):
            raise InvalidInputError("L must be symmetric; received an asymmetric matrix.")
        self._L = 0.5 * (L + L.T)
        self._M = M
        self.name = str(name)
        for a in (self._L, self._M):
            a.setflags(write=False)

    def characteristic_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        return self._L, self._M

    def __repr__(self) -> str:
        k = self._L.shape[0]
        return f"LMIRegion({self.name!r}, k={k})" if self.name else f"LMIRegion(k={k})"


def default_region(discrete: bool) -> Region:
    """The stability region of the time domain: unit disk (discrete) or ``Re s < 0``."""
    return Disk(0.0, 1.0) if discrete else HalfPlane(0.0)


def as_region(region: Any, discrete: bool, *, closed_loop: bool = False) -> Region:
    """Validate a ``region`` argument for a model of the given time domain (``None`` → its
    stability region).

    Refused, because they cannot be what is meant: a ``HalfPlane``, ``ConicSector`` or
    ``VerticalStrip`` on a discrete model (they describe the s-plane; discrete poles are
    ``z = e^{s dt}``), and — for a closed loop (``closed_loop=True``: synthesis, verification of
    gains), whose point is stability — a region with a ``Disk`` part that reaches into
    ``Re s ≥ 0`` on a continuous model (the unit disk is the *discrete* stability region).
    Plain D-stability analysis (`quadratic_stability`) may ask about any disk.

    Examples
    --------
    >>> as_region(None, discrete=True)
    Disk(center=0, radius=1)
    >>> as_region(HalfPlane(0.5), discrete=True)
    Traceback (most recent call last):
    ...
    tstoolbox.errors.InvalidInputError: region HalfPlane(alpha=0.5) is a continuous-time (s-plane) region, but the model is discrete (dt set; its poles are z = exp(s dt)). Use Disk(c, rho) regions; for a decay rate alpha use decay_rate=alpha (|z| < exp(-alpha dt)).
    """
    if region is None:
        return default_region(discrete)
    if not isinstance(region, Region):
        raise InvalidInputError(
            f"region must be a tstoolbox.Region (Disk, HalfPlane, ConicSector, VerticalStrip or "
            f"an intersection with &) or None; received {type(region).__name__}."
        )
    if discrete:
        for p in region.parts:
            if isinstance(p, HalfPlane | ConicSector | VerticalStrip):
                raise InvalidInputError(
                    f"region {p!r} is a continuous-time (s-plane) region, but the model is "
                    "discrete (dt set; its poles are z = exp(s dt)). Use Disk(c, rho) regions; "
                    "for a decay rate alpha use decay_rate=alpha (|z| < exp(-alpha dt))."
                )
    elif closed_loop and any(isinstance(p, Disk) for p in region.parts) and not (
            region.within_stability_region(False)):
        raise InvalidInputError(
            f"region {region!r} on a continuous model reaches into Re s >= 0, so it certifies no "
            "stability: a disk centred at 0 is the discrete-time stability region. For a "
            "continuous model use HalfPlane(alpha) (or decay_rate=alpha), keep the disk in the "
            "left half-plane (Disk(c, rho) with c + rho <= 0), or intersect it: "
            "Disk(c, rho) & HalfPlane(0). If the model is meant to be discrete, build it with "
            "dt=<sample time>."
        )
    return region


def stability_note(region: Region, discrete: bool) -> str:
    """The one rule for what a certificate on ``region`` says about stability: ``""`` when
    ``region`` is provably inside the stability region of the time domain (``discrete`` is the
    model's, ``model.dt is not None``), else the sentence every analysis states.

    Inside (``Region.within_stability_region``): a common ``X`` with the region LMI makes
    ``V = xᵀ X⁻¹ x`` a common Lyapunov function — e.g. ``Disk(c, ρ)`` with ``c + ρ ≤ 0`` gives
    ``A X + X Aᵀ ≺ 2(c + ρ) X`` (continuous), with ``|c| + ρ ≤ 1`` gives
    ``‖X^{-1/2} A X^{1/2}‖ < |c| + ρ`` (discrete), for every convex combination ``A`` of the
    vertices. Outside, the certificate places the eigenvalues of every *frozen* combination in
    ``region`` and proves no stability.

    Examples
    --------
    >>> stability_note(HalfPlane(0.5), discrete=False)
    ''
    >>> stability_note(Disk(-0.3, 0.5), discrete=False)[:60]
    'The region Disk(center=-0.3, radius=0.5) is not inside the s'
    """
    if region.within_stability_region(discrete):
        return ""
    stab = default_region(discrete)
    kind = "discrete" if discrete else "continuous"
    return (
        f"The region {region!r} is not inside the stability region {stab!r} of this {kind}-time "
        "model: the certificate places the eigenvalues of every frozen membership in it, but "
        "proves no stability (V = xᵀPx is not shown to decrease, so it is no Lyapunov function "
        "and no domain of attraction follows)."
    )


def stabilizing_region(region: Region, discrete: bool) -> tuple[Region, str]:
    """For every design whose claim is convergence (PDC, observer, output feedback, domain,
    non-quadratic and fuzzy-Lyapunov synthesis): ``region`` intersected with the stability
    region of the model's time domain when it is not provably inside it
    (``tstoolbox.model.regions.stability_note`` is the test).

    Returns the region to design for and a note for the result ("" when nothing changed): a
    controller (observer) whose poles may leave the stability region is never what a synthesis
    is for.

    Examples
    --------
    >>> stabilizing_region(Disk(0.0, 1.2), discrete=True)[0]
    Disk(center=0, radius=1)
    >>> stabilizing_region(VerticalStrip(-3.0, 1.0), discrete=False)[0]
    VerticalStrip(lo=-3, hi=1) & HalfPlane(alpha=0)
    """
    if region.within_stability_region(discrete):
        return region, ""
    stab = default_region(discrete)
    out = region & stab
    return out, (
        f"The requested region {region!r} is not inside the stability region {stab!r}; the "
        f"design is for their intersection {out!r}."
    )


def decay_rate_of(region: Region, dt: float | None) -> float:
    """The decay rate ``α`` a common quadratic Lyapunov certificate on ``region`` proves:
    ``V(t) ≤ e^{−2αt} V(0)``, so ``‖x(t)‖ ≤ √κ(P) e^{−αt} ‖x(0)‖`` (discrete: ``t = k dt``,
    ``ρ^k`` with ``ρ = e^{−α dt}``). The inverse of ``tstoolbox.model.regions.decay_region``;
    the largest over the parts, 0 when none proves a rate (a sector, a region outside the
    stability region, an ``LMIRegion``).

    Per part (derived from the region LMI at ``X``, ``Ã = X^{-1/2} A X^{1/2}``): continuous
    ``HalfPlane(α)`` → ``α``; ``VerticalStrip(lo, hi)`` → ``−hi``; ``Disk(c, ρ)`` →
    ``−(c + ρ)`` (``‖Ã − cI‖ < ρ`` gives ``Ã + Ãᵀ ≺ 2(c + ρ) I``); discrete ``Disk(c, ρ)`` →
    ``−ln(|c| + ρ) / dt`` (``‖Ã‖ < |c| + ρ``).

    Examples
    --------
    >>> decay_rate_of(HalfPlane(0.5) & ConicSector(0.7), None)
    0.5
    >>> round(decay_rate_of(decay_region(2.0, 0.1), 0.1), 12)
    2.0
    >>> decay_rate_of(VerticalStrip(0.5, 2.0), None)
    0.0
    """
    best = 0.0
    for p in region.parts:
        if dt is None:
            if isinstance(p, HalfPlane):
                a = p.alpha
            elif isinstance(p, VerticalStrip):
                a = -p.hi
            elif isinstance(p, Disk):
                a = -(p.center + p.radius)
            else:
                continue
        else:
            if not isinstance(p, Disk):
                continue
            rho = abs(p.center) + p.radius
            if not rho < 1.0:
                continue
            a = -math.log(rho) / float(dt)
        best = max(best, float(a))
    return best


def decay_region(alpha: float, dt: float | None) -> Region:
    """The region of decay rate ``alpha``: ``Re s < −α`` (continuous) or ``|z| < e^{−α dt}``.

    The one decay-rate rule of the toolbox (every ``decay_rate=`` argument goes through it):
    ``alpha = 0`` is the stability region itself; a discrete demand below the pole radius
    ``1e-12`` (``α dt > 27.6``, deadbeat) is refused.

    Examples
    --------
    >>> decay_region(0.5, None)
    HalfPlane(alpha=0.5)
    >>> decay_region(1e6, 0.1)
    Traceback (most recent call last):
    ...
    tstoolbox.errors.InvalidInputError: decay_rate = 1e+06 with dt = 0.1 asks for every pole inside |z| < exp(-decay_rate * dt) = exp(-100000), which is below 1e-12 (the smallest pole radius that can be checked in double precision): that is a deadbeat demand. Use decay_rate <= 276.3 (below 27.63 / dt) or give the pole radius directly with region=Disk(0, rho).
    """
    alpha = as_positive_scalar(alpha, "decay_rate", allow_zero=True)
    if dt is None:
        return HalfPlane(alpha)
    rho_min = 1e-12
    if alpha * dt > -math.log(rho_min):
        lim = -math.log(rho_min)
        # the advised bound as printed (4 digits), rounded down: followed, it is accepted
        step = 10.0 ** (math.floor(math.log10(lim / dt)) - 3)
        advised = math.floor(lim / dt / step) * step
        raise InvalidInputError(
            f"decay_rate = {alpha:g} with dt = {dt:g} asks for every pole inside "
            f"|z| < exp(-decay_rate * dt) = exp(-{alpha * dt:g}), which is below {rho_min:g} (the "
            "smallest pole radius that can be checked in double precision): that is a deadbeat "
            f"demand. Use decay_rate <= {advised:.4g} (below {lim:.4g} / dt) or give the pole radius "
            "directly with region=Disk(0, rho)."
        )
    return Disk(0.0, math.exp(-alpha * dt))
