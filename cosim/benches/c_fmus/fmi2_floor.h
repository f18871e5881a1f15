/* The least an FMI 2.0 Co-Simulation FMU needs for c_loop.c, over floor_instance.h:
 * instantiate / setup / initialization / get / set / step / terminate / free. */
#include "floor_instance.h"

void *fmi2Instantiate(const char *name, int type, const char *guid, const char *resources,
                      const Callbacks *callbacks, int visible, int logging) {
    (void)name; (void)type; (void)guid; (void)resources; (void)callbacks; (void)visible; (void)logging;
    return floor_new();
}

void fmi2FreeInstance(void *c) { free(c); }

int fmi2SetupExperiment(void *c, int tolerance_defined, double tolerance, double start, int stop_defined,
                        double stop) {
    (void)tolerance_defined; (void)tolerance; (void)stop_defined; (void)stop;
    ((Instance *)c)->time = start;
    return OK;
}

int fmi2EnterInitializationMode(void *c) { (void)c; return OK; }
int fmi2ExitInitializationMode(void *c) { floor_start(c); return OK; }
int fmi2Terminate(void *c) { (void)c; return OK; }

int fmi2SetReal(void *c, const unsigned *vr, size_t n, const double *values) {
    return floor_set_reals(c, vr, n, values);
}

int fmi2SetInteger(void *c, const unsigned *vr, size_t n, const int *values) {
    return floor_set_integers(c, 0, vr, n, values);
}

int fmi2GetReal(void *c, const unsigned *vr, size_t n, double *values) { return floor_get_reals(c, vr, n, values); }

int fmi2DoStep(void *c, double t, double h, int no_prior) {
    (void)no_prior;
    return floor_step(c, t, h);
}
