# Two entry points: `make demo` and `make test`. Each creates .venv when missing.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-$(shell cat pyproject.toml constraints.txt | cksum | cut -d' ' -f1)
DEMO   ?= demo-campaign

.PHONY: demo test install bench clean

$(STAMP): pyproject.toml constraints.txt
	@echo "make: [1/3] creating the virtualenv $(VENV) (first run, or pyproject.toml/constraints.txt changed)"
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@echo "make: [2/3] upgrading pip"
	@$(PY) -m pip install -q --upgrade pip
	@echo "make: [3/3] installing flightid and its pinned dependencies (a few minutes; pip lists each package)"
	@$(PY) -m pip install --progress-bar off -c constraints.txt -e '.[test]'
	@rm -f $(VENV)/.installed-*
	@touch $@
	@echo "make: dependencies installed"

install: $(STAMP)

# Lint and types first: they fail in seconds, the suite takes minutes. The suite runs on
# TEST_WORKERS pytest-xdist workers (tests/conftest.py: tests that share a live service, the
# browser or a module's fixture run on one worker in file order; the campaign caches are built
# in the background). One BLAS thread per process (tests/conftest.py says why).
# TEST_WORKERS=0 runs it in one process.
TEST_WORKERS ?= 2
# schemathesis makes one test per API operation only without xdist (under a worker its
# parametrized test collapses into one item that checks none): these run in one process after.
SERIAL_TESTS := tests/api/test_schemathesis.py
test: $(STAMP)
	$(VENV)/bin/ruff check backend/flightid bench tests examples
	$(VENV)/bin/mypy
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 $(PY) -m pytest -q -n $(TEST_WORKERS) --ignore=$(SERIAL_TESTS)
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 $(PY) -m pytest -q -p no:xdist $(SERIAL_TESTS)

demo: $(STAMP)
	@echo "make: starting the demo (generation, storage and the pipeline job print their progress)"
	$(PY) -m flightid demo --dir $(DEMO)

# Every bench script prints its figures and writes bench/out/<script>.md; report.py assembles
# docs/validation.md from them (a script that fails keeps its previous section; make fails).
bench: $(STAMP)
	@failed=""; for f in bench/bench_*.py; do echo "== $$f"; $(PY) $$f || failed="$$failed $$f"; done; \
	$(PY) bench/report.py; \
	if [ -n "$$failed" ]; then echo "bench: failed:$$failed" >&2; exit 1; fi

clean:
	rm -rf $(VENV) $(DEMO) .pytest_cache tests/artifacts
