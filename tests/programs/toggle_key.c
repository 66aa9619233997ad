/* toggle_key: a GLX program on $DISPLAY drawing a lit quad (as live.c: L.n = 0.8) for three
 * frames; between them it presses and releases Shift+F12 through the XTEST extension
 * (libXtst.so.6, loaded with dlopen), as a user at the keyboard would, and swaps once while
 * the keys are down. Prints, per frame, the centre pixel read back before its swap:
 * "frame N R G B". TK_QUADS=N: N small lit quads after the big one each frame; TK_GETERROR:
 * a glGetError after each of them.
 *   gcc toggle_key.c -o toggle_key -lGL -lX11 -ldl
 */
#include <GL/gl.h>
#include <GL/glx.h>
#include <X11/Xlib.h>
#include <X11/keysym.h>
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef int (*FakeKey)(Display *, unsigned int, Bool, unsigned long);
static Display *dpy;
static Window win;
static FakeKey fake;

static void sleep_ms(int ms)
{
    struct timespec ts = {0, ms * 1000000L};
    nanosleep(&ts, NULL);
}

static void frame(int n)
{
    GLfloat dir[] = {0.0f, 0.0f, 1.0f, 0.0f};
    GLfloat diffuse[] = {0.8f, 0.4f, 0.2f, 1.0f};
    unsigned char p[4];
    glViewport(0, 0, 32, 32);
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
    /* TK_QUADS=N: then N small lit quads, each its own glBegin/glEnd, in the bottom row. */
    int quads = getenv("TK_QUADS") ? atoi(getenv("TK_QUADS")) : 0;
    int geterror = getenv("TK_GETERROR") != NULL;
    for (int i = 0; i < quads; i++) {
        float x = -1.0f + (i % 64) / 32.0f;
        glBegin(GL_QUADS);
        glNormal3f(0.0f, 0.6f, 0.8f);
        glVertex2f(x, -1.0f);
        glVertex2f(x + 0.03f, -1.0f);
        glVertex2f(x + 0.03f, -0.97f);
        glVertex2f(x, -0.97f);
        glEnd();
        if (geterror && glGetError() != GL_NO_ERROR) {
            fprintf(stderr, "toggle_key: a GL error after quad %d\n", i);
            exit(1);
        }
    }
    glReadPixels(16, 16, 1, 1, GL_RGBA, GL_UNSIGNED_BYTE, p);
    printf("frame %d %d %d %d\n", n, p[0], p[1], p[2]);
    fflush(stdout);
    glXSwapBuffers(dpy, win);
}

static void press_toggle(void)
{
    KeyCode shift = XKeysymToKeycode(dpy, XK_Shift_L), f12 = XKeysymToKeycode(dpy, XK_F12);
    fake(dpy, shift, True, 0);
    fake(dpy, f12, True, 0);
    XSync(dpy, False);
    sleep_ms(60);
    glXSwapBuffers(dpy, win); /* the keys are down at this swap */
    fake(dpy, f12, False, 0);
    fake(dpy, shift, False, 0);
    XSync(dpy, False);
    sleep_ms(60);
    glXSwapBuffers(dpy, win); /* and up at this one */
}

int main(void)
{
    dpy = XOpenDisplay(NULL);
    if (!dpy) {
        fprintf(stderr, "no display\n");
        return 2;
    }
    void *xtst = dlopen("libXtst.so.6", RTLD_NOW);
    fake = xtst ? (FakeKey)dlsym(xtst, "XTestFakeKeyEvent") : NULL;
    if (!fake) {
        fprintf(stderr, "no libXtst.so.6\n");
        return 2;
    }
    int attrs[] = {GLX_RGBA, GLX_DOUBLEBUFFER, GLX_RED_SIZE, 8, GLX_GREEN_SIZE, 8, GLX_BLUE_SIZE, 8, None};
    XVisualInfo *vi = glXChooseVisual(dpy, DefaultScreen(dpy), attrs);
    if (!vi)
        return 3;
    Window root = RootWindow(dpy, vi->screen);
    XSetWindowAttributes swa = {0};
    swa.colormap = XCreateColormap(dpy, root, vi->visual, AllocNone);
    win = XCreateWindow(dpy, root, 0, 0, 32, 32, 0, vi->depth, InputOutput, vi->visual, CWColormap, &swa);
    XMapWindow(dpy, win);
    GLXContext ctx = glXCreateContext(dpy, vi, NULL, True);
    if (!ctx || !glXMakeCurrent(dpy, win, ctx))
        return 3;
    frame(1);
    press_toggle();
    frame(2);
    press_toggle();
    frame(3);
    glXMakeCurrent(dpy, None, NULL);
    glXDestroyContext(dpy, ctx);
    XCloseDisplay(dpy);
    return 0;
}
