/* The clocked FMU's FMI 3.0 functions, loaded with dlopen as a C importer does: repeated
 *   instantiate (Model Exchange) / initialise (the clock's interval) / ticks of the clock / free
 * cycles, with refused calls among them (a clocked output outside a tick, an open tick left) and
 * an FMU state taken during a tick, serialized and restored. tests/test_memory.py runs it under
 * valgrind memcheck. */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include "dl.h"
#include "fmi3.h"

int main(int argc, char **argv) {
    if (argc != 8) {
        fprintf(stderr, "usage: %s BINARY TOKEN RESOURCE_PATH CYCLES CLOCK_VR FIRST_INPUT_VR OUTPUT_VR\n", argv[0]);
        return 2;
    }
    const char *token = argv[2], *resources = argv[3];
    int cycles = atoi(argv[4]);
    unsigned clock = (unsigned)atoi(argv[5]), first_input = (unsigned)atoi(argv[6]);
    unsigned output = (unsigned)atoi(argv[7]);
    library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    BIND(Instance, fmi3InstantiateModelExchange, (const char *, const char *, const char *, bool, bool, void *,
                                                  LogMessage));
    BIND(void, fmi3FreeInstance, (Instance));
    BIND(int, fmi3EnterInitializationMode, (Instance, bool, double, double, bool, double));
    BIND(int, fmi3ExitInitializationMode, (Instance));
    BIND(int, fmi3EnterEventMode, (Instance));
    BIND(int, fmi3Terminate, (Instance));
    BIND(int, fmi3GetFloat64, (Instance, const unsigned *, size_t, double *, size_t));
    BIND(int, fmi3SetFloat64, (Instance, const unsigned *, size_t, const double *, size_t));
    BIND(int, fmi3SetClock, (Instance, const unsigned *, size_t, const bool *));
    BIND(int, fmi3GetIntervalDecimal, (Instance, const unsigned *, size_t, double *, int *));
    BIND(int, fmi3UpdateDiscreteStates, (Instance, bool *, bool *, bool *, bool *, bool *, double *));
    BIND(int, fmi3EnterContinuousTimeMode, (Instance));
    BIND(int, fmi3SetTime, (Instance, double));
    BIND(int, fmi3GetFMUState, (Instance, State *));
    BIND(int, fmi3SetFMUState, (Instance, State));
    BIND(int, fmi3FreeFMUState, (Instance, State *));
    BIND(int, fmi3SerializedFMUStateSize, (Instance, State, size_t *));
    BIND(int, fmi3SerializeFMUState, (Instance, State, unsigned char *, size_t));
    BIND(int, fmi3DeserializeFMUState, (Instance, const unsigned char *, size_t, State *));

    unsigned inputs[4] = {first_input, first_input + 1, first_input + 2, first_input + 3};
    const bool on = true;
    bool flags[5];
    double next, interval, u, q[4];
    int qualifier;

    for (int k = 0; k < cycles; k++) {
        Instance m = fmi3InstantiateModelExchange("ticks", token, resources, false, k % 2, NULL, log_message);
        if (!m) { fprintf(stderr, "fmi3InstantiateModelExchange failed\n"); return 3; }
        CHECK(fmi3EnterInitializationMode(m, false, 0.0, 0.0, false, 0.0));
        CHECK(fmi3GetIntervalDecimal(m, &clock, 1, &interval, &qualifier));
        CHECK(fmi3ExitInitializationMode(m));
        for (int i = 0; i < 10; i++) {
            if (i > 0) {
                CHECK(fmi3SetTime(m, i * interval));
                CHECK(fmi3EnterEventMode(m));
            }
            for (int j = 0; j < 4; j++) q[j] = 0.1 * (i + j);
            CHECK(fmi3SetClock(m, &clock, 1, &on));
            CHECK(fmi3SetFloat64(m, inputs, 4, q, 4));
            CHECK(fmi3GetFloat64(m, &output, 1, &u, 1));
            if (k % 10 == 0 && i == 5) {
                /* An FMU state in the middle of a tick: serialized, restored, freed. */
                State state = NULL, copy = NULL;
                size_t size = 0;
                CHECK(fmi3GetFMUState(m, &state));
                CHECK(fmi3SerializedFMUStateSize(m, state, &size));
                unsigned char *bytes = malloc(size);
                CHECK(fmi3SerializeFMUState(m, state, bytes, size));
                CHECK(fmi3DeserializeFMUState(m, bytes, size, &copy));
                free(bytes);
                CHECK(fmi3SetFMUState(m, copy));
                CHECK(fmi3FreeFMUState(m, &state));
                CHECK(fmi3FreeFMUState(m, &copy));
                /* Error paths allocate messages: leaving the open tick is refused. */
                int before = logged_errors;
                if (fmi3EnterContinuousTimeMode(m) != ERROR || logged_errors != before + 1) return 4;
            }
            CHECK(fmi3UpdateDiscreteStates(m, &flags[0], &flags[1], &flags[2], &flags[3], &flags[4], &next));
            CHECK(fmi3EnterContinuousTimeMode(m));
        }
        if (k % 10 == 0) {
            int before = logged_errors;
            if (fmi3GetFloat64(m, &output, 1, &u, 1) != ERROR || logged_errors != before + 1) return 4;
            State kept = NULL; /* freed with the instance */
            CHECK(fmi3GetFMUState(m, &kept));
        }
        CHECK(fmi3Terminate(m));
        fmi3FreeInstance(m);
    }
    if (dlclose(library) != 0) { fprintf(stderr, "dlclose: %s\n", dlerror()); return 5; }
    printf("%d cycles, %d error messages\n", cycles, logged_errors);
    return 0;
}
