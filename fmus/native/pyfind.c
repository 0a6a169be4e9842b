/*
 * pyfind.c - find a CPython 3.11 installation on the host, load it, start the interpreter.
 *
 * Called by fmi2Instantiate.  In a Python host (fmpy, or libcosim/ecos driven from Python) the
 * process already holds an initialised interpreter: its API is taken from the process itself and
 * nothing else happens.  Otherwise the runtime library libpython3.11.so.1.0 is searched, in this
 * order (docs/native-hosts.md):
 *
 *   1. HMI_FMU_PYTHON = a python3.11 executable, typically a virtual environment's bin/python3
 *      (its pyvenv.cfg "home" names the base installation); the interpreter then configures
 *      itself as that executable would (sys.prefix, site-packages, .pth files);
 *   2. PYTHONHOME = the base installation (CPython itself reads PYTHONHOME and PYTHONPATH);
 *      when 1 or 2 is set but unusable, the search stops there with a message (an explicit
 *      setting is never silently replaced by another installation);
 *   3. the first python3.11, then python3, on PATH that belongs to an installation with the
 *      shared runtime;
 *   4. the standard locations /usr/local/bin/python3.11, /usr/bin/python3.11;
 *   5. libpython3.11.so.1.0 through the dynamic linker (LD_LIBRARY_PATH, ld.so.cache).
 *
 * For a prefix P the runtime is P/lib/libpython3.11.so.1.0 or P/lib/<multiarch>/libpython3...,
 * and the standard library must exist (P/lib/python3.11/os.py), else the interpreter would abort
 * the host.  The first candidate that passes is loaded with RTLD_GLOBAL (so that the extension
 * modules numpy, scipy and _cffi_backend see the C API) and initialised with
 * Py_InitializeFromConfig (an error comes back as a status, it does not abort); no signal
 * handlers are installed.  When nothing is found the caller logs one message, hmi_py_why().
 */
#define _GNU_SOURCE
#include "pyfind.h"

#include <dlfcn.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <sys/stat.h>

struct hmi_pyapi py;

static int loaded;           /* 1: API table filled, interpreter running */
static char why[4096];       /* why loading failed (for the log) */
static char chosen[PATH_MAX + 64];

const char *hmi_py_why(void) { return why; }
const char *hmi_py_origin(void) { return chosen; }

static int is_file(const char *p)
{
    struct stat st;
    return p && stat(p, &st) == 0 && S_ISREG(st.st_mode);
}

/*
 * PyGILState_Ensure for the FMI calls.  A host that calls from threads of its own (libcosim's and
 * Ecos's worker pools) would otherwise have CPython create and destroy a thread state on every
 * call (PyGILState_Release deletes the state it created, with its 16 kB frame stack mapped and
 * unmapped each time: ~5 mmap/munmap pairs a step, TLB shoot-downs on every core).  The first call
 * from such a thread makes it a thread state that lives as long as the thread (one unreleased
 * count); every later call only takes the GIL.  Python's own threads are unchanged.  The state of
 * a thread that ends stays in the interpreter's list (a few kB per host worker thread).
 */
static PyGILState_STATE (*python_gil_ensure)(void);

static PyGILState_STATE gil_ensure_keeping_state(void)
{
    if (!py.PyGILState_GetThisThreadState()) {
        python_gil_ensure();    /* creates this thread's state and takes the GIL; count 1, kept */
        py.PyEval_SaveThread(); /* releases the GIL, keeps the state */
    }
    return python_gil_ensure();
}

static int fill_table(void *handle)
{
#define HMI_PYAPI_LOAD(ret, name, args)                                                      \
    *(void **)&py.name = dlsym(handle, #name);                                                \
    if (!py.name) {                                                                           \
        snprintf(why, sizeof why, "symbol %s not found in the Python runtime", #name);        \
        return 0;                                                                             \
    }
    HMI_PYAPI(HMI_PYAPI_LOAD)
#undef HMI_PYAPI_LOAD
    python_gil_ensure = py.PyGILState_Ensure;
    py.PyGILState_Ensure = gil_ensure_keeping_state;
    py.None = (PyObject *)dlsym(handle, "_Py_NoneStruct");
    if (!py.None) {
        snprintf(why, sizeof why, "symbol _Py_NoneStruct not found in the Python runtime");
        return 0;
    }
    py.Float_Type = (PyTypeObject *)dlsym(handle, "PyFloat_Type");
    if (!py.Float_Type) {
        snprintf(why, sizeof why, "symbol PyFloat_Type not found in the Python runtime");
        return 0;
    }
    if (strncmp(py.Py_GetVersion(), "3.11.", 5) != 0) {
        snprintf(why, sizeof why, "the Python runtime is %.20s, these FMUs need CPython 3.11",
                 py.Py_GetVersion());
        return 0;
    }
    return 1;
}

/* The prefix of the installation a python executable belongs to (venvs: pyvenv.cfg "home"). */
static int prefix_of_executable(const char *exe, char *prefix, size_t n)
{
    char dir[PATH_MAX], cfg[PATH_MAX + 16], line[PATH_MAX + 32], real[PATH_MAX];
    FILE *f;
    char *slash;

    if (strlen(exe) >= sizeof dir) return 0;
    strcpy(dir, exe);
    slash = strrchr(dir, '/');
    if (!slash) return 0;
    *slash = 0; /* .../bin */
    snprintf(cfg, sizeof cfg, "%s/../pyvenv.cfg", dir);
    f = fopen(cfg, "r");
    if (f) {
        while (fgets(line, sizeof line, f)) {
            char *p = line, *e;
            while (*p == ' ' || *p == '\t') p++;
            if (strncmp(p, "home", 4) != 0) continue;
            p += 4;
            while (*p == ' ' || *p == '\t') p++;
            if (*p != '=') continue;
            p++;
            while (*p == ' ' || *p == '\t') p++;
            e = p + strlen(p);
            while (e > p && (e[-1] == '\n' || e[-1] == '\r' || e[-1] == ' ')) *--e = 0;
            fclose(f);
            /* home is the base installation's bin folder */
            slash = strrchr(p, '/');
            if (slash && slash[1] == 0) { *slash = 0; slash = strrchr(p, '/'); }
            if (!slash) return 0;
            *slash = 0;
            snprintf(prefix, n, "%s", *p ? p : "/");
            return 1;
        }
        fclose(f);
    }
    if (!realpath(exe, real)) return 0;
    slash = strrchr(real, '/');
    if (!slash) return 0;
    *slash = 0;
    slash = strrchr(real, '/');
    if (!slash) return 0;
    *slash = 0;
    snprintf(prefix, n, "%s", *real ? real : "/");
    return 1;
}

/* The runtime library of an installation prefix, if it has one and a standard library. */
static int runtime_of_prefix(const char *prefix, char *lib, size_t n)
{
    static const char *sub[] = {"lib", "lib/x86_64-linux-gnu", "lib64"};
    char os_py[PATH_MAX + 32];
    size_t k;

    snprintf(os_py, sizeof os_py, "%s/lib/python3.11/os.py", prefix);
    if (!is_file(os_py)) return 0;
    for (k = 0; k < sizeof sub / sizeof sub[0]; k++) {
        snprintf(lib, n, "%s/%s/%s", prefix, sub[k], HMI_PY_SONAME);
        if (is_file(lib)) return 1;
    }
    return 0;
}

static void note(char *tried, size_t n, const char *what)
{
    size_t used = strlen(tried);
    if (used + strlen(what) + 3 < n) {
        if (used) strcat(tried, "; ");
        strcat(tried, what);
    }
}

static int start_interpreter(void *handle, const char *program, const char *origin)
{
    PyConfig config;
    PyStatus status;

    if (!fill_table(handle)) return 0;
    if (py.Py_IsInitialized()) { /* a host that initialised the same runtime itself */
        snprintf(chosen, sizeof chosen, "%s (already running)", origin);
        loaded = 1;
        return 1;
    }
    py.PyConfig_InitPythonConfig(&config);
    config.install_signal_handlers = 0;
    config.parse_argv = 0;
    if (program) {
        status = py.PyConfig_SetBytesString(&config, &config.program_name, program);
        if (py.PyStatus_Exception(status)) {
            py.PyConfig_Clear(&config);
            snprintf(why, sizeof why, "%s: cannot use %s as the program name", origin, program);
            return 0;
        }
    }
    status = py.Py_InitializeFromConfig(&config);
    py.PyConfig_Clear(&config);
    if (py.PyStatus_Exception(status)) {
        snprintf(why, sizeof why, "%s: the interpreter did not start: %s%s%s", origin,
                 status.func ? status.func : "", status.func ? ": " : "",
                 status.err_msg ? status.err_msg : "unknown error");
        return 0;
    }
    py.PyEval_SaveThread(); /* every FMI call takes the GIL with PyGILState_Ensure */
    snprintf(chosen, sizeof chosen, "%s", origin);
    loaded = 1;
    return 1;
}

static int try_prefix(const char *prefix, const char *program, const char *origin, char *tried,
                      size_t n)
{
    char lib[PATH_MAX + 64], msg[PATH_MAX * 2 + 128];
    void *handle;

    if (!runtime_of_prefix(prefix, lib, sizeof lib)) {
        snprintf(msg, sizeof msg, "%s: no %s with lib/python3.11/os.py under %s", origin,
                 HMI_PY_SONAME, prefix);
        note(tried, n, msg);
        return 0;
    }
    handle = dlopen(lib, RTLD_NOW | RTLD_GLOBAL);
    if (!handle) {
        snprintf(msg, sizeof msg, "%s: %s", origin, dlerror());
        note(tried, n, msg);
        return 0;
    }
    snprintf(msg, sizeof msg, "%s (%s)", origin, lib);
    if (!start_interpreter(handle, program, msg)) {
        note(tried, n, why);
        return 0;
    }
    return 1;
}

static int try_executable(const char *exe, const char *origin, char *tried, size_t n)
{
    char prefix[PATH_MAX], msg[PATH_MAX + 128];

    if (!is_file(exe)) {
        snprintf(msg, sizeof msg, "%s: %s is not a file", origin, exe);
        note(tried, n, msg);
        return 0;
    }
    if (!prefix_of_executable(exe, prefix, sizeof prefix)) {
        snprintf(msg, sizeof msg, "%s: cannot tell the installation of %s", origin, exe);
        note(tried, n, msg);
        return 0;
    }
    return try_prefix(prefix, exe, origin, tried, n);
}

static int try_path(const char *name, char *tried, size_t n)
{
    const char *path = getenv("PATH");
    char exe[PATH_MAX], origin[PATH_MAX + 32];

    while (path && *path) {
        const char *end = strchr(path, ':');
        size_t len = end ? (size_t)(end - path) : strlen(path);
        if (len && len + strlen(name) + 2 < sizeof exe) {
            memcpy(exe, path, len);
            exe[len] = 0;
            strcat(exe, "/");
            strcat(exe, name);
            if (is_file(exe) && access(exe, X_OK) == 0) {
                snprintf(origin, sizeof origin, "%s on PATH", exe);
                if (try_executable(exe, origin, tried, n)) return 1;
            }
        }
        path = end ? end + 1 : NULL;
    }
    return 0;
}

int hmi_py_load(void)
{
    char tried[3000] = "";
    const char *env;
    void *self;

    if (loaded) return 1;
    /* A Python host: the API is already in the process. */
    self = dlopen(NULL, RTLD_NOW);
    if (self) {
        int (*is_init)(void);
        *(void **)&is_init = dlsym(self, "Py_IsInitialized");
        if (is_init && is_init()) {
            if (!fill_table(self)) return 0;
            snprintf(chosen, sizeof chosen, "the host process's own Python");
            loaded = 1;
            return 1;
        }
    }
    /* An explicit setting is obeyed or reported, never silently replaced by another Python. */
    env = getenv("HMI_FMU_PYTHON");
    if (env && *env) {
        if (try_executable(env, "HMI_FMU_PYTHON", tried, sizeof tried)) return 1;
        snprintf(why, sizeof why,
                 "HMI_FMU_PYTHON=%s is not usable (%s). Set it to the python3.11 executable of an "
                 "environment holding this FMU's packages (resources/requirements.txt), "
                 "docs/native-hosts.md", env, tried);
        return 0;
    }
    env = getenv("PYTHONHOME");
    if (env && *env) {
        char home[PATH_MAX];
        const char *colon = strchr(env, ':');
        size_t len = colon ? (size_t)(colon - env) : strlen(env);
        if (len < sizeof home) {
            memcpy(home, env, len);
            home[len] = 0;
            if (try_prefix(home, NULL, "PYTHONHOME", tried, sizeof tried)) return 1;
        }
        snprintf(why, sizeof why,
                 "PYTHONHOME=%s is not usable (%s). Set it to a CPython 3.11 installation built with "
                 "--enable-shared (and PYTHONPATH to the packages), or unset it and set "
                 "HMI_FMU_PYTHON, docs/native-hosts.md", env, tried);
        return 0;
    }
    if (try_path("python3.11", tried, sizeof tried)) return 1;
    if (try_path("python3", tried, sizeof tried)) return 1;
    if (try_executable("/usr/local/bin/python3.11", "standard location", tried, sizeof tried)) return 1;
    if (try_executable("/usr/bin/python3.11", "standard location", tried, sizeof tried)) return 1;
    {
        void *handle = dlopen(HMI_PY_SONAME, RTLD_NOW | RTLD_GLOBAL);
        if (handle) {
            if (start_interpreter(handle, NULL, "the dynamic linker's " HMI_PY_SONAME)) return 1;
            note(tried, sizeof tried, why);
        } else {
            note(tried, sizeof tried, dlerror());
        }
    }
    snprintf(why, sizeof why,
             "no usable CPython 3.11 installation found (tried: %s). Set HMI_FMU_PYTHON to the "
             "python3.11 executable of an environment holding this FMU's packages "
             "(resources/requirements.txt), or PYTHONHOME to a CPython 3.11 installation built "
             "with --enable-shared and PYTHONPATH to the packages (docs/native-hosts.md)",
             tried);
    return 0;
}
