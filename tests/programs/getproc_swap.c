/* getproc_swap: a GLX program that fetches its window-system calls through
 * glXGetProcAddress, as SDL2 does: glXMakeCurrent and glXSwapBuffers are called only through
 * the fetched pointers. Draws a lit gluSphere (immediate mode) for 10 frames on a 160x160
 * window, then exits 0.
 *   gcc getproc_swap.c -o getproc_swap -lGL -lGLU -lX11 -lm
 */
#include <GL/gl.h>
#include <GL/glu.h>
#include <GL/glx.h>
#include <X11/Xlib.h>
#include <stdio.h>

typedef void (*SwapFn)(Display *, GLXDrawable);
typedef Bool (*MakeCurrentFn)(Display *, GLXDrawable, GLXContext);

int main(void)
{
    Display *dpy = XOpenDisplay(NULL);
    if (!dpy) {
        fprintf(stderr, "no display\n");
        return 2;
    }
    int attrs[] = {GLX_RGBA, GLX_DOUBLEBUFFER, GLX_DEPTH_SIZE, 16, None};
    XVisualInfo *vi = glXChooseVisual(dpy, DefaultScreen(dpy), attrs);
    if (!vi) return 3;
    Window root = RootWindow(dpy, vi->screen);
    XSetWindowAttributes swa = {0};
    swa.colormap = XCreateColormap(dpy, root, vi->visual, AllocNone);
    Window win = XCreateWindow(dpy, root, 0, 0, 160, 160, 0, vi->depth, InputOutput, vi->visual, CWColormap, &swa);
    XMapWindow(dpy, win);
    GLXContext ctx = glXCreateContext(dpy, vi, NULL, True);
    SwapFn swap = (SwapFn)glXGetProcAddress((const GLubyte *)"glXSwapBuffers");
    MakeCurrentFn make_current = (MakeCurrentFn)glXGetProcAddress((const GLubyte *)"glXMakeCurrent");
    if (!ctx || !swap || !make_current || !make_current(dpy, win, ctx)) return 4;
    GLUquadric *q = gluNewQuadric();
    GLfloat pos[4] = {1, 1, 1, 0};
    for (int frame = 0; frame < 10; frame++) {
        glViewport(0, 0, 160, 160);
        glClearColor(0, 0, 0, 1);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glEnable(GL_DEPTH_TEST);
        glMatrixMode(GL_PROJECTION);
        glLoadIdentity();
        glOrtho(-1.2, 1.2, -1.2, 1.2, -10, 10);
        glMatrixMode(GL_MODELVIEW);
        glLoadIdentity();
        glLightfv(GL_LIGHT0, GL_POSITION, pos);
        glEnable(GL_LIGHTING);
        glEnable(GL_LIGHT0);
        gluSphere(q, 1.0, 32, 16);
        glDisable(GL_LIGHTING);
        swap(dpy, win);
    }
    gluDeleteQuadric(q);
    make_current(dpy, None, NULL);
    glXDestroyContext(dpy, ctx);
    XCloseDisplay(dpy);
    return 0;
}
