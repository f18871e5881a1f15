/* The floor cosim is measured against: a hand-written C master that makes the calls cosim makes
 * for a Gauss-Seidel loop of Co-Simulation FMUs of FMI 2.0 or 3.0, and nothing else. It reads a plan (written by
 * scripts/bench_floor.py from an SSP): the FMUs, their start values, and the connections in stage
 * order. At every communication point, as cosim's zero-delay Gauss-Seidel does it: each FMU in
 * stage order gets the inputs that earlier stages feed (one fmi2SetReal or fmi3SetFloat64) and
 * gives its connected outputs (one fmi2GetReal or fmi3GetFloat64); then each gets the inputs that
 * its own or later stages feed (one set); then every FMU steps. It prints
 * the stepping loop's nanoseconds per step and the last values read, so that the script can check
 * it computed what cosim computes.
 *
 * Plan lines:
 *   fmu NAME LIBRARY GUID RESOURCE_URI               (FMI 2.0)
 *   fmu3 NAME LIBRARY TOKEN RESOURCE_PATH            (FMI 3.0)
 *   real NAME VR VALUE | integer NAME VR VALUE      (start values, in order)
 *   link FROM_NAME FROM_VR TO_NAME TO_VR           (Real / Float64 connections)
 * FMUs are listed in stage order. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2_types.h"

typedef void *Component;

typedef int (*GetReal)(Component, const unsigned *, size_t, double *);
typedef int (*SetReal)(Component, const unsigned *, size_t, const double *);
typedef int (*DoStep)(Component, double, double, int);
typedef int (*GetFloat64)(Component, const unsigned *, size_t, double *, size_t);
typedef int (*SetFloat64)(Component, const unsigned *, size_t, const double *, size_t);
typedef int (*DoStep3)(Component, double, double, bool, bool *, bool *, bool *, double *);

enum { MAX_FMUS = 8, MAX_VALUES = 64 };

typedef struct {
    char name[64];
    void *library;
    Component c;
    int fmi3;
    GetReal get_real;
    SetReal set_real;
    DoStep do_step;
    GetFloat64 get_float64;
    SetFloat64 set_float64;
    DoStep3 do_step3;
    /* inputs fed by earlier stages [0] and by this or later stages [1]: value references, and
     * where each value comes from (an index into `bus`) */
    unsigned in_vr[2][MAX_VALUES];
    int in_source[2][MAX_VALUES];
    double in_value[2][MAX_VALUES];
    size_t inputs[2];
    /* outputs read each point, into bus[out_start ...] */
    unsigned out_vr[MAX_VALUES];
    size_t outputs, out_start;
} Fmu;

static Fmu fmus[MAX_FMUS];
static size_t count;
static double bus[MAX_FMUS * MAX_VALUES];

static void logger(void *env, const char *name, int status, const char *category, const char *format, ...) {
    (void)env; (void)category;
    if (status > WARNING) {
        va_list args;
        va_start(args, format);
        fprintf(stderr, "%s: ", name);
        vfprintf(stderr, format, args);
        fputc('\n', stderr);
        va_end(args);
    }
}

static void *symbol(void *library, const char *name) {
    void *f = dlsym(library, name);
    if (!f) { fprintf(stderr, "missing %s\n", name); exit(2); }
    return f;
}

#define CHECK(call) do { if ((call) > WARNING) { fprintf(stderr, "%s failed\n", #call); exit(3); } } while (0)

static Fmu *find(const char *name) {
    for (size_t i = 0; i < count; i++)
        if (strcmp(fmus[i].name, name) == 0) return &fmus[i];
    fprintf(stderr, "unknown FMU %s\n", name);
    exit(2);
}

/* The output slot of (fmu, vr), added if new. */
static size_t output_slot(Fmu *f, unsigned vr) {
    for (size_t i = 0; i < f->outputs; i++)
        if (f->out_vr[i] == vr) return i;
    f->out_vr[f->outputs] = vr;
    return f->outputs++;
}

static void logger3(void *env, int status, const char *category, const char *message) {
    (void)category;
    if (status > WARNING) fprintf(stderr, "%s: %s\n", ((Fmu *)env)->name, message);
}

static Callbacks callbacks = {logger, calloc, free, NULL, NULL};

/* The three calls of a step in either version: a branch the loop always takes the same way. */
static inline int set_reals(Fmu *f, const unsigned *vr, size_t n, const double *values) {
    return f->fmi3 ? f->set_float64(f->c, vr, n, values, n) : f->set_real(f->c, vr, n, values);
}

static inline int get_reals(Fmu *f, const unsigned *vr, size_t n, double *values) {
    return f->fmi3 ? f->get_float64(f->c, vr, n, values, n) : f->get_real(f->c, vr, n, values);
}

static inline int do_step(Fmu *f, double t, double h) {
    if (!f->fmi3) return f->do_step(f->c, t, h, 1);
    bool event, terminate, early;
    double last;
    return f->do_step3(f->c, t, h, true, &event, &terminate, &early, &last);
}

static void open_fmu(Fmu *f, int fmi3, const char *library, const char *token, const char *resources) {
    f->fmi3 = fmi3;
    f->library = dlopen(library, RTLD_NOW | RTLD_LOCAL);
    if (!f->library) { fprintf(stderr, "%s\n", dlerror()); exit(2); }
    if (fmi3) {
        Component (*instantiate)(const char *, const char *, const char *, bool, bool, bool, bool, const unsigned *,
                                 size_t, void *, void *, void *) = symbol(f->library, "fmi3InstantiateCoSimulation");
        f->get_float64 = (GetFloat64)symbol(f->library, "fmi3GetFloat64");
        f->set_float64 = (SetFloat64)symbol(f->library, "fmi3SetFloat64");
        f->do_step3 = (DoStep3)symbol(f->library, "fmi3DoStep");
        f->c = instantiate(f->name, token, resources, false, false, false, false, NULL, 0, f, logger3, NULL);
    } else {
        Component (*instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int) =
            symbol(f->library, "fmi2Instantiate");
        f->get_real = (GetReal)symbol(f->library, "fmi2GetReal");
        f->set_real = (SetReal)symbol(f->library, "fmi2SetReal");
        f->do_step = (DoStep)symbol(f->library, "fmi2DoStep");
        f->c = instantiate(f->name, CO_SIMULATION, token, resources, &callbacks, 0, 0);
    }
    if (!f->c) { fprintf(stderr, "instantiating %s failed\n", f->name); exit(3); }
}

static void read_plan(const char *path, double stop) {
    FILE *plan = fopen(path, "r");
    if (!plan) { perror(path); exit(2); }
    char kind[16], name[64], other[64], library[4096], guid[256], uri[4096];
    /* Links refer to output slots, resolved to bus positions once every FMU's outputs are known. */
    struct { Fmu *from; size_t slot; Fmu *to; int late; size_t input; } links[MAX_FMUS * MAX_VALUES];
    size_t link_count = 0;
    while (fscanf(plan, "%15s", kind) == 1) {
        if (strcmp(kind, "fmu") == 0 || strcmp(kind, "fmu3") == 0) {
            if (fscanf(plan, "%63s %4095s %255s %4095s", name, library, guid, uri) != 4) exit(2);
            if (count == MAX_FMUS) { fprintf(stderr, "more than %d FMUs\n", MAX_FMUS); exit(2); }
            Fmu *f = &fmus[count++];
            strcpy(f->name, name);
            open_fmu(f, kind[3] == '3', library, guid, uri);
            if (!f->fmi3) {
                int (*setup)(Component, int, double, double, int, double) = symbol(f->library, "fmi2SetupExperiment");
                CHECK(setup(f->c, 0, 0.0, 0.0, 1, stop));
            }
        } else if (strcmp(kind, "real") == 0 || strcmp(kind, "integer") == 0) {
            unsigned vr;
            double value;
            if (fscanf(plan, "%63s %u %lf", name, &vr, &value) != 3) exit(2);
            Fmu *f = find(name);
            int v = (int)value;
            if (kind[0] == 'r') {
                CHECK(set_reals(f, &vr, 1, &value));
            } else if (f->fmi3) {
                int (*set_int32)(Component, const unsigned *, size_t, const int *, size_t) =
                    symbol(f->library, "fmi3SetInt32");
                CHECK(set_int32(f->c, &vr, 1, &v, 1));
            } else {
                int (*set_integer)(Component, const unsigned *, size_t, const int *) = symbol(f->library, "fmi2SetInteger");
                CHECK(set_integer(f->c, &vr, 1, &v));
            }
        } else if (strcmp(kind, "link") == 0) {
            unsigned from_vr, to_vr;
            if (fscanf(plan, "%63s %u %63s %u", name, &from_vr, other, &to_vr) != 4) exit(2);
            Fmu *from = find(name), *to = find(other);
            int late = from >= to; /* FMUs are in stage order */
            links[link_count].from = from;
            links[link_count].slot = output_slot(from, from_vr);
            links[link_count].to = to;
            links[link_count].late = late;
            links[link_count].input = to->inputs[late];
            to->in_vr[late][to->inputs[late]++] = to_vr;
            link_count++;
        } else {
            fprintf(stderr, "unknown plan line %s\n", kind);
            exit(2);
        }
    }
    fclose(plan);
    size_t start = 0;
    for (size_t i = 0; i < count; i++) {
        fmus[i].out_start = start;
        start += fmus[i].outputs;
    }
    for (size_t l = 0; l < link_count; l++)
        links[l].to->in_source[links[l].late][links[l].input] = (int)(links[l].from->out_start + links[l].slot);
}

static inline void set_inputs(Fmu *f, int late) {
    size_t n = f->inputs[late];
    if (!n) return;
    for (size_t j = 0; j < n; j++) f->in_value[late][j] = bus[f->in_source[late][j]];
    CHECK(set_reals(f, f->in_vr[late], n, f->in_value[late]));
}

/* One communication point in stage order. */
static inline void exchange(void) {
    for (size_t i = 0; i < count; i++) {
        Fmu *f = &fmus[i];
        set_inputs(f, 0);
        if (f->outputs) CHECK(get_reals(f, f->out_vr, f->outputs, &bus[f->out_start]));
    }
    for (size_t i = 0; i < count; i++) set_inputs(&fmus[i], 1);
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: %s PLAN STEPS H\n", argv[0]);
        return 2;
    }
    long steps = atol(argv[2]);
    double h = atof(argv[3]);
    read_plan(argv[1], steps * h);
    for (size_t i = 0; i < count; i++) {
        if (fmus[i].fmi3) {
            int (*enter3)(Component, bool, double, double, bool, double) =
                symbol(fmus[i].library, "fmi3EnterInitializationMode");
            CHECK(enter3(fmus[i].c, false, 0.0, 0.0, true, steps * h));
        } else {
            int (*enter)(Component) = symbol(fmus[i].library, "fmi2EnterInitializationMode");
            CHECK(enter(fmus[i].c));
        }
    }
    exchange();
    for (size_t i = 0; i < count; i++) {
        int (*exit_init)(Component) =
            symbol(fmus[i].library, fmus[i].fmi3 ? "fmi3ExitInitializationMode" : "fmi2ExitInitializationMode");
        CHECK(exit_init(fmus[i].c));
    }
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long k = 0; k < steps; k++) {
        /* Time from the step count, as cosim's grid: t_k = k h. */
        double t = (double)k * h;
        exchange();
        for (size_t i = 0; i < count; i++) CHECK(do_step(&fmus[i], t, h));
    }
    exchange();
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double ns = ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec)) / (double)steps;
    printf("%.1f ns per step\n", ns);
    for (size_t i = 0; i < count; i++)
        for (size_t j = 0; j < fmus[i].outputs; j++)
            printf("%s %u %.17g\n", fmus[i].name, fmus[i].out_vr[j], bus[fmus[i].out_start + j]);
    for (size_t i = 0; i < count; i++) {
        int v3 = fmus[i].fmi3;
        int (*terminate)(Component) = symbol(fmus[i].library, v3 ? "fmi3Terminate" : "fmi2Terminate");
        void (*free_instance)(Component) = symbol(fmus[i].library, v3 ? "fmi3FreeInstance" : "fmi2FreeInstance");
        CHECK(terminate(fmus[i].c));
        free_instance(fmus[i].c);
    }
    return 0;
}
