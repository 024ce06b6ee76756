# dmpbench — make help lists the targets.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= results/paper

.PHONY: help install constraints test test-min typecheck lint reproduce bench bench-gate bench-baseline bench-figure bench-commands clean

help: ## list the targets
	@grep -E '^[a-zA-Z_-]+:.*## ' $(MAKEFILE_LIST) | awk 'BEGIN {FS = ":.*## "}; {printf "  %-16s %s\n", $$1, $$2}'

# Pinned by .ci/constraints.txt: one tested environment (CI's, and the instruction baseline's).
CONSTRAINTS := .ci/constraints.txt

$(STAMP): pyproject.toml $(CONSTRAINTS)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c $(CONSTRAINTS) -e '.[dev,lasa,dask,peers]'
	$(BIN)/dmpbench compile  # the variants' machine code into numba's on-disk cache, once
	touch $(STAMP)

install: $(STAMP) ## create .venv, install dmpbench (editable; dev, lasa, dask, peers extras), compile

constraints: ## re-pin .ci/constraints.txt from a fresh venv of the newest allowed versions
	rm -rf build/constraints-venv
	$(PYTHON) -m venv build/constraints-venv
	build/constraints-venv/bin/pip install --quiet --upgrade pip
	build/constraints-venv/bin/pip install --quiet '.[dev,lasa,dask,peers]'
	{ sed -n '/^#/p' $(CONSTRAINTS); build/constraints-venv/bin/pip freeze | grep -v '^dmpbench'; } > $(CONSTRAINTS).new
	mv $(CONSTRAINTS).new $(CONSTRAINTS)

lint: $(STAMP) ## ruff check and format check
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# The suite on every core (pytest-xdist; tests/conftest.py keeps the tests sharing an expensive
# fixture on one worker).  The benchmarks (tests/benchmarks) are not collected here.
PYTEST_XDIST := -n auto --dist loadgroup

test: $(STAMP) lint typecheck ## ruff, mypy and the test suite (on every core)
	$(BIN)/python -m pytest -q $(PYTEST_XDIST)

typecheck: $(STAMP) ## mypy over the dmpbench package (a symlink tree of it in build/typecheck)
	$(BIN)/python .ci/typecheck.py

# The oldest versions pyproject.toml declares, exactly: every `name>=X` installed as `name==X`
# (.ci/lower_bounds.py writes the constraints); what they pull in resolves as usual.
MIN_VENV  := .venv-min
MIN_BIN   := $(MIN_VENV)/bin
MIN_STAMP := $(MIN_VENV)/.installed

$(MIN_STAMP): pyproject.toml .ci/lower_bounds.py
	rm -rf $(MIN_VENV)
	$(PYTHON) -m venv $(MIN_VENV)
	$(PYTHON) .ci/lower_bounds.py --extras dev,lasa,dask > $(MIN_VENV)/constraints.txt
	$(MIN_BIN)/pip install --quiet -c $(MIN_VENV)/constraints.txt -e '.[dev,lasa,dask]'
	$(MIN_BIN)/pip check
	touch $(MIN_STAMP)

test-min: $(MIN_STAMP) ## the test suite on the declared lower bounds of every dependency (.venv-min)
	$(MIN_BIN)/python -m pytest -q $(PYTEST_XDIST) $(MIN_PYTEST_ARGS)

reproduce: $(STAMP) ## run the paper suite and write its report to $(OUT)
	$(BIN)/dmpbench reproduce --out $(OUT)

# The whole-command benchmarks (tests/benchmarks/test_bench_commands.py, marker `commands`: minutes
# each) run only in `make bench-commands`; every other bench target deselects them.
NOT_COMMANDS := -m "not commands"

bench: $(STAMP) ## wall-clock times of tests/benchmarks (pytest-benchmark; reported, not gated) into .benchmarks/latest.json
	mkdir -p .benchmarks
	$(BIN)/python -m pytest tests/benchmarks -q --benchmark-only $(NOT_COMMANDS) --benchmark-json=.benchmarks/latest.json

# The instruction gate (dmpbench bench, docs/benchmarks.md): instructions per call of every
# benchmark under valgrind's callgrind, against tests/benchmarks/instructions.json; fails at
# +5 %, lists every change of 1 % or more ([tool.dmpbench.bench] in pyproject.toml).
# BENCH_FLAGS=--no-warm skips the native pass when numba's cache already holds the haswell
# code (.ci/run: `make install` compiled it).
bench-gate: $(STAMP) ## instruction counts of tests/benchmarks vs the committed baseline (fails at +5 %)
	mkdir -p .benchmarks
	$(BIN)/dmpbench bench gate --out .benchmarks/instructions.json $(BENCH_FLAGS)

bench-baseline: $(STAMP) ## re-count tests/benchmarks/instructions.json (commit the code first)
	$(BIN)/dmpbench bench baseline

# The scaling figure: the DMP++ cycle over kernels (10-300) and DoF (1, 3, 7), the peer libraries'
# own steps at 30 kernels as reference lines (reports/figures/scaling.py).
SCALING_JSON   := .benchmarks/scaling.json
SCALING_FIGURE := docs/figures/bench_scaling.png

bench-figure: $(STAMP) ## scaling + peer benchmarks into .benchmarks/scaling.json, drawn to docs/figures/bench_scaling.png
	mkdir -p .benchmarks
	$(BIN)/python -m pytest tests/benchmarks/test_bench_scaling.py tests/benchmarks/test_bench_peers.py -q --benchmark-only --benchmark-json=$(SCALING_JSON)
	$(BIN)/python -m dmpbench.reports.figures.scaling $(SCALING_JSON) --out $(SCALING_FIGURE)

bench-commands: $(STAMP) ## time whole commands once each (reproduce, the LASA sweep; minutes) into .benchmarks/commands.json
	mkdir -p .benchmarks
	$(BIN)/python -m pytest tests/benchmarks/test_bench_commands.py -q --benchmark-only -m commands --benchmark-json=.benchmarks/commands.json

clean: ## remove the virtual environment and caches
	rm -rf $(VENV) $(MIN_VENV) .pytest_cache .ruff_cache .benchmarks build *.egg-info
