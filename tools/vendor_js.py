"""Vendor the site's third-party JavaScript, so the documentation renders with no network.

The site loads these from ``docs/javascripts/vendor/<package>-<version>/`` (see ``mkdocs.yml``),
never from a CDN. This script re-creates those folders from the npm registry packages at pinned
versions, each checked against the registry's published integrity hash:

    python tools/vendor_js.py            # needs `npm` (reaches the npm registry once)

- ``mathjax`` 3.2.2 (Apache-2.0): only what the site uses, the combined component
  ``tex-chtml-full.js`` (TeX input with every TeX extension built in, so no extension is ever
  fetched lazily; CommonHTML output) and the CommonHTML web fonts it loads from
  ``output/chtml/fonts/woff-v2/``.
- ``iframe-worker`` 1.0.4 (MIT): the 1.4 kB shim that lets the theme's search run in a page
  opened from disk (``file://``, where browsers refuse web workers). The theme's offline plugin
  would otherwise load it from a CDN.

Each folder keeps the package's licence, ``SOURCE.txt`` (where the files came from) and
``SHA256SUMS`` (``tests/test_docs.py`` checks it, so an accidental edit of a vendored file fails
the tests).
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

# name, version, `npm view NAME@VERSION dist.integrity`, {path in the package: path vendored}
PACKAGES = [
    (
        "mathjax",
        "3.2.2",
        "sha512-Bt+SSVU8eBG27zChVewOicYs7Xsdt40qm4+UpHyX7k0/O9NliPc+x77k1/FEsPsjKPZGJvtRZM1vO+geW0OhGw==",
        {
            "LICENSE": "LICENSE",
            "es5/tex-chtml-full.js": "tex-chtml-full.js",
            "es5/output/chtml/fonts/woff-v2/": "output/chtml/fonts/woff-v2/",
        },
    ),
    (
        "iframe-worker",
        "1.0.4",
        "sha512-roeaaI+Lg1LJNfgpCjoRe/+WzEjy9+Z08LoEvu85MCPbBjwm+qXz8Ag5U05lHa6V1CysZyGzE0SOkAtSUA5q7Q==",
        {"LICENSE": "LICENSE", "shim/index.js": "shim.js"},
    ),
]

ROOT = Path(__file__).resolve().parents[1]
VENDOR = ROOT / "docs" / "javascripts" / "vendor"


def _fetch(name: str, version: str, integrity: str, tmp: Path) -> Path:
    subprocess.run(
        ["npm", "pack", "--silent", f"{name}@{version}", "--pack-destination", str(tmp)],
        check=True,
        capture_output=True,
    )
    tgz = tmp / f"{name}-{version}.tgz"
    algo, b64 = integrity.split("-", 1)
    digest = base64.b64encode(hashlib.new(algo, tgz.read_bytes()).digest()).decode()
    if digest != b64:
        sys.exit(f"{tgz.name}: {algo} {digest} does not match the pinned integrity {b64}")
    return tgz


def vendor(name: str, version: str, integrity: str, keep: dict[str, str]) -> None:
    dest = VENDOR / f"{name}-{version}"
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        with tarfile.open(_fetch(name, version, integrity, tmp)) as tar:
            members = [
                m
                for m in tar.getmembers()
                if m.isfile() and m.name.removeprefix("package/").startswith(tuple(keep))
            ]
            tar.extractall(tmp, members=members, filter="data")
        if dest.exists():
            shutil.rmtree(dest)
        sums = []
        for m in sorted(members, key=lambda m: m.name):
            rel = m.name.removeprefix("package/")
            src = next(k for k in keep if rel.startswith(k))
            out_rel = keep[src] + rel[len(src) :]
            out = dest / out_rel
            out.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(tmp / m.name, out)
            sums.append(f"{hashlib.sha256(out.read_bytes()).hexdigest()}  {out_rel}\n")
    (dest / "SHA256SUMS").write_text("".join(sums), encoding="utf-8")
    kept = ", ".join(f"{k} -> {v}" for k, v in keep.items())
    (dest / "SOURCE.txt").write_text(
        f"{name} {version}, from the npm registry package {name}@{version}\n"
        f"(tarball integrity {integrity}).\n"
        f"Files kept: {kept}.\n"
        "Re-create with: python tools/vendor_js.py\n",
        encoding="utf-8",
    )
    size = sum(p.stat().st_size for p in dest.rglob("*") if p.is_file())
    print(f"vendored {len(sums)} files, {size / 1024:.0f} KiB, into {dest.relative_to(ROOT)}")


def main() -> None:
    for package in PACKAGES:
        vendor(*package)


if __name__ == "__main__":
    main()
