# Quick start: `make book` (set up + build the HTML book), `make test` (set up + run all tests),
# `make lab` (set up + JupyterLab on book/, for the live sliders).
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
# Workers for executing chapters and for the tests (this project's machines have 2 cores).
JOBS ?= 2

# JupyterLab refuses to run as root without --allow-root (root is usual in containers and CI).
LAB_ARGS ?= $(if $(filter 0,$(shell id -u)),--allow-root)

# Every chapter is executed once, by nbmake (each notebook one test item, on $(JOBS) cores),
# into a scratch copy of the book in _stage/ (tools/stage_book.py: only what _toc.yml names;
# not under _build/, which nbmake never collects); the HTML
# is then built from the executed copies with Jupyter Book's execution off, `-W` strict.
# book/ stays output-free.
NBMAKE := $(BIN)/python -m pytest --nbmake --overwrite -n $(JOBS) --dist worksteal --nbmake-timeout=1200 \
	-p no:cacheprovider -o addopts= -q
# numba compiles the engine once, before the workers start (they then load it from the cache):
# a range (a batch: the parallel stepping loop) and one grasp (the serial one)
WARM := $(BIN)/python -c "import grasplib as g; g.grasp_range(g.Finger(25, 45), 0.5); \
	g.simulate(g.Finger(25, 45), 0.5, 0.5)"

.PHONY: book test test-package test-package-setup print-package-tests lab lint bench clean

# uv installs the same versions as pip from the same registry, in seconds instead of 1.5-2
# minutes (measured on this project's machines: 23 s against 103 s for everything below);
# where uv cannot be had, pip does it. --compile-bytecode, as pip does: where the environment
# sets PYTHONDONTWRITEBYTECODE (these machines do), a venv without .pyc files compiles every
# module it imports from source in every process (imports 2.0 s -> 6.5 s).
INSTALL = $(BIN)/uv pip install --quiet --compile-bytecode --python $(BIN)/python
PIP_INSTALL = $(BIN)/python -m pip install --quiet

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(PIP_INSTALL) uv || true
	$(INSTALL) -e . || $(PIP_INSTALL) -e .
	# numba's first compile of the engine (about a minute on one core) runs while the book's
	# and the tests' tools install
	$(WARM) & warm=$$!; ($(INSTALL) -e ".[book,test,physics]" \
		|| $(PIP_INSTALL) -e ".[book,test,physics]") && wait $$warm
	touch $(STAMP)

book: $(STAMP)
	rm -rf _build
	$(BIN)/python tools/vendor_mathjax.py
	$(WARM)
	$(BIN)/python tools/stage_book.py _stage/book
	$(NBMAKE) _stage/book
	$(BIN)/jupyter-book build _stage/book --path-output . -W --keep-going

# The chapters in test mode (GRASPBOOK_TEST=1: smaller workloads), then the HTML built from
# them, then tests/ on $(JOBS) workers, with the page checks on that build (GRASPBOOK_HTML).
TEST_BOOK := _stage/test
# (-p no:nbmake for the tests: nbmake's plugin imports jsonschema in every pytest process,
# about 3.5 s each, and the tests do not use it)
test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python tools/vendor_mathjax.py
	$(WARM)
	$(BIN)/python tools/stage_book.py $(TEST_BOOK)/src
	GRASPBOOK_TEST=1 $(NBMAKE) $(TEST_BOOK)/src
	$(BIN)/jupyter-book build $(TEST_BOOK)/src --path-output $(TEST_BOOK) -W --keep-going \
		> $(TEST_BOOK)/build.log 2>&1 || (tail -40 $(TEST_BOOK)/build.log; exit 1)
	GRASPBOOK_TEST=1 GRASPBOOK_HTML=$(TEST_BOOK)/_build/html \
		$(BIN)/python -m pytest tests -n $(JOBS) --dist loadgroup -p no:nbmake

# The package's tests alone (no book, no browser), in a venv of another Python:
# `make test-package PY=python3.13` (.ci/run does this with the newest Python it finds).
PY ?= python3.13
PKG_VENV = .venv-py$(shell $(PY) -c "import sys; print(*sys.version_info[:2], sep=str())")
PACKAGE_TESTS := tests/test_api.py tests/test_closure.py tests/test_codes.py \
	tests/test_contact.py tests/test_geometry.py tests/test_engine.py tests/test_reference.py \
	tests/test_numba_cache.py tests/test_shapes.py tests/test_simulate.py tests/test_sweep.py \
	tests/test_hardening.py
# (test-package-setup alone: the venv, the install and numba's compile, which .ci/run starts
# beside `make test`, so that the two compiles share the two cores)
# (the installed-wheel test, which compiles the whole engine in memory, runs in `make test`)
test-package: test-package-setup
	$(PKG_VENV)/bin/python -m pytest $(PACKAGE_TESTS) -n $(JOBS) -q -k "not installed_wheel"

print-package-tests:
	@echo $(PACKAGE_TESTS)

test-package-setup:
	test -x $(PKG_VENV)/bin/python || $(PY) -m venv $(PKG_VENV)
	$(PKG_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(PKG_VENV)/bin/python -m pip install --quiet -e . "pytest>=8,<10" pytest-xdist \
		"setuptools>=77"
	$(PKG_VENV)/bin/python -c "import grasplib as g; g.grasp_range(g.Finger(25, 45), 0.5); \
		g.simulate(g.Finger(25, 45), 0.5, 0.5)"

lab: $(STAMP)
	$(BIN)/jupyter lab --ServerApp.root_dir=book $(LAB_ARGS)

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_sweep.py

clean:
	rm -rf _build _stage .pytest_cache
