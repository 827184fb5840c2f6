# Two entry points (see README): `make paper` runs the paper scenario,
# `make test` runs lint and the test suite. Both create .venv on first use.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out/paper

.PHONY: setup paper test lint format benchmark clean

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

paper: setup
	$(BIN)/msea-drake paper --out $(OUT)

test: setup lint
	$(BIN)/pytest -q -ra

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: setup
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

benchmark: setup
	$(BIN)/python benchmarks/core_tick.py
	$(BIN)/python benchmarks/paper_speed.py

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache
