# ctilc: two commands on a fresh machine — `make reproduce` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: test test-browser reproduce bench mutation clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --upgrade --quiet pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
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

bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

mutation: $(STAMP)
	$(BIN)/python tools/mutation.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .hypothesis
