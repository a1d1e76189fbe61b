# Table of contents (https://jupyterbook.org/en/stable/structure/toc.html).
# Paths are relative to the repository root, without suffix. After editing, run
# `jupyter-book clean .` (or `make book`, which removes _build) so every sidebar is refreshed.
format: jb-book
root: book/intro
chapters:
  - file: book/api
  - file: book/bibliography
