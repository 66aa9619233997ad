/*
 * dlopen_osmesa.c - a legacy GL program that loads libOSMesa itself with dlopen(RTLD_LOCAL)
 * and looks every function up with dlsym, as SDL, GLEW and glad do. It knows nothing of
 * celgl. Draws a lit unit sphere (32 x 64 quad strips, light (1,1,1,0), the test suite's
 * standard light and material) under glOrtho(-1.2, 1.2, ...) and writes W*H*4 RGBA bytes.
 *   gcc dlopen_osmesa.c -o dlopen_osmesa -ldl -lm
 *   dlopen_osmesa W H OUT.rgba
 */
#include <GL/gl.h>
#include <GL/osmesa.h>
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define FN(ret, name, args) static ret(*p_##name) args
FN(OSMesaContext, OSMesaCreateContextExt, (GLenum, GLint, GLint, GLint, OSMesaContext));
FN(GLboolean, OSMesaMakeCurrent, (OSMesaContext, void *, GLenum, GLsizei, GLsizei));
FN(void, glClearColor, (GLclampf, GLclampf, GLclampf, GLclampf));
FN(void, glClear, (GLbitfield));
FN(void, glEnable, (GLenum));
FN(void, glMatrixMode, (GLenum));
FN(void, glLoadIdentity, (void));
FN(void, glOrtho, (GLdouble, GLdouble, GLdouble, GLdouble, GLdouble, GLdouble));
FN(void, glLightfv, (GLenum, GLenum, const GLfloat *));
FN(void, glLightModelfv, (GLenum, const GLfloat *));
FN(void, glMaterialfv, (GLenum, GLenum, const GLfloat *));
FN(void, glBegin, (GLenum));
FN(void, glEnd, (void));
FN(void, glNormal3f, (GLfloat, GLfloat, GLfloat));
FN(void, glVertex3f, (GLfloat, GLfloat, GLfloat));
FN(void, glFinish, (void));

static void *lib;
static void *need(const char *name)
{
    void *p = dlsym(lib, name);
    if (!p) { fprintf(stderr, "missing %s\n", name); exit(2); }
    return p;
}
#define LOAD(name) p_##name = need(#name)

static void vertex(double th, double ph)
{
    float x = (float)(sin(th) * cos(ph)), y = (float)cos(th), z = (float)(sin(th) * sin(ph));
    p_glNormal3f(x, y, z);
    p_glVertex3f(x, y, z);
}

int main(int argc, char **argv)
{
    if (argc != 4) { fprintf(stderr, "usage: %s W H OUT.rgba\n", argv[0]); return 2; }
    int w = atoi(argv[1]), h = atoi(argv[2]);
    lib = dlopen("libOSMesa.so.8", RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }
    LOAD(OSMesaCreateContextExt); LOAD(OSMesaMakeCurrent); LOAD(glClearColor); LOAD(glClear);
    LOAD(glEnable); LOAD(glMatrixMode); LOAD(glLoadIdentity); LOAD(glOrtho); LOAD(glLightfv);
    LOAD(glLightModelfv); LOAD(glMaterialfv); LOAD(glBegin); LOAD(glEnd); LOAD(glNormal3f);
    LOAD(glVertex3f); LOAD(glFinish);
    unsigned char *buf = calloc((size_t)w * h, 4);
    OSMesaContext ctx = p_OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    if (!ctx || !p_OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, w, h)) return 3;
    static const GLfloat pos[4] = {1, 1, 1, 0}, la[4] = {0.1f, 0.1f, 0.1f, 1}, ld[4] = {0.8f, 0.8f, 0.8f, 1};
    static const GLfloat zero[4] = {0, 0, 0, 1}, ma[4] = {0.3f, 0.2f, 0.1f, 1}, md[4] = {0.9f, 0.5f, 0.2f, 1};
    static const GLfloat ga[4] = {0.2f, 0.2f, 0.2f, 1};
    p_glClearColor(0, 0, 0, 0);
    p_glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    p_glEnable(GL_DEPTH_TEST);
    p_glMatrixMode(GL_PROJECTION);
    p_glLoadIdentity();
    p_glOrtho(-1.2, 1.2, -1.2, 1.2, -10, 10);
    p_glMatrixMode(GL_MODELVIEW);
    p_glLoadIdentity();
    p_glLightfv(GL_LIGHT0, GL_POSITION, pos);
    p_glLightfv(GL_LIGHT0, GL_AMBIENT, la);
    p_glLightfv(GL_LIGHT0, GL_DIFFUSE, ld);
    p_glLightfv(GL_LIGHT0, GL_SPECULAR, zero);
    p_glLightModelfv(GL_LIGHT_MODEL_AMBIENT, ga);
    p_glMaterialfv(GL_FRONT_AND_BACK, GL_AMBIENT, ma);
    p_glMaterialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, md);
    p_glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, zero);
    p_glEnable(GL_LIGHTING);
    p_glEnable(GL_LIGHT0);
    const int LAT = 32, LON = 64;
    for (int i = 0; i < LAT; i++) {
        p_glBegin(GL_QUAD_STRIP);
        for (int j = 0; j <= LON; j++) {
            double ph = 2 * M_PI * j / LON;
            vertex(M_PI * i / LAT, ph);
            vertex(M_PI * (i + 1) / LAT, ph);
        }
        p_glEnd();
    }
    p_glFinish();
    FILE *f = fopen(argv[3], "wb");
    if (!f || fwrite(buf, 4, (size_t)w * h, f) != (size_t)w * h) return 4;
    fclose(f);
    return 0;
}
