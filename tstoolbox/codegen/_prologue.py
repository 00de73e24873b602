"""The opening of every generated C header, written once for every law.

Both [render_c_header][tstoolbox.render_c_header] (the PDC law) and
[render_nonpdc_header][tstoolbox.codegen.render_nonpdc_header] (``u = F(h) G(h)⁻¹ x``) start
with the same comment block (generator and version, the law, the membership convention, sample
time, provenance, premise bounds, state and input names, the law's own paragraph, the premise
functions), include guard, size macros and the premise bound tables; only the law's lines,
its paragraph and the guard differ.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._version import __version__
from ..model.tsmodel import TSModel
from ._ctext import (
    MIN_FLOAT32_STEPS,
    comment_text,
    f32,
    float32_sectors,
    float32_steps,
    premise_bound_tables,
    wrap_comment,
)
from .premises_c import PremiseFunctions
from .provenance import design_provenance

__all__ = ["FLOAT32_MAX", "header_prologue", "sample_time_line"]

_C_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")

FLOAT32_MAX = float(np.finfo(np.float32).max)
"""Largest finite float32: every exported coefficient must be representable."""


def sample_time_line(model: TSModel, sampled: tuple[float, float] | None = None) -> str:
    """The header's "Sample time" entry: ``Ts`` and the discretization method, or continuous;
    ``sampled = (Ts, delay)``: a continuous design certified as a sampled controller."""
    if sampled is not None and model.dt is None:
        return (f"Ts = {sampled[0]:.9g} s, zero-order hold, computation delay {sampled[1]:.9g} s "
                "(the sampled loop certified: verify_sampled / sample_time=)")
    if model.dt is None:
        return "continuous-time design (no sample time)"
    info = model.discretization
    method = f" ({info.method} discretization)" if info is not None else ""
    tau = 0.0 if info is None else float(info.input_delay)
    if info is not None and tau > 0:  # discretize(..., input_delay=tau): x holds past commands
        method = (f" ({info.method} discretization with an input delay of {tau:.9g} s: the command "
                  "computed from sample k acts after the delay, and x ends with the past commands "
                  "u[k-D]..u[k-1], which the caller keeps and passes)")
    return f"Ts = {model.dt:.9g} s{method}"


def _names(given: tuple[str, ...] | None, count: int, sym: str) -> list[str]:
    return [f"{sym}[{k}] {comment_text(given[k])}" if given else f"{sym}[{k}]"
            for k in range(count)]


def _premise_index_macros(P: str, names: Sequence[str]) -> list[str]:
    """``#define <P>_Z_<NAME> j`` for premise names that are C identifiers (unique in upper
    case, not clashing with the header's own macros); others get none.

    Examples
    --------
    >>> _premise_index_macros("PDC", ["sinc_x1", "x-2", "NX"])
    ['#define PDC_Z_SINC_X1 0', '#define PDC_Z_NX 2']
    """
    upper = [n.upper() if isinstance(n, str) and _C_IDENT.match(n) else None for n in names]
    out = []
    for j, u in enumerate(upper):
        if u is not None and upper.count(u) == 1:
            out.append(f"#define {P}_Z_{u} {j}")
    return out


def header_prologue(
    model: TSModel,
    prefix: str,
    *,
    title: str,
    law: Sequence[str],
    description: str,
    design_info: Any,
    symbolic: PremiseFunctions | None,
    guard: str,
    sampled: tuple[float, float] | None = None,
    convention: Sequence[str] | None = None,
) -> list[str]:
    """C lines from the opening comment to the premise bound tables (inclusive).

    Parameters
    ----------
    model : TSModel
        The model the law was designed for (sizes, premises, names, sample time); its premises
        are checked to exist by the caller.
    prefix : str
        The checked C prefix (macros use it in upper case).
    title : str
        What the header implements, e.g. ``"PDC controller"``.
    law : sequence of str
        The law's comment lines (without the leading ``" * "``).
    description : str
        The paragraph on how ``<prefix>_control`` evaluates the law (wrapped here).
    design_info : object or mapping
        Read by [design_provenance][tstoolbox.codegen.design_provenance].
    symbolic : PremiseFunctions or None
        The generated premise functions (their comment and the ``math.h`` include).
    guard : str
        The include-guard macro.
    sampled : (Ts, delay), optional
        A continuous design certified as a sampled controller at ``Ts`` (``<P>_TS`` is
        defined).
    convention : sequence of str, optional
        The membership convention's comment lines (without ``" * "``) and the paragraph on the
        bound tables, instead of the sector weights' (general memberships ``h(x)``).
    """
    P = prefix.upper()
    premises = model.premises
    assert premises is not None  # checked by the callers
    n, m, p, r = model.n_states, model.n_inputs, len(premises), model.n_vertices
    out: list[str] = []
    w = out.append

    def para(text: str, first: str = " * ", rest: str | None = None) -> None:
        out.extend(wrap_comment(text, first, rest))

    w("/*")
    w(f" * {prefix}: Takagi-Sugeno {title} generated by tstoolbox {__version__}")
    w(" * (tstoolbox.export_c_header). Do not edit: regenerate it from the design.")
    w(" *")
    out.extend(f" *   {line}" for line in law)
    if convention is None:
        w(" *   w_j^0 = (hi_j - z_j) / (hi_j - lo_j),  w_j^1 = (z_j - lo_j) / (hi_j - lo_j),")
        w(" *   h_i = prod_j w_j^(b_ij),")
        w(" *   b_ij = bit NZ-1-j of i: z[0] is the most significant bit (0 = lower bound).")
    else:
        out.extend(f" *   {line}" for line in convention)
    w(" *")
    ts_line = sample_time_line(model, sampled)
    delayed = model.discretization is not None and model.discretization.input_delay > 0
    if not delayed:
        w(f" * Sample time:        {ts_line}")
    else:  # a delayed model's entry is long: wrapped like the provenance
        para(ts_line, " * Sample time:        ", " *" + " " * 21)
    for key, val in design_provenance(design_info):
        label = (key[0].upper() + key[1:]) + ":"
        para(val, f" * {label:<19} ", " *" + " " * 21)
    if design_info is None:  # (then every field above is "not recorded")
        w(" * (gains given alone: export_c_header(design, path) records the design above)")
    w(" *")
    lo = np.array([q.lo for q in premises])
    hi = np.array([q.hi for q in premises])
    lo32, hi32 = float32_sectors(lo, hi, [q.name for q in premises])
    steps = float32_steps(lo32, hi32)
    w(f" * Premises (z must stay inside the bounds: {prefix}_premises_in_bounds(z) checks it):")
    for j, q in enumerate(premises):
        expr = getattr(q, "expr", None)
        what = comment_text(q.name) + (f" = {comment_text(expr)}"
                                       if expr is not None and str(expr) != q.name else "")
        w(f" *   z[{j}] {what} in [{q.lo:.9g}, {q.hi:.9g}]")
    shift = float(np.max((np.abs(lo32 - lo) + np.abs(hi32 - hi)) / (hi - lo)))
    if convention is None:
        para(f"Every table below (bounds, 1/(hi - lo), the law's centres and half-widths) comes "
             f"from the float bounds (the bounds above rounded outward; memberships differ from "
             f"those of the exact bounds by at most {shift:.2g}); the narrowest sector spans "
             f"{float(np.min(steps)):.3g} float steps (at least {MIN_FLOAT32_STEPS} are "
             "required).")
    para("States: " + ", ".join(_names(model.state_names, n, "x")), " * ", " *         ")
    para("Inputs: " + ", ".join(_names(model.input_names, m, "u")), " * ", " *         ")
    w(" *")
    para(description)
    if symbolic is not None:
        w(" *")
        out.extend(symbolic.comment)
    w(" * C99, float only, no dynamic memory, no mutable global state.")
    w(" */")
    w(f"#ifndef {guard}")
    w(f"#define {guard}")
    w("")
    if symbolic is not None and symbolic.needs_math:
        w("#include <math.h>  /* the premise functions use sinf, cosf, ... */")
        w("")
    w(f"#define {P}_NX {n}")
    w(f"#define {P}_NU {m}")
    w(f"#define {P}_NZ {p}")
    w(f"#define {P}_NR {r}")
    ts_value = model.dt if model.dt is not None else (None if sampled is None else sampled[0])
    if ts_value is not None:
        w(f"#define {P}_TS {f32(ts_value)}  /* sample time [s] */")
    idx = _premise_index_macros(P, [q.name for q in premises])
    if idx:
        w("/* index of each premise in z[] */")
        out.extend(idx)
    w("")
    # rounded outward to float32: a premise on its (proven) bound passes the bounds check
    out.extend(premise_bound_tables(prefix, P, lo32, hi32, inv_width=convention is None))
    return out
