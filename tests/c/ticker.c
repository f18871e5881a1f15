/* An FMI 3.0 Model Exchange FMU with three time-based input clocks, for cosim's clock tests: each
   tick of a clock counts and stamps its time into two outputs clocked by it, readable only while it
   ticks (as the standard says): computed when the clock is activated, committed by
   fmi3UpdateDiscreteStates. `every` is constant (interval 0.3 s, shift 0.1 s, from the XML);
   `tunable` starts at the parameter `period` and halves its interval after its third tick
   (reported as fmi3IntervalChanged); `countdown` announces its next tick after each one, (k + 1) / 10
   s later (0.1, then 0.3, 0.6, 1.0, ...). No continuous states, no event indicators. It is also a
   Co-Simulation FMU with Event Mode: there the clocks tick only in Event Mode entered from Step
   Mode, and fmi3DoStep checks that each step starts where the last one ended. Every call out of
   place returns fmi3Error, so a master's mistake shows. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "unused3.h"

typedef int Status;
enum { OK = 0, ERROR = 3 };
enum { EVERY = 1, TUNABLE = 2, COUNTDOWN = 3 };
enum { PERIOD = 10, COUNT = 20, STAMP = 30 }; /* COUNT + clock, STAMP + clock */
enum { INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, STEP };

typedef void (*LogMessage)(void *, Status, const char *, const char *);

typedef struct {
    int mode;
    bool co_simulation, event_mode_used;
    double time, period, tunable_interval;
    bool active[4], interval_changed[4];
    int count[4];
    double stamp[4];
    void *env;
    LogMessage log;
} Ticker;

static Status fail(Ticker *t, const char *why) {
    if (t && t->log) t->log(t->env, ERROR, "logStatusError", why);
    return ERROR;
}

void *fmi3InstantiateModelExchange(const char *name, const char *token, const char *resources, bool visible,
                                   bool logging, void *env, LogMessage log) {
    (void)name; (void)resources; (void)visible; (void)logging;
    if (strcmp(token, "{ticker}") != 0) return NULL;
    Ticker *t = calloc(1, sizeof *t);
    t->period = 0.25;
    t->env = env;
    t->log = log;
    return t;
}

void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources, bool visible,
                                   bool logging, bool event_mode_used, bool early_return_allowed,
                                   const uint32_t required[], size_t n_required, void *env, LogMessage log,
                                   void *intermediate_update) {
    (void)early_return_allowed; (void)required; (void)intermediate_update;
    if (n_required != 0) return NULL;
    Ticker *t = fmi3InstantiateModelExchange(name, token, resources, visible, logging, env, log);
    if (!t) return NULL;
    t->co_simulation = true;
    t->event_mode_used = event_mode_used;
    return t;
}

void fmi3FreeInstance(void *i) { free(i); }

Status fmi3EnterInitializationMode(void *i, bool tol_defined, double tol, double start, bool stop_defined,
                                   double stop) {
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    Ticker *t = i;
    if (t->mode != INSTANTIATED) return fail(t, "fmi3EnterInitializationMode out of place");
    t->mode = INITIALIZATION;
    t->time = start;
    t->tunable_interval = t->period;
    t->interval_changed[TUNABLE] = t->interval_changed[COUNTDOWN] = true;
    return OK;
}

Status fmi3ExitInitializationMode(void *i) {
    Ticker *t = i;
    if (t->mode != INITIALIZATION) return fail(t, "fmi3ExitInitializationMode out of place");
    t->mode = t->co_simulation && !t->event_mode_used ? STEP : EVENT;
    return OK;
}

Status fmi3EnterEventMode(void *i) {
    Ticker *t = i;
    if (t->mode != (t->co_simulation ? STEP : CONTINUOUS)) return fail(t, "fmi3EnterEventMode out of place");
    if (t->co_simulation && !t->event_mode_used) return fail(t, "fmi3EnterEventMode without eventModeUsed");
    t->mode = EVENT;
    return OK;
}

static Status leave_event_mode(Ticker *t, bool co_simulation, int to, const char *call) {
    for (int c = 1; c <= 3; c++)
        if (t->active[c]) return fail(t, "left Event Mode with a clock still active");
    if (t->mode != EVENT || t->co_simulation != co_simulation) return fail(t, call);
    t->mode = to;
    return OK;
}

Status fmi3EnterContinuousTimeMode(void *i) {
    return leave_event_mode(i, false, CONTINUOUS, "fmi3EnterContinuousTimeMode out of place");
}

Status fmi3EnterStepMode(void *i) { return leave_event_mode(i, true, STEP, "fmi3EnterStepMode out of place"); }

Status fmi3DoStep(void *i, double current, double h, bool no_set_prior, bool *event, bool *terminate, bool *early,
                  double *last) {
    Ticker *t = i;
    (void)no_set_prior;
    if (t->mode != STEP) return fail(t, "fmi3DoStep out of place");
    double gap = current > t->time ? current - t->time : t->time - current;
    if (!(h > 0) || gap > 1e-12 * (t->time > 1 ? t->time : 1))
        return fail(t, "fmi3DoStep: the step does not start where the last ended");
    t->time = current + h;
    *event = *terminate = *early = false;
    *last = t->time;
    return OK;
}

Status fmi3SetClock(void *i, const uint32_t vr[], size_t n, const bool values[]) {
    Ticker *t = i;
    if (t->mode != EVENT) return fail(t, "fmi3SetClock outside Event Mode");
    for (size_t k = 0; k < n; k++) {
        if (vr[k] < EVERY || vr[k] > COUNTDOWN) return fail(t, "fmi3SetClock: not a clock");
        if (values[k] && !t->active[vr[k]]) {
            t->count[vr[k]]++;
            t->stamp[vr[k]] = t->time;
        }
        t->active[vr[k]] = values[k];
    }
    return OK;
}

/* The tick committed: what the clocks announce next. */
Status fmi3UpdateDiscreteStates(void *i, bool *again, bool *terminate, bool *nominals, bool *values,
                                bool *next_defined, double *next) {
    Ticker *t = i;
    if (t->mode != EVENT) return fail(t, "fmi3UpdateDiscreteStates outside Event Mode");
    for (int c = 1; c <= 3; c++) {
        if (!t->active[c]) continue;
        t->active[c] = false;
        if (c == TUNABLE && t->count[c] == 3) {
            t->tunable_interval /= 2;
            t->interval_changed[c] = true;
        }
        if (c == COUNTDOWN) t->interval_changed[c] = true;
    }
    *again = *terminate = *nominals = *values = *next_defined = false;
    *next = 0;
    return OK;
}

Status fmi3GetIntervalDecimal(void *i, const uint32_t vr[], size_t n, double intervals[], int qualifiers[]) {
    Ticker *t = i;
    if (t->mode != EVENT && t->mode != INITIALIZATION) return fail(t, "fmi3GetIntervalDecimal out of place");
    for (size_t k = 0; k < n; k++) {
        int c = (int)vr[k];
        if (c == EVERY) {
            intervals[k] = 0.3;
            qualifiers[k] = 1;
            continue;
        }
        if (c != TUNABLE && c != COUNTDOWN) return fail(t, "fmi3GetIntervalDecimal: not a clock");
        intervals[k] = c == TUNABLE ? t->tunable_interval : (t->count[c] + 1) / 10.0;
        qualifiers[k] = t->interval_changed[c] ? 2 : 1;
        t->interval_changed[c] = false;
    }
    return OK;
}

Status fmi3GetShiftDecimal(void *i, const uint32_t vr[], size_t n, double shifts[]) {
    Ticker *t = i;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == COUNTDOWN) return fail(t, "fmi3GetShiftDecimal of a countdown clock");
        shifts[k] = vr[k] == EVERY ? 0.1 : 0.0;
    }
    return OK;
}

static bool ticking(Ticker *t, uint32_t vr) {
    int c = (int)(vr % 10);
    return t->mode == INITIALIZATION || (c >= 1 && c <= 3 && t->active[c]);
}

Status fmi3GetFloat64(void *i, const uint32_t vr[], size_t n, double v[], size_t nv) {
    Ticker *t = i;
    (void)nv;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == 0) v[k] = t->time;
        else if (vr[k] == PERIOD) v[k] = t->period;
        else if (vr[k] > STAMP && vr[k] <= STAMP + 3) {
            if (!ticking(t, vr[k])) return fail(t, "fmi3GetFloat64 of a clocked output between ticks");
            v[k] = t->stamp[vr[k] - STAMP];
        } else return fail(t, "fmi3GetFloat64: unknown value reference");
    }
    return OK;
}

Status fmi3GetInt32(void *i, const uint32_t vr[], size_t n, int32_t v[], size_t nv) {
    Ticker *t = i;
    (void)nv;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] <= COUNT || vr[k] > COUNT + 3) return fail(t, "fmi3GetInt32: unknown value reference");
        if (!ticking(t, vr[k])) return fail(t, "fmi3GetInt32 of a clocked output between ticks");
        v[k] = t->count[vr[k] - COUNT];
    }
    return OK;
}

Status fmi3SetFloat64(void *i, const uint32_t vr[], size_t n, const double v[], size_t nv) {
    Ticker *t = i;
    (void)nv;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != PERIOD || t->mode > INITIALIZATION || !(v[k] > 0)) return fail(t, "fmi3SetFloat64 refused");
        t->period = v[k];
    }
    return OK;
}

Status fmi3SetTime(void *i, double time) {
    ((Ticker *)i)->time = time;
    return OK;
}

Status fmi3Terminate(void *i) { (void)i; return OK; }

Status fmi3Reset(void *i) {
    Ticker *t = i;
    void *env = t->env;
    LogMessage log = t->log;
    memset(t, 0, sizeof *t);
    t->period = 0.25;
    t->env = env;
    t->log = log;
    return OK;
}

/* Getters and setters of the types this model has none of. */
EMPTY_BUT_FLOAT64_AND_INT32
EMPTY(fmi3SetInt32, const int32_t)

NO_CONTINUOUS_STATES
