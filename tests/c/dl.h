/* What the C importers share: the library opened with dlopen, its functions found by name, and a
 * call that must succeed. */
#ifndef DL_H
#define DL_H
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

static void *library;

static void *symbol(const char *name) {
    void *f = dlsym(library, name);
    if (!f) { fprintf(stderr, "missing %s\n", name); exit(2); }
    return f;
}

#define BIND(ret, name, args) ret(*name) args = (ret(*) args)symbol(#name)
#define CHECK(call) do { if ((call) != OK) { fprintf(stderr, "%s failed (line %d)\n", #call, __LINE__); exit(3); } } while (0)

#endif
