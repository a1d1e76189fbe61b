# Quick start: `make book` (set up + build the HTML book), `make test` (set up + run all tests),
# `make lab` (set up + JupyterLab on book/, for the live sliders).
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

# JupyterLab refuses to run as root without --allow-root (root is usual in containers and CI).
LAB_ARGS ?= $(if $(filter 0,$(shell id -u)),--allow-root)

.PHONY: book test lab lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[book,test]"
	touch $(STAMP)

book: $(STAMP)
	rm -rf _build
	$(BIN)/python tools/vendor_mathjax.py
	$(BIN)/jupyter-book build . -W --keep-going

# Every chapter runs once, in tests/test_book_build.py's build (a raising cell fails it); a
# separate `pytest --nbmake book` pass ran each of them a second time (4 min). For one
# chapter on its own: GRASPBOOK_TEST=1 .venv/bin/python -m pytest --nbmake book/<chapter>.
test: $(STAMP)
	$(BIN)/ruff check .
	GRASPBOOK_TEST=1 $(BIN)/python -m pytest tests

lab: $(STAMP)
	$(BIN)/jupyter lab --ServerApp.root_dir=book $(LAB_ARGS)

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_sweep.py

clean:
	rm -rf _build .pytest_cache
