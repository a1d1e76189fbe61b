"""Copy the book's sources into a scratch folder, where its chapters are executed and built.

``make book`` and ``make test`` execute every chapter once, with nbmake on both cores
(``pytest --nbmake --overwrite -n 2``, each notebook a test item), into this copy, then build
the HTML from the executed copy with Jupyter Book's own execution off. ``book/`` itself stays
output-free, and only what ``_toc.yml`` names is copied, so whatever else lies in the checkout
(a ``build/`` left by ``pip wheel .``, a draft notebook) is not part of the book.

Usage: ``python tools/stage_book.py DEST`` (``DEST`` is emptied first).
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
#: besides the pages of the toc: configuration, bibliography, static files, Sphinx extensions
#: the root favicon.ico and the vendored MathJax (tools/vendor_mathjax.py)
SUPPORT = ("_config.yml", "_toc.yml", "references.bib", "_static", "_extra", "tools",
           "_vendor")
SUFFIXES = (".ipynb", ".md")


def toc_files(toc_file: Path = ROOT / "_toc.yml") -> list[str]:
    """Every file ``_toc.yml`` names (root-relative, without suffix), in reading order."""
    toc = yaml.safe_load(toc_file.read_text(encoding="utf-8"))
    files = [toc["root"]]

    def walk(entries):
        for entry in entries or []:
            if "file" in entry:
                files.append(entry["file"])
            for key in ("chapters", "sections", "parts"):
                walk(entry.get(key))

    for key in ("chapters", "parts", "sections"):
        walk(toc.get(key))
    return files


def _source(stem: str) -> Path:
    found = [ROOT / f"{stem}{s}" for s in SUFFIXES if (ROOT / f"{stem}{s}").is_file()]
    if len(found) != 1:
        raise SystemExit(f"_toc.yml names {stem}: expected one of {SUFFIXES}, found {found}")
    return found[0]


def _config_without_execution(text: str) -> str:
    """``_config.yml`` with Jupyter Book's execution switched off (the notebooks come
    executed); fails loudly if the setting it replaces is not there."""
    key = "execute_notebooks: force"
    if text.count(key) != 1:
        raise SystemExit(f"_config.yml: expected one '{key}' to switch off")
    return text.replace(key, 'execute_notebooks: "off"  # executed by nbmake (stage_book.py)')


def stage(dest: Path) -> list[Path]:
    """Copy the book into ``dest``; return the notebooks to execute."""
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    for name in SUPPORT:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=shutil.ignore_patterns("__pycache__"))
        elif src.is_file():
            shutil.copy2(src, dest / name)
    config = dest / "_config.yml"
    config.write_text(_config_without_execution(config.read_text(encoding="utf-8")),
                      encoding="utf-8")
    notebooks = []
    for stem in toc_files():
        src = _source(stem)
        target = dest / src.relative_to(ROOT)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, target)
        if target.suffix == ".ipynb":
            notebooks.append(target)
    return notebooks


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dest", type=Path, help="scratch folder (emptied first)")
    args = parser.parse_args(argv)
    dest = args.dest.resolve()
    if dest == ROOT or ROOT.is_relative_to(dest):
        raise SystemExit(f"refusing to empty {dest}: it holds the checkout")
    notebooks = stage(dest)
    print(f"staged {len(notebooks)} notebooks in {dest}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
