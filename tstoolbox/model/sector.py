"""Exact sector-nonlinearity TS models of multi-affine quasi-LPV models."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InvalidInputError, NotMultiAffineError
from .quasilpv import QuasiLPV
from .tsmodel import TSModel, vertex_bits

__all__ = ["sector_nonlinearity"]


def sector_nonlinearity(
    model: QuasiLPV, *, n_checks: int = 64, rtol: float = 1e-9, seed: int = 0
) -> TSModel:
    """Exact TS model of a quasi-LPV model by the sector-nonlinearity approach.

    With ``p`` premises the result has ``r = 2**p`` vertices; vertex ``i`` (0-based) is ``i`` in
    binary with premise 1 as the most significant bit and bit 0 meaning the lower bound, so for
    two premises h_1 = w_1^0 w_2^0, h_2 = w_1^0 w_2^1, h_3 = w_1^1 w_2^0, h_4 = w_1^1 w_2^1 with
    ``w_j^0 = (hi_j − z_j)/(hi_j − lo_j)`` and ``w_j^1 = 1 − w_j^0``. Vertex matrices are
    ``A_i = A(z^(i))`` at the box corners ``z^(i)``.

    The representation ``A(z) = Σ h_i(z) A_i`` is exact if and only if ``A`` (and ``B``, ``C``)
    are affine in each premise separately (multi-affine). This is checked: along each premise
    axis at ``n_checks`` seeded random base points, and for the full reconstruction at random
    points. A violation raises [`NotMultiAffineError`][tstoolbox.NotMultiAffineError] naming the
    premise and the matrix entry, so that the term can be introduced as another premise.

    Parameters
    ----------
    model : QuasiLPV
    n_checks : int
        Number of random points for the exactness checks (seeded, deterministic).
    rtol : float
        Tolerance relative to the largest matrix entry.
    seed : int
        Seed of the check points.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import Premise, QuasiLPV, sector_nonlinearity
    >>> z1, z2 = Premise("a", (0, 2)), Premise("b", (-1, 1))
    >>> lpv = QuasiLPV(lambda z: [[z[0], z[0] * z[1]], [0, -1]], [[0], [1]], [z1, z2])
    >>> ts = sector_nonlinearity(lpv)
    >>> ts.A[1]  # vertex 2: a at its lower bound, b at its upper bound
    array([[ 0.,  0.],
           [ 0., -1.]])
    >>> Az, _ = ts.blend([0.5, 0.3])
    >>> bool(np.allclose(Az, lpv.evaluate([0.5, 0.3])[0]))
    True
    """
    if not isinstance(model, QuasiLPV):
        raise InvalidInputError(
            f"model must be a tstoolbox.QuasiLPV; received {type(model).__name__}. "
            "If you already have vertex matrices, use TSModel.from_vertices."
        )
    p = model.n_premises
    lo, hi = model.lower, model.upper
    bits = vertex_bits(p)
    corners = np.where(bits == 1, hi, lo)
    which = ["A", "B"] + (["C"] if model.C is not None else [])
    verts = {k: np.stack([model._call(k, c) for c in corners]) for k in which}
    for k in which:
        shapes = {v.shape for v in verts[k]}
        if len(shapes) != 1:
            raise InvalidInputError(
                f"{k}(z) returns different shapes at the box corners: {shapes}."
            )

    rng = np.random.default_rng(seed)
    ts = TSModel(
        verts["A"],
        verts["B"],
        verts.get("C"),
        premises=tuple(model.premises),
        state_names=None if model.state_names is None else tuple(model.state_names),
        input_names=None if model.input_names is None else tuple(model.input_names),
    )
    # 1) affinity along each premise axis: f(t) must equal the chord through lo and hi.
    base = rng.uniform(lo, hi, size=(n_checks, p))
    ts_samples = rng.uniform(0.0, 1.0, size=n_checks)
    for k in which:
        if verts[k].size == 0:  # B of a model without inputs
            continue
        scale = max(1.0, float(np.abs(verts[k]).max()))
        for j in range(p):
            worst: tuple[float, Any, Any] = (0.0, None, None)
            for b, t in zip(base, ts_samples, strict=True):
                zl, zh, zt = b.copy(), b.copy(), b.copy()
                zl[j], zh[j] = lo[j], hi[j]
                zt[j] = lo[j] + t * (hi[j] - lo[j])
                fl, fh, ft = model._call(k, zl), model._call(k, zh), model._call(k, zt)
                dev = np.abs(ft - ((1 - t) * fl + t * fh))
                if dev.max() > worst[0]:
                    worst = (float(dev.max()), np.unravel_index(np.argmax(dev), dev.shape), zt)
            if worst[0] > rtol * scale:
                (i1, i2), zt = worst[1], worst[2]
                raise NotMultiAffineError(
                    f"{k}(z) is not affine in premise {model.premises[j].name!r} (premise {j}): "
                    f"entry {k}[{i1}, {i2}] deviates by {worst[0]:.3g} from the chord at z = "
                    f"{np.round(zt, 6).tolist()}. An exact sector TS model needs every entry affine in "
                    "each premise separately; introduce the nonlinear term (e.g. a product or power of "
                    "this premise) as a new Premise. See docs/modelling.md."
                )
    # 2) the full reconstruction at random interior points.
    pts = rng.uniform(lo, hi, size=(n_checks, p))
    h = ts.memberships(pts)
    for k in which:
        if verts[k].size == 0:  # B of a model without inputs
            continue
        scale = max(1.0, float(np.abs(verts[k]).max()))
        rec = np.tensordot(h, verts[k], axes=(1, 0))
        true = np.stack([model._call(k, z) for z in pts])
        err = np.abs(rec - true)
        if err.max() > rtol * scale:
            i = np.unravel_index(np.argmax(err), err.shape)
            raise NotMultiAffineError(
                f"{k}(z) is not multi-affine: the TS reconstruction of entry {k}[{i[1]}, {i[2]}] is off "
                f"by {err.max():.3g} at z = {pts[i[0]].round(6).tolist()}. Introduce the nonlinear "
                "term as a new Premise (see docs/modelling.md)."
            )
    return ts
