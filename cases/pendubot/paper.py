"""The numbers printed in the paper, and their comparison with ours.

The text extraction of the article lost every minus sign, so only **magnitudes** survive for
the gains K1…K4 and the matrix S. They are transcribed here exactly as extracted.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .model import STATE_NAMES

__all__ = [
    "PAPER_K_MAGNITUDE",
    "PAPER_S_MAGNITUDE",
    "GainComparison",
    "compare_gains",
    "paper_gains_signed",
    "paper_omega_path",
]

_K14 = [[5, 60, 7902, 17945, 55, 3, 201, 3760], [60, 5, 7902, 17945, 3, 55, 201, 3760]]
_K23 = [[60, 5, 7902, 17945, 55, 3, 201, 3760], [5, 60, 7902, 17945, 3, 55, 201, 3760]]
#: |K_i| as printed (vertex order h1…h4; rows: α_R, α_L; columns: x, y, θ1, θ2, ω_R, ω_L, ω1,
#: ω2). K2 and K3 have the x, y columns swapped with respect to K1 and K4; the wheel columns not.
PAPER_K_MAGNITUDE = np.array([_K14, _K23, _K23, _K14], dtype=float)
PAPER_K_MAGNITUDE.setflags(write=False)

_S_LOWER = [
    [0.0099],
    [0.0000, 0.0099],
    [0.0000, 0.0000, 0.6949],
    [0.0000, 0.0000, 1.6826, 6.7423],
    [0.0000, 0.0000, 0.0031, 0.0188, 0.0002],
    [0.0000, 0.0000, 0.0031, 0.0188, 0.0001, 0.0002],
    [0.0000, 0.0000, 0.0029, 0.0828, 0.0009, 0.0009, 0.0067],
    [0.0000, 0.0000, 0.3458, 1.3896, 0.0077, 0.0077, 0.0392, 0.5091],
]
#: |S| as printed (symmetric, 4 decimals; signs lost).
PAPER_S_MAGNITUDE = np.zeros((8, 8))
for _i, _row in enumerate(_S_LOWER):
    PAPER_S_MAGNITUDE[_i, : len(_row)] = _row
    PAPER_S_MAGNITUDE[: len(_row), _i] = _row
PAPER_S_MAGNITUDE.setflags(write=False)


@dataclass(frozen=True, eq=False)
class GainComparison:
    """Our gains against the paper's magnitudes.

    Attributes
    ----------
    ours : array (4, 2, 8)
        Our K (u = Σ h_j K_j x).
    paper : array (4, 2, 8)
        The paper's |K|.
    ratio : array (4, 2, 8)
        ``|ours| / paper``.
    pattern_match : bool
        Whether, in every row, the ordering of |gains| between the paired columns (x vs y,
        ω_R vs ω_L) is the paper's (which entry is the large one).
    """

    ours: np.ndarray
    paper: np.ndarray
    ratio: np.ndarray
    pattern_match: bool

    def __repr__(self) -> str:
        return (
            f"GainComparison(pattern_match={self.pattern_match}, |ours|/|paper| per column "
            f"(vertex 1, row 1) = {np.round(self.ratio[0, 0], 2).tolist()})"
        )

    def markdown(self) -> str:
        """A markdown table, one line per vertex and input."""
        head = "| vertex | input | " + " | ".join(STATE_NAMES) + " |"
        sep = "|" + "---|" * (2 + len(STATE_NAMES))
        lines = [head, sep]
        for i in range(self.ours.shape[0]):
            for j, name in enumerate(("alpha_R", "alpha_L")):
                cells = [
                    f"{self.ours[i, j, k]:+.4g} ({self.paper[i, j, k]:g})"
                    for k in range(self.ours.shape[2])
                ]
                lines.append(f"| K{i + 1} | {name} | " + " | ".join(cells) + " |")
        return "\n".join(lines)


def compare_gains(K: Any) -> GainComparison:
    """Compare gains ``K`` (4, 2, 8) with `PAPER_K_MAGNITUDE`.

    Examples
    --------
    >>> import numpy as np
    >>> c = compare_gains(-PAPER_K_MAGNITUDE)
    >>> c.pattern_match, float(c.ratio.max())
    (True, 1.0)
    """
    K = np.asarray(K, dtype=float)
    ratio = np.abs(K) / PAPER_K_MAGNITUDE
    ok = True
    for a, b in ((0, 1), (4, 5)):
        ok &= bool(np.all((np.abs(K[..., a]) > np.abs(K[..., b])) == (PAPER_K_MAGNITUDE[..., a] > PAPER_K_MAGNITUDE[..., b])))
    return GainComparison(K, PAPER_K_MAGNITUDE, ratio, ok)


def paper_gains_signed(K: Any) -> np.ndarray:
    """The paper's |K| with the signs of ``K`` (ours): the only way to run the printed gains.

    Examples
    --------
    >>> import numpy as np
    >>> paper_gains_signed(-np.ones((4, 2, 8)))[0, 0, :4].tolist()
    [-5.0, -60.0, -7902.0, -17945.0]
    """
    K = np.asarray(K, dtype=float)
    if K.shape != PAPER_K_MAGNITUDE.shape:
        from tstoolbox.errors import InvalidInputError

        raise InvalidInputError(f"K must have shape (4, 2, 8); received {K.shape}.")
    return np.sign(K) * PAPER_K_MAGNITUDE


def paper_omega_path(
    t: Any, *, amplitude_x: float = 1.0, amplitude_y: float = 0.5, Omega: float = 2 * np.pi / 60,
    omega_power: int = 3,
) -> np.ndarray:
    """Appendix A's ω_path *as extracted* (no sign, ``Ω**omega_power``), for the errata.

    ``4 Θx Θy Ω³ (3 sin Ωt − 2 sin³ Ωt) / (Θx² cos 2Ωt + Θx² + 8 Θy² cos² 2Ωt)`` reads as
    printed with ``omega_power=3``; ``omega_power=1`` is the reading with the right units
    (it equals −dθ_path/dt; see [`pendubot.lemniscate`][pendubot.lemniscate]).

    Examples
    --------
    >>> import numpy as np
    >>> from pendubot import lemniscate
    >>> t = np.linspace(0, 60, 7)
    >>> bool(np.allclose(paper_omega_path(t, omega_power=1), -lemniscate(t).omega))
    True
    """
    t = np.asarray(t, dtype=float)
    W, ax, ay = Omega, amplitude_x, amplitude_y
    s = np.sin(W * t)
    c2 = np.cos(2 * W * t)
    return 4 * ax * ay * W**omega_power * (3 * s - 2 * s**3) / (ax**2 * c2 + ax**2 + 8 * ay**2 * c2**2)
