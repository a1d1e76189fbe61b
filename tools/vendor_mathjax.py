"""Copy an offline MathJax 3 bundle into the book's sources so math renders without a CDN.

The source is the PyPI package ``django-static-mathjax`` (MathJax 3.2.2, installed by the
``book`` extra), which ships MathJax's ``es5/`` build tree. Only the parts needed by the CHTML
output are copied: the ``tex-mml-chtml.js`` / ``tex-chtml.js`` entry points plus the
lazily-loaded components next to them (TeX extensions, CHTML fonts, menu, accessibility).

Destination: ``_vendor/_static/mathjax/``. ``_config.yml`` lists ``_vendor`` in
``html_extra_path``, so Sphinx copies it to ``_build/html/_static/mathjax/`` and
``mathjax_path: mathjax/tex-mml-chtml.js`` (relative to ``_static``) finds it.

Why not a root ``_static/mathjax/``: Jupyter Book 1.x adds *every* ``*.js`` file found under
``html_static_path`` (when a root ``_static`` folder exists) to ``html_js_files``, which would
put a few hundred MathJax component ``<script>`` tags on every page.

The copy is idempotent: a stamp file records the MathJax version and the file list, and an
up-to-date copy is left alone. Run ``python tools/vendor_mathjax.py --force`` to redo it.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import sys
from importlib import resources
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DEST = ROOT / "_vendor" / "_static" / "mathjax"
STAMP = DEST / ".vendored.json"

# Paths inside MathJax's es5/ tree that are copied (files or whole directories).
KEEP = [
    "tex-mml-chtml.js",
    "tex-chtml.js",
    "input",  # tex/mml input jax and the autoloaded [tex]/... extensions
    "output/chtml.js",
    "output/chtml",  # CHTML fonts (woff-v2) and font data
    "adaptors",
    "a11y",  # assistive MathML / explorer, loaded on demand from the menu
    "sre",  # speech-rule-engine used by the a11y tools
    "ui",  # context menu, lazy typesetting
    "core.js",
    "loader.js",
    "startup.js",
]
# Never copy: latest.js (redirects to a CDN), SVG output, node-only build.
SKIP_NAMES = {"latest.js", "node-main.js"}


def find_source() -> Path:
    """Return MathJax's es5/ directory from the installed ``django-static-mathjax`` package."""
    try:
        base = resources.files("mathjax")
    except ModuleNotFoundError:
        sys.exit(
            "vendor_mathjax: the package 'django-static-mathjax' is not installed "
            "(pip install django-static-mathjax, or pip install -e '.[book]')."
        )
    es5 = Path(str(base)) / "static" / "mathjax" / "es5"
    if not (es5 / "tex-mml-chtml.js").is_file():
        sys.exit(f"vendor_mathjax: no MathJax 3 es5 build found at {es5}")
    return es5


def mathjax_version(es5: Path) -> str:
    package_json = es5.parent / "package.json"
    try:
        return json.loads(package_json.read_text(encoding="utf-8"))["version"]
    except (OSError, ValueError, KeyError):
        return "unknown"


def planned_files(es5: Path) -> list[str]:
    files: list[str] = []
    for entry in KEEP:
        src = es5 / entry
        if src.is_dir():
            candidates = sorted(p for p in src.rglob("*") if p.is_file())
        elif src.is_file():
            candidates = [src]
        else:
            sys.exit(f"vendor_mathjax: expected {src} in the MathJax package")
        files.extend(
            p.relative_to(es5).as_posix() for p in candidates if p.name not in SKIP_NAMES
        )
    return sorted(set(files))


def fingerprint(version: str, files: list[str]) -> str:
    return hashlib.sha256(json.dumps([version, files]).encode()).hexdigest()


def is_up_to_date(files: list[str], digest: str) -> bool:
    try:
        stamp = json.loads(STAMP.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return stamp.get("fingerprint") == digest and all((DEST / f).is_file() for f in files)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--force", action="store_true", help="re-copy even if up to date")
    args = parser.parse_args(argv)

    es5 = find_source()
    version = mathjax_version(es5)
    if not version.startswith("3."):
        sys.exit(f"vendor_mathjax: need MathJax 3.x, found {version}")
    files = planned_files(es5)
    digest = fingerprint(version, files)

    if not args.force and is_up_to_date(files, digest):
        print(f"vendor_mathjax: MathJax {version} already in {DEST.relative_to(ROOT)}")
        return 0

    if DEST.exists():
        shutil.rmtree(DEST)
    for rel in files:
        target = DEST / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(es5 / rel, target)
    license_file = es5.parent / "LICENSE"
    if license_file.is_file():
        shutil.copy2(license_file, DEST / "LICENSE")
    # The whole _vendor/ tree is generated: keep it out of git without touching .gitignore.
    (ROOT / "_vendor" / ".gitignore").write_text("*\n", encoding="utf-8")
    STAMP.write_text(
        json.dumps({"version": version, "fingerprint": digest, "files": len(files)}, indent=1),
        encoding="utf-8",
    )
    size_mb = sum((DEST / f).stat().st_size for f in files) / 1e6
    print(
        f"vendor_mathjax: copied MathJax {version} ({len(files)} files, {size_mb:.1f} MB) "
        f"to {DEST.relative_to(ROOT)}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
