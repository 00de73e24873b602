"""The pendubot case study: an inverted pendulum on a two-wheeled self-balancing car.

Reproduces González-Cárdenas et al., *Math. Comput. Appl.* 29(5):83, 2024 with tstoolbox.
Where things live:

- `pendubot.parameters` — Table 2 ([`Parameters`][pendubot.Parameters]);
- `pendubot.mass_matrix` — the 2×2 mass matrix and σ1…σ6 ([`sigmas`][pendubot.sigmas]);
- `pendubot.kinematics` — differential-drive kinematics (4), σ7…σ10;
- `pendubot.plant` — the full nonlinear plant used by every simulation;
- `pendubot.model` — the quasi-LPV model (12) ([`linear_model`][pendubot.linear_model]) and its TS
  forms;
- `pendubot.design` — the paper's LQR-then-verify design ([`paper_design`][pendubot.paper_design]);
- `pendubot.certified` — beyond the paper: a certified PDC in body-frame look-ahead
  coordinates with the heading rate as premise ([`certified_design`][pendubot.certified_design]);
- `pendubot.domain` — a certified domain of attraction with saturating wheels that contains
  the Figure 3 state ([`figure3_domain`][pendubot.figure3_domain]);
- `pendubot.paper` — the numbers printed in the paper, for comparison;
- `pendubot.simulate` — closed-loop simulations (TS model, nonlinear plant, Figure 4 scheme);
- `pendubot.trajectory` — the lemniscate of Appendix A ([`lemniscate`][pendubot.lemniscate]);
- `pendubot.tracking` — 60 s lemniscate tracking on the nonlinear plant;
- `pendubot.robust` — Monte Carlo over random robots (`monte_carlo`);
- `pendubot.robust_design` — gains certified for the robots of the ±15 % box with one sample
  of computation delay ([`robust_design`][pendubot.robust_design.robust_design], the robust
  design of `pendubot all`), for the same robots without delay (`box_design`) and for a box of
  the input gains σ3, σ6 (`sigma_box_design`);
- `pendubot.delay_design` — gains certified with one sample of computation delay for the
  paper's and the reaction-torque pitch rows (the torque-level robot);
- `pendubot.torque` — the torque-level plant (wheels, DC motors, PI speed loops, the motors'
  reaction torque; assumed data) and the designs' margins on it (`torque_margins`);
- `pendubot.figures`, `pendubot.cli` — figures and the ``pendubot`` command.

Conventions: angles θ1 (cart pitch) and θ2 (absolute pendulum angle) are measured from the
upright, positive leaning towards +x of the body; θ3 (heading) is counter-clockwise with
θ3' = (r/w)(ω_R − ω_L); inputs are wheel accelerations α_R, α_L [rad/s²], positive forward;
gains act as u = Σ_j h_j(ρ) K_j x.
"""

from __future__ import annotations

from .certified import (
    ACTUATOR_LIMITS,
    ActuatorLimits,
    CertifiedController,
    CertifiedDesign,
    certified_design,
    certified_lpv,
)
from .controller import PDC
from .delay_design import (
    DelayDesign,
    DelayedController,
    box_delay_design,
    box_pdlf_design,
    delay_design,
)
from .design import (
    PAPER_DELTA_R,
    PAPER_Q,
    PAPER_R,
    PAPER_TS,
    BodyFrameDesign,
    PaperDesign,
    body_frame_design,
    paper_design,
)
from .domain import Figure3Domain, figure3_domain
from .kinematics import kinematic_matrix, kinematic_sigmas, point_velocity, wheel_speeds_for
from .mass_matrix import mass_matrix, sigmas, upright_mass_matrix
from .model import INPUT_NAMES, STATE_NAMES, discrete_ts_model, linear_model, ts_model
from .paper import PAPER_K_MAGNITUDE, PAPER_S_MAGNITUDE, compare_gains
from .parameters import Parameters
from .plant import PLANT_STATE_NAMES, plant_rhs, rk4_hold
from .robust import MonteCarloResult, monte_carlo
from .robust_design import (
    BoxDesign,
    RobustDelayDesign,
    SigmaBoxDesign,
    box_design,
    robust_design,
    sigma_box_design,
)
from .simulate import Realism, Simulation, initial_state, simulate_plant, simulate_ts
from .torque import TorqueMargins, TorquePlant, simulate_torque_plant, torque_margins
from .tracking import TrackingResult, TrackingStats, track_lemniscate
from .trajectory import Lemniscate, lemniscate

__all__ = [
    "ACTUATOR_LIMITS",
    "INPUT_NAMES",
    "PAPER_DELTA_R",
    "PAPER_K_MAGNITUDE",
    "PAPER_Q",
    "PAPER_R",
    "PAPER_S_MAGNITUDE",
    "PAPER_TS",
    "PDC",
    "PLANT_STATE_NAMES",
    "STATE_NAMES",
    "ActuatorLimits",
    "BodyFrameDesign",
    "BoxDesign",
    "CertifiedController",
    "CertifiedDesign",
    "DelayDesign",
    "DelayedController",
    "Figure3Domain",
    "Lemniscate",
    "MonteCarloResult",
    "PaperDesign",
    "Parameters",
    "Realism",
    "RobustDelayDesign",
    "SigmaBoxDesign",
    "Simulation",
    "TorqueMargins",
    "TorquePlant",
    "TrackingResult",
    "TrackingStats",
    "body_frame_design",
    "box_delay_design",
    "box_design",
    "box_pdlf_design",
    "certified_design",
    "certified_lpv",
    "compare_gains",
    "delay_design",
    "discrete_ts_model",
    "figure3_domain",
    "initial_state",
    "kinematic_matrix",
    "kinematic_sigmas",
    "lemniscate",
    "linear_model",
    "mass_matrix",
    "monte_carlo",
    "paper_design",
    "plant_rhs",
    "point_velocity",
    "rk4_hold",
    "robust_design",
    "sigma_box_design",
    "sigmas",
    "simulate_plant",
    "simulate_torque_plant",
    "simulate_ts",
    "torque_margins",
    "track_lemniscate",
    "ts_model",
    "upright_mass_matrix",
    "wheel_speeds_for",
]
