"""Notebooks under book/ are stored without outputs: the book build re-executes them.

Strip a notebook with ``jupyter nbconvert --clear-output --inplace book/NAME.ipynb``.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

BOOK = Path(__file__).resolve().parent.parent / "book"
NOTEBOOKS = sorted(p for p in BOOK.rglob("*.ipynb") if ".ipynb_checkpoints" not in p.parts)


def notebook_problems(path: Path) -> list[str]:
    """Reasons why the notebook at ``path`` is not clean (empty list if it is)."""
    nb = json.loads(path.read_text(encoding="utf-8"))
    problems = []
    for i, cell in enumerate(nb.get("cells", [])):
        if cell.get("cell_type") != "code":
            continue
        if cell.get("outputs"):
            problems.append(f"cell {i} has {len(cell['outputs'])} output(s)")
        if cell.get("execution_count") is not None:
            problems.append(f"cell {i} has execution_count {cell['execution_count']}")
    if nb.get("metadata", {}).get("widgets"):
        problems.append("notebook metadata holds saved widget state")
    return problems


def test_notebook_discovery():
    """The parametrized test runs over every notebook that the table of contents names."""
    toc = (BOOK.parent / "_toc.yml").read_text(encoding="utf-8")
    named = {line.split("file:")[1].strip() for line in toc.splitlines() if "file:" in line}
    named.add(next(line.split("root:")[1].strip() for line in toc.splitlines()
                   if line.startswith("root:")))
    found = {p.relative_to(BOOK.parent).with_suffix("").as_posix() for p in NOTEBOOKS}
    expected = {n for n in named if (BOOK.parent / f"{n}.ipynb").is_file()}
    assert len(expected) >= 12, expected
    assert expected <= found, expected - found


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.relative_to(BOOK).as_posix())
def test_notebook_is_stored_without_outputs(path):
    assert notebook_problems(path) == [], f"{path.name}: {notebook_problems(path)}"


def test_checker_detects_outputs(tmp_path):
    """The checker itself flags outputs and execution counts (so zero notebooks is meaningful)."""
    dirty = {
        "cells": [
            {
                "cell_type": "code",
                "execution_count": 1,
                "metadata": {},
                "outputs": [{"output_type": "stream", "name": "stdout", "text": "1\n"}],
                "source": "print(1)",
            }
        ],
        "metadata": {},
        "nbformat": 4,
        "nbformat_minor": 5,
    }
    path = tmp_path / "dirty.ipynb"
    path.write_text(json.dumps(dirty), encoding="utf-8")
    assert len(notebook_problems(path)) == 2
    dirty["cells"][0].update(execution_count=None, outputs=[])
    path.write_text(json.dumps(dirty), encoding="utf-8")
    assert notebook_problems(path) == []
