# Semi-mobile haptic interface co-simulation: build, run, test.
#   make run    - set up everything, run scenario S1 (baseline vs proposed), print metrics, write plots
#   make test   - set up everything, run the test suite
#   make slow   - the 1-hour run at 1 ms whose metrics must stay under 500 MiB
#   make generate - rewrite the generated ssp/ (SSD, parameter sets) and docs/signals.md from the code
# Everything lands in .venv/ (pinned environment), build/ (FMUs, SSPs) and results/.

SHELL        := /bin/bash
PYTHON       ?= $(shell command -v python3.11 || command -v python3)
VENV         := .venv
PY           := $(VENV)/bin/python
STAMP        := $(VENV)/.installed
FMU_NAMES    := $(shell $(PYTHON) fmus/build.py --list-names)   # src/cosim/model/catalog.py
FMUS         := $(FMU_NAMES:%=build/fmus/%.fmu)
SSP_STAMP    := build/ssp/.packed
GEN_STAMP    := build/.generated
CMASTER      := build/native/cmaster.so
# What the generated files are made from: the signal tables, the component classes, the scenarios and
# walks (and the user model that places their starts), the SSP writer.
GEN_SOURCES  := $(shell find src/interface src/plant src/controller src/user_model src/environment \
                  src/cosim/model src/cosim/ssp -name "*.py" -not -path "*/__pycache__/*")
export PYTHONPATH := $(CURDIR)/src:$(CURDIR)/fmus
export MPLBACKEND := Agg

.PHONY: all venv fmus ssp generate run test slow bench battery probes random docs clean help examples containers tool-libs
all: fmus ssp

help:
	@sed -n '1,5p' Makefile

venv: $(STAMP)

# The venv is made from the pins in constraints.txt; on Debian python3 -m venv needs python3-venv.
$(STAMP): pyproject.toml constraints.txt
	@test -n "$(PYTHON)" || { echo "error: Python 3.11 not found (set PYTHON=...)"; exit 1; }
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else "error: Python 3.11 is required, found " + sys.version.split()[0])'
	@$(PYTHON) -m venv $(VENV) 2>/dev/null || { \
	  echo "python3 -m venv failed; installing Debian's python3-venv"; \
	  rm -rf $(VENV); apt-get update -qq && apt-get install -y -qq python3-venv && $(PYTHON) -m venv $(VENV); }
	@command -v gcc >/dev/null || { echo "gcc not found; installing Debian's gcc (the FMU build compiles the FMI layer, fmus/native)"; \
	  apt-get update -qq && apt-get install -y -qq gcc; }
	$(PY) -m pip install -q --upgrade "pip==26.3"
	$(PY) -m pip install -q -c constraints.txt -e '.[test,study]'
	@touch $@

fmus: $(FMUS) $(CMASTER)

# The master's C loop (src/cosim/engine/native, docs/master-loop.md), loaded by cosim.engine.cloop.
$(CMASTER): src/cosim/engine/native/cmaster.c src/cosim/engine/native/Makefile
	$(MAKE) -s -C src/cosim/engine/native OUT=$(CURDIR)/build/native

# An FMU is rebuilt only when a file it bundles changes (fmus/build.py --list-sources NAME), or the set of
# those files or their contents (the stamp build/fmus/.NAME.sources, kept by --stamp: a `git mv` keeps times).
.SECONDEXPANSION:
build/fmus/%.fmu: $$(shell $(PYTHON) fmus/build.py --list-sources $$* --stamp build/fmus) | $(STAMP)
	$(PY) fmus/build.py --out build/fmus $*
# The stamp is written while make expands the line above, after make may have read the folder: this rule
# tells make a missing stamp needs no recipe (else a clean build stops at "No rule to make target").
build/fmus/.%.sources: ;
.SECONDARY: $(FMU_NAMES:%=build/fmus/.%.sources)

ssp: $(SSP_STAMP)

# The archives are packed from the FMUs and the generated sources (ssp/*.ssd, ssp/params/*.ssv).
$(SSP_STAMP): $(FMUS) $(GEN_STAMP) $(wildcard ssp/*.ssd ssp/params/*.ssv) $(shell find src/cosim -name "*.py")
	$(PY) -m cosim pack --fmus build/fmus --out build/ssp
	@touch $@

# Generated files are rewritten whenever what they are made from changes (same bytes when in sync).
$(GEN_STAMP): $(GEN_SOURCES) | $(STAMP)
	$(PY) -m cosim generate --ssp-dir ssp
	$(PY) -m cosim docs --out docs/signals.md
	@mkdir -p build && touch $@

generate: | $(STAMP)
	$(PY) -m cosim generate --ssp-dir ssp
	$(PY) -m cosim docs --out docs/signals.md
	@mkdir -p build && touch $(GEN_STAMP)

run: $(SSP_STAMP)
	$(PY) -m cosim main --ssp-dir build/ssp --out results

# The third-party hosts the tests use where they find them (tests/thirdparty/test_fmi_tools.py): fmusim needs
# Debian's libxml2, libminizip1 and libsundials-cvode6 (../shared/tools/README.md), installed here when the
# tool is there and its libraries are not, as python3-venv and gcc are for the venv.
FMUSIM := $(firstword $(wildcard $(if $(HMI_FMI_TOOLS),$(HMI_FMI_TOOLS)/fmusim) ../shared/tools/fmusim ../../shared/tools/fmusim))
tool-libs:
	@if [ -n "$(FMUSIM)" ] && ldd "$(FMUSIM)" | grep -q "not found"; then \
	  echo "fmusim's libraries are missing; installing Debian's libxml2 libminizip1 libsundials-cvode6"; \
	  { apt-get update -qq && apt-get install -y -qq libxml2 libminizip1 libsundials-cvode6; } \
	    || echo "note: they could not be installed; the fmusim tests skip, saying why"; fi

# The linter first (ruff, pinned; configuration in pyproject.toml), then the suite.
test: $(SSP_STAMP) examples tool-libs
	$(PY) -m ruff check src fmus tests
	$(PY) -m pytest -q -m "not battery"

# The walk battery: every walk x method at 1 ms and 10 ms (direct backend, 2 processes).
battery: $(SSP_STAMP)
	$(PY) -m cosim battery --ssp-dir build/ssp --out results/battery
	$(PY) -m pytest -q -m battery

# the probe walks (cosim.model.probes): battery walks changed, to see whether a method holds beyond them
probes: $(SSP_STAMP)
	$(PY) -m cosim battery --probes --ssp-dir build/ssp --out results/probes

# walks nobody designed: polylines drawn from the seeds 1-20 (src/cosim/model/random_walks.py)
random: $(SSP_STAMP)
	$(PY) -m cosim battery --random 20 --ssp-dir build/ssp --out results/random

# the 1-hour run at 1 ms whose metrics must stay under 500 MiB (tests/cosim/test_memory_hour.py)
slow: $(SSP_STAMP)
	HMI_HOUR=1 $(PY) -m pytest -q tests/cosim/test_memory_hour.py

bench: $(SSP_STAMP)
	$(PY) -m cosim bench --ssp-dir build/ssp --out results/bench

docs: generate

# examples/: a vendor's C FMU of the walking user, compiled with the machine's gcc against the FMI 2.0
# headers fmpy ships (docs/vendor-contract.md, "A worked example").
EXAMPLE_FMUS := build/examples/VendorWalkingUser.fmu
examples: $(EXAMPLE_FMUS)

build/examples/VendorWalkingUser.fmu: examples/vendor_user/walking_user.c examples/vendor_user/modelDescription.xml | $(STAMP)
	@rm -rf build/examples/VendorWalkingUser && mkdir -p build/examples/VendorWalkingUser/binaries/linux64
	gcc -std=c99 -O2 -Wall -Wextra -shared -fPIC \
	  -I"$$($(PY) -c 'import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), "c-code"))')" \
	  -o build/examples/VendorWalkingUser/binaries/linux64/VendorWalkingUser.so examples/vendor_user/walking_user.c -lm
	cp examples/vendor_user/modelDescription.xml build/examples/VendorWalkingUser/
	rm -f $@ && cd build/examples/VendorWalkingUser && $(CURDIR)/$(PY) -m zipfile -c ../VendorWalkingUser.fmu modelDescription.xml binaries

# The whole closed loop as one FMU per scenario (fmu-manipulation-toolbox's fmucontainer), with an
# FMI 2.0 and an FMI 3.0 interface: build/containers/fmi2/<scenario>.fmu, build/containers/fmi3/<scenario>.fmu.
containers: build/containers/.built

build/containers/.built: $(SSP_STAMP)
	$(PY) -m cosim.thirdparty.container build/ssp build/containers
	@touch $@

clean:
	rm -rf build results .pytest_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
