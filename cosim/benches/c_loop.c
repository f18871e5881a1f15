/* The floor cosim is measured against: a hand-written C master that makes the calls cosim makes
 * for a Gauss-Seidel loop of Co-Simulation FMUs, and nothing else. It reads a plan (written by
 * scripts/bench_floor.py from an SSP): the FMUs, their start values, and the connections in stage
 * order. At every communication point, as cosim's zero-delay Gauss-Seidel does it: each FMU in
 * stage order gets the inputs that earlier stages feed (one fmi2SetReal) and gives its connected
 * outputs (one fmi2GetReal); then each gets the inputs that its own or later stages feed (one
 * fmi2SetReal); then every FMU steps. It prints
 * the stepping loop's nanoseconds per step and the last values read, so that the script can check
 * it computed what cosim computes.
 *
 * Plan lines:
 *   fmu NAME LIBRARY GUID RESOURCE_URI
 *   real NAME VR VALUE | integer NAME VR VALUE      (start values, in order)
 *   link FROM_NAME FROM_VR TO_NAME TO_VR           (Real connections)
 * FMUs are listed in stage order. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2_types.h"

typedef void *Component;

typedef int (*GetReal)(Component, const unsigned *, size_t, double *);
typedef int (*SetReal)(Component, const unsigned *, size_t, const double *);
typedef int (*DoStep)(Component, double, double, int);

enum { MAX_FMUS = 8, MAX_VALUES = 64 };

typedef struct {
    char name[64];
    void *library;
    Component c;
    GetReal get_real;
    SetReal set_real;
    DoStep do_step;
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

static Callbacks callbacks = {logger, calloc, free, NULL, NULL};

static void read_plan(const char *path, double stop) {
    FILE *plan = fopen(path, "r");
    if (!plan) { perror(path); exit(2); }
    char kind[16], name[64], other[64], library[4096], guid[256], uri[4096];
    /* Links refer to output slots, resolved to bus positions once every FMU's outputs are known. */
    struct { Fmu *from; size_t slot; Fmu *to; int late; size_t input; } links[MAX_FMUS * MAX_VALUES];
    size_t link_count = 0;
    while (fscanf(plan, "%15s", kind) == 1) {
        if (strcmp(kind, "fmu") == 0) {
            if (fscanf(plan, "%63s %4095s %255s %4095s", name, library, guid, uri) != 4) exit(2);
            Fmu *f = &fmus[count++];
            strcpy(f->name, name);
            f->library = dlopen(library, RTLD_NOW | RTLD_LOCAL);
            if (!f->library) { fprintf(stderr, "%s\n", dlerror()); exit(2); }
            Component (*instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int) =
                symbol(f->library, "fmi2Instantiate");
            int (*setup)(Component, int, double, double, int, double) = symbol(f->library, "fmi2SetupExperiment");
            f->get_real = (GetReal)symbol(f->library, "fmi2GetReal");
            f->set_real = (SetReal)symbol(f->library, "fmi2SetReal");
            f->do_step = (DoStep)symbol(f->library, "fmi2DoStep");
            f->c = instantiate(name, CO_SIMULATION, guid, uri, &callbacks, 0, 0);
            if (!f->c) { fprintf(stderr, "fmi2Instantiate %s failed\n", name); exit(3); }
            CHECK(setup(f->c, 0, 0.0, 0.0, 1, stop));
        } else if (strcmp(kind, "real") == 0 || strcmp(kind, "integer") == 0) {
            unsigned vr;
            double value;
            if (fscanf(plan, "%63s %u %lf", name, &vr, &value) != 3) exit(2);
            Fmu *f = find(name);
            if (kind[0] == 'r') {
                CHECK(f->set_real(f->c, &vr, 1, &value));
            } else {
                int (*set_integer)(Component, const unsigned *, size_t, const int *) = symbol(f->library, "fmi2SetInteger");
                int v = (int)value;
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
    CHECK(f->set_real(f->c, f->in_vr[late], n, f->in_value[late]));
}

/* One communication point in stage order. */
static inline void exchange(void) {
    for (size_t i = 0; i < count; i++) {
        Fmu *f = &fmus[i];
        set_inputs(f, 0);
        if (f->outputs) CHECK(f->get_real(f->c, f->out_vr, f->outputs, &bus[f->out_start]));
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
        int (*enter)(Component) = symbol(fmus[i].library, "fmi2EnterInitializationMode");
        CHECK(enter(fmus[i].c));
    }
    exchange();
    for (size_t i = 0; i < count; i++) {
        int (*exit_init)(Component) = symbol(fmus[i].library, "fmi2ExitInitializationMode");
        CHECK(exit_init(fmus[i].c));
    }
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long k = 0; k < steps; k++) {
        /* Time from the step count, as cosim's grid: t_k = k h. */
        double t = (double)k * h;
        exchange();
        for (size_t i = 0; i < count; i++) CHECK(fmus[i].do_step(fmus[i].c, t, h, 1));
    }
    exchange();
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double ns = ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec)) / (double)steps;
    printf("%.1f ns per step\n", ns);
    for (size_t i = 0; i < count; i++)
        for (size_t j = 0; j < fmus[i].outputs; j++)
            printf("%s %u %.17g\n", fmus[i].name, fmus[i].out_vr[j], bus[fmus[i].out_start + j]);
    for (size_t i = 0; i < count; i++) {
        int (*terminate)(Component) = symbol(fmus[i].library, "fmi2Terminate");
        void (*free_instance)(Component) = symbol(fmus[i].library, "fmi2FreeInstance");
        CHECK(terminate(fmus[i].c));
        free_instance(fmus[i].c);
    }
    return 0;
}
