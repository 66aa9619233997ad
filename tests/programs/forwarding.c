/*
 * forwarding.c - where each of a few GL exports sends the program's calls, at each point of a
 * small lit/unlit program. For every name it prints the phase, the name and one of:
 *   driver   the export is celgl's one-instruction trampoline (jmp *slot(%rip)) and the slot
 *            holds a function of another library (the driver's);
 *   celgl    the trampoline's slot holds a function of celgl (its hook);
 *   stock    the name is not celgl's (no preload);
 *   other    celgl's export is not such a trampoline.
 *
 *   gcc forwarding.c -o forwarding -lOSMesa -ldl
 */
#define _GNU_SOURCE
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *NAMES[] = {"glVertex3f", "glNormal3f", "glColor4f", "glTexCoord2f", "glClear",
                              "glViewport", "glEnable", "glLightfv", "glMaterialfv", "glBegin",
                              "glCallList"};

static int in_celgl(const void *p)
{
    Dl_info info;
    return dladdr(p, &info) && info.dli_fname && strstr(info.dli_fname, "libcelgl_shim");
}

static void where(const char *phase)
{
    for (size_t i = 0; i < sizeof NAMES / sizeof *NAMES; i++) {
        const unsigned char *p = dlsym(RTLD_DEFAULT, NAMES[i]);
        const char *w;
        if (!p || !in_celgl(p)) {
            w = "stock";
        } else if (p[0] != 0xff || p[1] != 0x25) {
            w = "other";
        } else {
            int32_t d;
            memcpy(&d, p + 2, 4);
            void *const *slot = (void *const *)(p + 6 + d);
            w = in_celgl(*slot) ? "celgl" : "driver";
        }
        printf("%s %s %s\n", phase, NAMES[i], w);
    }
}

int main(void)
{
    static unsigned char buf[16 * 16 * 4];
    OSMesaContext c = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    if (!c || !OSMesaMakeCurrent(c, buf, GL_UNSIGNED_BYTE, 16, 16)) return 1;
    where("unlit");
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    where("lit");
    glBegin(GL_TRIANGLES);
    glNormal3f(0, 0, 1);
    glVertex3f(0, 0, 0);
    glVertex3f(1, 0, 0);
    glVertex3f(0, 1, 0);
    glEnd();
    glDisable(GL_LIGHTING);
    where("unlit_again");
    GLuint l = glGenLists(1);
    glNewList(l, GL_COMPILE);
    where("compiling");
    glNormal3f(0, 1, 0);
    glEndList();
    where("compiled");
    OSMesaMakeCurrent(NULL, NULL, GL_UNSIGNED_BYTE, 0, 0);
    where("none_current");
    glFinish();
    OSMesaDestroyContext(c);
    return 0;
}
