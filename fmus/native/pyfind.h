/* pyfind.h - locate, load and start CPython 3.11 for the FMI layer (pyfind.c). */
#ifndef HMI_PYFIND_H
#define HMI_PYFIND_H

#include "pyapi.h"

#define HMI_PY_SONAME "libpython3.11.so.1.0"

/* The CPython API, valid once hmi_py_load() returned 1. */
extern struct hmi_pyapi py;

/* 1 when the interpreter runs (found, loaded and started now or before), 0 otherwise. */
int hmi_py_load(void);
/* Why hmi_py_load() failed: one sentence saying what was tried and what to set. */
const char *hmi_py_why(void);
/* Which installation serves the FMUs (for the log). */
const char *hmi_py_origin(void);

#endif
