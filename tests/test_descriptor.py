"""Descriptor TS models of mechanical plants (issue 23, item 4): ``from_sympy(...,
mass_matrix=M)``, the proof that ``E(v)`` is nonsingular, the descriptor PDC theorem
(Taniguchi, Tanaka, Ohtake & Wang 2001) checked against the nonlinear plant by sampling and
simulation, verification with Farkas proofs, and the C law compiled with gcc.

The cart-pendulum: ``M(θ) [ẍ; θ̈] = [u + m l θ̇² sin θ − b ẋ; m g l sin θ]``, ``M = [[M_c + m,
m l cos θ], [m l cos θ, m l²]]``."""

from __future__ import annotations

import dataclasses
import importlib.util
import pickle
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import sympy as sp

import tstoolbox as ts

MC, MP, L, G, FR = 1.0, 0.1, 0.5, 9.81, 0.1
X, TH, XD, THD, U = sp.symbols("x theta xd thetad u")
BOX = {X: (-1, 1), TH: (-0.5, 0.5), XD: (-2, 2), THD: (-2, 2)}
LO = np.array([-1.0, -0.5, -2.0, -2.0])
ALPHA = 0.3


def _equations(scale: float = 1.0) -> tuple[sp.Matrix, list[sp.Expr]]:
    """``M``, ``f`` (both sides times ``scale``: the same plant)."""
    M = sp.Matrix([[MC + MP, MP * L * sp.cos(TH)], [MP * L * sp.cos(TH), MP * L**2]])
    f = [U + MP * L * THD**2 * sp.sin(TH) - FR * XD, MP * G * L * sp.sin(TH)]
    return scale * M, [scale * e for e in f]


def plant(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The nonlinear cart-pendulum in closed form (Cramer's rule), independent of sympy."""
    x, u = np.atleast_2d(x), np.atleast_2d(u)
    c, s = np.cos(x[:, 1]), np.sin(x[:, 1])
    a11, a12, a22 = MC + MP, MP * L * c, MP * L**2
    f1 = u[:, 0] + MP * L * x[:, 3] ** 2 * s - FR * x[:, 2]
    f2 = MP * G * L * s
    det = a11 * a22 - a12**2
    return np.stack([x[:, 2], x[:, 3], (a22 * f1 - a12 * f2) / det,
                     (a11 * f2 - a12 * f1) / det], axis=1)


@pytest.fixture(scope="module")
def model() -> ts.TSDescriptorModel:
    M, f = _equations()
    return ts.from_sympy(f, [X, TH, XD, THD], [U], BOX, mass_matrix=M)


@pytest.fixture(scope="module")
def design(model):
    return ts.descriptor_pdc_synthesis(model, decay_rate=ALPHA, max_gain=100.0)


def _samples(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(LO, -LO, size=(n, 4))


def test_descriptor_model_reproduces_the_nonlinear_vector_field(model):
    assert (model.n_vertices, model.n_e_vertices) == (4, 2)
    assert [q.name for q in model.e_premises] == ["cos_theta"]
    assert model.invertibility.which == "identity"  # blockdiag(I, M_k) ≻ 0 at every vertex
    x = _samples(500, 1)
    u = np.random.default_rng(2).normal(size=(500, 1)) * 5.0
    want = plant(x, u)
    got = model.vector_field(x, u)
    assert np.max(np.abs(got - want) / (np.abs(want) + 1e-9)) < 1e-9
    # E(x) is the mass matrix itself, not a bound of it
    Ez = model.matrices(x)[0]
    assert np.allclose(Ez[:, 2:, 2:, ][:, 0, 1], MP * L * np.cos(x[:, 1]), rtol=1e-12)
    assert np.allclose(Ez[:, :2, :2], np.eye(2))


def test_design_decreases_v_along_the_nonlinear_plant_at_sampled_states(model, design):
    """V = xᵀPx, V' + 2αV < 0 on the *nonlinear* closed loop at random states of the box (no
    LMI: the plant in closed form and the law as PDCController evaluates it)."""
    assert design.status == "feasible" and design.K.shape == (8, 1, 4)
    assert not design.warnings
    ctrl = ts.PDCController(design.law_model, design)
    x = _samples(4000, 3)
    xdot = plant(x, ctrl(x))
    P = design.P
    vdot = 2 * np.einsum("ni,ij,nj->n", x, P, xdot)
    v = np.einsum("ni,ij,nj->n", x, P, x)
    assert np.all(vdot + 2 * ALPHA * v < 0)
    # the law is the double sum Σ_j Σ_k h_j v_k K_jk x
    z = model.rhs.premise_values(x[:3])
    ze = model._left.premise_values(x[:3])
    h, v_ = model.memberships(z), model.e_memberships(ze)
    K = design.K.reshape(4, 2, 1, 4)
    u = np.einsum("nj,nk,jkab,nb->na", h, v_, K, x[:3])
    assert np.allclose(ctrl(x[:3]), u, rtol=1e-12, atol=1e-12)


def test_design_stabilizes_the_nonlinear_plant_in_simulation(design):
    """From the boundary of the largest level set V = c inside the validity region (where the
    certificate says the plant stays): the runs stay there and V ≤ V0 e^{−2αt}."""
    ctrl = ts.PDCController(design.law_model, design)
    P = design.P
    c = design.model.validity.max_level(P)
    d = np.random.default_rng(4).normal(size=(4, 4))
    x0 = d * np.sqrt(0.999 * c / np.einsum("ni,ij,nj->n", d, P, d))[:, None]
    res = ts.simulate(plant, ctrl, x0, 8.0, output_dt=0.05, n_sub=2)
    assert not np.any(res.left_validity)
    V = np.einsum("ntj,jk,ntk->nt", res.x, P, res.x)
    bound = V[:, :1] * np.exp(-2 * ALPHA * res.t)[None]  # the certified V ≤ V0 e^{−2αt}
    assert np.all(V <= bound * (1 + 1e-6) + 1e-12 * V[:, :1])
    assert np.all(V[:, -1] < 0.05 * V[:, 0])


def test_verification_certifies_the_gains_and_refuses_zero_gains_with_farkas(model, design):
    ok = ts.verify_descriptor_pdc(model, design, decay_rate=ALPHA / 2)
    assert ok.status == "feasible"
    bad = ts.verify_descriptor_pdc(model, np.zeros((8, 1, 4)))  # the upright is unstable
    assert bad.status == "infeasible"
    assert bad.certificate.dual is not None and bad.certificate.dual.passed
    with pytest.raises(ts.InvalidInputError, match=r"K must have shape \(r·r_e, m, n\)"):
        ts.verify_descriptor_pdc(model, np.zeros((4, 1, 4)))


def test_verdict_does_not_depend_on_the_units_of_the_equation(model, design):
    """Both sides × 1e±10 (the same plant): the same verdicts."""
    for c in (1e-10, 1e10):
        scaled = ts.TSDescriptorModel(c * model.E, c * model.A, c * model.B,
                                      premises=model.premises, e_premises=model.e_premises,
                                      validity=model.validity)
        assert ts.verify_descriptor_pdc(scaled, design.K, decay_rate=ALPHA).status == "feasible"
    assert ts.verify_descriptor_pdc(scaled, np.zeros((8, 1, 4))).status == "infeasible"


def test_verdict_does_not_depend_on_the_units_of_each_equation(model, design):
    """Only the dynamic rows × 1e±10 (the kinematic rows q' = q̇ stay at 1: the same plant, the
    mass-matrix equations in other units): the same verdicts. Before the rows were equilibrated
    in the premultiplier, the balanced κ(Ē) of 1e10 sent the problem to S = I: "inaccurate"."""
    for c in (1e-10, 1e10):
        R = np.diag([1.0, 1.0, c, c])
        scaled = ts.TSDescriptorModel(R @ model.E, R @ model.A, R @ model.B,
                                      premises=model.premises, e_premises=model.e_premises,
                                      validity=model.validity)
        assert ts.verify_descriptor_pdc(scaled, design.K, decay_rate=ALPHA).status == "feasible"
        assert ts.verify_descriptor_pdc(scaled, np.zeros((8, 1, 4))).status == "infeasible"


def test_verdict_does_not_depend_on_time_or_input_units(model, design):
    """A, B × c (time in other units: the decay rate × c) and B × s (inputs: K / s)."""
    for c in (1e-8, 1e8):
        fast = ts.TSDescriptorModel(model.E, c * model.A, c * model.B, premises=model.premises,
                                    e_premises=model.e_premises, validity=model.validity)
        ok = ts.verify_descriptor_pdc(fast, design.K, decay_rate=c * ALPHA / 2)
        assert ok.status == "feasible" and ok.margin > 1e-5
        assert ts.verify_descriptor_pdc(fast, np.zeros((8, 1, 4))).status == "infeasible"
    for s in (1e-6, 1e6):
        other = ts.TSDescriptorModel(model.E, model.A, s * model.B, premises=model.premises,
                                     e_premises=model.e_premises, validity=model.validity)
        assert ts.verify_descriptor_pdc(other, design.K / s, decay_rate=ALPHA / 2).status == \
            "feasible"


def test_verdict_does_not_depend_on_state_units(model, design):
    t = np.array([1e3, 1.0, 1e-3, 10.0])  # x = T x̃: E, A → T⁻¹ E T, T⁻¹ A T, B → T⁻¹ B
    Ti = 1 / t
    bare = ts.TSDescriptorModel(Ti[:, None] * model.E * t, Ti[:, None] * model.A * t,
                                Ti[:, None] * model.B, premises=model.premises,
                                e_premises=model.e_premises)  # (no validity: LMIs only)
    K2 = design.K * t  # u = K x = K T x̃
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the validity region is not known: a warning
        # at α/2 (at the design's own α the margin is ~1e-5: a boundary case for any solver)
        assert ts.verify_descriptor_pdc(bare, K2, decay_rate=ALPHA / 2).status == "feasible"


def test_verdict_does_not_depend_on_last_digit_rounding(model, design):
    # the state-scaled verification of test_verdict_does_not_depend_on_state_units, its data
    # perturbed by 2e-16 relative (rounding): the first solve was posed in the units of the
    # engine's Riccati hint (for synthesis) and came back "inaccurate", and the re-solve in the
    # answer's own units was a coin flip (feasible 2.5e-4 / inaccurate 1e-8 … 1e-14); with the
    # closed loop's Lyapunov hint every perturbation gives the same verdict
    t = np.array([1e3, 1.0, 1e-3, 10.0])
    Ti = 1 / t
    for seed in range(4):
        g = np.random.default_rng(seed)

        def e(a, g=g):
            return a * (1 + 2e-16 * g.standard_normal(a.shape))

        bare = ts.TSDescriptorModel(e(Ti[:, None] * model.E * t), e(Ti[:, None] * model.A * t),
                                    e(Ti[:, None] * model.B), premises=model.premises,
                                    e_premises=model.e_premises)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the validity region is not known
            cert = ts.verify_descriptor_pdc(bare, design.K * t, decay_rate=ALPHA / 2).certificate
        assert cert.status == "feasible", (seed, cert.status, cert.margin)
        assert cert.margin > 1e-5, (seed, cert.margin)


def test_singular_hull_is_refused_naming_e():
    c = ts.Premise("c", (-1.0, 1.0))
    E = [np.diag([1.0, -1.0]), np.eye(2)]  # E(v) = diag(1, 2v − 1): singular at v = 1/2
    with pytest.raises(ts.InvalidInputError, match=r"E: E\(v\) = Σ v_k E_k is not proven "
                                                    r"nonsingular"):
        ts.TSDescriptorModel(E, np.zeros((1, 2, 2)), np.ones((2, 1)), e_premises=[c])
    # a non-symmetric E whose hull is nonsingular: proven with S = Ē⁻¹, not with S = I
    R = np.array([[0.0, -1.0], [1.0, 0.0]])
    ok = ts.TSDescriptorModel([R, 1.2 * R], np.zeros((1, 2, 2)), np.ones((2, 1)),
                              e_premises=[c])
    assert ok.invertibility.which == "mean inverse"
    # units: E × 1e±10 gives the same verdicts
    for s in (1e-10, 1e10):
        assert ts.prove_invertible(np.array([R, 1.2 * R]) * s).which == "mean inverse"
        with pytest.raises(ts.InvalidInputError):
            ts.prove_invertible(np.array(E) * s)


def test_descriptor_model_is_refused_where_a_standard_model_is_expected(model):
    with pytest.raises(ts.InvalidInputError, match=r"model must be a tstoolbox\.TSModel"):
        ts.pdc_synthesis(model)
    with pytest.raises(ts.InvalidInputError, match=r"model must be a tstoolbox\.TSDescriptorModel"):
        ts.descriptor_pdc_synthesis(model.rhs)
    M, f = _equations()
    with pytest.raises(ts.InvalidInputError, match=r"mass_matrix must be 2×2"):
        ts.from_sympy(f, [X, TH, XD, THD], [U], BOX, mass_matrix=sp.eye(3))
    with pytest.raises(ts.InvalidInputError, match="states must be the k positions"):
        ts.from_sympy(f, [X, TH, XD], [U], BOX, mass_matrix=M)
    with pytest.raises(ts.InvalidInputError, match="does not take outputs"):
        ts.from_sympy(f, [X, TH, XD, THD], [U], BOX, mass_matrix=M, outputs=[X])


def test_design_pickles_and_summarizes(design):
    back = pickle.loads(pickle.dumps(design))
    assert np.array_equal(back.K, design.K)
    assert "4 + 2 descriptor rules" in design.summary()


def test_c_header_of_the_descriptor_law_compiles_and_matches(design, tmp_path: Path):
    import shutil
    import subprocess

    if shutil.which("gcc") is None:
        pytest.skip("no host C compiler: gcc not found on PATH")
    header = ts.export_c_header(design, tmp_path / "desc.h", "desc")
    text = header.read_text()
    assert "#define DESC_NR 8" in text and "#define DESC_NZ 3" in text
    x = _samples(64, 5).astype(np.float32)
    rows = ",\n".join("{" + ", ".join(f"{v:.9e}f" for v in row) + "}" for row in x)
    src = tmp_path / "main.c"
    src.write_text(
        "#include <stdio.h>\n"
        f"static const float xs[64][4] = {{\n{rows}\n}};\n"
        "int main(void)\n{\n    int k;\n    for (k = 0; k < 64; ++k) {\n"
        "        float u[1];\n        desc_control_state(xs[k], u);\n"
        "        printf(\"%.9e\\n\", (double)u[0]);\n    }\n    return 0;\n}\n")
    exe = tmp_path / "main"
    subprocess.run(["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic",
                    "-include", str(header), str(src), "-lm", "-o", str(exe)], check=True,
                   capture_output=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    u_c = np.array([float(v) for v in out.split()])
    ctrl = ts.PDCController(design.law_model, design)
    u_py = ctrl(x.astype(float))[:, 0]
    scale = np.abs(design.K).max() * np.abs(x).max()
    assert np.max(np.abs(u_c - u_py)) < 1e-5 * scale


def test_summary_says_which_rules(model):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        d = ts.descriptor_pdc_synthesis(model, max_gain=100.0)
    assert d.status == "feasible"
    assert d.law_model.n_vertices == 8
    assert [q.name for q in d.law_model.premises] == ["sinc_theta", "thetadsq_sinc_theta",
                                                      "cos_theta"]


def _benchmark() -> Any:
    spec = importlib.util.spec_from_file_location(
        "bench_descriptor", Path(__file__).resolve().parents[1] / "benchmarks" / "descriptor.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_pendubot_pitch_descriptor_model_reproduces_its_mass_matrix_and_dynamics():
    """benchmarks/descriptor.py's pendubot pitch model (docs/pendubot/beyond.md) against the
    case study's own numpy mass matrix and M⁻¹ f, at random states of the box."""
    from pendubot.mass_matrix import mass_matrix
    from pendubot.parameters import Parameters

    desc, _ = _benchmark().pendubot_pitch(0.3, standard=False, n_checks=200)
    assert (desc.n_vertices, desc.n_e_vertices) == (64, 2)
    p = Parameters()
    x = np.random.default_rng(6).uniform([-0.3, -0.3, -2, -2], [0.3, 0.3, 2, 2], size=(300, 4))
    a = np.random.default_rng(7).normal(size=(300, 1)) * 50.0
    Mq = mass_matrix(x[:, 0], x[:, 1], p)
    assert np.allclose(desc.matrices(x)[0][:, 2:, 2:], Mq, rtol=1e-12, atol=0)
    t1, t2, w1, w2 = x.T
    c1, c2, k = p.m1 * p.l1 + p.m2 * p.L1, p.m2 * p.l2, p.m2 * p.L1 * p.l2
    f = np.stack([p.g * c1 * np.sin(t1) - p.r / 2 * a[:, 0] * c1 * np.cos(t1)
                  - k * np.sin(t1 - t2) * w2**2,
                  p.g * c2 * np.sin(t2) - p.r / 2 * a[:, 0] * c2 * np.cos(t2)
                  + k * np.sin(t1 - t2) * w1**2], axis=1)
    want = np.hstack([x[:, 2:], np.linalg.solve(Mq, f[..., None])[..., 0]])
    got = desc.vector_field(x, a)
    assert np.max(np.abs(got - want) / (np.abs(want) + 1e-9)) < 1e-9


# ------------------------------------------- the closed loop as users run it: simulate(design)
def _on_level_set(design: Any, n: int, seed: int) -> np.ndarray:
    """``n`` states on ``V = 0.999 c``, the largest level set inside the validity box."""
    c = design.model.validity.max_level(design.P)
    d = np.random.default_rng(seed).normal(size=(n, 4))
    return d * np.sqrt(0.999 * c / np.einsum("ni,ij,nj->n", d, design.P, d))[:, None]


def _scale(run: Any) -> float:
    return float(np.nanmax(np.abs(run.x)))


def test_simulate_takes_the_descriptor_design_alone(design):
    """``simulate(design, x0, T)`` runs ``E(v) x' = A(h) x + B(h) u`` (a linear solve per
    step) under the descriptor law: the trajectories of the hand-built loop on the nonlinear
    plant, ``PDCController(design.law_model, design)``, to rounding; a run that leaves the
    premise box stops at the same time in both."""
    x0 = np.vstack([_on_level_set(design, 3, 7), [0.0, 0.45, 0.0, 2.0]])  # the last one exits
    ctrl = ts.PDCController(design.law_model, design)
    run = ts.simulate(design, x0, 3.0, output_dt=0.05, n_sub=2)
    hand = ts.simulate(plant, ctrl, x0, 3.0, output_dt=0.05, n_sub=2)
    assert run.plant == "ts-descriptor" and hand.plant == "nonlinear"
    assert run.left_box.tolist() == hand.left_box.tolist() == [False, False, False, True]
    np.testing.assert_allclose(run.exit_time, hand.exit_time, rtol=1e-9)
    assert not run.left_validity[:3].any()
    assert np.array_equal(np.isnan(run.x), np.isnan(hand.x))
    assert np.nanmax(np.abs(run.x - hand.x)) <= 1e-12 * _scale(hand)
    assert np.nanmax(np.abs(run.u - hand.u)) <= 1e-12 * float(np.nanmax(np.abs(hand.u)))
    assert run.state_names == ("x", "theta", "xd", "thetad")
    # the descriptor model as the plant of a given controller is the same loop
    same = ts.simulate(design.model, ctrl, x0, 3.0, output_dt=0.05, n_sub=2)
    assert np.array_equal(same.x, run.x, equal_nan=True)


def test_simulate_descriptor_plant_with_a_disturbance_and_solve_ivp(design):
    """``Bw`` enters the right-hand side, ``E(v) x' = A x + B u + Bw w``: a force on the cart
    is the plant's ``u + w``; and the accuracy-controlled integrator runs the same loop."""
    x0 = _on_level_set(design, 2, 8)
    ctrl = ts.PDCController(design.law_model, design)

    def w(t: float) -> np.ndarray:
        return np.array([0.5 * np.sin(3.0 * t)])

    run = ts.simulate(design, x0, 1.0, output_dt=0.05, method="solve_ivp", disturbance=w,
                      Bw=design.model.B[0])
    hand = ts.simulate(lambda x, u, ww: plant(x, u + ww), ctrl, x0, 1.0, output_dt=0.05,
                       method="solve_ivp", disturbance=w)
    assert np.abs(run.x - hand.x).max() <= 1e-6 * _scale(hand)  # rtol 1e-8 of each run
    quiet = ts.simulate(design, x0, 1.0, output_dt=0.05, method="solve_ivp")
    assert np.abs(run.x - quiet.x).max() > 1e-3 * _scale(hand)  # w acts


def test_descriptor_plant_to_iosys_closes_the_loop_with_interconnect(design):
    control = pytest.importorskip("control")
    x0 = _on_level_set(design, 1, 9)[0]
    plant_sys = design.model.to_iosys()
    assert plant_sys.input_labels == ["u"] and plant_sys.state_labels == ["x", "theta", "xd",
                                                                          "thetad"]
    ctrl = ts.PDCController(design.law_model, design)
    cl = control.interconnect([plant_sys, ctrl.to_iosys()], inplist=[],
                              outlist=list(plant_sys.output_labels))
    t = np.linspace(0.0, 1.0, 21)
    resp = control.input_output_response(cl, t, 0.0, x0,
                                         solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12})
    ours = ts.simulate(design, x0, 1.0, output_dt=0.05, n_sub=10)
    np.testing.assert_allclose(resp.states.T, ours.x[0], atol=1e-8 * _scale(ours))
    with pytest.raises(ts.OutOfBoundsError):
        plant_sys.dynamics(0.0, [0.0, 0.7, 0.0, 0.0], [0.0])


def test_descriptor_design_without_its_model_and_descriptor_controller_name_the_fix(model,
                                                                                      design):
    loaded = dataclasses.replace(design, model=None)
    with pytest.raises(ts.InvalidInputError,
                       match=re.escape("PDCController(model.law_model(), design), x0, T)")):
        ts.simulate(loaded, np.zeros(4), 1.0)
    run = ts.simulate(model, ts.PDCController(model.law_model(), loaded), np.full(4, 0.05),
                      0.5, output_dt=0.05)
    assert np.array_equal(run.x, ts.simulate(design, np.full(4, 0.05), 0.5, output_dt=0.05).x)
    with pytest.raises(ts.InvalidInputError,
                       match=re.escape("pass PDCController(model.law_model(), design)")):
        ts.PDCController(model, design)
    # the state-feedback design's other consumers say why, not that the model is unknown
    with pytest.raises(ts.InvalidInputError, match=r"was made on a descriptor model"):
        ts.diagnose(design)
    with pytest.raises(ts.InvalidInputError, match=r"DescriptorPDCDesign has no gains K and L"):
        ts.ObserverController(design)


def test_simulate_constant_descriptor_design_is_the_matrix_exponential():
    """No premise on either side: ``E x' = (A + B K) x``, exactly ``expm(E⁻¹(A + BK) t) x0``."""
    from scipy.linalg import expm

    E, A, B = np.diag([1.0, 2.0]), np.array([[0.0, 1.0], [-1.0, -0.5]]), np.array([[0.0], [1.0]])
    d = ts.descriptor_pdc_synthesis(ts.TSDescriptorModel(E, A, B), decay_rate=0.1)
    run = ts.simulate(d, [1.0, 0.0], 2.0, output_dt=0.01)
    exact = expm(2.0 * np.linalg.solve(E, A + B @ d.K[0])) @ [1.0, 0.0]
    assert np.abs(run.x[0, -1] - exact).max() < 1e-12
