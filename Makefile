# Two commands do all the set-up on a fresh machine with only python3:
#   make test    create .venv if missing, install, run the test suite (slow checks excluded)
#   make report  create .venv if missing, install, regenerate report/
# and one more for the long checks and the benchmarks:
#   make bench
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
PYTEST := $(BIN)/python -m pytest theory sim validation report tests

.PHONY: test report bench venv clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

test: $(STAMP)
	$(PYTEST) -q -m "not slow"

report: $(STAMP)
	$(BIN)/vacfrac report

bench: $(STAMP)
	$(PYTEST) -q -m slow
	$(BIN)/vacfrac bench all

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis
