# hierstl — every target depends on the virtual environment, so a fresh clone needs nothing else.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# Agg for the tests and `make figures` (no display); the kernels that execute notebooks (nbval,
# the book) use the inline backend so that figures are captured as outputs: book/_ext sets it
# for the book build whatever the caller's environment (nbval executes nothing: it compares the
# book build's executed copies).
export MPLBACKEND := Agg
KERNEL_MPLBACKEND := module://matplotlib_inline.backend_inline
book: export MPLBACKEND := $(KERNEL_MPLBACKEND)
export PYTHONHASHSEED := 0

.PHONY: all venv test lint typecheck pytest nbval book browser-test chromium figures bench clean

all: figures

$(STAMP): environment/requirements.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r environment/requirements.txt
	$(PY) -m pip install -q --no-deps --no-build-isolation -e .
	$(PY) -m ipykernel install --sys-prefix --name python3 >/dev/null
	touch $(STAMP)

venv: $(STAMP)

## test: ruff, the unit/property tests, the offline HTML build (executes every notebook once),
## nbval's check of that execution's tagged outputs, and the browser test
test: lint pytest book nbval browser-test

## lint: ruff on the code, tests, benchmarks and notebooks, then mypy on hierstl/ (typecheck)
lint: $(STAMP) typecheck
	$(VENV)/bin/ruff check hierstl tests benchmarks book

## typecheck: mypy on hierstl/ (configuration and strictness: pyproject.toml [tool.mypy], README)
typecheck: $(STAMP)
	$(VENV)/bin/mypy

pytest: $(STAMP)
	$(VENV)/bin/pytest tests -m "not browser"

## nbval: nbval's comparison of the tagged outputs (cells tagged nbval-check-output) of the
## notebooks that `book` has just executed, against the stored notebooks. Each notebook runs once
## per `make test`: in the book build (execute_notebooks: force), never a second time here.
nbval: book
	$(VENV)/bin/pytest -p no:cacheprovider -m browser tests/book/test_stored_outputs.py

## book: HTML with warnings as errors, fully offline (MathJax from a local copy)
book: $(STAMP)
	@if [ -f book/_toc.yml ]; then $(VENV)/bin/jupyter-book build book --all --warningiserror --keep-going; \
	else echo "book: no book/_toc.yml yet"; fi

chromium:
	@command -v chromium >/dev/null 2>&1 || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null)

browser-test: $(STAMP) chromium
	@if [ -f book/_toc.yml ]; then $(VENV)/bin/pytest tests -m browser \
	  --ignore=tests/book/test_stored_outputs.py; \
	else echo "browser-test: no book yet"; fi

## figures: every figure of the book under figures/ and rerun recordings under logs/
figures: $(STAMP)
	$(PY) -m hierstl figures --figures figures --logs logs

## bench: timings against peers measured in the same run; writes benchmarks/results.json
bench: $(STAMP)
	$(PY) benchmarks/run.py

clean:
	rm -rf book/_build figures logs .pytest_cache .ruff_cache
