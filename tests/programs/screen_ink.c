/* screen_ink W OUT.rgba: a GLX program on $DISPLAY (double-buffered, with a depth buffer)
 * drawing one frame: the unit sphere (poles on y, SCENE-style LAT 32 x LON 64 quads, vertices
 * on the circle where it meets z = 0) lit by a directional light along z under
 * glOrtho(-1.2, 1.2, -1.2, 1.2, -10, 10); then, lighting off: an unlit blue quad in front of
 * the sphere's right edge (x 0.6..1.15, y -0.25..0.25, z 2, depth written), an unlit white
 * wireframe square in the top-left corner (depth test on), line "text" (a yellow X over the
 * sphere's centre, depth test off) and glBitmap text (yellow, over the sphere's lower half).
 * Before the swap the program leaves state set away from the defaults (active unit 1 with a
 * texture bound, blend function, depth mask off, colour mask without alpha, scissor box,
 * pixel store, a program matrix); it prints that state ("before ...") before the swap and
 * again ("after ...") after it, then the window's pixels as the X server has them
 * (XGetImage; a 24-bit TrueColor visual, 0xRRGGBB) go to OUT.rgba as RGBA, row 0 at the
 * bottom.
 *   gcc screen_ink.c -o screen_ink -lGL -lX11 -lm
 */
#include <GL/gl.h>
#include <GL/glx.h>
#include <X11/Xlib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define LAT 32
#define LON 64

static void point(int i, int j, float *p)
{
    double th = M_PI * i / LAT, ph = 2.0 * M_PI * j / LON;
    p[0] = (float)(sin(th) * cos(ph));
    p[1] = (float)cos(th);
    p[2] = (float)(sin(th) * sin(ph));
}

static void sphere(void)
{
    for (int i = 0; i < LAT; i++) {
        glBegin(GL_QUAD_STRIP);
        for (int j = 0; j <= LON; j++) {
            float a[3], b[3];
            point(i, j, a);
            point(i + 1, j, b);
            glNormal3fv(a);
            glVertex3fv(a);
            glNormal3fv(b);
            glVertex3fv(b);
        }
        glEnd();
    }
}

static void state(const char *when)
{
    GLint vp[4], sc[4], prog, unit, tex[4], bs, bd, dm, cm[4], db, rb, ua, pa, rl, df, pm[2];
    GLfloat mv[16], pr[16], cc[4], ds, dbias, lw;
    glGetIntegerv(GL_VIEWPORT, vp);
    glGetIntegerv(GL_SCISSOR_BOX, sc);
    glGetIntegerv(GL_CURRENT_PROGRAM, &prog);
    glGetIntegerv(GL_ACTIVE_TEXTURE, &unit);
    for (int u = 0; u < 4; u++) {
        glActiveTexture(GL_TEXTURE0 + u);
        glGetIntegerv(GL_TEXTURE_BINDING_2D, &tex[u]);
    }
    glActiveTexture(unit);
    glGetIntegerv(GL_BLEND_SRC, &bs);
    glGetIntegerv(GL_BLEND_DST, &bd);
    glGetIntegerv(GL_DEPTH_WRITEMASK, &dm);
    glGetIntegerv(GL_COLOR_WRITEMASK, cm);
    glGetIntegerv(GL_DRAW_BUFFER, &db);
    glGetIntegerv(GL_READ_BUFFER, &rb);
    glGetIntegerv(GL_UNPACK_ALIGNMENT, &ua);
    glGetIntegerv(GL_PACK_ALIGNMENT, &pa);
    glGetIntegerv(GL_UNPACK_ROW_LENGTH, &rl);
    glGetIntegerv(GL_DEPTH_FUNC, &df);
    glGetIntegerv(GL_POLYGON_MODE, pm);
    glGetFloatv(GL_MODELVIEW_MATRIX, mv);
    glGetFloatv(GL_PROJECTION_MATRIX, pr);
    glGetFloatv(GL_COLOR_CLEAR_VALUE, cc);
    glGetFloatv(GL_DEPTH_SCALE, &ds);
    glGetFloatv(GL_DEPTH_BIAS, &dbias);
    glGetFloatv(GL_LINE_WIDTH, &lw);
    printf("%s vp=%d,%d,%d,%d scissor=%d,%d,%d,%d,%d prog=%d unit=0x%x tex=%d,%d,%d,%d blend=%d,0x%x,0x%x "
           "depth=%d,%d,0x%x,mask%d color_mask=%d%d%d%d buffers=0x%x,0x%x pixel=%d,%d,%d "
           "enables=%d%d%d%d%d%d%d%d poly=0x%x,0x%x mv=%g,%g,%g pr=%g,%g,%g clear=%g,%g,%g,%g "
           "depth_transfer=%g,%g line=%g error=0x%x\n",
           when, vp[0], vp[1], vp[2], vp[3], sc[0], sc[1], sc[2], sc[3], (int)glIsEnabled(GL_SCISSOR_TEST), prog,
           (unsigned)unit, tex[0], tex[1], tex[2], tex[3], (int)glIsEnabled(GL_BLEND), (unsigned)bs, (unsigned)bd,
           (int)glIsEnabled(GL_DEPTH_TEST), (int)glIsEnabled(GL_STENCIL_TEST), (unsigned)df, dm, cm[0], cm[1],
           cm[2], cm[3], (unsigned)db, (unsigned)rb, ua, pa, rl, (int)glIsEnabled(GL_LIGHTING),
           (int)glIsEnabled(GL_CULL_FACE), (int)glIsEnabled(GL_ALPHA_TEST), (int)glIsEnabled(GL_TEXTURE_2D),
           (int)glIsEnabled(GL_CLIP_PLANE0), (int)glIsEnabled(GL_POLYGON_STIPPLE),
           (int)glIsEnabled(GL_COLOR_LOGIC_OP), (int)glIsEnabled(GL_LIGHT0), (unsigned)pm[0], (unsigned)pm[1],
           mv[0], mv[5], mv[12], pr[0], pr[5], pr[10], cc[0], cc[1], cc[2], cc[3], ds, dbias, lw,
           (unsigned)glGetError());
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: %s W OUT.rgba\n", argv[0]);
        return 2;
    }
    int w = atoi(argv[1]);
    Display *dpy = XOpenDisplay(NULL);
    if (!dpy || w <= 0) {
        fprintf(stderr, "no display\n");
        return 1;
    }
    int attrs[] = {GLX_RGBA, GLX_DOUBLEBUFFER, GLX_RED_SIZE, 8, GLX_GREEN_SIZE, 8, GLX_BLUE_SIZE, 8,
                   GLX_DEPTH_SIZE, 16, None};
    XVisualInfo *vi = glXChooseVisual(dpy, DefaultScreen(dpy), attrs);
    if (!vi) {
        fprintf(stderr, "no visual\n");
        return 1;
    }
    XSetWindowAttributes swa = {0};
    swa.colormap = XCreateColormap(dpy, RootWindow(dpy, vi->screen), vi->visual, AllocNone);
    Window win = XCreateWindow(dpy, RootWindow(dpy, vi->screen), 0, 0, w, w, 0, vi->depth, InputOutput, vi->visual,
                               CWColormap, &swa);
    XMapWindow(dpy, win);
    XSync(dpy, False);
    GLXContext ctx = glXCreateContext(dpy, vi, NULL, True);
    if (!ctx || !glXMakeCurrent(dpy, win, ctx)) {
        fprintf(stderr, "no context\n");
        return 1;
    }

    glViewport(0, 0, w, w);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(-1.2, 1.2, -1.2, 1.2, -10, 10);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    glClearColor(0, 0, 0, 0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    GLfloat dir[] = {0, 0, 1, 0}, diffuse[] = {0.9f, 0.5f, 0.2f, 1}, ambient[] = {0.2f, 0.2f, 0.2f, 1};
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glLightfv(GL_LIGHT0, GL_POSITION, dir);
    glMaterialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, diffuse);
    glMaterialfv(GL_FRONT_AND_BACK, GL_AMBIENT, ambient);
    sphere();

    glDisable(GL_LIGHTING);
    glColor3f(0, 0, 1);
    glBegin(GL_QUADS);
    glVertex3f(0.6f, -0.25f, 2);
    glVertex3f(1.15f, -0.25f, 2);
    glVertex3f(1.15f, 0.25f, 2);
    glVertex3f(0.6f, 0.25f, 2);
    glEnd();
    glColor3f(1, 1, 1);
    glBegin(GL_LINE_LOOP);
    glVertex3f(-1.15f, 1.05f, 0);
    glVertex3f(-1.05f, 1.05f, 0);
    glVertex3f(-1.05f, 1.15f, 0);
    glVertex3f(-1.15f, 1.15f, 0);
    glEnd();
    glDisable(GL_DEPTH_TEST);
    glColor3f(1, 1, 0);
    glBegin(GL_LINES);
    glVertex2f(-0.3f, -0.3f);
    glVertex2f(0.3f, 0.3f);
    glVertex2f(-0.3f, 0.3f);
    glVertex2f(0.3f, -0.3f);
    glEnd();
    static const GLubyte glyph[8] = {0x18, 0x3c, 0x66, 0x66, 0x7e, 0x66, 0x66, 0x00};
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glRasterPos2f(-0.4f, -0.6f);
    for (int k = 0; k < 6; k++)
        glBitmap(8, 8, 0, 0, 10, 0, glyph);
    glEnable(GL_DEPTH_TEST);

    /* State away from the defaults, as a program may leave it at its swap. */
    GLuint t;
    glActiveTexture(GL_TEXTURE1);
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    glDepthFunc(GL_LEQUAL);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_FALSE);
    glScissor(3, 4, 50, 60);
    glPixelStorei(GL_PACK_ALIGNMENT, 2);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 7);
    glLineWidth(1.5f);
    glMatrixMode(GL_MODELVIEW);
    glTranslatef(0.25f, 0, 0);
    state("before");
    glXSwapBuffers(dpy, win);
    state("after");

    /* What the window shows, as the X server holds it (independent of GL's buffers). */
    glFinish();
    XSync(dpy, False);
    XImage *im = XGetImage(dpy, win, 0, 0, w, w, AllPlanes, ZPixmap);
    unsigned char *buf = malloc((size_t)w * w * 4);
    if (!im || !buf) {
        fprintf(stderr, "XGetImage failed\n");
        return 1;
    }
    for (int y = 0; y < w; y++)
        for (int x = 0; x < w; x++) {
            unsigned long p = XGetPixel(im, x, w - 1 - y);
            unsigned char *o = buf + 4 * ((size_t)y * w + x);
            o[0] = (p & im->red_mask) >> 16;
            o[1] = (p & im->green_mask) >> 8;
            o[2] = p & im->blue_mask;
            o[3] = 255;
        }
    FILE *fp = fopen(argv[2], "wb");
    if (!buf || !fp || fwrite(buf, 1, (size_t)w * w * 4, fp) != (size_t)w * w * 4 || fclose(fp)) {
        fprintf(stderr, "cannot write %s\n", argv[2]);
        return 1;
    }
    glXMakeCurrent(dpy, None, NULL);
    glXDestroyContext(dpy, ctx);
    XCloseDisplay(dpy);
    return 0;
}
