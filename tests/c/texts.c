/* An FMI 3.0 Co-Simulation FMU with String and Binary arrays, for cosim's tests of them: the inputs
   `names` (String[2]) and `blobs` (Binary[2]); the outputs `echo` (String[2], names reversed),
   `joined` (String, names[1] + "|" + names[2]), `bytes` (Binary[2], blobs reversed) and `total`
   (Int32, the bytes in blobs). An array is set and read whole (nValues = 2, else fmi3Error), as
   the standard has it: a master that passed one element alone would show. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "unused3.h"

typedef int Status;
enum { OK = 0, ERROR = 3 };
enum { NAMES = 1, BLOBS = 2, ECHO = 3, JOINED = 4, BYTES = 5, TOTAL = 6 };
enum { MAX_TEXT = 256 };

typedef void (*LogMessage)(void *, Status, const char *, const char *);

typedef struct {
    char names[2][MAX_TEXT];
    uint8_t blobs[2][MAX_TEXT];
    size_t sizes[2];
    char joined[2 * MAX_TEXT + 2];
    const char *echo[2];
    double time;
    void *env;
    LogMessage log;
} Texts;

static Status fail(Texts *x, const char *why) {
    if (x && x->log) x->log(x->env, ERROR, "logStatusError", why);
    return ERROR;
}

static void start_values(Texts *x) {
    strcpy(x->names[0], "a");
    strcpy(x->names[1], "b c");
    x->blobs[0][0] = 0x00;
    x->blobs[0][1] = 0xff;
    x->sizes[0] = 2;
    x->sizes[1] = 0;
}

void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources, bool visible,
                                   bool logging, bool event_mode_used, bool early_return_allowed,
                                   const uint32_t required[], size_t n_required, void *env, LogMessage log,
                                   void *intermediate_update) {
    (void)name; (void)resources; (void)visible; (void)logging; (void)early_return_allowed; (void)required;
    (void)intermediate_update;
    if (strcmp(token, "{texts}") != 0 || event_mode_used || n_required != 0) return NULL;
    Texts *x = calloc(1, sizeof *x);
    x->env = env;
    x->log = log;
    start_values(x);
    return x;
}

void fmi3FreeInstance(void *i) { free(i); }

Status fmi3EnterInitializationMode(void *i, bool tol_defined, double tol, double start, bool stop_defined,
                                   double stop) {
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    ((Texts *)i)->time = start;
    return OK;
}

Status fmi3ExitInitializationMode(void *i) { (void)i; return OK; }

Status fmi3DoStep(void *i, double current, double h, bool no_set_prior, bool *event, bool *terminate, bool *early,
                  double *last) {
    Texts *x = i;
    (void)no_set_prior;
    x->time = current + h;
    *event = *terminate = *early = false;
    *last = x->time;
    return OK;
}

Status fmi3GetString(void *i, const uint32_t vr[], size_t n, const char *v[], size_t nv) {
    Texts *x = i;
    size_t at = 0;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == NAMES || vr[k] == ECHO) {
            if (nv < at + 2) return fail(x, "fmi3GetString: an array is read whole");
            bool echo = vr[k] == ECHO;
            v[at] = x->names[echo ? 1 : 0];
            v[at + 1] = x->names[echo ? 0 : 1];
            at += 2;
        } else if (vr[k] == JOINED) {
            snprintf(x->joined, sizeof x->joined, "%s|%s", x->names[0], x->names[1]);
            v[at++] = x->joined;
        } else return fail(x, "fmi3GetString: unknown value reference");
    }
    return at == nv ? OK : fail(x, "fmi3GetString: nValues does not match");
}

Status fmi3SetString(void *i, const uint32_t vr[], size_t n, const char *const v[], size_t nv) {
    Texts *x = i;
    if (n != 1 || vr[0] != NAMES || nv != 2) return fail(x, "fmi3SetString: only names, whole (2 values)");
    for (int k = 0; k < 2; k++) {
        if (!v[k] || strlen(v[k]) >= MAX_TEXT) return fail(x, "fmi3SetString: a name too long or NULL");
        strcpy(x->names[k], v[k]);
    }
    return OK;
}

Status fmi3GetBinary(void *i, const uint32_t vr[], size_t n, size_t sizes[], const uint8_t *v[], size_t nv) {
    Texts *x = i;
    if (n != 1 || (vr[0] != BLOBS && vr[0] != BYTES) || nv != 2)
        return fail(x, "fmi3GetBinary: only blobs or bytes, whole (2 values)");
    bool reversed = vr[0] == BYTES;
    for (int k = 0; k < 2; k++) {
        int from = reversed ? 1 - k : k;
        sizes[k] = x->sizes[from];
        v[k] = x->blobs[from];
    }
    return OK;
}

Status fmi3SetBinary(void *i, const uint32_t vr[], size_t n, const size_t sizes[], const uint8_t *const v[],
                     size_t nv) {
    Texts *x = i;
    if (n != 1 || vr[0] != BLOBS || nv != 2) return fail(x, "fmi3SetBinary: only blobs, whole (2 values)");
    for (int k = 0; k < 2; k++) {
        if (sizes[k] > MAX_TEXT || (sizes[k] > 0 && !v[k])) return fail(x, "fmi3SetBinary: a blob too long");
        if (sizes[k] > 0) memcpy(x->blobs[k], v[k], sizes[k]);
        x->sizes[k] = sizes[k];
    }
    return OK;
}

Status fmi3GetInt32(void *i, const uint32_t vr[], size_t n, int32_t v[], size_t nv) {
    Texts *x = i;
    (void)nv;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != TOTAL) return fail(x, "fmi3GetInt32: unknown value reference");
        v[k] = (int32_t)(x->sizes[0] + x->sizes[1]);
    }
    return OK;
}

Status fmi3GetFloat64(void *i, const uint32_t vr[], size_t n, double v[], size_t nv) {
    Texts *x = i;
    (void)nv;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != 0) return fail(x, "fmi3GetFloat64: unknown value reference");
        v[k] = x->time;
    }
    return OK;
}

Status fmi3Terminate(void *i) { (void)i; return OK; }

Status fmi3Reset(void *i) {
    start_values(i);
    return OK;
}

EMPTY(fmi3GetFloat32, float)
EMPTY(fmi3GetInt8, int8_t)
EMPTY(fmi3GetUInt8, uint8_t)
EMPTY(fmi3GetInt16, int16_t)
EMPTY(fmi3GetUInt16, uint16_t)
EMPTY(fmi3GetInt64, int64_t)
EMPTY(fmi3GetBoolean, bool)
EMPTY(fmi3SetFloat32, const float)
EMPTY(fmi3SetFloat64, const double)
EMPTY(fmi3SetInt8, const int8_t)
EMPTY(fmi3SetUInt8, const uint8_t)
EMPTY(fmi3SetInt16, const int16_t)
EMPTY(fmi3SetUInt16, const uint16_t)
EMPTY(fmi3SetInt32, const int32_t)
EMPTY(fmi3SetInt64, const int64_t)
EMPTY(fmi3SetBoolean, const bool)
