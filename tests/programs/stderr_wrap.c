/* stderr_wrap MODE PROGRAM ARGS...: runs PROGRAM with its standard error made unwritable and
 * SIGPIPE ignored (so a failed write is an error return, not a signal), the way a daemon or a
 * pipeline whose reader has gone leaves it.
 *   full         stderr on /dev/full: every write fails with ENOSPC
 *   closed-pipe  stderr the write end of a pipe whose read end is closed: EPIPE
 * Exits 125 if the setup fails; otherwise PROGRAM's exit status (it is exec'd). */
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: %s full|closed-pipe PROGRAM ARGS...\n", argv[0]);
        return 125;
    }
    if (signal(SIGPIPE, SIG_IGN) == SIG_ERR) { /* stays ignored across exec */
        perror("signal");
        return 125;
    }
    int fd;
    if (strcmp(argv[1], "full") == 0) {
        fd = open("/dev/full", O_WRONLY);
        if (fd < 0) {
            perror("/dev/full");
            return 125;
        }
    } else if (strcmp(argv[1], "closed-pipe") == 0) {
        int p[2];
        if (pipe(p) != 0) {
            perror("pipe");
            return 125;
        }
        close(p[0]);
        fd = p[1];
    } else {
        fprintf(stderr, "unknown mode %s\n", argv[1]);
        return 125;
    }
    if (dup2(fd, 2) < 0)
        return 125;
    if (fd != 2)
        close(fd);
    execv(argv[2], argv + 2);
    return 125; /* stderr is gone: nothing to say */
}
