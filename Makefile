# Quick start: `make book` (set up + build the HTML book), `make test` (set up + run all tests).
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: book test lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[book,test]"
	touch $(STAMP)

book: $(STAMP)
	rm -rf _build
	$(BIN)/python tools/vendor_mathjax.py
	$(BIN)/jupyter-book build . -W --keep-going

test: $(STAMP)
	$(BIN)/ruff check .
	GRASPBOOK_TEST=1 $(BIN)/python -m pytest --nbmake --nbmake-timeout=900 tests book

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_sweep.py

clean:
	rm -rf _build .pytest_cache
