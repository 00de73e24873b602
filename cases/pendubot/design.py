"""The paper's design, reproduced: TS model → ZOH (10 ms) → LQR per vertex → stability test.

``paper_design()`` runs [`tstoolbox.lqr_then_verify`][tstoolbox.lqr_then_verify] on the discrete TS
model with the paper's Q, R and Δr = 0.0005 and adds the facts needed to read the result honestly:

- the box [−1, 1]² of ρ = (cos θ3, sin θ3) contains ρ = (0, 0), where the x, y rows of the
  model vanish: x and y are then uncontrollable integrators (eigenvalue exactly 1 of every
  closed loop, whatever the gains). No common Lyapunov function with radius < 1 can exist, so
  the best a radius-(1+Δr) certificate proves is ``‖x_k‖ ≤ c (1+Δr)^k ‖x_0‖`` — a bound on the
  *growth* (≤ 5 %/s at Δr = 5·10⁻⁴, Ts = 10 ms), not asymptotic stability;
- on the physical circle cos² + sin² = 1 the frozen closed loops are Schur, but the slowest
  mode (the lateral motion, which only the 1 mm offset P of the displaced point controls) has
  modulus 1 − 2·10⁻⁶ per step;
- after ZOH the discrete input matrices H_i differ between vertices (the paper assumes one H),
  so the pairwise (Tanaka–Wang) conditions are used, as
  [`tstoolbox.verify_pdc`][tstoolbox.verify_pdc] decides.

Numerical conditioning: the states span six orders of magnitude in the LMI (x, y in m with
gains ~6, pitch angles with gains ~10⁴), which leaves the LMI margins near the solver's
accuracy. We therefore verify in scaled coordinates ``x = T x̃`` with
``T = diag(sqrt(diag(P_1⁻¹)))`` (P_1 the LQR Riccati solution at vertex 1). Eigenvalues,
LQR gains (``K = K̃ T⁻¹`` with ``Q̃ = Tᵀ Q T``) and LMI feasibility are invariant under this
similarity; the certificate is mapped back (``X = T X̃ Tᵀ``) and re-checked in numpy in the
original coordinates (`PaperDesign.lmi_check`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np

import tstoolbox
from tstoolbox import TSModel

from .mass_matrix import _check_params
from .model import discrete_ts_model
from .parameters import Parameters

__all__ = [
    "PAPER_DELTA_R",
    "PAPER_Q",
    "PAPER_R",
    "PAPER_TS",
    "BodyFrameDesign",
    "PaperDesign",
    "RadiusRecheck",
    "body_frame_design",
    "closed_loop_matrix",
    "paper_design",
]

PAPER_Q = np.diag([50.0, 50.0, 70.0, 150.0, 40.0, 40.0, 150.0, 150.0])
PAPER_R = np.diag([0.005, 0.005])
PAPER_TS = 0.01
PAPER_DELTA_R = 5e-4
for _a in (PAPER_Q, PAPER_R):
    _a.setflags(write=False)


@dataclass(frozen=True)
class RadiusRecheck:
    """Independent numpy re-check of the verification LMIs in the original coordinates.

    (Named so as not to be confused with the toolbox's per-LMI
    [tstoolbox.LMICheck][tstoolbox.LMICheck], which every certificate carries; this one
    re-derives the disk condition through a norm, without the certificate's code.)

    Each condition ``Υ(G) = [[−ρX, GX], [(GX)ᵀ, −ρX]] ≺ 0`` (for ``G = G_ii`` and
    ``G = (G_ij + G_ji)/2``, ``G_ij = A_i + B_i K_j``) is, by a Schur complement and the
    congruence ``X^{-1/2}``, equivalent to ``‖X^{-1/2} G X^{1/2}‖₂ < ρ``. ``max_gain`` is the
    largest of these norms (how much the closed loop can stretch ``V = xᵀX⁻¹x`` per step, as a
    factor on ``√V``); the certificate holds when ``max_gain < radius``.
    """

    radius: float
    n_conditions: int
    max_gain: float
    margin: float
    x_min_eig: float
    x_cond: float
    holds: bool


@dataclass(frozen=True, eq=False)
class PaperDesign:
    """Result of [`paper_design`][pendubot.paper_design] (read-only arrays).

    Attributes
    ----------
    K : array (4, 2, 8)
        Vertex gains, paper's vertex order, ``u = Σ_j h_j(ρ) K_j x`` (= −K_dlqr,j).
    model : TSModel
        The discrete TS model at ``Ts`` (10 ms), original coordinates.
    certificate : tstoolbox Certificate
        The toolbox's verification certificate at radius ``1 + delta_r`` (computed in the scaled
        coordinates, see the module docstring; ``X`` below is in original coordinates).
    X : array (8, 8)
        The Lyapunov-type matrix (the paper's S) in original coordinates: ``X = T X̃ Tᵀ``.
    scaling : array (8,)
        Diagonal of ``T``.
    lmi_check : RadiusRecheck
        Our numpy re-check of the LMIs with ``X``.
    radius, min_radius : float
        ``1 + delta_r`` and the smallest radius certified by bisection.
    status : str
        The certificate's status at ``radius``.
    asymptotically_stable : bool
        Whether a radius below 1 was certified (never, for this model: see ρ = 0).
    vertex_spectral_radius : array (4,)
        Spectral radius of ``G_i + H_i K_i``.
    box_spectral_radius, circle_spectral_radius : float
        Largest spectral radius of the frozen PDC closed loop over a grid of the box [−1, 1]²
        and over the physical circle ρ = (cos θ3, sin θ3).
    ctrb_rank_origin, ctrb_rank_circle : int
        Rank of ``ctrb`` of the blended discrete model at ρ = (0, 0) and the smallest rank on
        the circle (8 = controllable).
    lqr : tstoolbox LQRVerifyDesign
        The raw toolbox result (scaled coordinates).
    """

    params: Parameters
    Ts: float
    Q: np.ndarray
    R: np.ndarray
    delta_r: float
    K: np.ndarray
    model: TSModel
    certificate: Any = field(repr=False)
    X: np.ndarray = field(repr=False)
    scaling: np.ndarray = field(repr=False)
    lmi_check: RadiusRecheck = field(repr=False)
    radius: float = 0.0
    min_radius: float = 0.0
    status: str = ""
    asymptotically_stable: bool = False
    vertex_spectral_radius: np.ndarray | None = field(default=None, repr=False)
    box_spectral_radius: float = 0.0
    circle_spectral_radius: float = 0.0
    ctrb_rank_origin: int = 0
    ctrb_rank_circle: int = 0
    lqr: Any = field(default=None, repr=False)

    def __repr__(self) -> str:
        return (
            f"PaperDesign(Ts={self.Ts:g}, status={self.status!r} at radius {self.radius:g}, "
            f"min_radius={self.min_radius:.6f}, asymptotically_stable={self.asymptotically_stable}, "
            f"numpy re-check {'holds' if self.lmi_check.holds else 'FAILS'}, "
            f"max spectral radius: box {self.box_spectral_radius:.7f}, "
            f"circle {self.circle_spectral_radius:.7f})"
        )

    def closed_loop(self, theta3: Any = None, rho: Any = None) -> np.ndarray:
        """Frozen closed-loop matrices ``A(ρ) + B(ρ) K(ρ)`` at headings or premise points."""
        return closed_loop_matrix(self.model, self.K, theta3=theta3, rho=rho)

    def summary(self) -> str:
        """A few lines for the CLI."""
        c = self.lmi_check
        return "\n".join(
            [
                f"LQR (Q = diag({', '.join(f'{q:g}' for q in np.diag(self.Q))}), "
                f"R = diag({', '.join(f'{q:g}' for q in np.diag(self.R))})) at the "
                f"4 vertices of the ZOH TS model (Ts = {self.Ts * 1e3:g} ms).",
                f"Verification on Disk(0, {self.radius:g}) ({self.certificate.conditions} "
                f"conditions): {self.status}; numpy re-check: max ||X^-1/2 G X^1/2|| = "
                f"{c.max_gain:.6f} < {c.radius:g}: {'holds' if c.holds else 'FAILS'}.",
                f"Smallest certified radius: {self.min_radius:.6f} (>= 1: growth bound only, "
                "NOT asymptotic stability).",
                f"Spectral radius of the frozen closed loop: vertices "
                f"{np.array2string(np.asarray(self.vertex_spectral_radius), precision=7)}, max over the box "
                f"{self.box_spectral_radius:.7f} (=1 at rho=(0,0)), max over the circle "
                f"{self.circle_spectral_radius:.7f}.",
                f"ctrb rank at rho=(0,0): {self.ctrb_rank_origin}/8 (x, y uncontrollable); "
                f"on the circle: {self.ctrb_rank_circle}/8.",
            ]
        )


def closed_loop_matrix(
    model: TSModel, K: np.ndarray, *, theta3: Any = None, rho: Any = None
) -> np.ndarray:
    """``Σ_i Σ_j h_i h_j (A_i + B_i K_j)`` at headings ``theta3`` or premise points ``rho``.

    Examples
    --------
    >>> import numpy as np
    >>> from pendubot import discrete_ts_model
    >>> m = discrete_ts_model()
    >>> closed_loop_matrix(m, np.zeros((4, 2, 8)), theta3=np.zeros(3)).shape
    (3, 8, 8)
    """
    if (theta3 is None) == (rho is None):
        raise tstoolbox.InvalidInputError("give exactly one of theta3 or rho.")
    if theta3 is not None:
        t = np.asarray(theta3, dtype=float)
        rho = np.stack([np.cos(t), np.sin(t)], axis=-1)
    h = model.memberships(rho)
    A, B = model.blend_weights(h)
    Kb = np.tensordot(h, np.asarray(K, float), axes=(-1, 0))
    return A + B @ Kb


def _lmi_check(model: TSModel, K: np.ndarray, X: np.ndarray, radius: float) -> RadiusRecheck:
    r = model.n_vertices
    G = model.A[:, None] + model.B[:, None] @ K[None, :]  # G[i, j] = A_i + B_i K_j
    mats = np.stack(
        [G[i, i] for i in range(r)]
        + [0.5 * (G[i, j] + G[j, i]) for i in range(r) for j in range(i + 1, r)]
    )
    ev, V = np.linalg.eigh(0.5 * (X + X.T))
    if not np.all(np.isfinite(ev)) or ev.min() <= 0:
        return RadiusRecheck(float(radius), len(mats), np.inf, -np.inf, float(ev.min()), np.inf, False)
    Xh = (V * np.sqrt(ev)) @ V.T
    Xmh = (V / np.sqrt(ev)) @ V.T
    gains = np.linalg.norm(Xmh @ mats @ Xh, ord=2, axis=(-2, -1))
    g = float(gains.max())
    return RadiusRecheck(
        radius=float(radius), n_conditions=len(mats), max_gain=g, margin=float(radius - g),
        x_min_eig=float(ev.min()), x_cond=float(ev.max() / ev.min()), holds=bool(g < radius),
    )


def paper_design(
    params: Parameters | None = None,
    *,
    Ts: float = PAPER_TS,
    Q: Any = PAPER_Q,
    R: Any = PAPER_R,
    delta_r: float = PAPER_DELTA_R,
    radius_tol: float = 1e-4,
) -> PaperDesign:
    """The paper's LQR-then-verify design with our model (Table 2 by default).

    Parameters
    ----------
    params : Parameters, optional
    Ts : float
        Sample time [s] (10 ms).
    Q, R : array
        LQR weights (the paper's diag(50, 50, 70, 150, 40, 40, 150, 150) and diag(0.005, 0.005)).
    delta_r : float
        Radius increment of the verification disk (0.0005).
    radius_tol : float
        Bracket width of the smallest-radius bisection.

    Examples
    --------
    >>> d = paper_design()
    >>> d.K.shape, d.status, d.asymptotically_stable
    ((4, 2, 8), 'feasible', False)
    >>> d.ctrb_rank_origin, d.ctrb_rank_circle
    (6, 8)
    """
    p = _check_params(params)
    model = discrete_ts_model(p, Ts)
    Q = np.asarray(Q, dtype=float)
    R = np.asarray(R, dtype=float)
    # Scaling from the Riccati solution at vertex 1 (see the module docstring).
    _, P1, _ = control.dlqr(model.A[0], model.B[0], Q, R, method="scipy")
    t = np.sqrt(np.diag(np.linalg.inv(P1)))
    T, Ti = np.diag(t), np.diag(1.0 / t)
    scaled = model.replace(A=Ti @ model.A @ T, B=Ti @ model.B, discretization=model.discretization)
    res = tstoolbox.lqr_then_verify(scaled, T @ Q @ T, R, delta_r=delta_r, radius_tol=radius_tol)
    K = np.asarray(res.K) @ Ti
    cert = res.certificate
    X = T @ np.asarray(cert.X) @ T if cert.X is not None else np.full((8, 8), np.nan)
    radius = 1.0 + float(delta_r)
    check = _lmi_check(model, K, X, radius)

    cl_v = model.A + model.B @ K
    vsr = np.abs(np.linalg.eigvals(cl_v)).max(axis=-1)
    g = np.linspace(-1.0, 1.0, 41)
    grid = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    box_sr = float(np.abs(np.linalg.eigvals(closed_loop_matrix(model, K, rho=grid))).max())
    th = np.linspace(-np.pi, np.pi, 361)
    circ_sr = float(np.abs(np.linalg.eigvals(closed_loop_matrix(model, K, theta3=th))).max())

    def ctrb_rank(rho: np.ndarray) -> int:
        A, B = model.blend(rho)
        return int(np.linalg.matrix_rank(control.ctrb(A, B)))

    rank0 = ctrb_rank(np.array([0.0, 0.0]))
    rank_c = min(ctrb_rank(np.array([np.cos(a), np.sin(a)])) for a in th[::15])
    for a in (K, X, t, vsr):
        a.setflags(write=False)
    return PaperDesign(
        params=p, Ts=float(Ts), Q=Q, R=R, delta_r=float(delta_r), K=K, model=model,
        certificate=cert, X=X, scaling=t, lmi_check=check, radius=radius,
        min_radius=float(res.min_radius), status=str(res.status),
        asymptotically_stable=bool(res.asymptotically_stable), vertex_spectral_radius=vsr,
        box_spectral_radius=box_sr, circle_spectral_radius=circ_sr, ctrb_rank_origin=rank0,
        ctrb_rank_circle=rank_c, lqr=res,
    )


@dataclass(frozen=True, eq=False)
class BodyFrameDesign:
    """An alternative to the paper's design that *does* prove (local) asymptotic stability.

    Attributes
    ----------
    K0 : array (2, 8)
        LQR gain of the heading-free model (x, y replaced by the body-frame position error).
    K : array (4, 2, 8)
        The same law as PDC vertex gains: ``Σ h_j(ρ) K_j = K0 · blockdiag(R(θ3)ᵀ, I)`` exactly
        for every ρ in the box, hence on the circle.
    model : TSModel
        The discrete TS model the gains are used with (as in
        [`paper_design`][pendubot.paper_design]).
    spectral_radius : float
        Of the closed loop of the heading-free model (< 1).
    P : array (8, 8)
        Its Riccati / Lyapunov matrix (``G0ᵀ P G0 − P ≺ 0``).
    """

    K0: np.ndarray
    K: np.ndarray
    model: TSModel
    spectral_radius: float
    P: np.ndarray = field(repr=False)

    def __repr__(self) -> str:
        return f"BodyFrameDesign(spectral_radius={self.spectral_radius:.7f})"


def body_frame_design(
    params: Parameters | None = None, *, Ts: float = PAPER_TS, Q: Any = PAPER_Q, R: Any = PAPER_R
) -> BodyFrameDesign:
    """Design in the body frame: no premise, an LTI model, a genuine stability proof.

    On the physical circle the kinematic matrix factors as ``J(θ3) = R(θ3) J0`` with the
    rotation ``R(θ3)`` and ``J0 = J(1, 0)``. In the body-frame position error
    ``e_b = R(θ3)ᵀ [x, y]`` the model (12) becomes ``e_b' = J0 [ω_R, ω_L] − θ3' S e_b``
    (``S = [[0, −1], [1, 0]]``): linear time-invariant up to a term quadratic in the state
    (θ3' is proportional to ω_R − ω_L). LQR on the ZOH of this LTI model gives ``K0`` and a
    strictly Schur closed loop, so the origin is *locally asymptotically stable* by Lyapunov's
    indirect method — the obstruction of the paper's design is the box polytope, not the plant.
    The law ``u = K0 blockdiag(R(θ3)ᵀ, I) x`` is affine in (cos θ3, sin θ3), so it *is* a PDC
    with vertex gains ``K_j = K0 blockdiag(R_jᵀ, I)``, ``R_j = [[c_j, −s_j], [s_j, c_j]]`` at the
    box corners (c_j, s_j) = (±1, ±1), usable with [`pendubot.PDC`][pendubot.PDC] and the firmware
    as is.

    Examples
    --------
    >>> bf = body_frame_design()
    >>> bool(bf.spectral_radius < 1.0), bf.K.shape
    (True, (4, 2, 8))
    """
    from tstoolbox import zoh

    from .model import linear_model

    p = _check_params(params)
    model = discrete_ts_model(p, Ts)
    A0, B0 = linear_model(p).evaluate(np.array([1.0, 0.0]))
    Ad, Bd = zoh(A0, B0, Ts)
    K, P, E = control.dlqr(Ad, Bd, np.asarray(Q, float), np.asarray(R, float), method="scipy")
    K0 = -np.asarray(K)
    corners = np.where(tstoolbox.vertex_bits(2) == 1, 1.0, -1.0)
    Kv = np.repeat(K0[None], 4, axis=0)
    for j, (c, s) in enumerate(corners):
        Rt = np.array([[c, s], [-s, c]])  # R(θ3)ᵀ with cos → c, sin → s
        Kv[j, :, :2] = K0[:, :2] @ Rt
    for a in (K0, Kv, P):
        a.setflags(write=False)
    return BodyFrameDesign(K0=K0, K=Kv, model=model, spectral_radius=float(np.abs(E).max()), P=np.asarray(P))
