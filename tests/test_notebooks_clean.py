"""Notebooks under book/ are stored without outputs: the book build re-executes them.

Strip a notebook with ``jupyter nbconvert --clear-output --inplace book/NAME.ipynb``.
"""

from __future__ import annotations

import json
import re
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


# --------------------------------------------------------------------------- test-mode cells
# Every chapter sets its workload in one code cell (``FAST = studies.test_mode()``, N_FRAMES,
# DX, ...). It runs in every build but is no reading matter: the myst-nb tag ``remove-cell``
# keeps it, and its output, out of the HTML.

TEST_MODE = re.compile(r"\btest_mode\s*\(|GRASPBOOK_TEST")
USES_FAST = re.compile(r"\bFAST\b")


def _code_cells(nb: dict) -> list[tuple[int, str, list[str]]]:
    """``(index, source, tags)`` of every code cell."""
    cells = []
    for i, cell in enumerate(nb.get("cells", [])):
        if cell.get("cell_type") == "code":
            src = cell.get("source", "")
            cells.append((i, src if isinstance(src, str) else "".join(src),
                          list(cell.get("metadata", {}).get("tags", []))))
    return cells


def plumbing_cells(nb: dict) -> list[int]:
    """Indices of the code cells that call ``test_mode()`` or mention ``GRASPBOOK_TEST``."""
    return [i for i, src, _ in _code_cells(nb) if TEST_MODE.search(src)]


def plumbing_problems(nb: dict) -> list[str]:
    """Test-mode cells that the built HTML would show (empty list if there are none)."""
    return [f"cell {i} calls test_mode() or reads GRASPBOOK_TEST without the 'remove-cell' tag"
            for i, src, tags in _code_cells(nb)
            if TEST_MODE.search(src) and "remove-cell" not in tags]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.relative_to(BOOK).as_posix())
def test_test_mode_cell_is_removed_from_the_html(path):
    nb = json.loads(path.read_text(encoding="utf-8"))
    found = plumbing_cells(nb)
    if any(USES_FAST.search(src) for _, src, _ in _code_cells(nb)):
        # the notebook switches on FAST, so the cell that sets it must be among those checked
        assert found, f"{path.name}: uses FAST but no cell calls test_mode()"
    assert plumbing_problems(nb) == [], f"{path.name}: {plumbing_problems(nb)}"


def test_test_mode_cells_are_found():
    """The check above is not vacuous: the chapters of this book have their test-mode cells."""
    with_cell = [p.name for p in NOTEBOOKS
                 if plumbing_cells(json.loads(p.read_text(encoding="utf-8")))]
    assert len(with_cell) >= 12, with_cell


def test_checker_detects_visible_test_mode_cells():
    def cell(source, tags=None):
        meta = {"tags": tags} if tags is not None else {}
        return {"cell_type": "code", "execution_count": None, "metadata": meta, "outputs": [],
                "source": source}

    nb = {"cells": [cell("FAST = studies.test_mode()\nDX = 0.05 if FAST else 0.01"),
                    cell(["import os\n", "os.environ.get('GRASPBOOK_TEST')"], ["hide-input"]),
                    cell("x = 0.05 if FAST else 0.01", ["hide-input"]),
                    {"cell_type": "markdown", "metadata": {}, "source": "GRASPBOOK_TEST=1"}]}
    assert plumbing_cells(nb) == [0, 1]
    assert len(plumbing_problems(nb)) == 2
    nb["cells"][0]["metadata"]["tags"] = ["remove-cell"]
    nb["cells"][1]["metadata"]["tags"].append("remove-cell")
    assert plumbing_problems(nb) == []
