/* The least an FMI 3.0 Co-Simulation FMU needs for c_loop.c, over floor_instance.h: the same
 * calls as fmi2_floor.h in FMI 3.0's form (Float64 value references as FMI 2.0's Reals, Int32 ones
 * after them, as our FMUs number them), scalars only: nValues must equal nValueReferences. */
#include <stdbool.h>
#include "floor_instance.h"

void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources, bool visible,
                                  bool logging, bool event_mode, bool early_return, const unsigned *intermediate,
                                  size_t n_intermediate, void *environment, void *logger, void *update) {
    (void)name; (void)token; (void)resources; (void)visible; (void)logging; (void)event_mode; (void)early_return;
    (void)intermediate; (void)n_intermediate; (void)environment; (void)logger; (void)update;
    return floor_new();
}

void fmi3FreeInstance(void *c) { free(c); }

int fmi3EnterInitializationMode(void *c, bool tolerance_defined, double tolerance, double start, bool stop_defined,
                                double stop) {
    (void)tolerance_defined; (void)tolerance; (void)stop_defined; (void)stop;
    ((Instance *)c)->time = start;
    return OK;
}

int fmi3ExitInitializationMode(void *c) { floor_start(c); return OK; }
int fmi3Terminate(void *c) { (void)c; return OK; }

int fmi3SetFloat64(void *c, const unsigned *vr, size_t nvr, const double *values, size_t n) {
    return n == nvr ? floor_set_reals(c, vr, nvr, values) : ERROR;
}

int fmi3SetInt32(void *c, const unsigned *vr, size_t nvr, const int *values, size_t n) {
    return n == nvr ? floor_set_integers(c, N_REAL, vr, nvr, values) : ERROR;
}

int fmi3GetFloat64(void *c, const unsigned *vr, size_t nvr, double *values, size_t n) {
    return n == nvr ? floor_get_reals(c, vr, nvr, values) : ERROR;
}

int fmi3DoStep(void *c, double t, double h, bool no_prior, bool *event_needed, bool *terminate, bool *early_return,
               double *last_time) {
    (void)no_prior;
    int status = floor_step(c, t, h);
    *event_needed = *terminate = *early_return = false;
    *last_time = ((Instance *)c)->time;
    return status;
}
