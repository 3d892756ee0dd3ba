# Jupyter Book 1.x configuration for hierstl (built by `make book`, fully offline).
title: "hierstl: hierarchical control under STL, reproduced"
author: "the hierstl team"
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns: [_build, Thumbs.db, .DS_Store, "**.ipynb_checkpoints"]

# Every notebook is executed once per build (`force`), so the HTML always shows what the current
# library computes, and a notebook that raises fails `make book`. `make nbval` then compares the
# outputs of cells tagged `nbval-check-output` in these executed copies (written by myst-nb to
# _build/jupyter_execute/) with the stored notebooks, by nbval's own comparison
# (tests/book/test_stored_outputs.py): each notebook runs once per `make test`. The executing
# kernels get matplotlib's inline backend from book/_ext/hierstl_assets.py, so every figure is
# captured.
execute:
  execute_notebooks: force
  timeout: 300
  allow_errors: false
  stderr_output: show

parse:
  myst_enable_extensions:
    - colon_fence
    - dollarmath
    - amsmath
    - substitution
  myst_dmath_double_inline: true

html:
  favicon: _static/favicon.svg
  use_edit_page_button: false
  use_repository_button: false
  use_issues_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true
  baseurl: ""
  analytics:
    plausible_analytics_domain: ""
    google_analytics_id: ""
  comments:
    hypothesis: false
    utterances: false

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  thebe: false
  colab_url: ""
  deepnote_url: ""

repository:
  url: ""
  path_to_book: book
  branch: main

latex:
  latex_documents:
    targetname: hierstl.tex

sphinx:
  recursive_update: true
  # book/_ext/hierstl_assets.py: MathJax on every page (math in chapter titles shows in the nav)
  local_extensions:
    hierstl_assets: _ext
    hierstl_api: _ext
  config:
    # Jupyter Book's default extension list without sphinx_thebe (it writes a script URL on
    # unpkg.com into every page; sphinx_comments stays: with comments off it adds nothing), plus autodoc/napoleon/autosummary for the API pages
    # and sphinx-mathjax-offline, which serves MathJax 3 from _static/mathjax (a local copy).
    extensions:
      - sphinx_togglebutton
      - sphinx_copybutton
      - myst_nb
      - jupyter_book
      - sphinx_comments
      - sphinx_external_toc
      - sphinx.ext.intersphinx
      - sphinx_design
      - sphinx_book_theme
      - sphinx.ext.autodoc
      - sphinx.ext.napoleon
      - sphinx.ext.autosummary
      - sphinx-mathjax-offline
      - sphinxcontrib.bibtex
      - hierstl_assets
      - hierstl_api
    bibtex_bibfiles: [references.bib]
    bibtex_default_style: plain
    bibtex_reference_style: author_year
    mathjax_path: mathjax/tex-chtml.js
    mathjax3_config:
      loader:
        load: []
      options:
        # the accessibility explorer would fetch the speech-rule engine from a CDN
        enableMenu: false
    # the numpydoc sections carry the types; "description" would add a second Parameters list
    autodoc_typehints: none
    autodoc_member_order: bysource
    autodoc_default_options:
      members: true
      undoc-members: false
      show-inheritance: true
    autosummary_generate: false
    napoleon_numpy_docstring: true
    napoleon_google_docstring: false
    napoleon_use_rtype: false
    # parameters documented together ("out, err : text streams") keep one description instead of
    # one copy per name
    napoleon_use_param: false
    napoleon_use_ivar: true
    html_theme_options:
      use_download_button: true
      use_fullscreen_button: true
      search_bar_text: "Search the book"
      navigation_with_keys: false
    html_static_path: [_static]
    # tables that do not split words, outputs that scroll sideways (book/_static/hierstl.css)
    html_css_files: [hierstl.css]
    # markdown a notebook prints (the headline box of the first page) is parsed as MyST, so its
    # {doc} links and $math$ work
    nb_render_markdown_format: myst
    html_show_sourcelink: false
    suppress_warnings: ["mystnb.unknown_mime_type"]
