/* Tolerant: a Co-Simulation FMU whose result depends on the tolerance fmi2SetupExperiment gives it,
 * for the test that cosim passes the model's DefaultExperiment tolerance (and --rtol over it).
 * x' = -x from x = 1 by explicit Euler with an internal step equal to the tolerance (one step per
 * communication step when none is defined). Outputs: x (vr 0) and the tolerance received (vr 1,
 * 0 when toleranceDefined is false). Test data, not a model; every FMI 2.0 common and
 * Co-Simulation function is exported because importers look them all up. */
#include <stdlib.h>

#include "fmi2.h"

typedef struct {
    double time, x, tolerance;
} Tolerant;

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String *cats) {
    return fmi2OK;
}
EXPORT fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String resources,
                                     const void *functions, fmi2Boolean visible, fmi2Boolean logging) {
    Tolerant *t = calloc(1, sizeof(Tolerant));
    if (t) t->x = 1.0;
    return t;
}
EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean defined, fmi2Real tolerance,
                                      fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    Tolerant *t = c;
    t->time = start;
    t->tolerance = defined ? tolerance : 0.0;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    Tolerant *t = c;
    t->x = 1.0;
    t->tolerance = 0.0;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Real *v) {
    Tolerant *t = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = t->x;
        else if (vr[i] == 1) v[i] = t->tolerance;
        else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Integer *v) {
    return n ? fmi2Error : fmi2OK;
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
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Boolean *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2String *v) {
    return n ? fmi2Error : fmi2OK;
}
FMI2_REFUSED_STATE_AND_DERIVATIVES
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    Tolerant *m = c;
    double dt = m->tolerance > 0.0 && m->tolerance < h ? m->tolerance : h;
    for (double done = 0.0; done < h * (1.0 - 1e-12);) {
        double step = dt < h - done ? dt : h - done;
        m->x -= step * m->x;
        done += step;
    }
    m->time = t + h;
    return fmi2OK;
}
FMI2_REFUSED_CANCEL_AND_STATUS
