/* BadME: a Model Exchange FMU that misbehaves on purpose, for cosim's error reports.
 * x' = -x from x = 1, one event indicator x - 0.5 (crossed at t = ln 2).
 * Integer parameter `fault` (vr 0): 0 behaves; 1 NaN derivatives from t = 0.5 on;
 * 2 an event iteration that never settles (newDiscreteStatesNeeded stays true after t = 0);
 * 3 fmi2CompletedIntegratorStep fails from t = 0.5 on;
 * 4 behaves, but asks for a step event at its first completed step from t = 1 on, where it doubles x.
 * Only what an importer of Model Exchange calls is here; it is test data, not a model. */
#include <math.h>
#include <stdlib.h>

#include "fmi2.h"

typedef struct {
    int fault, doubled;
    double time, x;
} Bad;

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String *cats) {
    return fmi2OK;
}
EXPORT fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String resources,
                                     const void *functions, fmi2Boolean visible, fmi2Boolean logging) {
    Bad *b = calloc(1, sizeof(Bad));
    if (b) b->x = 1.0;
    return b;
}
EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real start,
                                      fmi2Boolean sd, fmi2Real stop) {
    ((Bad *)c)->time = start;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    ((Bad *)c)->x = 1.0;
    ((Bad *)c)->doubled = 0;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Real *v) {
    Bad *b = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 1) v[i] = b->x;
        else if (vr[i] == 2) v[i] = -b->x;
        else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Integer *v) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 0) return fmi2Error;
        v[i] = ((Bad *)c)->fault;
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
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Integer *v) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 0) return fmi2Error;
        ((Bad *)c)->fault = v[i];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Boolean *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2String *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2EnterEventMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Bad *b = c;
    int step_event = b->fault == 4 && b->time >= 1.0 && !b->doubled;
    if (step_event) {
        b->doubled = 1;
        b->x *= 2.0;
    }
    info->newDiscreteStatesNeeded = b->fault == 2 && b->time > 0.0;
    info->terminateSimulation = 0;
    info->nominalsOfContinuousStatesChanged = 0;
    info->valuesOfContinuousStatesChanged = step_event;
    info->nextEventTimeDefined = 0;
    info->nextEventTime = 0.0;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_set, fmi2Boolean *event,
                                              fmi2Boolean *terminate) {
    Bad *b = c;
    *event = b->fault == 4 && b->time >= 1.0 && !b->doubled;
    *terminate = 0;
    return b->fault == 3 && b->time >= 0.5 ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) {
    ((Bad *)c)->time = t;
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real *x, size_t n) {
    if (n != 1) return fmi2Error;
    ((Bad *)c)->x = x[0];
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real *z, size_t n) {
    if (n != 1) return fmi2Error;
    z[0] = ((Bad *)c)->x - 0.5;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real *x, size_t n) {
    if (n != 1) return fmi2Error;
    x[0] = ((Bad *)c)->x;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real *dx, size_t n) {
    Bad *b = c;
    if (n != 1) return fmi2Error;
    dx[0] = b->fault == 1 && b->time >= 0.5 ? NAN : -b->x;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real *x, size_t n) {
    if (n != 1) return fmi2Error;
    x[0] = 1.0;
    return fmi2OK;
}
