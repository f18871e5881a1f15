/* What the FMI 3.0 C importers share: the few FMI 3.0 types they use (so that they need no headers)
 * and a logMessage callback that counts the errors and insists that every message says something. */
#ifndef FMI3_H
#define FMI3_H
#include <stdlib.h>
#include <string.h>

typedef void *Instance;
typedef void *State;
typedef void (*LogMessage)(void *, int, const char *, const char *);

enum { OK = 0, ERROR = 3 };

static int logged_errors;

static void log_message(void *env, int status, const char *category, const char *message) {
    (void)env; (void)category;
    if (status >= ERROR) logged_errors++;
    if (strlen(message) == 0) exit(6);
}

#endif
