/* xinput: a user at the keyboard and mouse of $DISPLAY, through the XTEST extension
 * (libXtst.so.6, loaded with dlopen). Waits for a viewable top-level window whose name starts
 * with PREFIX, puts the pointer at its centre and the focus on it, then does each action in turn:
 *   key:KEYSYM   press and release a key (X's keysym name: m, s, Up, ...)
 *   drag:DX:DY   hold the left button and move the pointer by DX, DY in 20 steps
 *   wait:MS      wait MS milliseconds
 * Prints "window W H" when found; exits 2 without a display, XTEST or the window in 10 s.
 *   gcc xinput.c -o xinput -lX11 -ldl
 */
#include <X11/Xlib.h>
#include <X11/Xutil.h>
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef int (*FakeKey)(Display *, unsigned int, Bool, unsigned long);
typedef int (*FakeButton)(Display *, unsigned int, Bool, unsigned long);
typedef int (*FakeMotion)(Display *, int, int, int, unsigned long);

static void sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

/* The first viewable child of the root whose name starts with prefix. */
static Window find(Display *dpy, const char *prefix, XWindowAttributes *wa)
{
    Window root = DefaultRootWindow(dpy), r, p, *kids = NULL, found = 0;
    unsigned int n = 0;
    if (!XQueryTree(dpy, root, &r, &p, &kids, &n))
        return 0;
    for (unsigned int i = 0; i < n && !found; i++) {
        char *name = NULL;
        if (XFetchName(dpy, kids[i], &name) && name) {
            if (strncmp(name, prefix, strlen(prefix)) == 0 && XGetWindowAttributes(dpy, kids[i], wa) &&
                wa->map_state == IsViewable)
                found = kids[i];
            XFree(name);
        }
    }
    if (kids)
        XFree(kids);
    return found;
}

int main(int argc, char **argv)
{
    if (argc < 2)
        return 2;
    Display *dpy = XOpenDisplay(NULL);
    if (!dpy) {
        fprintf(stderr, "no display\n");
        return 2;
    }
    void *xtst = dlopen("libXtst.so.6", RTLD_NOW);
    FakeKey key = xtst ? (FakeKey)dlsym(xtst, "XTestFakeKeyEvent") : NULL;
    FakeButton button = xtst ? (FakeButton)dlsym(xtst, "XTestFakeButtonEvent") : NULL;
    FakeMotion motion = xtst ? (FakeMotion)dlsym(xtst, "XTestFakeMotionEvent") : NULL;
    if (!key || !button || !motion) {
        fprintf(stderr, "no libXtst.so.6\n");
        return 2;
    }
    XWindowAttributes wa;
    Window win = 0;
    for (int i = 0; i < 1000 && !win; i++) {
        win = find(dpy, argv[1], &wa);
        if (!win)
            sleep_ms(10);
    }
    if (!win) {
        fprintf(stderr, "no window named %s...\n", argv[1]);
        return 2;
    }
    printf("window %d %d\n", wa.width, wa.height);
    fflush(stdout);
    int x = wa.x + wa.width / 2, y = wa.y + wa.height / 2;
    motion(dpy, -1, x, y, 0);
    /* No window manager gives it the focus: give it, as clicking into it would. */
    XSetInputFocus(dpy, win, RevertToPointerRoot, CurrentTime);
    XSync(dpy, False);
    sleep_ms(100);
    for (int a = 2; a < argc; a++) {
        if (strncmp(argv[a], "key:", 4) == 0) {
            KeyCode k = XKeysymToKeycode(dpy, XStringToKeysym(argv[a] + 4));
            if (!k) {
                fprintf(stderr, "no key %s\n", argv[a] + 4);
                return 2;
            }
            key(dpy, k, True, 0);
            XSync(dpy, False);
            sleep_ms(20);
            key(dpy, k, False, 0);
            XSync(dpy, False);
            sleep_ms(20);
        } else if (strncmp(argv[a], "drag:", 5) == 0) {
            int dx = 0, dy = 0;
            sscanf(argv[a] + 5, "%d:%d", &dx, &dy);
            button(dpy, 1, True, 0);
            XSync(dpy, False);
            for (int s = 1; s <= 20; s++) {
                motion(dpy, -1, x + dx * s / 20, y + dy * s / 20, 0);
                XSync(dpy, False);
                sleep_ms(10);
            }
            button(dpy, 1, False, 0);
            XSync(dpy, False);
        } else if (strncmp(argv[a], "wait:", 5) == 0) {
            sleep_ms(atoi(argv[a] + 5));
        }
    }
    XCloseDisplay(dpy);
    return 0;
}
