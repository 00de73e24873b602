"""The margin (or decay rate) a PDC design can certify against its gain bound (issue 29 item 1).

A bound ``‖K_i‖₂ ≤ k̄`` (``max_gain=k̄``: ``X ⪰ I`` and ``[[k̄ I, M_i], [M_iᵀ, k̄ I]] ⪰ 0``,
Tanaka & Wang, *Fuzzy Control Systems Design and Analysis*, Wiley 2001, §3.5) shrinks the set
of certifiable designs as ``k̄`` decreases, so the best certified measure is monotone in
``k̄``: a certificate at ``k̄`` is one at every ``k̄' > k̄`` (the same decision matrices).
[tradeoff][tstoolbox.tradeoff] computes one certified design per value of ``k̄``:

* ``measure="margin"``: [pdc_synthesis][tstoolbox.pdc_synthesis] with ``max_gain=k̄`` and
  ``objective="margin"`` (the solver maximizes the relative margin of the strict LMIs; the
  certified margin of the returned certificate is the point);
* ``measure="decay_rate"``: [max_decay_rate][tstoolbox.max_decay_rate] with
  ``synthesis={"max_gain": k̄}`` (the largest certified decay rate α; discrete models
  ``α = −ln ρ / dt``).

Each point is a checked certificate (or a checked "infeasible", the point's value ``nan``);
``plot()`` draws the curve so that a user picks a point — a gain bound whose margin or decay
rate is enough — and designs with ``max_gain=`` there.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._validation import as_finite_array
from ...errors import InvalidInputError
from ...model.regions import Region
from ...model.tsmodel import TSModel
from ..engine.design import Design, front_end
from ..engine.inputs import check_model
from ..engine.options import SolveOptions, merge_options
from .decay import max_decay_rate
from .pdc import pdc_synthesis

__all__ = ["Tradeoff", "tradeoff"]

MEASURES = ("margin", "decay_rate")


@dataclass(frozen=True, repr=False)
class Tradeoff(Design):
    """Result of [tradeoff][tstoolbox.tradeoff]: one certified design per gain bound.

    Attributes
    ----------
    measure : {"margin", "decay_rate"}
    gain_bounds : array (p,)
        The bounds ``k̄`` asked for (increasing).
    values : array (p,)
        The certified measure at each bound (``nan`` where nothing is certified).
    gain_norms : array (p,)
        ``max_i ‖K_i‖₂`` of each point's design (``nan`` where none).
    statuses : tuple of str
        Each point's verdict.
    designs : tuple
        Each point's [PDCDesign][tstoolbox.PDCDesign] (``"margin"``) or
        [DecayRateDesign][tstoolbox.DecayRateDesign] (``"decay_rate"``).
    total_time : float
    """

    measure: str
    gain_bounds: np.ndarray
    values: np.ndarray
    gain_norms: np.ndarray
    statuses: tuple[str, ...]
    designs: tuple[Any, ...]
    total_time: float

    _repr_fields = ("measure",)

    @property
    def status(self) -> str:
        """``"feasible"`` when some point is certified, else the last point's verdict."""
        return "feasible" if "feasible" in self.statuses else self.statuses[-1]

    def _summary_lines(self) -> list[str]:
        """One line per point.

        Examples
        --------
        >>> import numpy as np
        >>> import tstoolbox as ts
        >>> m = ts.TSModel.from_vertices([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]],
        ...                              [[0.0], [1.0]])
        >>> print(ts.tradeoff(m, values=[5.0, 50.0]).summary())  # doctest: +ELLIPSIS
        tradeoff: certified margin against the gain bound k̄ (‖K_i‖₂ ≤ k̄), 2 points
          k̄ = 5: feasible, margin ..., max ‖K_i‖ ...
          k̄ = 50: feasible, margin ..., max ‖K_i‖ ...
        """
        what = "margin" if self.measure == "margin" else "decay rate α"
        lines = [f"tradeoff: certified {what} against the gain bound k̄ (‖K_i‖₂ ≤ k̄), "
                 f"{len(self.gain_bounds)} points"]
        for k, v, g, s in zip(self.gain_bounds, self.values, self.gain_norms, self.statuses,
                              strict=True):
            more = f", {self.measure.replace('_', ' ')} {v:.4g}, max ‖K_i‖ {g:.4g}" if (
                s == "feasible") else ""
            lines.append(f"  k̄ = {k:.4g}: {s}{more}")
        return lines

    def plot(self, ax: Any = None) -> Any:
        """Draw the certified measure against ``k̄`` (log axis); matplotlib is imported here.

        Returns
        -------
        matplotlib.axes.Axes
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        ok = np.isfinite(self.values)
        ax.plot(self.gain_bounds[ok], self.values[ok], "o-", label="certified")
        bad = self.gain_bounds[~ok]
        if bad.size:
            ax.plot(bad, np.zeros_like(bad), "x", color="C3", label="not certified")
        ax.set_xscale("log")
        ax.set_xlabel("gain bound k̄ (‖K_i‖₂ ≤ k̄)")
        ax.set_ylabel("certified margin" if self.measure == "margin"
                      else "certified decay rate α")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        return ax


def _check_values(values: Any) -> np.ndarray:
    v = as_finite_array(values, "values").astype(float).ravel()
    if v.size == 0 or np.any(v <= 0):
        raise InvalidInputError(f"values must be a non-empty sequence of gain bounds > 0; "
                                f"received {values!r}.")
    return np.sort(v)


@front_end
def tradeoff(
    model: TSModel,
    region: Region | None = None,
    relaxation: Any = "tanaka-wang",
    *,
    values: Any,
    measure: str = "margin",
    synthesis: dict[str, Any] | None = None,
    rtol: float = 1e-2,
    options: SolveOptions | None = None,
    **solve_options: Any,
) -> Tradeoff:
    """Trace the certified margin (or decay rate) of a PDC design against its gain bound.

    One certified design per ``k̄`` in ``values`` (module docstring): ``measure="margin"``
    runs ``pdc_synthesis(model, region, relaxation, max_gain=k̄, objective="margin")``,
    ``measure="decay_rate"`` runs ``max_decay_rate(model, region=region,
    relaxation=relaxation, synthesis={"max_gain": k̄, **synthesis}, rtol=rtol)``.

    Parameters
    ----------
    model : TSModel
    region : Region, optional
        Pole region kept at every point.
    relaxation : {"tanaka-wang", "tuan", "polya", "liu-zhang", "none"} or Relaxation
    values : sequence of float
        The gain bounds ``k̄ > 0`` (sorted increasing in the result).
    measure : {"margin", "decay_rate"}
    synthesis : dict, optional
        Further [pdc_synthesis][tstoolbox.pdc_synthesis] options (``x0``, ``input_bound`` …).
    rtol : float
        With ``"decay_rate"``: the relative width of each bracket.
    options : SolveOptions, optional
    **solve_options
        Shorthands for [SolveOptions][tstoolbox.SolveOptions] fields; anything else is refused.

    Returns
    -------
    Tradeoff

    Examples
    --------
    >>> import tstoolbox as ts
    >>> m = ts.TSModel.from_vertices([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [2.0, 0.0]]],
    ...                              [[0.0], [1.0]])
    >>> t = ts.tradeoff(m, values=[5.0, 50.0], measure="decay_rate")
    >>> bool(t.values[1] >= t.values[0] > 0), t.statuses
    (True, ('feasible', 'feasible'))
    """
    t0 = time.perf_counter()
    opts = merge_options(tradeoff, options, solve_options)
    model = check_model(model)
    ks = _check_values(values)
    if measure not in MEASURES:
        raise InvalidInputError(f"measure must be one of {MEASURES}; received {measure!r}.")
    if synthesis is not None and not isinstance(synthesis, dict):
        raise InvalidInputError(f"synthesis must be a dict of pdc_synthesis options; received "
                                f"{type(synthesis).__name__}.")
    synth = dict(synthesis or {})
    bad = {"max_gain", "objective", "region", "relaxation", "sample_time"} & set(synth)
    if bad:
        raise InvalidInputError(f"synthesis must not set {sorted(bad)} (tradeoff sets the gain "
                                "bound itself; region and relaxation are its own arguments).")
    designs: list[Any] = []
    vals, norms = [], []
    for k in ks:
        if measure == "margin":
            d: Any = pdc_synthesis(model, region, relaxation, max_gain=float(k),
                                   objective="margin", options=opts, **synth)
            ok = d.status == "feasible"
            vals.append(d.certificate.certified_margin if ok else np.nan)
            gains = d.K if ok else None
        else:
            d = max_decay_rate(model, region=region, relaxation=relaxation, rtol=rtol,
                               synthesis={**synth, "max_gain": float(k)}, options=opts)
            ok = d.status == "feasible"
            vals.append(d.decay_rate if ok else np.nan)
            gains = d.K if ok else None
        norms.append(np.nan if gains is None
                     else float(np.linalg.norm(np.asarray(gains), 2, axis=(1, 2)).max()))
        designs.append(d)
    return Tradeoff(measure=measure, gain_bounds=ks, values=np.asarray(vals, dtype=float),
                    gain_norms=np.asarray(norms), statuses=tuple(d.status for d in designs),
                    designs=tuple(designs), total_time=time.perf_counter() - t0)

