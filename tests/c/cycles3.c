/* The FMI 3.0 functions of an FMU binary, loaded with dlopen as a C importer does: repeated
 *   instantiate (Co-Simulation, and Model Exchange where offered) / initialise / step or
 *   integrate / free    and    get / serialize / restore / free state
 * cycles, with refused calls among them. tests/test_memory.py runs it under valgrind memcheck.
 * The few FMI 3.0 types it uses are in fmi3.h, so the program needs no FMI headers. */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include "dl.h"
#include "fmi3.h"

int main(int argc, char **argv) {
    if (argc != 6) {
        fprintf(stderr, "usage: %s BINARY TOKEN RESOURCE_PATH CYCLES N_STATES\n", argv[0]);
        return 2;
    }
    const char *token = argv[2], *resources = argv[3];
    int cycles = atoi(argv[4]);
    size_t n_states = (size_t)atoi(argv[5]);
    library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    BIND(Instance, fmi3InstantiateCoSimulation, (const char *, const char *, const char *, bool, bool, bool, bool,
                                                 const unsigned *, size_t, void *, LogMessage, void *));
    BIND(Instance, fmi3InstantiateModelExchange, (const char *, const char *, const char *, bool, bool, void *,
                                                  LogMessage));
    BIND(void, fmi3FreeInstance, (Instance));
    BIND(int, fmi3EnterInitializationMode, (Instance, bool, double, double, bool, double));
    BIND(int, fmi3ExitInitializationMode, (Instance));
    BIND(int, fmi3Terminate, (Instance));
    BIND(int, fmi3Reset, (Instance));
    BIND(int, fmi3GetFloat64, (Instance, const unsigned *, size_t, double *, size_t));
    BIND(int, fmi3DoStep, (Instance, double, double, bool, bool *, bool *, bool *, double *));
    BIND(int, fmi3UpdateDiscreteStates, (Instance, bool *, bool *, bool *, bool *, bool *, double *));
    BIND(int, fmi3EnterContinuousTimeMode, (Instance));
    BIND(int, fmi3SetTime, (Instance, double));
    BIND(int, fmi3GetContinuousStates, (Instance, double *, size_t));
    BIND(int, fmi3SetContinuousStates, (Instance, const double *, size_t));
    BIND(int, fmi3GetContinuousStateDerivatives, (Instance, double *, size_t));
    BIND(int, fmi3GetFMUState, (Instance, State *));
    BIND(int, fmi3SetFMUState, (Instance, State));
    BIND(int, fmi3FreeFMUState, (Instance, State *));
    BIND(int, fmi3SerializedFMUStateSize, (Instance, State, size_t *));
    BIND(int, fmi3SerializeFMUState, (Instance, State, unsigned char *, size_t));
    BIND(int, fmi3DeserializeFMUState, (Instance, const unsigned char *, size_t, State *));

    unsigned refs[4] = {0, 1, 2, 3};
    double values[4], x[16], dx[16];
    bool flags[5];
    double last;
    const double h = 0.01;
    if (n_states > 16) return 2;

    for (int k = 0; k < cycles; k++) {
        Instance c = fmi3InstantiateCoSimulation("cycle", token, resources, false, k % 2, false, false, NULL, 0,
                                                 NULL, log_message, NULL);
        if (!c) { fprintf(stderr, "fmi3InstantiateCoSimulation failed\n"); return 3; }
        CHECK(fmi3EnterInitializationMode(c, false, 0.0, 0.0, true, 100.0));
        CHECK(fmi3ExitInitializationMode(c));
        for (int i = 0; i < 10; i++) {
            CHECK(fmi3DoStep(c, i * h, h, true, &flags[0], &flags[1], &flags[2], &last));
            CHECK(fmi3GetFloat64(c, refs, 4, values, 4));
        }
        if (k % 10 == 0) {
            /* Error paths allocate messages; a kept state must be freed with the instance. */
            int before = logged_errors;
            if (fmi3DoStep(c, 99.0, h, true, &flags[0], &flags[1], &flags[2], &last) != ERROR) return 4;
            if (fmi3GetFloat64(c, refs, 4, values, 3) != ERROR || logged_errors < before + 2) return 4;
            State kept = NULL;
            CHECK(fmi3GetFMUState(c, &kept));
        }
        CHECK(fmi3Terminate(c));
        fmi3FreeInstance(c);
        if (n_states == 0) continue;
        /* Model Exchange: a few explicit Euler steps through the state vector. */
        Instance m = fmi3InstantiateModelExchange("me", token, resources, false, false, NULL, log_message);
        if (!m) { fprintf(stderr, "fmi3InstantiateModelExchange failed\n"); return 3; }
        CHECK(fmi3EnterInitializationMode(m, true, 1e-6, 0.0, false, 0.0));
        CHECK(fmi3ExitInitializationMode(m));
        CHECK(fmi3UpdateDiscreteStates(m, &flags[0], &flags[1], &flags[2], &flags[3], &flags[4], &last));
        CHECK(fmi3EnterContinuousTimeMode(m));
        for (int i = 0; i < 10; i++) {
            CHECK(fmi3GetContinuousStates(m, x, n_states));
            CHECK(fmi3GetContinuousStateDerivatives(m, dx, n_states));
            for (size_t j = 0; j < n_states; j++) x[j] += h * dx[j];
            CHECK(fmi3SetTime(m, (i + 1) * h));
            CHECK(fmi3SetContinuousStates(m, x, n_states));
        }
        fmi3FreeInstance(m);
    }

    Instance c = fmi3InstantiateCoSimulation("states", token, resources, false, false, false, false, NULL, 0,
                                             NULL, log_message, NULL);
    if (!c) return 3;
    CHECK(fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0));
    CHECK(fmi3ExitInitializationMode(c));
    for (int k = 0; k < cycles; k++) {
        CHECK(fmi3DoStep(c, k * h, h, true, &flags[0], &flags[1], &flags[2], &last));
        State state = NULL, copy = NULL;
        CHECK(fmi3GetFMUState(c, &state));
        CHECK(fmi3GetFMUState(c, &state)); /* overwrite in place */
        size_t size = 0;
        CHECK(fmi3SerializedFMUStateSize(c, state, &size));
        unsigned char *bytes = malloc(size);
        CHECK(fmi3SerializeFMUState(c, state, bytes, size));
        CHECK(fmi3DeserializeFMUState(c, bytes, size, &copy));
        bytes[size / 2] ^= 1;
        if (fmi3DeserializeFMUState(c, bytes, size, &copy) != ERROR) return 4;
        free(bytes);
        CHECK(fmi3SetFMUState(c, copy));
        CHECK(fmi3FreeFMUState(c, &state));
        CHECK(fmi3FreeFMUState(c, &copy));
        if (state || copy) return 4;
    }
    CHECK(fmi3Reset(c));
    fmi3FreeInstance(c);
    if (dlclose(library) != 0) { fprintf(stderr, "dlclose: %s\n", dlerror()); return 5; }
    printf("%d cycles, %d error messages\n", cycles, logged_errors);
    return 0;
}
