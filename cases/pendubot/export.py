"""The pendubot's PDC gain header for the STM32F103 firmware (``pendubot export-header``).

`write_header` runs the paper's design ([`pendubot.paper_design`][pendubot.paper_design]) and writes
``pdc_pendubot.h`` with [`tstoolbox.export_c_header`][tstoolbox.export_c_header]: the 4 vertex gains
(2 × 8), the memberships of ρ = [cos θ3, sin θ3] ∈ [−1, 1]² and ``pdc_control(x, z, u)``. The
committed copy lives in ``cases/pendubot/firmware/`` next to ``control_step.c``, the example 10 ms
step (θ3 from odometry, the Figure 4 integration of the acceleration command into wheel-speed
references); a test regenerates it and fails when the committed file is stale.

`write_certified_header`, `write_robust_header` and `write_delay_header` (a design with one
sample of computation delay: gains on ``ξ = (z, u[k−1])`` and its own geometry header) write the
headers of ``firmware/certified_step.c`` (docs/pendubot/beyond.md, Firmware).
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import numpy as np

import tstoolbox

__all__ = [
    "CERT_GEOMETRY_NAME",
    "CERT_HEADER_NAME",
    "CERT_PREFIX",
    "FIRMWARE_DIR",
    "HEADER_NAME",
    "PREFIX",
    "ROBUST_DELAY_GEOMETRY_NAME",
    "ROBUST_DELAY_HEADER_NAME",
    "ROBUST_HEADER_NAME",
    "write_certified_header",
    "write_delay_header",
    "write_header",
    "write_robust_header",
]

#: File name of the generated header.
HEADER_NAME = "pdc_pendubot.h"
#: C prefix of the generated names (``PDC_NX``, ``pdc_control``, ...).
PREFIX = "pdc"
#: File names and C prefix of the certified design's headers.
CERT_HEADER_NAME = "cert_pendubot.h"
CERT_GEOMETRY_NAME = "cert_pendubot_geometry.h"
CERT_PREFIX = "cert"
#: File name of the robust (box) design's header: the same names (prefix ``cert``) as
#: ``cert_pendubot.h``, a drop-in for ``certified_step.c`` (``-DCERT_GAINS_HEADER=...``).
ROBUST_HEADER_NAME = "robust_pendubot.h"
#: File names of the robust design with one sample of computation delay (gains on
#: ``ξ = (z, u[k−1])``, prefix ``cert``) and of its geometry (its own look-ahead d): a drop-in for
#: ``certified_step.c``, which then builds the delayed step (``-DCERT_GAINS_HEADER=...
#: -DCERT_GEOMETRY_HEADER=...``; `write_delay_header`).
ROBUST_DELAY_HEADER_NAME = "robust_delay_pendubot.h"
ROBUST_DELAY_GEOMETRY_NAME = "robust_delay_pendubot_geometry.h"
#: Where the committed header and the example control step live.
FIRMWARE_DIR = Path(__file__).resolve().parent / "firmware"


def _out_dir(out_dir: Any) -> Path:
    """``out_dir`` as a Path, or a clear error naming it."""
    try:
        return Path(out_dir)
    except TypeError:
        raise tstoolbox.InvalidInputError(
            f"out_dir must be a str or os.PathLike; received {type(out_dir).__name__}."
        ) from None


def _paper_design() -> Any:
    import pendubot

    fn: Any = getattr(pendubot, "paper_design", None)
    if fn is None:  # pragma: no cover - depends on the design module being present
        from pendubot.design import paper_design

        fn = paper_design
    return fn(pendubot.Parameters())


def write_header(out_dir: str | os.PathLike[str], *, design: Any = None) -> Path:
    """Write ``pdc_pendubot.h`` for the paper's design into ``out_dir``; return its path.

    Parameters
    ----------
    out_dir : str or path-like
        Directory to write into (created if missing).
    design : object, optional
        A design result with ``.model`` (the discrete TS model, Ts = 0.01 s) and ``.K``
        (4, 2, 8) (and optionally ``.certificate`` and ``.min_radius``, recorded in the header
        comment). Default: ``pendubot.paper_design(pendubot.Parameters())``.

    Returns
    -------
    pathlib.Path
        ``out_dir / "pdc_pendubot.h"``.

    Examples
    --------
    >>> import tempfile, types
    >>> import numpy as np
    >>> from pendubot import discrete_ts_model
    >>> toy = types.SimpleNamespace(model=discrete_ts_model(), K=-np.ones((4, 2, 8)),
    ...                             method="toy gains")
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = write_header(d, design=toy)
    ...     text = path.read_text()
    >>> path.name, "#define PDC_NX 8" in text, "Design method:      toy gains" in text
    ('pdc_pendubot.h', True, True)
    """
    if design is None:
        design = _paper_design()
    out = _out_dir(out_dir)
    info = design if getattr(design, "method", None) is not None else _DesignInfo(design)
    return tstoolbox.export_c_header(
        design.model, design.K, out / HEADER_NAME, PREFIX, design_info=info
    )


def _diag(a: Any) -> str:
    a = np.asarray(a, dtype=float)
    if a.ndim == 2 and np.array_equal(a, np.diag(np.diag(a))):
        return "diag(" + ", ".join(f"{v:g}" for v in np.diag(a)) + ")"
    return "(full matrix)"


class _DesignInfo:
    """A design result's fields for the header comment, with its method spelled out.

    Everything is read from the result itself, so ``write_header(d)`` and
    ``write_header(d, design=paper_design(Parameters()))`` (what ``pendubot export-header``
    does) write the same bytes.
    """

    def __init__(self, design: Any) -> None:
        self.certificate = getattr(design, "certificate", None)
        self.radius = getattr(design, "radius", None)
        self.min_radius = getattr(design, "min_radius", None)
        Q, R = getattr(design, "Q", None), getattr(design, "R", None)
        if Q is None or R is None:
            self.method = None
            return
        conditions = getattr(self.certificate, "conditions", None)
        method = (
            f"discrete LQR at each vertex with Q = {_diag(Q)}, R = {_diag(R)}, then the LMI "
            "disc-region test (14)"
        )
        if self.radius is not None:
            method += f" on the disc of radius {self.radius:g}"
        if conditions is not None:
            method += f" ({conditions} conditions)"
        if getattr(design, "asymptotically_stable", None) is False:
            method += "; a certified radius >= 1 bounds the growth, it does not prove asymptotic stability"
        self.method = method


def write_certified_header(out_dir: str | os.PathLike[str], *, design: Any = None) -> list[Path]:
    """Write the certified design's headers into ``out_dir``; return their paths.

    ``cert_pendubot.h`` (gains, the heading-rate membership and ``cert_control(z, zeta, u)``,
    by [export_c_header][tstoolbox.export_c_header]) and ``cert_pendubot_geometry.h`` (the
    constants of the coordinate change: r, w, P, the look-ahead d and the premise bound Ω),
    used by ``firmware/certified_step.c``.

    Examples
    --------
    >>> import tempfile
    >>> import pendubot
    >>> with tempfile.TemporaryDirectory() as d:
    ...     paths = write_certified_header(d, design=pendubot.certified_design())
    ...     geo = paths[1].read_text()
    >>> [p.name for p in paths], "#define CERT_LOOKAHEAD 0.05f" in geo
    (['cert_pendubot.h', 'cert_pendubot_geometry.h'], True)
    """
    if design is None:
        import pendubot

        design = pendubot.certified_design()
    out = _out_dir(out_dir)
    header = tstoolbox.export_c_header(
        design.model, design.K, out / CERT_HEADER_NAME, CERT_PREFIX, design_info=design
    )
    geo = _write_geometry(out / CERT_GEOMETRY_NAME, "the certified design's", design.params,
                          design.lookahead, design.heading_rate_max)
    return [header, geo]


def _lit(v: float) -> str:
    """A float32 C literal of ``v`` (shortest round-trip digits)."""
    return f"{np.float32(v)!r}".replace("np.float32(", "").rstrip(")") + "f"


def _write_geometry(path: Path, whose: str, p: Any, lookahead: float, Om: float,
                    note: str = "", delayed: bool = False) -> Path:
    """A geometry header (``CERT_*`` constants of the coordinate change) at ``path``; its include
    guard is its file name, so two geometry headers in one build clash (macro redefinition)
    instead of one silently hiding the other. ``delayed``: for gains on ξ = (z, u[k−1])
    (``CERT_GEOMETRY_DELAYED``, which ``certified_step.h`` requires with such gains and refuses
    without)."""
    guard = re.sub(r"\W", "_", path.name).upper()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(
        f"/* {path.name} -- generated by pendubot export-header (do not edit).\n"
        f" * Constants of {whose} coordinate change (docs/pendubot/beyond.md).{note} */\n"
        f"#ifndef {guard}\n#define {guard}\n"
        f"#define CERT_WHEEL_RADIUS {_lit(p.r)}  /* r [m] */\n"
        f"#define CERT_TRACK_WIDTH {_lit(p.w)}  /* w [m] */\n"
        f"#define CERT_POINT_P {_lit(p.P)}  /* P: the paper's displaced point [m] */\n"
        f"#define CERT_LOOKAHEAD {_lit(lookahead)}  /* d: the controlled look-ahead point [m] */\n"
        f"#define CERT_HEADING_RATE_MAX {_lit(Om)}  /* premise bound [rad/s] */\n"
        + ("#define CERT_GEOMETRY_DELAYED 1  /* for gains on xi = (z, u[k-1]) "
           "(certified_step.h checks it) */\n" if delayed else "")
        + f"#endif /* {guard} */\n",
        encoding="ascii",
    )
    return path


def write_robust_header(out_dir: str | os.PathLike[str], *, design: Any = None) -> Path:
    """Write the robust (box) design's ``robust_pendubot.h`` into ``out_dir``; return its path.

    Same law, memberships and names (prefix ``cert``) as ``cert_pendubot.h`` with the gains of
    [box_design][pendubot.robust_design.box_design] (default: ``box_design()``): build
    ``certified_step.c`` with ``-DCERT_GAINS_HEADER='"robust_pendubot.h"'`` (it uses the same
    ``cert_pendubot_geometry.h``, which `write_certified_header` writes).
    """
    if design is None:
        from .robust_design import box_design

        design = box_design()
    out = _out_dir(out_dir)
    return tstoolbox.export_c_header(design.model, design.K, out / ROBUST_HEADER_NAME,
                                     CERT_PREFIX, design_info=design)


class _DelayInfo:
    """A delayed design's fields for the header comment (`design_provenance` reads them): the
    method spelled out with the look-ahead, the premise bound and the delay, and the result's
    certificate, radius, input bound and call options."""

    def __init__(self, design: Any, n_models: int, unscheduled: list[str]) -> None:
        res = design.design
        base = design.controller.base
        kind = {"RobustPDCDesign": "robust PDC by LMI (tstoolbox.robust_pdc_synthesis, Tanaka-Wang)",
                "RobustPDLFDesign": "robust PDLF by LMI (tstoolbox.robust_pdlf_synthesis, de Oliveira-"
                                    "Bernussou-Geromel)"}.get(type(res).__name__, type(res).__name__)
        self.certificate = res.certificate
        self.design = res  # its call_options: the bounds and invariant_ellipsoid
        self.radius = float(design.radius)
        self.input_bound = float(design.input_bound)
        self.method = (
            f"{kind} on {n_models} exact ZOH models with one sample of input delay (unscheduled "
            f"premises: {', '.join(unscheduled) or 'none'}), body-frame look-ahead d = "
            f"{base.lookahead:g} m, gains on xi = (z, u[k-1]) scheduled on the measured heading "
            f"rate in [-{base.heading_rate_max:g}, {base.heading_rate_max:g}] rad/s, "
            f"Disk(0, {design.radius:g}), ||u|| <= {design.input_bound:g} rad/s^2 from the x0 "
            f"ellipsoid; delay {design.delay:g} s: the command computed from sample k is applied "
            "from sample k + 1, and x[8], x[9] are the previous feedback command "
            "(firmware/certified_step.c keeps it)")


def _delay_header_model(design: Any) -> tuple[Any, int, list[str]]:
    """The 10-state model the header is generated from — the nominal robot's ZOH model with the
    design's input delay (``tstoolbox.discretize(..., input_delay=)``, premise: the heading rate
    only, as the gains are scheduled) — the number of distinct delayed vertex models of the
    design's family and its unscheduled premises."""
    from .delay_design import _continuous
    from .mass_matrix import sigmas

    base = design.controller.base
    p, Ts = base.params, float(base.model.dt)
    model = tstoolbox.discretize(_continuous(p, sigmas(p), base.lookahead, base.heading_rate_max),
                                 Ts, input_delay=float(design.delay))
    fam = design.family
    stride = fam.n_vertices // 2  # vertex (i, c) = i * stride + c: heading-rate vertex i, model c
    AB = np.concatenate([fam.A[:stride].reshape(stride, -1), fam.B[:stride].reshape(stride, -1)], 1)
    n_models = len(np.unique(AB, axis=0))
    unscheduled = [q.name for q in fam.premises if q.name != "heading_rate"]
    return model, n_models, unscheduled


def write_delay_header(out_dir: str | os.PathLike[str], *, design: Any = None,
                       stem: str = "robust_delay_pendubot") -> list[Path]:
    """Write a delayed design's headers into ``out_dir``; return their paths.

    ``<stem>.h``: the gains ``K`` (2, 2, 10) on ``ξ = (z, u_fb[k−1])``, the heading-rate
    membership and ``cert_control(xi, zeta, u)`` (by [export_c_header][tstoolbox.export_c_header]
    of the nominal robot's 10-state delayed model; the comment records the method, certificate,
    radius, input bound, look-ahead and the delay), and ``<stem>_geometry.h`` (r, w, P, the
    design's look-ahead d and Ω). ``firmware/certified_step.c`` built with both
    (``-DCERT_GAINS_HEADER='"<stem>.h"' -DCERT_GEOMETRY_HEADER='"<stem>_geometry.h"'``) is the
    delayed step: the law of [DelayedController][pendubot.delay_design.DelayedController] with
    its memory in the caller's ``cert_step_memory``, the command of sample k applied from k + 1.

    Parameters
    ----------
    out_dir : str or path-like
        Directory to write into (created if missing).
    design : RobustDelayDesign or DelayDesign, optional
        A result of [robust_design][pendubot.robust_design.robust_design],
        [delay_design][pendubot.delay_design.delay_design],
        [box_delay_design][pendubot.delay_design.box_delay_design] or
        [box_pdlf_design][pendubot.delay_design.box_pdlf_design] (gains on ξ, one sample of
        delay). Default: ``robust_design()``, the design of the committed header (a few
        seconds).
    stem : str
        File name stem (default ``"robust_delay_pendubot"``, the committed pair
        `ROBUST_DELAY_HEADER_NAME`, `ROBUST_DELAY_GEOMETRY_NAME`).

    Returns
    -------
    list of pathlib.Path
        ``[out_dir / "<stem>.h", out_dir / "<stem>_geometry.h"]``.

    Examples
    --------
    >>> import tempfile
    >>> from pendubot.robust_design import BOX_ROBOTS, robust_design
    >>> two = robust_design(robots=BOX_ROBOTS[:2])  # 2 of its 27 robots
    >>> with tempfile.TemporaryDirectory() as d:
    ...     paths = write_delay_header(d, design=two, stem="two_robots")
    ...     text, geo = paths[0].read_text(), paths[1].read_text()
    >>> [p.name for p in paths], "#define CERT_NX 10" in text, "CERT_LOOKAHEAD 0.2f" in geo
    (['two_robots.h', 'two_robots_geometry.h'], True, True)
    """
    if design is None:
        from .robust_design import robust_design

        design = robust_design()
    out = _out_dir(out_dir)
    if not isinstance(stem, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", stem):
        raise tstoolbox.InvalidInputError(
            f"stem must be a file name stem of letters, digits and '_'; received {stem!r}.")
    base = getattr(getattr(design, "controller", None), "base", None)
    given = getattr(design, "K", None)
    K = None if given is None else np.asarray(given, dtype=float)
    if base is None or K is None or K.shape != (2, 2, 10) or getattr(design, "delay", None) is None:
        raise tstoolbox.InvalidInputError(
            "design must be a DelayDesign (pendubot.delay_design: delay_design, box_delay_design, "
            "box_pdlf_design) with gains K of shape (2, 2, 10) on xi = (z, u[k-1]) and a "
            f"DelayedController; received {type(design).__name__}"
            + (f" with K of shape {K.shape}" if K is not None else "") + ".")
    Ts = float(base.model.dt)
    if abs(float(design.delay) - Ts) > 1e-9 * Ts:
        raise tstoolbox.InvalidInputError(
            f"design.delay must be one sample (Ts = {Ts:g} s): the firmware step keeps one "
            f"previous command; received {float(design.delay):g} s.")
    model, n_models, unscheduled = _delay_header_model(design)
    header = tstoolbox.export_c_header(model, K, out / f"{stem}.h", CERT_PREFIX,
                                       design_info=_DelayInfo(design, n_models, unscheduled))
    geo = _write_geometry(out / f"{stem}_geometry.h", "a delayed design's", base.params,
                          base.lookahead, base.heading_rate_max,
                          f"\n * Its gains: {stem}.h (prefix cert, on xi = (z, u[k-1])).",
                          delayed=True)
    return [header, geo]
