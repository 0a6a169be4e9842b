/*
 * fmi_host.c - a minimal FMI 2.0 co-simulation host in plain C.
 *
 * It loads an extracted FMU's binary with dlopen(RTLD_NOW | RTLD_LOCAL), the way a
 * native simulation tool does (no libpython in the process, no LD_PRELOAD), and runs
 *
 *   fmi2Instantiate -> [fmi2SetReal of -s values] -> fmi2SetupExperiment
 *   -> fmi2EnterInitializationMode -> fmi2ExitInitializationMode
 *   -> N x fmi2DoStep -> fmi2Terminate -> fmi2FreeInstance -> dlclose
 *
 * After initialisation and after every step it prints one line
 *
 *   <k> <t> <value of VR 1> <value of VR 2> ...
 *
 * (Reals with %.17g, so they round-trip exactly; Integers and Booleans as integers).
 * FMU log messages go to stderr.  The exit status is non-zero on any status other
 * than fmi2OK, or when the binary or a function cannot be loaded.
 *
 * Usage:
 *   fmi_host [-n STEPS] [-h STEP_SIZE] [-t START] [-s VR=VALUE]... [-l] [-k]
 *            UNZIP_DIR MODEL_ID GUID VR...
 *
 *   UNZIP_DIR  the extracted FMU (binaries/linux64/<MODEL_ID>.so and resources/ inside)
 *   VR         a value reference to read: "12" or "R12" (Real), "I12" (Integer), "B12" (Boolean)
 *   -s VR=V    set Real VR to V after instantiation (parameters and inputs; inputs keep it)
 *   -l         dlopen with RTLD_LAZY instead of RTLD_NOW (lazy symbol binding)
 *   -k         keep the binary loaded: exit without dlclose
 *
 * The FMI 2.0 types are declared here (a subset of fmi2TypesPlatform.h / fmi2FunctionTypes.h
 * of the FMI 2.0 standard, same ABI), so no header files are needed.
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include <dlfcn.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- FMI 2.0 types (fmi2TypesPlatform.h, fmi2FunctionTypes.h) ---- */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
#define fmi2True 1
#define fmi2False 0

typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);

typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*fmi2InstantiateTYPE)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                             const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*fmi2SetupExperimentTYPE)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real,
                                              fmi2Boolean, fmi2Real);
typedef fmi2Status (*fmi2EnterInitializationModeTYPE)(fmi2Component);
typedef fmi2Status (*fmi2ExitInitializationModeTYPE)(fmi2Component);
typedef fmi2Status (*fmi2DoStepTYPE)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*fmi2GetRealTYPE)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
typedef fmi2Status (*fmi2GetIntegerTYPE)(fmi2Component, const fmi2ValueReference[], size_t,
                                         fmi2Integer[]);
typedef fmi2Status (*fmi2GetBooleanTYPE)(fmi2Component, const fmi2ValueReference[], size_t,
                                         fmi2Boolean[]);
typedef fmi2Status (*fmi2SetRealTYPE)(fmi2Component, const fmi2ValueReference[], size_t,
                                      const fmi2Real[]);
typedef fmi2Status (*fmi2TerminateTYPE)(fmi2Component);
typedef void (*fmi2FreeInstanceTYPE)(fmi2Component);
typedef const char *(*fmi2GetVersionTYPE)(void);

/* ---- the host ---- */
static const char *status_name(fmi2Status s)
{
    static const char *names[] = {"fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal",
                                  "fmi2Pending"};
    return (s >= fmi2OK && s <= fmi2Pending) ? names[s] : "unknown status";
}

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    char text[4096];
    va_list args;
    (void)env;
    va_start(args, message);
    vsnprintf(text, sizeof text, message ? message : "", args);
    va_end(args);
    fprintf(stderr, "[fmu %s %s %s] %s\n", instance ? instance : "?", status_name(status),
            category ? category : "", text);
}

static void *sym(void *lib, const char *name)
{
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "fmi_host: %s not found in the FMU binary: %s\n", name, dlerror());
        exit(3);
    }
    return f;
}

#define CHECK(call, what)                                                                      \
    do {                                                                                       \
        fmi2Status s_ = (call);                                                                \
        if (s_ != fmi2OK) {                                                                    \
            fprintf(stderr, "fmi_host: %s returned %s\n", what, status_name(s_));              \
            return 4;                                                                          \
        }                                                                                      \
    } while (0)

typedef struct {
    char type; /* 'R', 'I', 'B' */
    fmi2ValueReference vr;
} Var;

static int parse_var(const char *text, Var *v)
{
    char *end;
    unsigned long n;
    v->type = 'R';
    if (text[0] == 'R' || text[0] == 'I' || text[0] == 'B') v->type = *text++;
    n = strtoul(text, &end, 10);
    if (end == text || *end || n > UINT_MAX) return -1;
    v->vr = (fmi2ValueReference)n;
    return 0;
}

static void usage(void)
{
    fprintf(stderr, "usage: fmi_host [-n STEPS] [-h STEP_SIZE] [-t START] [-s VR=VALUE]... [-l] [-k] "
                    "UNZIP_DIR MODEL_ID GUID VR...\n");
    exit(2);
}

int main(int argc, char **argv)
{
    long steps = 100;
    double h = 1e-3, t0 = 0.0;
    fmi2ValueReference set_vr[64];
    fmi2Real set_value[64];
    size_t n_set = 0;
    int i = 1, bind = RTLD_NOW, keep = 0;

    for (; i < argc && argv[i][0] == '-'; i++) {
        if (!strcmp(argv[i], "-l")) { bind = RTLD_LAZY; continue; }
        if (!strcmp(argv[i], "-k")) { keep = 1; continue; }
        if (i + 1 >= argc) usage();
        if (!strcmp(argv[i], "-n")) steps = strtol(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "-h")) h = strtod(argv[++i], NULL);
        else if (!strcmp(argv[i], "-t")) t0 = strtod(argv[++i], NULL);
        else if (!strcmp(argv[i], "-s")) {
            const char *spec = argv[++i];
            char *end;
            if (n_set == 64) usage();
            set_vr[n_set] = (fmi2ValueReference)strtoul(spec, &end, 10);
            if (*end != '=') usage();
            set_value[n_set++] = strtod(end + 1, NULL);
        } else usage();
    }
    if (argc - i < 3 || steps < 0 || !(h > 0)) usage();
    const char *dir = argv[i], *model = argv[i + 1], *guid = argv[i + 2];
    int n_vars = argc - i - 3;
    Var *vars = calloc((size_t)n_vars + 1, sizeof *vars);
    for (int k = 0; k < n_vars; k++)
        if (parse_var(argv[i + 3 + k], &vars[k])) usage();

    char absolute[PATH_MAX], binary[PATH_MAX + 64], resources[PATH_MAX + 32];
    if (!realpath(dir, absolute)) {
        perror(dir);
        return 2;
    }
    snprintf(binary, sizeof binary, "%s/binaries/linux64/%s.so", absolute, model);
    snprintf(resources, sizeof resources, "file://%s/resources", absolute);

    void *lib = dlopen(binary, bind | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "fmi_host: cannot load %s: %s\n", binary, dlerror());
        return 3;
    }
    fmi2GetVersionTYPE getVersion = (fmi2GetVersionTYPE)sym(lib, "fmi2GetVersion");
    fmi2InstantiateTYPE instantiate = (fmi2InstantiateTYPE)sym(lib, "fmi2Instantiate");
    fmi2SetupExperimentTYPE setup = (fmi2SetupExperimentTYPE)sym(lib, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE enter =
        (fmi2EnterInitializationModeTYPE)sym(lib, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE exit_init =
        (fmi2ExitInitializationModeTYPE)sym(lib, "fmi2ExitInitializationMode");
    fmi2DoStepTYPE doStep = (fmi2DoStepTYPE)sym(lib, "fmi2DoStep");
    fmi2GetRealTYPE getReal = (fmi2GetRealTYPE)sym(lib, "fmi2GetReal");
    fmi2GetIntegerTYPE getInteger = (fmi2GetIntegerTYPE)sym(lib, "fmi2GetInteger");
    fmi2GetBooleanTYPE getBoolean = (fmi2GetBooleanTYPE)sym(lib, "fmi2GetBoolean");
    fmi2SetRealTYPE setReal = (fmi2SetRealTYPE)sym(lib, "fmi2SetReal");
    fmi2TerminateTYPE terminate = (fmi2TerminateTYPE)sym(lib, "fmi2Terminate");
    fmi2FreeInstanceTYPE freeInstance = (fmi2FreeInstanceTYPE)sym(lib, "fmi2FreeInstance");

    if (strcmp(getVersion(), "2.0") != 0) {
        fprintf(stderr, "fmi_host: fmi2GetVersion() = %s, expected 2.0\n", getVersion());
        return 3;
    }
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate(model, fmi2CoSimulation, guid, resources, &callbacks, fmi2False,
                                  fmi2True);
    if (!c) {
        fprintf(stderr, "fmi_host: fmi2Instantiate returned NULL\n");
        return 4;
    }
    if (n_set) CHECK(setReal(c, set_vr, n_set, set_value), "fmi2SetReal");
    CHECK(setup(c, fmi2False, 0.0, t0, fmi2False, 0.0), "fmi2SetupExperiment");
    CHECK(enter(c), "fmi2EnterInitializationMode");
    CHECK(exit_init(c), "fmi2ExitInitializationMode");

    double t = t0;
    for (long k = 0; k <= steps; k++) {
        if (k > 0) {
            CHECK(doStep(c, t, h, fmi2True), "fmi2DoStep");
            t = t0 + (double)k * h;
        }
        printf("%ld %.17g", k, t);
        for (int j = 0; j < n_vars; j++) {
            if (vars[j].type == 'R') {
                fmi2Real v;
                CHECK(getReal(c, &vars[j].vr, 1, &v), "fmi2GetReal");
                printf(" %.17g", v);
            } else if (vars[j].type == 'I') {
                fmi2Integer v;
                CHECK(getInteger(c, &vars[j].vr, 1, &v), "fmi2GetInteger");
                printf(" %d", v);
            } else {
                fmi2Boolean v;
                CHECK(getBoolean(c, &vars[j].vr, 1, &v), "fmi2GetBoolean");
                printf(" %d", v ? 1 : 0);
            }
        }
        printf("\n");
    }
    fflush(stdout);
    CHECK(terminate(c), "fmi2Terminate");
    freeInstance(c);
    free(vars);
    if (!keep && dlclose(lib) != 0) {
        fprintf(stderr, "fmi_host: dlclose failed: %s\n", dlerror());
        return 5;
    }
    return 0;
}
