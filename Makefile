# Two commands on a fresh machine: `make demo` and `make test`.
# The virtual environment is (re)built when missing or when pyproject.toml changes.
PYTHON ?= python3
# One BLAS thread per process: the batch runs one process per core, and threaded BLAS on small
# matrices only adds contention (measured 10-40x slower collocation solves on a busy machine).
export OPENBLAS_NUM_THREADS ?= 1
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/rosefly batch scenarios/ --replay --logs logs/demo

test: $(STAMP)
	CI=$${CI:-1} $(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python -m benchmarks

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache
