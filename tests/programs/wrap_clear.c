/*
 * wrap_clear.c - a library preloaded before celgl that wraps glClear, as GL interposers do
 * (VirtualGL-style fakers): it counts the calls, passes each on (dlsym RTLD_NEXT: celgl's
 * export), and prints the count at exit on stderr ("wrap_clear N"). celgl must leave the
 * program's call sites bound to it (shim/src/callsites.rs).
 *
 *   gcc -shared -fPIC wrap_clear.c -o libwrap_clear.so -ldl
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>

static int calls;

void glClear(unsigned int mask)
{
    calls++;
    void (*next)(unsigned int) = (void (*)(unsigned int))dlsym(RTLD_NEXT, "glClear");
    if (next) next(mask);
}

__attribute__((destructor)) static void report(void)
{
    fprintf(stderr, "wrap_clear %d\n", calls);
}
