/* Loads an FMU binary with dlopen, as an importer written in C does, and repeats
 *   instantiate / initialise / step / free    and    get / serialize / restore / free state
 * cycles. tests/test_memory.py runs it under valgrind memcheck: no leak, no invalid access.
 * The few FMI 2.0 types are declared here so the program needs no headers. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include "dl.h"

typedef void *Component;
typedef void *State;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocate)(size_t, size_t);
    void (*free)(void *);
    void (*step_finished)(void *, int);
    void *environment;
} Callbacks;

enum { OK = 0, ERROR = 3, CO_SIMULATION = 1 };

static int logged_errors;

static void logger(void *env, const char *name, int status, const char *category, const char *format, ...) {
    (void)env; (void)name; (void)category;
    if (status >= ERROR) logged_errors++;
    va_list args;
    va_start(args, format);
    char line[1024];
    vsnprintf(line, sizeof line, format, args);
    va_end(args);
}


int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: %s BINARY GUID RESOURCE_URI CYCLES\n", argv[0]);
        return 2;
    }
    const char *guid = argv[2], *resources = argv[3];
    int cycles = atoi(argv[4]);
    library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    BIND(Component, fmi2Instantiate, (const char *, int, const char *, const char *, const Callbacks *, int, int));
    BIND(void, fmi2FreeInstance, (Component));
    BIND(int, fmi2SetupExperiment, (Component, int, double, double, int, double));
    BIND(int, fmi2EnterInitializationMode, (Component));
    BIND(int, fmi2ExitInitializationMode, (Component));
    BIND(int, fmi2Terminate, (Component));
    BIND(int, fmi2Reset, (Component));
    BIND(int, fmi2GetReal, (Component, const unsigned *, size_t, double *));
    BIND(int, fmi2DoStep, (Component, double, double, int));
    BIND(int, fmi2GetFMUstate, (Component, State *));
    BIND(int, fmi2SetFMUstate, (Component, State));
    BIND(int, fmi2FreeFMUstate, (Component, State *));
    BIND(int, fmi2SerializedFMUstateSize, (Component, State, size_t *));
    BIND(int, fmi2SerializeFMUstate, (Component, State, char *, size_t));
    BIND(int, fmi2DeSerializeFMUstate, (Component, const char *, size_t, State *));

    Callbacks callbacks = {logger, calloc, free, NULL, NULL};
    unsigned refs[4] = {0, 1, 2, 3};
    double values[4];
    const double h = 0.01;

    for (int k = 0; k < cycles; k++) {
        Component c = fmi2Instantiate("cycle", CO_SIMULATION, guid, resources, &callbacks, 0, k % 2);
        if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 3; }
        CHECK(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
        CHECK(fmi2EnterInitializationMode(c));
        CHECK(fmi2ExitInitializationMode(c));
        for (int i = 0; i < 10; i++) {
            CHECK(fmi2DoStep(c, i * h, h, 1));
            CHECK(fmi2GetReal(c, refs, 4, values));
        }
        if (k % 10 == 0) {
            /* Error paths allocate messages; a kept state must be freed with the instance. */
            int before = logged_errors;
            if (fmi2DoStep(c, 99.0, h, 1) != ERROR || logged_errors == before) return 4;
            State kept = NULL;
            CHECK(fmi2GetFMUstate(c, &kept));
        }
        CHECK(fmi2Terminate(c));
        fmi2FreeInstance(c);
    }

    Component c = fmi2Instantiate("states", CO_SIMULATION, guid, resources, &callbacks, 0, 0);
    if (!c) return 3;
    CHECK(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
    CHECK(fmi2EnterInitializationMode(c));
    CHECK(fmi2ExitInitializationMode(c));
    for (int k = 0; k < cycles; k++) {
        CHECK(fmi2DoStep(c, k * h, h, 1));
        State state = NULL, copy = NULL;
        CHECK(fmi2GetFMUstate(c, &state));
        CHECK(fmi2GetFMUstate(c, &state)); /* overwrite in place */
        size_t size = 0;
        CHECK(fmi2SerializedFMUstateSize(c, state, &size));
        char *bytes = malloc(size);
        CHECK(fmi2SerializeFMUstate(c, state, bytes, size));
        CHECK(fmi2DeSerializeFMUstate(c, bytes, size, &copy));
        bytes[size / 2] ^= 1;
        if (fmi2DeSerializeFMUstate(c, bytes, size, &copy) != ERROR) return 4;
        free(bytes);
        CHECK(fmi2SetFMUstate(c, copy));
        CHECK(fmi2FreeFMUstate(c, &state));
        CHECK(fmi2FreeFMUstate(c, &copy));
        if (state || copy) return 4;
    }
    CHECK(fmi2Reset(c));
    fmi2FreeInstance(c);
    if (dlclose(library) != 0) { fprintf(stderr, "dlclose: %s\n", dlerror()); return 5; }
    printf("%d cycles, %d error messages\n", cycles, logged_errors);
    return 0;
}
