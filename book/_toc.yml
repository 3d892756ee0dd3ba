# Table of contents: list only chapters whose files exist (missing ones are Sphinx warnings,
# and the build treats warnings as errors). The lead adds chapters as they land.
format: jb-book
root: intro
chapters:
  - file: 01_overview
  - file: 02_stl
  - file: 03_relation
  - file: 04_example41
  - file: 05_section5
  - file: 06_computation
  - file: 07_beyond
  - file: 08_api
  - file: 09_every_formula
  - file: 10_benchmarks
