"""C99 header of a non-PDC law ``u = F(h) G(h)⁻¹ x`` (from [nonquadratic_synthesis][tstoolbox.nonquadratic_synthesis]).

Reached through [export_c_header][tstoolbox.export_c_header] when its second argument is a
[NonQuadraticDesign][tstoolbox.NonQuadraticDesign]. The generated ``<prefix>_control(x, z, u)``

1. computes the sector memberships ``h_i(z)`` (same convention as the PDC header),
2. blends ``G(h) = Σ h_i G_i`` into a local ``NX × NX`` array,
3. solves ``G(h) v = x`` by Gaussian elimination with partial pivoting (fixed size, in place on
   the local arrays: no dynamic memory, no mutable global state, no libm in the law),
4. returns ``u = Σ_i h_i (F_i v)``.

``G(h) + G(h)ᵀ ≻ P(h) ≻ 0`` for memberships in the simplex (a consequence of the certified LMIs),
so ``G(h)`` is nonsingular there and no pivot can vanish in exact arithmetic; the function still
checks each pivot and returns ``-1`` with ``u = 0`` if one is zero (or NaN), ``0`` otherwise.
``<prefix>_control_reference`` forms the gain ``K(h) = F(h) G(h)⁻¹`` explicitly (solving
``G(h)ᵀ K(h)ᵀ = F(h)ᵀ``) and then ``u = K(h) x``: a different order of operations, for checks.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..model.tsmodel import TSModel
from ._ctext import check_prefix, float_array, membership_functions
from ._prologue import FLOAT32_MAX, header_prologue
from .premises_c import premise_functions

__all__ = ["nonpdc_operation_count", "render_nonpdc_header"]


def _check(model: Any, design: Any) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(model, TSModel):
        raise InvalidInputError(
            f"model must be a tstoolbox.TSModel; received {type(model).__name__}."
        )
    if not model.premises:
        raise InvalidInputError(
            "model has no premises, so the memberships h_i(z) cannot be generated; build it with "
            "sector_nonlinearity() or pass premises=[Premise(...), ...] to TSModel.from_vertices()."
        )
    model.require_sector("C code generation")
    if design.F is None or design.G is None:
        raise InvalidInputError(
            f"the design is {design.status!r}: there is no law to export (see "
            "design.certificate.message)."
        )
    F, G = np.asarray(design.F, float), np.asarray(design.G, float)
    r, m, n = model.n_vertices, model.n_inputs, model.n_states
    if F.shape != (r, m, n) or G.shape != (r, n, n):
        raise InvalidInputError(
            f"the design does not fit the model: F must be (r, m, n) = ({r}, {m}, {n}) and G "
            f"(r, n, n) = ({r}, {n}, {n}); received F {F.shape}, G {G.shape}."
        )
    for name, arr in (("F", F), ("G", G)):
        if not np.all(np.isfinite(arr)) or np.any(np.abs(arr) > FLOAT32_MAX):
            raise InvalidInputError(f"design.{name} must be finite and representable in float32.")
    return F, G


def nonpdc_operation_count(n: int, m: int, r: int, p: int) -> dict[str, int]:
    """Float operations of one ``<prefix>_control`` call (memberships, blend, solve, output).

    Worst case of the pivot search (every comparison made; row swaps are moves, not counted).

    Examples
    --------
    >>> nonpdc_operation_count(8, 2, 4, 2)
    {'mul': 534, 'add': 462, 'div': 36, 'cmp': 36}
    """
    memb = {"mul": p + r * p, "add": p + r * p}  # w0 = (hi − z)·inv_width; h_i = Π (w or 1 − w)
    blend = {"mul": r * n * n, "add": (r - 1) * n * n}
    elim_mul = sum((n - c - 1) * (n - c) for c in range(n))  # f·M[c][k] and f·v[c]
    elim_div = sum(n - c - 1 for c in range(n)) + n  # factors + back substitution
    back_mul = n * (n - 1) // 2
    solve = {"mul": elim_mul + back_mul, "add": elim_mul + back_mul, "div": elim_div,
             "cmp": n * (n - 1) // 2 + n}
    out = {"mul": r * m * (n + 1), "add": r * m * n}
    total: dict[str, int] = {}
    for part in (memb, blend, solve, out):
        for k, v in part.items():
            total[k] = total.get(k, 0) + v
    return total


def render_nonpdc_header(model: TSModel, design: Any, prefix: str = "nq", *,
                         design_info: Any = None) -> str:
    """Text of a self-contained C99 header implementing ``u = F(h(z)) G(h(z))⁻¹ x``.

    See the module docstring for the algorithm; names are as in the PDC header
    (``<PREFIX>_NX``, ``_NU``, ``_NZ``, ``_NR``, ``_TS``, ``<prefix>_z_lo`` … ``<prefix>_memberships``)
    plus ``<prefix>_F[NR][NU][NX]``, ``<prefix>_G[NR][NX][NX]``, ``<prefix>_solve`` and
    ``<prefix>_control_reference``.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import Premise, TSModel, nonquadratic_synthesis, render_c_header
    >>> A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
    >>> B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
    >>> model = TSModel.from_vertices(A, B, dt=0.1, premises=[Premise("z", (-1.0, 1.0))])
    >>> text = render_c_header(model, nonquadratic_synthesis(model), prefix="nq")
    >>> "static inline int nq_control(const float *x, const float *z, float *u)" in text
    True
    """
    prefix = check_prefix(prefix)
    F, G = _check(model, design)
    P = prefix.upper()
    r, m, n = F.shape
    premises = model.premises
    assert premises is not None
    p = len(premises)
    if design_info is None:
        design_info = {"method": "nonquadratic_synthesis (Guerra & Vermeiren 2004), relaxation "
                       f"{design.relaxation}", "certificate": design.certificate,
                       "radius": design.radius}
    ops = nonpdc_operation_count(n, m, r, p)
    symbolic = premise_functions(model, prefix)
    guard = f"{P}_TSTOOLBOX_NONPDC_H"
    out = header_prologue(
        model, prefix, title="non-PDC controller", design_info=design_info, symbolic=symbolic,
        guard=guard,
        law=[f"u = F(h) G(h)^-1 x,  F(h) = sum_i h_i(z) F_i,  G(h) = sum_i h_i(z) G_i   "
             f"({prefix}_control)",
             f"x: {P}_NX = {n} states, u: {P}_NU = {m} inputs, z: {P}_NZ = {p} premise values,",
             f"{P}_NR = {r} vertices."],
        description=(
            f"{prefix}_control blends G(h), solves G(h) v = x by Gaussian elimination with "
            f"partial pivoting on local {P}_NX x {P}_NX arrays, and returns u = sum_i h_i "
            "(F_i v). The certified LMIs give G(h) + G(h)^T > P(h) > 0 inside the premise "
            "bounds, so G(h) is nonsingular there; a zero (or NaN) pivot still returns -1 with "
            f"u = 0, otherwise 0. Cost per call (worst-case pivot search): {ops['mul']} float "
            f"multiplies, {ops['add']} adds, {ops['div']} divides, {ops['cmp']} compares. "
            f"{prefix}_control_reference forms K(h) = F(h) G(h)^-1 explicitly, then u = K(h) x, "
            "for checks."
        ),
    )
    w = out.append
    w("")
    w(f"/* Vertex matrices, {prefix}_F[i][k][j] = F_i[k, j], {prefix}_G[i][a][b] = G_i[a, b]. */")
    w(f"static const float {prefix}_F[{P}_NR][{P}_NU][{P}_NX] =")
    w("    " + float_array(F, "    ") + ";")
    w(f"static const float {prefix}_G[{P}_NR][{P}_NX][{P}_NX] =")
    w("    " + float_array(G, "    ") + ";")
    w("")
    for line in membership_functions(prefix, P):
        w(line)
    w("")
    out.extend(_blend_and_solve(prefix, P))
    out.extend(_control_functions(prefix, P))
    if symbolic is not None:
        out.extend(symbolic.code)
        w("")
    w(f"#endif /* {guard} */")
    return "\n".join(out) + "\n"


def _blend_and_solve(prefix: str, P: str) -> list[str]:
    """C of ``<prefix>_blend_G`` and ``<prefix>_solve`` (Gaussian elimination, partial pivoting)."""
    out: list[str] = []
    w = out.append
    w("/* G(h) = sum_i h_i G_i into M. */")
    w(f"static inline void {prefix}_blend_G(const float *h, float M[{P}_NX][{P}_NX])")
    w("{")
    w("    int i, a, b;")
    w(f"    for (a = 0; a < {P}_NX; ++a) {{")
    w(f"        for (b = 0; b < {P}_NX; ++b) {{")
    w(f"            float s = h[0] * {prefix}_G[0][a][b];")
    w(f"            for (i = 1; i < {P}_NR; ++i) {{")
    w(f"                s += h[i] * {prefix}_G[i][a][b];")
    w("            }")
    w("            M[a][b] = s;")
    w("        }")
    w("    }")
    w("}")
    w("")
    w("/* Solve M v = b in place (M is destroyed, b becomes v): Gaussian elimination with partial")
    w(" * pivoting. Returns 0, or -1 on a zero or NaN pivot. */")
    w(f"static inline int {prefix}_solve(float M[{P}_NX][{P}_NX], float *b)")
    w("{")
    w("    int c, row, k;")
    w(f"    for (c = 0; c < {P}_NX; ++c) {{")
    w("        int piv = c;")
    w("        float best = M[c][c] < 0.0f ? -M[c][c] : M[c][c];")
    w(f"        for (row = c + 1; row < {P}_NX; ++row) {{")
    w("            float a = M[row][c] < 0.0f ? -M[row][c] : M[row][c];")
    w("            if (a > best) {")
    w("                best = a;")
    w("                piv = row;")
    w("            }")
    w("        }")
    w("        if (!(best > 0.0f)) {")
    w("            return -1;")
    w("        }")
    w("        if (piv != c) {")
    w("            float t;")
    w(f"            for (k = c; k < {P}_NX; ++k) {{")
    w("                t = M[c][k];")
    w("                M[c][k] = M[piv][k];")
    w("                M[piv][k] = t;")
    w("            }")
    w("            t = b[c];")
    w("            b[c] = b[piv];")
    w("            b[piv] = t;")
    w("        }")
    w(f"        for (row = c + 1; row < {P}_NX; ++row) {{")
    w("            float f = M[row][c] / M[c][c];")
    w(f"            for (k = c + 1; k < {P}_NX; ++k) {{")
    w("                M[row][k] -= f * M[c][k];")
    w("            }")
    w("            b[row] -= f * b[c];")
    w("        }")
    w("    }")
    w(f"    for (c = {P}_NX - 1; c >= 0; --c) {{")
    w("        float s = b[c];")
    w(f"        for (k = c + 1; k < {P}_NX; ++k) {{")
    w("            s -= M[c][k] * b[k];")
    w("        }")
    w("        b[c] = s / M[c][c];")
    w("    }")
    w("    return 0;")
    w("}")
    w("")
    return out


def _control_functions(prefix: str, P: str) -> list[str]:
    """C of ``<prefix>_control`` (solve, then blend F) and ``<prefix>_control_reference``."""
    out: list[str] = []
    w = out.append
    w("/* Non-PDC law u = F(h) G(h)^-1 x (see the comment at the top); returns 0, or -1 (u = 0)")
    w(f" * on a zero pivot. x: {P}_NX floats, z: {P}_NZ premise values, u: {P}_NU floats. */")
    w(f"static inline int {prefix}_control(const float *x, const float *z, float *u)")
    w("{")
    w(f"    float h[{P}_NR];")
    w(f"    float M[{P}_NX][{P}_NX];")
    w(f"    float v[{P}_NX];")
    w("    int i, k, j;")
    w(f"    {prefix}_memberships(z, h);")
    w(f"    {prefix}_blend_G(h, M);")
    w(f"    for (j = 0; j < {P}_NX; ++j) {{")
    w("        v[j] = x[j];")
    w("    }")
    w(f"    if ({prefix}_solve(M, v) != 0) {{")
    w(f"        for (k = 0; k < {P}_NU; ++k) {{")
    w("            u[k] = 0.0f;")
    w("        }")
    w("        return -1;")
    w("    }")
    w(f"    for (k = 0; k < {P}_NU; ++k) {{")
    w("        float acc = 0.0f;")
    w(f"        for (i = 0; i < {P}_NR; ++i) {{")
    w(f"            float s = {prefix}_F[i][k][0] * v[0];")
    w(f"            for (j = 1; j < {P}_NX; ++j) {{")
    w(f"                s += {prefix}_F[i][k][j] * v[j];")
    w("            }")
    w("            acc += h[i] * s;")
    w("        }")
    w("        u[k] = acc;")
    w("    }")
    w("    return 0;")
    w("}")
    w("")
    w("/* Reference: K(h) = F(h) G(h)^-1 from G(h)^T K(h)^T = F(h)^T (one solve per input), then")
    w(" * u = K(h) x. Returns 0, or -1 (u = 0) on a zero pivot. */")
    w(f"static inline int {prefix}_control_reference(const float *x, const float *z, float *u)")
    w("{")
    w(f"    float h[{P}_NR];")
    w(f"    float G[{P}_NX][{P}_NX];")
    w(f"    float Mt[{P}_NX][{P}_NX];")
    w(f"    float kt[{P}_NX];")
    w("    int i, k, a, b;")
    w(f"    {prefix}_memberships(z, h);")
    w(f"    {prefix}_blend_G(h, G);")
    w(f"    for (k = 0; k < {P}_NU; ++k) {{")
    w("        float acc = 0.0f;")
    w(f"        for (a = 0; a < {P}_NX; ++a) {{")
    w("            float s = 0.0f;")
    w(f"            for (b = 0; b < {P}_NX; ++b) {{")
    w("                Mt[a][b] = G[b][a];")
    w("            }")
    w(f"            for (i = 0; i < {P}_NR; ++i) {{")
    w(f"                s += h[i] * {prefix}_F[i][k][a];")
    w("            }")
    w("            kt[a] = s;")
    w("        }")
    w(f"        if ({prefix}_solve(Mt, kt) != 0) {{")
    w(f"            for (a = 0; a < {P}_NU; ++a) {{")
    w("                u[a] = 0.0f;")
    w("            }")
    w("            return -1;")
    w("        }")
    w(f"        for (a = 0; a < {P}_NX; ++a) {{")
    w("            acc += kt[a] * x[a];")
    w("        }")
    w("        u[k] = acc;")
    w("    }")
    w("    return 0;")
    w("}")
    w("")
    return out
