"""What a generated header records about the design it came from.

[design_provenance][tstoolbox.codegen.provenance.design_provenance] reads any result the toolbox
returns — a `PDCDesign`, an `LQRVerifyDesign`, a bare `Certificate`, any later result that carries
a ``certificate`` — or a plain mapping, by duck typing, and returns labelled lines for the header
comment: method, certificate status and margins, region, relaxation, performance bounds and
constraints, radius, solver. A field that the object does not know is written "not recorded",
never guessed.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from ._ctext import comment_text, fmt_number

__all__ = ["design_provenance"]

# the toolbox's result types, by class name, and the function that returns them
_KNOWN_RESULTS = {
    "PDCDesign": "pdc_synthesis",
    "LQRVerifyDesign": "lqr_then_verify: LQR gains at each vertex, verified with verify_pdc",
}
# performance options whose values a result or its certificate may record
_BOUND_KEYS = ("decay_rate", "input_bound", "output_bound", "max_gain", "x0", "m_bound",
               "x_bound")
_NOT = "not recorded"


def _get(obj: Any, name: str) -> Any:
    if obj is None:
        return None
    if isinstance(obj, Mapping):
        return obj.get(name)
    try:
        val = getattr(obj, name, None)
    except Exception:  # a property that cannot be computed is simply not recorded
        return None
    return None if callable(val) else val


def _lookup(obj: Any, *names: str) -> Any:
    for name in names:
        val = _get(obj, name)
        if val is not None:
            return val
    return None


def _is_certificate(obj: Any) -> bool:
    return (not isinstance(obj, Mapping) and _get(obj, "problem") is not None
            and _get(obj, "lmis") is not None and _get(obj, "status") is not None)


def _text(value: Any) -> str:
    return comment_text(getattr(value, "name", value))


def _value(value: Any) -> str:
    """A number, or a vector / matrix of numbers, as header text."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return _text(str(value))
    if arr.ndim == 0:
        return fmt_number(float(arr), 6)
    if arr.size > 8:  # a shape matrix (an x0 ellipsoid): its size and range, not 64 numbers
        return (f"{'x'.join(str(k) for k in arr.shape)} array, entries in "
                f"[{fmt_number(float(arr.min()), 4)}, {fmt_number(float(arr.max()), 4)}] "
                "(in the saved design)")
    return _text(np.array2string(arr, precision=6, separator=", ").replace("\n", ""))


def _finite(value: Any) -> bool:
    try:
        return value is not None and float(value) == float(value)
    except (TypeError, ValueError):
        return False


def _constraints(cert: Any) -> str | None:
    """Names of the non-region constraints of the certificate, grouped (``input bound (x2)``)."""
    lmis = _get(cert, "lmis")
    if not lmis:
        return None
    groups: dict[str, int] = {}
    for c in lmis:
        kind, name = _get(c, "kind"), _get(c, "name")
        # performance and well-posedness constraints; "normalization" (X <= I, w.l.o.g. for
        # homogeneous conditions) bounds nothing the user asked for
        if kind != "nonstrict" or not isinstance(name, str):
            continue
        stem = re.sub(r"\s+[A-Za-z]\d+$", "", name)
        groups[stem] = groups.get(stem, 0) + 1
    if not groups:
        return None
    return ", ".join(k if v == 1 else f"{k} (x{v})" for k, v in groups.items())


def design_provenance(design_info: Any) -> list[tuple[str, str]]:
    """Labelled provenance lines of a design result, a certificate, or a mapping.

    Parameters
    ----------
    design_info : object, mapping or None
        A result with a ``certificate`` attribute (`PDCDesign`, `LQRVerifyDesign`, ...), a
        `Certificate` itself, or a mapping with any of the keys ``method``, ``status``,
        ``margin``, ``region``, ``relaxation``, ``radius``, ``min_radius``, ``solver`` and the
        performance options (``decay_rate``, ``input_bound``, ...). Explicit attributes or keys
        win over what is read from the certificate.

    Returns
    -------
    list of (label, text)
        Always the labels "design method", "certificate status", "certificate margin",
        "region", "relaxation", "bounds", "radius" and "solver", in this order.

    Examples
    --------
    >>> import numpy as np
    >>> from tstoolbox import TSModel, pdc_synthesis
    >>> A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
    >>> B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
    >>> lines = dict(design_provenance(pdc_synthesis(TSModel.from_vertices(A, B, dt=0.1))))
    >>> lines["design method"], lines["region"], lines["relaxation"]
    ('pdc_synthesis (tanaka-wang conditions)', 'Disk(center=0, radius=1)', 'tanaka-wang')
    >>> dict(design_provenance({"method": "pole placement"}))["certificate status"]
    'not recorded'
    """
    info = design_info
    cert = info if _is_certificate(info) else _lookup(info, "certificate")
    extra = _get(cert, "extra")

    method = _lookup(info, "method", "design_method")
    if method is None and cert is not None:
        problem, conditions = _get(cert, "problem"), _get(cert, "conditions")
        tname = type(info).__name__
        if _is_certificate(info):
            base, tag = str(problem), "certificate only"
        elif tname in _KNOWN_RESULTS:
            base, tag = _KNOWN_RESULTS[tname], None
        else:
            base, tag = str(problem), f"from {tname}"
        parts = [t for t in (tag, f"{conditions} conditions" if conditions else None) if t]
        method = base + (f" ({', '.join(parts)})" if parts else "")

    status = _get(cert, "status") if cert is not None else None
    if status is None:
        status = _get(info, "status")

    margin = _get(cert, "margin") if cert is not None else None
    if margin is None:
        margin = _get(info, "margin")
    margin_txt = _NOT
    if margin is not None:
        margin_txt = fmt_number(margin, 3)
        req = _get(cert, "required_margin")
        if _finite(req):
            margin_txt += f" (relative; required {float(req):.1e})"
        orig = _get(cert, "original_margin")
        if _finite(orig):
            margin_txt += f"; final check in the original coordinates {float(orig):.3g}"

    region = _lookup(info, "region")
    if region is None:
        region = _get(cert, "region")
    relaxation = _lookup(info, "relaxation")
    if relaxation is None and isinstance(extra, Mapping):
        relaxation = extra.get("relaxation")

    bounds: list[str] = []
    # the options the design was called with (Design.call_options, recorded by every front end)
    given = _get(info, "call_options")
    if given is None:  # a wrapper of a design (e.g. a case's result holding it as .design)
        given = _get(_get(info, "design"), "call_options")
    for key in _BOUND_KEYS:
        val = _get(info, key)
        if val is None and isinstance(given, Mapping):
            val = given.get(key)
        if val is None and isinstance(extra, Mapping):
            val = extra.get(key)
        if val is not None:
            bounds.append(f"{key} = {_value(val)}")
    if isinstance(given, Mapping) and given.get("invariant_ellipsoid") == "unconstrained":
        # the weaker guarantee of the bounds (pdc_synthesis(invariant_ellipsoid=...)): say so
        bounds.append("invariant_ellipsoid = 'unconstrained' (the bounds hold for the TS closed "
                      "loop from x0, and for the plant from the level sets of V inside the "
                      "validity region)")
    explicit = _lookup(info, "bounds")
    if explicit is not None:
        bounds.insert(0, _text(explicit))
    cons = _constraints(cert)
    if cons and not isinstance(given, Mapping):
        # a result that does not record its inputs: the certificate's constraint names are
        # all that is known (with the inputs recorded, they are the solver's internal rows)
        bounds.append("constraints: " + cons)

    radius = _lookup(info, "radius")
    if radius is None and cert is not None:
        radius = _get(cert, "radius")
    if radius is None and type(region).__name__ == "Disk":
        # the certified pole region is a disk: its radius is the design's radius bound
        radius = float(region.radius)
    min_radius = _lookup(info, "min_radius")
    if min_radius is None and cert is not None:
        min_radius = _get(cert, "min_radius")
    if radius is None and min_radius is not None:
        radius_txt = f"smallest certified {fmt_number(min_radius, 7)}"
    elif radius is not None:
        radius_txt = fmt_number(radius, 7) + (
            "" if min_radius is None else f" (smallest certified {fmt_number(min_radius, 7)})"
        )
    else:
        radius_txt = _NOT

    solver = _lookup(info, "solver")
    if solver is None and cert is not None:
        solver = _get(cert, "solver")

    return [
        ("design method", _NOT if method is None else _text(method)),
        ("certificate status", _NOT if status is None else _text(status)),
        ("certificate margin", margin_txt),
        ("region", _NOT if region is None else _text(repr(region) if not isinstance(region, str)
                                                       else region)),
        ("relaxation", _NOT if relaxation is None else _text(relaxation)),
        ("bounds", "; ".join(bounds) if bounds else ("none" if cert is not None else _NOT)),
        ("radius", radius_txt),
        ("solver", _NOT if solver is None else _text(solver)),
    ]
