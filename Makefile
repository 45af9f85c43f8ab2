# Quick start:  make reproduce   (the paper's experiment, figures and report)
#               make test        (the test suite)
# Each target creates .venv and installs sgim into it first.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
OUT    ?= results/paper
# test processes (pytest-xdist): one per core, at most 4; WORKERS=0 runs the suite in this process alone
WORKERS ?= auto

.PHONY: test reproduce lint bench clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $@

test: $(BIN)/.installed
	$(BIN)/python -m pytest -q -n $(WORKERS) --maxprocesses 4 --dist worksteal

reproduce: $(BIN)/.installed
	$(BIN)/sgim reproduce --out $(OUT)

lint: $(BIN)/.installed
	$(BIN)/ruff check src tests bench

bench: $(BIN)/.installed
	$(BIN)/python bench/movement_cost.py

clean:
	rm -rf $(VENV) results .pytest_cache .ruff_cache .hypothesis
