/* An FMI 3.0 Co-Simulation FMU with Event Mode whose bell rings every `period` s (default 0.35), for
   cosim's early-return tests. With eventModeUsed and earlyReturnAllowed, fmi3DoStep stops at each
   ring (earlyReturn, lastSuccessfulTime = the ring, eventHandlingNeeded) and the ring is counted in
   fmi3UpdateDiscreteStates, its time stamped into `last_ring`; without Event Mode it rings inside
   fmi3DoStep. Stepping on with a ring unhandled, or from another time than the last step ended at,
   is an error. `fault` (set before initialization) makes it careless: 1 returns a
   lastSuccessfulTime past the step's end, 2 returns early without advancing. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "unused3.h"

typedef int Status;
enum { OK = 0, ERROR = 3 };
enum { TIME = 0, PERIOD = 1, RINGS = 2, LAST_RING = 3, FAULT = 4 };
enum { INSTANTIATED, INITIALIZATION, EVENT, STEP };

typedef void (*LogMessage)(void *, Status, const char *, const char *);

typedef struct {
    int mode, rings, fault;
    bool event_mode_used, early_return_allowed, pending;
    double time, period, last_ring;
    void *env;
    LogMessage log;
} Bell;

static Status fail(Bell *b, const char *why) {
    if (b && b->log) b->log(b->env, ERROR, "logStatusError", why);
    return ERROR;
}

static bool close_to(double a, double b) {
    double d = a > b ? a - b : b - a, m = a > 1 ? a : 1;
    return d <= 1e-12 * m;
}

void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources, bool visible,
                                   bool logging, bool event_mode_used, bool early_return_allowed,
                                   const uint32_t required[], size_t n_required, void *env, LogMessage log,
                                   void *intermediate_update) {
    (void)name; (void)resources; (void)visible; (void)logging; (void)required; (void)intermediate_update;
    if (strcmp(token, "{bell}") != 0 || n_required != 0) return NULL;
    Bell *b = calloc(1, sizeof *b);
    b->period = 0.35;
    b->event_mode_used = event_mode_used;
    b->early_return_allowed = early_return_allowed;
    b->env = env;
    b->log = log;
    return b;
}

void fmi3FreeInstance(void *i) { free(i); }

Status fmi3EnterInitializationMode(void *i, bool tol_defined, double tol, double start, bool stop_defined,
                                   double stop) {
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    Bell *b = i;
    if (b->mode != INSTANTIATED) return fail(b, "fmi3EnterInitializationMode out of place");
    b->mode = INITIALIZATION;
    b->time = start;
    return OK;
}

Status fmi3ExitInitializationMode(void *i) {
    Bell *b = i;
    if (b->mode != INITIALIZATION) return fail(b, "fmi3ExitInitializationMode out of place");
    b->mode = b->event_mode_used ? EVENT : STEP;
    return OK;
}

Status fmi3EnterEventMode(void *i) {
    Bell *b = i;
    if (b->mode != STEP || !b->event_mode_used) return fail(b, "fmi3EnterEventMode out of place");
    b->mode = EVENT;
    return OK;
}

Status fmi3UpdateDiscreteStates(void *i, bool *again, bool *terminate, bool *nominals, bool *values,
                                bool *next_defined, double *next) {
    Bell *b = i;
    if (b->mode != EVENT) return fail(b, "fmi3UpdateDiscreteStates outside Event Mode");
    if (b->pending) {
        b->rings++;
        b->last_ring = b->time;
        b->pending = false;
    }
    *again = *terminate = *nominals = *values = *next_defined = false;
    *next = 0;
    return OK;
}

Status fmi3EnterStepMode(void *i) {
    Bell *b = i;
    if (b->mode != EVENT) return fail(b, "fmi3EnterStepMode out of place");
    if (b->pending) return fail(b, "fmi3EnterStepMode with the ring unhandled");
    b->mode = STEP;
    return OK;
}

Status fmi3DoStep(void *i, double current, double h, bool no_set_prior, bool *event, bool *terminate, bool *early,
                  double *last) {
    Bell *b = i;
    (void)no_set_prior;
    if (b->mode != STEP) return fail(b, "fmi3DoStep out of place");
    if (b->pending) return fail(b, "fmi3DoStep with the ring unhandled");
    if (!(h > 0) || !close_to(current, b->time)) return fail(b, "fmi3DoStep does not start where the last ended");
    double end = current + h;
    *event = *terminate = *early = false;
    for (;;) {
        double ring = (b->rings + 1) * b->period;
        if (ring > end && !close_to(ring, end)) break;
        if (!b->event_mode_used) {
            b->rings++;
            b->last_ring = ring;
            continue;
        }
        *event = true;
        b->pending = true;
        if (b->early_return_allowed && !close_to(ring, end)) {
            *early = true;
            b->time = ring;
            *last = b->fault == 1 ? end + 1.0 : ring;
            if (b->fault == 2) {
                b->time = current;
                *last = current;
                b->pending = false;
                *event = false;
            }
            return OK;
        }
        break;
    }
    b->time = end;
    *last = end;
    return OK;
}

Status fmi3GetFloat64(void *i, const uint32_t vr[], size_t n, double v[], size_t nv) {
    Bell *b = i;
    (void)nv;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == TIME) v[k] = b->time;
        else if (vr[k] == PERIOD) v[k] = b->period;
        else if (vr[k] == LAST_RING) v[k] = b->last_ring;
        else return fail(b, "fmi3GetFloat64: unknown value reference");
    }
    return OK;
}

Status fmi3GetInt32(void *i, const uint32_t vr[], size_t n, int32_t v[], size_t nv) {
    Bell *b = i;
    (void)nv;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == RINGS) v[k] = b->rings;
        else if (vr[k] == FAULT) v[k] = b->fault;
        else return fail(b, "fmi3GetInt32: unknown value reference");
    }
    return OK;
}

Status fmi3SetFloat64(void *i, const uint32_t vr[], size_t n, const double v[], size_t nv) {
    Bell *b = i;
    (void)nv;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != PERIOD || b->mode > INITIALIZATION || !(v[k] > 0)) return fail(b, "fmi3SetFloat64 refused");
        b->period = v[k];
    }
    return OK;
}

Status fmi3SetInt32(void *i, const uint32_t vr[], size_t n, const int32_t v[], size_t nv) {
    Bell *b = i;
    (void)nv;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != FAULT || b->mode > INITIALIZATION) return fail(b, "fmi3SetInt32 refused");
        b->fault = v[k];
    }
    return OK;
}

Status fmi3Terminate(void *i) { (void)i; return OK; }

Status fmi3Reset(void *i) {
    Bell *b = i;
    b->mode = INSTANTIATED;
    b->rings = b->fault = 0;
    b->pending = false;
    b->time = b->last_ring = 0;
    b->period = 0.35;
    return OK;
}

/* Getters and setters of the types this model has none of. */
EMPTY_BUT_FLOAT64_AND_INT32
