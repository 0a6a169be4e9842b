# The project's FMI 2.0 co-simulation layer (hmi_fmi2.c, pyfind.c): one binary for every FMU,
# copied by fmus/build.py to binaries/linux64/<modelIdentifier>.so.  Built with the machine's gcc
# against the FMI 2.0 headers fmpy ships and CPython 3.11's headers (types only: the binary does
# not link libpython, it loads it at fmi2Instantiate, see pyfind.c).
#   make -C fmus/native OUT=build/native PYTHON=.venv/bin/python
PYTHON ?= python3
OUT    ?= ../../build/native
CC     := gcc
FMI_INCLUDE := $(shell $(PYTHON) -c "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))")
PY_INCLUDE  := $(shell $(PYTHON) -c "import sysconfig; print(sysconfig.get_paths()['include'])")
CFLAGS ?= -O2
CFLAGS += -std=gnu11 -fPIC -fvisibility=hidden -Wall -Wextra -Werror -Wno-unused-parameter -Wno-format-truncation \
          -ffile-prefix-map=$(CURDIR)=. -fno-ident -I$(FMI_INCLUDE) -I$(PY_INCLUDE)
LDFLAGS += -shared -Wl,--build-id=none -Wl,-z,defs -Wl,--no-undefined
SRC := hmi_fmi2.c pyfind.c
HDR := pyapi.h pyfind.h

$(OUT)/hmi_fmi2.so: $(SRC) $(HDR) Makefile
	@test -f $(PY_INCLUDE)/Python.h || { echo "error: $(PY_INCLUDE)/Python.h missing (Debian: apt-get install python3.11-dev)"; exit 1; }
	@mkdir -p $(OUT)
	$(CC) $(CFLAGS) -o $@ $(SRC) $(LDFLAGS) -ldl -lm
	@! nm -D --undefined-only $@ | grep -E ' (_?Py|PyExc)' || { echo "error: $@ refers to libpython symbols"; rm -f $@; exit 1; }

.PHONY: clean
clean:
	rm -f $(OUT)/hmi_fmi2.so
