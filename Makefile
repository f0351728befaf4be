# `make demo` and `make test` each create the virtual environment when missing.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python

.PHONY: demo test test-fast bench docs clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[dev]"
	touch $@

demo: $(VENV)/.installed
	$(VENV)/bin/falling-risk demo --out out

test: $(VENV)/.installed
	$(PY) -m pytest -q

# Everything but DART episodes, campaigns, training and the wheel (pytest -m "not slow").
test-fast: $(VENV)/.installed
	$(PY) -m pytest -q -m "not slow"

bench: $(VENV)/.installed
	$(PY) benchmarks/risk.py

docs: $(VENV)/.installed
	$(PY) -m pip install --quiet -e ".[docs]"
	$(PY) -m sphinx -b html -W docs docs/_build/html

clean:
	rm -rf $(VENV) out docs/_build
