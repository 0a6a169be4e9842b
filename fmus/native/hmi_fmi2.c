/*
 * hmi_fmi2.c - the project's FMI 2.0 Co-Simulation layer over a plain-Python component.
 *
 * One binary serves every FMU of the project; fmus/build.py copies it to
 * binaries/linux64/<modelIdentifier>.so.  What the FMU is comes from its resources folder:
 * hmi_fmu_face.py (fmus/hmi_fmu_face.py) reads resources/hmi_fmu.json and the model script and
 * hands this layer the signal table (the component's SIGNALS, value reference = position).
 *
 * Values live in C buffers, one slot per value reference (doubles for Reals, ints for Integers
 * and Booleans, strings): fmi2Get and fmi2Set are C loops that never enter Python.  Python runs
 * in fmi2Instantiate (load the face), fmi2ExitInitializationMode (build the component from the
 * parameters), fmi2DoStep (inputs -> component attributes, component.do_step, outputs -> buffers:
 * one GIL acquisition) and the FMU state calls (pickle of the whole component).
 *
 * The FMI 2.0 state machine (standard, section 4.2.4 state table) is enforced: a call in a state
 * where the standard does not allow it returns fmi2Error with a message naming the call and the
 * state.  Statuses:
 *   fmi2Error   wrong state, unknown value reference or wrong type, setting an output or a fixed
 *               parameter after initialisation, invalid parameters (message from the component),
 *               a step size that is not finite, not positive, below HMI_MIN_STEP or above
 *               HMI_MAX_STEP (resources/hmi_fmu.json, docs/native-hosts.md), an unexpected Python
 *               exception, a step whose outputs would not be finite or whose component step
 *               raises (undone by the step journal: the component is as before the step, and
 *               fmi2GetFMUstate may save it).  The instance enters the error state: fmi2Reset,
 *               fmi2SetFMUstate, fmi2Get*, fmi2FreeInstance remain.
 *   fmi2Discard a step refused because an input is NaN/inf or outside its declared [min, max], or
 *               because a component's own do_step refused it (a ComponentError before it changed
 *               anything): the component and the outputs are untouched, fmi2LastSuccessfulTime is
 *               the start of the refused step; the master may correct the input and step again.
 *   fmi2Fatal   only when memory runs out: the instance is unusable.
 * fmi2Terminated is never true: the models have no end of their own.
 */
#define _GNU_SOURCE
#include "pyfind.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MAGIC 0x484d4932u /* "HMI2" */
#define SNAP_MAGIC 0x484d4953u
#define SER_MAGIC "HMIFMUS1"
#define HMI_JOURNAL 4096 /* journal length when the face does not say (resources/hmi_fmu.json journal_steps) */

enum { T_REAL, T_INTEGER, T_BOOLEAN, T_STRING };
enum { C_PARAMETER, C_INPUT, C_OUTPUT };
static const char *type_name[] = {"Real", "Integer", "Boolean", "String"};

typedef enum {
    S_INSTANTIATED = 1,
    S_INIT = 2,
    S_STEP_COMPLETE = 4,
    S_STEP_FAILED = 8,
    S_TERMINATED = 16,
    S_ERROR = 32,
    S_FATAL = 64
} State;

/* The allowed states of each call (FMI 2.0.4, table of section 4.2.4, co-simulation). */
#define A_ANY_LIVE (S_INSTANTIATED | S_INIT | S_STEP_COMPLETE | S_STEP_FAILED | S_TERMINATED | S_ERROR)
#define A_GET (S_INIT | S_STEP_COMPLETE | S_STEP_FAILED | S_TERMINATED | S_ERROR)
#define A_SET (S_INSTANTIATED | S_INIT | S_STEP_COMPLETE)
#define A_STATE A_ANY_LIVE
#define A_STATUS (S_STEP_COMPLETE | S_STEP_FAILED | S_TERMINATED)

typedef struct {
    char *name;
    int type, causality;
    double min, max; /* -inf/+inf when not declared */
    PyObject *pyname;
} Var;

typedef struct {
    unsigned magic;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    char *instance_name, *guid, *resources;
    int logging_on;
    State state;
    int n;
    Var *vars;
    double *r, *r0;
    int *iv, *iv0;
    char **s, **s0;
    int n_in, n_out;
    int *in_vr, *out_vr;
    double *out_tmp;
    int *out_itmp;
    double time, last_ok, step_size, min_step, max_step;
    PyObject *face, *model, *step_fn, *component_error;
    PyObject *attrs; /* the component's instance dict when every signal is a plain attribute */
    int own_do_step; /* step_fn is the component's own do_step (its ComponentError: refused before) */
    PyObject **pushed; /* per input: the float object last stored (skips unchanged inputs) */
    /* The step journal that makes fmi2DoStep transactional (see "step journal" below): the component
     * pickled at its base point and the steps taken since (t, h and every input, jn of jcap). */
    char *base;
    size_t base_len;
    int has_base, jn, jcap; /* jcap: journal length (Face.journal_steps; 0: no journal) */
    double *jt, *jh, *jr; /* jr[j * n_in + k]: Real input k of step j */
    int *ji;              /* ji[j * n_in + k]: Integer/Boolean input k of step j */
    int intact;           /* in state error after a refused step: the component is as before it */
} Instance;

typedef struct {
    unsigned magic;
    int n;
    State state;
    double time, last_ok;
    double *r;
    int *iv;
    char **s;
    char *blob; /* pickle of the component, NULL before initialisation */
    size_t blob_len;
} Snapshot;

static const char *state_name(State s)
{
    switch (s) {
    case S_INSTANTIATED: return "instantiated";
    case S_INIT: return "initializationMode";
    case S_STEP_COMPLETE: return "stepComplete";
    case S_STEP_FAILED: return "stepFailed";
    case S_TERMINATED: return "terminated";
    case S_ERROR: return "error";
    case S_FATAL: return "fatal";
    }
    return "unknown";
}

/* ------------------------------------------------------------------ logging */

static const char *category_of(fmi2Status status)
{
    switch (status) {
    case fmi2OK: return "logAll";
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    case fmi2Fatal: return "logStatusFatal";
    default: return "logAll";
    }
}

static void emit(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *instance,
                 fmi2Status status, const char *text)
{
    /* the logger's message is a printf format: a literal % is written %% */
    char escaped[8192];
    size_t j = 0;
    const char *p;
    for (p = text; *p && j + 2 < sizeof escaped; p++) {
        if (*p == '%') escaped[j++] = '%';
        escaped[j++] = *p;
    }
    escaped[j] = 0;
    if (logger)
        logger(env, instance ? instance : "", status, category_of(status), escaped);
    else
        fprintf(stderr, "%s: %s\n", instance ? instance : "hmi_fmi2", text);
}

static void logf_(Instance *c, fmi2Status status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void logf_(Instance *c, fmi2Status status, const char *fmt, ...)
{
    char text[6000];
    va_list ap;
    if (status == fmi2OK && !c->logging_on) return;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    emit(c->logger, c->env, c->instance_name, status, text);
}

/* Enter the error state after logging; returns fmi2Error. */
static fmi2Status fail(Instance *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static fmi2Status fail(Instance *c, const char *fmt, ...)
{
    char text[6000];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    emit(c->logger, c->env, c->instance_name, fmi2Error, text);
    if (c->state != S_ERROR) c->intact = 0; /* set again by a step refused with its state restored */
    if (c->state != S_FATAL) c->state = S_ERROR;
    return fmi2Error;
}

static fmi2Status fatal(Instance *c, const char *what)
{
    emit(c->logger, c->env, c->instance_name, fmi2Fatal, what);
    c->state = S_FATAL;
    return fmi2Fatal;
}

/* Check the instance pointer and the state; 0 (and a logged fmi2Error) when the call is refused. */
static int allowed(Instance *c, int states, const char *call)
{
    if (!c || c->magic != MAGIC) {
        fprintf(stderr, "hmi_fmi2: %s called with an invalid fmi2Component\n", call);
        return 0;
    }
    if (c->state & states) return 1;
    if (c->state == S_FATAL) {
        emit(c->logger, c->env, c->instance_name, fmi2Error,
             "the instance is in state fatal: only fmi2FreeInstance is allowed");
        return 0;
    }
    fail(c, "%s is not allowed in state %s", call, state_name(c->state));
    return 0;
}

/* ------------------------------------------------------------------ Python helpers */

static void decref(PyObject *o)
{
    if (o) py.Py_DecRef(o);
}

/* The pending Python exception as "Type: message" (the error indicator is cleared). */
static void py_error_text(char *buf, size_t n, int with_type)
{
    PyObject *t = NULL, *v = NULL, *tb = NULL, *s = NULL;
    const char *msg = NULL;
    py.PyErr_Fetch(&t, &v, &tb);
    py.PyErr_NormalizeException(&t, &v, &tb);
    if (v) s = py.PyObject_Str(v);
    if (s) msg = py.PyUnicode_AsUTF8(s);
    if (!msg) py.PyErr_Clear();
    if (with_type && t)
        snprintf(buf, n, "%s: %s", ((PyTypeObject *)t)->tp_name, msg ? msg : "");
    else
        snprintf(buf, n, "%s", msg ? msg : "unknown Python error");
    decref(s);
    decref(t);
    decref(v);
    decref(tb);
}

/* Whether the pending exception is the component's own error (bad input or parameter). */
static int pending_is_component_error(Instance *c)
{
    PyObject *e = py.PyErr_Occurred();
    return e && c->component_error && py.PyErr_GivenExceptionMatches(e, c->component_error);
}

static PyObject *value_object(Instance *c, int vr)
{
    switch (c->vars[vr].type) {
    case T_REAL: return py.PyFloat_FromDouble(c->r[vr]);
    case T_INTEGER: return py.PyLong_FromLong(c->iv[vr]);
    case T_BOOLEAN: return py.PyBool_FromLong(c->iv[vr]);
    default: return py.PyUnicode_FromString(c->s[vr] ? c->s[vr] : "");
    }
}

/* Set every input of the component from the buffers; 0 on a Python error. */
static int push_inputs(Instance *c)
{
    int k;
    for (k = 0; k < c->n_in; k++) {
        int vr = c->in_vr[k];
        PyObject *v, *last = c->pushed[k];
        int rc;
        if (c->attrs && last) {
            /* the attribute still holds the object stored last time, with this very value:
             * nothing to do (a component that assigns its inputs breaks the identity) */
            PyObject *now = py.PyDict_GetItem(c->attrs, c->vars[vr].pyname);
            if (now == last && c->vars[vr].type == T_REAL && (Py_TYPE(now) == py.Float_Type) &&
                memcmp(&((PyFloatObject *)now)->ob_fval, &c->r[vr], sizeof(double)) == 0)
                continue;
        }
        v = value_object(c, vr);
        if (!v) return 0;
        rc = c->attrs ? py.PyDict_SetItem(c->attrs, c->vars[vr].pyname, v)
                      : py.PyObject_SetAttr(c->model, c->vars[vr].pyname, v);
        if (rc != 0) {
            py.Py_DecRef(v);
            return 0;
        }
        decref(c->pushed[k]);
        c->pushed[k] = v; /* keeps the reference */
    }
    return 1;
}

static void forget_pushed(Instance *c)
{
    int k;
    if (!c->pushed) return;
    for (k = 0; k < c->n_in; k++) {
        decref(c->pushed[k]);
        c->pushed[k] = NULL;
    }
}

/* Read every output of the component into the temporary buffers; 0 (with a message) on failure. */
static int pull_outputs(Instance *c, char *msg, size_t n)
{
    int k;
    for (k = 0; k < c->n_out; k++) {
        int vr = c->out_vr[k];
        PyObject *v = NULL;
        if (c->attrs) {
            v = py.PyDict_GetItem(c->attrs, c->vars[vr].pyname); /* borrowed */
            if (v) py.Py_IncRef(v);
        }
        if (!v) v = py.PyObject_GetAttr(c->model, c->vars[vr].pyname);
        if (!v) {
            char e[2000];
            py_error_text(e, sizeof e, 1);
            snprintf(msg, n, "output %s cannot be read: %s", c->vars[vr].name, e);
            return 0;
        }
        switch (c->vars[vr].type) {
        case T_REAL: {
            double x = (Py_TYPE(v) == py.Float_Type) ? ((PyFloatObject *)v)->ob_fval : py.PyFloat_AsDouble(v);
            if (x == -1.0 && py.PyErr_Occurred()) {
                char e[2000];
                py_error_text(e, sizeof e, 1);
                snprintf(msg, n, "output %s is not a Real: %s", c->vars[vr].name, e);
                py.Py_DecRef(v);
                return 0;
            }
            if (!isfinite(x)) {
                snprintf(msg, n, "output %s = %.17g is not finite", c->vars[vr].name, x);
                py.Py_DecRef(v);
                return 0;
            }
            c->out_tmp[k] = x;
            break;
        }
        case T_INTEGER: {
            long x = py.PyLong_AsLong(v);
            if (x == -1 && py.PyErr_Occurred()) {
                char e[2000];
                py_error_text(e, sizeof e, 1);
                snprintf(msg, n, "output %s is not an Integer: %s", c->vars[vr].name, e);
                py.Py_DecRef(v);
                return 0;
            }
            c->out_itmp[k] = (int)x;
            break;
        }
        case T_BOOLEAN: {
            int x = py.PyObject_IsTrue(v);
            if (x < 0) {
                char e[2000];
                py_error_text(e, sizeof e, 1);
                snprintf(msg, n, "output %s is not a Boolean: %s", c->vars[vr].name, e);
                py.Py_DecRef(v);
                return 0;
            }
            c->out_itmp[k] = x;
            break;
        }
        default: {
            const char *x = py.PyUnicode_AsUTF8(v);
            char *copy;
            if (!x) {
                py.PyErr_Clear();
                snprintf(msg, n, "output %s is not a String", c->vars[vr].name);
                py.Py_DecRef(v);
                return 0;
            }
            copy = strdup(x);
            if (copy) {
                free(c->s[vr]);
                c->s[vr] = copy;
            }
        }
        }
        py.Py_DecRef(v);
    }
    return 1;
}

static void commit_outputs(Instance *c)
{
    int k;
    for (k = 0; k < c->n_out; k++) {
        int vr = c->out_vr[k];
        if (c->vars[vr].type == T_REAL)
            c->r[vr] = c->out_tmp[k];
        else if (c->vars[vr].type != T_STRING)
            c->iv[vr] = c->out_itmp[k];
    }
}

/* Drop a component with the cyclic garbage collector paused.  pymunk frees a space from a cffi
 * destructor that calls back into Python for each body; a collection started inside that
 * callback frees bodies of the same space while Chipmunk iterates it (an abort in the host).
 * With the collector paused the space is emptied first and its bodies are collected later. */
static void drop_component(PyObject *model)
{
    static PyObject *gc_disable, *gc_enable, *gc_isenabled;
    PyObject *r;
    int was = 1;
    if (!model) return;
    if (!gc_disable) {
        PyObject *gc = py.PyImport_ImportModule("gc");
        if (gc) {
            gc_disable = py.PyObject_GetAttrString(gc, "disable");
            gc_enable = py.PyObject_GetAttrString(gc, "enable");
            gc_isenabled = py.PyObject_GetAttrString(gc, "isenabled");
            py.Py_DecRef(gc);
        }
        if (!gc_disable || !gc_enable || !gc_isenabled) {
            py.PyErr_Clear();
            py.Py_DecRef(model);
            return;
        }
    }
    r = py.PyObject_CallObject(gc_isenabled, NULL);
    if (r) {
        was = py.PyObject_IsTrue(r) == 1;
        py.Py_DecRef(r);
    }
    r = py.PyObject_CallObject(gc_disable, NULL);
    decref(r);
    py.Py_DecRef(model);
    if (was) {
        r = py.PyObject_CallObject(gc_enable, NULL);
        decref(r);
    }
    py.PyErr_Clear();
}

/* Replace the component (new reference stolen); caches its do_step. */
static int set_model(Instance *c, PyObject *model)
{
    PyObject *fn, *args;
    decref(c->step_fn);
    forget_pushed(c);
    decref(c->attrs);
    c->attrs = NULL;
    drop_component(c->model);
    c->model = model;
    c->step_fn = NULL;
    if (!model) return 1;
    /* Face.step_function: the component's step(t, h) (the checks of do_step are done here, in C)
     * or its own do_step when it has one; Face.plain_attributes: the instance dict, or None when
     * a signal is a descriptor */
    args = py.PyTuple_New(1);
    if (!args) return 0;
    py.Py_IncRef(model);
    py.PyTuple_SetItem(args, 0, model);
    fn = py.PyObject_GetAttrString(c->face, "step_function");
    if (fn) c->step_fn = py.PyObject_CallObject(fn, args);
    decref(fn);
    if (!c->step_fn) {
        decref(args);
        return 0;
    }
    {
        PyObject *name = py.PyObject_GetAttrString(c->step_fn, "__name__");
        const char *s = name ? py.PyUnicode_AsUTF8(name) : NULL;
        c->own_do_step = s && strcmp(s, "do_step") == 0;
        if (!s) py.PyErr_Clear();
        decref(name);
    }
    fn = py.PyObject_GetAttrString(c->face, "plain_attributes");
    if (fn) c->attrs = py.PyObject_CallObject(fn, args);
    decref(fn);
    decref(args);
    if (!c->attrs) return 0;
    if (c->attrs == py.None) {
        py.Py_DecRef(c->attrs);
        c->attrs = NULL;
    }
    return 1;
}

/* ------------------------------------------------------------------ resource location */

static int hexval(char ch)
{
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

/* The local path of a file URI (RFC 8089: file:///p, file:/p, file://localhost/p, percent-encoded
 * octets decoded, UTF-8 kept as bytes); NULL with a reason when it is not one. */
static char *uri_to_path(const char *uri, char *why, size_t n)
{
    const char *p;
    char *out, *o;
    if (!uri || !*uri) {
        snprintf(why, n, "the resource location is empty");
        return NULL;
    }
    if (strncasecmp(uri, "file:", 5) != 0) {
        snprintf(why, n, "the resource location '%s' is not a file URI", uri);
        return NULL;
    }
    p = uri + 5;
    if (strncmp(p, "//", 2) == 0) {
        p += 2;
        if (strncasecmp(p, "localhost/", 10) == 0) p += 9;
        else if (*p != '/') {
            snprintf(why, n, "the resource location '%s' names a remote host", uri);
            return NULL;
        }
    }
    if (*p != '/') {
        snprintf(why, n, "the resource location '%s' is not an absolute file URI", uri);
        return NULL;
    }
    out = malloc(strlen(p) + 1);
    if (!out) {
        snprintf(why, n, "out of memory");
        return NULL;
    }
    for (o = out; *p; p++) {
        if (*p == '%') {
            int hi = hexval(p[1]), lo = hi < 0 ? -1 : hexval(p[2]);
            if (hi < 0 || lo < 0) {
                snprintf(why, n, "the resource location '%s' has a bad percent-escape", uri);
                free(out);
                return NULL;
            }
            if (hi == 0 && lo == 0) {
                snprintf(why, n, "the resource location '%s' encodes a NUL byte", uri);
                free(out);
                return NULL;
            }
            *o++ = (char)(hi * 16 + lo);
            p += 2;
        } else if (*p == '?' || *p == '#') {
            break; /* query or fragment: not part of the path */
        } else {
            *o++ = *p;
        }
    }
    *o = 0;
    while (o > out + 1 && o[-1] == '/') *--o = 0;
    return out;
}

/* ------------------------------------------------------------------ instance life */

static void free_strings(char **s, int n)
{
    int k;
    if (!s) return;
    for (k = 0; k < n; k++) free(s[k]);
    free(s);
}

static void free_instance(Instance *c)
{
    int k;
    if (!c) return;
    if (c->vars) {
        for (k = 0; k < c->n; k++) free(c->vars[k].name);
    }
    free(c->vars);
    free(c->r);
    free(c->r0);
    free(c->iv);
    free(c->iv0);
    free_strings(c->s, c->n);
    free_strings(c->s0, c->n);
    free(c->in_vr);
    free(c->out_vr);
    free(c->out_tmp);
    free(c->out_itmp);
    free(c->pushed);
    free(c->base);
    free(c->jt);
    free(c->jh);
    free(c->jr);
    free(c->ji);
    free(c->instance_name);
    free(c->guid);
    free(c->resources);
    c->magic = 0;
    free(c);
}

/* Python references of an instance (GIL held). */
static void release_python(Instance *c)
{
    int k;
    set_model(c, NULL);
    decref(c->face);
    decref(c->component_error);
    c->face = c->component_error = NULL;
    if (c->vars)
        for (k = 0; k < c->n; k++) {
            decref(c->vars[k].pyname);
            c->vars[k].pyname = NULL;
        }
}

static double as_bound(PyObject *o, double dflt)
{
    double x;
    if (!o || o == py.None) return dflt;
    x = py.PyFloat_AsDouble(o);
    if (x == -1.0 && py.PyErr_Occurred()) {
        py.PyErr_Clear();
        return dflt;
    }
    return x;
}

/* Read the face's table into the instance (GIL held); 0 with a message on failure. */
static int read_table(Instance *c, char *msg, size_t n)
{
    PyObject *table = py.PyObject_GetAttrString(c->face, "table");
    PyObject *ce;
    Py_ssize_t k, size;
    int ok = 0;
    if (!table) goto pyerr;
    size = py.PyTuple_Size(table);
    if (size <= 0) {
        snprintf(msg, n, "the face's signal table is empty or not a tuple");
        py.PyErr_Clear();
        goto done;
    }
    c->n = (int)size;
    c->vars = calloc(size, sizeof *c->vars);
    c->r = calloc(size, sizeof *c->r);
    c->r0 = calloc(size, sizeof *c->r0);
    c->iv = calloc(size, sizeof *c->iv);
    c->iv0 = calloc(size, sizeof *c->iv0);
    c->s = calloc(size, sizeof *c->s);
    c->s0 = calloc(size, sizeof *c->s0);
    c->in_vr = calloc(size, sizeof *c->in_vr);
    c->out_vr = calloc(size, sizeof *c->out_vr);
    c->out_tmp = calloc(size, sizeof *c->out_tmp);
    c->out_itmp = calloc(size, sizeof *c->out_itmp);
    c->pushed = calloc(size, sizeof *c->pushed);
    if (!c->pushed || !c->vars || !c->r || !c->r0 || !c->iv || !c->iv0 || !c->s || !c->s0 || !c->in_vr ||
        !c->out_vr || !c->out_tmp || !c->out_itmp) {
        snprintf(msg, n, "out of memory");
        goto done;
    }
    for (k = 0; k < size; k++) {
        PyObject *row = py.PyTuple_GetItem(table, k), *start;
        const char *name;
        Var *v = &c->vars[k];
        if (!row || py.PyTuple_Size(row) != 6) {
            py.PyErr_Clear();
            snprintf(msg, n, "signal table row %ld is not a 6-tuple", (long)k);
            goto done;
        }
        name = py.PyUnicode_AsUTF8(py.PyTuple_GetItem(row, 0));
        if (!name) goto pyerr;
        v->name = strdup(name);
        v->type = (int)py.PyLong_AsLong(py.PyTuple_GetItem(row, 1));
        v->causality = (int)py.PyLong_AsLong(py.PyTuple_GetItem(row, 2));
        if (py.PyErr_Occurred()) goto pyerr;
        if (v->type < T_REAL || v->type > T_STRING || v->causality < C_PARAMETER ||
            v->causality > C_OUTPUT) {
            snprintf(msg, n, "signal %s: bad type or causality code", name);
            goto done;
        }
        v->min = as_bound(py.PyTuple_GetItem(row, 4), -INFINITY);
        v->max = as_bound(py.PyTuple_GetItem(row, 5), INFINITY);
        v->pyname = py.PyUnicode_InternFromString(name);
        if (!v->name || !v->pyname) goto pyerr;
        start = py.PyTuple_GetItem(row, 3);
        switch (v->type) {
        case T_REAL: c->r0[k] = py.PyFloat_AsDouble(start); break;
        case T_INTEGER: c->iv0[k] = (int)py.PyLong_AsLong(start); break;
        case T_BOOLEAN: c->iv0[k] = py.PyObject_IsTrue(start) == 1; break;
        default: {
            const char *s = py.PyUnicode_AsUTF8(start);
            c->s0[k] = strdup(s ? s : "");
        }
        }
        if (py.PyErr_Occurred()) goto pyerr;
        if (v->causality == C_INPUT) c->in_vr[c->n_in++] = (int)k;
        if (v->causality == C_OUTPUT) c->out_vr[c->n_out++] = (int)k;
    }
    c->step_size = as_bound(py.PyObject_GetAttrString(c->face, "step_size"), NAN);
    c->min_step = as_bound(py.PyObject_GetAttrString(c->face, "min_step"), NAN);
    c->max_step = as_bound(py.PyObject_GetAttrString(c->face, "max_step"), NAN);
    {
        PyObject *j = py.PyObject_GetAttrString(c->face, "journal_steps");
        if (!j) py.PyErr_Clear();
        c->jcap = (int)as_bound(j, HMI_JOURNAL);
        decref(j);
        if (c->jcap < 0 || c->jcap > 1000000) c->jcap = HMI_JOURNAL;
    }
    if (py.PyErr_Occurred()) goto pyerr;
    if (!(c->step_size > 0) || !(c->min_step > 0) || !(c->max_step >= c->min_step)) {
        snprintf(msg, n, "the face declares no valid step_size/min_step/max_step");
        goto done;
    }
    ce = py.PyObject_GetAttrString(c->face, "component_error");
    if (!ce) goto pyerr;
    c->component_error = ce;
    ok = 1;
    goto done;
pyerr:
    py_error_text(msg, n, 1);
done:
    decref(table);
    return ok;
}

static int reset_values(Instance *c)
{
    int k;
    memcpy(c->r, c->r0, c->n * sizeof *c->r);
    memcpy(c->iv, c->iv0, c->n * sizeof *c->iv);
    for (k = 0; k < c->n; k++) {
        free(c->s[k]);
        c->s[k] = NULL;
        if (c->vars[k].type == T_STRING && !(c->s[k] = strdup(c->s0[k] ? c->s0[k] : "")))
            return 0;
    }
    return 1;
}

/* ------------------------------------------------------------------ step journal
 *
 * fmi2DoStep is transactional: a step whose outputs would not be finite, or whose component step
 * raises, is refused with the component as it was before the step (fmi2Error, docs/fmi-layer.md).
 * Pickling the component before every step would cost tens of microseconds (the plant's pymunk
 * space); instead the layer keeps the component pickled at a base point and a journal of the steps
 * taken since: t, h and every input, copied from the C buffers (no Python, a few hundred bytes a
 * step).  Undoing a step unpickles the base and replays the journal: the components are
 * deterministic and a pickle round trip continues bit for bit (tests/fmus/test_fmu_state.py), so
 * the replay ends in the state before the refused step; as a check its outputs must equal the
 * committed ones bit for bit.  The base moves to the current state every jcap steps (one pickle per
 * jcap steps; resources/hmi_fmu.json journal_steps, 0 = no journal), at fmi2ExitInitializationMode
 * and at fmi2SetFMUstate (a copy of the state's pickle).  A component that cannot be pickled, or
 * one with String inputs, has no journal: a failed step then leaves the component invalid, as the
 * message says.
 */

static int pickle_model(Instance *c, char **blob, size_t *len, char *msg, size_t n);
static PyObject *unpickle_model(Instance *c, const char *blob, size_t len, char *msg, size_t n);

static void journal_drop(Instance *c)
{
    free(c->base);
    c->base = NULL;
    c->base_len = 0;
    c->has_base = 0;
    c->jn = 0;
}

static int journal_alloc(Instance *c)
{
    size_t m = (size_t)c->jcap * (size_t)(c->n_in ? c->n_in : 1);
    int k;
    for (k = 0; k < c->n_in; k++)
        if (c->vars[c->in_vr[k]].type == T_STRING) return 0;
    if (c->jt) return 1;
    c->jt = malloc((size_t)c->jcap * sizeof *c->jt);
    c->jh = malloc((size_t)c->jcap * sizeof *c->jh);
    c->jr = malloc(m * sizeof *c->jr);
    c->ji = malloc(m * sizeof *c->ji);
    return c->jt && c->jh && c->jr && c->ji;
}

/* The base becomes ``blob`` (owned from now on; NULL: no base). */
static void journal_take_base(Instance *c, char *blob, size_t len)
{
    journal_drop(c);
    if (!blob) return;
    if (c->jcap <= 0 || !journal_alloc(c)) {
        free(blob);
        return;
    }
    c->base = blob;
    c->base_len = len;
    c->has_base = 1;
}

/* The base becomes the current component (GIL held); no base when it cannot be pickled. */
static void journal_rebase(Instance *c)
{
    char *blob = NULL, msg[2000];
    size_t len = 0;
    journal_drop(c);
    if (!c->model || c->jcap <= 0) return;
    if (!pickle_model(c, &blob, &len, msg, sizeof msg)) {
        free(blob);
        logf_(c, fmi2OK, "the component cannot be pickled (%s): fmi2DoStep is not transactional", msg);
        return;
    }
    journal_take_base(c, blob, len);
}

/* Journal entry jn (committed by jn++ when the step succeeds). */
static void journal_record(Instance *c, double t, double h)
{
    int k, j = c->jn;
    c->jt[j] = t;
    c->jh[j] = h;
    for (k = 0; k < c->n_in; k++) {
        int vr = c->in_vr[k];
        c->jr[(size_t)j * c->n_in + k] = c->r[vr];
        c->ji[(size_t)j * c->n_in + k] = c->iv[vr];
    }
}

/* The component as before the step being refused: the base, then the jn journalled steps replayed
 * (GIL held).  1 on success; 0 with a message (the component is then not valid). */
static int journal_undo(Instance *c, char *msg, size_t n)
{
    PyObject *model, *args, *res;
    double *rs = NULL;
    int *is = NULL;
    int j, k, ok = 0;
    model = unpickle_model(c, c->base, c->base_len, msg, n);
    if (!model) return 0;
    if (!set_model(c, model)) {
        py_error_text(msg, n, 1);
        return 0;
    }
    rs = malloc((size_t)(c->n_in ? c->n_in : 1) * sizeof *rs);
    is = malloc((size_t)(c->n_in ? c->n_in : 1) * sizeof *is);
    if (!rs || !is) {
        snprintf(msg, n, "out of memory");
        goto done;
    }
    for (k = 0; k < c->n_in; k++) { /* the master's inputs of the refused step, kept in the buffers */
        rs[k] = c->r[c->in_vr[k]];
        is[k] = c->iv[c->in_vr[k]];
    }
    for (j = 0; j < c->jn; j++) {
        for (k = 0; k < c->n_in; k++) {
            c->r[c->in_vr[k]] = c->jr[(size_t)j * c->n_in + k];
            c->iv[c->in_vr[k]] = c->ji[(size_t)j * c->n_in + k];
        }
        if (!push_inputs(c)) goto pyerr;
        args = py.PyTuple_New(2);
        if (!args) goto pyerr;
        py.PyTuple_SetItem(args, 0, py.PyFloat_FromDouble(c->jt[j]));
        py.PyTuple_SetItem(args, 1, py.PyFloat_FromDouble(c->jh[j]));
        res = py.PyObject_CallObject(c->step_fn, args);
        py.Py_DecRef(args);
        if (!res) goto pyerr;
        py.Py_DecRef(res);
    }
    if (!pull_outputs(c, msg, n)) goto done;
    for (k = 0; k < c->n_out; k++) {
        int vr = c->out_vr[k];
        const Var *v = &c->vars[vr];
        if ((v->type == T_REAL && memcmp(&c->out_tmp[k], &c->r[vr], sizeof(double)) != 0) ||
            ((v->type == T_INTEGER || v->type == T_BOOLEAN) && c->out_itmp[k] != c->iv[vr])) {
            snprintf(msg, n, "replaying %d steps from the last saved point does not reproduce output %s", c->jn,
                     v->name);
            goto done;
        }
    }
    ok = 1;
    goto done;
pyerr:
    py_error_text(msg, n, 1);
done:
    if (rs && is)
        for (k = 0; k < c->n_in; k++) {
            c->r[c->in_vr[k]] = rs[k];
            c->iv[c->in_vr[k]] = is[k];
        }
    free(rs);
    free(is);
    return ok;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    Instance *c;
    char why[6000], msg[6000];
    PyGILState_STATE gil;
    PyObject *mod = NULL, *cls = NULL, *args = NULL;
    fmi2CallbackLogger logger = functions ? functions->logger : NULL;
    fmi2ComponentEnvironment env = functions ? functions->componentEnvironment : NULL;
    (void)visible;

    if (!instanceName || !*instanceName) {
        emit(logger, env, "", fmi2Error, "fmi2Instantiate: the instance name is empty");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        emit(logger, env, instanceName, fmi2Error,
             "fmi2Instantiate: this FMU supports co-simulation only (fmuType fmi2CoSimulation)");
        return NULL;
    }
    if (!fmuGUID) {
        emit(logger, env, instanceName, fmi2Error, "fmi2Instantiate: fmuGUID is NULL");
        return NULL;
    }
    c = calloc(1, sizeof *c);
    if (!c) {
        emit(logger, env, instanceName, fmi2Fatal, "fmi2Instantiate: out of memory");
        return NULL;
    }
    c->magic = MAGIC;
    c->logger = logger;
    c->env = env;
    c->logging_on = loggingOn != 0;
    c->instance_name = strdup(instanceName);
    c->guid = strdup(fmuGUID);
    c->resources = uri_to_path(fmuResourceLocation, why, sizeof why);
    if (!c->instance_name || !c->guid) {
        emit(logger, env, instanceName, fmi2Fatal, "fmi2Instantiate: out of memory");
        free_instance(c);
        return NULL;
    }
    if (!c->resources) {
        emit(logger, env, instanceName, fmi2Error, "fmi2Instantiate: cannot use the resources: ");
        emit(logger, env, instanceName, fmi2Error, why);
        free_instance(c);
        return NULL;
    }
    {
        char probe[8192];
        FILE *f;
        snprintf(probe, sizeof probe, "%s/hmi_fmu_face.py", c->resources);
        f = fopen(probe, "r");
        if (!f) {
            snprintf(msg, sizeof msg,
                     "fmi2Instantiate: the resource location %s (folder %s) holds no hmi_fmu_face.py: "
                     "the FMU's resources folder is missing or incomplete",
                     fmuResourceLocation, c->resources);
            emit(logger, env, instanceName, fmi2Error, msg);
            free_instance(c);
            return NULL;
        }
        fclose(f);
    }
    if (!hmi_py_load()) {
        snprintf(msg, sizeof msg, "fmi2Instantiate: %s", hmi_py_why());
        emit(logger, env, instanceName, fmi2Error, msg);
        free_instance(c);
        return NULL;
    }
    gil = py.PyGILState_Ensure();
    {
        /* the face is imported from this FMU's resources (first on sys.path) */
        PyObject *path = py.PySys_GetObject("path"); /* borrowed */
        PyObject *dir = py.PyUnicode_FromString(c->resources);
        if (!path || !dir) goto pyerr;
        if (py.PySequence_Contains(path, dir) == 0 && py.PyList_Insert(path, 0, dir) != 0) {
            decref(dir);
            goto pyerr;
        }
        decref(dir);
    }
    {
        /* the face is run from this FMU's own file (runpy.run_path, a private module name): FMUs
         * of other builds in the same process keep their own faces */
        PyObject *run_path = NULL, *globals = NULL, *rargs = NULL;
        char face_path[8192], run_name[512];
        snprintf(face_path, sizeof face_path, "%s/hmi_fmu_face.py", c->resources);
        snprintf(run_name, sizeof run_name, "_hmi_fmu_face_%p", (void *)c);
        mod = py.PyImport_ImportModule("runpy");
        if (mod) run_path = py.PyObject_GetAttrString(mod, "run_path");
        rargs = py.PyTuple_New(3);
        if (run_path && rargs) {
            py.PyTuple_SetItem(rargs, 0, py.PyUnicode_FromString(face_path));
            py.PyTuple_SetItem(rargs, 1, py.PyDict_New());
            py.PyTuple_SetItem(rargs, 2, py.PyUnicode_FromString(run_name));
            globals = py.PyObject_CallObject(run_path, rargs);
        }
        decref(rargs);
        decref(run_path);
        if (!globals) goto pyerr;
        cls = py.PyDict_GetItemString(globals, "Face");
        if (cls) py.Py_IncRef(cls);
        decref(globals);
        if (!cls) {
            snprintf(msg, sizeof msg, "fmi2Instantiate: %s defines no Face", face_path);
            goto failed;
        }
    }
    args = py.PyTuple_New(3);
    if (!args) goto pyerr;
    py.PyTuple_SetItem(args, 0, py.PyUnicode_FromString(c->resources));
    py.PyTuple_SetItem(args, 1, py.PyUnicode_FromString(c->instance_name));
    py.PyTuple_SetItem(args, 2, py.PyUnicode_FromString(c->guid));
    c->face = py.PyObject_CallObject(cls, args);
    if (!c->face) goto pyerr;
    if (!read_table(c, why, sizeof why)) {
        snprintf(msg, sizeof msg, "fmi2Instantiate: %s", why);
        goto failed;
    }
    if (!reset_values(c)) {
        snprintf(msg, sizeof msg, "fmi2Instantiate: out of memory");
        goto failed;
    }
    decref(args);
    decref(cls);
    decref(mod);
    py.PyGILState_Release(gil);
    c->state = S_INSTANTIATED;
    logf_(c, fmi2OK, "fmi2Instantiate: %d variables, Python from %s", c->n, hmi_py_origin());
    return c;
pyerr:
    py_error_text(why, sizeof why, 1);
    snprintf(msg, sizeof msg,
             "fmi2Instantiate: %s (Python from %s; if a package is missing, set HMI_FMU_PYTHON to the "
             "python3.11 of an environment holding resources/requirements.txt, docs/native-hosts.md)",
             why, hmi_py_origin());
failed:
    emit(logger, env, instanceName, fmi2Error, msg);
    decref(args);
    decref(cls);
    decref(mod);
    release_python(c);
    py.PyGILState_Release(gil);
    free_instance(c);
    return NULL;
}

void fmi2FreeInstance(fmi2Component comp)
{
    Instance *c = comp;
    if (!c || c->magic != MAGIC) return;
    {
        PyGILState_STATE gil = py.PyGILState_Ensure();
        release_python(c);
        py.PyGILState_Release(gil);
    }
    free_instance(c);
}

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n,
                               const fmi2String categories[])
{
    static const char *known[] = {"logStatusWarning", "logStatusDiscard", "logStatusError",
                                  "logStatusFatal", "logAll"};
    Instance *c = comp;
    size_t k, j;
    if (!allowed(c, A_ANY_LIVE, "fmi2SetDebugLogging")) return fmi2Error;
    if (n && !categories) return fail(c, "fmi2SetDebugLogging: categories is NULL");
    for (k = 0; k < n; k++) {
        int found = 0;
        for (j = 0; j < sizeof known / sizeof known[0]; j++)
            if (categories[k] && strcmp(categories[k], known[j]) == 0) found = 1;
        if (!found)
            return fail(c, "fmi2SetDebugLogging: unknown log category '%s'",
                        categories[k] ? categories[k] : "(null)");
    }
    c->logging_on = loggingOn != 0;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *c = comp;
    (void)toleranceDefined;
    (void)tolerance;
    if (!allowed(c, S_INSTANTIATED, "fmi2SetupExperiment")) return fmi2Error;
    if (!isfinite(startTime)) return fail(c, "fmi2SetupExperiment: startTime = %.17g is not finite", startTime);
    if (stopTimeDefined && !(stopTime >= startTime))
        return fail(c, "fmi2SetupExperiment: stopTime = %.17g is before startTime = %.17g", stopTime,
                    startTime);
    c->time = c->last_ok = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    Instance *c = comp;
    if (!allowed(c, S_INSTANTIATED, "fmi2EnterInitializationMode")) return fmi2Error;
    c->state = S_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    Instance *c = comp;
    PyGILState_STATE gil;
    PyObject *params = NULL, *model = NULL, *build = NULL, *args = NULL;
    char msg[6000];
    int k;
    if (!allowed(c, S_INIT, "fmi2ExitInitializationMode")) return fmi2Error;
    gil = py.PyGILState_Ensure();
    params = py.PyDict_New();
    if (!params) goto pyerr;
    for (k = 0; k < c->n; k++) {
        PyObject *v;
        int rc;
        if (c->vars[k].causality != C_PARAMETER) continue;
        v = value_object(c, k);
        if (!v) goto pyerr;
        rc = py.PyDict_SetItem(params, c->vars[k].pyname, v);
        py.Py_DecRef(v);
        if (rc) goto pyerr;
    }
    build = py.PyObject_GetAttrString(c->face, "build");
    if (!build) goto pyerr;
    args = py.PyTuple_New(1);
    if (!args) goto pyerr;
    py.Py_IncRef(params);
    py.PyTuple_SetItem(args, 0, params);
    model = py.PyObject_CallObject(build, args);
    if (!model) {
        int mine = pending_is_component_error(c);
        char e[5000];
        py_error_text(e, sizeof e, !mine);
        snprintf(msg, sizeof msg, "fmi2ExitInitializationMode: initialisation refused: %s", e);
        goto failed;
    }
    if (!set_model(c, model)) goto pyerr;
    model = NULL;
    if (!push_inputs(c)) goto pyerr;
    if (!pull_outputs(c, msg, sizeof msg)) {
        char e[6000];
        snprintf(e, sizeof e, "fmi2ExitInitializationMode: %s", msg);
        strcpy(msg, e);
        goto failed;
    }
    commit_outputs(c);
    journal_rebase(c);
    decref(args);
    decref(build);
    decref(params);
    py.PyGILState_Release(gil);
    c->state = S_STEP_COMPLETE;
    return fmi2OK;
pyerr : {
    char e[5000];
    py_error_text(e, sizeof e, 1);
    snprintf(msg, sizeof msg, "fmi2ExitInitializationMode: %s", e);
}
failed:
    set_model(c, NULL);
    decref(model);
    decref(args);
    decref(build);
    decref(params);
    py.PyGILState_Release(gil);
    return fail(c, "%s", msg);
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    Instance *c = comp;
    if (!allowed(c, S_STEP_COMPLETE | S_STEP_FAILED, "fmi2Terminate")) return fmi2Error;
    c->state = S_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    Instance *c = comp;
    PyGILState_STATE gil;
    if (!allowed(c, A_ANY_LIVE, "fmi2Reset")) return fmi2Error;
    gil = py.PyGILState_Ensure();
    set_model(c, NULL);
    py.PyGILState_Release(gil);
    journal_drop(c);
    c->intact = 0;
    if (!reset_values(c)) return fatal(c, "fmi2Reset: out of memory");
    c->time = c->last_ok = 0.0;
    c->state = S_INSTANTIATED;
    return fmi2OK;
}

/* ------------------------------------------------------------------ get and set */

static fmi2Status bad_vr(Instance *c, const char *call, fmi2ValueReference vr, int want)
{
    if (vr >= (fmi2ValueReference)c->n)
        return fail(c, "%s: value reference %u does not exist (this FMU has 0..%d)", call, vr, c->n - 1);
    return fail(c, "%s: value reference %u is %s, a %s, not a%s %s", call, vr, c->vars[vr].name,
                type_name[c->vars[vr].type], want == T_INTEGER ? "n" : "", type_name[want]);
}

#define GET_PROLOGUE(NAME, T)                                                                \
    Instance *c = comp;                                                                      \
    size_t k;                                                                                \
    if (!c || c->magic != MAGIC || !(c->state & A_GET)) {                                    \
        allowed(c, A_GET, NAME);                                                             \
        return fmi2Error;                                                                    \
    }                                                                                        \
    if (nvr && (!vr || !value)) return fail(c, NAME ": NULL array with nvr = %zu", nvr);     \
    for (k = 0; k < nvr; k++)                                                                \
        if (vr[k] >= (fmi2ValueReference)c->n || c->vars[vr[k]].type != T)                   \
            return bad_vr(c, NAME, vr[k], T);

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    GET_PROLOGUE("fmi2GetReal", T_REAL)
    for (k = 0; k < nvr; k++) value[k] = c->r[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    GET_PROLOGUE("fmi2GetInteger", T_INTEGER)
    for (k = 0; k < nvr; k++) value[k] = c->iv[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    GET_PROLOGUE("fmi2GetBoolean", T_BOOLEAN)
    for (k = 0; k < nvr; k++) value[k] = c->iv[vr[k]] ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    GET_PROLOGUE("fmi2GetString", T_STRING)
    for (k = 0; k < nvr; k++) value[k] = c->s[vr[k]] ? c->s[vr[k]] : "";
    return fmi2OK;
}

/* Whether variable vr may be set now (the standard: parameters until the end of initialisation,
 * inputs always; outputs never). */
static fmi2Status settable(Instance *c, const char *call, fmi2ValueReference vr, int want)
{
    const Var *v;
    if (vr >= (fmi2ValueReference)c->n || c->vars[vr].type != want) return bad_vr(c, call, vr, want);
    v = &c->vars[vr];
    if (v->causality == C_OUTPUT)
        return fail(c, "%s: %s (value reference %u) is an output and cannot be set", call, v->name, vr);
    if (v->causality == C_PARAMETER && !(c->state & (S_INSTANTIATED | S_INIT)))
        return fail(c, "%s: parameter %s (value reference %u) is fixed after initialisation (state %s)",
                    call, v->name, vr, state_name(c->state));
    return fmi2OK;
}

#define SET_PROLOGUE(NAME, T)                                                                \
    Instance *c = comp;                                                                      \
    size_t k;                                                                                \
    if (!c || c->magic != MAGIC || !(c->state & A_SET)) {                                    \
        allowed(c, A_SET, NAME);                                                             \
        return fmi2Error;                                                                    \
    }                                                                                        \
    if (nvr && (!vr || !value)) return fail(c, NAME ": NULL array with nvr = %zu", nvr);     \
    for (k = 0; k < nvr; k++) {                                                              \
        if (vr[k] < (fmi2ValueReference)c->n && c->vars[vr[k]].type == T &&                  \
            c->vars[vr[k]].causality == C_INPUT)                                             \
            continue;                                                                        \
        if (settable(c, NAME, vr[k], T) != fmi2OK) return fmi2Error;                         \
    }

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    SET_PROLOGUE("fmi2SetReal", T_REAL)
    for (k = 0; k < nvr; k++) c->r[vr[k]] = value[k];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    SET_PROLOGUE("fmi2SetInteger", T_INTEGER)
    for (k = 0; k < nvr; k++) c->iv[vr[k]] = value[k];
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    SET_PROLOGUE("fmi2SetBoolean", T_BOOLEAN)
    for (k = 0; k < nvr; k++) c->iv[vr[k]] = value[k] ? 1 : 0;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    SET_PROLOGUE("fmi2SetString", T_STRING)
    for (k = 0; k < nvr; k++)
        if (!value[k]) return fail(c, "fmi2SetString: NULL string for %s", c->vars[vr[k]].name);
    for (k = 0; k < nvr; k++) {
        char *copy = strdup(value[k]);
        if (!copy) return fatal(c, "fmi2SetString: out of memory");
        free(c->s[vr[k]]);
        c->s[vr[k]] = copy;
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------ stepping */

/* ``value`` snapped to the nearest multiple of ``h`` when within 1e-6 h of it (masters keep
 * time differently: integer nanoseconds, t += h, t0 + k h); the same operations as
 * hmi_fmu_face.on_grid (round half to even, then n * h). */
static double on_grid(double value, double h)
{
    double n = nearbyint(value / h);
    double g = n * h;
    return fabs(value - g) <= 1e-6 * h ? g : value;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *c = comp;
    PyGILState_STATE gil;
    PyObject *args, *res;
    char msg[6000];
    double hh, tt;
    int k;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(c, S_STEP_COMPLETE, "fmi2DoStep")) return fmi2Error;
    if (!isfinite(t))
        return fail(c, "fmi2DoStep: currentCommunicationPoint = %.17g is not finite", t);
    if (!isfinite(h) || !(h > 0.0))
        return fail(c, "fmi2DoStep: communicationStepSize = %.17g must be positive and finite", h);
    if (h < c->min_step || h > c->max_step)
        return fail(c,
                    "fmi2DoStep: communicationStepSize = %.17g outside [%.17g, %.17g] s, the step sizes "
                    "this FMU accepts (min_step/max_step, resources/hmi_fmu.json)",
                    h, c->min_step, c->max_step);
    for (k = 0; k < c->n_in; k++) {
        int vr = c->in_vr[k];
        const Var *v = &c->vars[vr];
        if (v->type == T_REAL) {
            double x = c->r[vr];
            if (!isfinite(x)) {
                logf_(c, fmi2Discard, "fmi2DoStep: input %s = %.17g must be finite; step refused, state "
                      "unchanged", v->name, x);
                return fmi2Discard;
            }
            if (x < v->min || x > v->max) {
                logf_(c, fmi2Discard, "fmi2DoStep: input %s = %.17g outside its declared range "
                      "[%.17g, %.17g]; step refused, state unchanged", v->name, x, v->min, v->max);
                return fmi2Discard;
            }
        } else if (v->type == T_INTEGER) {
            double x = c->iv[vr];
            if (x < v->min || x > v->max) {
                logf_(c, fmi2Discard, "fmi2DoStep: input %s = %d outside its declared range "
                      "[%.17g, %.17g]; step refused, state unchanged", v->name, c->iv[vr], v->min, v->max);
                return fmi2Discard;
            }
        }
    }
    hh = on_grid(h, c->step_size);
    tt = on_grid(t, hh);
    gil = py.PyGILState_Ensure();
    if (c->has_base && c->jn == c->jcap) journal_rebase(c);
    if (c->has_base) journal_record(c, tt, hh);
    if (!push_inputs(c)) goto pyerr;
    args = py.PyTuple_New(2);
    if (!args) goto pyerr;
    py.PyTuple_SetItem(args, 0, py.PyFloat_FromDouble(tt));
    py.PyTuple_SetItem(args, 1, py.PyFloat_FromDouble(hh));
    res = py.PyObject_CallObject(c->step_fn, args);
    py.Py_DecRef(args);
    if (!res) {
        if (c->own_do_step && pending_is_component_error(c)) {
            /* the component's own do_step refused the step before changing anything */
            py_error_text(msg, sizeof msg, 0);
            py.PyGILState_Release(gil);
            logf_(c, fmi2Discard, "fmi2DoStep at t = %.17g: %s; step refused", t, msg);
            return fmi2Discard;
        }
        /* raised inside step(): the component may be half way; an error, the instance to restore */
        goto pyerr;
    }
    py.Py_DecRef(res);
    if (!pull_outputs(c, msg, sizeof msg)) goto undo;
    py.PyGILState_Release(gil);
    commit_outputs(c);
    if (c->has_base) c->jn++;
    c->time = c->last_ok = t + h;
    return fmi2OK;
pyerr:
    py_error_text(msg, sizeof msg, 1);
undo:
    if (c->has_base) {
        char why[3000];
        int undone = journal_undo(c, why, sizeof why);
        fmi2Status st;
        if (!undone) journal_drop(c);
        py.PyGILState_Release(gil);
        if (!undone)
            return fail(c, "fmi2DoStep at t = %.17g, h = %.17g: %s; undoing the step failed (%s): the "
                        "component's state is no longer valid (restore a saved state with fmi2SetFMUstate, "
                        "or fmi2Reset)", t, h, msg, why);
        st = fail(c, "fmi2DoStep at t = %.17g, h = %.17g: %s; step refused, the component is as before the "
                  "step (fmi2GetFMUstate saves it; fmi2SetFMUstate or fmi2Reset continue)", t, h, msg);
        c->intact = 1;
        return st;
    }
    py.PyGILState_Release(gil);
    return fail(c, "fmi2DoStep at t = %.17g, h = %.17g: %s; the component's state is no longer valid "
                "(restore a saved state with fmi2SetFMUstate, or fmi2Reset)", t, h, msg);
}

fmi2Status fmi2CancelStep(fmi2Component comp)
{
    Instance *c = comp;
    /* the standard allows it in stepInProgress only, which a synchronous doStep never leaves */
    allowed(c, 0, "fmi2CancelStep");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    Instance *c = comp;
    if (!allowed(c, A_STATUS, "fmi2GetStatus")) return fmi2Error;
    if (!value) return fail(c, "fmi2GetStatus: value is NULL");
    if (s == fmi2DoStepStatus) {
        *value = fmi2OK;
        return fmi2OK;
    }
    logf_(c, fmi2Discard, "fmi2GetStatus: status kind %d is not provided (no asynchronous steps)", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *c = comp;
    if (!allowed(c, A_STATUS, "fmi2GetRealStatus")) return fmi2Error;
    if (!value) return fail(c, "fmi2GetRealStatus: value is NULL");
    if (s == fmi2LastSuccessfulTime) {
        *value = c->last_ok;
        return fmi2OK;
    }
    logf_(c, fmi2Discard, "fmi2GetRealStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value)
{
    Instance *c = comp;
    (void)value;
    if (!allowed(c, A_STATUS, "fmi2GetIntegerStatus")) return fmi2Error;
    logf_(c, fmi2Discard, "fmi2GetIntegerStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    Instance *c = comp;
    if (!allowed(c, A_STATUS, "fmi2GetBooleanStatus")) return fmi2Error;
    if (!value) return fail(c, "fmi2GetBooleanStatus: value is NULL");
    if (s == fmi2Terminated) {
        *value = fmi2False; /* the models have no end of their own */
        return fmi2OK;
    }
    logf_(c, fmi2Discard, "fmi2GetBooleanStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    Instance *c = comp;
    (void)value;
    if (!allowed(c, A_STATUS, "fmi2GetStringStatus")) return fmi2Error;
    logf_(c, fmi2Discard, "fmi2GetStringStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}

/* ------------------------------------------------------------------ capabilities not offered */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    Instance *c = comp;
    (void)vr; (void)nvr; (void)order; (void)value;
    if (!allowed(c, S_INSTANTIATED | S_INIT | S_STEP_COMPLETE, "fmi2SetRealInputDerivatives")) return fmi2Error;
    return fail(c, "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs = false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    Instance *c = comp;
    (void)vr; (void)nvr; (void)order; (void)value;
    if (!allowed(c, A_STATUS | S_ERROR, "fmi2GetRealOutputDerivatives")) return fmi2Error;
    return fail(c, "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                        const fmi2ValueReference vKnown[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    Instance *c = comp;
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    if (!allowed(c, A_GET, "fmi2GetDirectionalDerivative")) return fmi2Error;
    return fail(c, "fmi2GetDirectionalDerivative: not supported (providesDirectionalDerivative = false)");
}

/* ------------------------------------------------------------------ FMU state */

static void free_snapshot(Snapshot *s)
{
    if (!s) return;
    free(s->r);
    free(s->iv);
    free_strings(s->s, s->n);
    free(s->blob);
    s->magic = 0;
    free(s);
}

/* Pickle the component (GIL held); 0 with a message on failure. */
static int pickle_model(Instance *c, char **blob, size_t *len, char *msg, size_t n)
{
    PyObject *fn, *args, *res;
    char *data;
    *blob = NULL;
    *len = 0;
    if (!c->model) return 1;
    fn = py.PyObject_GetAttrString(c->face, "save");
    if (!fn) goto pyerr;
    args = py.PyTuple_New(1);
    if (!args) { decref(fn); goto pyerr; }
    py.Py_IncRef(c->model);
    py.PyTuple_SetItem(args, 0, c->model);
    res = py.PyObject_CallObject(fn, args);
    decref(args);
    decref(fn);
    if (!res) goto pyerr;
    data = py.PyBytes_AsString(res);
    if (!data) { decref(res); goto pyerr; }
    *len = (size_t)py.PyBytes_Size(res);
    *blob = malloc(*len ? *len : 1);
    if (!*blob) {
        decref(res);
        snprintf(msg, n, "out of memory");
        return 0;
    }
    memcpy(*blob, data, *len);
    decref(res);
    return 1;
pyerr:
    py_error_text(msg, n, 1);
    return 0;
}

/* A new component from a pickle (GIL held); NULL with a message on failure. */
static PyObject *unpickle_model(Instance *c, const char *blob, size_t len, char *msg, size_t n)
{
    PyObject *fn, *args, *res = NULL, *bytes;
    fn = py.PyObject_GetAttrString(c->face, "load");
    bytes = py.PyBytes_FromStringAndSize(blob, (Py_ssize_t)len);
    args = py.PyTuple_New(1);
    if (fn && bytes && args) {
        py.PyTuple_SetItem(args, 0, bytes);
        bytes = NULL;
        res = py.PyObject_CallObject(fn, args);
    }
    decref(fn);
    decref(bytes);
    decref(args);
    if (!res) py_error_text(msg, n, 1);
    return res;
}

static Snapshot *new_snapshot(int n)
{
    Snapshot *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->magic = SNAP_MAGIC;
    s->n = n;
    s->r = calloc(n, sizeof *s->r);
    s->iv = calloc(n, sizeof *s->iv);
    s->s = calloc(n, sizeof *s->s);
    if (!s->r || !s->iv || !s->s) {
        free_snapshot(s);
        return NULL;
    }
    return s;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    Instance *c = comp;
    Snapshot *s;
    char msg[5000];
    int k, ok;
    PyGILState_STATE gil;
    if (!allowed(c, A_STATE, "fmi2GetFMUstate")) return fmi2Error;
    if (!state) return fail(c, "fmi2GetFMUstate: FMUstate is NULL");
    if (c->state == S_ERROR && !c->intact)
        return fail(c, "fmi2GetFMUstate: the instance is in state error; its state is not worth saving");
    s = new_snapshot(c->n);
    if (!s) return fatal(c, "fmi2GetFMUstate: out of memory");
    s->state = c->state == S_ERROR ? S_STEP_COMPLETE : c->state; /* intact: as before the refused step */
    s->time = c->time;
    s->last_ok = c->last_ok;
    memcpy(s->r, c->r, c->n * sizeof *s->r);
    memcpy(s->iv, c->iv, c->n * sizeof *s->iv);
    for (k = 0; k < c->n; k++)
        if (c->s[k] && !(s->s[k] = strdup(c->s[k]))) {
            free_snapshot(s);
            return fatal(c, "fmi2GetFMUstate: out of memory");
        }
    gil = py.PyGILState_Ensure();
    ok = pickle_model(c, &s->blob, &s->blob_len, msg, sizeof msg);
    py.PyGILState_Release(gil);
    if (!ok) {
        free_snapshot(s);
        return fail(c, "fmi2GetFMUstate: the component cannot be saved: %s", msg);
    }
    if (*state) {
        Snapshot *old = *state;
        if (old->magic == SNAP_MAGIC) free_snapshot(old);
    }
    *state = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state)
{
    Instance *c = comp;
    Snapshot *s = state;
    PyObject *model = NULL;
    char msg[5000];
    int k;
    PyGILState_STATE gil;
    if (!allowed(c, A_STATE, "fmi2SetFMUstate")) return fmi2Error;
    if (!s || s->magic != SNAP_MAGIC || s->n != c->n)
        return fail(c, "fmi2SetFMUstate: not an FMU state of this FMU");
    gil = py.PyGILState_Ensure();
    if (s->blob) {
        model = unpickle_model(c, s->blob, s->blob_len, msg, sizeof msg);
        if (!model) {
            py.PyGILState_Release(gil);
            return fail(c, "fmi2SetFMUstate: the component cannot be restored: %s", msg);
        }
    }
    if (!set_model(c, model)) {
        py_error_text(msg, sizeof msg, 1);
        set_model(c, NULL);
        py.PyGILState_Release(gil);
        return fail(c, "fmi2SetFMUstate: %s", msg);
    }
    py.PyGILState_Release(gil);
    memcpy(c->r, s->r, c->n * sizeof *c->r);
    memcpy(c->iv, s->iv, c->n * sizeof *c->iv);
    for (k = 0; k < c->n; k++) {
        free(c->s[k]);
        c->s[k] = s->s[k] ? strdup(s->s[k]) : NULL;
    }
    c->time = s->time;
    c->last_ok = s->last_ok;
    c->state = s->state;
    c->intact = 0;
    journal_drop(c);
    if (s->blob && c->model) { /* the restored component is the journal's new base */
        char *blob = malloc(s->blob_len ? s->blob_len : 1);
        if (blob) {
            memcpy(blob, s->blob, s->blob_len);
            journal_take_base(c, blob, s->blob_len);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    Instance *c = comp;
    if (!allowed(c, A_STATE, "fmi2FreeFMUstate")) return fmi2Error;
    if (!state) return fail(c, "fmi2FreeFMUstate: FMUstate is NULL");
    if (*state) {
        Snapshot *s = *state;
        if (s->magic != SNAP_MAGIC) return fail(c, "fmi2FreeFMUstate: not an FMU state of this FMU");
        free_snapshot(s);
        *state = NULL;
    }
    return fmi2OK;
}

/* Serialised form (little-endian host layout, x86_64):
 *   "HMIFMUS1" | u32 guid length | guid | u32 n | u32 state | f64 time | f64 last_ok |
 *   f64 r[n] | i32 iv[n] | per String variable: u32 length, bytes | u64 pickle length | pickle */
static size_t serial_size(Instance *c, const Snapshot *s)
{
    size_t size = 8 + 4 + strlen(c->guid) + 4 + 4 + 8 + 8 + (size_t)c->n * (8 + 4) + 8 + s->blob_len;
    int k;
    for (k = 0; k < c->n; k++)
        if (c->vars[k].type == T_STRING) size += 4 + (s->s[k] ? strlen(s->s[k]) : 0);
    return size;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size)
{
    Instance *c = comp;
    Snapshot *s = state;
    if (!allowed(c, A_STATE, "fmi2SerializedFMUstateSize")) return fmi2Error;
    if (!size) return fail(c, "fmi2SerializedFMUstateSize: size is NULL");
    if (!s || s->magic != SNAP_MAGIC || s->n != c->n)
        return fail(c, "fmi2SerializedFMUstateSize: not an FMU state of this FMU");
    *size = serial_size(c, s);
    return fmi2OK;
}

#define PUT(ptr, len) (memcpy(out, (ptr), (len)), out += (len))

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    Instance *c = comp;
    Snapshot *s = state;
    char *out = bytes;
    uint32_t u;
    uint64_t len;
    int32_t st;
    int k;
    if (!allowed(c, A_STATE, "fmi2SerializeFMUstate")) return fmi2Error;
    if (!s || s->magic != SNAP_MAGIC || s->n != c->n)
        return fail(c, "fmi2SerializeFMUstate: not an FMU state of this FMU");
    if (!bytes || size < serial_size(c, s))
        return fail(c, "fmi2SerializeFMUstate: buffer of %zu bytes, %zu needed", size, serial_size(c, s));
    PUT(SER_MAGIC, 8);
    u = (uint32_t)strlen(c->guid);
    PUT(&u, 4);
    PUT(c->guid, u);
    u = (uint32_t)c->n;
    PUT(&u, 4);
    st = (int32_t)s->state;
    PUT(&st, 4);
    PUT(&s->time, 8);
    PUT(&s->last_ok, 8);
    PUT(s->r, (size_t)c->n * 8);
    PUT(s->iv, (size_t)c->n * 4);
    for (k = 0; k < c->n; k++)
        if (c->vars[k].type == T_STRING) {
            u = (uint32_t)(s->s[k] ? strlen(s->s[k]) : 0);
            PUT(&u, 4);
            if (u) PUT(s->s[k], u);
        }
    len = s->blob_len;
    PUT(&len, 8);
    if (len) PUT(s->blob, len);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state)
{
    Instance *c = comp;
    const char *in = bytes, *end = bytes + size;
    Snapshot *s;
    uint32_t u;
    uint64_t len;
    int32_t st;
    int k;
#define TAKE(ptr, n)                                                                         \
    do {                                                                                     \
        if ((size_t)(end - in) < (size_t)(n)) goto truncated;                                \
        memcpy((ptr), in, (n));                                                              \
        in += (n);                                                                           \
    } while (0)
    if (!allowed(c, A_STATE, "fmi2DeSerializeFMUstate")) return fmi2Error;
    if (!state) return fail(c, "fmi2DeSerializeFMUstate: FMUstate is NULL");
    if (!bytes || size < 8 || memcmp(bytes, SER_MAGIC, 8) != 0)
        return fail(c, "fmi2DeSerializeFMUstate: not a serialised state of this FMU kind (%zu bytes)", size);
    in += 8;
    s = new_snapshot(c->n);
    if (!s) return fatal(c, "fmi2DeSerializeFMUstate: out of memory");
    TAKE(&u, 4);
    if (u != strlen(c->guid) || (size_t)(end - in) < u || memcmp(in, c->guid, u) != 0) {
        free_snapshot(s);
        return fail(c, "fmi2DeSerializeFMUstate: the state was saved by another FMU (GUID differs from %s)",
                    c->guid);
    }
    in += u;
    TAKE(&u, 4);
    if ((int)u != c->n) goto truncated;
    TAKE(&st, 4);
    if (st != S_INSTANTIATED && st != S_INIT && st != S_STEP_COMPLETE && st != S_STEP_FAILED &&
        st != S_TERMINATED)
        goto truncated;
    s->state = (State)st;
    TAKE(&s->time, 8);
    TAKE(&s->last_ok, 8);
    TAKE(s->r, (size_t)c->n * 8);
    TAKE(s->iv, (size_t)c->n * 4);
    for (k = 0; k < c->n; k++)
        if (c->vars[k].type == T_STRING) {
            TAKE(&u, 4);
            if ((size_t)(end - in) < u) goto truncated;
            s->s[k] = malloc(u + 1);
            if (!s->s[k]) {
                free_snapshot(s);
                return fatal(c, "fmi2DeSerializeFMUstate: out of memory");
            }
            memcpy(s->s[k], in, u);
            s->s[k][u] = 0;
            in += u;
        }
    TAKE(&len, 8);
    if ((uint64_t)(end - in) != len) goto truncated;
    if (len) {
        s->blob = malloc(len);
        if (!s->blob) {
            free_snapshot(s);
            return fatal(c, "fmi2DeSerializeFMUstate: out of memory");
        }
        memcpy(s->blob, in, len);
        s->blob_len = len;
    } else if (s->state != S_INSTANTIATED && s->state != S_INIT) {
        goto truncated;
    }
    if (*state) {
        Snapshot *old = *state;
        if (old->magic == SNAP_MAGIC) free_snapshot(old);
    }
    *state = s;
    return fmi2OK;
truncated:
    free_snapshot(s);
    return fail(c, "fmi2DeSerializeFMUstate: the serialised state is truncated or corrupt (%zu bytes)", size);
#undef TAKE
}
