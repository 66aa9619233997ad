/* Calls gettimeofday once and prints whether it answered. */
#include <stdio.h>
#include <sys/time.h>

int main(void)
{
    struct timeval tv;
    int r = gettimeofday(&tv, NULL);
    printf("gettimeofday %s\n", r == 0 && tv.tv_sec > 1000000000 ? "ok" : "failed");
    return r == 0 ? 0 : 1;
}
