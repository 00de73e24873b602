"""Designs, test vectors and the exact Python law for the C-export tests (shared helpers)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cbuild
import numpy as np

import tstoolbox
from tstoolbox import TSModel

ROOT = Path(__file__).resolve().parents[2]
FIRMWARE = ROOT / "cases" / "pendubot" / "firmware"
COMMITTED_HEADER = FIRMWARE / "pdc_pendubot.h"
ARM_TOOLS = ("arm-none-eabi-gcc", "arm-none-eabi-size", "qemu-system-arm")
INSTALL_HINT = (
    "apt-get install -y --no-install-recommends gcc-arm-none-eabi libnewlib-arm-none-eabi "
    "qemu-system-arm (.ci/run does this)"
)


def paper_design_function() -> Any:
    """``pendubot.paper_design`` if the pendubot package provides it, else ``None``."""
    try:
        import pendubot
    except ImportError:
        return None
    fn = getattr(pendubot, "paper_design", None)
    if fn is None:
        try:
            from pendubot.design import paper_design as fn
        except ImportError:
            return None
    return fn


@dataclass(frozen=True)
class Design:
    """A PDC design to export: model, vertex gains, provenance, C prefix."""

    name: str
    model: TSModel
    K: np.ndarray
    prefix: str
    design_info: Any = None


def pendubot_standin() -> Design:
    """The paper's recipe by hand: discrete TS model (12) + per-vertex dlqr with (Q, R)."""
    import control
    from pendubot import discrete_ts_model

    model = discrete_ts_model()
    Q = np.diag([50.0, 50.0, 70.0, 150.0, 40.0, 40.0, 150.0, 150.0])
    R = np.diag([0.005, 0.005])
    K = np.stack([-control.dlqr(model.A[i], model.B[i], Q, R)[0] for i in range(4)])
    return Design("pendubot-standin", model, K, "pdc", {"method": "per-vertex dlqr (stand-in)"})


def exact_law(design: Design, x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Python PDC law in float64 and the error scale Σ_j (Σ_i h_i |K_i|)_kj |x_j|."""
    h = design.model.memberships(z, tol=1e-6)
    u = np.einsum("nv,vkj,nj->nk", h, design.K, x)
    scale = np.einsum("nv,vkj,nj->nk", h, np.abs(design.K), np.abs(x))
    return u, scale


def pendubot_vectors(design: Design, seed: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """States and premises z = (cos θ3, sin θ3): random and special headings, and box points."""
    rng = np.random.default_rng(seed)
    scale = np.array([0.5, 0.5, 0.17, 0.17, 5.0, 5.0, 2.0, 2.0])
    theta = np.concatenate([rng.uniform(-np.pi, np.pi, 500), np.arange(-8, 9) * np.pi / 8])
    z_theta = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    z_box = np.vstack([rng.uniform(-1.0, 1.0, (150, 2)), [[-1, -1], [-1, 1], [1, -1], [1, 1]]])
    z = np.vstack([z_theta, z_box, np.tile([[0.6, -0.8]], (8, 1))])
    x = rng.normal(size=(len(z), 8)) * scale
    x[-8:] = np.eye(8) * scale  # one state at a time
    return x, z


def generic_vectors(design: Design, seed: int = 6) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    lo = np.array([p.lo for p in design.model.premises])
    hi = np.array([p.hi for p in design.model.premises])
    corners = np.where(tstoolbox.vertex_bits(3) == 1, hi, lo)
    z = np.vstack([rng.uniform(lo, hi, (300, 3)), corners])
    x = rng.normal(size=(len(z), design.model.n_states))
    return x, z


@dataclass(frozen=True)
class Case:
    """A header on disk with its float32 test vectors and the exact Python law at them."""

    design: Design
    header: Path
    vectors: Path
    x: np.ndarray  # float32 values the C code receives, as float64
    z: np.ndarray
    u_exact: np.ndarray
    scale: np.ndarray


def make_case(design: Design, header: Path, work: Path, x: np.ndarray, z: np.ndarray) -> Case:
    x32, z32 = cbuild.write_vectors(work / f"vectors_{design.name}.h", x, z)
    xd, zd = x32.astype(float), z32.astype(float)
    u, scale = exact_law(design, xd, zd)
    return Case(design, header, work / f"vectors_{design.name}.h", xd, zd, u, scale)


