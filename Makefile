# Everything runs inside .venv, created on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install run test lint typecheck bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

## Learn blocksworld's actions by acting (symbolic backends), print the domain and its F1.
run: $(STAMP)
	$(BIN)/psalmv run --env pddl --domain benchmarks/pddl/blocksworld/domain.pddl \
		--problem benchmarks/pddl/blocksworld/p01.pddl --seed 0 --out out/blocksworld

## The whole suite: lint, types, tests.
test: $(STAMP) lint typecheck
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check app workers tests bench
	$(BIN)/ruff format --check app workers tests bench

typecheck: $(STAMP)
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/python bench/foundation.py

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
