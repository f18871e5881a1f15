/* Two masses and the spring between them, as two kinds of FMU from one source (the GUID picks the
 * model): "{mass}" m v' = F (input F, outputs v, x, energy = m v^2 / 2) and "{spring}" s' = v2 - v1
 * with F1 = k s on the first mass, F2 = -k s on the second (inputs v1, v2; outputs F1, F2, s,
 * energy = k s^2 / 2). Each integrates its step exactly for inputs held over it, so the only error
 * of a coupled run is the coupling's: the total energy is constant in the exact solution, and the
 * drift of the sum of the energy outputs is the coupling error ECCO controls. The FMU state is a
 * copy of the instance (rollback tests); whether the model says it can is up to its XML. Test
 * data, not a model. */
#include <stdlib.h>
#include <string.h>

#include "fmi2.h"

typedef struct {
    int spring;
    /* mass: x, v, m, F; spring: s, k, v1, v2 */
    double x, v, m, f, x0, v0;
    double s, k, v1, v2, s0;
} Part;

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String *cats) {
    return fmi2OK;
}
EXPORT fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String resources,
                                     const void *functions, fmi2Boolean visible, fmi2Boolean logging) {
    Part *p = calloc(1, sizeof(Part));
    if (!p) return NULL;
    p->spring = guid && strcmp(guid, "{spring}") == 0;
    p->m = 1.0;
    p->k = 1.0;
    return p;
}
EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean defined, fmi2Real tolerance,
                                      fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Part *p = c;
    p->x = p->x0;
    p->v = p->v0;
    p->s = p->s0;
    return fmi2OK;
}
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    Part *p = c;
    int spring = p->spring;
    memset(p, 0, sizeof(Part));
    p->spring = spring;
    p->m = 1.0;
    p->k = 1.0;
    return fmi2OK;
}

/* Mass: 0 F, 1 v, 2 x, 3 m, 4 x0, 5 v0, 6 energy. Spring: 0 v1, 1 v2, 2 F1, 3 F2, 4 s, 5 k, 6 energy,
 * 7 s0. */
static double *slot(Part *p, fmi2ValueReference vr) {
    if (!p->spring) {
        double *mass[] = {&p->f, &p->v, &p->x, &p->m, &p->x0, &p->v0};
        return vr < 6 ? mass[vr] : NULL;
    }
    double *spring[] = {&p->v1, &p->v2, NULL, NULL, &p->s, &p->k, NULL, &p->s0};
    return vr < 8 ? spring[vr] : NULL;
}

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Real *v) {
    Part *p = c;
    for (size_t i = 0; i < n; i++) {
        if (!p->spring && vr[i] == 6) v[i] = 0.5 * p->m * p->v * p->v;
        else if (p->spring && vr[i] == 2) v[i] = p->k * p->s;
        else if (p->spring && vr[i] == 3) v[i] = -p->k * p->s;
        else if (p->spring && vr[i] == 6) v[i] = 0.5 * p->k * p->s * p->s;
        else {
            double *at = slot(p, vr[i]);
            if (!at) return fmi2Error;
            v[i] = *at;
        }
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Real *v) {
    Part *p = c;
    for (size_t i = 0; i < n; i++) {
        double *at = slot(p, vr[i]);
        int output = p->spring ? vr[i] == 4 : (vr[i] == 1 || vr[i] == 2);
        if (!at || output) return fmi2Error;
        *at = v[i];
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
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Integer *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Boolean *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2String *v) {
    return n ? fmi2Error : fmi2OK;
}

/* The state: a copy of the instance. */
EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    if (!*s) *s = malloc(sizeof(Part));
    if (!*s) return fmi2Error;
    memcpy(*s, c, sizeof(Part));
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    if (!s) return fmi2Error;
    memcpy(c, s, sizeof(Part));
    return fmi2OK;
}
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    free(*s);
    *s = NULL;
    return fmi2OK;
}
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { return fmi2Error; }
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte *b, size_t n) {
    return fmi2Error;
}
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte *b, size_t n, fmi2FMUstate *s) {
    return fmi2Error;
}
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference *u, size_t nu,
                                               const fmi2ValueReference *z, size_t nz, const fmi2Real *du,
                                               fmi2Real *dz) {
    return fmi2Error;
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference *vr, size_t n,
                                              const fmi2Integer *order, const fmi2Real *v) {
    return fmi2Error;
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference *vr, size_t n,
                                               const fmi2Integer *order, fmi2Real *v) {
    return fmi2Error;
}

/* Exact for inputs held over the step. */
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    Part *p = c;
    if (!(h > 0.0)) return fmi2Error;
    if (p->spring) {
        p->s += (p->v2 - p->v1) * h;
    } else {
        double a = p->f / p->m;
        p->x += p->v * h + 0.5 * a * h * h;
        p->v += a * h;
    }
    return fmi2OK;
}
FMI2_REFUSED_CANCEL_AND_STATUS
