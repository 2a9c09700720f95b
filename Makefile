# Two entry points for a fresh machine: `make run` and `make test`. Both are idempotent:
# the virtual environment is created once and reinstalled only when pyproject.toml changes.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
OUT ?= runs/default

.PHONY: run test test-slow lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/softreach run --out $(OUT)

# The suite without its slow tier (pyproject's `slow` marker): within 5 minutes from a fresh
# clone. It runs in two processes (pytest-xdist, a test file to each in turn: a file's fixtures
# are built once), one per core of the CI machine. Cold, numba compiling the kernels takes a
# large part of it: tests/warm_numba.py first compiles the kernels many tests share into
# numba's cache, once, in two processes side by side (else both workers compile them at once);
# with the cache filled it takes seconds, and the tests pass without it. `make test-slow` runs
# the slow tier and the FEM tests on the portable solver; CI runs both.
test: $(STAMP)
	$(BIN)/ruff check rodsim femcheck pipelines reports tests benchmarks examples conftest.py
	$(BIN)/lint-imports --no-cache
	$(BIN)/python -m tests.warm_numba
	$(BIN)/python -m pytest -q -m "not slow" -n 2 --dist loadfile

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow
	SOFTREACH_FEM_SOLVER=superlu $(BIN)/python -m pytest -q tests/femcheck

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	$(BIN)/python benchmarks/speed.py

clean:
	rm -rf $(VENV) runs
