/*
 * A vendor's walking user, written from docs/vendor-contract.md and docs/signals.md alone:
 * an FMI 2.0 co-simulation FMU in plain C99 against the FMI 2.0 headers that fmpy ships.
 *
 * The user walks the S1 circle (centre c, radius R, start angle phi0, sense `direction`) with a
 * raised-cosine speed profile: stands t_stand0, accelerates over t_acc to v_walk, cruises, and
 * decelerates over t_acc to stop after path_length.  The hand goal is hand_reach ahead of the head
 * along the heading; the hand pushes the handle through the arm impedance
 *     F_U = K_arm (x_hand_goal - x_E) + D_arm (v_hand_goal - v_E),  |F_U| <= F_U_max,
 * with the handle state held during the step (no direct feed-through).  The tracker is perfect:
 * x_head_meas = x_head, head_valid always true.
 *
 * Contract points shown here (see docs/vendor-contract.md):
 *  - the end time of a step is snapped to the step grid (t + h within 1e-6 h0 of k h0 -> k h0),
 *    so every master (k h, integer nanoseconds, t += h) drives the model with the same doubles;
 *  - outputs at t = 0 depend on the parameters only (the hand holds the handle at the goal);
 *  - an invalid parameter is refused at fmi2ExitInitializationMode with fmi2Error and a message
 *    naming it; a non-finite input is refused by fmi2DoStep with fmi2Discard, state untouched;
 *  - log messages use printf-style arguments, as the FMI logger allows.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define GUID "{7c3b1f52-8a0e-4d5b-9c61-2f7e0a4b9d13}"
#define H0 0.001 /* DefaultExperiment stepSize: the grid the step end is snapped to */

enum { R_, CX, CY, PHI0, LEN, VW, TACC, TSTAND, REACH, K_ARM, D_ARM, FMAX, HELD, /* parameters */
       XEX, XEY, VEX, VEY,                                                        /* inputs */
       XHX, XHY, XMX, XMY, XGX, XGY, VGX, VGY, FUX, FUY, SW, PSI, PSID, VNOW, EH,  /* outputs */
       NR };
enum { DIR, NI };
enum { VALID, DONE, HELDB, NB };

static const char *RNAMES[NR] = {
    "R", "c_x", "c_y", "phi0", "path_length", "v_walk", "t_acc", "t_stand0", "hand_reach", "K_arm", "D_arm",
    "F_U_max", "held_back_dist", "x_E_x", "x_E_y", "v_E_x", "v_E_y", "x_head_x", "x_head_y", "x_head_meas_x",
    "x_head_meas_y", "x_hand_goal_x", "x_hand_goal_y", "v_hand_goal_x", "v_hand_goal_y", "F_U_x", "F_U_y",
    "s_walked", "psi", "psi_dot", "v_walk_now", "e_hand"};
/* parameter ranges, as declared in modelDescription.xml */
static const double PMIN[XEX] = {0.2, 0.0, 0.0, -6.283185307179586, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.001};
static const double PMAX[XEX] = {2.0, 4.0, 4.0, 6.283185307179586, 1000.0, 2.5, 60.0, 3600.0, 1.0, 5000.0, 500.0,
                                 500.0, 2.0};
static const double START[XEX + 4] = {1.5, 2.0, 2.0, -1.5707963267948966, 20.0, 0.8, 2.0, 1.0, 0.45, 200.0,
                                      20.0, 60.0, 0.15, 2.45, 0.5, 0.0, 0.0};

typedef enum { INSTANTIATED, INIT_MODE, STEPPING, TERMINATED, FAILED } Phase;

typedef struct {
    fmi2Real r[NR];
    fmi2Integer i[NI];
    fmi2Boolean b[NB];
    Phase phase;
    fmi2Real time;
    char *name;
    const fmi2CallbackFunctions *cb;
    fmi2Boolean logging;
} User;

static void logf_(User *u, fmi2Status status, const char *category, const char *fmt, ...) {
    /* the message is formatted by the master's logger: pass the format and its arguments on */
    if (!u->cb || !u->cb->logger) return;
    if (!u->logging && status == fmi2OK) return;
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    u->cb->logger(u->cb->componentEnvironment, u->name, status, category, "%s", buf);
}

/* distance walked and speed at time t (raised-cosine ramps of length t_acc) */
static void profile(const User *u, double t, double *s, double *v, int *done) {
    const double *p = u->r;
    double vw = p[VW], ta = p[TACC], L = p[LEN], t0 = p[TSTAND];
    double ramp = vw * ta / 2.0;                 /* distance of one ramp */
    double cruise = vw > 0.0 ? (L - 2.0 * ramp) / vw : 0.0;
    double t1 = t0 + ta, t2 = t1 + cruise, t3 = t2 + ta;
    *done = vw > 0.0 ? t >= t3 : 0;
    if (t <= t0 || vw == 0.0) { *s = 0.0; *v = 0.0; return; }
    if (t < t1) {
        double x = (t - t0) / ta;
        *v = vw * (1.0 - cos(M_PI * x)) / 2.0;
        *s = vw * ta * (x - sin(M_PI * x) / M_PI) / 2.0;
    } else if (t < t2) {
        *v = vw;
        *s = ramp + vw * (t - t1);
    } else if (t < t3) {
        double x = (t - t2) / ta;
        *v = vw * (1.0 + cos(M_PI * x)) / 2.0;
        *s = ramp + vw * cruise + vw * ta * (x + sin(M_PI * x) / M_PI) / 2.0;
    } else {
        *v = 0.0;
        *s = L;
    }
}

/* the walk at time t; the arm force from the handle state (ex, ey, evx, evy) */
static void outputs_at(User *u, double t, double ex, double ey, double evx, double evy) {
    double *r = u->r, s, v;
    int done;
    profile(u, t, &s, &v, &done);
    double dir = (double)u->i[DIR];
    double phi = r[PHI0] + dir * s / r[R_];
    double psi = phi + dir * M_PI / 2.0, psid = dir * v / r[R_];
    double c = cos(psi), sn = sin(psi), a = r[REACH];
    r[XHX] = r[CX] + r[R_] * cos(phi);
    r[XHY] = r[CY] + r[R_] * sin(phi);
    r[XMX] = r[XHX];
    r[XMY] = r[XHY];
    r[XGX] = r[XHX] + a * c;
    r[XGY] = r[XHY] + a * sn;
    r[VGX] = v * c - psid * a * sn;
    r[VGY] = v * sn + psid * a * c;
    r[SW] = s;
    r[PSI] = psi;
    r[PSID] = psid;
    r[VNOW] = v;
    double ux = r[XGX] - ex, uy = r[XGY] - ey;
    double fx = r[K_ARM] * ux + r[D_ARM] * (r[VGX] - evx);
    double fy = r[K_ARM] * uy + r[D_ARM] * (r[VGY] - evy);
    double n = hypot(fx, fy);
    if (n > r[FMAX] && n > 0.0) { fx *= r[FMAX] / n; fy *= r[FMAX] / n; }
    r[FUX] = fx;
    r[FUY] = fy;
    r[EH] = hypot(ux, uy);
    u->b[VALID] = fmi2True;
    u->b[DONE] = done ? fmi2True : fmi2False;
    u->b[HELDB] = r[EH] > r[HELD] ? fmi2True : fmi2False;
}

static fmi2Status refuse(User *u, fmi2Status status, const char *call, const char *why) {
    if (!u) return fmi2Error;
    logf_(u, status, status == fmi2Discard ? "logStatusDiscard" : "logStatusError", "%s: %s", call, why);
    return status;
}

static int check(User *u, fmi2Component c, const char *call) {
    (void)call;
    return c != NULL && u->phase != FAILED;
}

/* ---------------------------------------------------------------- FMI 2.0 */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)resources;
    (void)visible;
    if (!cb || !cb->allocateMemory || !cb->freeMemory) return NULL;
    User *u = cb->allocateMemory(1, sizeof(User));
    if (!u) return NULL;
    u->cb = cb;
    u->logging = logging;
    u->name = cb->allocateMemory(strlen(name ? name : "") + 1, 1);
    if (!u->name) { cb->freeMemory(u); return NULL; }
    strcpy(u->name, name ? name : "");
    if (type != fmi2CoSimulation || !guid || strcmp(guid, GUID) != 0) {
        logf_(u, fmi2Error, "logStatusError", "fmi2Instantiate: %s", type != fmi2CoSimulation
              ? "only co-simulation is supported" : "the GUID does not match modelDescription.xml");
        cb->freeMemory(u->name);
        cb->freeMemory(u);
        return NULL;
    }
    memcpy(u->r, START, sizeof START);
    u->i[DIR] = 1;
    u->phase = INSTANTIATED;
    return u;
}

void fmi2FreeInstance(fmi2Component c) {
    User *u = c;
    if (!u) return;
    const fmi2CallbackFunctions *cb = u->cb;
    cb->freeMemory(u->name);
    cb->freeMemory(u);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)n;
    (void)cats;
    if (!c) return fmi2Error;
    ((User *)c)->logging = on;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean stopDefined, fmi2Real stop) {
    User *u = c;
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    if (!check(u, c, "fmi2SetupExperiment")) return fmi2Error;
    if (u->phase != INSTANTIATED) return refuse(u, fmi2Error, "fmi2SetupExperiment", "not after initialisation");
    if (t0 != 0.0) return refuse(u, fmi2Error, "fmi2SetupExperiment", "the walk starts at t = 0");
    u->time = t0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    User *u = c;
    if (!check(u, c, "fmi2EnterInitializationMode")) return fmi2Error;
    if (u->phase != INSTANTIATED) return refuse(u, fmi2Error, "fmi2EnterInitializationMode", "wrong state");
    u->phase = INIT_MODE;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    User *u = c;
    if (!check(u, c, "fmi2ExitInitializationMode")) return fmi2Error;
    if (u->phase != INIT_MODE) return refuse(u, fmi2Error, "fmi2ExitInitializationMode", "wrong state");
    for (int k = 0; k < XEX; k++) {
        double x = u->r[k];
        if (!(x >= PMIN[k] && x <= PMAX[k])) {
            logf_(u, fmi2Error, "logStatusError", "parameter %s = %g is outside [%g, %g]", RNAMES[k], x, PMIN[k],
                  PMAX[k]);
            return fmi2Error;
        }
    }
    if (u->i[DIR] != 1 && u->i[DIR] != -1) {
        logf_(u, fmi2Error, "logStatusError", "parameter direction = %d must be +1 or -1", (int)u->i[DIR]);
        return fmi2Error;
    }
    if (u->r[LEN] < u->r[VW] * u->r[TACC]) {
        logf_(u, fmi2Error, "logStatusError", "parameter path_length = %g is shorter than the two ramps "
              "v_walk * t_acc = %g", u->r[LEN], u->r[VW] * u->r[TACC]);
        return fmi2Error;
    }
    /* t = 0: the hand holds the handle at the goal, at rest; the inputs set so far are start values */
    outputs_at(u, 0.0, 0.0, 0.0, 0.0, 0.0);
    outputs_at(u, 0.0, u->r[XGX], u->r[XGY], 0.0, 0.0);
    u->phase = STEPPING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    User *u = c;
    if (!c) return fmi2Error;
    u->phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    User *u = c;
    if (!c) return fmi2Error;
    memcpy(u->r, START, sizeof START);
    memset(u->r + XEX + 4, 0, sizeof(double) * (NR - XEX - 4));
    u->i[DIR] = 1;
    u->phase = INSTANTIATED;
    u->time = 0.0;
    return fmi2OK;
}

static fmi2Status vr_ok(User *u, const fmi2ValueReference vr[], size_t n, unsigned lim, const char *call) {
    for (size_t k = 0; k < n; k++)
        if (vr[k] >= lim) {
            logf_(u, fmi2Error, "logStatusError", "%s: no variable with value reference %u", call, vr[k]);
            return fmi2Error;
        }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    User *u = c;
    if (!c || vr_ok(u, vr, n, NR, "fmi2GetReal")) return fmi2Error;
    for (size_t k = 0; k < n; k++) v[k] = u->r[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    User *u = c;
    if (!c || vr_ok(u, vr, n, NI, "fmi2GetInteger")) return fmi2Error;
    for (size_t k = 0; k < n; k++) v[k] = u->i[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    User *u = c;
    if (!c || vr_ok(u, vr, n, NB, "fmi2GetBoolean")) return fmi2Error;
    for (size_t k = 0; k < n; k++) v[k] = u->b[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)vr; (void)v;
    return n == 0 && c ? fmi2OK : refuse(c, fmi2Error, "fmi2GetString", "the FMU has no String variable");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    User *u = c;
    if (!check(u, c, "fmi2SetReal") || vr_ok(u, vr, n, NR, "fmi2SetReal")) return fmi2Error;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= XHX) return refuse(u, fmi2Error, "fmi2SetReal", "an output cannot be set");
        if (vr[k] < XEX && u->phase == STEPPING) {
            logf_(u, fmi2Error, "logStatusError", "fmi2SetReal: parameter %s is fixed after initialisation",
                  RNAMES[vr[k]]);
            return fmi2Error;
        }
    }
    for (size_t k = 0; k < n; k++) u->r[vr[k]] = v[k];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    User *u = c;
    if (!check(u, c, "fmi2SetInteger") || vr_ok(u, vr, n, NI, "fmi2SetInteger")) return fmi2Error;
    if (n && u->phase == STEPPING) return refuse(u, fmi2Error, "fmi2SetInteger", "direction is fixed after initialisation");
    for (size_t k = 0; k < n; k++) u->i[vr[k]] = v[k];
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)vr; (void)v;
    return n == 0 && c ? fmi2OK : refuse(c, fmi2Error, "fmi2SetBoolean", "the FMU has no Boolean input or parameter");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)vr; (void)v;
    return n == 0 && c ? fmi2OK : refuse(c, fmi2Error, "fmi2SetString", "the FMU has no String variable");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    User *u = c;
    (void)noSetPrior;
    if (!check(u, c, "fmi2DoStep")) return fmi2Error;
    if (u->phase != STEPPING) return refuse(u, fmi2Error, "fmi2DoStep", "called before initialisation");
    if (!(h > 0.0) || !isfinite(h) || !isfinite(t)) {
        logf_(u, fmi2Error, "logStatusError", "fmi2DoStep: t = %g, h = %g is not a step forward", t, h);
        return fmi2Error;
    }
    for (int k = XEX; k <= VEY; k++)
        if (!isfinite(u->r[k])) {
            logf_(u, fmi2Discard, "logStatusDiscard", "input %s = %g is not finite: step at t = %g refused",
                  RNAMES[k], u->r[k], t);
            return fmi2Discard;
        }
    /* the step-grid rule: snap the end of the step to the grid of the DefaultExperiment step */
    double t1 = t + h, k = round(t1 / H0);
    if (fabs(t1 - k * H0) <= 1e-6 * H0) t1 = k * H0;
#ifdef REFUSE_AFTER /* test builds only: what does a master do with a refused step? */
    if (t1 > REFUSE_AFTER) {
        logf_(u, REFUSE_STATUS, "logStatusDiscard", "test build: step to t = %g refused", t1);
        return REFUSE_STATUS;
    }
#endif
    outputs_at(u, t1, u->r[XEX], u->r[XEY], u->r[VEX], u->r[VEY]);
    u->time = t1;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) {
    (void)s;
    if (!c) return fmi2Error;
    *v = fmi2OK;
    return fmi2OK;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (!c || s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = ((User *)c)->time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    if (!c || s != fmi2Terminated) return fmi2Discard;
    *v = ((User *)c)->b[DONE];
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}

/* not supported (canGetAndSetFMUstate, canSerializeFMUstate, providesDirectionalDerivative false) */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return refuse(c, fmi2Error, "fmi2GetFMUstate", "not supported"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; return refuse(c, fmi2Error, "fmi2SetFMUstate", "not supported"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return refuse(c, fmi2Error, "fmi2FreeFMUstate", "not supported"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)s; (void)n;
    return refuse(c, fmi2Error, "fmi2SerializedFMUstateSize", "not supported");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s; (void)b; (void)n;
    return refuse(c, fmi2Error, "fmi2SerializeFMUstate", "not supported");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    (void)s; (void)b; (void)n;
    return refuse(c, fmi2Error, "fmi2DeSerializeFMUstate", "not supported");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return refuse(c, fmi2Error, "fmi2GetDirectionalDerivative", "not supported");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer o[], const fmi2Real v[]) {
    (void)vr; (void)n; (void)o; (void)v;
    return refuse(c, fmi2Error, "fmi2SetRealInputDerivatives", "not supported");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer o[], fmi2Real v[]) {
    (void)vr; (void)n; (void)o; (void)v;
    return refuse(c, fmi2Error, "fmi2GetRealOutputDerivatives", "not supported");
}
