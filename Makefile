# Everything runs inside .venv, created on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
PORT ?= 8000

.PHONY: install run induce test lint typecheck bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

## The service (API + embedded workers, SQLite, filesystem broker) with a demo job:
## the paper's robot BlocksWorld, task 1.
run: $(STAMP)
	$(BIN)/psalmv serve --port $(PORT) --demo blocksworld

## The same induction in-process: learn blocksworld, print the domain and its F1.
induce: $(STAMP)
	$(BIN)/psalmv run --env pddl --domain benchmarks/pddl/blocksworld/domain.pddl \
		--problem benchmarks/pddl/blocksworld/p01.pddl --seed 0 --out out/blocksworld

## The whole suite: lint, types, tests.
test: $(STAMP) lint typecheck
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check app workers migrations tests bench
	$(BIN)/ruff format --check app workers migrations tests bench

typecheck: $(STAMP)
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/python bench/foundation.py

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
