"""LMI analysis and design for TS models: regions, PDC verification and synthesis, LQR-then-verify.

Everything returns a checked [`Certificate`][tstoolbox.Certificate] (see
[`tstoolbox.lmi.engine.certificate`][tstoolbox.lmi.engine.certificate]).

Examples
--------
>>> import numpy as np
>>> import tstoolbox as ts
>>> A = np.array([[[1.0, 0.1], [0.2, 1.0]], [[1.0, 0.1], [-0.1, 1.0]]])
>>> B = np.array([[[0.0], [0.1]], [[0.0], [0.15]]])
>>> model = ts.TSModel.from_vertices(A, B, dt=0.1)
>>> design = ts.pdc_synthesis(model, ts.Disk(0, 0.9))          # gains K_i = M_i X⁻¹
>>> design.status, design.certificate.conditions
('feasible', 'tanaka-wang')
>>> ts.verify_pdc(model, design.K, ts.Disk(0, 0.9)).status      # independent re-check
'feasible'
"""

# ruff: noqa: F401  (every import is a re-export: __all__ is built from them below)
from __future__ import annotations

from .._exports import deprecated_names as _deprecated_names
from .._exports import public_names as _public_names
from .backends import Backend
from .blocks.relaxations import (
    Fang,
    KimLee,
    LiuZhang,
    NoRelaxation,
    Polya,
    Relaxation,
    TanakaIkedaWang,
    TanakaWang,
    Tuan,
    register_relaxation,
)
from .engine.bisect import BisectionResult, bisect_certified
from .engine.certificate import Certificate, DualCheck, LMICheck
from .engine.options import SolveOptions
from .engine.pipeline import Solution, solve_problem
from .engine.problem import Problem, StateData
from .problems.decay import DecayRateDesign, max_decay_rate, min_disk_radius
from .problems.domain import (
    DomainDesign,
    DomainOfAttraction,
    domain_of_attraction,
    domain_synthesis,
)
from .problems.fuzzy_lyapunov import (
    FuzzyLyapunovDesign,
    FuzzyLyapunovProblem,
    fuzzy_lyapunov_synthesis,
)
from .problems.guaranteed_cost import GuaranteedCostDesign, guaranteed_cost_synthesis
from .problems.hinf import HinfDesign, hinf_analysis, hinf_synthesis
from .problems.lqr_verify import LQRVerifyDesign, lqr_then_verify
from .problems.nonquadratic import NonQuadraticDesign, NonQuadraticProblem, nonquadratic_synthesis
from .problems.observer import ObserverDesign, observer_synthesis
from .problems.observer_estimated import (
    EstimatedObserverDesign,
    EstimatedOutputFeedbackDesign,
    estimated_observer_synthesis,
    estimated_output_feedback_synthesis,
)
from .problems.output_feedback import OutputFeedbackDesign, output_feedback_synthesis
from .problems.pdc import PDCDesign, pdc_synthesis
from .problems.robust_pdc import RobustPDCDesign, robust_pdc_synthesis
from .problems.sampled import (
    MaxSampleTime,
    SampledDesign,
    max_sample_time,
    sampled_pdc_synthesis,
    verify_sampled,
)
from .problems.stability import quadratic_stability
from .problems.verify import verify_pdc

__all__ = _public_names(globals(), __name__)
#: old names kept for one release (issue 21: one spelling per concept)
__getattr__ = _deprecated_names(__name__, {
    "NonQuadraticSynthesis": ("NonQuadraticProblem", NonQuadraticProblem),
    "FuzzyLyapunovSynthesis": ("FuzzyLyapunovProblem", FuzzyLyapunovProblem),
    "HinfResult": ("HinfDesign", HinfDesign),
    "DecayRateResult": ("DecayRateDesign", DecayRateDesign),
    "LQRVerifyResult": ("LQRVerifyDesign", LQRVerifyDesign),
})
