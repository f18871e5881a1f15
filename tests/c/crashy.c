/* Crashy: an FMI 2.0 Co-Simulation FMU that fails inside fmi2DoStep the way vendors' FMUs do, for
 * the isolation tests. x' = -x by explicit Euler (output x, vr 0); Integer parameter `fault`
 * (vr 1): 0 behaves; 1 segfault, 2 abort(), 3 exit(3), 4 loops forever, 5 logs "about to crash"
 * through the logger callback and then segfaults, each in the first fmi2DoStep that starts at or
 * after `at` (Real parameter, vr 2, default 1); 6 chatters: logs 320 warnings of 1 kB in every
 * step from `at` on, and goes on. A String output `text` (vr 3) of `size` characters (Integer
 * parameter, vr 4) and a String input `inbox` (vr 5, its length kept) carry large messages
 * between instances. It declares
 * canBeInstantiatedOnlyOncePerProcess, and means it: a second live instance in one process is
 * refused. Test data, not a model; every FMI 2.0 common and Co-Simulation function is exported. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2.h"

typedef struct {
    double time, x, at;
    int fault, size;
    char *text;
    size_t inbox;
    const fmi2CallbackFunctions *callbacks;
    char name[64];
} Crashy;

static int live = 0;

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String *cats) {
    return fmi2OK;
}
EXPORT fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String resources,
                                     const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                     fmi2Boolean logging) {
    if (live) return NULL;
    Crashy *c = calloc(1, sizeof(Crashy));
    if (!c) return NULL;
    live = 1;
    c->x = 1.0;
    c->at = 1.0;
    c->callbacks = functions;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "");
    return c;
}
EXPORT void fmi2FreeInstance(fmi2Component c) {
    if (c) {
        live = 0;
        free(((Crashy *)c)->text);
    }
    free(c);
}
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean defined, fmi2Real tolerance,
                                      fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    ((Crashy *)c)->time = start;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    Crashy *m = c;
    m->x = 1.0;
    m->fault = 0;
    m->at = 1.0;
    m->size = 0;
    free(m->text);
    m->text = NULL;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Real *v) {
    Crashy *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = m->x;
        else if (vr[i] == 2) v[i] = m->at;
        else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Integer *v) {
    Crashy *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 1) v[i] = m->fault;
        else if (vr[i] == 4) v[i] = m->size;
        else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Boolean *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2String *v) {
    Crashy *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 3) return fmi2Error;
        if (!m->text) {
            m->text = malloc((size_t)m->size + 1);
            if (!m->text) return fmi2Error;
            memset(m->text, 'x', (size_t)m->size);
            m->text[m->size] = 0;
        }
        v[i] = m->text;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Real *v) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 2) return fmi2Error;
        ((Crashy *)c)->at = v[i];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Integer *v) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 1) ((Crashy *)c)->fault = v[i];
        else if (vr[i] == 4 && v[i] >= 0) ((Crashy *)c)->size = v[i];
        else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Boolean *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2String *v) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 5 || !v[i]) return fmi2Error;
        ((Crashy *)c)->inbox = strlen(v[i]);
    }
    return fmi2OK;
}
FMI2_REFUSED_STATE_AND_DERIVATIVES
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    Crashy *m = c;
    if (m->fault && t >= m->at - 1e-12) {
        volatile int *nowhere = NULL;
        switch (m->fault) {
        case 1: *nowhere = 1; break;
        case 2: abort();
        case 3: exit(3);
        case 4: for (;;) {}
        case 5:
            if (m->callbacks && m->callbacks->logger)
                m->callbacks->logger(m->callbacks->environment, m->name, fmi2Warning, "logStatusWarning",
                                     "about to crash at t = %g", t);
            *nowhere = 1;
            break;
        case 6:
            if (m->callbacks && m->callbacks->logger) {
                char line[1001];
                memset(line, 'c', 1000);
                line[1000] = 0;
                for (int k = 0; k < 320; k++)
                    m->callbacks->logger(m->callbacks->environment, m->name, fmi2Warning, "logStatusWarning",
                                         "%s", line);
            }
            break;
        default: break;
        }
    }
    m->x -= h * m->x;
    m->time = t + h;
    return fmi2OK;
}
FMI2_REFUSED_CANCEL_AND_STATUS
