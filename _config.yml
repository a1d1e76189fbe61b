# Jupyter Book 1.x configuration (https://jupyterbook.org/en/stable/customize/config.html).
# Build: `make book` (clean build, vendors MathJax, fails on any warning or cell error).
title: "Compliant grasping, reproduced"
author: grasp-book contributors
copyright: "2026"
logo: ""

# Sources that are not book pages. `_vendor` holds the generated MathJax copy; `build`,
# `dist` and `*.egg-info` are what `pip install .` / `pip wheel .` leave behind (build/lib/
# holds a copy of grasplib with data/README.md in it).
exclude_patterns:
  - .venv
  - _build
  - _stage
  - _vendor
  - build
  - dist
  - "*.egg-info"
  - .pytest_cache
  - .ruff_cache
  - data
  - benchmarks
  - tests
  - tools
  - README.md
  - node_modules
  - "**.ipynb_checkpoints"
# Only the files _toc.yml names are pages, whatever else lies in the checkout.
only_build_toc_files: true

execute:
  # Always re-run: the jupyter-cache key ignores changes inside grasplib, so cached outputs
  # would go stale silently.
  execute_notebooks: force
  timeout: 600  # seconds, per cell
  allow_errors: false
  stderr_output: show

parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - dollarmath
    - substitution

bibtex_bibfiles:
  - references.bib

html:
  favicon: _static/favicon.png  # drawn by tools/make_favicon.py
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true
  extra_footer: ""
  analytics:
    google_analytics_id: ""
  comments:
    hypothesis: false
    utterances: false

# No launch buttons: the built book must not point readers (or the page) at remote services.
launch_buttons:
  notebook_interface: jupyterlab
  binderhub_url: ""
  jupyterhub_url: ""
  thebe: false
  colab_url: ""
  deepnote_url: ""

repository:
  url: https://github.com/grasp-book/grasp-book  # placeholder
  path_to_book: ""
  branch: main

sphinx:
  # tools/graspbook_static.py: no Thebe, no ipywidgets state or CDN widget manager in the
  # static pages (there is no kernel behind them). tools/graspbook_bibstyle.py: the
  # bibliography's labels in the same author-year style as the citations in the text.
  local_extensions:
    graspbook_static: tools
    graspbook_bibstyle: tools
  extra_extensions:
    - sphinx.ext.autodoc
    - sphinx.ext.napoleon
  config:
    # pydata-sphinx-theme logs "Got invalid theme mode" on every page unless a mode is set
    # (a template variable in 0.15, hence html_context); "auto" follows the reader's
    # light/dark preference, which is what the theme falls back to anyway.
    html_context:
      default_mode: auto
    # A raising notebook cell fails the build (together with `-W --keep-going`).
    nb_execution_raise_on_error: true
    # MathJax 3 from a local copy (tools/vendor_mathjax.py) instead of the CDN. The path is
    # relative to _static/ in the output; `_vendor/_static/mathjax` is copied there verbatim.
    mathjax_path: mathjax/tex-mml-chtml.js
    html_extra_path:
      - _vendor
      - _extra  # favicon.ico at the root (tools/make_favicon.py)
    # Citations read "Dollar and Howe [2005]" / "[Dollar and Howe, 2005]", and the
    # bibliography is labelled "[Dollar and Howe, 2005]" too (style from
    # tools/graspbook_bibstyle.py). Jupyter Book ignores a top-level bibtex_reference_style,
    # so both are set here.
    bibtex_reference_style: author_year
    bibtex_default_style: graspbook
    # API page: numpy-style docstrings only.
    napoleon_google_docstring: false
    napoleon_numpy_docstring: true
    autodoc_member_order: bysource
    autodoc_typehints: description
