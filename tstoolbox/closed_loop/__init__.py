"""The closed-loop floor (issue 21): PDC and observer-based controllers, the closed-loop blocks
(delay, saturation, sensor noise), simulation and plotting. It builds on ``tstoolbox.model``;
``tstoolbox.lmi`` never imports it (tests/test_layers.py)."""

# ruff: noqa: F401  (every import is a re-export: __all__ is built from them below)
from __future__ import annotations

from .._exports import public_names as _public_names
from .blocks import Delay, Saturation, SensorNoise
from .controller import PDCController
from .observer_controller import ObserverController
from .plotting import plot_memberships, plot_trajectories
from .simulate import SimulationResult, simulate

__all__ = _public_names(globals(), __name__)
