#!/usr/bin/env python
"""Mutation testing of the verdict-critical code (issue 30, item 7).

A catalogue of hand-written single-point mutants (`MUTANTS`) over the modules that decide a
verdict: the margin rule and the Farkas check (``tstoolbox/lmi/engine/certificate.py``), the
one exact implied-pair rule and the combinations (``blocks/combine.py``, ``blocks/relaxations.py``
with Tanaka–Ikeda–Wang, ``blocks/conditions.py``, ``problems/hinf.py``), the default bounds as
normalizations (``blocks/bounds.py``, ``problems/pdc.py``), the re-checks
(``engine/pipeline.py``, ``engine/results.py``), the bracket proofs (class ``bisection:*``:
``engine/optimize.py``, the one certified routine every bisection — H∞ γ, decay rate, domain
size, LQR-then-verify's radius — runs through, on ``engine/bisect.py``), the regions and
the stability-region rule (``tstoolbox/model/regions.py``), ``domain_of_attraction``'s rules
(``problems/domain.py``) and the premise-bound check (``tstoolbox/model/validity.py``).

Each mutant replaces one exact source snippet (it must occur exactly once in its file) and
names the tests that should notice. For every mutant the script

1. applies it to a *temporary copy* of the tree (the working tree is never touched),
2. runs its targeted tests there (``pytest -x``, with a timeout),
3. records ``killed`` (a test failed or errored), ``survived`` (all passed), ``timeout`` or
   ``stale`` (the snippet no longer occurs exactly once: the catalogue must be updated).

Equivalent mutants (no input can tell them apart from the original) are in the catalogue with
the reason and are not run; they are excluded from the score. The score is
``killed / (total − equivalent)`` per module and per mutant class; ``timeout`` counts as
killed (the mutant changed the behaviour) but is reported separately. ``stale`` mutants are
errors: the exit status is 1 when any mutant is stale or survives.

Usage::

    python tools/mutation.py                     # run every mutant (a few minutes)
    python tools/mutation.py --list              # the catalogue, without running
    python tools/mutation.py --module regions    # only the mutants of tstoolbox/model/regions.py
    python tools/mutation.py --id cert-farkas-constant-sign
    python tools/mutation.py --json out.json --markdown   # results + the docs table

``tests/test_mutation_catalogue.py`` checks, without running any mutant, that every snippet
still occurs exactly once and that every targeted test exists (fast, in CI).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path

__all__ = ["MUTANTS", "Mutant", "apply_mutant", "main", "run_mutant", "snippet_count"]

ROOT = Path(__file__).resolve().parents[1]
GUARDS = "tests/test_verdict_guards.py"


@dataclass(frozen=True)
class Mutant:
    """One single-point mutant: replace ``old`` (exactly once in ``file``) by ``new``.

    ``tests`` are pytest node ids (``GUARDS`` test names may be given without the file);
    ``equivalent`` is the reason the mutant cannot be killed (then it is not run).
    """

    id: str
    file: str
    old: str
    new: str
    cls: str
    tests: tuple[str, ...]
    note: str = ""
    equivalent: str = ""

    @property
    def module(self) -> str:
        """Short module name for the score tables (``certificate``, ``regions`` …)."""
        return Path(self.file).stem

    def node_ids(self) -> list[str]:
        return [t if "::" in t or t.endswith(".py") else f"{GUARDS}::{t}" for t in self.tests]


def _m(id: str, file: str, old: str, new: str, cls: str, *tests: str, note: str = "",
       equivalent: str = "") -> Mutant:
    return Mutant(id, file, old, new, cls, tuple(tests), note, equivalent)


CERT = "tstoolbox/lmi/engine/certificate.py"
OPTS = "tstoolbox/lmi/engine/options.py"
PIPE = "tstoolbox/lmi/engine/pipeline.py"
RES = "tstoolbox/lmi/engine/results.py"
BIS = "tstoolbox/lmi/engine/bisect.py"
OPT = "tstoolbox/lmi/engine/optimize.py"
COMB = "tstoolbox/lmi/blocks/combine.py"
BND = "tstoolbox/lmi/blocks/bounds.py"
REL = "tstoolbox/lmi/blocks/relaxations.py"
COND = "tstoolbox/lmi/blocks/conditions.py"
HINF = "tstoolbox/lmi/problems/hinf.py"
DECAY = "tstoolbox/lmi/problems/decay.py"
DOM = "tstoolbox/lmi/problems/domain.py"
SAT = "tstoolbox/lmi/problems/saturation.py"
PDC = "tstoolbox/lmi/problems/pdc.py"
REG = "tstoolbox/model/regions.py"
VAL = "tstoolbox/model/validity.py"
G2 = "tests/test_verdict_guards_2.py"
OBJ = "tests/test_objectives.py"

_MARGIN = ("test_margin_rule_is_relative_and_signed",
           "test_nonstrict_lmi_must_hold_and_normalization_is_not_required",
           "test_verdict_needs_every_lmi_including_the_nonstrict_ones")
_FARKAS = ("test_exact_farkas_certificate_passes", "test_farkas_constant_part_bounds_the_margin",
           "test_homogeneous_bound_with_a_nonstrict_constant_is_no_certificate",
           "test_nonstrict_duals_alone_are_no_certificate",
           "test_nonstrict_terms_are_not_counted_as_margin",
           "test_backward_error_matches_the_documented_bound_with_psd_fold",
           "test_strict_duals_alone_make_a_certificate",
           "test_verdict_without_values_never_trusts_the_solver_word")
_BISECT = ("test_bisection_value_is_certified_and_bracket_proved",
           "test_bisection_steps_stay_inside_the_bracket",
           "test_bisection_max_sense_mirrors",
           "test_bisection_inaccurate_steps_unprove_the_other_end",
           "test_bisection_unbounded_other_end_is_not_proved",
           "test_bisection_tighten_only_to_better_values")
_REGIONS = ("test_region_membership_matches_the_set_definition",
            "test_region_includes_is_sound_on_sampled_points",
            "test_within_stability_region_is_sound_on_sampled_points",
            "test_intersection_is_the_intersection_on_sampled_points",
            "test_stabilizing_and_decay_regions_stay_in_the_stability_region")
_PAIRS = ("test_combos_for_implied_pairs_by_exact_equality",
          "test_combos_for_compares_every_cross_stack",
          "test_combos_for_drops_only_the_implied_pairs")
_RELAX = ("test_relaxation_conditions_are_sufficient_on_sampled_memberships",
          "test_polya_combinations_are_the_coefficients_of_the_polynomial",
          "test_relaxation_combination_sets", "test_add_relaxed_builds_the_weighted_sums",
          "test_region_lmis_of_verify_pdc_are_the_weighted_sums")
_EXACT = ("tests/test_soundness_pairs.py",
          f"{G2}::test_implied_pairs_decide_float_cancellation_exactly")
_FINAL = ("test_final_check_catches_a_wrong_back_transform",
          "test_final_check_refuses_non_finite_values",
          "tests/test_lmi_original_check.py::test_wrong_back_transform_in_synthesis_is_caught")

MUTANTS: list[Mutant] = [
    # ------------------------------------------------------------------ margin rule
    _m("cert-strict-margin-sign", CERT,
       "            return self.max_eig + self.required",
       "            return self.max_eig - self.required", "sign-flip", *_MARGIN),
    _m("cert-nonstrict-ignored", CERT,
       '        if self.kind == "nonstrict":\n            return self.max_eig - self.required',
       '        if self.kind == "nonstrict":\n            return -np.inf',
       "nonstrict-ignored", *_MARGIN),
    _m("cert-satisfied-slack", CERT,
       "        return bool(self.violation <= 0.0)",
       "        return bool(self.violation <= 1e-3 * self.scale)", "constant", *_MARGIN),
    _m("cert-margin-counts-nonstrict", CERT,
       '    strict = np.array([lmi.kind == "strict" for lmi in prog.lmis], dtype=bool)',
       '    strict = np.array([lmi.kind != "normalization" for lmi in prog.lmis], dtype=bool)',
       "logic", *_MARGIN),
    _m("cert-term-size-signed-y", CERT,
       "                Fa[r] += np.abs(c) @ ya[v.offset : v.offset + v.size]",
       "                Fa[r] += np.abs(c) @ y[v.offset : v.offset + v.size]", "sign-flip",
       *_MARGIN),
    _m("cert-term-size-signed-const", CERT,
       "            Fa[r] = np.abs(e.const)", "            Fa[r] = e.const", "sign-flip",
       *_MARGIN),
    _m("cert-equilibrate-one-sided", CERT,
       "            F *= Dinv[:, :, None]\n            F *= Dinv[:, None, :]\n",
       "            F *= Dinv[:, :, None]\n", "logic",
       "test_equilibrated_check_is_a_sign_exact_congruence"),
    _m("cert-margin-variable-kept", CERT,
       "    y0[prog.n_vars:] = 0.0  # the margin variable t is not part of F",
       "    pass  # the margin variable t is not part of F", "logic", *_MARGIN,
       equivalent="F(y) and the term sizes read only the entries of the declared variables "
                  "(offsets < n_vars): the margin variable t, last in y, is never read."),
    _m("options-default-margin-x1e-3", OPTS,
       "DEFAULT_MARGIN = 1e-7", "DEFAULT_MARGIN = 1e-10", "constant",
       "test_default_margin_is_seven_orders_above_rounding"),
    _m("cert-verdict-any-lmi", CERT,
       "    if all(c.satisfied for c in checks):\n        return Verdict(\"feasible\"",
       "    if any(c.satisfied for c in checks):\n        return Verdict(\"feasible\"",
       "recheck-any", *_MARGIN),
    # ------------------------------------------------------------------ Farkas check
    _m("cert-dual-tol-x1000", CERT,
       "DUAL_TOL = 1e-7  #", "DUAL_TOL = 1e-4  #", "constant", *_FARKAS,
       "test_default_margin_is_seven_orders_above_rounding"),
    _m("cert-farkas-constant-sign", CERT,
       "        e0 = max(-value, 0.0)", "        e0 = max(value, 0.0)",
       "farkas-constant-sign", *_FARKAS),
    _m("cert-farkas-c0-sign", CERT,
       "    c0 = float(zplus @ (-b))", "    c0 = float(zplus @ b)", "farkas-constant-sign",
       *_FARKAS),
    _m("cert-farkas-homogeneous-c0", CERT,
       '        e0 = 0.0 if c0 >= 0 else float("inf")', "        e0 = 0.0",
       "farkas-constant-sign", *_FARKAS),
    _m("cert-farkas-residual-ignored", CERT,
       "    bound = max(residual, e0)", "    bound = e0", "logic", *_FARKAS),
    _m("cert-psd-fold-half", CERT,
       "            np.add.at(rf, pairs[:, 1], 0.5 * rf[off])\n", "", "psd-fold", *_FARKAS),
    _m("cert-psd-fold-keeps-off-terms", CERT,
       "            tf[off] = 0.0", "            pass", "psd-fold", *_FARKAS,
       equivalent="the folded residual of an off-diagonal entry is set to 0 on the line "
                  "before, and 0/T = 0/0 = 0 in _max_ratio: its term size never matters."),
    _m("cert-psd-fold-keeps-off-residual", CERT,
       "            rf[off] = 0.0", "            pass", "psd-fold", *_FARKAS),
    _m("cert-nonstrict-in-strict-terms", CERT,
       "    zs = np.where(strict_rows, np.abs(zplus), 0.0)", "    zs = np.abs(zplus)",
       "nonstrict-in-strict-terms", *_FARKAS),
    _m("cert-ratio-no-terms-finite", CERT,
       "    ratio[~pos & (num != 0)] = np.inf", "    ratio[~pos & (num != 0)] = 0.0",
       "constant", *_FARKAS),
    _m("cert-farkas-strict-support", CERT,
       "    if not (trace[strict].max(initial=0.0) > 0):",
       "    if not (trace.max(initial=0.0) > 0):", "nonstrict-in-strict-terms", *_FARKAS),
    _m("cert-farkas-pass-x1000", CERT,
       "    return DualCheck(bool(bound <= tol), bound,",
       "    return DualCheck(bool(bound <= 1e3 * tol), bound,", "constant", *_FARKAS),
    _m("cert-verdict-novalues-unchecked-dual", CERT,
       "        if dchk is not None and dchk.passed:\n            status = \"infeasible\"\n"
       "            msg = f\"Infeasible: the solver's duals",
       "        if dchk is not None:\n            status = \"infeasible\"\n"
       "            msg = f\"Infeasible: the solver's duals", "bare-infeasible", *_FARKAS),
    _m("cert-verdict-novalues-bare-claim", CERT,
       "        else:\n            status = \"inaccurate\"\n            msg = (\n"
       "                f\"The solver returned no values",
       "        else:\n            status = \"infeasible\" if result.status == \"infeasible\" "
       "else \"inaccurate\"\n            msg = (\n                f\"The solver returned no values",
       "bare-infeasible", *_FARKAS),
    _m("cert-verdict-values-unchecked-dual", CERT,
       "    if dchk is not None and dchk.passed:\n        status = \"infeasible\"\n        msg = (\n",
       "    if dchk is not None:\n        status = \"infeasible\"\n        msg = (\n",
       "bare-infeasible", *_FARKAS),
    _m("cert-psd-vars-any-constant", CERT,
       "        if np.linalg.eigvalsh(0.5 * (C + C.T))[0] < 0:\n            continue",
       "        if False:\n            continue", "psd-fold",
       "test_psd_fold_only_for_variables_kept_psd", *_FARKAS),
    _m("cert-no-strict-only-support", CERT,
       '_SUPPORTS = (("strict+nonstrict", ("strict", "nonstrict")), ("strict", ("strict",)))',
       '_SUPPORTS = (("strict+nonstrict", ("strict", "nonstrict")),)', "logic", *_FARKAS),
    # ------------------------------------------------------------------ final check (pipeline)
    _m("pipe-final-check-any", PIPE,
       "not (ok_y and all(c.satisfied for c in original_checks)):",
       "not (ok_y and any(c.satisfied for c in original_checks)):", "recheck-any", *_FINAL),
    _m("pipe-final-check-skipped", PIPE,
       "            if status == \"feasible\" and not (ok_y and",
       "            if False and status == \"feasible\" and not (ok_y and", "recheck-skip",
       *_FINAL),
    _m("pipe-final-check-nonfinite", PIPE,
       "not (ok_y and all(c.satisfied for c in original_checks)):",
       "not (all(c.satisfied for c in original_checks)):", "recheck-skip", *_FINAL),
    _m("pipe-final-check-plain", PIPE,
       "                    oprog, y0, o.margin, equilibrate=True, plan=plan)",
       "                    oprog, y0, o.margin, equilibrate=False, plan=plan)", "logic",
       "tests/test_lmi_original_check.py::test_final_check_recorded_and_consistent",
       *_FINAL),
    _m("pipe-lyapunov-of-unproved", PIPE,
       "        if status != \"feasible\":\n            P = None",
       "        if False:\n            P = None", "logic",
       "test_not_feasible_certificate_carries_no_lyapunov_matrix", *_FINAL),
    # ------------------------------------------------------------------ implied pairs
    _m("comb-implied-approx", COMB,
       "    d = S[:, None] == S[None, :]",
       "    d = np.isclose(S[:, None], S[None, :], rtol=1e-3, atol=0.0)", "implied-approx",
       *_PAIRS, *_EXACT),
    _m("comb-first-cross-only", COMB,
       "    for S in stacks:  # every stack", "    for S in stacks[:1]:  # every stack",
       "cross-first-only", *_PAIRS, *_EXACT),
    _m("comb-diagonal-if-any", COMB,
       "    return bool(implied_pairs(cross).all())", "    return bool(implied_pairs(cross).any())",
       "logic", *_PAIRS, *_EXACT),
    _m("comb-product-tolerance", COMB,
       "    zero = ~live\n", "    zero = ~live | (np.abs(val) <= 1e-3 * mag)\n",
       "implied-approx", *_PAIRS, *_EXACT,
       note="was hinf-implied-approx (H∞'s own 1e-12 rule, now the shared exact rule)"),
    _m("comb-product-float-only", COMB,
       "        zero[i, j, p, n] = exact == 0", "        zero[i, j, p, n] = val[i, j, p, n] == 0",
       "implied-approx", *_PAIRS, *_EXACT),
    _m("comb-product-fallback-tolerance", COMB,
       "        zero[i, j, p, n] = exact == 0",
       "        zero[i, j, p, n] = abs(exact) <= Fraction(1, 1000) * Fraction(float(mag[i, j, p, "
       "n]))", "implied-approx", *_PAIRS, *_EXACT,
       note="was verify-implied-approx (verify_pdc's own product test)"),
    _m("comb-product-fallback-skipped", COMB,
       "    for i, j, p, n in zip(*np.nonzero(live & ~sure), strict=True):",
       "    for i, j, p, n in zip(*np.nonzero(live & ~sure & False), strict=True):",
       "implied-approx", *_PAIRS, *_EXACT),
    _m("comb-product-sure-bound-zero", COMB,
       "        sure = np.abs(val) > 2.0 * (m + 3) * np.finfo(float).eps * mag + 1e-300",
       "        sure = np.abs(val) > 0.0", "implied-approx", *_PAIRS, *_EXACT),
    _m("comb-product-first-stack-only", COMB,
       "            eq &= _product_zero(S, np.asarray(K, dtype=float))",
       "            eq &= _product_zero(S, np.asarray(K, dtype=float)) if S is stacks[0] else True",
       "cross-first-only", *_PAIRS, *_EXACT),
    _m("comb-diagonal-shortcut-approx", COMB,
       "    if all_identical(stacks):\n        return diagonal(r), \"diagonal\"",
       "    if all(np.allclose(S, S[0], rtol=1e-3, atol=0.0) for S in stacks):\n"
       "        return diagonal(r), \"diagonal\"", "implied-approx", *_PAIRS, *_EXACT,
       note="was hinf-all-equal-approx (H∞'s own diagonal shortcut)"),
    _m("comb-diagonal-shortcut-first-stack", COMB,
       "    if all_identical(stacks):", "    if all_identical(stacks[:1]):", "cross-first-only",
       *_PAIRS, *_EXACT, "test_hinf_analysis_pairs_follow_dzu_with_a_common_b",
       note="was hinf-dzu-ignored-diagonal"),
    _m("comb-analysis-gains-ignored", COMB,
       "    combos, cond = combos_for(relax, r, [model.B], K, model=model)",
       "    combos, cond = combos_for(relax, r, [model.B], model=model)", "logic", *_PAIRS, *_EXACT),
    _m("comb-identical-b-approx", COMB,
       "    return all_identical([model.B])",
       "    return bool(np.allclose(model.B, model.B[0], rtol=1e-3, atol=0.0))",
       "implied-approx", *_EXACT, f"{G2}::test_identical_b_is_exact_equality",
       note="was verify-identical-b-approx"),
    _m("comb-implied-index", COMB,
       "lambda i, j: bool(eq[i, j])", "lambda i, j: bool(eq[i, i])", "off-by-one", *_PAIRS),
    _m("comb-weights-ignored", COMB,
       "            term = cache[(i, j)] * w", "            term = cache[(i, j)]",
       "weights-ignored", *_RELAX),
    _m("comb-upsilon-swapped", COMB,
       "                cache[(i, j)] = upsilon(i, j)", "                cache[(i, j)] = upsilon(j, i)",
       "off-by-one", *_RELAX),
    _m("comb-last-term-only", COMB,
       "            F = term if F is None else F + term", "            F = term", "logic",
       *_RELAX),
    _m("comb-recheck-any", RES,
       "    checks, m = check_program(ps, ys, margin, plan=plan)\n"
       "    if not all(c.satisfied for c in checks):",
       "    checks, m = check_program(ps, ys, margin, plan=plan)\n"
       "    if not any(c.satisfied for c in checks):",
       "recheck-any", "test_recheck_refuses_when_any_lmi_fails",
       "test_recheck_also_judges_the_original_coordinates"),
    _m("comb-recheck-original-skipped", RES,
       "    if not all(c.satisfied for c in ochecks):\n        return None",
       "    if False:\n        return None", "recheck-skip",
       "test_recheck_refuses_when_any_lmi_fails",
       "test_recheck_also_judges_the_original_coordinates"),
    _m("comb-recheck-original-any", RES,
       "    if not all(c.satisfied for c in ochecks):",
       "    if not any(c.satisfied for c in ochecks):", "recheck-any",
       "test_recheck_refuses_when_any_lmi_fails",
       "test_recheck_also_judges_the_original_coordinates"),
    _m("comb-solved-values-unmapped", RES,
       "    return prog, scaling.forward(values, prog)", "    return prog, dict(values)",
       "logic", "test_solved_program_maps_the_values_into_the_solve_coordinates"),
    _m("comb-bracket-bare-infeasible", RES,
       "(cert.dual is None or not cert.dual.passed)",
       "(cert.dual is not None and not cert.dual.passed)", "bare-infeasible",
       "test_bracket_status_needs_a_passed_farkas_check",
       "test_hinf_bisection_does_not_trust_a_bare_infeasible"),
    _m("comb-bracket-unchecked-dual", RES,
       "(cert.dual is None or not cert.dual.passed)", "(cert.dual is None)",
       "bare-infeasible", "test_bracket_status_needs_a_passed_farkas_check"),
    # ------------------------------------------------------------------ H∞
    _m("hinf-dzu-ignored-pairs", HINF,
       "                              [d.model.B, d.Dzu], Kc, model=d.model)",
       "                              [d.model.B], Kc, model=d.model)", "cross-first-only",
       "test_hinf_analysis_pairs_follow_dzu_with_a_common_b"),
    _m("hinf-dzu-ignored-synthesis", HINF,
       "model.n_vertices, [model.B, d.Dzu],\n", "model.n_vertices, [model.B],\n",
       "cross-first-only", "tests/test_soundness_pairs.py::test_hinf_synthesis_keeps_the_dzu_pairs"),
    _m("hinf-gain-index", HINF,
       "                GX = (A[i] + B[i] @ K[j]) @ X", "                GX = (A[i] + B[i] @ K[i]) @ X",
       "off-by-one", "test_hinf_analysis_pairs_follow_dzu_with_a_common_b",
       "test_hinf_analysis_keeps_a_pair_that_differs_by_a_small_relative_amount"),
    _m("hinf-user-bound-as-normalization", HINF,
       "                kind = \"nonstrict\" if self.m_given else \"normalization\"",
       "                kind = \"normalization\"", "normalization",
       f"{G2}::test_hinf_user_m_bound_is_checked_and_named"),
    _m("hinf-lower-above-frozen", HINF,
       "    lower = float(frozen.max()) * (1 - 1e-5)", "    lower = float(frozen.max()) * (1 + 1e-5)",
       "bisection:sign-flip", "test_hinf_lower_bracket_end_is_below_the_true_norm"),
    _m("hinf-frozen-bound-dropped", HINF,
       "    lower = float(frozen.max()) * (1 - 1e-5)", "    lower = 0.0 * float(frozen.max())",
       "bisection:constant", "test_hinf_bisection_does_not_trust_a_bare_infeasible"),
    # ------------------------------------------------------------------ bisection drivers
    # (class "bisection:*": every bisection — H∞ γ, decay rate α / radius ρ, domain size s,
    # LQR-then-verify's radius — runs through engine/optimize.py on engine/bisect.py)
    _m("optimize-bare-status", OPT,
       "        status = bracket_status(sol.certificate)",
       "        status = sol.certificate.status", "bisection:bare-infeasible",
       "test_hinf_bisection_does_not_trust_a_bare_infeasible",
       "test_decay_bisection_does_not_trust_a_bare_infeasible",
       f"{G2}::test_domain_bisection_does_not_trust_a_bare_infeasible",
       f"{G2}::test_lqr_radius_bisection_does_not_trust_a_bare_infeasible"),
    _m("optimize-about-ignored", OPT,
       "        about = v if objective.about is None else objective.about(v)",
       "        about = v", "bisection:logic",
       f"{OBJ}::test_max_decay_rate_proves_nothing_that_k0_refutes",
),
    _m("optimize-nudge-removed", OPT,
       "        c = exact + easy * eps * abs(exact) + easy * 1e-300",
       "        c = exact", "bisection:constant",
       f"{G2}::test_tightening_certifies_a_value_just_on_the_easy_side_of_the_exact_one"),
    _m("optimize-nudge-hard-side", OPT,
       "        c = exact + easy * eps * abs(exact) + easy * 1e-300",
       "        c = exact - easy * eps * abs(exact) - easy * 1e-300", "bisection:sign-flip",
       f"{G2}::test_tightening_certifies_a_value_just_on_the_easy_side_of_the_exact_one"),
    _m("optimize-share-not-judged", OPT,
       "            sol, status = _at_margin(pv, sol, status, options, need, t0)",
       "            pass", "bisection:logic",
       "tests/test_gain_phase_cost.py::"
       "test_default_gain_design_holds_with_the_share_of_phase_one_margin",
       "tests/test_gain_phase_cost.py::test_optimize_margin_is_a_stricter_rule_for_every_step"),
    _m("optimize-hint-short-margin-kept", OPT,
       "        if ra < 0:\n            theta = min(theta, max(rb, 0.0) / (rb - ra))",
       "        if ra < 0:\n            theta = 1.0", "bisection:logic",
       "tests/test_gain_phase_solves.py::test_a_hint_short_of_the_margin_moves_towards_the_step",
       note="a minimizing answer short of the margin kept whole: refused by the re-check "
       "(no false certificate), the gain phase then certifies far less"),
    _m("bisect-close-step-dropped", BIS,
       "        if ulo < uc < uhi:\n            return uc",
       "        if ulo < uc < uhi:\n            pass", "bisection:logic",
       "tests/test_gain_phase_solves.py::test_close_after_an_optimum_converges_in_one_more_step",
       "tests/test_gain_phase_solves.py::test_fang_default_call_takes_few_solves"),
    _m("bisect-inaccurate-proves", BIS,
       "                proved = proved and ulo == uproved",
       "                proved = proved", "bisection:bare-infeasible", *_BISECT),
    _m("bisect-inaccurate-moves-proved-end", BIS,
       "            if status == \"infeasible\" and about is not None:",
       "            if about is not None:", "bisection:bare-infeasible", *_BISECT,
       f"{G2}::test_inaccurate_step_never_moves_the_proved_end"),
    _m("bisect-no-reopen", BIS,
       "            if ulo >= uhi:  # a certificate beyond non-feasible steps: reopen the bracket",
       "            if False:", "bisection:logic", *_BISECT,
       "tests/test_bisect.py::test_a_certificate_beyond_inaccurate_steps_reopens_the_bracket"),
    _m("bisect-about-ignored", BIS,
       "        about = out[2] if len(out) > 2 else v",
       "        about = v", "bisection:logic", *_BISECT,
       f"{G2}::test_changed_problem_step_proves_only_its_about_value"),
    _m("bisect-converged-unproved", BIS,
       "    converged = certified and _width_ok(uproved, uhi, rtol, atol)",
       "    converged = certified and _width_ok(ulo, uhi, rtol, atol)", "bisection:logic",
       *_BISECT, f"{G2}::test_converged_needs_the_proved_end"),
    _m("bisect-keeps-worse-certificate", BIS,
       "            if best < uhi or not certified:", "            if best > uhi or not certified:",
       "bisection:comparison", *_BISECT),
    _m("bisect-value-other-end", BIS,
       "    value = (hi_v if s > 0 else lo_v) if certified else float(\"nan\")",
       "    value = (lo_v if s > 0 else hi_v) if certified else float(\"nan\")", "bisection:logic",
       *_BISECT),
    _m("bisect-max-mirror", BIS,
       "    lo_v, hi_v = (ulo, uhi) if s > 0 else (-uhi, -ulo)",
       "    lo_v, hi_v = (ulo, uhi) if s > 0 else (-ulo, -uhi)", "bisection:sign-flip",
       *_BISECT),
    _m("bisect-infinite-end-proved", BIS,
       "        other_proved=bool(proved and not math.isinf(ulo)),",
       "        other_proved=bool(proved),", "bisection:logic", *_BISECT),
    _m("bisect-geometric-mid", BIS,
       "    if a > 0 and b > 0 and b / a > 4.0:\n        return math.sqrt(a * b)",
       "    if a > 0 and b > 0 and b / a > 4.0:\n        return a * b", "bisection:logic", *_BISECT),
    _m("bisect-width-x1000", BIS,
       "    return uhi - ulo <= atol + rtol * max(abs(ulo), abs(uhi))",
       "    return uhi - ulo <= atol + 1e3 * rtol * max(abs(ulo), abs(uhi))", "bisection:constant",
       *_BISECT),
    # ------------------------------------------------------------------ regions
    _m("reg-disk-within-unit-no-abs", REG,
       "            return abs(self.center) + self.radius <= 1.0",
       "            return self.center + self.radius <= 1.0", "disk-abs", *_REGIONS),
    _m("reg-disk-within-lhp-sign", REG,
       "        return self.center + self.radius <= 0.0",
       "        return self.center - self.radius <= 0.0", "sign-flip", *_REGIONS),
    _m("reg-disk-includes-no-abs", REG,
       "            abs(other.center - self.center) + other.radius <= self.radius)",
       "            other.center - self.center + other.radius <= self.radius)", "disk-abs",
       *_REGIONS),
    _m("reg-halfplane-within-any-domain", REG,
       "        return (not discrete) and self.alpha >= 0.0", "        return self.alpha >= 0.0",
       "logic", *_REGIONS),
    _m("reg-halfplane-within-constant", REG,
       "        return (not discrete) and self.alpha >= 0.0",
       "        return (not discrete) and self.alpha >= -1.0", "constant", *_REGIONS),
    _m("reg-halfplane-includes-halfplane", REG,
       "            return other.alpha >= self.alpha", "            return other.alpha <= self.alpha",
       "comparison", *_REGIONS),
    _m("reg-halfplane-includes-strip", REG,
       "            return other.hi <= -self.alpha", "            return other.lo <= -self.alpha",
       "off-by-one", *_REGIONS),
    _m("reg-halfplane-includes-disk", REG,
       "            return other.center + other.radius <= -self.alpha",
       "            return other.center - other.radius <= -self.alpha", "sign-flip", *_REGIONS),
    _m("reg-sector-includes", REG,
       "other.theta <= self.theta", "other.theta >= self.theta", "comparison", *_REGIONS),
    _m("reg-strip-includes-or", REG,
       "            return self.lo <= other.lo and other.hi <= self.hi",
       "            return self.lo <= other.lo or other.hi <= self.hi", "strip-or", *_REGIONS),
    _m("reg-strip-includes-disk-or", REG,
       "self.lo <= other.center - other.radius and other.center + other.radius <= self.hi",
       "self.lo <= other.center - other.radius or other.center + other.radius <= self.hi",
       "strip-or", *_REGIONS),
    _m("reg-strip-within-lo", REG,
       "        return (not discrete) and self.hi <= 0.0", "        return (not discrete) and self.lo <= 0.0",
       "off-by-one", *_REGIONS),
    _m("reg-contains-closed", REG,
       "        return bool(np.all(self.distance(eigs.ravel()) < float(tol)))",
       "        return bool(np.all(self.distance(eigs.ravel()) <= float(tol)))", "comparison",
       *_REGIONS),
    _m("reg-distance-min-part", REG,
       "        return np.max(np.stack(vals), axis=0)", "        return np.min(np.stack(vals), axis=0)",
       "logic", *_REGIONS),
    _m("reg-disk-matrices-sign", REG,
       "        return np.array([[-r, -c], [-c, -r]]), np.array([[0.0, 1.0], [0.0, 0.0]])",
       "        return np.array([[-r, c], [c, -r]]), np.array([[0.0, 1.0], [0.0, 0.0]])",
       "sign-flip", *_REGIONS),
    _m("reg-halfplane-matrices-factor", REG,
       "        return np.array([[2.0 * self.alpha]]), np.array([[1.0]])",
       "        return np.array([[self.alpha]]), np.array([[1.0]])", "constant", *_REGIONS),
    _m("reg-strip-matrices-sign", REG,
       "        return np.diag([2.0 * self.lo, -2.0 * self.hi]), np.diag([-1.0, 1.0])",
       "        return np.diag([-2.0 * self.lo, -2.0 * self.hi]), np.diag([-1.0, 1.0])",
       "sign-flip", *_REGIONS),
    _m("reg-sector-matrices-swap", REG,
       "        return np.zeros((2, 2)), np.array([[s, c], [-c, s]])",
       "        return np.zeros((2, 2)), np.array([[c, s], [-s, c]])", "logic", *_REGIONS),
    _m("reg-intersection-drops-inner", REG,
       "            if any(p.includes(q) for q in keep):",
       "            if any(q.includes(p) for q in keep):", "logic", *_REGIONS),
    _m("reg-within-all-parts", REG,
       "        return any(p._within_stability(discrete) for p in self.parts)",
       "        return all(p._within_stability(discrete) for p in self.parts)", "logic",
       *_REGIONS),
    _m("reg-stabilizing-skipped", REG,
       "    if region.within_stability_region(discrete):\n        return region, \"\"",
       "    if True:\n        return region, \"\"", "recheck-skip", *_REGIONS),
    _m("reg-decay-disk-sign", REG,
       "    return Disk(0.0, math.exp(-alpha * dt))", "    return Disk(0.0, math.exp(alpha * dt))",
       "sign-flip", *_REGIONS),
    _m("reg-decay-halfplane-sign", REG,
       "        return HalfPlane(alpha)", "        return HalfPlane(-alpha)", "sign-flip",
       *_REGIONS),
    # ------------------------------------------------------------------ relaxations
    _m("relax-tw-implied-inverted", REL,
       "            if not implied(i, j):\n                out.append(\n",
       "            if implied(i, j):\n                out.append(\n", "logic", *_RELAX),
    _m("relax-tuan-weight-looser", REL,
       "        w = 2.0 / (r - 1)", "        w = 4.0 / (r - 1)", "weights-ignored", *_RELAX),
    _m("relax-tuan-weight-off-by-one", REL,
       "        w = 2.0 / (r - 1)", "        w = 2.0 / r", "off-by-one", *_RELAX),
    _m("relax-tuan-implied-order", REL,
       "            if not implied(min(i, j), max(i, j)):", "            if not implied(i, j):",
       "logic", *_RELAX),
    _m("relax-polya-weights-ignored", REL,
       "                    w = math.factorial(d) / math.prod(math.factorial(x) for x in rest)",
       "                    w = 1.0", "weights-ignored", *_RELAX),
    _m("relax-polya-multiindex-off-by-one", REL,
       "                    if min(rest) < 0:", "                    if min(rest) < -1:",
       "off-by-one", *_RELAX),
    _m("relax-none-unordered-pairs", REL,
       "        for i, j in itertools.permutations(range(r), 2):\n            out.append("
       "Combination(f\"({i},{j})\", ((i, j, 1.0),)))",
       "        for i, j in itertools.combinations(range(r), 2):\n            out.append("
       "Combination(f\"({i},{j})\", ((i, j, 1.0),)))", "off-by-one", *_RELAX),
    _m("relax-lz-diagonal-slack-sign", REL,
       "F - Xs[i, i], \"strict\",", "F + Xs[i, i], \"strict\",", "sign-flip",
       "test_liu_zhang_lmis_are_the_slack_conditions"),
    _m("relax-lz-pair-slack-twice", REL,
       "F - Xs[i, j] - Xs[j, i], \"strict\",", "F - Xs[i, j] - Xs[i, j], \"strict\",", "logic",
       "test_liu_zhang_lmis_are_the_slack_conditions",
       equivalent="LMIProgram.add symmetrizes the expression exactly, and "
                  "sym(X_ij + X_ij) = sym(X_ij + X_ijᵀ) = X_ij + X_ijᵀ: the same LMI."),
    _m("relax-lz-big-transposed", REL,
       "        big = bmat([[Xs[i, j] for j in range(r)] for i in range(r)])",
       "        big = bmat([[Xs[j, i] for j in range(r)] for i in range(r)])", "logic",
       "test_liu_zhang_lmis_are_the_slack_conditions",
       equivalent="𝕏 is symmetric by construction (X_ji = X_ijᵀ, X_ii symmetric), so the "
                  "transposed block matrix is the same matrix."),
    # ------------------------------------------------------------------ combination LMIs
    _m("cond-total-weight-count", COND,
       "        W = combo.total", "        W = float(len(combo.weights))", "weights-ignored",
       "test_region_lmis_of_verify_pdc_are_the_weighted_sums"),
    _m("cond-gain-index", COND,
       "A[i] if K is None else A[i] + B[i] @ K[j])", "A[i] if K is None else A[i] + B[i] @ K[i])",
       "off-by-one",
       "test_region_lmis_of_verify_pdc_are_the_weighted_sums"),
    _m("cond-dedup-inverted", COND,
       "            if key in seen:", "            if key not in seen:", "logic",
       "test_region_lmis_of_verify_pdc_are_the_weighted_sums"),
    # ------------------------------------------------------------------ normalizations (issue 30)
    _m("cert-normalization-in-farkas", CERT,
       '_SUPPORTS = (("strict+nonstrict", ("strict", "nonstrict")), ("strict", ("strict",)))',
       '_SUPPORTS = (("strict+nonstrict", ("strict", "nonstrict", "normalization")), '
       '("strict", ("strict",)))', "normalization", *_FARKAS,
       "tests/test_soundness_bounds.py",
       "tests/test_soundness_bounds.py"),
    _m("cert-normalization-required", CERT,
       "            return self.max_eig - self.required\n        return -np.inf",
       "            return self.max_eig - self.required\n        return self.max_eig - self.required",
       "normalization", *_MARGIN),
    _m("pdc-default-bound-counted", PDC,
       '            kind = "nonstrict" if self.m_given else "normalization"',
       '            kind = "nonstrict"', "normalization",
       "tests/test_soundness_bounds.py"),
    _m("pdc-user-bound-as-normalization", PDC,
       '            kind = "nonstrict" if self.m_given else "normalization"',
       '            kind = "normalization"', "normalization",
       "tests/test_soundness_bounds.py"),
    _m("bounds-user-bound-unnamed", BND,
       "    if m_bound is not None:\n        return {f\"M bound M{j}\"",
       "    if False:\n        return {f\"M bound M{j}\"", "normalization",
       "tests/test_soundness_bounds.py"),
    # ------------------------------------------------------------------ default bounds
    _m("bounds-x-scale-ignored", BND,
       "    value = BOUND_FACTOR * max(float(unit), ratio) * float(x_scale)",
       "    value = BOUND_FACTOR * max(float(unit), ratio)", "constant",
       "tests/test_soundness_bounds.py",
       "tests/test_soundness_bounds.py"),
    _m("bounds-ratio-ignored", BND,
       "    value = BOUND_FACTOR * max(float(unit), ratio) * float(x_scale)",
       "    value = BOUND_FACTOR * float(unit) * float(x_scale)", "constant",
       "tests/test_soundness_bounds.py"),
    _m("bounds-canonical-weight-inverted", BND,
       "    return default_bound_value(model.A, model.B * s0, x_scale=x_scale), 1.0 / s0",
       "    return default_bound_value(model.A, model.B * s0, x_scale=x_scale), s0", "sign-flip",
       f"{G2}::test_default_bound_is_the_same_constraint_in_every_input_unit"),
    _m("pdc-bound-x-scale-dropped", PDC,
       "            x_scale=self.x_scale if (self.max_gain is None and not self.homogeneous) "
       "else 1.0)",
       "            x_scale=1.0)", "constant",
       "tests/test_soundness_bounds.py"),
    # ------------------------------------------------------------------ invariant ellipsoid
    # (invariant_ellipsoid=: by default the x0 ellipsoid stays inside the validity region; a
    # certificate without that constraint must state the weaker guarantee)
    _m("pdc-ellipsoid-option-inverted", PDC,
       '        self.keep_in_validity = guarded and invariant_ellipsoid == "inside-validity"',
       '        self.keep_in_validity = guarded and invariant_ellipsoid != "inside-validity"',
       "comparison",
       "tests/test_invariant_ellipsoid.py::"
       "test_by_default_the_ellipsoid_stays_inside_and_here_cannot"),
    _m("pdc-ellipsoid-option-ignored", PDC,
       '        self.keep_in_validity = guarded and invariant_ellipsoid == "inside-validity"',
       "        self.keep_in_validity = guarded", "logic",
       "tests/test_invariant_ellipsoid.py::"
       "test_unconstrained_certifies_and_the_engine_states_the_weaker_guarantee"),
    _m("pipeline-where-note-dropped", PIPE,
       '    extra = problem.where_note() if isinstance(problem, Problem) else ""',
       '    extra = ""', "logic",
       "tests/test_invariant_ellipsoid.py::"
       "test_unconstrained_certifies_and_the_engine_states_the_weaker_guarantee"),
    _m("pdc-gain-phase-drops-ellipsoid-option", PDC,
       "                          gain_weight=w, invariant_ellipsoid=invariant_ellipsoid)",
       "                          gain_weight=w)", "logic",
       "tests/test_invariant_ellipsoid.py::test_the_gain_phase_keeps_the_option"),
    # ------------------------------------------------------------------ stability-region rule
    _m("reg-stabilizing-not-intersected", REG,
       "    out = region & stab\n", "    out = region\n", "recheck-skip", *_REGIONS,
       "tests/test_soundness_regions.py"),
    _m("reg-stabilizing-wrong-domain", REG,
       "    stab = default_region(discrete)\n    out = region & stab",
       "    stab = default_region(not discrete)\n    out = region & stab", "logic", *_REGIONS,
       "tests/test_soundness_regions.py"),
    _m("reg-stability-note-silent", REG,
       "    if region.within_stability_region(discrete):\n        return \"\"",
       "    if True:\n        return \"\"", "recheck-skip",
       "tests/test_soundness_regions.py"),
    _m("reg-stability-note-wrong-domain", REG,
       "    if region.within_stability_region(discrete):\n        return \"\"",
       "    if region.within_stability_region(not discrete):\n        return \"\"", "logic",
       "tests/test_soundness_regions.py"),
    _m("reg-decay-domain-swapped", REG,
       "    if dt is None:\n        return HalfPlane(alpha)",
       "    if dt is not None:\n        return HalfPlane(alpha)", "logic", *_REGIONS,
       "tests/test_soundness_regions.py"),
    _m("reg-decay-rate-disk-no-abs", REG,
       "            rho = abs(p.center) + p.radius", "            rho = p.center + p.radius",
       "disk-abs", "tests/test_soundness_regions.py"),
    _m("reg-decay-rate-cdisk-sign", REG,
       "                a = -(p.center + p.radius)", "                a = -(p.center - p.radius)",
       "sign-flip", "tests/test_soundness_regions.py",
       f"{G2}::test_decay_rate_of_a_disk_is_its_rightmost_point"),
    # ------------------------------------------------------------------ domain_of_attraction
    _m("domain-dt-from-region-shape", DOM,
       "    discrete = _time_domain(cert, model)",
       "    discrete = all(type(p).__name__ == \"Disk\" for p in region.parts)", "logic",
       "tests/test_soundness_regions.py"),
    _m("domain-dt-mismatch-accepted", DOM,
       "        if dt_cert is not missing and (dt_cert is None) != (model.dt is None):",
       "        if False:", "logic", "tests/test_soundness_regions.py"),
    _m("domain-decrease-check-skipped", DOM,
       "    note = stability_note(region, discrete)\n    if note:",
       "    note = stability_note(region, discrete)\n    if False:", "recheck-skip",
       "tests/test_soundness_regions.py"),
    _m("domain-observer-accepted", DOM,
       "    if problem in _NOT_PLANT:", "    if False:", "logic",
       "tests/test_soundness_regions.py"),
    _m("domain-allowlist-skipped", DOM,
       "    if problem not in _PLANT_LOOPS:", "    if False:", "logic",
       "tests/test_soundness_regions.py",
       f"{G2}::test_domain_refuses_a_certificate_of_an_unknown_problem"),
    _m("domain-joint-validity-on-e", DOM,
       "    H = np.hstack([v.H, np.zeros((v.H.shape[0], n))])",
       "    H = np.hstack([np.zeros((v.H.shape[0], n)), v.H])", "logic",
       "tests/test_design_knows_model.py"),
    _m("domain-box-premises-unchecked", DOM,
       "        if model is not None and model.premises:\n            check_premise_bounds",
       "        if False:\n            check_premise_bounds", "recheck-skip",
       "tests/test_soundness_regions.py"),
    # ------------------------------------------------------------------ saturating actuators
    _m("sat-offdiagonal-sign", SAT,
       "                off = Ys[j].T - d.B[i] @ Sm",
       "                off = Ys[j].T + d.B[i] @ Sm", "sign-flip", "tests/test_saturation.py"),
    _m("sat-sector-set-3x-wide", SAT,
       "row = (E[[k], :] @ D) * float(su[k] / self.ubar[k])",
       "row = (E[[k], :] @ D) * float(su[k] / self.ubar[k] / 3)", "constant",
       "tests/test_saturation.py"),
    _m("sat-discrete-radius-ignored", SAT,
       "                return -bmat([[W * rho2, -Ys[j].T, F.T],",
       "                return -bmat([[W, -Ys[j].T, F.T],", "logic",
       "tests/test_saturation.py"),
    _m("sat-both-limits-accepted", DOM,
       "        if input_bound is not None:\n            raise InvalidInputError(\n"
       "                \"domain_synthesis: pass input_bound=",
       "        if False:\n            raise InvalidInputError(\n"
       "                \"domain_synthesis: pass input_bound=", "logic",
       "tests/test_saturation.py"),
    # ------------------------------------------------------------------ check_premise_bounds
    _m("val-out-of-bounds-and", VAL,
       "        out = np.isfinite(z) & ((z < p.lo - tol) | (z > p.hi + tol))",
       "        out = np.isfinite(z) & ((z < p.lo - tol) & (z > p.hi + tol))", "strip-or",
       "tests/test_soundness_regions.py",
       f"{G2}::test_premise_bounds_are_checked_exactly_and_to_a_relative_1e9"),
    _m("val-premise-tol-x1e6", VAL,
       "_PREMISE_TOL = 1e-9", "_PREMISE_TOL = 1e-3", "constant",
       "tests/test_soundness_regions.py",
       f"{G2}::test_premise_bounds_are_checked_exactly_and_to_a_relative_1e9"),
    _m("val-unproven-accepted", VAL,
       "        if not out.any() and not why:", "        if not out.any():", "logic",
       "tests/test_soundness_regions.py",
       f"{G2}::test_premise_bounds_are_checked_exactly_and_to_a_relative_1e9"),
    _m("val-lp-range-or", VAL,
       "        if p.lo - tol <= vals[0] and vals[1] <= p.hi + tol:",
       "        if p.lo - tol <= vals[0] or vals[1] <= p.hi + tol:", "strip-or",
       "tests/test_soundness_regions.py",
       f"{G2}::test_premise_bounds_are_checked_exactly_and_to_a_relative_1e9"),
    _m("val-model-unchecked", "tstoolbox/model/tsmodel.py",
       "            check_premise_bounds(self.validity, premises)",
       "            pass", "recheck-skip",
       "tests/test_soundness_regions.py",
       f"{G2}::test_premise_bounds_are_checked_exactly_and_to_a_relative_1e9"),
    # ------------------------------------------------------------------ Tanaka–Ikeda–Wang
    _m("tiw-diagonal-slack-s", REL,
       "F + (s - 1) * Y, \"strict\",", "F + s * Y, \"strict\",", "weights-ignored",
       "tests/test_lmi_relaxations.py"),
    _m("tiw-pair-slack-4y", REL,
       "F - 2.0 * Y, \"strict\",", "F - 4.0 * Y, \"strict\",", "weights-ignored",
       "tests/test_lmi_relaxations.py"),
    _m("tiw-s1-slack-dropped", REL,
       "                if s > 1:\n", "                if s > 2:\n", "off-by-one",
       "tests/test_lmi_relaxations.py"),
    _m("tiw-implied-inverted", REL,
       "            if not implied(i, j):\n                out.append(Combination(f\"({i},{j})+({j},{i})\", "
       "((i, j, 1.0), (j, i, 1.0)),\n                                       owner=owner))",
       "            if implied(i, j):\n                out.append(Combination(f\"({i},{j})+({j},{i})\", "
       "((i, j, 1.0), (j, i, 1.0)),\n                                       owner=owner))",
       "logic", "tests/test_lmi_relaxations.py"),
    _m("tiw-first-pair-only", REL,
       "        for i, j in pairs:\n            if not implied(i, j):",
       "        for i, j in pairs[:1]:\n            if not implied(i, j):", "logic",
       "tests/test_lmi_relaxations.py"),
    _m("tiw-all-pairs-always", REL,
       "            pairs = sorted(self.fire_together)",
       "            pairs = list(itertools.combinations(range(r), 2))", "logic",
       "tests/test_lmi_relaxations.py"),
    _m("tiw-s-below-clique", REL,
       "        if self.s is None:\n            return clique, pairs",
       "        if self.s is None:\n            return max(clique - 1, 1), pairs", "off-by-one",
       "tests/test_lmi_relaxations.py",
       "tests/test_lmi_relaxations.py"),
    _m("tiw-s1-with-pairs-accepted", REL,
       "        if pairs and self.s < 2:", "        if False:", "logic",
       "tests/test_lmi_relaxations.py"),
    _m("tiw-s-above-clique-accepted", REL,
       "        if self.s > clique:", "        if False:", "logic",
       "tests/test_lmi_relaxations.py"),
    _m("tiw-assumption-unstated", REL,
       "        if s >= r and len(pairs) == r * (r - 1) // 2:\n            return None",
       "        if True:\n            return None", "logic",
       "tests/test_lmi_relaxations.py"),
    # ------------------------------------------------------------ slack relaxations, factored
    _m("slack-factored-diagonal-full", REL,
       "var[i, i]: (-0.5 * eye, eye)", "var[i, i]: (-1.0 * eye, eye)", "constant",
       "tests/test_liu_zhang.py::test_factored_slack_lmis_are_the_dense_ones"),
    _m("slack-factored-block-diagonal-full", REL,
       "((0.5 if i == j else 1.0) * E[i][None], E[j][None])",
       "((1.0 if i == j else 1.0) * E[i][None], E[j][None])", "constant",
       "tests/test_liu_zhang.py::test_factored_slack_lmis_are_the_dense_ones"),
    _m("slack-factored-fang-count-ignored", REL,
       "(-0.5 * c * eye, eye)", "(-0.5 * eye, eye)", "weights-ignored",
       "tests/test_liu_zhang.py::test_factored_slack_lmis_are_the_dense_ones"),
    _m("ipm-raised-margin-ignored", "tstoolbox/lmi/backends/ipm.py",
       "(hd + sc[:, None] if sc.any() else hd)", "hd", "logic",
       "tests/test_ipm_kernels.py::test_raised_margin_slack_is_the_rebuilt_slack_bit_for_bit",
       "tests/test_ipm_lifted_stop.py::test_a_margin_above_the_points_own_is_refused"),
]


# ----------------------------------------------------------------------------- mechanics
def snippet_count(m: Mutant, root: Path = ROOT) -> int:
    """How often the mutant's snippet occurs in its file (1 when the catalogue is current)."""
    path = root / m.file
    if not path.is_file():
        return 0
    return path.read_text(encoding="utf-8").count(m.old)


def apply_mutant(m: Mutant, root: Path) -> str:
    """Write the mutant into ``root/m.file``; return the original text (to restore)."""
    path = root / m.file
    text = path.read_text(encoding="utf-8")
    if text.count(m.old) != 1:
        raise ValueError(f"mutant {m.id}: snippet occurs {text.count(m.old)} times in {m.file}")
    path.write_text(text.replace(m.old, m.new, 1), encoding="utf-8")
    return text


def _copy_tree(dst: Path) -> None:
    ignore = shutil.ignore_patterns(".git", "__pycache__", "*.pyc", ".pytest_cache", "site",
                                    ".mypy_cache", ".ruff_cache", "*.egg-info")
    for name in ("tstoolbox", "tests", "cases", "docs", "examples", "benchmarks", "tools"):
        if (ROOT / name).exists():
            shutil.copytree(ROOT / name, dst / name, ignore=ignore)
    for name in ("pyproject.toml", "README.md", "mkdocs.yml"):
        if (ROOT / name).exists():
            shutil.copy2(ROOT / name, dst / name)


@dataclass
class Outcome:
    id: str
    module: str
    cls: str
    status: str  # killed / survived / timeout / stale / equivalent
    seconds: float = 0.0
    detail: str = ""
    tests: list[str] = field(default_factory=list)


def _pytest(root: Path, nodes: list[str], timeout: float) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=f"{root}{os.pathsep}{root / 'cases'}",
               PYTHONDONTWRITEBYTECODE="1", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
           "-o", "addopts=", "--no-header", *nodes]
    return subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True,
                          timeout=timeout)


def baseline(mutants: list[Mutant], root: Path, timeout: float) -> tuple[bool, str]:
    """Run the union of the targeted tests on the *unmutated* tree: they must all pass, or a
    "killed" would prove nothing."""
    nodes = sorted({n for m in mutants if not m.equivalent for n in m.node_ids()})
    if not nodes:
        return True, ""
    proc = _pytest(root, nodes, timeout)
    return proc.returncode == 0, proc.stdout.strip()[-2000:]


def run_mutant(m: Mutant, root: Path, timeout: float) -> Outcome:
    """Apply ``m`` in ``root`` (a copy of the tree), run its tests, restore the file."""
    out = Outcome(m.id, m.module, m.cls, "", tests=m.node_ids())
    if m.equivalent:
        out.status, out.detail = "equivalent", m.equivalent
        return out
    n = snippet_count(m, root)
    if n != 1:
        out.status, out.detail = "stale", f"snippet occurs {n} times in {m.file}"
        return out
    path = root / m.file
    original = path.read_text(encoding="utf-8")
    t0 = time.perf_counter()
    try:
        apply_mutant(m, root)
        proc = _pytest(root, m.node_ids(), timeout)
        if proc.returncode == 0:
            out.status = "survived"
        elif proc.returncode in (1, 2, 3):  # failed / collection error (the mutated module
            # no longer imports) / internal error — the baseline passed, so the mutant did it
            out.status = "killed"
            lines = [ln for ln in proc.stdout.splitlines() if ln.startswith(("FAILED", "ERROR"))]
            out.detail = lines[0] if lines else proc.stdout.strip().splitlines()[-1:][0]
        else:  # 4: usage error (a test id not found), 5: no tests collected
            out.status = "error"
            out.detail = (proc.stdout + proc.stderr).strip()[-400:]
    except subprocess.TimeoutExpired:
        out.status, out.detail = "timeout", f"> {timeout:g} s"
    finally:  # always restore (also on KeyboardInterrupt), never leave a mutated tree
        path.write_text(original, encoding="utf-8")
    out.seconds = time.perf_counter() - t0
    return out


# ----------------------------------------------------------------------------- reports
def _score_rows(outcomes: list[Outcome], key: str) -> list[tuple[str, Counter]]:
    groups: dict[str, Counter] = defaultdict(Counter)
    for o in outcomes:
        groups[getattr(o, key)][o.status] += 1
    return sorted(groups.items())


def score_table(outcomes: list[Outcome], key: str = "module") -> str:
    """Markdown table: killed / survived / equivalent / total (and score) per ``key``."""
    head = (f"| {key} | killed | survived | equivalent | other | total | score |\n"
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    rows = [head]
    tot: Counter = Counter()
    for name, c in [*_score_rows(outcomes, key), ("**all**", None)]:  # type: ignore[list-item]
        if c is None:
            c = tot
        else:
            tot.update(c)
        killed = c["killed"] + c["timeout"]
        other = c["stale"] + c["error"]
        total = sum(c.values())
        judged = total - c["equivalent"]
        score = f"{killed}/{judged}" + (f" ({100 * killed / judged:.0f} %)" if judged else "")
        rows.append(f"| {name} | {killed} | {c['survived']} | {c['equivalent']} | {other} | "
                    f"{total} | {score} |")
    return "\n".join(rows)


def equivalent_list() -> str:
    return "\n".join(f"- `{m.id}` ({m.file}): {m.equivalent}" for m in MUTANTS if m.equivalent)


def _select(args: argparse.Namespace) -> list[Mutant]:
    sel = MUTANTS
    if args.module:
        sel = [m for m in sel if args.module in (m.module, m.file, Path(m.file).stem)]
    if args.cls:
        sel = [m for m in sel if args.cls in (m.cls, m.cls.split(":")[0])]
    if args.id:
        sel = [m for m in sel if m.id in args.id]
    return sel


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--list", action="store_true", help="list the catalogue and exit")
    p.add_argument("--module", help="only mutants of this module (e.g. regions, certificate)")
    p.add_argument("--class", dest="cls", help="only mutants of this class (e.g. psd-fold), or of "
                   "a group (e.g. bisection: every bisection:* class)")
    p.add_argument("--id", action="append", help="only this mutant (repeatable)")
    p.add_argument("--timeout", type=float, default=300.0, help="seconds per mutant")
    p.add_argument("--json", dest="json_out", help="write the outcomes to this JSON file")
    p.add_argument("--markdown", action="store_true",
                   help="print the score tables (per module, per class) as markdown")
    p.add_argument("--against", nargs="+", metavar="TEST",
                   help="run every selected mutant against these tests (files or node ids) "
                        "instead of its targeted ones, e.g. to see what the rest of the suite "
                        "notices")
    p.add_argument("--in-place", action="store_true",
                   help="mutate the working tree itself (restored in a finally) instead of a "
                        "temporary copy")
    args = p.parse_args(argv)
    sel = _select(args)
    if args.against:
        sel = [dataclasses.replace(m, tests=tuple(args.against)) for m in sel]
    if args.list:
        for m in sel:
            n = snippet_count(m)
            flag = "" if n == 1 else f"  [STALE: {n} matches]"
            eq = "  [equivalent]" if m.equivalent else ""
            print(f"{m.id:40s} {m.module:12s} {m.cls:26s} {len(m.tests)} tests{eq}{flag}")
        print(f"{len(sel)} mutants")
        return 0
    if not sel:
        print("no mutant selected", file=sys.stderr)
        return 2
    t_all = time.perf_counter()
    outcomes: list[Outcome] = []
    tmp = None
    try:
        if args.in_place:
            root = ROOT
        else:
            tmp = Path(tempfile.mkdtemp(prefix="tstoolbox-mutation-"))
            _copy_tree(tmp)
            root = tmp
        ok, log = baseline(sel, root, max(args.timeout, 600.0))
        if not ok:
            print("The targeted tests fail on the UNMUTATED tree — fix them first (no mutant "
                  "was run):\n" + log, file=sys.stderr)
            return 2
        print(f"baseline: the targeted tests pass on the unmutated tree "
              f"({time.perf_counter() - t_all:.0f} s)", flush=True)
        for k, m in enumerate(sel, 1):
            o = run_mutant(m, root, args.timeout)
            outcomes.append(o)
            print(f"[{k:3d}/{len(sel)}] {o.status:10s} {o.seconds:6.1f}s  {m.id}"
                  + (f"  — {o.detail}" if o.status in ("survived", "stale", "error") else ""),
                  flush=True)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    wall = time.perf_counter() - t_all
    counts = Counter(o.status for o in outcomes)
    print(f"\n{len(outcomes)} mutants in {wall:.0f} s: " + ", ".join(
        f"{k} {v}" for k, v in sorted(counts.items())))
    survivors = [o.id for o in outcomes if o.status == "survived"]
    if survivors:
        print("SURVIVED: " + ", ".join(survivors))
    if args.markdown:
        print("\n" + score_table(outcomes, "module") + "\n\n" + score_table(outcomes, "cls"))
        if any(o.status == "equivalent" for o in outcomes):
            print("\nEquivalent mutants (not scored):\n" + equivalent_list())
    if args.json_out:
        Path(args.json_out).write_text(json.dumps(
            {"wall_seconds": wall, "python": sys.version.split()[0],
             "outcomes": [asdict(o) for o in outcomes]}, indent=1), encoding="utf-8")
    bad = counts["survived"] + counts["stale"] + counts["error"]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
