# Table of contents: list only chapters whose files exist (missing ones are Sphinx warnings,
# and the build treats warnings as errors).
# Chapters are numbered, so figures are "Fig. <chapter>.<n>" and never look like the paper's
# Figs. 1–4 (whose recomputations say "(The paper's Fig. n, recomputed.)" in their captions). Text refers to chapters by {doc} link, not
# by number. The API reference has one page per module (book/api/).
format: jb-book
root: intro
options:
  numbered: true
chapters:
  - file: overview
  - file: findings
  - file: your_system
  - file: stl
  - file: relation
  - file: example41
  - file: section5
  - file: ttlt_pictures
  - file: computation
  - file: beyond
  - file: every_formula
  - file: stlpy_benchmarks
  - file: reproducibility
  - file: api_reference
    sections:
      - file: api/hierstl
      - file: api/stl
      - file: api/sets
      - file: api/systems
      - file: api/simulation
      - file: api/interface
      - file: api/relation
      - file: api/design
      - file: api/ttlt
      - file: api/hierarchy
      - file: api/milp
      - file: api/examples
      - file: api/examples_double_integrator
      - file: api/complexity
      - file: api/plotting
      - file: api/treeplot
      - file: api/animation
      - file: api/recording
      - file: api/report
      - file: api/interop
      - file: api/campaign
      - file: api/cli
