# Two commands do everything on a fresh machine (see README "Quick start"; a C++17 compiler, for the
# compiled laws, is the one prerequisite beyond Python and make):
#   make reproduce   create .venv, install, reproduce the paper into results/
#   make test        create .venv, install with the test extras, run the whole suite
# and one to get the environment only:
#   make install     create .venv and install kdhd-drake (editable) with the test extras
# Python >= 3.12 is found by .ci/find-python (PATH, then pyenv); or say: make PYTHON=/path/to/python3.12
PYTHON ?= $(shell .ci/find-python)
VENV := .venv
BIN := $(VENV)/bin
OUT ?= results

.PHONY: install native check-cxx reproduce test test-fast lint bench docs clean-venv franka-sim

# Every dependency at the tested version of constraints.txt (the README's numbers come from it);
# pip prints each package as it goes (the whole install takes a few minutes on a fresh machine).
# One distribution: the package and its compiled laws (native/: C++17, Eigen, Pinocchio's headers,
# nanobind), built by scikit-build-core with the pinned build requirements of pyproject.toml (about
# 3 minutes); they need a C++17 compiler.
CXX_CHECK := printf 'int main() { if constexpr (sizeof(int) > 0) return 0; }' | $${CXX:-c++} -std=c++17 -x c++ - -o /dev/null
check-cxx:
	@$(CXX_CHECK) 2>/dev/null || { echo "error: the compiled laws need a C++17 compiler (g++ >= 9 or clang >= 10) as c++ or \$$CXX;" \
		"on Debian or Ubuntu: sudo apt install g++ (CMake and Ninja come from PyPI with the build)" >&2; exit 1; }

$(BIN)/.installed: pyproject.toml constraints.txt native/CMakeLists.txt $(wildcard native/src/* native/kdhd_drake_native/*.py) | check-cxx
	@test -n "$(PYTHON)" || { .ci/find-python >/dev/null; exit 1; }
	@if [ -x $(BIN)/python ] && ! $(BIN)/python -c 'import sys; sys.exit(sys.version_info < (3, 12))'; then \
		echo "$(VENV) has a Python older than 3.12: making it anew with $(PYTHON)"; rm -rf $(VENV); fi
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -c constraints.txt pip
	@# (the compiled laws were a second distribution before: it would shadow the package's own)
	@$(BIN)/python -m pip uninstall --quiet -y kdhd-drake-native 2>/dev/null || true
	@echo "installing kdhd-drake, its compiled laws (a few minutes) and its dependencies at the versions of constraints.txt ..."
	$(BIN)/python -m pip install --progress-bar on -c constraints.txt -e '.[test]'
	touch $@

# The compiled laws built again after a change in native/ (the editable install, rebuilt).
native: check-cxx
	$(BIN)/python -m pip install --progress-bar off -c constraints.txt --no-deps -e .

install: $(BIN)/.installed
	@echo "installed: $(BIN)/kdhd-drake, $(BIN)/python (activate with: . $(BIN)/activate)"

reproduce: $(BIN)/.installed
	$(BIN)/kdhd-drake reproduce --out $(OUT)

# franka-sim (a MuJoCo server of libfranka's protocol, the Franka tests' robot) in its own
# environment: it pins numpy 1.26 and mujoco < 3.3. From the registries only, at the versions of
# franka-sim-requirements.txt; its physics model is made from ours when a test starts it.
SIMVENV := .venv-franka-sim
$(SIMVENV)/.installed: franka-sim-requirements.txt
	@test -n "$(PYTHON)" || { .ci/find-python >/dev/null; exit 1; }
	$(PYTHON) -m venv $(SIMVENV)
	@echo "installing franka-sim and its pins into $(SIMVENV) ..."
	$(SIMVENV)/bin/python -m pip install --quiet --no-deps -r franka-sim-requirements.txt
	touch $@

franka-sim: $(SIMVENV)/.installed
	@echo "franka-sim: $(SIMVENV) (kdhd-drake franka-sim SCENARIO serves a scenario's arm on 127.0.0.1)"

test: $(BIN)/.installed $(SIMVENV)/.installed
	$(BIN)/ruff check kdhd_drake tests examples benchmarks
	$(BIN)/python -m pytest
	$(MAKE) docs

# The documentation site, built offline into site/ with warnings as errors (broken links, missing
# pages, a tutorial whose code fails); its tutorials run while it builds.
docs: $(BIN)/.installed
	NO_MKDOCS_2_WARNING=1 DISABLE_MKDOCS_2_WARNING=true $(BIN)/mkdocs build --strict --site-dir site

test-fast: $(BIN)/.installed
	$(BIN)/python -m pytest -m "not slow"

lint: $(BIN)/.installed
	$(BIN)/ruff check kdhd_drake tests examples benchmarks

bench: $(BIN)/.installed
	$(BIN)/python benchmarks/run_benchmarks.py

clean-venv:
	rm -rf $(VENV) $(SIMVENV)
