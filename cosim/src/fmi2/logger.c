/* The FMI 2.0 logger callback is variadic (printf-style), which stable Rust cannot define: this
   formats the message and hands it to cosim_fmi2_log (Rust), which copes with NULL strings and any
   status value an FMU passes. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

extern void cosim_fmi2_log(void *environment, const char *instance, int status,
                           const char *category, const char *message);

void cosim_fmi2_logger(void *environment, const char *instance, int status,
                       const char *category, const char *message, ...) {
    if (message == NULL) {
        cosim_fmi2_log(environment, instance, status, category, NULL);
        return;
    }
    char small[512];
    va_list args;
    va_start(args, message);
    int n = vsnprintf(small, sizeof small, message, args);
    va_end(args);
    if (n < 0) {
        cosim_fmi2_log(environment, instance, status, category, message);
        return;
    }
    if ((size_t)n < sizeof small) {
        cosim_fmi2_log(environment, instance, status, category, small);
        return;
    }
    char *large = malloc((size_t)n + 1);
    if (large == NULL) {
        cosim_fmi2_log(environment, instance, status, category, small);
        return;
    }
    va_start(args, message);
    vsnprintf(large, (size_t)n + 1, message, args);
    va_end(args);
    cosim_fmi2_log(environment, instance, status, category, large);
    free(large);
}
