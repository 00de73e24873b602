"""The theorems, one per module, each on the engine and the blocks (tests/test_layers.py).

This is the **registration**: one line per theorem, importing the names meant for the top
level — its front ends and its ``Design`` — and nothing else has to list them:
``tstoolbox.lmi`` and ``tstoolbox`` star-import this package, and their ``__all__`` are built
from the imports (`tstoolbox._exports.public_names`). tests/test_exports.py checks that every
front end and ``Design`` of a theorem module is registered, and simulates a registration.

``__all__`` is built at run time and assigned through ``globals()`` on purpose: static tools
(mypy, the docs' griffe) then see a module with no ``__all__``, whose ``from … import *`` gives
every public name it imports — which is how they see the registered names in ``tstoolbox.lmi``
and ``tstoolbox``. A computed ``__all__ = …`` would give them none.
"""

# ruff: noqa: F401  (every import is a registration: a re-export)
from __future__ import annotations

from ..._exports import public_names as _public_names
from .decay import DecayRateDesign, max_decay_rate, min_disk_radius
from .descriptor import DescriptorPDCDesign, descriptor_pdc_synthesis, verify_descriptor_pdc
from .descriptor_nonpdc import (
    DescriptorNonPDCDesign,
    descriptor_nonpdc_law,
    descriptor_nonpdc_synthesis,
)
from .domain import DomainDesign, DomainOfAttraction, domain_of_attraction, domain_synthesis
from .fuzzy_lyapunov import FuzzyLyapunovDesign, fuzzy_lyapunov_synthesis
from .guaranteed_cost import GuaranteedCostDesign, guaranteed_cost_synthesis
from .hinf import HinfDesign, hinf_analysis, hinf_synthesis
from .lqr_verify import LQRVerifyDesign, lqr_then_verify
from .nonquadratic import NonQuadraticDesign, nonquadratic_synthesis
from .norm_bounded import NormBounded, NormBoundedDesign, norm_bounded_pdc_synthesis
from .observer import ObserverDesign, observer_synthesis
from .observer_estimated import (
    EstimatedObserverDesign,
    EstimatedOutputFeedbackDesign,
    estimated_observer_synthesis,
    estimated_output_feedback_synthesis,
)
from .observer_verify import ObserverVerification, verify_observer
from .output_feedback import OutputFeedbackDesign, output_feedback_synthesis
from .pdc import PDCDesign, pdc_synthesis
from .robust_pdc import RobustPDCDesign, robust_pdc_synthesis
from .robust_pdlf import RobustPDLFDesign, robust_pdlf_synthesis
from .sampled import (
    MaxSampleTime,
    SampledDesign,
    max_sample_time,
    sampled_pdc_synthesis,
    verify_sampled,
)
from .saturation import SaturatingDomain, saturating_domain
from .stability import quadratic_stability
from .static_output import StaticOutputFeedbackDesign, static_output_feedback_synthesis
from .tradeoff import Tradeoff, tradeoff
from .verify import verify_many, verify_pdc

globals()["__all__"] = _public_names(globals(), __name__)  # (module docstring: not `__all__ =`)
