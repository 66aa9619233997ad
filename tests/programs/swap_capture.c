/* swap_capture W H OUT.rgba: a lit sphere in an OSMesa buffer, then three "swaps" through
 * glXSwapBuffers if the process has one (the celgl shim exports it; stock, it is absent and
 * the weak reference is NULL), then the buffer's raw RGBA bytes (row 0 at the bottom) to OUT.
 * Exits non-zero on a GL error or a failed write. */
#include <GL/gl.h>
#include <GL/glu.h>
#include <GL/osmesa.h>
#include <stdio.h>
#include <stdlib.h>

extern void glXSwapBuffers(void *dpy, unsigned long drawable) __attribute__((weak));

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: %s W H OUT.rgba\n", argv[0]);
        return 2;
    }
    int w = atoi(argv[1]), h = atoi(argv[2]);
    if (w <= 0 || h <= 0)
        return 2;
    unsigned char *buf = malloc((size_t)w * h * 4);
    OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 16, 0, 0, NULL);
    if (!buf || !ctx || !OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, w, h)) {
        fprintf(stderr, "OSMesa setup failed\n");
        return 1;
    }
    GLfloat pos[] = {1.0f, 1.0f, 1.0f, 0.0f};
    GLfloat diffuse[] = {0.8f, 0.2f, 0.2f, 1.0f};
    GLUquadric *q = gluNewQuadric();
    for (int frame = 0; frame < 3; frame++) {
        glClearColor(0.1f, 0.1f, 0.2f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glEnable(GL_DEPTH_TEST);
        glEnable(GL_LIGHTING);
        glEnable(GL_LIGHT0);
        glLightfv(GL_LIGHT0, GL_POSITION, pos);
        glMaterialfv(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE, diffuse);
        gluSphere(q, 0.8, 32, 16);
        glFinish();
        if (glXSwapBuffers)
            glXSwapBuffers(NULL, 0);
    }
    GLenum err = glGetError();
    if (err != GL_NO_ERROR) {
        fprintf(stderr, "GL error 0x%x\n", err);
        return 1;
    }
    FILE *fp = fopen(argv[3], "wb");
    if (!fp || fwrite(buf, 1, (size_t)w * h * 4, fp) != (size_t)w * h * 4 || fclose(fp)) {
        fprintf(stderr, "cannot write %s\n", argv[3]);
        return 1;
    }
    gluDeleteQuadric(q);
    OSMesaDestroyContext(ctx);
    free(buf);
    return 0;
}
