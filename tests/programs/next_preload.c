/* next_preload.so: a preload that wraps gettimeofday the usual way, fetching the next
 * definition with dlsym(RTLD_NEXT, ...), as interposers (faketime, debuggers, other GL layers)
 * do. Loaded after celgl's shim, it must still get the C library's function, not its own.
 *   gcc -shared -fPIC next_preload.c -o next_preload.so -ldl
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/time.h>

static int (*next_gettimeofday)(struct timeval *, void *);
static int calls;

int gettimeofday(struct timeval *tv, void *tz)
{
    if (!next_gettimeofday) next_gettimeofday = (int (*)(struct timeval *, void *))dlsym(RTLD_NEXT, "gettimeofday");
    if (!next_gettimeofday || (void *)next_gettimeofday == (void *)gettimeofday) {
        fprintf(stderr, "next_preload: dlsym(RTLD_NEXT) returned %s\n", next_gettimeofday ? "this preload's own function" : "null");
        abort();
    }
    calls++;
    return next_gettimeofday(tv, tz);
}
