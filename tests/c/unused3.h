/* What cosim requires of every FMI 3.0 FMU and a test model may have no use for: getters and setters
   that hand nothing over (empty lists are fine) and refuse anything else through the model's own
   `fail(instance, why)`. `Status` and `OK` are the model's. */
#ifndef UNUSED3_H
#define UNUSED3_H
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define EMPTY(name, type)                                                                     \
    Status name(void *i, const uint32_t vr[], size_t n, type v[], size_t nv) {               \
        (void)vr; (void)v; (void)nv;                                                          \
        return n == 0 ? OK : fail(i, #name ": no such variables");                          \
    }

/* A function of the standard a test model does not support, there so that importers that load every
   symbol (FMPy) load the model: never meant to be called, it fails if it is. */
#define REFUSED(name)                                                                          \
    Status name(void *i) { return fail(i, #name ": not supported by this test model"); }

/* Every type's getter and setter but Float64's and Int32's, which the test models use. */
#define EMPTY_BUT_FLOAT64_AND_INT32                                                           \
    EMPTY(fmi3GetFloat32, float)                                                              \
    EMPTY(fmi3GetInt8, int8_t)                                                                \
    EMPTY(fmi3GetUInt8, uint8_t)                                                              \
    EMPTY(fmi3GetInt16, int16_t)                                                              \
    EMPTY(fmi3GetUInt16, uint16_t)                                                            \
    EMPTY(fmi3GetInt64, int64_t)                                                              \
    EMPTY(fmi3GetBoolean, bool)                                                               \
    EMPTY(fmi3GetString, const char *)                                                        \
    EMPTY(fmi3SetFloat32, const float)                                                        \
    EMPTY(fmi3SetInt8, const int8_t)                                                          \
    EMPTY(fmi3SetUInt8, const uint8_t)                                                        \
    EMPTY(fmi3SetInt16, const int16_t)                                                        \
    EMPTY(fmi3SetUInt16, const uint16_t)                                                      \
    EMPTY(fmi3SetInt64, const int64_t)                                                        \
    EMPTY(fmi3SetBoolean, const bool)                                                         \
    EMPTY(fmi3SetString, const char *const)
/* Model Exchange for a model without continuous states or event indicators: counts of 0, empty
   vectors (anything else refused), and integrator steps that ask for nothing. */
#define NO_STATES(name, type)                                                                 \
    Status name(void *i, type x[], size_t n) {                                                \
        (void)x;                                                                              \
        return n == 0 ? OK : fail(i, #name ": there are no continuous states");             \
    }
#define NO_CONTINUOUS_STATES                                                                  \
    Status fmi3GetNumberOfContinuousStates(void *i, size_t *n) { (void)i; *n = 0; return OK; } \
    Status fmi3GetNumberOfEventIndicators(void *i, size_t *n) { (void)i; *n = 0; return OK; }  \
    Status fmi3CompletedIntegratorStep(void *i, bool no_set, bool *enter, bool *terminate) {  \
        (void)i; (void)no_set;                                                                \
        *enter = *terminate = false;                                                          \
        return OK;                                                                            \
    }                                                                                         \
    NO_STATES(fmi3SetContinuousStates, const double)                                          \
    NO_STATES(fmi3GetContinuousStates, double)                                                \
    NO_STATES(fmi3GetContinuousStateDerivatives, double)                                      \
    NO_STATES(fmi3GetNominalsOfContinuousStates, double)                                      \
    NO_STATES(fmi3GetEventIndicators, double)
#endif
