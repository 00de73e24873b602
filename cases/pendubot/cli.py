"""The ``pendubot`` command: the whole case study from the shell.

    pendubot all --out pendubot-results      # everything, both designs (a few minutes at most)
    pendubot design --out DIR                # gains, verification, comparison with the paper
    pendubot simulate --out DIR              # Figure 3 scenario, Monte-Carlo, inner-loop sweep
    pendubot track --out DIR                 # 60 s lemniscate on the nonlinear plant
    pendubot beyond --out DIR                # the certified design next to the paper's
    pendubot figures --out DIR               # all PNG figures
    pendubot export-header --out DIR         # C header with the PDC gains (firmware)

Every command writes JSON / markdown / PNG files into ``--out`` and prints a summary table.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["main"]

LIMIT_DEG = 10.0


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _progress(label: str):
    """Progress of a long run: an updating line on a terminal, a few plain lines in a log."""
    state = {"last": -1}
    tty = sys.stderr.isatty()
    step = 10 if tty else 25

    def cb(k: int, n: int) -> None:
        pct = int(100 * k / n)
        if pct // step != state["last"] // step or k == n:
            if state["last"] == pct:
                return
            state["last"] = pct
            if tty:
                end = "\n" if k == n else ""
                print(f"\r    {label}: {pct:3d} %", end=end, file=sys.stderr, flush=True)
            else:
                print(f"    {label}: {pct:3d} %", file=sys.stderr, flush=True)

    return cb


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return str(obj)
    return obj


def _write_json(path: Path, data: dict[str, Any]) -> Path:
    path.write_text(json.dumps(_jsonable(data), indent=2) + "\n")
    return path


class CaseStudy:
    """Lazily computed results shared by the subcommands (each is computed once)."""

    def __init__(self, out: Path, *, quick: bool = False, noise_std: float = 10.0, seed: int = 0,
                 n_mc: int = 1000, track_T: float = 60.0, tau: float = 0.002) -> None:
        from .parameters import Parameters

        self.out = out
        self.quick = quick
        self.params = Parameters()
        self.noise_std = noise_std
        self.seed = seed
        self.n_mc = 60 if quick else n_mc
        self.track_T = 5.0 if quick else track_T
        self.sim_T = 3.0 if quick else 5.0
        self.beyond_T = 1.0 if quick else 5.0  # Figure 3 scenario of the side-by-side table
        self.tau = tau
        self.which = "all"
        self.steps: list[str] = []
        self.rows: list[tuple[str, str, str]] = []
        self.side: list[tuple[str, ...]] = []  # a label, then one cell per design
        self.robot: list[tuple[str, ...]] = []  # the same for the five designs (issue 24)
        self.robust_delay_cpu = float("nan")  # CPU time of robust_design()'s solve [s]
        self.files: list[Path] = []

    # ------------------------------------------------------------------ results
    @cached_property
    def design(self):
        from .design import paper_design

        _log("  design: TS model, ZOH 10 ms, LQR at 4 vertices, verification + radius bisection ...")
        return paper_design(self.params)

    @cached_property
    def pdc(self):
        from .controller import PDC

        return PDC(self.design.K, self.design.model)

    @cached_property
    def certified(self):
        from .certified import certified_design

        _log("  design: certified PDC (body-frame look-ahead model, heading-rate premise, LMI) ...")
        return certified_design(self.params)

    @cached_property
    def domain(self):
        from .domain import figure3_domain

        _log("  design: certified domain with saturating wheels (domain_synthesis, look-ahead 0.2 m) ...")
        return figure3_domain(self.params)

    @cached_property
    def domain_run(self):
        from .domain import simulate_figure3

        return simulate_figure3(self.domain, T=10.0)

    def _designs(self) -> dict[str, Any]:
        return {"paper's design": self.pdc, "certified design": self.certified.controller}

    @cached_property
    def robust(self):
        """The box design (no delay in its model): the robust firmware header's design."""
        from .robust_design import BOX_ROBOTS, box_design

        # --quick: a smoke run of the same code on the first 8 robots (a smaller certificate)
        robots = BOX_ROBOTS[:8] if self.quick else BOX_ROBOTS
        _log(f"  design: box PDC over {len(robots)} robots of the ±15 % box, no delay "
             "(robust_pdc_synthesis, a few seconds) ...")
        return box_design(self.params, robots=robots)

    @cached_property
    def robust_delay(self):
        """`robust_design()`: the box robots with one sample of delay; ``robust_delay_cpu``: its
        solve's CPU time [s]."""
        from .robust_design import BOX_ROBOTS, robust_design

        robots = BOX_ROBOTS[:4] if self.quick else BOX_ROBOTS  # --quick: a smoke run on 4 robots
        _log(f"  design: robust PDC over {len(robots)} robots of the ±15 % box with one sample of delay, "
             "look-ahead 0.2 m (robust_pdc_synthesis, a few seconds) ...")
        t0 = time.process_time()
        d = robust_design(self.params, robots=robots)
        self.robust_delay_cpu = time.process_time() - t0
        return d

    @cached_property
    def delay(self):
        from .delay_design import delay_design

        _log("  design: torque-level PDC (1-sample delay, paper's and reaction pitch rows) ...")
        return delay_design(self.params)

    ROBUST = "robust design (±15 % robots, 1-sample delay)"

    def _robot_designs(self) -> dict[str, Any]:
        return {**self._designs(), "box design (±15 % robots, no delay)": self.robust.controller,
                self.ROBUST: self.robust_delay.controller,
                "delay design (1-sample delay, reaction)": self.delay.controller}

    def _plant_delay(self, label: str) -> int:
        """The computation delay [samples] a design is simulated with on the nonlinear plant: the
        one its model assumes (the robust design: one sample; the others: none)."""
        return 1 if label == self.ROBUST else 0

    @cached_property
    def beyond_figure3(self) -> dict[str, Any]:
        from .simulate import initial_state, simulate_plant

        _log("  beyond: Figure 3 scenario, both designs, Figure 4 scheme ...")
        kw: dict[str, Any] = {"T": self.beyond_T, "noise_std": self.noise_std, "seed": self.seed, "scheme": "velocity",
              "tau": self.tau}
        return {k: simulate_plant(c, initial_state(), params=self.params, **kw) for k, c in self._designs().items()}

    @cached_property
    def beyond_tracking(self) -> dict[tuple[str, float], Any]:
        from .tracking import track_many

        keys = [(k, noise) for k in self._robot_designs() for noise in (0.0, self.noise_std)]
        _log(f"  beyond: lemniscate, {self.track_T:g} s, five designs, from rest (4 s speed ramp), noise 0 and "
             f"{self.noise_std:g} rad/s² (10 runs integrated together) ...")
        res = track_many([(self._robot_designs()[k], noise) for k, noise in keys], self.params, T=self.track_T,
                         scheme="velocity", tau=self.tau, seed=self.seed,
                         delay=np.array([self._plant_delay(k) for k, _ in keys]),
                         progress=_progress("tracking, five designs"))
        return dict(zip(keys, res, strict=True))

    @cached_property
    def beyond_montecarlo(self) -> dict[str, Any]:
        from .robust import monte_carlo

        out = {}
        for k, c in self._robot_designs().items():
            dl = self._plant_delay(k)
            _log(f"  beyond: Monte Carlo, {k}, {self.n_mc} random robots (±15 %), tilts, noise"
                 f"{f', {dl}-sample delay in the plant' if dl else ''} ...")
            out[k] = monte_carlo(c, n=self.n_mc, spread=0.15, seed=self.seed, noise_std=self.noise_std,
                                 tau=self.tau, label=k, T=self.beyond_T, delay=dl)
        return out

    @cached_property
    def robust_without_delay(self) -> Any:
        """The robust design's Monte Carlo on the plant *without* the delay it was designed for."""
        from .robust import monte_carlo

        _log(f"  beyond: Monte Carlo, {self.ROBUST}, without the plant delay it assumes ...")
        return monte_carlo(self.robust_delay.controller, n=self.n_mc, spread=0.15, seed=self.seed,
                           noise_std=self.noise_std, tau=self.tau, label=f"{self.ROBUST}, no delay",
                           T=self.beyond_T)

    @cached_property
    def beyond_realism(self) -> dict[tuple[str, str], Any]:
        from .simulate import Realism, initial_state, simulate_plant

        cases = {"realistic (sat. 1000 rad/s², 40 rad/s; sensor noise; 1-sample delay)": Realism(),
                 "realistic, saturation 400 rad/s²": Realism(alpha_max=400.0),
                 "realistic, 2-sample delay": Realism(delay=2)}
        _log("  beyond: realistic plant (saturation, sensor noise, computation delay), both designs ...")
        kw: dict[str, Any] = {"T": self.beyond_T, "noise_std": self.noise_std, "seed": self.seed, "scheme": "velocity",
              "tau": self.tau}
        return {(name, k): simulate_plant(c, initial_state(), params=self.params, realism=R, **kw)
                for name, R in cases.items() for k, c in self._designs().items()}

    @cached_property
    def beyond_torque(self) -> dict[tuple[bool, str], Any]:
        from .torque import torque_margins

        _log("  beyond: torque-level plant (wheels, DC motors, PI speed loops; assumed data), margins of "
             "both designs, without and with the motors' reaction torque ...")
        sweeps: dict[str, tuple[float, ...]] | None = {"delay": (0.0, 1.0)} if self.quick else None  # --quick: a smoke run
        return {(reaction, k): torque_margins(c, label=k, reaction=reaction, T=self.beyond_T,
                                              params=self.params, seed=self.seed, sweeps=sweeps)
                for reaction in (False, True) for k, c in self._designs().items()}

    @cached_property
    def beyond_torque_runs(self) -> dict[tuple[str, str], Any]:
        from .simulate import initial_state
        from .torque import SENSOR_NOISE, TorquePlant, simulate_torque_plant

        cases = {"torque plant, no reaction torque (the paper's assumption); 1-sample delay, noise x1": False,
                 "torque plant with the motors' reaction torque; 1-sample delay, noise x1": True}
        return {(name, k): simulate_torque_plant(c, initial_state(), T=self.beyond_T, params=self.params,
                                                 plant=TorquePlant(reaction=r), delay=1.0,
                                                 sensor_noise=SENSOR_NOISE, seed=self.seed)
                for name, r in cases.items() for k, c in self._designs().items()}

    @cached_property
    def robot_figure3(self) -> dict[str, Any]:
        from .simulate import initial_state, simulate_plant

        kw: dict[str, Any] = {"T": self.beyond_T, "noise_std": self.noise_std, "seed": self.seed,
                              "scheme": "velocity", "tau": self.tau}
        new = {k: c for k, c in self._robot_designs().items() if k not in self._designs()}
        return {**self.beyond_figure3,
                **{k: simulate_plant(c, initial_state(), params=self.params, delay=self._plant_delay(k), **kw)
                   for k, c in new.items()}}

    @cached_property
    def robot_torque(self) -> tuple[Any, list[tuple[str, float]]]:
        """Figure 3 on the torque-level plant with the reaction torque, 1 and 2 samples of delay,
        no sensor noise, every design: one simulation (its runs grouped by design)."""
        from .simulate import initial_state
        from .torque import TorquePlant, run_torque_plant

        T = 2.0 if self.quick else 7.0
        _log(f"  beyond: torque-level plant with the reaction torque, {T:g} s, 1 and 2 samples of delay, "
             "five designs ...")
        x0 = initial_state()
        keys = [(k, dl) for k in self._robot_designs() for dl in (1.0, 2.0)]
        laws = {}
        for k, c in self._robot_designs().items():
            rows = [i for i, (kk, _) in enumerate(keys) if kk == k]
            laws[k] = (c.for_regulation(np.full(len(rows), x0[8])) if hasattr(c, "for_regulation") else c,
                       rows)

        def law(step: int, s: np.ndarray) -> np.ndarray:
            u = np.zeros((s.shape[0], 2))
            for f, rows in laws.values():
                sub = np.where(np.isfinite(s[rows]), s[rows], 0.0)
                u[rows] = f(sub[:, :8], sub[:, 8])
            return u

        sim = run_torque_plant(law, np.repeat(x0[None], len(keys), axis=0), T=T, params=self.params,
                               plant=TorquePlant(reaction=True), delay=np.array([d for _, d in keys]),
                               seed=self.seed)
        return sim, keys

    @cached_property
    def figure3(self) -> dict[str, Any]:
        from .controller import PDC
        from .paper import paper_gains_signed
        from .simulate import initial_state, simulate_plant, simulate_ts

        _log("  simulate: Figure 3 scenario on the TS model and on the nonlinear plant ...")
        x0 = initial_state()
        kw: dict[str, Any] = {"T": self.sim_T, "noise_std": self.noise_std, "seed": self.seed}
        return {
            "TS model": simulate_ts(self.design.model, self.pdc, x0, params=self.params, **kw),
            "nonlinear, ZOH accel.": simulate_plant(self.pdc, x0, params=self.params, **kw),
            f"nonlinear, Fig. 4 (τ={1e3 * self.tau:g} ms)": simulate_plant(
                self.pdc, x0, params=self.params, scheme="velocity", tau=self.tau, **kw
            ),
            "paper's |K| (our signs), nonlinear": simulate_plant(
                PDC(paper_gains_signed(self.design.K), self.design.model), x0, params=self.params, **kw
            ),
        }

    @cached_property
    def montecarlo(self):
        from .simulate import initial_state, simulate_plant

        rng = np.random.default_rng(self.seed + 1)
        n = self.n_mc
        _log(f"  simulate: Monte-Carlo over {n} initial conditions (vectorized) ...")
        x0 = initial_state(
            theta1=rng.uniform(-0.15, 0.15, n), theta2=rng.uniform(-0.15, 0.15, n),
            theta3=rng.uniform(-np.pi, np.pi, n), x=rng.uniform(-0.1, 0.1, n), y=rng.uniform(-0.1, 0.1, n),
        )
        return simulate_plant(self.pdc, x0, T=self.sim_T, noise_std=self.noise_std, seed=self.seed, params=self.params)

    @cached_property
    def inner_sweep(self) -> tuple[np.ndarray, np.ndarray]:
        from .simulate import initial_state, simulate_plant

        taus = np.array([1, 2, 5, 10, 15, 20, 25, 30, 40]) * 1e-3
        if self.quick:
            taus = taus[[1, 3, 7]]
        _log(f"  simulate: inner speed-loop sweep, tau = {np.round(1e3 * taus, 1).tolist()} ms ...")
        peaks = []
        for tau in taus:
            sim = simulate_plant(self.pdc, initial_state(), T=min(self.sim_T, 3.0), scheme="velocity", tau=tau,
                                 params=self.params)
            pk = np.rad2deg(sim.peak("theta1")[0])
            peaks.append(pk if np.isfinite(pk) else np.inf)
        return taus, np.array(peaks)

    @cached_property
    def tracking(self):
        from .tracking import track_lemniscate

        _log(f"  track: lemniscate, {self.track_T:g} s on the nonlinear plant (Figure 4 scheme) ...")
        return track_lemniscate(
            self.pdc, self.params, T=self.track_T, scheme="velocity", tau=self.tau,
            noise_std=self.noise_std, seed=self.seed, progress=_progress("tracking"),
            start="step", lean=False,  # the paper's Figures 5–7: at rest, reference at full speed
        )

    # ----------------------------------------------------------------- commands
    def cmd_design(self) -> None:
        from .mass_matrix import sigmas
        from .paper import PAPER_K_MAGNITUDE, compare_gains

        d = self.design
        cmp = compare_gains(d.K)
        self.files.append(_write_json(self.out / "design.json", {
            "sigmas": sigmas(self.params), "Ts": d.Ts, "Q_diag": np.diag(d.Q), "R_diag": np.diag(d.R),
            "delta_r": d.delta_r, "K": d.K, "K_convention": "u = sum_j h_j(rho) K_j x, rho = [cos th3, sin th3]",
            "vertex_order": "h1..h4 = (cos,sin) at (-1,-1), (-1,+1), (+1,-1), (+1,+1)",
            "status": d.status, "radius": d.radius, "min_radius": d.min_radius,
            "asymptotically_stable": d.asymptotically_stable, "X": d.X,
            "numpy_recheck": d.lmi_check.__dict__, "vertex_spectral_radius": d.vertex_spectral_radius,
            "box_spectral_radius": d.box_spectral_radius, "circle_spectral_radius": d.circle_spectral_radius,
            "ctrb_rank_origin": d.ctrb_rank_origin, "ctrb_rank_circle": d.ctrb_rank_circle,
            "paper_K_magnitude": PAPER_K_MAGNITUDE, "ratio_to_paper": cmp.ratio,
        }))
        md = self.out / "comparison.md"
        md.write_text(
            "# Gains: ours (signed, u = Σ h_j K_j x) and the paper's magnitude in parentheses\n\n"
            + cmp.markdown() + "\n\n" + d.summary() + "\n"
        )
        self.files.append(md)
        print(d.summary())
        r = cmp.ratio[0, 0]
        self.rows += [
            ("verification at 1+Δr (pairwise)", f"{d.status}, re-check {'ok' if d.lmi_check.holds else 'FAILS'}", "feasible (diagonal, common H)"),
            ("smallest certified radius", f"{d.min_radius:.6f}", "not reported (1.0005 used)"),
            ("asymptotic stability proved", str(d.asymptotically_stable), "claimed"),
            ("|K1| θ1, θ2, ω1, ω2 gains", f"{abs(d.K[0, 0, 2]):.0f}, {abs(d.K[0, 0, 3]):.0f}, {abs(d.K[0, 0, 6]):.0f}, {abs(d.K[0, 0, 7]):.0f}",
             "7902, 17945, 201, 3760"),
            ("|K1| x, y, ω_R, ω_L gains", f"{abs(d.K[0, 0, 0]):.1f}, {abs(d.K[0, 0, 1]):.1f}, {abs(d.K[0, 0, 4]):.1f}, {abs(d.K[0, 0, 5]):.1f}",
             "5, 60, 55, 3"),
            ("ratio |ours|/|paper| (K1 row 1)", ", ".join(f"{v:.2f}" for v in r), "1"),
        ]

    def cmd_simulate(self) -> None:
        f3 = self.figure3
        mc = self.montecarlo
        taus, peaks = self.inner_sweep
        stable = taus[np.isfinite(peaks) & (peaks < 90)]
        data: dict[str, Any] = {
            "noise_std_rad_s2": self.noise_std, "seed": self.seed,
            "figure3": {k: {"peak_theta1_deg": float(np.rad2deg(s.peak("theta1")[0])),
                            "peak_theta2_deg": float(np.rad2deg(s.peak("theta2")[0])),
                            "final_state": s.states[0, -1], "peak_u": float(np.abs(s.u).max())} for k, s in f3.items()},
            "montecarlo": {"n": int(mc.states.shape[0]), "T": float(mc.t[-1]),
                           "fraction_within_10deg": float(mc.within(LIMIT_DEG).mean()),
                           "fraction_theta2_within_10deg": float((np.rad2deg(mc.peak("theta2")) <= LIMIT_DEG).mean()),
                           "fraction_settled_below_0.5deg": float((np.abs(np.rad2deg(mc.states[:, -1, 2:4])).max(axis=1) < 0.5).mean()),
                           "max_peak_theta1_deg": float(np.rad2deg(mc.peak("theta1")).max())},
            "inner_loop_sweep": {"tau_s": taus, "peak_theta1_deg": peaks},
        }
        self.files.append(_write_json(self.out / "simulate.json", data))
        for k, s in f3.items():
            self.rows.append((f"Fig. 3 peak |θ1|, |θ2| [deg] — {k}",
                              f"{np.rad2deg(s.peak('theta1')[0]):.1f}, {np.rad2deg(s.peak('theta2')[0]):.1f}", "within ±10"))
        m = data["montecarlo"]
        self.rows += [
            (f"Monte-Carlo ({m['n']} ICs, |θ1,2(0)| ≤ 8.6°): within ±10°", f"{m['fraction_within_10deg']:.0%} (θ2 alone {m['fraction_theta2_within_10deg']:.0%})", "—"),
            ("Monte-Carlo: settled (< 0.5°) at the end", f"{m['fraction_settled_below_0.5deg']:.0%}", "—"),
            ("inner speed loop: largest stable τ tested", f"{1e3 * stable.max():g} ms" if stable.size else "none", "'negligible'"),
        ]

    def cmd_track(self) -> None:
        tr = self.tracking
        st = tr.stats
        self.files.append(_write_json(self.out / "tracking.json", {
            "T": float(tr.sim.t[-1]), "scheme": tr.sim.scheme, "tau": self.tau, "noise_std": self.noise_std,
            "feedforward": tr.feedforward, "stats_SI": st.as_dict(),
        }))
        self.rows += [
            ("tracking RMS e_x, e_y [mm]", f"{1e3 * st.rms_ex:.1f}, {1e3 * st.rms_ey:.1f}", "not given (Fig. 7)"),
            ("tracking max |e_x|, |e_y| [mm]", f"{1e3 * st.max_ex:.1f}, {1e3 * st.max_ey:.1f}", "not given (Fig. 7)"),
            ("tracking peak |θ1|, |θ2| [deg]", f"{np.rad2deg(st.peak_theta1):.2f}, {np.rad2deg(st.peak_theta2):.2f}", "within ±10 (Fig. 6)"),
        ]

    def cmd_beyond(self) -> None:
        d, c, dom = self.design, self.certified, self.domain
        print(c.summary())
        print(dom.summary())
        run = self.domain_run.states[0]
        n5 = round(5.0 / dom.Ts)
        dom_run = (f"{1e3 * float(np.hypot(*run[n5, :2])):.1f} mm at 5 s, "
                   f"{1e3 * float(np.hypot(*run[-1, :2])):.1f} mm at 10 s, peak |θ1|, |θ2| "
                   f"{np.rad2deg(np.abs(run[:, 2]).max()):.1f}°, {np.rad2deg(np.abs(run[:, 3]).max()):.1f}°, "
                   f"peak |α| {np.abs(self.domain_run.u).max():.0f} rad/s²")
        print(f"Its gains on the nonlinear plant from Figure 3 (acceleration scheme, saturating wheels, "
              f"no noise): {dom_run}.")
        self.rows.append((f"certified domain (saturating wheels, radius {dom.radius:g}) contains Fig. 3 state",
                          f"{'yes' if dom.contains_figure3 else 'NO'}: V/level = {dom.figure3_ratio:.3f} "
                          f"(look-ahead {dom.lookahead:g} m)", "not given"))
        f3 = self.beyond_figure3
        tr = self.beyond_tracking
        mc = self.beyond_montecarlo
        real = self.beyond_realism
        names = list(self._designs())

        def pos5(sim: Any) -> str:
            return f"{1e3 * float(np.hypot(sim.states[0, -1, 0], sim.states[0, -1, 1])):.1f}"

        def realistic(sim: Any) -> str:
            fin = float(np.rad2deg(np.abs(sim.states[0, -1, 2:4]).max()))
            if not np.isfinite(fin) or fin > 30:
                return "falls"
            return f"{pos5(sim)} mm, final |θ| {fin:.2f}°"

        from .firmware_cost import recorded_cost

        cost = recorded_cost()
        rows = [
            ("certificate", f"LQR-then-verify: {d.status} at {d.radius:g} (growth bound only)",
             f"pdc_synthesis: {c.status}, numpy re-check {'holds' if c.lmi_check.holds else 'FAILS'}"),
            ("certified radius (10 ms)", f"{d.min_radius:.6f} (>= 1)", f"{c.radius:g}"),
            ("guaranteed time constant", "none", f"{c.time_constant:.2f} s"),
            ("validity region", "ρ = (cos θ3, sin θ3) in [-1, 1]² (always)", f"|θ3'| <= {c.heading_rate_max:g} rad/s"),
            ("certified input bound", "none", f"||u|| <= {c.input_bound:g} rad/s² (x0 ellipsoid)"),
            (f"Fig. 3, position at {self.beyond_T:g} s [mm]", *(pos5(f3[k]) for k in names)),
            ("Fig. 3, peak |θ1|, |θ2| [deg]", *(f"{np.rad2deg(f3[k].peak('theta1')[0]):.1f}, {np.rad2deg(f3[k].peak('theta2')[0]):.1f}" for k in names)),
            ("Fig. 3, peak |α| [rad/s²]", *(f"{np.abs(f3[k].u).max():.0f}" for k in names)),
        ]
        for noise in (0.0, self.noise_std):
            rows.append((f"lemniscate RMS e_x, e_y [mm] (noise {noise:g})",
                         *(f"{1e3 * tr[(k, noise)].stats.rms_ex:.1f}, {1e3 * tr[(k, noise)].stats.rms_ey:.1f}" for k in names)))
            rows.append((f"lemniscate max |e_x|, |e_y| [mm] (noise {noise:g})",
                         *(f"{1e3 * tr[(k, noise)].stats.max_ex:.1f}, {1e3 * tr[(k, noise)].stats.max_ey:.1f}" for k in names)))
        rows += [
            (f"Monte Carlo success ({self.n_mc} robots, ±15 %)", *(f"{100 * mc[k].success_rate:.1f} %" for k in names)),
            ("Monte Carlo final position error, median / 99 % [mm]",
             *(f"{1e3 * mc[k].percentiles((50, 99))['final_position_error'][0]:.1f} / "
               f"{1e3 * mc[k].percentiles((50, 99))['final_position_error'][1]:.1f}" for k in names)),
        ]
        for (name, k), sim in real.items():
            if k == names[0]:
                rows.append((f"Fig. 3, {name}", realistic(sim), realistic(real[(name, names[1])])))
        tq = self.beyond_torque

        def nominal(m: Any) -> str:
            head = "balances" if m.nominal_success else "FAILS"
            return (f"{head}: {1e3 * m.nominal_position:.1f} mm, last-second |θ| "
                    f"{np.rad2deg(m.nominal_final_angle):.2f}°, peak τ {m.nominal_peak_torque:.2f} N·m")

        def margins(m: Any) -> str:
            lim = m.limits

            def show(name: str, fmt: str) -> str:
                v = lim.get(name)
                return "fails at every level" if v is None else fmt.format(v)

            return "; ".join([show("delay", "delay <= {:g} samples"),
                              show("sensor_noise", "noise <= x{:g}"),
                              show("stall_torque", "stall torque >= {:g} N·m"),
                              show("tau_loop", "speed loop <= {:g} s")])

        for reaction, what in ((False, "without the reaction torque (the paper's assumption)"),
                               (True, "with the motors' reaction torque (physics)")):
            rows.append((f"torque plant {what}: Fig. 3, 1-sample delay, noise x1",
                         *(nominal(tq[(reaction, k)]) for k in names)))
            rows.append((f"torque plant {what}: margins (each alone, the others nominal)",
                         *(margins(tq[(reaction, k)]) for k in names)))
        rows.append(("instructions per control step (Cortex-M3, QEMU)",
                     str(cost.get("paper", "not measured")), str(cost.get("certified", "not measured"))))
        self.side = rows
        self.robot = self._robot_rows()
        self.files.append(_write_json(self.out / "beyond.json", {
            "certified": {"status": c.status, "radius": c.radius, "time_constant_s": c.time_constant,
                          "lookahead_m": c.lookahead, "heading_rate_max": c.heading_rate_max,
                          "input_bound": c.input_bound, "K": c.K, "P": c.P,
                          "numpy_recheck": c.lmi_check.__dict__,
                          "domain_of_attraction": {"level": c.domain.level, "binding": c.domain.binding,
                                                   "semi_axes": c.domain.semi_axes}},
            "figure3_domain": {"status": dom.status, "radius": dom.radius, "lookahead_m": dom.lookahead,
                               "heading_rate_max": dom.heading_rate_max, "angle_limit": dom.angle_limit,
                               "saturation": dom.saturation, "level": dom.level,
                               "binding": dom.result.binding, "figure3_ratio": dom.figure3_ratio,
                               "contains_figure3": dom.contains_figure3, "scale": dom.result.scale,
                               "K": dom.K, "P": dom.P, "nonlinear_plant_figure3": dom_run},
            "table": [{"quantity": a, "paper_design": b, "certified_design": e} for a, b, e in rows],
            "robot_table": [dict(zip(["quantity", *self._robot_designs()], r, strict=True)) for r in self.robot],
            "tracking": {f"{k}, noise {n:g}": v.stats.as_dict() for (k, n), v in tr.items()},
            "torque_plant": {f"{k}, reaction {r}": {
                "nominal_success": m.nominal_success, "nominal_position_m": m.nominal_position,
                "nominal_last_second_angle_rad": m.nominal_final_angle, "limits": m.limits,
                "success": {n: v.tolist() for n, v in m.success.items()}} for (r, k), m in tq.items()},
            "montecarlo": {k: {"n": v.n, "success_rate": v.success_rate,
                               "percentiles_50_90_99": v.percentiles()} for k, v in mc.items()},
        }))

    def _robot_rows(self) -> list[tuple[str, ...]]:
        """The five designs side by side (issue 24): Figure 3, lemniscate from rest, Monte
        Carlo, torque-level plant with the reaction torque and 1 / 2 samples of delay."""
        names = list(self._robot_designs())
        f3, tr, mc = self.robot_figure3, self.beyond_tracking, self.beyond_montecarlo
        tsim, tkeys = self.robot_torque
        n5 = round(self.beyond_T / 0.01)

        def torque_cell(k: str, dl: float) -> str:
            st = tsim.states[tkeys.index((k, dl))]
            ang = np.rad2deg(np.abs(st[:, 2:4]).max(axis=1))
            if not np.all(np.isfinite(ang)) or ang.max() > 30:
                return "falls"
            pos = 1e3 * np.hypot(st[:, 0], st[:, 1])
            bad = np.nonzero((ang >= 1.0) | (pos >= 10.0))[0]
            settle = ("not settled" if bad.size and bad[-1] == len(ang) - 1
                      else f"settled at {tsim.t[bad[-1] + 1] if bad.size else 0.0:.2f} s")
            return f"{pos[min(n5, len(pos) - 1)]:.1f} mm at {self.beyond_T:g} s, {settle}"

        rows: list[tuple[str, ...]] = [
            (f"Fig. 3, position at {self.beyond_T:g} s [mm]",
             *(f"{1e3 * float(np.hypot(*f3[k].states[0, -1, :2])):.1f}" for k in names))]
        for noise in (0.0, self.noise_std):
            rows.append((f"lemniscate from rest, RMS e_x, e_y / max [mm] (noise {noise:g})",
                         *(f"{1e3 * tr[(k, noise)].stats.rms_ex:.1f}, {1e3 * tr[(k, noise)].stats.rms_ey:.1f} / "
                           f"{1e3 * max(tr[(k, noise)].stats.max_ex, tr[(k, noise)].stats.max_ey):.1f}"
                           for k in names)))
        bare = self.robust_without_delay
        rows.append((f"Monte Carlo success ({self.n_mc} robots, ±15 %)",
                     *(f"{100 * mc[k].success_rate:.1f} %" + (
                         f" (without the delay: {100 * bare.success_rate:.1f} %)" if k == self.ROBUST else "")
                       for k in names)))
        rows.append(("Monte Carlo final position, median / 99 % [mm]",
                     *(f"{1e3 * mc[k].percentiles((50, 99))['final_position_error'][0]:.1f} / "
                       f"{1e3 * mc[k].percentiles((50, 99))['final_position_error'][1]:.1f}" for k in names)))
        for dl in (1.0, 2.0):
            rows.append((f"torque plant, reaction torque, Fig. 3, {dl:g}-sample delay (settled: <1°, <10 mm)",
                         *(torque_cell(k, dl) for k in names)))
        from .firmware_cost import recorded_cost

        cost = recorded_cost()
        header = {"paper's design": "paper", "certified design": "certified",
                  "box design (±15 % robots, no delay)": "robust",
                  self.ROBUST: "robust_delay"}
        rows.append(("instructions per control step (Cortex-M3, QEMU)",
                     *(str(cost[header[k]]) if header.get(k) in cost else "—" for k in names)))
        rows.append(("certificate: radius, margin, solve CPU",
                     "LQR-then-verify (growth bound)",
                     *(f"{d.radius:g}, {d.certificate.margin:.2g}" for d in (self.certified, self.robust)),
                     f"{self.robust_delay.radius:g}, {self.robust_delay.certificate.margin:.2g}, "
                     f"{self.robust_delay_cpu:.1f} s",
                     f"{self.delay.radius:g}, {self.delay.design.certificate.margin:.2g}"))
        return rows

    def cmd_figures(self) -> None:
        from . import figures as F

        _log("  figures: writing PNGs ...")
        img = self.out / "img"
        taus, peaks = self.inner_sweep
        self.files += [
            F.fig_transient(self.figure3, img / "fig3_transient.png"),
            F.fig_tracking_xy(self.tracking, img / "fig5_tracking_xy.png"),
            F.fig_angles(self.tracking, img / "fig6_angles.png"),
            F.fig_errors(self.tracking, img / "fig7_errors.png"),
            F.fig_velocities(self.params, img / "figA1_velocities.png"),
            F.fig_poles(self.design, img / "poles.png"),
            F.fig_montecarlo(self.montecarlo, img / "montecarlo.png"),
            F.fig_inner_loop(taus, peaks, img / "inner_loop.png"),
        ]
        self.files += [  # beyond the paper: both designs
            F.fig_beyond_figure3(self.beyond_figure3, img / "beyond_fig3.png"),
            F.fig_beyond_tracking(self.beyond_tracking, img / "beyond_tracking.png"),
            F.fig_beyond_montecarlo(self.beyond_montecarlo, img / "beyond_montecarlo.png"),
            F.fig_beyond_realism(self.beyond_realism, img / "beyond_realistic.png"),
            F.fig_beyond_realism(self.beyond_torque_runs, img / "beyond_torque.png"),
        ]

    def cmd_export_header(self) -> None:
        from . import export

        if self.which in ("paper", "both", "all"):
            path = export.write_header(self.out, design=self.design)
            self.files.append(Path(path))
            self.rows.append(("C header (firmware), paper's design", str(path), "—"))
        if self.which in ("certified", "both", "all"):
            paths = export.write_certified_header(self.out, design=self.certified)
            self.files += paths
            self.rows.append(("C headers (firmware), certified design", ", ".join(str(q) for q in paths), "—"))
        if self.which in ("robust", "all"):
            path = export.write_robust_header(self.out, design=self.robust)
            self.files.append(Path(path))
            self.rows.append(("C header (firmware), box design (no delay)", str(path), "—"))
        if self.which in ("robust-delay", "all"):
            paths = export.write_delay_header(self.out, design=self.robust_delay)
            self.files += paths
            self.rows.append(("C headers (firmware), robust design with 1-sample delay",
                              ", ".join(str(q) for q in paths), "—"))

    def summary(self, elapsed: float) -> str:
        w0 = max([len(r[0]) for r in self.rows] + [8])
        w1 = max([len(r[1]) for r in self.rows] + [4])
        lines = [f"{'quantity':<{w0}}  {'ours':<{w1}}  paper", "-" * (w0 + w1 + 30)]
        lines += [f"{a:<{w0}}  {b:<{w1}}  {c}" for a, b, c in self.rows]
        if self.side:
            v0 = max(len(r[0]) for r in self.side)
            v1 = max(len(r[1]) for r in self.side)
            lines += ["", "Beyond the paper: the two designs side by side (nonlinear plant, Figure 4 scheme, "
                      f"τ = {1e3 * self.tau:g} ms)",
                      f"{'quantity':<{v0}}  {'paper design (LQR-then-verify)':<{v1}}  certified design",
                      "-" * (v0 + v1 + 40)]
            lines += [f"{a:<{v0}}  {b:<{v1}}  {c}" for a, b, c in self.side]
        if self.robot:
            heads = ("quantity", *self._robot_designs())
            w = [max(len(r[i]) for r in [heads, *self.robot]) for i in range(len(heads))]
            lines += ["", "The designs for the robot side by side (nonlinear plant, Figure 4 scheme, "
                      "unless stated; the robust design on the plant with the one sample of computation "
                      "delay it is designed for)", "  ".join(h.ljust(wi) for h, wi in zip(heads, w, strict=True)),
                      "-" * (sum(w) + 2 * len(w))]
            lines += ["  ".join(c.ljust(wi) for c, wi in zip(r, w, strict=True)) for r in self.robot]
        lines.append(f"{len(self.files)} files in {self.out}/ ; {elapsed:.1f} s")
        return "\n".join(lines)


def _add(p: argparse.ArgumentParser, *names: str) -> None:
    """Add the named options (each with its help text) to one subcommand."""
    spec: dict[str, tuple[tuple[str, ...], dict[str, Any]]] = {
        "out": (("--out",), {"default": "pendubot-results", "metavar": "DIR",
                             "help": "output folder, created if missing (default: pendubot-results)"}),
        "noise": (("--noise-std",), {"type": float, "default": 10.0, "metavar": "SIGMA",
                                     "help": "std of the Gaussian input noise on each wheel [rad/s²] (default: 10)"}),
        "seed": (("--seed",), {"type": int, "default": 0,
                               "help": "seed of every random draw (default: 0)"}),
        "tau": (("--tau",), {"type": float, "default": 0.002, "metavar": "SECONDS",
                             "help": "time constant of the motors' inner speed loop [s] (default: 0.002)"}),
        "quick": (("--quick",), {"action": "store_true",
                                 "help": "short runs with fewer samples (smoke tests; numbers not comparable)"}),
        "n_mc": (("--n-mc",), {"type": int, "default": 1000, "metavar": "N",
                               "help": "Monte Carlo runs (default: 1000)"}),
        "duration": (("--duration",), {"type": float, "default": 60.0, "metavar": "SECONDS",
                                       "help": "lemniscate tracking time [s] (default: 60, one figure-eight)"}),
        "which": (("--design",), {"choices": ("paper", "certified", "robust", "robust-delay", "both", "all"),
                                  "default": "all", "dest": "which",
                                  "help": "which design's header to write: both = paper and certified, "
                                          "robust = the box design's, robust-delay = the box robots' design "
                                          "with one sample of computation delay (gains and geometry), all = "
                                          "every one (default: all)"}),
    }
    for n in names:
        flags, kw = spec[n]
        p.add_argument(*flags, **kw)


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="pendubot",
        description="Pendubot case study (González-Cárdenas et al. 2024) reproduced with tstoolbox: "
        "an inverted pendulum on a self-balancing two-wheeled car (not Spong's two-link Pendubot).",
    )
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    sims = ("out", "noise", "seed", "tau", "quick")
    _add(sub.add_parser("design", help="the paper's design: LQR per vertex + verification; comparison "
                        "with the paper", description="The paper's design and its verification."), "out")
    _add(sub.add_parser("simulate", help="Figure 3 scenario, Monte Carlo over initial angles, inner-loop sweep",
                        description="Closed-loop simulations of the paper's design."), *sims, "n_mc")
    _add(sub.add_parser("track", help="lemniscate tracking on the nonlinear plant (paper's design)",
                        description="Lemniscate tracking with the paper's design."), *sims, "duration")
    _add(sub.add_parser("beyond", help="the certified design next to the paper's: certificate, Figure 3, "
                        "tracking, Monte Carlo over robots, realistic plant",
                        description="Beyond the paper: the certified design, side by side."),
         *sims, "n_mc", "duration")
    _add(sub.add_parser("figures", help="all PNG figures (computes what they need)",
                        description="All PNG figures."), *sims, "n_mc", "duration")
    _add(sub.add_parser("export-header", help="C headers with the gains for the STM32 firmware",
                        description="Write the firmware C headers."), "out", "which")
    _add(sub.add_parser("all", help="everything, end to end (both designs)",
                        description="The whole case study: both designs, simulations, tracking, "
                        "Monte Carlo, figures and headers."), *sims, "n_mc", "duration")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pendubot`` console script."""
    args = _parser().parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cs = CaseStudy(out, quick=getattr(args, "quick", False), noise_std=getattr(args, "noise_std", 10.0),
                   seed=getattr(args, "seed", 0), n_mc=getattr(args, "n_mc", 1000),
                   track_T=getattr(args, "duration", 60.0), tau=getattr(args, "tau", 0.002))
    cs.which = getattr(args, "which", "all")
    steps = {
        "design": ["design"],
        "simulate": ["simulate"],
        "track": ["track"],
        "beyond": ["beyond"],
        "figures": ["figures"],
        "export-header": ["export_header"],
        "all": ["design", "simulate", "track", "beyond", "figures", "export_header"],
    }[args.command]
    cs.steps = steps
    t0 = time.perf_counter()
    for i, step in enumerate(steps, 1):
        _log(f"[{i}/{len(steps)}] {step.replace('_', '-')}")
        getattr(cs, f"cmd_{step}")()
    print()
    print(cs.summary(time.perf_counter() - t0))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
