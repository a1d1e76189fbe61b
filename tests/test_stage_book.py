"""tools/stage_book.py copies what the book is made of, and nothing else lying in the checkout.

After ``pip install .`` or ``pip wheel .`` setuptools leaves ``build/`` (with a copy of
grasplib and data/README.md), which a ``-W`` build of the checkout would reject as a document
in no toctree. The book is built from the staged copy, which holds only what ``_toc.yml``
names; ``_config.yml`` also builds only toc files, for a build of the checkout itself.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import stage_book
import yaml

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def checkout(tmp_path, monkeypatch):
    """A minimal checkout (config, toc, two pages) with a stray build/ and a draft notebook."""
    sb = stage_book
    root = tmp_path / "repo"
    (root / "book").mkdir(parents=True)
    shutil.copy2(ROOT / "_config.yml", root / "_config.yml")
    (root / "_toc.yml").write_text("format: jb-book\nroot: book/intro\nchapters:\n"
                                   "  - file: book/notes\n", encoding="utf-8")
    nb = {"cells": [], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    (root / "book" / "intro.ipynb").write_text(json.dumps(nb), encoding="utf-8")
    (root / "book" / "notes.md").write_text("# Notes\n", encoding="utf-8")
    (root / "book" / "draft.ipynb").write_text(json.dumps(nb), encoding="utf-8")
    stray = root / "build" / "lib" / "grasplib" / "data" / "README.md"
    stray.parent.mkdir(parents=True)
    stray.write_text("# data\n", encoding="utf-8")
    monkeypatch.setattr(sb, "ROOT", root)
    monkeypatch.setattr(sb.toc_files, "__defaults__", (root / "_toc.yml",))
    return sb, root


def test_only_the_toc_is_staged(checkout, tmp_path):
    sb, root = checkout
    dest = tmp_path / "stage"
    notebooks = sb.stage(dest)
    staged = sorted(p.relative_to(dest).as_posix() for p in dest.rglob("*") if p.is_file())
    assert staged == ["_config.yml", "_toc.yml", "book/intro.ipynb", "book/notes.md"]
    assert [p.name for p in notebooks] == ["intro.ipynb"]
    config = yaml.safe_load((dest / "_config.yml").read_text(encoding="utf-8"))
    assert config["execute"]["execute_notebooks"] == "off"  # nbmake executed them


def test_checkout_config_builds_only_toc_files():
    config = yaml.safe_load((ROOT / "_config.yml").read_text(encoding="utf-8"))
    assert config["only_build_toc_files"] is True
    assert {"build", "_build", "_stage"} <= set(config["exclude_patterns"])
    assert config["execute"]["execute_notebooks"] == "force"  # what stage_book switches off


def test_stage_refuses_to_empty_the_checkout():
    sb = stage_book
    with pytest.raises(SystemExit, match="refusing"):
        sb.main([str(ROOT)])
    with pytest.raises(SystemExit, match="refusing"):
        sb.main([str(ROOT.parent)])
