/* The version-neutral core of the floor's C FMUs (fmi2_floor.h, fmi3_floor.h): one array of Real
 * and one of Integer values by value reference, the model's hooks, bounds checks and nothing more.
 * This is the floor the real FMUs are measured against, not an FMU to ship. A model defines
 * N_REAL, N_INTEGER, OUTPUTS_DEPEND_ON_INPUTS and Model, includes its version's front end
 * (FLOOR_FMI3 picks FMI 3.0), and defines model_defaults(), model_start(), model_outputs() (the
 * outputs from the inputs at the current time) and model_step() (which leaves the outputs of the
 * new time or, for a model whose outputs depend on its inputs, those of the sample taken, until
 * new inputs arrive). */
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

static Instance *floor_new(void) {
    Instance *s = calloc(1, sizeof *s);
    if (s) model_defaults(s);
    return s;
}

static void floor_start(Instance *s) {
    model_start(s);
    s->dirty = OUTPUTS_DEPEND_ON_INPUTS;
}

static int floor_set_reals(Instance *s, const unsigned *vr, size_t n, const double *values) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_REAL) return ERROR;
        s->real[vr[i]] = values[i];
    }
    s->dirty = OUTPUTS_DEPEND_ON_INPUTS;
    return OK;
}

/* Integer value references from `first`: FMI 3.0 numbers them after the Reals. */
static int floor_set_integers(Instance *s, unsigned first, const unsigned *vr, size_t n, const int *values) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] < first || vr[i] - first >= N_INTEGER) return ERROR;
        s->integer[vr[i] - first] = values[i];
    }
    return OK;
}

static int floor_get_reals(Instance *s, const unsigned *vr, size_t n, double *values) {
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

static int floor_step(Instance *s, double t, double h) {
    if (s->dirty) model_outputs(s);
    s->dirty = 0;
    model_step(s, t, h);
    s->time = t + h;
    return OK;
}
