# Two commands on a fresh machine: `make demo` and `make test`.
# The virtual environment is (re)built when missing or when pyproject.toml changes.
PYTHON ?= python3
# One BLAS thread per process: the batch runs one process per core, and threaded BLAS on small
# matrices only adds contention (measured 10-40x slower collocation solves on a busy machine).
export OPENBLAS_NUM_THREADS ?= 1
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench clean campaigns accept portability docs

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/rosefly batch scenarios/ --replay --logs logs/demo

# pytest-xdist: one test process per core, at most TEST_JOBS (the tests that fly batches and
# campaigns start their own worker processes, so more than a few only contend), a test file to a
# process (--dist loadfile: a module's fixtures, flights among them, are made once, not per process).
TEST_JOBS ?= 4
test: $(STAMP)
	CI=$${CI:-1} $(BIN)/python -m pytest -q -n auto --maxprocesses $(TEST_JOBS) --dist loadfile

bench: $(STAMP)
	$(BIN)/python -m benchmarks

# Every shipped scenario planned under each OpenBLAS kernel this CPU can run and 1 and 2 BLAS threads
# (benchmarks/portability.py; it sets OPENBLAS_CORETYPE in its own subprocesses only): minutes, not
# part of `make test` or CI. Run it by hand after a planner change.
portability: $(STAMP)
	$(BIN)/python -m benchmarks.portability

# The acceptance sweeps (pytest -m accept; tests/test_global_acceptance.py: 50 seeded fields, ~45 min of
# CPU, one process per core): not part of `make test`.
accept: $(STAMP)
	CI=$${CI:-1} $(BIN)/python -m pytest -q -s -m accept

# The shipped campaigns (campaigns/*.toml, 200 runs each), compared with their entries in the baseline;
# `make campaigns UPDATE=1` records them instead (rosefly campaign --update-baseline).
CAMPAIGN_BASELINE ?= scenarios/baseline.json
campaigns: $(STAMP)
	for f in campaigns/*.toml; do \
	  $(BIN)/rosefly campaign $$f --logs logs/campaigns/$$(basename $$f .toml) --baseline $(CAMPAIGN_BASELINE) \
	    $(if $(UPDATE),--update-baseline,) || exit $$?; done

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache site

# The documentation site (mkdocs.yml, docs/): the `docs` extra installed into the venv, then built strictly
# (a warning, a broken link or an unresolved reference fails) into site/ (not committed).
# docs/hooks/generate.py generates the scenario file page and the API reference from the code.
DOCS_STAMP := $(VENV)/.installed-docs
$(DOCS_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[test,docs]"
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --clean

# Mutation testing of the core modules (long; not part of `make test`; tests/mutation/README.md).
# mutmut names modules by file path, so it runs in $(MUTATE_DIR), a fresh copy of the checkout laid
# out as installed (rosefly/guidance, rosefly/aircraft, rosefly/sim), and keeps its results there:
# each `make mutate` starts afresh, so the score is that of the current tests.
# MUTANTS="rosefly.guidance.exposure.* rosefly.sim.flight.*" runs a subset (others stay "not
# checked"); MUTATE_JOBS is the number of worker processes; the surviving mutants and their diffs
# are written to $(MUTATE_SURVIVORS)/survivors-<module>.txt.
MUTATE_STAMP := $(VENV)/.installed-mutate
MUTATE_DIR := build/mutate
MUTATE_JOBS ?= 2
MUTANTS ?=
MUTATE_SURVIVORS ?= $(MUTATE_DIR)/survivors

.PHONY: mutate

$(MUTATE_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[test,mutate]"
	touch $(MUTATE_STAMP)

mutate: $(MUTATE_STAMP)
	rm -rf $(MUTATE_DIR)
	mkdir -p $(MUTATE_DIR)/rosefly
	cp -R guidance aircraft sim $(MUTATE_DIR)/rosefly/
	cp -R tests scenarios campaigns benchmarks pyproject.toml $(MUTATE_DIR)/
	cd $(MUTATE_DIR) && CI=$${CI:-1} $(abspath $(BIN))/mutmut run --max-children $(MUTATE_JOBS) $(MUTANTS)
	cd $(MUTATE_DIR) && $(abspath $(BIN))/python tests/mutation/report.py --survivors $(abspath $(MUTATE_SURVIVORS))
