"""Vendor MathJax into the documentation site, so formulas typeset with no network.

The site loads MathJax from ``docs/javascripts/vendor/mathjax-<version>/`` (see ``mkdocs.yml``),
never from a CDN. This script re-creates that folder from the npm registry package ``mathjax``
at a pinned version, checked against the registry's published integrity hash:

    python tools/vendor_mathjax.py            # needs `npm` (reaches the npm registry once)

Only what the site uses is kept: the combined component ``tex-chtml-full.js`` (TeX input with
every TeX extension built in, so no extension is ever fetched lazily; CommonHTML output), the
CommonHTML web fonts it loads from ``output/chtml/fonts/woff-v2/``, and the Apache-2.0 licence.
``SHA256SUMS`` lists every vendored file (``tests/test_docs.py`` checks it, so an accidental
edit of a vendored file fails the tests); ``SOURCE.txt`` says where the files came from.
"""

from __future__ import annotations

import base64
import hashlib
import shutil
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

VERSION = "3.2.2"
# `npm view mathjax@3.2.2 dist.integrity`
INTEGRITY = "sha512-Bt+SSVU8eBG27zChVewOicYs7Xsdt40qm4+UpHyX7k0/O9NliPc+x77k1/FEsPsjKPZGJvtRZM1vO+geW0OhGw=="
COMPONENT = "tex-chtml-full.js"
KEEP = ("LICENSE", f"es5/{COMPONENT}", "es5/output/chtml/fonts/woff-v2/")

ROOT = Path(__file__).resolve().parents[1]
DEST = ROOT / "docs" / "javascripts" / "vendor" / f"mathjax-{VERSION}"


def _fetch(tmp: Path) -> Path:
    subprocess.run(
        ["npm", "pack", "--silent", f"mathjax@{VERSION}", "--pack-destination", str(tmp)],
        check=True,
        capture_output=True,
    )
    tgz = tmp / f"mathjax-{VERSION}.tgz"
    algo, b64 = INTEGRITY.split("-", 1)
    digest = base64.b64encode(hashlib.new(algo, tgz.read_bytes()).digest()).decode()
    if digest != b64:
        sys.exit(f"{tgz.name}: {algo} {digest} does not match the pinned integrity {b64}")
    return tgz


def main() -> None:
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        with tarfile.open(_fetch(tmp)) as tar:
            members = [
                m
                for m in tar.getmembers()
                if m.isfile() and m.name.removeprefix("package/").startswith(KEEP)
            ]
            tar.extractall(tmp, members=members, filter="data")
        if DEST.exists():
            shutil.rmtree(DEST)
        sums = []
        for m in sorted(members, key=lambda m: m.name):
            rel = m.name.removeprefix("package/").removeprefix("es5/")
            out = DEST / rel
            out.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(tmp / m.name, out)
            sums.append(f"{hashlib.sha256(out.read_bytes()).hexdigest()}  {rel}\n")
    (DEST / "SHA256SUMS").write_text("".join(sums), encoding="utf-8")
    (DEST / "SOURCE.txt").write_text(
        f"MathJax {VERSION}, from the npm registry package mathjax@{VERSION}\n"
        f"(tarball integrity {INTEGRITY}).\n"
        f"Files kept: es5/{COMPONENT} -> {COMPONENT}, es5/output/chtml/fonts/woff-v2/ -> "
        "output/chtml/fonts/woff-v2/, LICENSE (Apache License 2.0).\n"
        "Re-create with: python tools/vendor_mathjax.py\n",
        encoding="utf-8",
    )
    size = sum(p.stat().st_size for p in DEST.rglob("*") if p.is_file())
    print(f"vendored {len(sums)} files, {size / 1024:.0f} KiB, into {DEST.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
