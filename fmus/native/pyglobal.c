/*
 * pyglobal.c - helper that lets a native (non-Python) FMI host load a pythonfmu FMU.
 *
 * A pythonfmu binary calls the CPython C API but does not link libpython: it expects to be
 * loaded into a process that already holds the interpreter (a Python host).  make_native_loadable()
 * (fmus/native_loader.py) therefore adds two NEEDED entries to binaries/linux64/<model>.so, in
 * this order:
 *
 *     libhmi_pyglobal.so     this library, shipped next to the FMU binary ($ORIGIN run path)
 *     libpython3.11.so.1.0   the CPython runtime (run path: the build machine's LIBDIR; also
 *                            LD_LIBRARY_PATH, ld.so.cache, /lib, /usr/lib)
 *
 * 1. Global symbols.  The FMU binary's own Py* references are then resolved, but a host loads
 *    the FMU with dlopen(RTLD_LOCAL), so libpython's symbols would stay invisible to the
 *    extension modules the embedded interpreter imports later (numpy, _cffi_backend, ...:
 *    "undefined symbol: PyExc_SystemError").  The constructor below re-opens libpython with
 *    RTLD_GLOBAL, which promotes the already loaded copy to the global scope.  It runs when the
 *    FMU binary is loaded, before pythonfmu starts the interpreter in fmi2Instantiate.
 *
 * 2. Interpreter location (optional).  If HMI_FMU_PYTHON names a python executable (e.g. a
 *    virtual environment's bin/python3) and no interpreter is running yet, the constructor
 *    passes it to Py_SetProgramName: the embedded interpreter then computes sys.prefix and
 *    sys.path as that executable would (pyvenv.cfg, site-packages, .pth files).
 *
 * If libpython cannot be found the constructor says so on stderr.  In a Python host (fmpy)
 * libpython is already global and the interpreter runs: the constructor changes nothing.
 * (The exit-time fix for pythonfmu 0.7.0, dropping its library destructor, is made by
 * native_loader.py in the FMU binary itself.)
 *
 * Build (done by native_loader.py):
 *     gcc -shared -fPIC -O2 -fvisibility=hidden -DHMI_PYTHON_SONAME='"libpython3.11.so.1.0"' \
 *         -Wl,-soname,libhmi_pyglobal.so -o libhmi_pyglobal.so pyglobal.c \
 *         -Wl,--no-as-needed -l:libdl.so.2
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <wchar.h>

#ifndef HMI_PYTHON_SONAME
#define HMI_PYTHON_SONAME "libpython3.11.so.1.0"
#endif

#define EXPORT __attribute__((visibility("default")))

/* Bind the pre-2.34 symbol versions (in libdl.so.2 on older glibc, in libc.so.6 on newer), so
 * that the helper needs no newer glibc than the pythonfmu binary itself. */
#if defined(__x86_64__) && defined(__GLIBC__)
__asm__(".symver dlopen,dlopen@GLIBC_2.2.5");
__asm__(".symver dlsym,dlsym@GLIBC_2.2.5");
__asm__(".symver dlerror,dlerror@GLIBC_2.2.5");
#endif

static void *libpython;

/* The libpython SONAME this helper was built for (for diagnostics). */
EXPORT const char *hmi_pyglobal_soname(void) { return HMI_PYTHON_SONAME; }

/* Non-zero once the constructor has made libpython global. */
EXPORT int hmi_pyglobal_ok(void) { return libpython != NULL; }

static void set_program_name(void)
{
    /* Py_SetProgramName keeps the pointer: the buffer must outlive the interpreter. */
    static wchar_t program[4096];
    const char *python = getenv("HMI_FMU_PYTHON");
    int (*is_initialized)(void);
    void (*set_name)(const wchar_t *);

    if (!python || !*python) return;
    *(void **)&is_initialized = dlsym(libpython, "Py_IsInitialized");
    *(void **)&set_name = dlsym(libpython, "Py_SetProgramName");
    if (!is_initialized || !set_name) {
        fprintf(stderr, "hmi_pyglobal: HMI_FMU_PYTHON is set but %s has no Py_SetProgramName; "
                        "ignored (set PYTHONHOME and PYTHONPATH instead)\n", HMI_PYTHON_SONAME);
        return;
    }
    if (is_initialized()) return; /* a Python host: its own configuration stands */
    if (mbstowcs(program, python, sizeof program / sizeof program[0] - 1) == (size_t)-1) {
        fprintf(stderr, "hmi_pyglobal: HMI_FMU_PYTHON=%s is not valid in the current locale; "
                        "ignored\n", python);
        return;
    }
    set_name(program);
}

__attribute__((constructor)) static void hmi_pyglobal_init(void)
{
    /* Normally libpython is already loaded (a NEEDED library of the FMU binary, or the host's
     * own); RTLD_NOLOAD then only changes its scope to global. */
    libpython = dlopen(HMI_PYTHON_SONAME, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD);
    if (!libpython) libpython = dlopen(HMI_PYTHON_SONAME, RTLD_NOW | RTLD_GLOBAL);
    if (!libpython) {
        const char *why = dlerror();
        fprintf(stderr,
                "hmi_pyglobal: cannot load %s (%s).\n"
                "hmi_pyglobal: this FMU embeds CPython 3.11 (64-bit) through pythonfmu and needs its\n"
                "hmi_pyglobal: shared runtime library: install it (Debian/Ubuntu: apt-get install\n"
                "hmi_pyglobal: libpython3.11) or add the folder holding %s to LD_LIBRARY_PATH.\n",
                HMI_PYTHON_SONAME, why ? why : "not found", HMI_PYTHON_SONAME);
        return;
    }
    set_program_name();
}
