"""Exact rewrite of a PDC law  Σ_i h_i(z) K_i  in the monomial basis of the (normalised) premises.

The sector memberships are multilinear in the premises, so the blended gain is a multilinear
polynomial. With the normalised premises ``t_j = (z_j − c_j) / ρ_j`` (``c_j`` the centre and
``ρ_j`` the half-width of the sector ``[lo_j, hi_j]``, so ``t_j ∈ [−1, 1]`` inside the bounds) the
weights are ``w_j^0 = (1 − t_j)/2``, ``w_j^1 = (1 + t_j)/2`` and

    Σ_i h_i(z) K_i = Σ_S t_S C_S,    t_S = Π_{j∈S} t_j,    C_S = 2^-p Σ_i (Π_{j∈S} σ_ij) K_i,

with ``σ_ij = +1`` when vertex ``i`` takes the upper bound of premise ``j`` and ``−1`` otherwise
(a Walsh–Hadamard / inclusion–exclusion transform of the vertex gains). The identity is exact;
for bounds ``[−1, 1]`` the ``t_j`` *are* the premises, i.e. this is the plain monomial basis in
``z``. The normalised basis is used rather than raw powers of ``z`` because it is well
conditioned: ``|t_S| <= 1`` and ``|C_S| <= max_i |K_i|`` entrywise, whereas the raw-``z``
coefficients can cancel catastrophically when a sector is far from zero (e.g. ``[100, 101]``).

Any centre ``c_j`` may be used, with ``ρ_j = max(|hi_j − c_j|, |c_j − lo_j|)`` so that
``|t_j| <= 1`` still holds in the sector; the weights are then affine in ``t_j`` with other constants
([`transform_matrix`][tstoolbox.codegen.transform_matrix]). Generated C code uses the float32 value
nearest to the midpoint, so that ``z_j − c_j`` involves no rounded constant.

Subset ``S`` is indexed like the vertices: index ``s`` written in binary with premise 1 as the
most significant bit, bit 1 meaning ``j ∈ S`` (``s = 0`` is the constant term).

Coefficients that are exactly zero, or negligible against float32 rounding, are dropped by
[`MonomialGains.pruned`][tstoolbox.codegen.MonomialGains.pruned]; see there for the rigorous bound.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import as_finite_array, as_positive_scalar
from ..errors import InvalidInputError
from ..model.premise import Premise
from ..model.tsmodel import vertex_bits

__all__ = [
    "FLOAT32_UNIT_ROUNDOFF",
    "MonomialGains",
    "fast_law_error_bound",
    "hadamard_matrix",
    "monomial_gains",
    "reference_law_error_bound",
    "transform_matrix",
]

#: Unit roundoff of IEEE single precision, ``u = 2**-24`` (half the spacing of floats at 1).
FLOAT32_UNIT_ROUNDOFF: float = 2.0**-24


def hadamard_matrix(p: int) -> np.ndarray:
    """The (2**p, 2**p) transform ``C = H @ K`` for centred sectors (``c_j`` the midpoints).

    ``H[s, i] = 2**-p Π_{j∈S(s)} σ_ij``; its inverse is ``2**p H.T``.

    Examples
    --------
    >>> hadamard_matrix(1).tolist()
    [[0.5, 0.5], [-0.5, 0.5]]
    """
    bits = vertex_bits(p)  # (r, p): row i = vertex bits = subset membership of index i
    sigma = 2 * bits - 1  # (r, p): +1 upper bound, -1 lower bound
    signs = np.where(bits[:, None, :] == 1, sigma[None, :, :], 1)  # (s, i, p)
    return np.prod(signs, axis=-1) / float(2**p)


def transform_matrix(lo: Any, hi: Any, center: Any) -> np.ndarray:
    """The transform ``C = M @ K`` from vertex gains to the monomials of ``t = (z − c)/ρ``.

    With ``ρ_j = max(|hi_j − c_j|, |c_j − lo_j|)``, ``w_j^1 = a_j + b_j t_j`` where
    ``a_j = (c_j − lo_j)/(hi_j − lo_j)`` and ``b_j = ρ_j/(hi_j − lo_j)``, and ``w_j^0 = 1 − w_j^1``.
    Premise ``j`` contributes the 2×2 block ``[[1 − a_j, a_j], [−b_j, b_j]]`` (rows: degree 0/1
    in ``t_j``, columns: vertex bit 0/1), and ``M`` is their Kronecker product, premise 1 first
    (most significant), like the vertex order. For midpoint centres ``M = hadamard_matrix(p)``.

    Examples
    --------
    >>> import numpy as np
    >>> bool(np.allclose(transform_matrix([-1, 0], [1, 4], [0, 2]), hadamard_matrix(2)))
    True
    """
    lo, hi, c = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (lo, hi, center))
    rho = np.maximum(np.abs(hi - c), np.abs(c - lo))
    a = (c - lo) / (hi - lo)
    b = rho / (hi - lo)
    M = np.ones((1, 1))
    for j in range(lo.shape[0]):
        M = np.kron(M, np.array([[1.0 - a[j], a[j]], [-b[j], b[j]]]))
    return M


@dataclass(frozen=True, eq=False)
class MonomialGains:
    """A PDC gain ``K(z) = Σ_S t_S(z) C_S`` in the normalised monomial basis.

    Attributes
    ----------
    coefficients : array (2**p, m, n)
        ``C_S``; index ``s`` encodes the subset ``S`` like the vertex index (premise 1 = MSB).
        Entries removed by [`pruned`][tstoolbox.codegen.MonomialGains.pruned] are exactly ``0.0``.
    center, half_width : array (p,)
        ``c_j`` (the midpoint unless chosen otherwise) and ``ρ_j = max(|hi_j − c_j|, |c_j − lo_j|)``;
        ``t_j = (z_j − c_j)/ρ_j``.
    vertex_gains : array (2**p, m, n)
        The vertex gains ``K_i`` the coefficients were computed from (pruning is relative to
        them).
    premise_names : tuple of str
    dropped_bound : array (m, n)
        Upper bound on ``|K(z)_ij − Σ_S t_S C_S,ij|`` over the premise box caused by pruning
        (the sum of the absolute values of the dropped coefficients); zeros when nothing was
        dropped.
    drop_tol : float
        Relative tolerance [`pruned`][tstoolbox.codegen.MonomialGains.pruned] used (0 for exact
        zeros only).
    t_ends : array (p, 2), optional
        ``t_j`` at the lower and upper sector bounds (``(lo_j − c_j)/ρ_j``, ``(hi_j − c_j)/ρ_j``),
        read by [fast_law_error_bound][tstoolbox.codegen.fast_law_error_bound] (``[−1, 1]``
        when not given).

    Examples
    --------
    >>> import numpy as np
    >>> K = np.array([[[1.0, 2.0]], [[3.0, 2.0]]])  # r = 2 vertices, m = 1, n = 2
    >>> g = monomial_gains(K, [(0.0, 4.0)])
    >>> g.coefficients[:, 0, :].tolist()  # K(z) = [2 + t, 2], t = (z - 2) / 2
    [[2.0, 2.0], [1.0, 0.0]]
    >>> g.gain([1.0]).tolist()
    [[1.5, 2.0]]
    >>> g.pruned().n_terms
    3
    """

    coefficients: np.ndarray
    center: np.ndarray
    half_width: np.ndarray
    vertex_gains: np.ndarray
    premise_names: tuple[str, ...] = ()
    dropped_bound: np.ndarray | None = field(default=None, repr=False)
    drop_tol: float = 0.0
    t_ends: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        for name in ("coefficients", "center", "half_width", "vertex_gains", "dropped_bound",
                     "t_ends"):
            val = getattr(self, name)
            if val is None:
                continue
            arr = np.array(val, dtype=float, copy=True)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.dropped_bound is None:
            z = np.zeros(self.coefficients.shape[1:])
            z.setflags(write=False)
            object.__setattr__(self, "dropped_bound", z)

    # ------------------------------------------------------------------ sizes
    @property
    def n_premises(self) -> int:
        """Number of premises p."""
        return int(self.center.shape[0])

    @property
    def n_inputs(self) -> int:
        """Number of inputs m."""
        return int(self.coefficients.shape[1])

    @property
    def n_states(self) -> int:
        """Number of states n."""
        return int(self.coefficients.shape[2])

    @property
    def n_terms(self) -> int:
        """Number of non-zero coefficients (each costs one multiply-add per call)."""
        return int(np.count_nonzero(self.coefficients))

    @property
    def subsets(self) -> np.ndarray:
        """Membership table (2**p, p): row ``s`` has 1 where premise ``j`` is in ``S``."""
        return vertex_bits(self.n_premises)

    def __repr__(self) -> str:
        return (
            f"MonomialGains(p={self.n_premises}, m={self.n_inputs}, n={self.n_states}, "
            f"terms={self.n_terms}/{self.coefficients.size}, drop_tol={self.drop_tol:g}, "
            f"max_dropped={float(np.max(np.asarray(self.dropped_bound), initial=0.0)):.3g})"
        )

    # ------------------------------------------------------------ evaluation
    def normalised(self, z: Any) -> np.ndarray:
        """``t = (z − c)/ρ`` for premise values ``z`` of shape (p,) or (N, p)."""
        z = as_finite_array(z, "z")
        if z.ndim == 0 or z.shape[-1] != self.n_premises:
            raise InvalidInputError(
                f"z must have shape (p,) or (N, p) with p = {self.n_premises}; "
                f"received shape {z.shape}."
            )
        return (z - self.center) / self.half_width

    def monomials(self, z: Any) -> np.ndarray:
        """Monomial values ``t_S(z)``, shape (..., 2**p)."""
        t = self.normalised(z)
        sub = self.subsets  # (s, p)
        return np.prod(np.where(sub == 1, t[..., None, :], 1.0), axis=-1)

    def gain(self, z: Any) -> np.ndarray:
        """Blended gain ``K(z)``, shape (m, n) or (N, m, n)."""
        return np.tensordot(self.monomials(z), self.coefficients, axes=(-1, 0))

    def control(self, x: Any, z: Any) -> np.ndarray:
        """``u = K(z) x`` for ``x`` (n,) or (N, n) and ``z`` (p,) or (N, p)."""
        x = as_finite_array(x, "x")
        if x.ndim == 0 or x.shape[-1] != self.n_states:
            raise InvalidInputError(
                f"x must have shape (n,) or (N, n) with n = {self.n_states}; received {x.shape}."
            )
        return np.einsum("...ij,...j->...i", self.gain(z), x)

    # --------------------------------------------------------------- pruning
    def pruned(self, drop_tol: float = FLOAT32_UNIT_ROUNDOFF / 2) -> MonomialGains:
        """Drop exactly-zero and negligible coefficients.

        For every gain entry ``(i, j)`` the smallest coefficients ``C_S,ij`` are dropped while
        their absolute sum stays ``<= drop_tol * min_v |K_v,ij|`` (``K_v`` the vertex gains).
        Since ``|t_S| <= 1`` in the box and a convex combination is never smaller than its
        smallest term, the dropped part changes the blended gain by at most

            ``|ΔK(z)_ij| <= drop_tol * Σ_v h_v(z) |K_v,ij|``   for every ``z`` in the bounds.

        The default ``drop_tol = 2**-25`` is half the float32 unit roundoff: the change is below
        the error of merely *storing* the vertex gains in float32 (``2**-24 Σ_v h_v |K_v,ij|``),
        so no float32 implementation of the law could tell the difference. Entries where a
        vertex gain is exactly zero keep all their non-zero coefficients. ``drop_tol=0`` drops
        exact zeros only.

        Parameters
        ----------
        drop_tol : float
            Relative tolerance, >= 0.
        """
        tol = as_positive_scalar(drop_tol, "drop_tol", allow_zero=True)
        C = np.array(self.coefficients)
        Kv = self.vertex_gains
        budget = tol * np.min(np.abs(Kv), axis=0)  # (m, n)
        mag = np.abs(C)
        order = np.argsort(mag, axis=0, kind="stable")  # smallest first, per entry
        sorted_mag = np.take_along_axis(mag, order, axis=0)
        cum = np.cumsum(sorted_mag, axis=0)
        drop_sorted = (sorted_mag == 0.0) | (cum <= budget[None])
        drop = np.zeros_like(drop_sorted)
        np.put_along_axis(drop, order, drop_sorted, axis=0)
        dropped_bound = np.where(drop, mag, 0.0).sum(axis=0) + self.dropped_bound
        C[drop] = 0.0
        return MonomialGains(
            coefficients=C,
            center=self.center,
            half_width=self.half_width,
            vertex_gains=self.vertex_gains,
            premise_names=self.premise_names,
            dropped_bound=dropped_bound,
            drop_tol=tol,
            t_ends=self.t_ends,
        )


def monomial_gains(
    K: Any,
    bounds: Sequence[Premise] | Sequence[tuple[float, float]],
    *,
    center: Any = None,
) -> MonomialGains:
    """Rewrite vertex gains ``K`` (r, m, n) of a PDC law in the normalised monomial basis.

    Parameters
    ----------
    K : array (r, m, n)
        Vertex gains, ``u = Σ_i h_i(z) K_i x``; ``r = 2**p``.
    bounds : sequence of Premise or of (lo, hi)
        The ``p`` premise sectors, in the model's premise order.
    center : array (p,), optional
        Expansion point ``c_j`` of each premise (default: the midpoints). Any point works, the
        midpoint is the best conditioned; ``ρ_j = max(|hi_j − c_j|, |c_j − lo_j|)``.

    Returns
    -------
    MonomialGains
        Exact (no pruning); call [`MonomialGains.pruned`][tstoolbox.codegen.MonomialGains.pruned] to
        drop zeros.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox.codegen import monomial_gains
    >>> rng = np.random.default_rng(0)
    >>> K = rng.normal(size=(4, 2, 3))
    >>> g = monomial_gains(K, [(-1.0, 1.0), (0.5, 2.0)])
    >>> from tstoolbox import Premise, TSModel
    >>> prem = [Premise("a", (-1.0, 1.0)), Premise("b", (0.5, 2.0))]
    >>> h = TSModel(np.zeros((4, 3, 3)), np.zeros((4, 3, 2)), premises=prem).memberships([0.3, 1.1])
    >>> bool(np.allclose(g.gain([0.3, 1.1]), np.tensordot(h, K, axes=1), rtol=1e-13, atol=0))
    True
    """
    K = as_finite_array(K, "K", ndim=3)
    names: list[str] = []
    lo_hi: list[tuple[float, float]] = []
    for j, b in enumerate(bounds):
        if isinstance(b, Premise):
            names.append(b.name)
            lo_hi.append((b.lo, b.hi))
        else:
            pair: Any = b
            try:
                b_lo, b_hi = (float(v) for v in pair)
            except (TypeError, ValueError):
                raise InvalidInputError(
                    f"bounds[{j}] must be a Premise or a pair (lo, hi); received {b!r}."
                ) from None
            if not (np.isfinite(b_lo) and np.isfinite(b_hi) and b_lo < b_hi):
                raise InvalidInputError(
                    f"bounds[{j}] must be finite with lo < hi; received ({b_lo}, {b_hi})."
                )
            names.append(f"z{j + 1}")
            lo_hi.append((b_lo, b_hi))
    p = len(lo_hi)
    if K.shape[0] != 2**p:
        raise InvalidInputError(
            f"K must have shape (r, m, n) with r = 2**p = {2**p} for p = {p} premises; "
            f"received shape {K.shape}."
        )
    arr = np.array(lo_hi, dtype=float).reshape(p, 2)
    lo, hi = arr[:, 0], arr[:, 1]
    if center is None:
        c = 0.5 * (lo + hi)
    else:
        c = as_finite_array(center, "center", ndim=1)
        if c.shape != (p,):
            raise InvalidInputError(f"center must have shape ({p},); received {c.shape}.")
    half = np.maximum(np.abs(hi - c), np.abs(c - lo))
    C = np.tensordot(transform_matrix(lo, hi, c), K, axes=(1, 0))
    t_ends = np.stack([(lo - c) / half, (hi - c) / half], axis=1)
    return MonomialGains(C, c, half, K, tuple(names), t_ends=t_ends)


def _gamma(k: int) -> float:
    """``γ_k = k u / (1 − k u)`` (Higham, *Accuracy and Stability of Numerical Algorithms*,
    2nd ed., SIAM 2002, Lemma 3.1), ``u = 2**-24``."""
    ku = k * FLOAT32_UNIT_ROUNDOFF
    return ku / (1.0 - ku) if ku < 1 else float("inf")


def fast_law_error_bound(law: MonomialGains) -> float:
    """Worst-case float32 rounding error of the monomial law, relative to the gains applied.

    The C code computes ``u_k = Σ_S t_S (Σ_j C'_S,kj x_j)`` with ``t_S = Π_{j∈S} (z_j − c_j)``
    and float32 coefficients ``C'_S = C_S / ρ_S``. Each term passes through at most
    ``N = 2p + n + 2**p + 1`` roundings (coefficient storage, ``|S|`` subtractions and
    ``|S| − 1`` products of ``t_S``, two products, the sums over ``j`` and ``S``), so (Higham,
    Lemma 3.1 and §3.1) ``|Δu_k| <= γ_N Σ_S |t_S| Σ_j |C_S,kj| |x_j|``. Relative to the scale
    of the gains applied, ``Σ_i h_i(z) max_j |K_i,kj| · Σ_j |x_j|``, the error is at most

        ``E = γ_N max_z max_k [max_j Σ_S |t_S(z)| |C_S,kj|] / [Σ_i h_i(z) max_j |K_i,kj|]``.

    The numerator is convex and the denominator affine in each ``t_j`` separately, so the
    ratio is quasi-convex in each coordinate and its maximum over the premise box is at a
    vertex, where ``h`` is a unit vector: ``E`` is computed exactly over the ``2**p`` vertices
    (``inf`` when a row of some vertex gain is 0 while the law's coefficients are not, or when
    the monomials or folded coefficients leave the float range, `_fast_law_in_float_range`). At a
    vertex the fast law sums coefficients of the size of the *largest* vertex gain to produce
    this vertex's gain: ``E`` grows with their ratio (gains 10⁷ apart: ``E`` > 1).

    Examples
    --------
    >>> import numpy as np
    >>> K = np.array([[[1.0]], [[1.0]]])  # one gain: no cancellation
    >>> fast_law_error_bound(monomial_gains(K, [(0.0, 1.0)])) < 1e-6
    True
    >>> K = np.array([[[1.0]], [[1e7]]])
    >>> fast_law_error_bound(monomial_gains(K, [(0.0, 1.0)])) > 1
    True
    """
    p, n = law.n_premises, law.n_states
    C = np.abs(law.coefficients)  # (s, m, n)
    Kv = np.abs(law.vertex_gains)  # (r, m, n)
    bits = vertex_bits(p)  # (r, p) vertex bits; (s, p) subset membership
    # t_j at the vertices, from the sector ends the law was built with
    t_ends = np.asarray(law.t_ends) if getattr(law, "t_ends", None) is not None else np.stack(
        [-np.ones(p), np.ones(p)], axis=1)
    t_v = np.where(bits == 1, t_ends[None, :, 1], t_ends[None, :, 0])  # (r, p)
    mono = np.prod(np.where(bits[None, :, :] == 1, np.abs(t_v)[:, None, :], 1.0), axis=-1)
    num = np.einsum("vs,skj->vkj", mono, C).max(axis=-1)  # (r, m)
    den = Kv.max(axis=-1)  # (r, m)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(num == 0, 0.0, num / den)
    N = 2 * p + n + 2**p + 1
    if not _fast_law_in_float_range(law):
        return float("inf")
    return float(_gamma(N) * np.max(ratio, initial=0.0))


#: The monomials ``ρ_S = Π_{j∈S} ρ_j`` and folded coefficients ``C_S / ρ_S`` of the fast law
#: must lie in ``[FLT_MIN · 2⁴⁰, FLT_MAX · 2⁻⁴⁰]`` (about [1.3e-26, 3.1e26]) for the rounding
#: analysis to hold: no overflow, and an underflow of ``t_S`` costs below 2^(p−40) relative.
_FAST_RANGE: tuple[float, float] = (float(np.finfo(np.float32).tiny) * 2.0**40,
                                   float(np.finfo(np.float32).max) * 2.0**-40)


def _fast_law_in_float_range(law: MonomialGains) -> bool:
    """Whether the fast law's float32 quantities stay in `_FAST_RANGE`.

    The C code forms ``t_S = Π_{j∈S} (z_j − c_j)`` unnormalized (``|t_S| ≤ ρ_S``) and stores
    ``C_S / ρ_S``: with premises of magnitude 10³⁰ and two of them, ``ρ_S ~ 10⁶⁰`` overflows
    float32 (and 10⁻³⁰ underflows), so `fast_law_error_bound` is ``inf`` there and the header
    uses the vertex form.

    Examples
    --------
    >>> import numpy as np
    >>> K = np.array([[[1.0]], [[2.0]], [[3.0]], [[5.0]]])
    >>> _fast_law_in_float_range(monomial_gains(K, [(0.0, 1.0), (0.0, 1.0)]))
    True
    >>> _fast_law_in_float_range(monomial_gains(K, [(0.0, 1e30), (0.0, 1e30)]))
    False
    """
    lo, hi = _FAST_RANGE
    sub = np.asarray(law.subsets)
    rho = np.prod(np.where(sub == 1, np.asarray(law.half_width)[None, :], 1.0), axis=1)
    C = np.abs(np.asarray(law.coefficients))
    used = np.any(C.reshape(C.shape[0], -1) != 0, axis=1)
    if np.any(used & ((rho < lo) | (rho > hi))):
        return False
    folded = C / rho[:, None, None]
    nz = folded[folded != 0]
    return bool(nz.size == 0 or (nz.min() >= lo and nz.max() <= hi))


def reference_law_error_bound(p: int, n: int) -> float:
    """Worst-case float32 rounding error of the vertex-form (reference) law, same scale.

    The header computes both weights from their own bound, ``w_j^0 = (hi − z) · inv`` and
    ``w_j^1 = (z − lo) · inv`` (a subtraction, a product and the stored ``inv``: relative error
    ``γ_3`` each; ``1 − w_j^0`` would have an *absolute* error ``u``, which a tiny membership
    next to a vertex cannot afford when the other vertex's gain is much larger), the memberships
    as products of ``p`` weights, ``g = Σ_i h_i K_i`` (``2**p`` terms) and ``Σ_j g_j x_j``.
    Every term is a product with at most ``N = 4p + 2**p + n`` roundings, all relative
    (Higham, Lemma 3.1), so ``|Δu_k| <= γ_N Σ_j Σ_i h_i |K_i,kj| |x_j|``: ``E = γ_N`` on the
    scale of [fast_law_error_bound][tstoolbox.codegen.fast_law_error_bound], whatever the gains.

    Examples
    --------
    >>> reference_law_error_bound(1, 1) < 1e-6
    True
    """
    return _gamma(4 * p + 2**p + n)
