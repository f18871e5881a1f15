/* An FMI 3.0 Co-Simulation FMU whose arrays a structural parameter sizes, for cosim's Configuration
   Mode tests: `n` (UInt64, 1 to 8, default 2) sizes the gains `k`, the inputs `u` and the outputs
   `y`, which integrate y[i]' = scale * k[i] * u[i]; `total` is their sum. `scale` (Float64) is a
   structural parameter that sizes nothing. Structural parameters are taken in Configuration Mode
   only, and every array is read and written whole, with exactly n values: a call that breaks either
   is an error. Unset elements hold k[i] = i + 1 and u[i] = 2^-(i + 1) (1-based i). */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "unused3.h"

typedef int Status;
enum { OK = 0, ERROR = 3 };
enum { TIME = 0, N = 1, K = 2, U = 3, Y = 4, TOTAL = 5, SCALE = 6 };
enum { INSTANTIATED, CONFIGURATION, INITIALIZATION, STEP };
#define MAX 8

typedef void (*LogMessage)(void *, Status, const char *, const char *);

typedef struct {
    int mode;
    uint64_t n;
    double time, scale, k[MAX], u[MAX], y[MAX];
    void *env;
    LogMessage log;
} Model;

static Status fail(void *i, const char *why) {
    Model *m = i;
    if (m && m->log) m->log(m->env, ERROR, "logStatusError", why);
    return ERROR;
}

static void defaults(Model *m) {
    m->mode = INSTANTIATED;
    m->n = 2;
    m->time = 0;
    m->scale = 1;
    double half = 1;
    for (int i = 0; i < MAX; i++) {
        half /= 2;
        m->k[i] = i + 1;
        m->u[i] = half;
        m->y[i] = 0;
    }
}

void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources, bool visible,
                                   bool logging, bool event_mode_used, bool early_return_allowed,
                                   const uint32_t required[], size_t n_required, void *env, LogMessage log,
                                   void *intermediate_update) {
    (void)name; (void)resources; (void)visible; (void)logging; (void)required; (void)intermediate_update;
    (void)early_return_allowed;
    if (strcmp(token, "{resizable}") != 0 || n_required != 0 || event_mode_used) return NULL;
    Model *m = calloc(1, sizeof *m);
    defaults(m);
    m->env = env;
    m->log = log;
    return m;
}

void fmi3FreeInstance(void *i) { free(i); }

Status fmi3EnterConfigurationMode(void *i) {
    Model *m = i;
    if (m->mode != INSTANTIATED) return fail(m, "fmi3EnterConfigurationMode out of place");
    m->mode = CONFIGURATION;
    return OK;
}

Status fmi3ExitConfigurationMode(void *i) {
    Model *m = i;
    if (m->mode != CONFIGURATION) return fail(m, "fmi3ExitConfigurationMode out of place");
    m->mode = INSTANTIATED;
    return OK;
}

Status fmi3EnterInitializationMode(void *i, bool tol_defined, double tol, double start, bool stop_defined,
                                   double stop) {
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    Model *m = i;
    if (m->mode != INSTANTIATED) return fail(m, "fmi3EnterInitializationMode out of place");
    m->mode = INITIALIZATION;
    m->time = start;
    return OK;
}

Status fmi3ExitInitializationMode(void *i) {
    Model *m = i;
    if (m->mode != INITIALIZATION) return fail(m, "fmi3ExitInitializationMode out of place");
    m->mode = STEP;
    return OK;
}

Status fmi3DoStep(void *i, double current, double h, bool no_set_prior, bool *event, bool *terminate, bool *early,
                  double *last) {
    Model *m = i;
    (void)no_set_prior;
    if (m->mode != STEP) return fail(m, "fmi3DoStep out of place");
    double d = current > m->time ? current - m->time : m->time - current;
    if (!(h > 0) || d > 1e-12 * (m->time > 1 ? m->time : 1)) return fail(m, "fmi3DoStep does not start where the last ended");
    for (uint64_t k = 0; k < m->n; k++) m->y[k] += m->scale * m->k[k] * m->u[k] * h;
    m->time = current + h;
    *event = *terminate = *early = false;
    *last = m->time;
    return OK;
}

/* The values behind one value reference: its place and count, or NULL where it has none. */
static double *values_of(Model *m, uint32_t vr, size_t *count, double *total) {
    *count = vr == K || vr == U || vr == Y ? (size_t)m->n : 1;
    switch (vr) {
    case TIME: return &m->time;
    case K: return m->k;
    case U: return m->u;
    case Y: return m->y;
    case SCALE: return &m->scale;
    case TOTAL:
        *total = 0;
        for (uint64_t k = 0; k < m->n; k++) *total += m->y[k];
        return total;
    default: return NULL;
    }
}

static Status float64s(Model *m, const uint32_t vr[], size_t n, double v[], size_t nv, bool set) {
    size_t at = 0;
    double total;
    for (size_t j = 0; j < n; j++) {
        size_t count;
        double *p = values_of(m, vr[j], &count, &total);
        if (!p) return fail(m, "fmi3Get/SetFloat64: unknown value reference");
        if (at + count > nv) return fail(m, "fmi3Get/SetFloat64: fewer values than the arrays have elements");
        if (set) {
            bool structural = vr[j] == SCALE, in_configuration = m->mode == CONFIGURATION;
            if (structural != in_configuration) return fail(m, "fmi3SetFloat64: scale only, and only in Configuration Mode");
            if (vr[j] == TIME || vr[j] == Y || vr[j] == TOTAL) return fail(m, "fmi3SetFloat64: not settable");
            if (vr[j] == K && m->mode > INITIALIZATION) return fail(m, "fmi3SetFloat64: k is fixed after initialization");
            memcpy(p, v + at, count * sizeof *v);
        } else {
            memcpy(v + at, p, count * sizeof *v);
        }
        at += count;
    }
    return at == nv ? OK : fail(m, "fmi3Get/SetFloat64: more values than the arrays have elements");
}

Status fmi3GetFloat64(void *i, const uint32_t vr[], size_t n, double v[], size_t nv) {
    return float64s(i, vr, n, v, nv, false);
}

Status fmi3SetFloat64(void *i, const uint32_t vr[], size_t n, const double v[], size_t nv) {
    return float64s(i, vr, n, (double *)v, nv, true);
}

Status fmi3GetUInt64(void *i, const uint32_t vr[], size_t n, uint64_t v[], size_t nv) {
    Model *m = i;
    if (nv != n) return fail(m, "fmi3GetUInt64: one value per value reference");
    for (size_t j = 0; j < n; j++) {
        if (vr[j] != N) return fail(m, "fmi3GetUInt64: unknown value reference");
        v[j] = m->n;
    }
    return OK;
}

Status fmi3SetUInt64(void *i, const uint32_t vr[], size_t n, const uint64_t v[], size_t nv) {
    Model *m = i;
    if (nv != n) return fail(m, "fmi3SetUInt64: one value per value reference");
    for (size_t j = 0; j < n; j++) {
        if (vr[j] != N) return fail(m, "fmi3SetUInt64: unknown value reference");
        if (m->mode != CONFIGURATION) return fail(m, "fmi3SetUInt64: n is set in Configuration Mode only");
        if (v[j] < 1 || v[j] > MAX) return fail(m, "fmi3SetUInt64: n must be 1 to 8");
        m->n = v[j];
    }
    return OK;
}

Status fmi3Terminate(void *i) { (void)i; return OK; }

Status fmi3Reset(void *i) {
    defaults(i);
    return OK;
}

/* Getters and setters of the types this model has none of. */
EMPTY_BUT_FLOAT64_AND_INT32
EMPTY(fmi3GetInt32, int32_t)
EMPTY(fmi3SetInt32, const int32_t)
EMPTY(fmi3GetUInt32, uint32_t)
EMPTY(fmi3SetUInt32, const uint32_t)

/* The rest of the standard's functions, for importers that load every one (FMPy). */
const char *fmi3GetVersion(void) { return "3.0"; }
void *fmi3InstantiateModelExchange(void) { return NULL; }
void *fmi3InstantiateScheduledExecution(void) { return NULL; }
EMPTY(fmi3GetBinary, size_t)
EMPTY(fmi3SetBinary, const size_t)
EMPTY(fmi3GetClock, bool)
EMPTY(fmi3SetClock, const bool)
REFUSED(fmi3ActivateModelPartition)
REFUSED(fmi3CompletedIntegratorStep)
REFUSED(fmi3DeserializeFMUState)
REFUSED(fmi3EnterContinuousTimeMode)
REFUSED(fmi3EnterEventMode)
REFUSED(fmi3EnterStepMode)
REFUSED(fmi3EvaluateDiscreteStates)
REFUSED(fmi3FreeFMUState)
REFUSED(fmi3GetAdjointDerivative)
REFUSED(fmi3GetContinuousStateDerivatives)
REFUSED(fmi3GetContinuousStates)
REFUSED(fmi3GetDirectionalDerivative)
REFUSED(fmi3GetEventIndicators)
REFUSED(fmi3GetFMUState)
REFUSED(fmi3GetIntervalDecimal)
REFUSED(fmi3GetIntervalFraction)
REFUSED(fmi3GetNominalsOfContinuousStates)
REFUSED(fmi3GetNumberOfContinuousStates)
REFUSED(fmi3GetNumberOfEventIndicators)
REFUSED(fmi3GetNumberOfVariableDependencies)
REFUSED(fmi3GetOutputDerivatives)
REFUSED(fmi3GetShiftDecimal)
REFUSED(fmi3GetShiftFraction)
REFUSED(fmi3GetVariableDependencies)
REFUSED(fmi3SerializeFMUState)
REFUSED(fmi3SerializedFMUStateSize)
REFUSED(fmi3SetContinuousStates)
REFUSED(fmi3SetDebugLogging)
REFUSED(fmi3SetFMUState)
REFUSED(fmi3SetIntervalDecimal)
REFUSED(fmi3SetIntervalFraction)
REFUSED(fmi3SetShiftDecimal)
REFUSED(fmi3SetShiftFraction)
REFUSED(fmi3SetTime)
REFUSED(fmi3UpdateDiscreteStates)
