# The README's commands. Each target sets up what it needs.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# when numba's cache was last made consistent with the package's sources (see clean-cache)
CACHE  := $(VENV)/.numba-cache-fresh

.PHONY: demo demo-long test bench docs lint clean clean-cache compile

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# the docs' own tools, on top of the package's install
DOCS_STAMP := $(VENV)/.installed-docs
$(DOCS_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[docs]'
	touch $(DOCS_STAMP)

# after an install or an edit: numba's cache made consistent, then every run path compiled once
# (tethercontrol compile: two processes on two cores), before the tests' workers or the demo's
# processes would each compile their own
$(CACHE): $(STAMP) $(shell find tethercontrol -name '*.py')
	$(MAKE) clean-cache
	$(BIN)/tethercontrol compile
	touch $(CACHE)

# the figures and notes go to docs/validation/, the docs' Validation pages
demo: $(STAMP) $(CACHE)
	$(BIN)/python -m analyses.run_all --out docs/validation

# with the studies that take minutes (the tension laws through winches, tethers with mass)
demo-long: $(STAMP) $(CACHE)
	$(BIN)/python -m analyses.run_all --out docs/validation --long

# the tests on every core (pytest-xdist); `.venv/bin/python -m pytest` runs them in one process
test: $(STAMP) $(CACHE)
	$(BIN)/python -m pytest -n auto --dist loadgroup

bench: $(STAMP) $(CACHE)
	$(BIN)/python benchmarks/bench_simulate.py
	$(BIN)/python benchmarks/bench_closed_loop.py
	$(BIN)/python benchmarks/bench_estimator.py
	$(BIN)/python benchmarks/bench_filter_flow.py
	$(BIN)/python benchmarks/bench_beads.py
	$(BIN)/python benchmarks/bench_mpc.py
	$(BIN)/python benchmarks/bench_compile.py

# the HTML documentation in docs/_build/html, warnings as errors; its figures are those that
# make demo and make bench last wrote (docs/validation/, benchmarks/results.json)
docs: $(DOCS_STAMP)
	$(BIN)/python -m sphinx -W --keep-going -b html -q docs docs/_build/html

compile: $(CACHE)

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) out build *.egg-info docs/_build docs/api
	$(MAKE) clean-cache

# numba's cache keys a compiled function on its own file only: after editing a core module,
# the functions of other modules that inline it (the benchmarks' compiled wrappers too) must be
# compiled again. demo, test and bench do this by themselves when a module changed since they
# last did ($(CACHE))
clean-cache:
	find tethercontrol benchmarks -name '*.nbi' -delete -o -name '*.nbc' -delete
