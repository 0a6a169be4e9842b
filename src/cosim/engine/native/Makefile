# The master's C loop (cmaster.c), loaded by cosim/engine/cloop.py with ctypes.  Built with the machine's gcc;
# no FMI or Python headers needed (the fmi2 functions are called through the pointers fmpy resolved).
#   make -C src/cosim/engine/native OUT=build/native
OUT    ?= ../../../../build/native
CC     := gcc
CFLAGS ?= -O2
CFLAGS += -std=gnu11 -fPIC -fvisibility=hidden -ffp-contract=off -Wall -Wextra -Werror \
          -ffile-prefix-map=$(CURDIR)=. -fno-ident
LDFLAGS += -shared -Wl,--build-id=none -Wl,-z,defs

$(OUT)/cmaster.so: cmaster.c Makefile
	@mkdir -p $(OUT)
	$(CC) $(CFLAGS) -o $@ cmaster.c $(LDFLAGS)

.PHONY: clean
clean:
	rm -f $(OUT)/cmaster.so
