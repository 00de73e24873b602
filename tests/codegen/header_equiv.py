"""Is a committed generated C header still what the design and the generator produce today?

A byte-for-byte comparison of a committed header with a freshly generated one fails on a clean
machine whenever a dependency moves the last digits of a solver's output (a float32 literal
printed one digit shorter, a pair of mirrored gains that are equal in float32 today and one ulp
apart tomorrow, so the generator shares a product it did not share before). This module compares
what matters instead, in three parts:

(a) text: the header outside the body of ``<prefix>_control`` (comments, defines, declarations,
    the membership and reference functions) must be equal token for token. Only the body of the
    fast law, whose sharing/factoring of products follows exact float32 equalities and therefore
    legitimately flips with solver noise, and the numbers that describe that factoring in the
    comment (``Cost per call: ...``, ``It keeps N of the ...``) are left out of this part. (With
    gains moved by 1e-7 relative noise, the certified design's fast law took 8 different
    factorings in 40 trials, 30 to 34 multiplies; the paper's exactly mirror-symmetric gains,
    whose monomial form has many exact zeros, took 24, 48 to 61 multiplies instead of 16.)
(b) numbers: every numeric literal in the code outside that body (the gain and bound tables, the
    defines) must agree within ``RTOL`` relative to itself plus ``FLOOR`` relative to the largest
    magnitude of its table; integers exactly. Numbers printed in comments (margins, bounds,
    parameters) must agree within the same ``RTOL`` plus half a unit in the last printed digit of
    each (both are roundings, to their printed precision, of values that may differ by solver
    noise).
(c) behaviour: the fast and the reference law of both headers, compiled for the host with the
    strict flags (:func:`cbuild.build_host`), must give the same outputs on seeded random
    in-bounds vectors within what the (already tolerated) difference of their gain tables and
    each implementation's float32 accuracy explain (see :func:`output_tolerance`). This is what checks
    the excluded body: a different factoring is fine, a different law is not. Without gcc, (c) is
    skipped with a warning and only (a) + (b) are checked.

Tolerances
----------
``RTOL = 1e-5``: the gains of the pendubot designs regenerated with today's PyPI packages
(numpy 2.4.6, scipy 1.17.1, cvxpy 1.9.4, clarabel 0.11.1) differ from the committed ones by at
most 1.7e-7 relative, entrywise (the paper's LQR gains: 6.1e-8, i.e. float32 printing of values
equal to ~1e-12; the certified LMI design: 1.7e-7); cross-platform solver/LAPACK noise is of
that order, so 1e-5 leaves a factor ~60. A real design change moves gains by far more: a 0.1 %
change of one physical parameter (m1, L1 or r) or of R moves the paper's per-vertex LQR gains by
4e-4 to 4e-3 at the most affected entry (median 1.4e-4 to 6.6e-4), 40 to 400 times RTOL, and
``tests/codegen/test_header_equiv.py`` shows that even a uniform or a random-sign 1e-4 relative
perturbation of the gains, or 1e-3 of the smallest gain alone, is reported.
``FLOOR = 1e-7`` of a table's largest magnitude, for entries that are (nearly) zero: an LMI
solution is accurate relative to its own size (interior-point tolerances ~1e-8, amplified by the
inversion K = Y X^-1), so a structural zero comes out as noise of up to ~1e-7 of the table's
largest entry (the observed noise is smaller: entrywise 1.7e-7 even on the certified design's
smallest gains, 3e-3 of its largest). The floor allows the smallest pendubot gains (5e-4 of the
largest) 2e-4 relative, so a 1e-3 change of any gain is still reported.
``IMPL_TOL = 1e-6``: the accuracy every generated law must have against the exact Python law,
relative to the law's size ``s_k = Σ_j (Σ_i h_i |K_i,kj|) |x_j|`` (``test_c_compare.TOL``).
"""

from __future__ import annotations

import difflib
import re
import tempfile
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import cbuild
import numpy as np

__all__ = [
    "FLOOR",
    "IMPL_TOL",
    "RTOL",
    "Equivalence",
    "assert_header_current",
    "compare_headers",
    "output_tolerance",
]

RTOL = 1e-5
FLOOR = 1e-7
IMPL_TOL = 1e-6
N_VECTORS = 400

_TOKEN = re.compile(
    r"(?P<ver>\d+(?:\.\d+){2,})"  # a version (0.1.0): compared as a word
    r"|(?P<num>(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?[fF]?)"
    r"|(?P<id>[A-Za-z_]\w*)"
    r"|(?P<op>\S)"
)
_COMMENT = re.compile(r"/\*.*?\*/", re.S)


# --------------------------------------------------------------------------- tokens
@dataclass(frozen=True)
class _Num:
    text: str  # as printed, with the folded sign
    value: float
    integer: bool
    line: int
    group: int  # numbers of one table / define / statement share a group
    masked: bool = False

    @property
    def kind(self) -> str:
        if self.masked:
            return "<masked number>"
        if self.integer:
            return "<int>"
        return "<float f>" if self.text[-1] in "fF" else "<float>"

    def half_unit(self) -> float:
        """Half a unit in the last printed digit (0 for integers and one-digit decimals)."""
        mant = self.text.lstrip("+-").rstrip("fF")
        mant, _, exp = mant.partition("e") if "e" in mant else mant.partition("E")
        if self.integer or ("." not in mant and not exp):
            return 0.0
        digits = mant.replace(".", "").lstrip("0")
        if not exp and len(digits) <= 1:
            return 0.0  # 0.01, 0.5: short exact decimals, not roundings
        decimals = len(mant.partition(".")[2])
        return 0.5 * 10.0 ** (int(exp or 0) - decimals)


_Tok = str | _Num


def _tokens(text: str, first_line: int, group0: int, *, comment: bool) -> tuple[list[_Tok], int]:
    """Tokens of ``text``; numbers carry their (folded unary minus) value and a group number."""
    out: list[_Tok] = []
    group = group0
    line = first_line
    pos = 0
    prev_end = -1
    for m in _TOKEN.finditer(text):
        line += text.count("\n", pos, m.start())
        pos = m.start()
        kind = m.lastgroup
        tok = m.group()
        if kind == "num":
            neg = (
                out
                and out[-1] == "-"
                and prev_end == m.start()  # "-" written right against the number
                and (len(out) < 2 or not (isinstance(out[-2], _Num) or re.fullmatch(r"\w+|[)\]]", str(out[-2]))))
            )
            if neg:
                out.pop()
                tok = "-" + tok
            body = tok.rstrip("fF")
            integer = re.fullmatch(r"-?\d+", body) is not None
            out.append(_Num(tok, float(body), integer, line, group))
        else:
            out.append(tok)
            if not comment and tok == ";":
                group += 1
        prev_end = m.end()
    return out, group


def _mask_factoring(toks: list[_Tok]) -> list[_Tok]:
    """Mask the comment's numbers that describe the fast law's factoring, not the design."""
    out = list(toks)
    words = [t if isinstance(t, str) else None for t in out]
    for k in range(len(out)):
        if words[k : k + 3] == ["Cost", "per", "call"]:  # ... up to the end of the sentence
            j = k
            while j < len(out) and out[j] != ".":
                if isinstance(out[j], _Num):
                    out[j] = _masked(out[j])
                j += 1
        if words[k : k + 2] == ["It", "keeps"] and k + 2 < len(out) and isinstance(out[k + 2], _Num):
            out[k + 2] = _masked(out[k + 2])  # coefficients kept after pruning
    return out


def _masked(n: _Num) -> _Num:
    return _Num(n.text, n.value, n.integer, n.line, n.group, masked=True)


def _fast_body(text: str, prefix: str) -> tuple[str, str]:
    """(text with the body of ``<prefix>_control`` replaced by a marker, that body)."""
    sig = re.search(rf"static inline (?:void|int) {re.escape(prefix)}_control\(", text)
    if sig is None:
        return text, ""
    start = text.index("\n{\n", sig.end()) + 3
    end = text.index("\n}\n", start - 1) + 1
    return text[:start] + "    /* <fast law body> */\n" + text[end:], text[start:end]


def _split(text: str) -> tuple[list[_Tok], list[_Tok]]:
    """Code tokens (a preprocessor line or a statement is a group) and comment tokens."""
    code: list[_Tok] = []
    comments: list[_Tok] = []
    group = 0
    pos = 0
    line = 1
    for m in _COMMENT.finditer(text):
        group = _code_tokens(text[pos : m.start()], line, group, code)
        line += text.count("\n", pos, m.start())
        # the " * " that starts a comment's continuation lines is layout, not text
        body = re.sub(r"\n[ \t]*\*(?!/)", "\n", text[m.start() + 2 : m.end() - 2])
        toks, _ = _tokens(body, line, 0, comment=True)
        comments.extend(["/*", *toks, "*/"])
        line += text.count("\n", m.start(), m.end())
        pos = m.end()
    _code_tokens(text[pos:], line, group, code)
    return code, _mask_factoring(comments)


def _code_tokens(chunk: str, line: int, group: int, out: list[_Tok]) -> int:
    for k, ln in enumerate(chunk.split("\n")):
        if ln.lstrip().startswith("#"):
            toks, _ = _tokens(ln, line + k, group + 1, comment=False)
            group += 2
        else:
            toks, group = _tokens(ln, line + k, group, comment=False)
        out.extend(toks)
    return group


def _skeleton(toks: Sequence[_Tok]) -> list[str]:
    return [t.kind if isinstance(t, _Num) else t for t in toks]


# --------------------------------------------------------------------------- comparison
@dataclass(frozen=True)
class Equivalence:
    """Outcome of :func:`compare_headers`: empty ``problems`` means equivalent."""

    problems: tuple[str, ...]
    compiled: bool
    notes: tuple[str, ...] = field(default=())
    max_table_error: float = 0.0  # largest |Δ| / (RTOL |a| + FLOOR max|table|) seen, <= 1 passes
    max_output_error: float = 0.0  # largest |Δu| / output_tolerance seen, <= 1 passes

    @property
    def ok(self) -> bool:
        return not self.problems


def _where(t: _Tok | None) -> str:
    return f"line {t.line}" if isinstance(t, _Num) else "?"


def _compare_tokens(
    a: list[_Tok], b: list[_Tok], what: str, problems: list[str], *, comment: bool
) -> float:
    sa, sb = _skeleton(a), _skeleton(b)
    if sa != sb:
        sm = difflib.SequenceMatcher(None, sa, sb, autojunk=False)
        shown = 0
        for op, i1, i2, j1, j2 in sm.get_opcodes():
            if op == "equal":
                continue
            ctx = " ".join(sa[max(0, i1 - 6) : i1])
            old = " ".join(_show(t) for t in a[i1:i2]) or "(nothing)"
            new = " ".join(_show(t) for t in b[j1:j2]) or "(nothing)"
            problems.append(f"{what} differs after '... {ctx}': committed '{old}', fresh '{new}'")
            shown += 1
            if shown == 5:
                break
        return float("inf")
    na = [t for t in a if isinstance(t, _Num) and not t.masked]
    nb = [t for t in b if isinstance(t, _Num) and not t.masked]
    worst = 0.0
    if comment:
        for x, y in zip(na, nb, strict=True):
            tol = RTOL * max(abs(x.value), abs(y.value)) + x.half_unit() + y.half_unit()
            err = abs(x.value - y.value)
            if err > tol or (tol == 0 and err > 0):
                problems.append(f"{what}: number {x.text} ({_where(x)}) is {y.text} in the fresh "
                                f"header (tolerance {tol:.3g}: printed precision + {RTOL:g} relative)")
            worst = max(worst, err / tol if tol > 0 else (0.0 if err == 0 else np.inf))
        return worst
    groups: dict[int, list[tuple[_Num, _Num]]] = {}
    for x, y in zip(na, nb, strict=True):
        groups.setdefault(x.group, []).append((x, y))
    for pairs in groups.values():
        va = np.array([x.value for x, _ in pairs])
        vb = np.array([y.value for _, y in pairs])
        ints = np.array([x.integer for x, _ in pairs])
        big = np.max(np.abs(va)) if va.size else 0.0
        tol = np.where(ints, 0.0, RTOL * np.abs(va) + FLOOR * big)
        err = np.abs(va - vb)
        bad = np.flatnonzero(err > tol)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(tol > 0, err / np.where(tol > 0, tol, 1.0), np.where(err > 0, np.inf, 0.0))
        worst = max(worst, float(ratio.max()) if ratio.size else 0.0)
        for k in bad[:5]:
            x, y = pairs[k]
            rel = err[k] / abs(va[k]) if va[k] else np.inf
            problems.append(f"{what}: {x.text} ({_where(x)}) is {y.text} in the fresh header "
                            f"(relative change {rel:.2g}; tolerated {RTOL:g} relative + {FLOOR:g} "
                            "of the table's largest entry)")
        if len(bad) > 5:
            problems.append(f"{what}: ... and {len(bad) - 5} more numbers of that table differ")
    return worst


def _show(t: _Tok) -> str:
    return t.text if isinstance(t, _Num) else t


def _table(text: str, name: str) -> np.ndarray | None:
    m = re.search(rf"static const float {re.escape(name)}((?:\[\w+\])+)\s*=\s*(\{{.*?\}});", text, re.S)
    if m is None:
        return None
    nums = re.findall(r"-?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?", m.group(2))
    return np.array([float(v) for v in nums])


def _define(text: str, macro: str) -> int:
    m = re.search(rf"#define {re.escape(macro)} (\d+)", text)
    if m is None:
        raise AssertionError(f"the header defines no {macro}")
    return int(m.group(1))


def output_tolerance(
    K: np.ndarray | None, K_fresh: np.ndarray | None, h: np.ndarray, x: np.ndarray,
    u_ref: np.ndarray,
) -> np.ndarray:
    """Largest |Δu| (N, m) two equivalent headers may show on the vectors ``x`` (N, n).

    For PDC headers with vertex gains ``K`` and ``K_fresh`` (r, m, n; already within the table
    tolerance of each other) and memberships ``h`` (N, r): what the gain difference explains,
    Σ_j (Σ_i h_i |K_fresh - K|_i,kj) |x_j|, plus ``IMPL_TOL`` s_k for each of the two float32
    implementations (s_k the law's size, see the module docstring). Any other difference is a
    different law. Without gain tables: (RTOL + 2 IMPL_TOL) times the largest |u_k| over the
    vectors.
    """
    if K is None or K_fresh is None or K.shape != K_fresh.shape:
        return np.broadcast_to((RTOL + 2 * IMPL_TOL) * np.abs(u_ref).max(axis=0), u_ref.shape)
    s = np.einsum("nv,vkj,nj->nk", h, np.abs(K), np.abs(x))
    return np.einsum("nv,vkj,nj->nk", h, np.abs(K_fresh - K), np.abs(x)) + 2 * IMPL_TOL * s


def _memberships(z: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """h_i(z) as the header's comment defines them (z[0] the most significant bit)."""
    p = z.shape[1]
    w0 = (hi - z) / (hi - lo)
    bits = (np.arange(2**p)[:, None] >> (p - 1 - np.arange(p))[None, :]) & 1
    return np.prod(np.where(bits[None] == 1, 1.0 - w0[:, None, :], w0[:, None, :]), axis=2)


def _vectors(text: str, prefix: str, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    P = prefix.upper()
    n, m, p = _define(text, f"{P}_NX"), _define(text, f"{P}_NU"), _define(text, f"{P}_NZ")
    lo, hi = _table(text, f"{prefix}_z_lo"), _table(text, f"{prefix}_z_hi")
    if lo is None or hi is None:
        raise AssertionError(f"the header has no {prefix}_z_lo/{prefix}_z_hi bounds tables")
    rng = np.random.default_rng(seed)
    corners = np.where(((np.arange(2**p)[:, None] >> np.arange(p)) & 1) == 1, hi, lo)
    z = np.vstack([rng.uniform(lo, hi, (N_VECTORS - len(corners) - 1, p)), corners,
                   0.5 * (lo + hi)])
    K = _table(text, f"{prefix}_K")
    x = rng.normal(size=(N_VECTORS, n))
    if K is not None:
        K = K.reshape(-1, m, n)
        # half the states scaled so that every column's largest gain contributes alike: a
        # wrong coefficient of a small-gain state then shows as much as one of a large-gain state
        colmax = np.abs(K).max(axis=(0, 1))
        x[N_VECTORS // 2 :] /= np.where(colmax > 0, colmax, 1.0)
    return x, z, K


def _compiled(
    committed: str, fresh: str, prefix: str, work: Path, seed: int, problems: list[str]
) -> float:
    x, z, K = _vectors(committed, prefix, seed)
    vec = work / "equiv_vectors.h"
    x32, z32 = cbuild.write_vectors(vec, x, z)
    outs = []
    for tag, text in (("committed", committed), ("fresh", fresh)):
        header = work / f"equiv_{tag}.h"
        header.write_text(text, encoding="ascii")
        exe = cbuild.build_host(header, vec, prefix, work / f"equiv_{tag}")
        outs.append(cbuild.parse_harness(cbuild._run([exe]), _define(text, f"{prefix.upper()}_NU")))
    _, _, K_fresh = _vectors(fresh, prefix, seed)
    lo, hi = _table(committed, f"{prefix}_z_lo"), _table(committed, f"{prefix}_z_hi")
    assert lo is not None and hi is not None
    h = _memberships(z32.astype(float), lo, hi)
    worst = 0.0
    for which in ("fast", "reference"):
        a = getattr(outs[0], which).astype(float)
        b = getattr(outs[1], which).astype(float)
        tol = output_tolerance(K, K_fresh, h, x32.astype(float), outs[0].reference.astype(float))
        ratio = np.abs(a - b) / tol
        worst = max(worst, float(ratio.max()))
        if not np.all(np.isfinite(b)) or ratio.max() > 1.0:
            n, k = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
            name = f"{prefix}_control" + ("" if which == "fast" else "_reference")
            problems.append(
                f"compiled {name} differs on {int(np.sum(ratio > 1))} of {len(a)} seeded in-bounds "
                f"vectors: worst u[{k}] = {a[n, k]:.9g} (committed) vs {b[n, k]:.9g} (fresh), "
                f"{ratio[n, k]:.3g} times the tolerance {tol[n, k]:.3g}")
    return worst


def compare_headers(
    committed: str, fresh: str, *, work: Path | None = None, compile: bool | None = None,
    seed: int = 20261221,
) -> Equivalence:
    """Compare two generated headers as (a) text, (b) numbers and (c) compiled behaviour.

    ``compile=None`` compiles when gcc is on PATH and the header has a ``<prefix>_control``
    (a header without one, e.g. cert_pendubot_geometry.h, is all text and numbers); ``True``
    requires it; ``False`` checks (a) + (b) only.
    """
    problems: list[str] = []
    notes: list[str] = []
    sig = re.search(r"static inline (?:void|int) (\w+)_control\(const float \*x", committed)
    prefix = sig.group(1) if sig else None
    ca, _ = _fast_body(committed, prefix) if prefix else (committed, "")
    cb, _ = _fast_body(fresh, prefix) if prefix else (fresh, "")
    code_a, com_a = _split(ca)
    code_b, com_b = _split(cb)
    worst = _compare_tokens(com_a, com_b, "comment", problems, comment=True)
    worst = max(worst, _compare_tokens(code_a, code_b, "code", problems, comment=False))
    out_worst = 0.0
    can = prefix is not None and not cbuild.missing_tools("gcc")
    if compile and not can:
        raise RuntimeError("compile=True but gcc is not on PATH or the header has no _control")
    ran = False
    if can and compile is not False:
        if not problems:  # (when text or tables differ the header is stale already)
            with tempfile.TemporaryDirectory() as d:
                out_worst = _compiled(committed, fresh, str(prefix), Path(work or d), seed, problems)
            ran = True
    elif prefix is not None and compile is None:
        notes.append("gcc not found on PATH: checked text (a) and numbers (b) only; the compiled "
                     "comparison (c) of the control functions was skipped")
    return Equivalence(tuple(problems), ran, tuple(notes), worst, out_worst)


def assert_header_current(
    committed: Path, fresh: Path, regenerate: str, work: Path | None = None
) -> Equivalence:
    """Fail, telling the user how to regenerate, unless ``committed`` is equivalent to ``fresh``."""
    if not committed.is_file():
        raise AssertionError(f"{committed} is missing; regenerate it with {regenerate}")
    a, b = committed.read_text(), fresh.read_text()
    res = compare_headers(a, b, work=work)
    for note in res.notes:
        warnings.warn(f"{committed.name}: {note}", stacklevel=2)
    if not res.ok:
        diff = "".join(list(difflib.unified_diff(
            a.splitlines(keepends=True), b.splitlines(keepends=True), "committed", "regenerated"))[:60])
        raise AssertionError(
            f"{committed} is stale: it differs from what the design and the generator produce "
            f"today by more than solver noise:\n  - " + "\n  - ".join(res.problems)
            + f"\nRegenerate it with `{regenerate}` and commit it.\n{diff}")
    return res
