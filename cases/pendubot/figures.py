"""Figures of the case study (matplotlib, PNG): analogues of the paper's Figures 3, 5, 6, 7, A1,
a pole map of the closed-loop vertices against the verification disk, a Monte-Carlo map and an
inner-speed-loop sweep. Every function takes computed results and a path, and returns the path.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .design import PaperDesign
from .paper import paper_omega_path
from .parameters import Parameters
from .simulate import Simulation
from .tracking import TrackingResult
from .trajectory import lemniscate

__all__ = [
    "fig_angles",
    "fig_beyond_figure3",
    "fig_beyond_montecarlo",
    "fig_beyond_realism",
    "fig_beyond_tracking",
    "fig_errors",
    "fig_inner_loop",
    "fig_montecarlo",
    "fig_poles",
    "fig_tracking_xy",
    "fig_transient",
    "fig_velocities",
]

PathLike = str | os.PathLike[str]


def _save(fig: plt.Figure, path: PathLike) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def _shared_legend(fig: plt.Figure, axes: Sequence[plt.Axes], *, y: float, ncol: int = 3) -> None:
    """One legend for the whole figure, above the panels (outside every axes): the entries of
    all ``axes``, each label once, in the order first drawn."""
    seen: dict[str, Any] = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(lab, h)
    fig.legend(list(seen.values()), list(seen), loc="lower center", bbox_to_anchor=(0.5, y), ncol=ncol,
               fontsize=8, frameon=False)


def fig_transient(sims: Mapping[str, Simulation], path: PathLike, *, limit_deg: float = 10.0) -> Path:
    """Figure 3 analogue: θ1, θ2, x, y and the commands for several runs of the same scenario.

    One legend above the four panels (the runs share a line style in every panel)."""
    fig = plt.figure(figsize=(8, 10.5))
    gs = fig.add_gridspec(4, 1, height_ratios=[1, 1, 1, 1.1], hspace=0.35, top=0.86)
    axes = [fig.add_subplot(gs[0])]
    axes += [fig.add_subplot(gs[i], sharex=axes[0]) for i in (1, 2)]
    axes.append(fig.add_subplot(gs[3]))  # own time axis: the first half second
    styles = ["-", "--", ":", "-."]
    for (label, sim), ls in zip(sims.items(), styles, strict=False):
        t = sim.t
        axes[0].plot(t, np.rad2deg(sim.signal("theta1")[0]), ls, label=label)
        axes[1].plot(t, np.rad2deg(sim.signal("theta2")[0]), ls, label=label)
        axes[2].plot(t, 1e3 * sim.signal("x")[0], ls, label=label)
        k = t[:-1] <= 0.5
        axes[3].step(t[:-1][k], (sim.u[0, :, 0] + sim.noise[0, :, 0])[k], ls, where="post", label=label, lw=1)
    for ax, name in zip(axes[:2], (r"$\theta_1$ (cart pitch)", r"$\theta_2$ (pendulum)"), strict=True):
        ax.axhspan(-limit_deg, limit_deg, color="0.92", zorder=0, label=f"±{limit_deg:g}° (small-angle range)")
        ax.set_ylabel(f"{name} [deg]")
        ax.grid(alpha=0.3)
        ax.tick_params(labelbottom=False)  # the time axis is shared with the third panel
    dxy = max(float(np.abs(s.signal("x") - s.signal("y")).max()) for s in sims.values())
    axes[2].set_ylabel(f"$x$ [mm]\n($|y - x| \\leq$ {1e3 * dxy:.1f} mm)")
    axes[2].grid(alpha=0.3)
    axes[2].set_xlabel("time [s]")
    axes[3].set_ylabel(r"$\alpha_R$ applied [rad/s²]")
    axes[3].set_xlabel("time [s] (first 0.5 s; the command is held for each 10 ms sample)")
    axes[3].grid(alpha=0.3)
    _shared_legend(fig, axes[:1], y=0.865, ncol=3)
    first = next(iter(sims.values()))
    s0 = first.states[0, 0]
    fig.suptitle(
        rf"Figure 3 scenario: $\theta_1$ = {s0[2]:.2f} rad, $\theta_2$ = {s0[3]:.2f} rad, "
        rf"$\theta_3$ = {s0[8]:.3f} rad, Gaussian input noise $\sigma$ = {first.noise_std:g} rad/s² (seeded)",
        fontsize=10,
        y=0.93,
    )
    return _save(fig, path)


def fig_tracking_xy(track: TrackingResult, path: PathLike) -> Path:
    """Figure 5 analogue: the reference lemniscate and the displaced point's path."""
    fig, ax = plt.subplots(figsize=(8, 5))
    ax.plot(track.x_ref, track.y_ref, "k--", lw=1.2, label="reference (Appendix A)")
    s = track.sim.states[0]
    ax.plot(s[:, 0], s[:, 1], "C0", lw=1.2, label=f"robot, nonlinear plant ({track.sim.scheme} scheme)")
    ax.plot(s[0, 0], s[0, 1], "ko", ms=5, label="start (t = 0, heading π/4)")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    st = track.stats
    ax.set_title(
        f"Lemniscate tracking, {track.sim.t[-1]:g} s: RMS error ($e_x$, $e_y$) = "
        f"({1e3 * st.rms_ex:.0f}, {1e3 * st.rms_ey:.0f}) mm",
        fontsize=10,
    )
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def fig_angles(track: TrackingResult, path: PathLike, *, limit_deg: float = 10.0) -> Path:
    """Figure 6 analogue: θ1 and θ2 during the tracking run."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    t = track.sim.t
    for ax, name, label in zip(axes, ("theta1", "theta2"), ("$\\theta_1$ (cart pitch)", "$\\theta_2$ (pendulum)"), strict=True):
        ax.plot(t, np.rad2deg(track.sim.signal(name)[0]), lw=0.8, label=label)
        ax.axhline(limit_deg, color="r", ls=":", lw=1, label=f"±{limit_deg:g}°")
        ax.axhline(-limit_deg, color="r", ls=":", lw=1)
        ax.set_ylabel(f"{label} [deg]")
        ax.legend(fontsize=8, loc="upper right")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Pitch angles during lemniscate tracking (nonlinear plant)", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def fig_errors(track: TrackingResult, path: PathLike) -> Path:
    """Figure 7 analogue: tracking errors e_x, e_y."""
    fig, ax = plt.subplots(figsize=(8, 3.8))
    t = track.sim.t
    ax.plot(t, 1e3 * track.error_x, lw=0.9, label=f"$e_x$ (RMS {1e3 * track.stats.rms_ex:.0f} mm)")
    ax.plot(t, 1e3 * track.error_y, lw=0.9, label=f"$e_y$ (RMS {1e3 * track.stats.rms_ey:.0f} mm)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tracking error [mm]")
    ax.set_title("Tracking error of the displaced point, $x - x_\\mathrm{ref}$ and $y - y_\\mathrm{ref}$", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def fig_velocities(params: Parameters, path: PathLike, *, T: float = 60.0) -> Path:
    """Figure A1 analogue: v_path and ω_path, ours against the extracted formula."""
    t = np.linspace(0.0, T, 1201)
    ref = lemniscate(t, params)
    fig, axes = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    axes[0].plot(t, ref.v, label="$v_\\mathrm{path} = |(v_x, v_y)|$")
    axes[0].set_ylabel("$v_\\mathrm{path}$ [m/s]")
    axes[1].plot(t, ref.omega, lw=2, label="$\\omega_\\mathrm{path} = d\\theta_\\mathrm{path}/dt$ (derived; used here)")
    axes[1].plot(t, paper_omega_path(t, omega_power=1), "--", label="Appendix A as extracted, with $\\Omega^1$ ($= -\\omega_\\mathrm{path}$)")
    axes[1].plot(t, paper_omega_path(t, omega_power=3), ":", label="Appendix A as extracted, with $\\Omega^3$ (off by $\\Omega^2$)")
    axes[1].set_ylabel("$\\omega_\\mathrm{path}$ [rad/s]")
    axes[2].plot(t, ref.wheel_R, label="$\\omega_{R,\\mathrm{ref}} = (2v + w\\omega)/(2r)$")
    axes[2].plot(t, ref.wheel_L, label="$\\omega_{L,\\mathrm{ref}} = (2v - w\\omega)/(2r)$")
    axes[2].set_ylabel("wheel speed [rad/s]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.grid(alpha=0.3)
    fig.suptitle("Lemniscate reference (Table A1): speed, turn rate, wheel speeds", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def _pole_panel(ax: plt.Axes, design: PaperDesign, ev_c: np.ndarray, ev_v: np.ndarray, ev_0: np.ndarray) -> None:
    """The unit circle, the verification disk and the three sets of closed-loop poles."""
    phi = np.linspace(0, 2 * np.pi, 4000)
    ax.plot(np.cos(phi), np.sin(phi), "k-", lw=0.8, label="unit circle")
    ax.plot(design.radius * np.cos(phi), design.radius * np.sin(phi), "r--", lw=0.8,
            label=rf"verification disk $|z| = 1 + \Delta r$ = {design.radius:g}")
    ax.plot(ev_c.real.ravel(), ev_c.imag.ravel(), ".", color="C0", ms=3, alpha=0.5,
            label=r"frozen PDC loops on the circle $\rho = (\cos\theta_3, \sin\theta_3)$")
    ax.plot(ev_v.real, ev_v.imag, "x", color="C1", ms=8, label="vertex loops $G_i + H_i K_i$")
    ax.plot(ev_0.real, ev_0.imag, "s", mfc="none", color="C3", ms=6,
            label=r"$\rho = (0, 0)$ (contains $z = 1$ twice)")
    ax.set_aspect("equal")
    ax.set_xlabel("Re $z$")
    ax.set_ylabel("Im $z$")
    ax.grid(alpha=0.3)


def fig_poles(design: PaperDesign, path: PathLike) -> Path:
    """Closed-loop eigenvalues at the vertices, on the physical circle and at ρ = (0, 0),
    against the verification disk |z| = 1 + Δr (left: the whole disk; middle: zoomed on the
    cluster near z = 1); right: the moduli of the two slow modes against the heading."""
    th = np.linspace(-np.pi, np.pi, 181)
    ev_c = np.linalg.eigvals(design.closed_loop(theta3=th))
    ev_v = np.linalg.eigvals(design.model.A + design.model.B @ design.K).ravel()
    ev_0 = np.linalg.eigvals(design.closed_loop(rho=np.array([0.0, 0.0])))
    fig = plt.figure(figsize=(12, 11))
    gs = fig.add_gridspec(2, 2, height_ratios=[1, 0.75], hspace=0.45, wspace=0.25)
    axes = [fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1]), fig.add_subplot(gs[1, :])]
    ax = axes[0]
    _pole_panel(ax, design, ev_c, ev_v, ev_0)
    ax.set_xlim(-1.1, 1.1)
    ax.set_ylim(-1.1, 1.1)
    ax.set_title(f"(a) closed-loop poles ($T_s$ = {design.Ts * 1e3:g} ms)", fontsize=10)
    # (b): the poles with |z| > 0.8 (all but the two fast real ones), with a margin
    slow = np.concatenate([ev_c.ravel(), ev_v, ev_0])
    slow = slow[np.abs(slow) > 0.8]
    x0, x1 = float(slow.real.min()), max(float(slow.real.max()), design.radius)
    half = max(float(np.abs(slow.imag).max()), 0.25 * (x1 - x0)) * 1.3
    pad = 0.08 * (x1 - x0)
    box = (x0 - pad, x1 + pad, -half, half)
    ax.add_patch(matplotlib.patches.Rectangle((box[0], box[2]), box[1] - box[0], box[3] - box[2], fill=False,
                                              ec="C4", lw=1.2))
    ax.annotate("zoomed in (b)", (box[0], box[3]), xytext=(-2, 6), textcoords="offset points", ha="right",
                fontsize=8, color="C4")
    ax = axes[1]
    _pole_panel(ax, design, ev_c, ev_v, ev_0)
    ax.set_xlim(box[0], box[1])
    ax.set_ylim(box[2], box[3])
    ax.set_aspect("auto")
    n_one = int(np.sum(np.abs(ev_v - 1) < 1e-3)) // design.model.A.shape[0]
    ax.set_title(f"(b) zoom on the box in (a): {n_one} poles per vertex within $10^{{-3}}$ of $z = 1$\n"
                 "(they cannot be told apart here; their moduli are in (c))", fontsize=10)
    axes[0].legend(loc="upper center", bbox_to_anchor=(1.1, -0.13), ncol=2, fontsize=8, frameon=False)
    ax = axes[2]
    mod = np.sort(np.abs(ev_c), axis=-1)[:, ::-1]
    ax.plot(th, mod[:, 0], "C0-", label="slowest mode on the circle (lateral)")
    ax.plot(th, mod[:, 1], "C2-", label="second mode on the circle (longitudinal)")
    vmod = np.sort(np.abs(np.linalg.eigvals(design.model.A + design.model.B @ design.K)), axis=-1)[:, ::-1]
    corners = np.arctan2([-1, 1, -1, 1], [-1, -1, 1, 1])
    ax.plot(corners, vmod[:, 0], "x", color="C1", ms=8, label="vertex loops (at the corner's angle)")
    ax.plot(corners, vmod[:, 1], "x", color="C1", ms=8)
    ax.axhline(1.0, color="k", lw=0.8, label=r"$|z| = 1$ ($\rho = (0, 0)$ sits here)")
    ax.axhline(design.radius, color="r", ls="--", lw=0.8, label=r"$1 + \Delta r$")
    ax.set_ylim(0.9995, 1.0007)
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.set_xlabel(r"heading $\theta_3$ [rad]")
    ax.set_ylabel("$|z|$ of the two slowest closed-loop modes")
    tc = -design.Ts / np.log(mod[:, :2].max(axis=0))
    ax.set_title(f"(c) the $x$, $y$ modes on the circle: time constants ≈ {tc[1]:.0f} s and ≈ {tc[0]:.0f} s",
                 fontsize=10)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=3, frameon=False)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def fig_montecarlo(sim: Simulation, path: PathLike, *, limit_deg: float = 10.0) -> Path:
    """Monte-Carlo over initial pitch angles: peak |θ1| and |θ2| on the nonlinear plant."""
    s0 = sim.states[:, 0]
    p1, p2 = np.rad2deg(sim.peak("theta1")), np.rad2deg(sim.peak("theta2"))
    peak = np.maximum(p1, p2)
    fig, ax = plt.subplots(figsize=(6.5, 5.2))
    sc = ax.scatter(np.rad2deg(s0[:, 2]), np.rad2deg(s0[:, 3]), c=peak, cmap="viridis", s=12, vmin=0,
                    vmax=max(2 * limit_deg, float(np.percentile(peak, 99))))
    bad = peak > limit_deg
    ax.scatter(np.rad2deg(s0[bad, 2]), np.rad2deg(s0[bad, 3]), facecolors="none", edgecolors="r", s=30, lw=0.6,
               label=f"peak > {limit_deg:g}° ({bad.mean():.0%} of {len(peak)})")
    fig.colorbar(sc, ax=ax, label="peak max($|\\theta_1|$, $|\\theta_2|$) over the run [deg]")
    ax.set_xlabel("initial $\\theta_1$ [deg]")
    ax.set_ylabel("initial $\\theta_2$ [deg]")
    ax.set_title(
        f"Monte-Carlo, nonlinear plant, {sim.t[-1]:g} s; $\\theta_3 \\sim U(-\\pi, \\pi)$, $x, y \\sim U(\\pm 0.1$ m), "
        f"noise $\\sigma$ = {sim.noise_std:g} rad/s²",
        fontsize=9,
    )
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def fig_inner_loop(taus: Sequence[float] | np.ndarray, peaks: Sequence[float] | np.ndarray, path: PathLike, *, limit_deg: float = 10.0) -> Path:
    """Peak |θ1| in the Figure 3 scenario against the inner speed-loop time constant τ."""
    tau = np.asarray(taus, float)
    peak = np.asarray(peaks, float)
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ok = np.isfinite(peak) & (peak < 90)
    ax.plot(1e3 * tau[ok], peak[ok], "o-", label="peak $|\\theta_1|$ (stable runs)")
    if np.any(~ok):
        ax.axvspan(1e3 * tau[~ok].min(), 1e3 * tau.max() * 1.05, color="r", alpha=0.1,
                   label="diverges (pendulum falls)")
    ax.axhline(limit_deg, color="k", ls=":", label=f"{limit_deg:g}°")
    ax.set_xlabel("inner speed-loop time constant τ [ms]")
    ax.set_ylabel("peak $|\\theta_1|$ [deg]")
    ax.set_title("Figure 4 velocity-command scheme, Figure 3 scenario (3 s):\nhow fast must the speed loop be?", fontsize=10)
    ax.legend(fontsize=8)
    ax.set_ylim(0, max(25.0, float(peak[ok].max()) * 1.1) if np.any(ok) else 25.0)
    ax.grid(alpha=0.3)
    return _save(fig, path)


# ----------------------------------------------------------------------- beyond the paper
def fig_beyond_figure3(sims: Mapping[str, Simulation], path: PathLike) -> Path:
    """Figure 3 scenario for both designs: distance from the origin, θ1, θ2, heading change."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 8.5), sharex=True)
    for (label, sim), ls in zip(sims.items(), ["-", "--"], strict=False):
        t = sim.t
        d = 1e3 * np.hypot(sim.signal("x")[0], sim.signal("y")[0])
        axes[0].semilogy(t, np.maximum(d, 1e-2), ls, label=label)
        axes[1].plot(t, np.rad2deg(sim.signal("theta1")[0]), ls, label=f"$\\theta_1$, {label}")
        axes[1].plot(t, np.rad2deg(sim.signal("theta2")[0]), ls, lw=1, label=f"$\\theta_2$, {label}")
        axes[2].plot(t, np.rad2deg(sim.signal("theta3")[0] - sim.signal("theta3")[0, 0]), ls, label=label)
    axes[0].axhline(10.0, color="k", lw=0.8, ls=":", label="10 mm")
    axes[0].set_ylabel("distance of (x, y) from\nthe origin [mm] (log)")
    axes[1].set_ylabel("angle [deg]")
    axes[2].set_ylabel("heading change [deg]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    first = next(iter(sims.values()))
    fig.suptitle(f"Figure 3 scenario, nonlinear plant, Figure 4 scheme, input noise $\\sigma$ = {first.noise_std:g} rad/s²",
                 fontsize=10, y=0.93)
    return _save(fig, path)


def fig_beyond_tracking(tracks: Mapping[tuple[str, float], TrackingResult], path: PathLike) -> Path:
    """Lemniscate tracking errors of the first two designs (from rest, 4 s speed ramp)."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    styles = ["-", "--", "-.", ":"]
    for ((label, noise), tr), ls in zip(tracks.items(), styles, strict=False):
        lab = f"{label}, noise {noise:g}"
        axes[0].plot(tr.sim.t, 1e3 * tr.error_x, ls, lw=1, label=lab)
        axes[1].plot(tr.sim.t, 1e3 * tr.error_y, ls, lw=1, label=lab)
    for ax, n in zip(axes, ("$e_x$", "$e_y$"), strict=True):
        ax.set_ylabel(f"{n} [mm]")
        ax.grid(alpha=0.3)
    axes[1].set_xlabel("time [s] (robot starts at rest; the reference accelerates over 4 s)")
    fig.subplots_adjust(top=0.86)
    _shared_legend(fig, axes[:1], y=0.875, ncol=2)  # the same runs in both panels: one legend
    fig.suptitle("Lemniscate tracking on the nonlinear plant (Figure 4 scheme)", fontsize=10, y=0.97)
    return _save(fig, path)


def fig_beyond_montecarlo(results: Mapping[str, Any], path: PathLike) -> Path:
    """Monte Carlo over random robots: final position error and peak θ1, per design."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for (label, mc), color in zip(results.items(), ["C0", "C1", "C2", "C3", "C4"], strict=False):
        ok = mc.success
        e = 1e3 * mc.final_position_error[ok]
        bins = np.logspace(-1, 3, 41)
        axes[0].hist(np.clip(e, 0.1, 1e3), bins=bins, alpha=0.6, color=color,
                     label=f"{label}: success {100 * mc.success_rate:.1f} %")
        axes[1].hist(np.rad2deg(mc.peak_theta1[ok]), bins=40, alpha=0.6, color=color, label=label)
    axes[0].set_xscale("log")
    axes[0].set_xlabel("distance of (x, y) from the origin at the end [mm] (successful runs)")
    axes[1].set_xlabel("peak $|\\theta_1|$ [deg] (successful runs)")
    for ax in axes:
        ax.set_ylabel("runs")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.18))
    mc0 = next(iter(results.values()))
    fig.suptitle(f"Monte Carlo: {mc0.n} robots, parameters ±{100 * mc0.spread:g} %, tilts ±{np.rad2deg(mc0.tilt):.1f}°, "
                 f"noise $\\sigma$ = {mc0.noise_std:g} rad/s², {mc0.T:g} s", fontsize=10)
    return _save(fig, path)


def fig_beyond_realism(sims: Mapping[tuple[str, str], Any], path: PathLike) -> Path:
    """Figure 3 scenario on the realistic plant variants: θ1 and the distance from the origin.

    ``sims`` maps (case, design label) to a `Simulation` or a
    [TorqueSimulation][pendubot.torque.TorqueSimulation] (anything with ``t`` and ``signal``).
    """
    cases = list(dict.fromkeys(k[0] for k in sims))
    fig, axes = plt.subplots(len(cases), 2, figsize=(11, 3.0 * len(cases)), squeeze=False,
                             gridspec_kw={"hspace": 0.45})
    for row, case in enumerate(cases):
        for (c, label), sim in sims.items():
            if c != case:
                continue
            ls = "-" if "paper" in label else "--"
            th = np.rad2deg(sim.signal("theta1")[0])
            th = np.where(np.abs(th) > 60, np.nan, th)
            axes[row, 0].plot(sim.t, th, ls, lw=1, label=label)
            d = 1e3 * np.hypot(sim.signal("x")[0], sim.signal("y")[0])
            axes[row, 1].semilogy(sim.t, np.clip(d, 1e-2, 1e4), ls, lw=1, label=label)
        axes[row, 0].set_ylabel("$\\theta_1$ [deg]\n($|\\theta_1|$ > 60°: fallen)")
        axes[row, 1].set_ylabel("distance [mm]")
        axes[row, 0].set_title(case, fontsize=9, loc="left")
        for ax in axes[row]:
            ax.grid(alpha=0.3)
            ax.set_xlim(0, max(s.t[-1] for s in sims.values()))
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    # the same designs in every panel: one legend above them
    top = axes[0, 0].get_position().y1
    _shared_legend(fig, list(axes.ravel()), y=top + 0.3 / (3.0 * len(cases)), ncol=2)
    return _save(fig, path)
