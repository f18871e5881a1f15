/* An FMI 3.0 FMU with a triggered output clock and a triggered input clock, for cosim's tests of
   clock connections (an output clock of one FMU triggering an input clock of another). `out` ticks
   at k * period (k = 1, 2, ...; period = 0: never by itself) and whenever `in` ticks (a relay: the
   same event). Its clocked output `stamp` is the tick's time, or at a relayed tick the value of `u`
   that `in` brought. `u` is an input clocked by `in`; at each tick of `in` (as the tick's partition
   computes them) `count` counts it, `received_at` is its time and `received` the u set at it;
   `ticks` counts `out`'s ticks as they happen. `history` (Float64[2], clocked by `out`) is
   {stamp, ticks}, read whole. Model Exchange (its own ticks
   are time events) and Co-Simulation with Event Mode (fmi3DoStep returns early at its own ticks
   with eventHandlingNeeded). fmi3GetClock reports a tick once, as the standard says. Its state can
   be saved and set back (fmi3GetFMUState, fmi3SetFMUState: a copy of the whole instance). Every call out
   of place returns fmi3Error: a clocked variable between its ticks, a clock outside Event Mode,
   Event Mode left with a tick unread, a step that does not start where the last one ended. */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "unused3.h"

typedef int Status;
enum { OK = 0, ERROR = 3 };
enum { PERIOD = 1, OUT = 2, IN = 3, U = 4, STAMP = 5, RECEIVED = 6, RECEIVED_AT = 7, COUNT = 8, TICKS = 9,
       HISTORY = 10 };
enum { INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, STEP };

typedef void (*LogMessage)(void *, Status, const char *, const char *);

typedef struct {
    int mode;
    bool co_simulation, event_mode_used;
    double time, period;
    /* `out` ticks in this event (own: at k * period; relayed: from `in`); read by the importer. */
    bool out_active, out_relayed, out_read, in_active;
    int k; /* own ticks taken */
    double u, stamp, received, received_at;
    int count, ticks;
    void *env;
    LogMessage log;
} Relay;

static Status fail(Relay *r, const char *why) {
    if (r && r->log) r->log(r->env, ERROR, "logStatusError", why);
    return ERROR;
}

static bool close_to(double a, double b) { return isfinite(b) && fabs(a - b) <= 1e-12 * fmax(1.0, fabs(b)); }

static double next_own_tick(Relay *r) { return r->period > 0 ? (r->k + 1) * r->period : INFINITY; }

void *fmi3InstantiateModelExchange(const char *name, const char *token, const char *resources, bool visible,
                                   bool logging, void *env, LogMessage log) {
    (void)name; (void)resources; (void)visible; (void)logging;
    if (strcmp(token, "{relay}") != 0) return NULL;
    Relay *r = calloc(1, sizeof *r);
    r->env = env;
    r->log = log;
    return r;
}

void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources, bool visible,
                                   bool logging, bool event_mode_used, bool early_return_allowed,
                                   const uint32_t required[], size_t n_required, void *env, LogMessage log,
                                   void *intermediate_update) {
    (void)required; (void)intermediate_update;
    if (n_required != 0 || (event_mode_used && !early_return_allowed)) return NULL;
    Relay *r = fmi3InstantiateModelExchange(name, token, resources, visible, logging, env, log);
    if (!r) return NULL;
    r->co_simulation = true;
    r->event_mode_used = event_mode_used;
    return r;
}

void fmi3FreeInstance(void *i) { free(i); }

Status fmi3EnterInitializationMode(void *i, bool tol_defined, double tol, double start, bool stop_defined,
                                   double stop) {
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    Relay *r = i;
    if (r->mode != INSTANTIATED) return fail(r, "fmi3EnterInitializationMode out of place");
    r->mode = INITIALIZATION;
    r->time = start;
    return OK;
}

Status fmi3ExitInitializationMode(void *i) {
    Relay *r = i;
    if (r->mode != INITIALIZATION) return fail(r, "fmi3ExitInitializationMode out of place");
    if (r->co_simulation && !r->event_mode_used) return fail(r, "this test model needs Event Mode");
    r->mode = EVENT;
    return OK;
}

/* Entering Event Mode at an own tick activates `out`. */
Status fmi3EnterEventMode(void *i) {
    Relay *r = i;
    if (r->mode != (r->co_simulation ? STEP : CONTINUOUS)) return fail(r, "fmi3EnterEventMode out of place");
    r->mode = EVENT;
    if (close_to(r->time, next_own_tick(r)) || r->time > next_own_tick(r)) {
        r->out_active = true;
        r->out_relayed = false;
        r->stamp = r->time;
        r->k++;
        r->ticks++;
    }
    return OK;
}

static Status leave_event_mode(Relay *r, bool co_simulation, int to, const char *call) {
    if (r->mode != EVENT || r->co_simulation != co_simulation) return fail(r, call);
    if (r->out_active && !r->out_read) return fail(r, "Event Mode left with a tick of `out` not read");
    if (r->in_active || r->out_active) return fail(r, "Event Mode left before fmi3UpdateDiscreteStates");
    r->mode = to;
    return OK;
}

Status fmi3EnterContinuousTimeMode(void *i) {
    return leave_event_mode(i, false, CONTINUOUS, "fmi3EnterContinuousTimeMode out of place");
}

Status fmi3EnterStepMode(void *i) { return leave_event_mode(i, true, STEP, "fmi3EnterStepMode out of place"); }

Status fmi3DoStep(void *i, double current, double h, bool no_set_prior, bool *event, bool *terminate, bool *early,
                  double *last) {
    Relay *r = i;
    (void)no_set_prior;
    if (r->mode != STEP) return fail(r, "fmi3DoStep out of place");
    if (!(h > 0) || !close_to(current, r->time)) return fail(r, "fmi3DoStep does not start where the last ended");
    double end = current + h, tick = next_own_tick(r);
    *terminate = false;
    *event = *early = false;
    if (tick < end && !close_to(tick, end)) {
        *event = *early = true;
        r->time = tick;
    } else {
        *event = close_to(tick, end);
        r->time = *event ? tick : end;
    }
    *last = r->time;
    return OK;
}

Status fmi3SetClock(void *i, const uint32_t vr[], size_t n, const bool values[]) {
    Relay *r = i;
    if (r->mode != EVENT) return fail(r, "fmi3SetClock outside Event Mode");
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != IN) return fail(r, "fmi3SetClock: not an input clock");
        if (values[k] && !r->in_active) {
            r->in_active = true;
            r->count++;
            r->received_at = r->time;
            /* The relay: `out` ticks in the same event. */
            r->out_active = r->out_relayed = true;
            r->out_read = false;
            r->ticks++;
        }
    }
    return OK;
}

Status fmi3GetClock(void *i, const uint32_t vr[], size_t n, bool values[]) {
    Relay *r = i;
    if (r->mode != EVENT) return fail(r, "fmi3GetClock outside Event Mode");
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != OUT) return fail(r, "fmi3GetClock: not an output clock");
        values[k] = r->out_active && !r->out_read;
        if (values[k]) r->out_read = true;
    }
    return OK;
}

Status fmi3UpdateDiscreteStates(void *i, bool *again, bool *terminate, bool *nominals, bool *values,
                                bool *next_defined, double *next) {
    Relay *r = i;
    if (r->mode != EVENT) return fail(r, "fmi3UpdateDiscreteStates outside Event Mode");
    if (r->out_active && !r->out_read) return fail(r, "fmi3UpdateDiscreteStates with a tick of `out` not read");
    r->in_active = false;
    r->out_active = r->out_relayed = r->out_read = false;
    *again = *terminate = *nominals = *values = false;
    *next = next_own_tick(r);
    *next_defined = !r->co_simulation && isfinite(*next);
    return OK;
}

static bool ticking(Relay *r, uint32_t clock) {
    return r->mode == INITIALIZATION || (clock == OUT ? r->out_active : r->in_active);
}

Status fmi3GetFloat64(void *i, const uint32_t vr[], size_t n, double v[], size_t nv) {
    Relay *r = i;
    size_t at = 0;
    for (size_t k = 0; k < n; k++) {
        if (at >= nv) return fail(r, "fmi3GetFloat64: nValues too small");
        switch (vr[k]) {
        case 0: v[at++] = r->time; break;
        case PERIOD: v[at++] = r->period; break;
        case STAMP:
            if (!ticking(r, OUT)) return fail(r, "fmi3GetFloat64 of stamp between ticks of `out`");
            v[at++] = r->out_relayed ? r->u : r->stamp;
            break;
        case HISTORY:
            if (!ticking(r, OUT)) return fail(r, "fmi3GetFloat64 of history between ticks of `out`");
            if (nv < at + 2) return fail(r, "fmi3GetFloat64: history is read whole");
            v[at++] = r->out_relayed ? r->u : r->stamp;
            v[at++] = r->ticks;
            break;
        case RECEIVED: v[at++] = r->received; break;
        case RECEIVED_AT: v[at++] = r->received_at; break;
        default: return fail(r, "fmi3GetFloat64: unknown value reference");
        }
    }
    return at == nv ? OK : fail(r, "fmi3GetFloat64: nValues does not match");
}

Status fmi3GetInt32(void *i, const uint32_t vr[], size_t n, int32_t v[], size_t nv) {
    Relay *r = i;
    (void)nv;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == COUNT) v[k] = r->count;
        else if (vr[k] == TICKS) v[k] = r->ticks;
        else return fail(r, "fmi3GetInt32: unknown value reference");
    }
    return OK;
}

Status fmi3SetFloat64(void *i, const uint32_t vr[], size_t n, const double v[], size_t nv) {
    Relay *r = i;
    (void)nv;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == PERIOD && r->mode <= INITIALIZATION && v[k] >= 0) r->period = v[k];
        else if (vr[k] == U && ticking(r, IN)) r->u = r->received = v[k];
        else if (vr[k] == U) return fail(r, "fmi3SetFloat64 of u between ticks of `in`");
        else return fail(r, "fmi3SetFloat64 refused");
    }
    return OK;
}

Status fmi3SetTime(void *i, double time) {
    ((Relay *)i)->time = time;
    return OK;
}

Status fmi3GetIntervalDecimal(void *i, const uint32_t vr[], size_t n, double intervals[], int qualifiers[]) {
    (void)vr; (void)intervals; (void)qualifiers;
    return n == 0 ? OK : fail(i, "fmi3GetIntervalDecimal: the clocks are triggered");
}

Status fmi3GetShiftDecimal(void *i, const uint32_t vr[], size_t n, double shifts[]) {
    (void)vr; (void)shifts;
    return n == 0 ? OK : fail(i, "fmi3GetShiftDecimal: the clocks are triggered");
}

Status fmi3GetFMUState(void *i, void **state) {
    Relay *copy = *state ? *state : malloc(sizeof *copy);
    if (!copy) return fail(i, "fmi3GetFMUState: out of memory");
    memcpy(copy, i, sizeof *copy);
    *state = copy;
    return OK;
}

Status fmi3SetFMUState(void *i, void *state) {
    if (!state) return fail(i, "fmi3SetFMUState: no state");
    memcpy(i, state, sizeof(Relay));
    return OK;
}

Status fmi3FreeFMUState(void *i, void **state) {
    (void)i;
    free(*state);
    *state = NULL;
    return OK;
}

Status fmi3Terminate(void *i) { (void)i; return OK; }

Status fmi3Reset(void *i) {
    Relay *r = i;
    void *env = r->env;
    LogMessage log = r->log;
    bool cs = r->co_simulation, em = r->event_mode_used;
    memset(r, 0, sizeof *r);
    r->co_simulation = cs;
    r->event_mode_used = em;
    r->env = env;
    r->log = log;
    return OK;
}

/* Getters and setters of the types this model has none of. */
EMPTY_BUT_FLOAT64_AND_INT32
EMPTY(fmi3SetInt32, const int32_t)

NO_CONTINUOUS_STATES
