/* The least an FMI 2.0 Co-Simulation FMU needs for c_loop.c: one array of Real and one of Integer
 * values by value reference, instantiate / setup / initialization / get / set / step / terminate /
 * free. No checks beyond bounds: this is the floor the real FMUs are measured against, not an FMU
 * to ship. A model defines N_REAL, N_INTEGER, OUTPUTS_DEPEND_ON_INPUTS and Model, includes this
 * file, and defines model_defaults(), model_start(), model_outputs() (the outputs from the inputs
 * at the current time) and model_step() (which leaves the outputs of the new time or, for a model
 * whose outputs depend on its inputs, those of the sample taken, until new inputs arrive). */
#include <stdlib.h>
#include <string.h>
#include "../fmi2_types.h"

typedef struct {
    double real[N_REAL];
    int integer[N_INTEGER];
    double time;
    int dirty; /* inputs changed since the outputs were computed */
    Model model;
} Instance;

static void model_start(Instance *s);
static void model_outputs(Instance *s);
static void model_step(Instance *s, double t, double h);
static void model_defaults(Instance *s);

void *fmi2Instantiate(const char *name, int type, const char *guid, const char *resources,
                      const Callbacks *callbacks, int visible, int logging) {
    (void)name; (void)type; (void)guid; (void)resources; (void)callbacks; (void)visible; (void)logging;
    Instance *s = calloc(1, sizeof *s);
    if (s) model_defaults(s);
    return s;
}

void fmi2FreeInstance(void *c) { free(c); }

int fmi2SetupExperiment(void *c, int tolerance_defined, double tolerance, double start, int stop_defined,
                        double stop) {
    (void)tolerance_defined; (void)tolerance; (void)stop_defined; (void)stop;
    ((Instance *)c)->time = start;
    return OK;
}

int fmi2EnterInitializationMode(void *c) { (void)c; return OK; }

int fmi2ExitInitializationMode(void *c) {
    Instance *s = c;
    model_start(s);
    s->dirty = OUTPUTS_DEPEND_ON_INPUTS;
    return OK;
}

int fmi2Terminate(void *c) { (void)c; return OK; }

int fmi2SetReal(void *c, const unsigned *vr, size_t n, const double *values) {
    Instance *s = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_REAL) return ERROR;
        s->real[vr[i]] = values[i];
    }
    s->dirty = OUTPUTS_DEPEND_ON_INPUTS;
    return OK;
}

int fmi2SetInteger(void *c, const unsigned *vr, size_t n, const int *values) {
    Instance *s = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_INTEGER) return ERROR;
        s->integer[vr[i]] = values[i];
    }
    return OK;
}

int fmi2GetReal(void *c, const unsigned *vr, size_t n, double *values) {
    Instance *s = c;
    if (s->dirty) {
        model_outputs(s);
        s->dirty = 0;
    }
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_REAL) return ERROR;
        values[i] = s->real[vr[i]];
    }
    return OK;
}

int fmi2DoStep(void *c, double t, double h, int no_prior) {
    (void)no_prior;
    Instance *s = c;
    if (s->dirty) model_outputs(s);
    s->dirty = 0;
    model_step(s, t, h);
    s->time = t + h;
    return OK;
}
