# ctilc: two commands on a fresh machine — `make reproduce` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: test reproduce bench mutation clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --upgrade --quiet pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q

# Exit 1 means "a verdict fails" (a finding the report states, e.g. the coupled ILC condition of
# the paper's arm): the report is complete and make succeeds; exit 2 (bad input) or a crash fails.
reproduce: $(STAMP)
	$(BIN)/ctilc reproduce --out reports/ra605_paper; status=$$?; \
	if [ $$status -gt 1 ]; then exit $$status; fi

bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

mutation: $(STAMP)
	$(BIN)/python tools/mutation.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .hypothesis
