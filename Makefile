# Semi-mobile haptic interface co-simulation: build, run, test.
#   make run    - set up everything, run scenario S1 (baseline vs proposed), print metrics, write plots
#   make test   - set up everything, run the test suite
# Everything lands in .venv/ (pinned environment), build/ (FMUs, SSPs) and results/.

SHELL        := /bin/bash
PYTHON       ?= $(shell command -v python3.11 || command -v python3)
VENV         := .venv
PY           := $(VENV)/bin/python
STAMP        := $(VENV)/.installed
FMU_NAMES    := HmiPlant HmiAdmittance HmiPrepositioner HmiUser HmiTarget HmiUserReplay
FMUS         := $(FMU_NAMES:%=build/fmus/%.fmu)
SSP_STAMP    := build/ssp/.packed
export PYTHONPATH := $(CURDIR)/src:$(CURDIR)/fmus
export MPLBACKEND := Agg

.PHONY: all venv fmus ssp run test bench battery docs clean help
all: fmus ssp

help:
	@sed -n '1,4p' Makefile

venv: $(STAMP)

# The venv is made from the pins in constraints.txt; on Debian python3 -m venv needs python3-venv.
$(STAMP): pyproject.toml constraints.txt
	@test -n "$(PYTHON)" || { echo "error: Python 3.11 not found (set PYTHON=...)"; exit 1; }
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else "error: Python 3.11 is required, found " + sys.version.split()[0])'
	@$(PYTHON) -m venv $(VENV) 2>/dev/null || { \
	  echo "python3 -m venv failed; installing Debian's python3-venv"; \
	  rm -rf $(VENV); apt-get update -qq && apt-get install -y -qq python3-venv && $(PYTHON) -m venv $(VENV); }
	@command -v gcc >/dev/null || { echo "gcc not found; installing Debian's gcc (the FMU build compiles a small C helper)"; \
	  apt-get update -qq && apt-get install -y -qq gcc; }
	$(PY) -m pip install -q --upgrade "pip==26.3"
	$(PY) -m pip install -q -c constraints.txt -e '.[test,study]'
	@touch $@

fmus: $(FMUS)

# An FMU is rebuilt only when a file it bundles changes (fmus/build.py --list-sources NAME).
.SECONDEXPANSION:
build/fmus/%.fmu: $$(shell $(PYTHON) fmus/build.py --list-sources $$*) | $(STAMP)
	$(PY) fmus/build.py --out build/fmus $*

ssp: $(SSP_STAMP)

$(SSP_STAMP): $(FMUS) $(wildcard ssp/*.ssd ssp/*.ssv) $(shell find src/cosim -name "*.py")
	$(PY) -m cosim pack --fmus build/fmus --out build/ssp
	@touch $@

run: $(SSP_STAMP)
	$(PY) -m cosim main --ssp-dir build/ssp --out results

test: $(SSP_STAMP)
	$(PY) -m pytest -q -m "not battery"

# The walk battery: every walk x method at 1 ms and 10 ms (direct backend, 2 processes).
battery: $(SSP_STAMP)
	$(PY) -m cosim battery --ssp-dir build/ssp --out results/battery
	$(PY) -m pytest -q -m battery

bench: $(SSP_STAMP)
	$(PY) -m cosim bench --ssp-dir build/ssp --out results/bench

docs: $(STAMP)
	$(PY) -m cosim docs --out docs/signals.md

clean:
	rm -rf build results .pytest_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
