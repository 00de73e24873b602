"""Rewrite the Sphinx (reST) markup left in docstrings and docs pages as Markdown that
mkdocstrings renders.

    python tools/rest_to_markdown.py            # rewrite tstoolbox/, cases/ and docs/ in place
    python tools/rest_to_markdown.py --check    # only list what would change (exit 1 if any)
    python tools/rest_to_markdown.py FILE ...   # only these files

What it rewrites (in docstrings, i.e. every bare string statement of a module, class or function
body, attribute docstrings included; and in ``docs/**/*.md``):

- reST roles ``:func:`x```, ``:class:``, ``:mod:``, ``:meth:``, ``:attr:``, ``:data:``,
  ``:exc:``, ``:obj:``, ``:const:`` (with the ``~x``, ``.x``, ``!x`` and ``title <x>`` forms)
  become mkdocstrings cross-references ``[`x`][tstoolbox.x]``. The target is resolved like
  Sphinx does (the enclosing class, the module, its parent packages, then the top-level
  packages) against the identifiers the documentation site really has: the ``objects.inv`` of a
  fresh ``mkdocs build``. A target the site does not document (``functools.partial``, a private
  helper) becomes plain code, ``x``, and is listed in the output.
- ``::`` literal markers: ``text::`` becomes ``text:`` (the indented block below already renders
  as code in Markdown) and a line holding only ``::`` is dropped.
- ``.. math::`` directives become display math ``$$ … $$`` (one block per equation group).
- A doctest (``>>>``) in a docstring without a numpydoc "Examples" section gets that section
  header (an "Example" section is renamed "Examples"), so that it renders as code instead of as
  nested block quotes.

``tests/test_docs.py`` fails when any of this markup is back in a docstring or page.
"""

from __future__ import annotations

import argparse
import ast
import os
import re
import subprocess
import sys
import tempfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY_TREES = ("tstoolbox", "cases")
TOP_PACKAGES = ("tstoolbox", "pendubot")

ROLE = re.compile(
    r":(?:py:)?(?P<role>func|class|mod|meth|attr|data|exc|obj|const):`(?P<body>[^`]+)`"
)
QUOTED = re.compile(r"(?P<pre>[rRuU]?(?P<q>\"\"\"|'''|\"|'))(?P<text>.*)(?P=q)", re.S)
EXAMPLES = re.compile(r"^[ \t]*Examples[ \t]*\n[ \t]*-{3,}[ \t]*$", re.M)
# numpydoc's section is "Examples"; mkdocstrings does not know "Example" and renders its
# doctest as prose
SINGULAR = re.compile(r"^(?P<ind>[ \t]*)Example[ \t]*\n(?P=ind)-{3,}[ \t]*$", re.M)


@dataclass
class Report:
    changed: dict[str, int] = field(default_factory=dict)
    unresolved: list[str] = field(default_factory=list)
    manual: list[str] = field(default_factory=list)


def site_identifiers() -> dict[str, str]:
    """Every identifier of the documentation site's inventory (a fresh strict build), with the
    address of the entry it links to."""
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(
            [sys.executable, "-m", "mkdocs", "build", "-q", "--site-dir", tmp],
            cwd=ROOT,
            env=dict(os.environ, NO_MKDOCS_2_WARNING="1"),
            check=True,
        )
        raw = (Path(tmp) / "objects.inv").read_bytes()
    body = zlib.decompress(raw.split(b"\n", 4)[4]).decode()
    known = {}
    for line in body.splitlines():
        if line.strip():
            name, _domain, _priority, uri = line.split(" ", 4)[:4]
            known[name] = uri.replace("$", name) if uri.endswith("$") else uri
    return known


def preferred(ident: str, known: dict[str, str]) -> str:
    """Of the identifiers that link to the same entry as ``ident`` (an object documented under
    its public name and re-exported elsewhere), the public one with the shortest path, preferring
    the module that defines it."""
    same = [n for n, uri in known.items() if uri == known[ident]]
    return min(
        same,
        key=lambda n: (
            any(p.startswith("_") for p in n.split(".")),
            n.count("."),
            not known[n].endswith("#" + n),  # then where it is defined, not a re-import
            len(n),
            n,
        ),
    )


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[0] == "cases":
        parts = parts[1:]
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def resolve(
    target: str, module: str, cls: str | None, known: dict[str, str], role: str = "func"
) -> str | None:
    """The site identifier a Sphinx role's target refers to, or None."""
    target = target.removesuffix("()")
    if target.startswith("."):  # ".name": any documented object whose path ends so
        tail = target
        hits = sorted((k for k in known if k.endswith(tail)), key=lambda k: (len(k), k))
        near = [k for k in hits if k.startswith(module + ".")]
        best = near or hits
        return best[0] if best else None
    scopes = []
    if cls:
        scopes.append(f"{module}.{cls}")
    parts = module.split(".")
    scopes += [".".join(parts[:i]) for i in range(len(parts), 0, -1)]
    scopes += ["", *TOP_PACKAGES]
    for scope in scopes:
        cand = f"{scope}.{target}" if scope else target
        if cand in known:
            return cand
        # A function re-exported under its module's name (tstoolbox.discretize is both)
        shadowed = f"{cand}.{cand.rsplit('.', 1)[-1]}"
        if role != "mod" and shadowed in known:
            return shadowed
    return None


def convert_roles(
    text: str, module: str, cls: str | None, known: dict[str, str], where: str, report: Report
) -> str:
    def sub(m: re.Match[str]) -> str:
        body = m.group("body").strip()
        title = None
        if t := re.fullmatch(r"(?P<title>.+?)\s*<(?P<target>[^<>]+)>", body, re.S):
            title, body = t.group("title"), t.group("target")
        nolink = body.startswith("!")
        target = body.lstrip("!~")
        shown = title or (
            target.rsplit(".", 1)[-1] if body.lstrip("!").startswith("~") else target.lstrip(".")
        )
        shown = shown.removesuffix("()")
        ident = None if nolink else resolve(target, module, cls, known, m.group("role"))
        if ident is not None:
            ident = preferred(ident, known)
        if ident is None:
            report.unresolved.append(f"{where}: {m.group(0)} -> `{shown}` (not in the site)")
            return f"`{shown}`"
        return f"[`{shown}`][{ident}]"

    return ROLE.sub(sub, text)


def convert_literal_markers(text: str) -> str:
    out: list[str] = []
    skip_blank = False
    for line in text.split("\n"):
        s = line.strip()
        if s and skip_blank:
            skip_blank = False
        if s.startswith((">>>", "...")):
            out.append(line)
        elif s == "::":  # drop it and the blank line after it
            skip_blank = bool(out) and not out[-1].strip()
            continue
        elif skip_blank and not s:
            skip_blank = False
            continue
        else:
            line = re.sub(r"\s+::[ \t]*$", "", line)
            out.append(re.sub(r"(?<=\S)::[ \t]*$", ":", line))
    return "\n".join(out)


def convert_math(text: str) -> str:
    lines = text.split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        m = re.fullmatch(r"(?P<ind>[ \t]*)\.\. math::[ \t]*", lines[i])
        if not m:
            out.append(lines[i])
            i += 1
            continue
        ind = m.group("ind")
        i += 1
        body: list[str] = []
        while i < len(lines) and (
            not lines[i].strip() or len(lines[i]) - len(lines[i].lstrip()) > len(ind)
        ):
            body.append(lines[i])
            i += 1
        while body and not body[-1].strip():
            trailing = body.pop()
            lines.insert(i, trailing)
        depth = min(len(b) - len(b.lstrip()) for b in body if b.strip())
        groups: list[list[str]] = [[]]
        for b in body:
            if b.strip():
                groups[-1].append(ind + b[depth:])
            elif groups[-1]:
                groups.append([])
        for n, g in enumerate(x for x in groups if x):
            if n:
                out.append("")
            out += [f"{ind}$$", *g, f"{ind}$$"]
    return "\n".join(out)


LIMIT = 100  # ruff's line-length


def _split_at(line: str, limit: int, indent: int) -> int | None:
    """Rightmost space at or before ``limit`` outside code spans and link brackets."""
    inside = [False] * len(line)
    k = 0
    while k < len(line):  # code spans: a run of n backticks up to the next run of exactly n
        if line[k] == "`":
            n = len(line[k:]) - len(line[k:].lstrip("`"))
            close = re.compile(rf"(?<!`)`{{{n}}}(?!`)").search(line, k + n)
            end = close.end() if close else len(line)
            inside[k:end] = [True] * (end - k)
            k = end
        else:
            k += 1
    depth = 0
    best = None
    for k, ch in enumerate(line[: limit + 1]):
        if inside[k]:
            continue
        depth += (ch == "[") - (ch == "]")
        if ch == " " and k > indent and depth == 0:
            best = k
    return best


def _prose(line: str) -> bool:
    s = line.strip()
    return bool(s) and not s.startswith((">>>", "...", "|", "$$", "```"))


def _item(line: str) -> bool:
    return line.lstrip().startswith(("- ", "* "))


def reflow(text: str, first_col: int, body_indent: int) -> str:
    """Re-wrap the prose lines that the rewrite made longer than ``LIMIT``, pushing the overflow
    into the next line of the same paragraph (or a new line)."""
    lines = text.split("\n")
    pushed = -1  # a line that received overflow is re-wrapped too
    i = 0
    while i < len(lines):
        line = lines[i]
        col = first_col if i == 0 else 0
        indent = len(line) - len(line.lstrip())
        if col + len(line) > LIMIT and ("][" in line or i == pushed) and _prose(line):
            k = _split_at(line, LIMIT - col, indent)
            if k is not None:
                head, tail = line[:k].rstrip(), line[k + 1 :].lstrip()
                lines[i] = head
                nxt = lines[i + 1] if i + 1 < len(lines) else ""
                after = lines[i + 2] if i + 2 < len(lines) else ""
                ind = (
                    indent
                    if i
                    else min(
                        (len(x) - len(x.lstrip()) for x in lines[1:] if x.strip()),
                        default=body_indent,
                    )
                )
                if _item(line):
                    ind = indent + 2
                joins = (
                    _prose(nxt)
                    and not _item(nxt)
                    and len(nxt) - len(nxt.lstrip()) == ind
                    and not re.fullmatch(r"\s*-{3,}\s*", after)
                    and not re.match(r"\s*\w[\w, ]* : ", nxt)
                )
                if joins:
                    lines[i + 1] = " " * ind + tail + " " + nxt.lstrip()
                else:
                    lines.insert(i + 1, " " * ind + tail)
                pushed = i + 1
        i += 1
    return "\n".join(lines)


BORDER = re.compile(r"^(?P<ind>[ \t]*)(?P<cols>={2,}(?: +={2,})+)[ \t]*$")


def convert_simple_tables(text: str) -> str:
    """reST simple tables (``=====  =====`` borders, one header row) as Markdown tables."""
    lines = text.split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        m = BORDER.match(lines[i])
        ends = [k for k in range(i + 1, len(lines)) if lines[k].rstrip() == lines[i].rstrip()]
        if not m or len(ends) < 2 or ends[0] != i + 2:
            out.append(lines[i])
            i += 1
            continue
        ind = m.group("ind")
        starts = [len(ind) + c.start() for c in re.finditer(r"=+", m.group("cols"))]

        def cells(row: str, starts: list[int] = starts) -> list[str]:
            bounds = [*starts[1:], len(row) + 1]
            return [row[a:b].strip() for a, b in zip(starts, bounds, strict=True)]

        rows = [cells(lines[i + 1])] + [cells(r) for r in lines[i + 3 : ends[1]] if r.strip()]
        out.append(ind + "| " + " | ".join(rows[0]) + " |")
        out.append(ind + "|" + "|".join(" --- " for _ in rows[0]) + "|")
        out += [ind + "| " + " | ".join(r) + " |" for r in rows[1:]]
        i = ends[1] + 1
    return "\n".join(out)


def add_examples_header(text: str, where: str, report: Report) -> str:
    text = SINGULAR.sub(lambda m: f"{m['ind']}Examples\n{m['ind']}--------", text)
    lines = text.split("\n")
    first = next((k for k, ln in enumerate(lines) if ln.lstrip().startswith(">>>")), None)
    if first is None:
        return text
    header = EXAMPLES.search(text)
    if header:
        if text[: header.start()].count("\n") > first:
            report.manual.append(f"{where}: a doctest before the Examples section")
        return text
    body = [ln for ln in lines[1:] if ln.strip()]
    base = min((len(ln) - len(ln.lstrip()) for ln in body), default=0)
    ind = lines[first][: len(lines[first]) - len(lines[first].lstrip())]
    if first > 0 and len(ind) != base:
        report.manual.append(f"{where}: an indented doctest outside an Examples section")
        return text
    new = ([""] if first > 0 and lines[first - 1].strip() else []) + [
        f"{ind}Examples",
        f"{ind}--------",
    ]
    return "\n".join(lines[:first] + new + lines[first:])


def _docstrings(tree: ast.Module, module: str) -> list[tuple[ast.Constant, str | None]]:
    found: list[tuple[ast.Constant, str | None]] = []

    def walk(body: list[ast.stmt], cls: str | None) -> None:
        for node in body:
            if (
                isinstance(node, ast.Expr)
                and isinstance(node.value, ast.Constant)
                and isinstance(node.value.value, str)
            ):
                found.append((node.value, cls))
            elif isinstance(node, ast.ClassDef):
                walk(node.body, f"{cls}.{node.name}" if cls else node.name)
            elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                walk(node.body, cls)

    walk(tree.body, None)
    return found


def convert_python(path: Path, known: dict[str, str], report: Report) -> str:
    src = path.read_text(encoding="utf-8")
    module = _module_name(path)
    lines = src.splitlines(keepends=True)
    starts = [0]
    for ln in lines:
        starts.append(starts[-1] + len(ln))

    def offset(lineno: int, col: int) -> int:
        line = lines[lineno - 1]
        return starts[lineno - 1] + len(line.encode()[:col].decode())

    edits = []
    for node, cls in _docstrings(ast.parse(src), module):
        a = offset(node.lineno, node.col_offset)
        b = offset(node.end_lineno or node.lineno, node.end_col_offset or 0)
        seg = src[a:b]
        m = QUOTED.fullmatch(seg)
        if not m:  # implicitly concatenated literals: left alone
            continue
        where = f"{path.relative_to(ROOT)}:{node.lineno}"
        text = m.group("text")
        new = convert_roles(text, module, cls, known, where, report)
        new = convert_math(new)
        new = convert_literal_markers(new)
        new = convert_simple_tables(new)
        new = add_examples_header(new, where, report)
        if new != text:
            first = len(lines[node.lineno - 1].encode()[: node.col_offset].decode())
            new = reflow(new, first + len(m.group("pre")), first)
        if new != text:
            edits.append((a, b, m.group("pre") + new + m.group("q")))
    for a, b, rep in reversed(edits):
        src = src[:a] + rep + src[b:]
    if edits:
        report.changed[str(path.relative_to(ROOT))] = len(edits)
    return src


def convert_markdown(path: Path, known: dict[str, str], report: Report) -> str:
    src = path.read_text(encoding="utf-8")
    out, in_fence = [], False
    for line in src.split("\n"):
        if line.lstrip().startswith(("```", "~~~")):
            in_fence = not in_fence
        out.append(
            line
            if in_fence
            else convert_roles(line, "", None, known, str(path.relative_to(ROOT)), report)
        )
    new = "\n".join(out)
    if new != src:
        report.changed[str(path.relative_to(ROOT))] = 1
    return new


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="*", type=Path)
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 if needed")
    args = ap.parse_args(argv)
    files = [p.resolve() for p in args.files] or [
        *(p for t in PY_TREES for p in sorted((ROOT / t).rglob("*.py"))),
        *sorted((ROOT / "docs").rglob("*.md")),
    ]
    known = site_identifiers()
    report = Report()
    for path in files:
        conv = convert_python if path.suffix == ".py" else convert_markdown
        new = conv(path, known, report)
        if not args.check and str(path.relative_to(ROOT)) in report.changed:
            path.write_text(new, encoding="utf-8")
    for name, n in report.changed.items():
        print(f"{'would change' if args.check else 'changed'} {name} ({n} docstrings)")
    for line in report.unresolved:
        print(f"plain code, no link: {line}")
    for line in report.manual:
        print(f"needs a hand: {line}")
    return 1 if args.check and (report.changed or report.manual) else 0


if __name__ == "__main__":
    sys.exit(main())
