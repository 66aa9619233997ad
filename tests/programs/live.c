/* live: a lit quad in an OSMesa buffer, drawn for several frames; between frames it does what
 * a user of a running program might do to celgl from outside. Prints, per frame, the centre
 * pixel: "frame N R G B".
 *   live signal            frame 1; raise(SIGUSR1); frame 2; raise(SIGUSR1); frame 3
 *   live file PATH TEXT    frame 1; PATH rewritten with TEXT; frame 2
 *   live once              frame 1 only
 * Between an action and the next frame: a pause of 0.3 s and one glFinish, the "end of a
 * frame" at which a program without a window gives celgl its chance to act.
 * The quad faces +z; its normal (0, 0.6, 0.8) against the light direction (0, 0, 1) gives
 * L.n = 0.8. Material diffuse (0.8, 0.4, 0.2), ambient (0.2, 0.2, 0.2), light diffuse 1,
 * light ambient 0, global ambient 0.2 (GL's defaults).
 *   gcc live.c -o live -lOSMesa
 */
#include <GL/gl.h>
#include <GL/osmesa.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static unsigned char *buf;
enum { W = 32, H = 32 };

static void frame(int n)
{
    GLfloat dir[] = {0.0f, 0.0f, 1.0f, 0.0f};
    GLfloat diffuse[] = {0.8f, 0.4f, 0.2f, 1.0f};
    glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glLightfv(GL_LIGHT0, GL_POSITION, dir);
    glMaterialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, diffuse);
    glBegin(GL_QUADS);
    glNormal3f(0.0f, 0.6f, 0.8f);
    glVertex2f(-1, -1);
    glVertex2f(1, -1);
    glVertex2f(1, 1);
    glVertex2f(-1, 1);
    glEnd();
    glFinish();
    unsigned char *p = buf + ((H / 2) * W + W / 2) * 4;
    printf("frame %d %d %d %d\n", n, p[0], p[1], p[2]);
    fflush(stdout);
}

static void pause_then_finish(void)
{
    struct timespec ts = {0, 300000000};
    nanosleep(&ts, NULL);
    glFinish();
}

int main(int argc, char **argv)
{
    if (argc < 2)
        return 2;
    buf = calloc(W * H, 4);
    OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 16, 0, 0, NULL);
    if (!buf || !ctx || !OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, W, H)) {
        fprintf(stderr, "OSMesa setup failed\n");
        return 1;
    }
    frame(1);
    if (!strcmp(argv[1], "signal")) {
        raise(SIGUSR1);
        pause_then_finish();
        frame(2);
        raise(SIGUSR1);
        pause_then_finish();
        frame(3);
    } else if (!strcmp(argv[1], "file") && argc == 4) {
        FILE *f = fopen(argv[2], "w");
        if (!f || fputs(argv[3], f) < 0 || fclose(f))
            return 1;
        pause_then_finish();
        frame(2);
    } else if (strcmp(argv[1], "once")) {
        return 2;
    }
    OSMesaDestroyContext(ctx);
    return 0;
}
