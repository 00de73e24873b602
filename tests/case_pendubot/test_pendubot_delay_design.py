"""The torque-level design (issue 24 item 2): certificate re-checked independently, and the
torque-level plant with the reaction torque and one / two samples of delay."""

from __future__ import annotations

import numpy as np
import pendubot
import pytest
from pendubot.delay_design import delay_design
from pendubot.torque import SENSOR_NOISE, TorquePlant, reaction_sigmas, simulate_torque_plant

import tstoolbox


@pytest.fixture(scope="module")
def dd() -> object:
    return delay_design()


def _delayed_model(sig: dict[str, float], cont: object = None) -> tuple[np.ndarray, np.ndarray]:
    """The ZOH + one-sample-delay model built here without `delay_design`: ξ = (z, u_{k-1}),
    ξ+ = [[Φ, Γ], [0, 0]] ξ + [0; I] u (Åström & Wittenmark §2.3, integer delay), of the
    continuous TS model ``cont`` (default: the nominal `certified_lpv`'s) with the pitch rows
    ``sig``."""
    from scipy.linalg import expm

    if cont is None:
        cont = tstoolbox.sector_nonlinearity(pendubot.certified.certified_lpv())
    A, B = np.array(cont.A), np.array(cont.B)  # type: ignore[attr-defined]
    A[:, 6, 2], A[:, 6, 3], A[:, 7, 2], A[:, 7, 3] = sig["sigma1"], sig["sigma2"], sig["sigma4"], sig["sigma5"]
    B[:, 6, :], B[:, 7, :] = sig["sigma3"], sig["sigma6"]
    Ad, Bd = [], []
    for Ai, Bi in zip(A, B, strict=True):
        M = expm(np.block([[Ai, Bi], [np.zeros((2, 10))]]) * 0.01)
        Ad.append(np.block([[M[:8, :8], M[:8, 8:]], [np.zeros((2, 10))]]))
        Bd.append(np.vstack([np.zeros((8, 2)), np.eye(2)]))
    return np.array(Ad), np.array(Bd)


def test_certificate_holds_under_random_switching_of_both_premises(dd: object) -> None:
    """V = ξᵀPξ contracts by the radius² at every sample for random heading-rate memberships
    and a random mix of the two pitch models (independently rebuilt ZOH + delay matrices), and
    the family's vertices are those matrices."""
    Ap, Bp = _delayed_model(pendubot.sigmas())
    Ar, Br = _delayed_model(reaction_sigmas())
    np.testing.assert_allclose(dd.family.A[[0, 2]], Ap, atol=1e-9)
    np.testing.assert_allclose(dd.family.A[[1, 3]], Ar, atol=1e-9)
    np.testing.assert_allclose(dd.family.B[[1, 3]], Br, atol=1e-12)
    rng = np.random.default_rng(0)
    P, K, r = dd.P, dd.K, dd.radius
    worst = 0.0
    xi = rng.standard_normal((200, 10))
    for _ in range(100):
        h = rng.uniform(size=(200, 1))
        lam = rng.uniform(size=(200, 1, 1))
        hh = np.concatenate([h, 1 - h], axis=1)
        Kb = np.einsum("nj,jmk->nmk", hh, K)
        A = lam * np.einsum("nj,jab->nab", hh, Ap) + (1 - lam) * np.einsum("nj,jab->nab", hh, Ar)
        Bm = lam * np.einsum("nj,jab->nab", hh, Bp) + (1 - lam) * np.einsum("nj,jab->nab", hh, Br)
        nxt = np.einsum("nab,nb->na", A + Bm @ Kb, xi)
        v0 = np.einsum("na,ab,nb->n", xi, P, xi)
        v1 = np.einsum("na,ab,nb->n", nxt, P, nxt)
        worst = max(worst, float((v1 / v0).max()))
        xi = nxt / np.sqrt(v1)[:, None]
    assert worst <= r**2 * (1 + 1e-9)


def test_torque_plant_settles_with_one_sample_and_survives_two(dd: object) -> None:
    """Figure 3 on the torque-level plant with the reaction torque: settled (|θ1|, |θ2| < 1°,
    position < 10 mm) from 5 s on with one sample of delay and with two (measured: settled at
    4.69 s and 4.53 s); with sensor noise ×1 within 10 mm at 5 s and within 1° over 4–5 s
    (measured 9.3 mm, 0.68°; the noise makes the tilt jitter up to about 1° later). (The
    certified design does not settle: still ~10° in the 5th second, beyond.md.)"""
    x0 = pendubot.initial_state()
    delays = np.array([1.0, 1.0, 2.0, 2.0])
    noisy = np.array([False, True, False, True])
    sim = simulate_torque_plant(dd.controller, np.repeat(x0[None], 4, axis=0), T=6.0,
                                plant=TorquePlant(reaction=True), delay=delays,
                                sensor_noise=noisy[:, None] * SENSOR_NOISE, seed=0)
    for st, with_noise in zip(sim.states, noisy, strict=True):
        after = slice(400, 501) if with_noise else slice(500, None)
        assert np.rad2deg(np.abs(st[after, 2:4]).max()) < 1.0
        pos = np.hypot(st[:, 0], st[:, 1])
        assert (pos[500] if with_noise else pos[500:].max()) < 0.010


def test_states_its_validity_region(dd: object) -> None:
    # the slab |ζ| ≤ Ω on the first 8 states (tests/case_pendubot/test_pendubot_validity.py)
    from pendubot.certified import validity_slab

    res = dd.design
    np.testing.assert_array_equal(res.model.validity.H, validity_slab(n_states=10).H)
    assert not any("validity region is not known" in w for w in res.warnings), res.warnings
    assert "no validity region" not in res.summary() and "validity region" in res.summary()


def test_box_delay_design_holds_on_each_delayed_robot_built_independently() -> None:
    """`box_delay_design` on two box robots, both pitch models: each robot's ZOH + delay model
    built here (scipy expm, its own `certified_lpv` at ζ = ±ρΩ, ρ its r/w over the nominal) and
    the Tanaka–Wang conditions with the design's X and gains, ‖L⁻¹ G L‖₂ < radius."""
    from pendubot.delay_design import box_delay_design
    from pendubot.robust import VARIED_PARAMETERS
    from scipy.linalg import expm

    robots = ("0000000000", "----------")  # nominal and every parameter −15 % (ρ = 1)
    d = box_delay_design(robots=robots, radius=0.998)
    assert d.status == "feasible" and d.family.n_vertices == 8
    L = np.linalg.cholesky(d.X)
    p = pendubot.Parameters()
    worst = 0.0
    for row in robots:
        f = [1.15 if c == "+" else 0.85 if c == "-" else 1.0 for c in row]
        q = p.replace(**{k: getattr(p, k) * x for k, x in zip(VARIED_PARAMETERS, f, strict=True)})
        rho = (q.r / q.w) / (p.r / p.w)
        cont = tstoolbox.sector_nonlinearity(pendubot.certified.certified_lpv(q, heading_rate_max=rho))
        for sig in (pendubot.sigmas(q), reaction_sigmas(q)):
            A, B = np.array(cont.A), np.array(cont.B)
            A[:, 6, 2], A[:, 6, 3], A[:, 7, 2], A[:, 7, 3] = (sig["sigma1"], sig["sigma2"], sig["sigma4"],
                                                              sig["sigma5"])
            B[:, 6, :], B[:, 7, :] = sig["sigma3"], sig["sigma6"]
            G = []
            for Ai, Bi in zip(A, B, strict=True):
                M = expm(np.block([[Ai, Bi], [np.zeros((2, 10))]]) * 0.01)
                Ad = np.block([[M[:8, :8], M[:8, 8:]], [np.zeros((2, 10))]])
                Bd = np.vstack([np.zeros((8, 2)), np.eye(2)])
                G.append((Ad, Bd))
            for i in range(2):
                for j in range(2):
                    Gij = 0.5 * (G[i][0] + G[i][1] @ d.K[j] + G[j][0] + G[j][1] @ d.K[i])
                    worst = max(worst, float(np.linalg.norm(np.linalg.solve(L, Gij @ L), 2)))
    assert worst < d.radius, worst
    with pytest.raises(tstoolbox.InvalidInputError, match="pitch"):
        box_delay_design(robots=robots, pitch="motor")


def _robot_delayed_models(row: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """The box robot ``row``'s ZOH + one-sample-delay vertex models (paper's and reaction pitch
    rows, in that order), built here with scipy expm as in the test above."""
    from pendubot.robust import VARIED_PARAMETERS

    p = pendubot.Parameters()
    f = [1.15 if c == "+" else 0.85 if c == "-" else 1.0 for c in row]
    q = p.replace(**{k: getattr(p, k) * x for k, x in zip(VARIED_PARAMETERS, f, strict=True)})
    rho = (q.r / q.w) / (p.r / p.w)
    cont = tstoolbox.sector_nonlinearity(pendubot.certified.certified_lpv(q, heading_rate_max=rho))
    return [_delayed_model(sig, cont) for sig in (pendubot.sigmas(q), reaction_sigmas(q))]


def test_box_pdlf_design_holds_per_robot_and_settles_the_torque_plant() -> None:
    """`box_pdlf_design` on two box robots at radius 0.995: on each robot's and pitch model's
    delayed model (built here), V_b = ξᵀ X_b⁻¹ ξ with that model's own X_b contracts by ≤ 0.995²
    at every sample under random heading-rate memberships (the robot-dependent Lyapunov
    function); the torque plant with the reaction torque settles within 5 s with one sample of
    delay and stays up with two (measured: settled at 3.95 s and 3.84 s)."""
    from pendubot.delay_design import box_pdlf_design

    robots = ("0000000000", "----------")
    d = box_pdlf_design(robots=robots, radius=0.995)
    assert d.status == "feasible" and d.X.shape == (4, 10, 10)
    models = [m for row in robots for m in _robot_delayed_models(row)]
    for b, (Ap, Bp) in enumerate(models):
        np.testing.assert_allclose(d.family.A[[b, 4 + b]], Ap, atol=1e-9)
        np.testing.assert_allclose(d.family.B[[b, 4 + b]], Bp, atol=1e-12)
    rng = np.random.default_rng(0)
    worst = 0.0
    for (Ap, Bp), P in zip(models, d.P, strict=True):
        xi = rng.standard_normal((100, 10))
        for _ in range(60):
            h = rng.uniform(size=(100, 1))
            hh = np.concatenate([h, 1 - h], axis=1)
            Kb = np.einsum("nj,jmk->nmk", hh, d.K)
            A = np.einsum("nj,jab->nab", hh, Ap) + np.einsum("nj,jab->nab", hh, Bp) @ Kb
            nxt = np.einsum("nab,nb->na", A, xi)
            v0 = np.einsum("na,ab,nb->n", xi, P, xi)
            v1 = np.einsum("na,ab,nb->n", nxt, P, nxt)
            worst = max(worst, float((v1 / v0).max()))
            xi = nxt / np.sqrt(v1)[:, None]
    assert worst <= 0.995**2 * (1 + 1e-9), worst
    x0 = pendubot.initial_state()
    sim = simulate_torque_plant(d.controller, np.repeat(x0[None], 2, axis=0), T=6.0,
                                plant=TorquePlant(reaction=True), delay=np.array([1.0, 2.0]),
                                seed=0)
    for st in sim.states:
        assert np.all(np.isfinite(st))
        assert np.rad2deg(np.abs(st[500:, 2:4]).max()) < 1.0
        assert np.hypot(st[500:, 0], st[500:, 1]).max() < 0.010


def test_the_delay_design_exports_and_its_compiled_step_is_its_law(dd: object, tmp_path) -> None:
    # write_delay_header takes any DelayDesign: delay_design() (4 vertices: both pitch models,
    # look-ahead 5 cm) gives a header and a geometry with its own d, and certified_step.c built
    # with them is its DelayedController (memory over sequences; tests/case_pendubot/
    # test_pendubot_firmware.py derives the float32 bounds)
    import sys
    from pathlib import Path

    from pendubot import export

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "codegen"))
    import cbuild
    from test_pendubot_firmware import HERE, _delay_check, _delay_expected, _delay_vectors, _parse

    paths = export.write_delay_header(tmp_path, design=dd, stem="delay_pendubot")
    assert [p.name for p in paths] == ["delay_pendubot.h", "delay_pendubot_geometry.h"]
    assert "#define CERT_LOOKAHEAD 0.05f" in paths[1].read_text()
    head = " ".join(" ".join(ln.lstrip(" *").split()) for ln in paths[0].read_text().splitlines())
    assert "on 2 exact ZOH models with one sample of input delay (unscheduled premises: reaction)" in head
    if cbuild.missing_tools("gcc"):
        pytest.skip("no host C compiler: gcc not found on PATH")
    fw = export.FIRMWARE_DIR
    for name in ("certified_step.c", "certified_step.h"):
        (tmp_path / name).write_text((fw / name).read_text())
    data = _delay_vectors(tmp_path / "vectors.h")
    exe = tmp_path / "host"
    cbuild._run(["gcc", *cbuild.HOST_CFLAGS, '-DCERT_GAINS_HEADER="delay_pendubot.h"',
                 '-DCERT_GEOMETRY_HEADER="delay_pendubot_geometry.h"', "-I", tmp_path, "-include",
                 tmp_path / "vectors.h", HERE / "c" / "cert_driver.c", tmp_path / "certified_step.c",
                 "-lm", "-o", exe])
    _delay_check(_parse(cbuild._run([exe]), len(data["x"])), _delay_expected(dd, data))
