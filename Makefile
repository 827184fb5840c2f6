# Two entry points (see README): `make paper` runs the paper scenario,
# `make test` runs lint and the test suite. Both create .venv on first use.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out/paper

.PHONY: setup paper test test-latest lint format docs benchmark constraints clean

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml constraints.txt
	@echo "make: creating the virtual environment $(VENV) (first run only)"
	$(PYTHON) -m venv $(VENV)
	@echo "make: upgrading pip"
	$(BIN)/python -m pip install --quiet --upgrade pip
	@echo "make: installing msea_drake with drake, numpy, matplotlib, the test tools and the"
	@echo "make: robots extra (UR5, xArm7 models) from PyPI at the versions pinned in"
	@echo "make: constraints.txt (a minute or two on the first run; pip prints nothing meanwhile)"
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[test,robots]'
	@echo "make: $(VENV) is ready"
	touch $@

paper: setup
	@echo "make: running IC, SEA and MSEA on the paper scenario into $(OUT)"
	$(BIN)/msea-drake paper --out $(OUT)

# pytest-xdist: two workers (the CI machine's cores), one test file per worker
# at a time, so a file's module-level simulations are computed once.
PYTEST_WORKERS ?= 2

test: setup lint
	$(BIN)/pytest -q -ra -n $(PYTEST_WORKERS) --dist loadfile --durations=15

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: setup
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

# Rerun the paper scenario and rewrite the generated tables of README.md and docs/*.md.
docs: setup
	$(BIN)/python -m msea_drake.doc_tables --update-readme --update-docs

benchmark: setup
	$(BIN)/python benchmarks/core_tick.py
	$(BIN)/python benchmarks/paper_speed.py
	$(BIN)/python benchmarks/campaign_speed.py
	$(BIN)/python benchmarks/arm_speed.py

# The suite on another interpreter with the newest drake release, in its own
# environment: `make test-latest PYTHON_LATEST=python3.12`.
PYTHON_LATEST ?= python3.12
VENV_LATEST ?= .venv-latest

test-latest:
	@echo "make: creating $(VENV_LATEST) with $(PYTHON_LATEST) and the newest drake"
	$(PYTHON_LATEST) -m venv $(VENV_LATEST)
	$(VENV_LATEST)/bin/python -m pip install --quiet --upgrade pip
	$(VENV_LATEST)/bin/python -m pip install --quiet --upgrade drake -e '.[test,robots]'
	$(VENV_LATEST)/bin/python -c "import sys, importlib.metadata as m; print('make: python', sys.version.split()[0], 'drake', m.version('drake'))"
	$(VENV_LATEST)/bin/pytest -q -ra -n $(PYTEST_WORKERS) --dist loadfile

# Re-pin constraints.txt: a new environment from pyproject.toml's lower bounds
# alone (the newest releases that satisfy them), frozen. Run `make test` and
# `make docs` afterwards and read the diff of the docs' tables (README,
# "Reproducible setup").
VENV_PINS ?= .venv-pins

constraints:
	rm -rf $(VENV_PINS)
	$(PYTHON) -m venv $(VENV_PINS)
	$(VENV_PINS)/bin/python -m pip install --quiet --upgrade pip
	$(VENV_PINS)/bin/python -m pip install --quiet -e '.[test,robots]'
	sed -n '/^#/p' constraints.txt > constraints.txt.new
	$(VENV_PINS)/bin/python -m pip freeze --exclude-editable | grep -v -i '^msea' >> constraints.txt.new
	mv constraints.txt.new constraints.txt
	rm -rf $(VENV_PINS)
	@echo "make: constraints.txt re-pinned; now run make test and make docs"

clean:
	rm -rf $(VENV) $(VENV_LATEST) $(VENV_PINS) out .pytest_cache .ruff_cache
