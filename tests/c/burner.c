/* Burner: a compute-bound Co-Simulation FMU for the parallel-stepping tests, and a witness of how
 * it is called. x' = -k x + u, integrated by `work` explicit Euler substeps per fmi2DoStep.
 * Outputs: y = x (no feedthrough, vr 0), z = g u + x (direct feedthrough of u, vr 4) and main (vr 6:
 * 1 where the last fmi2DoStep ran on the process's main thread), peers (vr 7: how many other instances
 * were alive in the process when it was instantiated, counted in an environment variable, which is
 * process-wide even where each importer loads its own copy of this library); input u (vr 1); parameters work
 * (Integer, vr 2), k (vr 3) and g (vr 5, default 2). Every call after fmi2Instantiate
 * must come from the thread that instantiated the instance, and never while another call on it
 * runs: otherwise the call fails (fmi2FreeInstance aborts the process), so that a test run that
 * breaks either rule fails. Test data,
 * not a model; every FMI 2.0 common and Co-Simulation function is exported because importers
 * look them all up. */
#define _GNU_SOURCE
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "fmi2.h"

typedef struct {
    double time, x, u, k, g, main, peers;
    int work;
    pthread_t owner;
    int busy;
} Burner;

/* The caller is the instantiating thread and nobody else is inside: then the call may proceed. */
static int enter(Burner *b) {
    if (!pthread_equal(pthread_self(), b->owner)) return 0;
    return __atomic_exchange_n(&b->busy, 1, __ATOMIC_ACQUIRE) == 0;
}
static fmi2Status leave(Burner *b, fmi2Status s) {
    __atomic_store_n(&b->busy, 0, __ATOMIC_RELEASE);
    return s;
}
#define ENTER(c)                    \
    Burner *b = c;                  \
    if (!enter(b)) return fmi2Error;

static void defaults(Burner *b) {
    b->x = 1.0;
    b->u = 0.0;
    b->k = 1.0;
    b->g = 2.0;
    b->work = 20000;
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String *cats) {
    ENTER(c);
    return leave(b, fmi2OK);
}
EXPORT fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String resources,
                                     const void *functions, fmi2Boolean visible, fmi2Boolean logging) {
    Burner *b = calloc(1, sizeof(Burner));
    if (!b) return NULL;
    defaults(b);
    b->owner = pthread_self();
    /* Best effort: the counter is for tests that never instantiate two at the same instant. */
    const char *alive = getenv("BURNER_ALIVE");
    int n = alive ? atoi(alive) : 0;
    b->peers = n;
    char text[16];
    snprintf(text, sizeof text, "%d", n + 1);
    setenv("BURNER_ALIVE", text, 1);
    return b;
}
EXPORT void fmi2FreeInstance(fmi2Component c) {
    Burner *b = c;
    if (!b) return;
    /* Freed from another thread, or during a call: a test must see it, so the process ends. */
    if (!enter(b)) abort();
    const char *alive = getenv("BURNER_ALIVE");
    char text[16];
    snprintf(text, sizeof text, "%d", alive && atoi(alive) > 0 ? atoi(alive) - 1 : 0);
    setenv("BURNER_ALIVE", text, 1);
    free(b);
}
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean defined, fmi2Real tolerance,
                                      fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    ENTER(c);
    b->time = start;
    return leave(b, fmi2OK);
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ENTER(c);
    return leave(b, fmi2OK);
}
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    ENTER(c);
    return leave(b, fmi2OK);
}
EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    ENTER(c);
    return leave(b, fmi2OK);
}
EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    ENTER(c);
    defaults(b);
    return leave(b, fmi2OK);
}
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Real *v) {
    ENTER(c);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = b->x;
        else if (vr[i] == 1) v[i] = b->u;
        else if (vr[i] == 3) v[i] = b->k;
        else if (vr[i] == 4) v[i] = b->g * b->u + b->x;
        else if (vr[i] == 5) v[i] = b->g;
        else if (vr[i] == 6) v[i] = b->main;
        else if (vr[i] == 7) v[i] = b->peers;
        else return leave(b, fmi2Error);
    }
    return leave(b, fmi2OK);
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Integer *v) {
    ENTER(c);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 2) return leave(b, fmi2Error);
        v[i] = b->work;
    }
    return leave(b, fmi2OK);
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Boolean *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2String *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Real *v) {
    ENTER(c);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 1) b->u = v[i];
        else if (vr[i] == 3) b->k = v[i];
        else if (vr[i] == 5) b->g = v[i];
        else return leave(b, fmi2Error);
    }
    return leave(b, fmi2OK);
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Integer *v) {
    ENTER(c);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 2 || v[i] < 1) return leave(b, fmi2Error);
        b->work = v[i];
    }
    return leave(b, fmi2OK);
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Boolean *v) {
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2String *v) {
    return n ? fmi2Error : fmi2OK;
}
FMI2_REFUSED_STATE_AND_DERIVATIVES
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    ENTER(c);
    double dt = h / b->work;
    for (int i = 0; i < b->work; i++) b->x += dt * (b->u - b->k * b->x);
    b->time = t + h;
    b->main = syscall(SYS_gettid) == getpid();
    return leave(b, fmi2OK);
}
FMI2_REFUSED_CANCEL_AND_STATUS
