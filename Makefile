# Two commands do everything on a fresh machine (see README "Quick start"):
#   make reproduce   create .venv, install, reproduce the paper into results/
#   make test        create .venv, install with the test extras, run the whole suite
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
OUT ?= results

.PHONY: reproduce test bench clean-venv

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

reproduce: $(BIN)/.installed
	$(BIN)/kdhd-drake reproduce --out $(OUT)

test: $(BIN)/.installed
	$(BIN)/python -m pytest

bench: $(BIN)/.installed
	$(BIN)/python benchmarks/run_benchmarks.py

clean-venv:
	rm -rf $(VENV)
