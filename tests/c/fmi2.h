/* The FMI 2.0 types the test FMUs here need, and the functions a Co-Simulation test model exports
   only because importers look every one of them up (FMPy): never meant to be called, each fails
   if it is. */
#ifndef FMI2_H
#define FMI2_H
#include <stddef.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef void *fmi2FMUstate;
typedef unsigned char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef void (*fmi2CallbackLogger)(void *env, fmi2String name, fmi2Status status, fmi2String category,
                                   fmi2String message, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *allocate, *free, *step_finished;
    void *environment;
} fmi2CallbackFunctions;
typedef struct {
    fmi2Boolean newDiscreteStatesNeeded, terminateSimulation, nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged, nextEventTimeDefined;
    fmi2Real nextEventTime;
} fmi2EventInfo;

#define EXPORT __attribute__((visibility("default")))

/* FMU state, directional derivatives, input and output derivatives. */
#define FMI2_REFUSED_STATE_AND_DERIVATIVES                                                              \
    EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }           \
    EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return fmi2Error; }            \
    EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }          \
    EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {          \
        return fmi2Error;                                                                               \
    }                                                                                                   \
    EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte *b, size_t n) {   \
        return fmi2Error;                                                                               \
    }                                                                                                   \
    EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte *b, size_t n,             \
                                              fmi2FMUstate *s) {                                        \
        return fmi2Error;                                                                               \
    }                                                                                                   \
    EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference *u,        \
                                                   size_t nu, const fmi2ValueReference *z, size_t nz,   \
                                                   const fmi2Real *du, fmi2Real *dz) {                  \
        return fmi2Error;                                                                               \
    }                                                                                                   \
    EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference *vr,        \
                                                  size_t n, const fmi2Integer *order, const fmi2Real *v) { \
        return fmi2Error;                                                                               \
    }                                                                                                   \
    EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference *vr,       \
                                                   size_t n, const fmi2Integer *order, fmi2Real *v) {   \
        return fmi2Error;                                                                               \
    }

/* Co-Simulation's asynchronous step and status queries. */
#define FMI2_REFUSED_CANCEL_AND_STATUS                                                                  \
    EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }                             \
    EXPORT fmi2Status fmi2GetStatus(fmi2Component c, int kind, fmi2Status *v) { return fmi2Error; }     \
    EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, int kind, fmi2Real *v) { return fmi2Error; }   \
    EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, int kind, fmi2Integer *v) {                 \
        return fmi2Error;                                                                               \
    }                                                                                                   \
    EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, int kind, fmi2Boolean *v) {                 \
        return fmi2Error;                                                                               \
    }                                                                                                   \
    EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, int kind, fmi2String *v) { return fmi2Error; }

#endif
