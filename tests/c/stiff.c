/* Stiff: an FMI 2.0 Model Exchange FMU of a stiff linear system whose solution is known,
 * x' = A x with A = P diag(lambda1, lambda2) P^-1, P = [[1, 1], [1, -1]] (A symmetric), from
 * x(0) = (2, 0): x1 = e^(lambda1 t) + e^(lambda2 t), x2 = e^(lambda1 t) - e^(lambda2 t).
 * Parameters lambda1 = -1 (vr 0), lambda2 = -1e6 (vr 1); states x1, x2 (vr 2, 3) and their
 * derivatives (vr 4, 5); an output `calls` (Integer vr 6): the derivative evaluations so far.
 * It exports fmi2GetDirectionalDerivative (exact: A times the seed); whether an importer may use it
 * is the model description's `providesDirectionalDerivative`. No events. Test data, not a model. */
#include <stdlib.h>

#include "fmi2.h"

typedef struct {
    double lambda1, lambda2, time, x[2];
    int calls;
} Stiff;

static void start(Stiff *s) {
    s->lambda1 = -1.0;
    s->lambda2 = -1e6;
    s->x[0] = 2.0;
    s->x[1] = 0.0;
    s->calls = 0;
}

/* A's entries: a = (l1 + l2) / 2 on the diagonal, b = (l1 - l2) / 2 off it. */
static void entries(const Stiff *s, double *a, double *b) {
    *a = 0.5 * (s->lambda1 + s->lambda2);
    *b = 0.5 * (s->lambda1 - s->lambda2);
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String *cats) {
    return fmi2OK;
}
EXPORT fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String resources,
                                     const void *functions, fmi2Boolean visible, fmi2Boolean logging) {
    Stiff *s = calloc(1, sizeof(Stiff));
    if (s) start(s);
    return s;
}
EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real start,
                                      fmi2Boolean sd, fmi2Real stop) {
    ((Stiff *)c)->time = start;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    start(c);
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Real *v) {
    Stiff *s = c;
    double a, b;
    entries(s, &a, &b);
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case 0: v[i] = s->lambda1; break;
        case 1: v[i] = s->lambda2; break;
        case 2: v[i] = s->x[0]; break;
        case 3: v[i] = s->x[1]; break;
        case 4: v[i] = a * s->x[0] + b * s->x[1]; break;
        case 5: v[i] = b * s->x[0] + a * s->x[1]; break;
        default: return fmi2Error;
        }
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Integer *v) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 6) return fmi2Error;
        v[i] = ((Stiff *)c)->calls;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Boolean *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2String *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Real *v) {
    Stiff *s = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) s->lambda1 = v[i];
        else if (vr[i] == 1) s->lambda2 = v[i];
        else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Integer *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Boolean *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2String *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2EnterEventMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    info->newDiscreteStatesNeeded = 0;
    info->terminateSimulation = 0;
    info->nominalsOfContinuousStatesChanged = 0;
    info->valuesOfContinuousStatesChanged = 0;
    info->nextEventTimeDefined = 0;
    info->nextEventTime = 0.0;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_set, fmi2Boolean *event,
                                              fmi2Boolean *terminate) {
    *event = 0;
    *terminate = 0;
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) {
    ((Stiff *)c)->time = t;
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real *x, size_t n) {
    if (n != 2) return fmi2Error;
    ((Stiff *)c)->x[0] = x[0];
    ((Stiff *)c)->x[1] = x[1];
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real *z, size_t n) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real *x, size_t n) {
    if (n != 2) return fmi2Error;
    x[0] = ((Stiff *)c)->x[0];
    x[1] = ((Stiff *)c)->x[1];
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real *dx, size_t n) {
    Stiff *s = c;
    double a, b;
    if (n != 2) return fmi2Error;
    entries(s, &a, &b);
    dx[0] = a * s->x[0] + b * s->x[1];
    dx[1] = b * s->x[0] + a * s->x[1];
    s->calls++;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real *x, size_t n) {
    if (n != 2) return fmi2Error;
    x[0] = x[1] = 1.0;
    return fmi2OK;
}
/* d(derivatives)/d(states) times the seed: the unknowns must be derivatives, the knowns states. */
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference *unknowns,
                                               size_t n_unknowns, const fmi2ValueReference *knowns,
                                               size_t n_knowns, const fmi2Real *seed, fmi2Real *out) {
    Stiff *s = c;
    double a, b, dx[2] = {0.0, 0.0};
    entries(s, &a, &b);
    for (size_t k = 0; k < n_knowns; k++) {
        if (knowns[k] != 2 && knowns[k] != 3) return fmi2Error;
        int j = knowns[k] - 2;
        dx[0] += (j == 0 ? a : b) * seed[k];
        dx[1] += (j == 0 ? b : a) * seed[k];
    }
    for (size_t i = 0; i < n_unknowns; i++) {
        if (unknowns[i] != 4 && unknowns[i] != 5) return fmi2Error;
        out[i] = dx[unknowns[i] - 4];
    }
    return fmi2OK;
}
