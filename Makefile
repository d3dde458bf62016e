# ctilc: two commands on a fresh machine — `make reproduce` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# Exact versions (with hashes) of every dependency, the test and docs extras and the build tools,
# for Python 3.11 on Linux x86_64; `make lock` recomputes it.
LOCK   := requirements/lock.txt

.PHONY: test test-browser reproduce docs docs-examples lock bench mutation clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# The locked versions first, then ctilc itself without resolving anything (built with the locked setuptools).
$(STAMP): $(BIN)/python pyproject.toml $(LOCK)
	$(BIN)/python -m pip install --quiet --require-hashes -r $(LOCK)
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

# One BLAS thread per test process (the matrices are small; threads only contend), one process per core.
# --dist loadscope keeps a module's tests on one worker, so its module-scoped simulated runs are built once.
TEST_ENV := OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
test: $(STAMP)
	$(TEST_ENV) $(BIN)/python -m pytest -q -n auto --dist loadscope

# The reference report in headless Chromium (Debian's `chromium`): no console errors, images decoded,
# MathML laid out, findings first, a non-blank full-page screenshot (SCREENSHOT, git-ignored by default).
SCREENSHOT ?= build/browser/screenshot.png
test-browser: $(STAMP)
	@if ! command -v chromium >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium; \
	  else \
	    echo "make test-browser: needs Debian's chromium: sudo apt-get install -y chromium"; exit 2; \
	  fi; \
	fi
	$(BIN)/python tests/browser/check_report.py reports/ra605_paper --screenshot $(SCREENSHOT)

# Exit 1 means "a verdict fails" (a finding the report states, e.g. a coupled arm that does not converge):
# the report is complete and make succeeds; exit 2 (bad input) or a crash fails.
reproduce: $(STAMP)
	$(BIN)/ctilc reproduce --out reports/ra605_paper; status=$$?; \
	if [ $$status -gt 1 ]; then exit $$status; fi

# The documentation site (docs/, Sphinx + MyST) into build/docs/html: a full rebuild (-E), every
# warning an error.  Its examples run in `make test` (docs/conftest.py); docs-examples adds the slow ones.
DOCS_OUT ?= build/docs/html
docs: $(STAMP)
	$(TEST_ENV) $(BIN)/python -m sphinx -b html -E -q -W --keep-going docs $(DOCS_OUT)
	@echo "docs: $(DOCS_OUT)/index.html"

docs-examples: $(STAMP)
	CTILC_DOCS_SLOW=1 $(TEST_ENV) $(BIN)/python -m pytest -q -p no:cacheprovider docs

# Recompute the lock file from pyproject.toml and requirements/build.in (needs the package index);
# versions already in it are kept unless a requirement changed (pip-compile --upgrade moves them all).
LOCK_VENV := build/lock-venv
lock:
	$(PYTHON) -m venv $(LOCK_VENV)
	$(LOCK_VENV)/bin/python -m pip install --quiet pip-tools==7.6.2
	CUSTOM_COMPILE_COMMAND="make lock" $(LOCK_VENV)/bin/pip-compile --quiet --extra test --extra docs \
	  --generate-hashes --allow-unsafe --strip-extras --no-emit-index-url --no-emit-find-links \
	  -o $(LOCK) pyproject.toml requirements/build.in

bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

mutation: $(STAMP)
	$(BIN)/python tools/mutation.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .hypothesis docs/reference/api
