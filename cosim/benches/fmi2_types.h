/* The few FMI 2.0 types the floor's C master (c_loop.c) and C FMUs (c_fmus/) share, declared here
 * so that neither needs the standard's headers. */
#ifndef FMI2_TYPES_H
#define FMI2_TYPES_H
#include <stddef.h>

typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocate)(size_t, size_t);
    void (*free)(void *);
    void (*step_finished)(void *, int);
    void *environment;
} Callbacks;

enum { OK = 0, WARNING = 1, ERROR = 3, CO_SIMULATION = 1 };
#endif
