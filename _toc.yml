# Table of contents (https://jupyterbook.org/en/stable/structure/toc.html).
# Paths are relative to the repository root, without suffix. After editing, run
# `jupyter-book clean .` (or `make book`, which removes _build) so every sidebar is refreshed.
format: jb-book
root: book/intro
parts:
  - caption: Overview
    chapters:
      - file: book/scorecard
  - caption: The mechanics
    chapters:
      - file: book/notation
      - file: book/01_kinematics
      - file: book/02_tip_contact
      - file: book/03_link2_contact
      - file: book/04_link1_contact
      - file: book/05_simulation
  - caption: The design studies
    chapters:
      - file: book/06_length_parameterisation
      - file: book/07_width_parameterisation
      - file: book/08_forces
      - file: book/09_optimum_configurations
      - file: book/10_experiment
      - file: book/11_intuitive_configurations
      - file: book/12_open_questions
      - file: book/13_design
      - file: book/14_beyond_circles
      - file: book/15_second_opinion
  - caption: Reference
    chapters:
      - file: book/api
      - file: book/bibliography
