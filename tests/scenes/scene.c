/*
 * scene.c - a small, ordinary legacy OpenGL 1.x program used by celgl's tests.
 *
 * It knows nothing about celgl: it creates an OSMesa RGBA context, draws one
 * named scene with immediate-mode GL 1.x and writes the raw RGBA bytes
 * (W*H*4, bottom row first, as glReadPixels/OSMesa give them) to OUT.
 *
 *   gcc -O1 scene.c -o scene -lOSMesa -lGLU -lm -lpthread
 *   scene NAME W H OUT.rgba
 *
 * Scenes with two images (two_contexts, two_threads) write the second one,
 * in the same format, to OUT.b (OUT with ".b" appended).
 *
 * Environment:
 *   SCENE_LAT, SCENE_LON   sphere tessellation (default 32 x 64)
 *
 * The sphere is parameterised as
 *   x = sin(theta) cos(phi), y = cos(theta), z = sin(theta) sin(phi)
 * theta in [0, pi] (ring i: theta = pi*i/LAT), phi in [0, 2pi] (phi = 2pi*j/LON),
 * wound counter-clockwise seen from outside.  The viewer looks down -z
 * (glOrtho), so the visible hemisphere is z > 0.
 */
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glu.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <pthread.h>

static int LAT = 32, LON = 64;
static int W, H;

static void ring_point(int i, int j, double p[3])
{
    double th = M_PI * (double)i / LAT;
    double ph = 2.0 * M_PI * (double)(j % LON) / LON;
    if (i == 0) { p[0] = 0; p[1] = 1; p[2] = 0; return; }
    if (i == LAT) { p[0] = 0; p[1] = -1; p[2] = 0; return; }
    p[0] = sin(th) * cos(ph);
    p[1] = cos(th);
    p[2] = sin(th) * sin(ph);
}

/* One vertex of the sphere of radius r: normal = unit position * nscale. */
static void sphere_vertex(const double p[3], double r, float nscale, int tex)
{
    if (tex)
        glTexCoord2f((float)((p[0] * r + 1.0) * 0.5), (float)((p[1] * r + 1.0) * 0.5));
    glNormal3f((float)p[0] * nscale, (float)p[1] * nscale, (float)p[2] * nscale);
    glVertex3f((float)(p[0] * r), (float)(p[1] * r), (float)(p[2] * r));
}

/*
 * Sphere of radius r; the longitude range [j0, j1) (in units of 2pi/LON) and
 * ring range [i0, i1) let callers draw parts.  Pole caps are GL_TRIANGLES,
 * the other bands GL_QUAD_STRIPs.
 */
static void sphere_part(double r, float nscale, int tex, int i0, int i1, int j0, int j1)
{
    double a[3], b[3], c[3];
    for (int i = i0; i < i1; i++) {
        if (i == 0) {
            glBegin(GL_TRIANGLES);
            for (int j = j0; j < j1; j++) {
                ring_point(1, j, b); ring_point(0, j, a); ring_point(1, j + 1, c);
                sphere_vertex(b, r, nscale, tex);
                sphere_vertex(a, r, nscale, tex);
                sphere_vertex(c, r, nscale, tex);
            }
            glEnd();
        } else if (i == LAT - 1) {
            glBegin(GL_TRIANGLES);
            for (int j = j0; j < j1; j++) {
                ring_point(LAT, j, a); ring_point(LAT - 1, j, b); ring_point(LAT - 1, j + 1, c);
                sphere_vertex(a, r, nscale, tex);
                sphere_vertex(b, r, nscale, tex);
                sphere_vertex(c, r, nscale, tex);
            }
            glEnd();
        } else {
            glBegin(GL_QUAD_STRIP);
            for (int j = j0; j <= j1; j++) {
                ring_point(i + 1, j, b);
                ring_point(i, j, a);
                sphere_vertex(b, r, nscale, tex);
                sphere_vertex(a, r, nscale, tex);
            }
            glEnd();
        }
    }
}

static void sphere(double r, float nscale, int tex)
{
    sphere_part(r, nscale, tex, 0, LAT, 0, LON);
}

static void v4(GLenum pname, GLenum light, float a, float b, float c, float d)
{
    GLfloat v[4] = {a, b, c, d};
    glLightfv(light, pname, v);
}

static void mat4(GLenum face, GLenum pname, float a, float b, float c, float d)
{
    GLfloat v[4] = {a, b, c, d};
    glMaterialfv(face, pname, v);
}

/* Common setup: projection, black background, depth test, standard lights. */
static void common_setup(void)
{
    glViewport(0, 0, W, H);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(-1.2, 1.2, -1.2, 1.2, -10, 10);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    glClearColor(0, 0, 0, 0);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glShadeModel(GL_SMOOTH);
    /* SCENE_TEX_INCOMPLETE=zero: GL_TEXTURE_2D enabled with texture 0 (no image) bound, as
     * xscreensaver's text code leaves it; =mipmap: a texture with only level 0 under the
     * default mipmap filter. Both are incomplete: GL draws as if texturing were off. */
    const char *inc = getenv("SCENE_TEX_INCOMPLETE");
    if (inc) {
        static const unsigned char red[4 * 4 * 4] = {255, 0, 0, 255};
        glEnable(GL_TEXTURE_2D);
        if (!strcmp(inc, "list_zero")) {
            /* A complete red texture bound now; the scene's display list binds texture 0
             * before it draws (list_rotated), as xscreensaver's winduprobot does. */
            glBindTexture(GL_TEXTURE_2D, 7);
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, 4, 4, 0, GL_RGBA, GL_UNSIGNED_BYTE, red);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        } else if (!strcmp(inc, "mipmap")) {
            glBindTexture(GL_TEXTURE_2D, 7);
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, 4, 4, 0, GL_RGBA, GL_UNSIGNED_BYTE, red);
        } else {
            glBindTexture(GL_TEXTURE_2D, 0);
        }
    }
}

static void standard_lighting(float lx, float ly, float lz, float lw)
{
    GLfloat gamb[4] = {0.2f, 0.2f, 0.2f, 1.0f};
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, gamb);
    v4(GL_AMBIENT, GL_LIGHT0, 0.1f, 0.1f, 0.1f, 1.0f);
    v4(GL_DIFFUSE, GL_LIGHT0, 0.8f, 0.8f, 0.8f, 1.0f);
    v4(GL_SPECULAR, GL_LIGHT0, 0, 0, 0, 1.0f);
    /* SCENE_LIGHT_SCALE: a directional light's position scaled (a tiny or huge direction,
     * which GL normalizes). */
    float ls = (lw == 0.0f && getenv("SCENE_LIGHT_SCALE")) ? (float)atof(getenv("SCENE_LIGHT_SCALE")) : 1.0f;
    v4(GL_POSITION, GL_LIGHT0, lx * ls, ly * ls, lz * ls, lw); /* identity modelview */
    mat4(GL_FRONT_AND_BACK, GL_AMBIENT, 0.3f, 0.2f, 0.1f, 1.0f);
    mat4(GL_FRONT_AND_BACK, GL_DIFFUSE, 0.9f, 0.5f, 0.2f, 1.0f);
    mat4(GL_FRONT_AND_BACK, GL_SPECULAR, 0, 0, 0, 1.0f);
    mat4(GL_FRONT_AND_BACK, GL_EMISSION, 0, 0, 0, 1.0f);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
}

static void scene_sphere_dir(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    sphere(1.0, 1.0f, 0);
}

/*
 * sphere_turns: sphere_dir with each triangle in its own glBegin/glEnd (as xscreensaver's
 * splodesic), and the state the light set-up is computed from changed between them while the
 * picture stays the same: every other triangle is drawn under glRotatef(180, 0, 0, 1) with its
 * positions and normals turned back (x and y negated), the light re-specified under that
 * modelview so that it stays (1,1,1) in eye space; every third has its normals three times too
 * long under GL_NORMALIZE, the others unit normals without it. A set-up kept from the previous
 * primitive when one of these changed draws the wrong band there.
 */
static void turns_vertex(const double p[3], int turned, float scale)
{
    double s = turned ? -1.0 : 1.0;
    glNormal3f((float)(s * p[0]) * scale, (float)(s * p[1]) * scale, (float)p[2] * scale);
    glVertex3f((float)(s * p[0]), (float)(s * p[1]), (float)p[2]);
}

static void scene_sphere_turns(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    int k = 0;
    for (int i = 0; i < LAT; i++) {
        for (int j = 0; j < LON; j++) {
            double q[4][3];
            /* the quad of sphere()'s strip, counter-clockwise */
            ring_point(i + 1, j, q[0]); ring_point(i, j, q[1]);
            ring_point(i, j + 1, q[2]); ring_point(i + 1, j + 1, q[3]);
            int tris[2][3] = {{0, 1, 2}, {0, 2, 3}};
            for (int t = 0; t < 2; t++, k++) {
                if ((i == 0 && t == 0) || (i == LAT - 1 && t == 1)) continue; /* degenerate at the poles */
                int turned = k & 1;
                float scale = (k % 3 == 0) ? 3.0f : 1.0f;
                if (scale != 1.0f) glEnable(GL_NORMALIZE); else glDisable(GL_NORMALIZE);
                glPushMatrix();
                if (turned) glRotatef(180.0f, 0.0f, 0.0f, 1.0f);
                float pos[4] = {turned ? -1.0f : 1.0f, turned ? -1.0f : 1.0f, 1.0f, 0.0f};
                glLightfv(GL_LIGHT0, GL_POSITION, pos);
                glBegin(GL_TRIANGLES);
                for (int v = 0; v < 3; v++) turns_vertex(q[tris[t][v]], turned, scale);
                glEnd();
                glPopMatrix();
            }
        }
    }
    glDisable(GL_NORMALIZE);
}

/*
 * sphere_pertri_kept: sphere_dir with each triangle in its own glBegin/glEnd and, between
 * them, only calls that do not make celgl draw or put back what it keeps from one primitive
 * to the next (the same glMaterial again, a glColor and a glNormal outside the primitive;
 * lighting is on, colour material off: they change nothing drawn), once a glGetError in the
 * middle (which does). Afterwards the state the program set is checked: the current colour,
 * lighting on, no 1D texturing on any unit, unit 0 active, the secondary colour GL's default;
 * a difference is printed and the scene fails.
 */
static void scene_sphere_pertri_kept(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    int k = 0, mid = LAT * LON;
    for (int i = 0; i < LAT; i++) {
        for (int j = 0; j < LON; j++) {
            double q[4][3];
            ring_point(i + 1, j, q[0]); ring_point(i, j, q[1]);
            ring_point(i, j + 1, q[2]); ring_point(i + 1, j + 1, q[3]);
            int tris[2][3] = {{0, 1, 2}, {0, 2, 3}};
            for (int t = 0; t < 2; t++, k++) {
                if ((i == 0 && t == 0) || (i == LAT - 1 && t == 1)) continue; /* degenerate at the poles */
                mat4(GL_FRONT_AND_BACK, GL_DIFFUSE, 0.9f, 0.5f, 0.2f, 1.0f);
                glColor4f(0.25f, 0.5f, 0.75f, 1.0f);
                glNormal3f(0.0f, 0.0f, 1.0f);
                if (k == mid) glGetError();
                glBegin(GL_TRIANGLES);
                for (int v = 0; v < 3; v++) turns_vertex(q[tris[t][v]], 0, 1.0f);
                glEnd();
            }
        }
    }
    int bad = 0;
    GLfloat c[4], sc[4];
    glGetFloatv(GL_CURRENT_COLOR, c);
    glGetFloatv(GL_CURRENT_SECONDARY_COLOR, sc);
    if (c[0] != 0.25f || c[1] != 0.5f || c[2] != 0.75f || c[3] != 1.0f) {
        fprintf(stderr, "sphere_pertri_kept: current colour %g %g %g %g\n", c[0], c[1], c[2], c[3]);
        bad = 1;
    }
    if (sc[0] != 0.0f || sc[1] != 0.0f || sc[2] != 0.0f) {
        fprintf(stderr, "sphere_pertri_kept: secondary colour %g %g %g\n", sc[0], sc[1], sc[2]);
        bad = 1;
    }
    if (!glIsEnabled(GL_LIGHTING)) {
        fprintf(stderr, "sphere_pertri_kept: lighting off\n");
        bad = 1;
    }
    GLint units = 1, active = 0;
    glGetIntegerv(GL_MAX_TEXTURE_UNITS, &units);
    glGetIntegerv(GL_ACTIVE_TEXTURE, &active);
    if (active != GL_TEXTURE0) {
        fprintf(stderr, "sphere_pertri_kept: active unit %#x\n", active);
        bad = 1;
    }
    for (int u = 0; u < units; u++) {
        glActiveTexture(GL_TEXTURE0 + u);
        if (glIsEnabled(GL_TEXTURE_1D)) {
            fprintf(stderr, "sphere_pertri_kept: 1D texturing on unit %d\n", u);
            bad = 1;
        }
    }
    glActiveTexture(GL_TEXTURE0);
    if (glGetError() != GL_NO_ERROR) {
        fprintf(stderr, "sphere_pertri_kept: a GL error\n");
        bad = 1;
    }
    if (bad) exit(3);
}

/*
 * list_switch: one display list that switches lighting and texturing between its own draws
 * (xscreensaver's lavalite): an unlit textured quad in the lower-left corner, the lit sphere,
 * an unlit grey quad in the upper-right corner, lighting left on. SCENE_SWITCH=nested: the
 * three draws are lists of their own, called from the outer list between the switches;
 * =cae: the list is compiled with GL_COMPILE_AND_EXECUTE (its execution is the frame);
 * =twice: called twice (the second time the switch lists already hold their programs; the
 * depth test keeps the first call's pixels); =own: cleared and called under the program's own
 * shader, then again without; =many: the list first switches lighting on and off 12 times
 * around off-screen triangles (24 switches before the first corner quad, as xscreensaver's
 * lament's lists switch often). Prints the state after the list.
 */
static void offscreen_triangle(void)
{
    glBegin(GL_TRIANGLES);
    glNormal3f(0, 0, 1);
    glVertex3f(5, 5, 0); glVertex3f(6, 5, 0); glVertex3f(5, 6, 0);
    glEnd();
}

static void corner_quad(float x0, float y0, float x1, float y1)
{
    glBegin(GL_QUADS);
    glTexCoord2f(0, 0); glVertex3f(x0, y0, 0);
    glTexCoord2f(1, 0); glVertex3f(x1, y0, 0);
    glTexCoord2f(1, 1); glVertex3f(x1, y1, 0);
    glTexCoord2f(0, 1); glVertex3f(x0, y1, 0);
    glEnd();
}

static void scene_list_switch(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    static const unsigned char checker[4 * 4 * 4] = {
        255, 0, 0, 255,  0, 255, 0, 255,  255, 0, 0, 255,  0, 255, 0, 255,
        0, 0, 255, 255,  255, 255, 0, 255,  0, 0, 255, 255,  255, 255, 0, 255,
        255, 0, 0, 255,  0, 255, 0, 255,  255, 0, 0, 255,  0, 255, 0, 255,
        0, 0, 255, 255,  255, 255, 0, 255,  0, 0, 255, 255,  255, 255, 0, 255,
    };
    glBindTexture(GL_TEXTURE_2D, 5);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, 4, 4, 0, GL_RGBA, GL_UNSIGNED_BYTE, checker);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    const char *how = getenv("SCENE_SWITCH");
    how = how ? how : "";
    int nested = !strcmp(how, "nested");
    GLuint l = glGenLists(4);
    if (nested) {
        glNewList(l + 1, GL_COMPILE);
        corner_quad(-1.2f, -1.2f, -0.8f, -0.8f);
        glEndList();
        glNewList(l + 2, GL_COMPILE);
        sphere(1.0, 1.0f, 0);
        glEndList();
        glNewList(l + 3, GL_COMPILE);
        glColor3f(0.6f, 0.6f, 0.6f);
        corner_quad(0.8f, 0.8f, 1.2f, 1.2f);
        glEndList();
    }
    glNewList(l, !strcmp(how, "cae") ? GL_COMPILE_AND_EXECUTE : GL_COMPILE);
    if (!strcmp(how, "many")) {
        for (int k = 0; k < 12; k++) {
            glEnable(GL_LIGHTING);
            offscreen_triangle();
            glDisable(GL_LIGHTING);
            offscreen_triangle();
        }
    }
    glDisable(GL_LIGHTING);
    glEnable(GL_TEXTURE_2D);
    glColor3f(1, 1, 1);
    if (nested) glCallList(l + 1); else corner_quad(-1.2f, -1.2f, -0.8f, -0.8f);
    glDisable(GL_TEXTURE_2D);
    glEnable(GL_LIGHTING);
    if (nested) glCallList(l + 2); else sphere(1.0, 1.0f, 0);
    glDisable(GL_LIGHTING);
    if (nested) {
        glCallList(l + 3);
    } else {
        glColor3f(0.6f, 0.6f, 0.6f);
        corner_quad(0.8f, 0.8f, 1.2f, 1.2f);
    }
    glEnable(GL_LIGHTING);
    glEndList();
    if (strcmp(how, "cae")) glCallList(l);
    if (!strcmp(how, "twice")) glCallList(l);
    if (!strcmp(how, "own")) {
        /* Then under the program's own shader (a constant colour): GL draws every draw of the
         * list with it, lit or not; the switch lists must not put celgl's programs in. */
        static const char *vs = "void main() { gl_Position = ftransform(); }";
        static const char *fs = "void main() { gl_FragColor = vec4(0.25, 0.5, 0.75, 1.0); }";
        GLuint p = glCreateProgram();
        const char *src[2] = {vs, fs};
        GLenum ty[2] = {GL_VERTEX_SHADER, GL_FRAGMENT_SHADER};
        for (int i = 0; i < 2; i++) {
            GLuint sh = glCreateShader(ty[i]);
            glShaderSource(sh, 1, &src[i], NULL);
            glCompileShader(sh);
            glAttachShader(p, sh);
        }
        glLinkProgram(p);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glUseProgram(p);
        glCallList(l);
        glUseProgram(0);
        glCallList(l);
    }
    GLint program = -1, binding = -1, active = -1;
    glGetIntegerv(GL_CURRENT_PROGRAM, &program);
    glGetIntegerv(GL_TEXTURE_BINDING_2D, &binding);
    glGetIntegerv(GL_ACTIVE_TEXTURE, &active);
    printf("state program=%d lighting=%d texture_2d=%d binding=%d active=0x%x islist=%d error=0x%x\n", program,
           glIsEnabled(GL_LIGHTING), glIsEnabled(GL_TEXTURE_2D), binding, active, glIsList(l), glGetError());
}

/*
 * alpha_fade: lighting as sphere_dir; a lit quad strip (normal +z: L.n = 0.577) from x = -1 to
 * 1, y in [-0.5, 0.5], in 8 segments, blended over black, whose diffuse alpha falls linearly
 * from 1 at x = -1 to 0 at x = 1: glMaterial(GL_FRONT, GL_DIFFUSE) per vertex pair (diffuse
 * (0.9, 0.5, 0.2, a)), or with SCENE_CM glColor4f under glColorMaterial(GL_FRONT, GL_DIFFUSE)
 * (sonar's fading sweep). SCENE_LIST: from a display list.
 */
static void scene_alpha_fade(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    glDisable(GL_DEPTH_TEST);
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    int cm = getenv("SCENE_CM") != NULL;
    if (cm) {
        glColorMaterial(GL_FRONT, GL_DIFFUSE);
        glEnable(GL_COLOR_MATERIAL);
    }
    GLuint l = 0;
    if (getenv("SCENE_LIST")) {
        l = glGenLists(1);
        glNewList(l, GL_COMPILE);
    }
    glNormal3f(0, 0, 1);
    glBegin(GL_QUAD_STRIP);
    for (int i = 0; i <= 8; i++) {
        float a = 1.0f - i / 8.0f, x = -1.0f + i / 4.0f;
        if (cm)
            glColor4f(0.9f, 0.5f, 0.2f, a);
        else
            mat4(GL_FRONT, GL_DIFFUSE, 0.9f, 0.5f, 0.2f, a);
        glVertex2f(x, -0.5f);
        glVertex2f(x, 0.5f);
    }
    glEnd();
    if (l) {
        glEndList();
        glCallList(l);
    }
    glDisable(GL_BLEND);
    glDisable(GL_COLOR_MATERIAL);
}

/*
 * failed_new_list_zero / _mode / _begin: a glNewList GL refuses inside another list
 * (GL_INVALID_OPERATION), then one more: of list 0 (GL_INVALID_VALUE), with a bad mode
 * (GL_INVALID_ENUM), or between glBegin and glEnd (GL_INVALID_OPERATION); the errors drained,
 * then sphere_dir. Expected: as sphere_dir (no list is being compiled).
 */
static void scene_failed_new_list(int how)
{
    GLuint l = glGenLists(2);
    glNewList(l, GL_COMPILE);
    glNewList(l + 1, GL_COMPILE_AND_EXECUTE);
    glEndList();
    if (how == 0) glNewList(0, GL_COMPILE);
    if (how == 1) glNewList(l, 0x1234);
    if (how == 2) {
        glBegin(GL_TRIANGLES);
        glNewList(l, GL_COMPILE);
        glEnd();
    }
    while (glGetError() != GL_NO_ERROR) {
    }
    scene_sphere_dir();
}

/*
 * begin_in_list: a list holding a glBegin and a vertex but no glEnd (GL ends the primitive
 * with the list, without an error), then sphere_dir. Expected: as sphere_dir.
 */
static void scene_begin_in_list(void)
{
    GLuint l = glGenLists(1);
    glNewList(l, GL_COMPILE);
    glBegin(GL_TRIANGLES);
    glVertex2f(0, 0);
    glEndList();
    scene_sphere_dir();
}

/*
 * pixel_transfer: sphere_dir drawn while the program has glPixelTransfer scale and bias set
 * (they apply to pixel uploads, never to lit drawing). Expected: as sphere_dir.
 */
static void scene_pixel_transfer(void)
{
    glPixelTransferf(GL_RED_SCALE, 0.25f);
    glPixelTransferf(GL_GREEN_BIAS, 0.5f);
    scene_sphere_dir();
    glPixelTransferf(GL_RED_SCALE, 1.0f);
    glPixelTransferf(GL_GREEN_BIAS, 0.0f);
}

/*
 * fog_immediate / fog_list: sphere_dir with linear fog, colour (0,0,1), start 0, end 2. The
 * fog distance is |eye z|, the sphere's z, so the fog factor (2 - z) / 2 is 1 at the silhouette
 * (z = 0) and 0.5 at the centre (z = 1). Drawn in immediate mode or from a display list.
 */
static void fog_setup(void)
{
    static const GLfloat blue[4] = {0.0f, 0.0f, 1.0f, 1.0f};
    glEnable(GL_FOG);
    glFogi(GL_FOG_MODE, GL_LINEAR);
    glFogf(GL_FOG_START, 0.0f);
    glFogf(GL_FOG_END, 2.0f);
    glFogfv(GL_FOG_COLOR, blue);
}

static void scene_fog(int list)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    fog_setup();
    if (list) {
        GLuint l = glGenLists(1);
        glNewList(l, GL_COMPILE);
        sphere(1.0, 1.0f, 0);
        glEndList();
        glCallList(l);
    } else {
        sphere(1.0, 1.0f, 0);
    }
    glDisable(GL_FOG);
}

static void scene_sphere_pos(void)
{
    common_setup();
    standard_lighting(2, 1.5f, 3, 1);
    sphere(1.0, 1.0f, 0);
}

static void scene_ellipsoid_normalize(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    glEnable(GL_NORMALIZE);
    glScalef(1.0f, 0.5f, 0.8f);
    sphere(1.0, 1.0f, 0);
}

/*
 * Four spheres of radius 0.55 centred at (+-0.6, +-0.6, 0) (translated with
 * glTranslatef), light as sphere_dir.
 *   (-0.6,-0.6): AMBIENT_AND_DIFFUSE, colour (1.0, 0.2, 0.2, 1)
 *   ( 0.6,-0.6): AMBIENT_AND_DIFFUSE, colour (0.2, 1.0, 0.3, 1)
 *   (-0.6, 0.6): AMBIENT_AND_DIFFUSE, colour (0.3, 0.4, 1.0, 1)
 *   ( 0.6, 0.6): DIFFUSE only, colour (1.0, 1.0, 0.0, 0.6); ambient material
 *                re-set to (0.3, 0.2, 0.1, 1) first (colour material disabled
 *                while doing so).
 */
static void scene_colormat(void)
{
    static const float cols[4][4] = {
        {1.0f, 0.2f, 0.2f, 1.0f},
        {0.2f, 1.0f, 0.3f, 1.0f},
        {0.3f, 0.4f, 1.0f, 1.0f},
        {1.0f, 1.0f, 0.0f, 0.6f},
    };
    static const float ctr[4][2] = {{-0.6f, -0.6f}, {0.6f, -0.6f}, {-0.6f, 0.6f}, {0.6f, 0.6f}};
    common_setup();
    standard_lighting(1, 1, 1, 0);
    glColorMaterial(GL_FRONT, GL_AMBIENT_AND_DIFFUSE);
    glEnable(GL_COLOR_MATERIAL);
    for (int k = 0; k < 4; k++) {
        if (k == 3) {
            glDisable(GL_COLOR_MATERIAL);
            mat4(GL_FRONT, GL_AMBIENT, 0.3f, 0.2f, 0.1f, 1.0f);
            glColorMaterial(GL_FRONT, GL_DIFFUSE);
            glEnable(GL_COLOR_MATERIAL);
        }
        glColor4fv(cols[k]);
        glPushMatrix();
        glTranslatef(ctr[k][0], ctr[k][1], 0.0f);
        sphere(0.55, 1.0f, 0);
        glPopMatrix();
    }
    glDisable(GL_COLOR_MATERIAL);
}

/*
 * Lit sphere (as sphere_dir) with an 8x8 checkerboard texture, GL_NEAREST,
 * GL_MODULATE, unit 0.  Texture coordinates are planar:
 *   s = (x + 1) / 2, t = (y + 1) / 2
 * (affine in screen space, so they interpolate exactly).  Texel (i, j) is
 * colour A = (255,255,255,255) when (i + j) is even, else B = (64,128,192,255).
 */
static const unsigned char TEX_A[4] = {255, 255, 255, 255};
static const unsigned char TEX_B[4] = {64, 128, 192, 255};

static void make_checker(void)
{
    static unsigned char tex[8 * 8 * 4];
    for (int j = 0; j < 8; j++)
        for (int i = 0; i < 8; i++)
            memcpy(&tex[(j * 8 + i) * 4], ((i + j) & 1) ? TEX_B : TEX_A, 4);
    GLuint id;
    glGenTextures(1, &id);
    glBindTexture(GL_TEXTURE_2D, id);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, 8, 8, 0, GL_RGBA, GL_UNSIGNED_BYTE, tex);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
}

/*
 * multitex: the sphere of sphere_dir textured on three units at once, every coordinate
 * generated (issue 9, item 10):
 *   unit 0: the 8x8 checker (2D), GL_MODULATE, S and T object linear, planes (2,0,0,0) and
 *           (0,2,0,0);
 *   unit 1: an 8-texel 1D ramp (0.3 k/7, 0.15, 0.3 - 0.3 k/7, 1), GL_ADD, S eye linear,
 *           plane (0, 0.5, 0, 0.5);
 *   unit 2: a cube map, each face one colour with alpha 0.5, GL_DECAL, S, T, R reflection
 *           map.
 * SCENE_COMBINE=1 adds two units past the fourth under GL_COMBINE, both with a 2x2 texture
 * (red, green / blue, white; alphas 1, 0.75, 0.5, 0.25) and S, T object linear:
 *   unit 5: planes (0,3,0,0), (0,0,3,0); RGB INTERPOLATE(TEXTURE, PREVIOUS, CONSTANT) with
 *           GL_TEXTURE_ENV_COLOR (0.3, 0.6, 0.9, 0.4), ALPHA REPLACE(PRIMARY_COLOR);
 *   unit 6: planes (3,0,0,0), (0,0,3,0); RGB ADD_SIGNED(PREVIOUS, 1 - TEXTURE1's colour)
 *           (ARB_texture_env_crossbar), RGB_SCALE 2; ALPHA MODULATE(TEXTURE, PREVIOUS),
 *           ALPHA_SCALE 2.
 * SCENE_COMBINE=4: unit 6 under GL_COMBINE4_NV (NV_texture_env_combine4) instead: RGB
 *           ADD_SIGNED = PREVIOUS x (1 - ZERO) + (1 - TEXTURE1's colour) x TEXTURE's alpha,
 *           RGB_SCALE 2; ALPHA MODULATE(TEXTURE, PREVIOUS), ALPHA_SCALE 2.
 * Nearest filtering throughout. SCENE_UNLIT="r,g,b": lighting off and glColor(r,g,b) (the
 * fixed-function texturing of a flat colour: the test's oracle). SCENE_LIST: from a list.
 */
static void scene_multitex(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    make_checker();
    glEnable(GL_TEXTURE_2D);
    GLfloat sp[4] = {2, 0, 0, 0}, tp[4] = {0, 2, 0, 0}, ep[4] = {0, 0.5f, 0, 0.5f};
    glTexGeni(GL_S, GL_TEXTURE_GEN_MODE, GL_OBJECT_LINEAR);
    glTexGeni(GL_T, GL_TEXTURE_GEN_MODE, GL_OBJECT_LINEAR);
    glTexGenfv(GL_S, GL_OBJECT_PLANE, sp);
    glTexGenfv(GL_T, GL_OBJECT_PLANE, tp);
    glEnable(GL_TEXTURE_GEN_S);
    glEnable(GL_TEXTURE_GEN_T);

    glActiveTexture(GL_TEXTURE1);
    static unsigned char ramp[8 * 4];
    for (int k = 0; k < 8; k++) {
        ramp[4 * k] = (unsigned char)(0.3 * 255 * k / 7);
        ramp[4 * k + 1] = 38;
        ramp[4 * k + 2] = (unsigned char)(0.3 * 255 * (7 - k) / 7);
        ramp[4 * k + 3] = 255;
    }
    GLuint t1;
    glGenTextures(1, &t1);
    glBindTexture(GL_TEXTURE_1D, t1);
    glTexImage1D(GL_TEXTURE_1D, 0, GL_RGBA, 8, 0, GL_RGBA, GL_UNSIGNED_BYTE, ramp);
    glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_ADD);
    glTexGeni(GL_S, GL_TEXTURE_GEN_MODE, GL_EYE_LINEAR);
    glTexGenfv(GL_S, GL_EYE_PLANE, ep); /* identity modelview: eye plane as given */
    glEnable(GL_TEXTURE_GEN_S);
    glEnable(GL_TEXTURE_1D);

    glActiveTexture(GL_TEXTURE2);
    static const unsigned char faces[6][4] = {
        {255, 0, 0, 128}, {0, 255, 0, 128}, {0, 0, 255, 128},
        {255, 255, 0, 128}, {0, 255, 255, 128}, {255, 0, 255, 128},
    };
    GLuint t2;
    glGenTextures(1, &t2);
    glBindTexture(GL_TEXTURE_CUBE_MAP, t2);
    for (int f = 0; f < 6; f++) {
        unsigned char img[2 * 2 * 4];
        for (int k = 0; k < 4; k++)
            memcpy(img + 4 * k, faces[f], 4);
        glTexImage2D(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f, 0, GL_RGBA, 2, 2, 0, GL_RGBA, GL_UNSIGNED_BYTE, img);
    }
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_DECAL);
    glTexGeni(GL_S, GL_TEXTURE_GEN_MODE, GL_REFLECTION_MAP);
    glTexGeni(GL_T, GL_TEXTURE_GEN_MODE, GL_REFLECTION_MAP);
    glTexGeni(GL_R, GL_TEXTURE_GEN_MODE, GL_REFLECTION_MAP);
    glEnable(GL_TEXTURE_GEN_S);
    glEnable(GL_TEXTURE_GEN_T);
    glEnable(GL_TEXTURE_GEN_R);
    glEnable(GL_TEXTURE_CUBE_MAP);

    if (getenv("SCENE_COMBINE")) {
        static const unsigned char quad[4 * 4] = {255, 0, 0, 255, 0, 255, 0, 191, 0, 0, 255, 128, 255, 255, 255, 64};
        GLuint t5;
        glGenTextures(1, &t5);
        for (int u = 5; u <= 6; u++) {
            glActiveTexture(GL_TEXTURE0 + u);
            glBindTexture(GL_TEXTURE_2D, t5);
            if (u == 5) {
                glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, 2, 2, 0, GL_RGBA, GL_UNSIGNED_BYTE, quad);
                glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
                glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
            }
            GLfloat s5[4] = {0, 3, 0, 0}, s6[4] = {3, 0, 0, 0}, t56[4] = {0, 0, 3, 0};
            glTexGeni(GL_S, GL_TEXTURE_GEN_MODE, GL_OBJECT_LINEAR);
            glTexGeni(GL_T, GL_TEXTURE_GEN_MODE, GL_OBJECT_LINEAR);
            glTexGenfv(GL_S, GL_OBJECT_PLANE, u == 5 ? s5 : s6);
            glTexGenfv(GL_T, GL_OBJECT_PLANE, t56);
            glEnable(GL_TEXTURE_GEN_S);
            glEnable(GL_TEXTURE_GEN_T);
            glEnable(GL_TEXTURE_2D);
            glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_COMBINE);
        }
        int four = !strcmp(getenv("SCENE_COMBINE"), "4");
        glActiveTexture(GL_TEXTURE5);
        GLfloat cc[4] = {0.3f, 0.6f, 0.9f, 0.4f};
        glTexEnvfv(GL_TEXTURE_ENV, GL_TEXTURE_ENV_COLOR, cc);
        glTexEnvi(GL_TEXTURE_ENV, GL_COMBINE_RGB, GL_INTERPOLATE);
        glTexEnvi(GL_TEXTURE_ENV, GL_SRC0_RGB, GL_TEXTURE);
        glTexEnvi(GL_TEXTURE_ENV, GL_SRC1_RGB, GL_PREVIOUS);
        glTexEnvi(GL_TEXTURE_ENV, GL_SRC2_RGB, GL_CONSTANT);
        glTexEnvi(GL_TEXTURE_ENV, GL_OPERAND2_RGB, GL_SRC_COLOR);
        glTexEnvi(GL_TEXTURE_ENV, GL_COMBINE_ALPHA, GL_REPLACE);
        glTexEnvi(GL_TEXTURE_ENV, GL_SRC0_ALPHA, GL_PRIMARY_COLOR);
        glActiveTexture(GL_TEXTURE6);
        glTexEnvi(GL_TEXTURE_ENV, GL_COMBINE_RGB, GL_ADD_SIGNED);
        glTexEnvi(GL_TEXTURE_ENV, GL_SRC0_RGB, GL_PREVIOUS);
        glTexEnvi(GL_TEXTURE_ENV, GL_SRC1_RGB, GL_TEXTURE1);
        glTexEnvi(GL_TEXTURE_ENV, GL_OPERAND1_RGB, GL_ONE_MINUS_SRC_COLOR);
        if (four) {
            glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_COMBINE4_NV);
            glTexEnvi(GL_TEXTURE_ENV, GL_SRC1_RGB, GL_ZERO);
            glTexEnvi(GL_TEXTURE_ENV, GL_SRC2_RGB, GL_TEXTURE1);
            glTexEnvi(GL_TEXTURE_ENV, GL_OPERAND2_RGB, GL_ONE_MINUS_SRC_COLOR);
            glTexEnvi(GL_TEXTURE_ENV, GL_SOURCE3_RGB_NV, GL_TEXTURE);
            glTexEnvi(GL_TEXTURE_ENV, GL_OPERAND3_RGB_NV, GL_SRC_ALPHA);
        }
        glTexEnvf(GL_TEXTURE_ENV, GL_RGB_SCALE, 2.0f);
        glTexEnvi(GL_TEXTURE_ENV, GL_COMBINE_ALPHA, GL_MODULATE);
        glTexEnvf(GL_TEXTURE_ENV, GL_ALPHA_SCALE, 2.0f);
    }
    glActiveTexture(GL_TEXTURE0);

    const char *unlit = getenv("SCENE_UNLIT");
    if (unlit) {
        float r = 0, g = 0, b = 0;
        sscanf(unlit, "%f,%f,%f", &r, &g, &b);
        glDisable(GL_LIGHTING);
        glColor4f(r, g, b, 1.0f);
    }
    if (getenv("SCENE_LIST")) {
        GLuint l = glGenLists(1);
        glNewList(l, GL_COMPILE);
        sphere(1.0, 1.0f, 0);
        glEndList();
        glCallList(l);
    } else {
        sphere(1.0, 1.0f, 0);
    }
}

/*
 * texgen_immediate / texgen_list: the lit sphere of sphere_dir with the checker texture
 * applied by sphere-map texture coordinate generation (S and T), GL_MODULATE: environment
 * mapping as the old demos do it. Drawn in immediate mode or from a display list.
 */
static void scene_texgen(int list)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    make_checker();
    glEnable(GL_TEXTURE_2D);
    glTexGeni(GL_S, GL_TEXTURE_GEN_MODE, GL_SPHERE_MAP);
    glTexGeni(GL_T, GL_TEXTURE_GEN_MODE, GL_SPHERE_MAP);
    glEnable(GL_TEXTURE_GEN_S);
    glEnable(GL_TEXTURE_GEN_T);
    if (list) {
        GLuint l = glGenLists(1);
        glNewList(l, GL_COMPILE);
        sphere(1.0, 1.0f, 0);
        glEndList();
        glCallList(l);
    } else {
        sphere(1.0, 1.0f, 0);
    }
    glDisable(GL_TEXTURE_GEN_S);
    glDisable(GL_TEXTURE_GEN_T);
    glDisable(GL_TEXTURE_2D);
}

/* SCENE_TEX_IN_LIST=1: texture 0 bound outside, the sphere drawn from a display list that
 * binds the checker itself before its draw (issue 9: a list that binds another name). */
static void scene_textured(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    make_checker();
    if (getenv("SCENE_TEX_IN_LIST")) {
        GLint id = 0;
        glGetIntegerv(GL_TEXTURE_BINDING_2D, &id);
        glBindTexture(GL_TEXTURE_2D, 0);
        GLuint l = glGenLists(1);
        glNewList(l, GL_COMPILE);
        glBindTexture(GL_TEXTURE_2D, (GLuint)id);
        glEnable(GL_TEXTURE_2D);
        sphere(1.0, 1.0f, 1);
        glDisable(GL_TEXTURE_2D);
        glEndList();
        glCallList(l);
        return;
    }
    glEnable(GL_TEXTURE_2D);
    sphere(1.0, 1.0f, 1);
    glDisable(GL_TEXTURE_2D);
}

/* Lighting off throughout: gradients, a textured quad, lines, points, a fan. */
static void unlit_stuff(void)
{
    glDisable(GL_LIGHTING);
    glBegin(GL_TRIANGLES);
    glColor3f(1, 0, 0); glVertex2f(-1.1f, -1.1f);
    glColor3f(0, 1, 0); glVertex2f(0.2f, -1.0f);
    glColor3f(0, 0, 1); glVertex2f(-0.4f, 0.3f);
    glColor4ub(200, 100, 50, 255); glVertex3f(0.1f, 0.1f, 0.5f);
    glColor4ub(20, 200, 150, 255); glVertex3f(1.1f, 0.2f, -0.5f);
    glColor4ub(250, 250, 10, 255); glVertex3f(0.6f, 1.1f, 0.0f);
    glEnd();

    glEnable(GL_TEXTURE_2D);
    glColor3f(0.9f, 0.8f, 0.7f);
    glBegin(GL_QUADS);
    glTexCoord2f(0, 0); glVertex2f(0.3f, -1.1f);
    glTexCoord2f(2, 0); glVertex2f(1.1f, -1.1f);
    glTexCoord2f(2, 2); glVertex2f(1.1f, -0.3f);
    glTexCoord2f(0, 2); glVertex2f(0.3f, -0.3f);
    glEnd();
    glDisable(GL_TEXTURE_2D);

    glLineWidth(2.0f);
    glBegin(GL_LINES);
    glColor3f(1, 1, 1); glVertex2f(-1.15f, 1.15f);
    glColor3f(1, 0, 1); glVertex2f(1.15f, 0.4f);
    glColor3f(0, 1, 1); glVertex2f(-1.15f, -0.2f);
    glColor3f(1, 1, 0); glVertex2f(-0.2f, 1.15f);
    glEnd();
    glBegin(GL_LINE_STRIP);
    for (int k = 0; k <= 20; k++) {
        float a = (float)k / 20.0f;
        glColor3f(a, 0.5f, 1.0f - a);
        glVertex2f(-1.0f + 2.0f * a, 0.8f * sinf(6.0f * a) - 0.2f);
    }
    glEnd();

    glPointSize(3.0f);
    glBegin(GL_POINTS);
    for (int k = 0; k < 16; k++) {
        glColor3ub((GLubyte)(k * 16), (GLubyte)(255 - k * 16), 128);
        glVertex2f(-1.0f + 0.125f * k, 0.95f);
    }
    glEnd();

    glShadeModel(GL_FLAT);
    glBegin(GL_TRIANGLE_FAN);
    glColor3f(0.5f, 0.5f, 0.5f); glVertex2f(-0.7f, 0.6f);
    for (int k = 0; k <= 6; k++) {
        float a = (float)k * (float)M_PI / 3.0f;
        glColor3f(0.5f + 0.5f * cosf(a), 0.5f + 0.5f * sinf(a), 0.3f);
        glVertex2f(-0.7f + 0.3f * cosf(a), 0.6f + 0.3f * sinf(a));
    }
    glEnd();
    glShadeModel(GL_SMOOTH);
}

static void scene_unlit(void)
{
    common_setup();
    make_checker();
    unlit_stuff();
}

/*
 * Unlit gradient quad in the bottom-left corner, a lit sphere (as sphere_dir),
 * then an unlit quad in the top-right corner drawn with the current colour
 * set before the sphere (no glColor after the sphere) and with the texture.
 * Corners [-1.2,-0.85]^2 and [0.85,1.2]^2 do not touch the unit sphere.
 * Prints the state afterwards.
 */
static void scene_mixed(void)
{
    common_setup();
    make_checker();
    glDisable(GL_TEXTURE_2D);
    glBegin(GL_QUADS);
    glColor3f(1, 0, 0); glVertex2f(-1.2f, -1.2f);
    glColor3f(0, 1, 0); glVertex2f(-0.85f, -1.2f);
    glColor3f(0, 0, 1); glVertex2f(-0.85f, -0.85f);
    glColor3f(1, 1, 1); glVertex2f(-1.2f, -0.85f);
    glEnd();

    glColor4f(0.3f, 0.6f, 0.9f, 1.0f);
    standard_lighting(1, 1, 1, 0);
    sphere(1.0, 1.0f, 0);
    glDisable(GL_LIGHTING);

    glEnable(GL_TEXTURE_2D);
    glBegin(GL_QUADS);
    glTexCoord2f(0, 0); glVertex2f(0.85f, 0.85f);
    glTexCoord2f(1, 0); glVertex2f(1.2f, 0.85f);
    glTexCoord2f(1, 1); glVertex2f(1.2f, 1.2f);
    glTexCoord2f(0, 1); glVertex2f(0.85f, 1.2f);
    glEnd();
    glDisable(GL_TEXTURE_2D);

    /* And an unlit gradient triangle over the bottom-right corner. */
    glBegin(GL_TRIANGLES);
    glColor3f(1, 1, 0); glVertex2f(0.85f, -1.2f);
    glColor3f(0, 1, 1); glVertex2f(1.2f, -1.2f);
    glColor3f(1, 0, 1); glVertex2f(1.2f, -0.85f);
    glEnd();
    glFinish();

    GLint active = 0;
    GLfloat col[4] = {0, 0, 0, 0};
    glGetIntegerv(GL_ACTIVE_TEXTURE, &active);
    glGetFloatv(GL_CURRENT_COLOR, col);
    printf("state lighting=%d active_texture=0x%x color=%g,%g,%g,%g tex1d=%d\n",
           (int)glIsEnabled(GL_LIGHTING), (unsigned)active, col[0], col[1], col[2], col[3],
           (int)glIsEnabled(GL_TEXTURE_1D));
}

/* Sphere as sphere_dir, GL_NORMALIZE on, normals = unit normal * nscale. */
static void scene_degenerate(float nscale)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    glEnable(GL_NORMALIZE);
    sphere(1.0, nscale, 0);
}

/*
 * normal_quad: lighting as sphere_dir; a quad over the middle of the frame (x, y in
 * [-0.5, 0.5]) with one normal (0, 0, SCENE_NZ) for all four vertices (SCENE_NZ read with
 * strtof: "inf", "-inf", "1e-40" (subnormal), ...), in immediate mode, or compiled into a
 * display list and called when SCENE_LIST is set, or from client arrays (glDrawArrays, the
 * normal from a normal array; with SCENE_VBO the normals in a buffer object, see there) when
 * SCENE_ARRAYS is set. L.n of the direction (0,0,+-1) is
 * +-0.577. SCENE_MV_SCALE=S (after the light is placed): the modelview scaled by S and the
 * projection by 1/S, so the quad draws where it did while the eye-space normal is scaled by
 * 1/S (a normal matrix the toon program must treat as degenerate: issue 10's lean variant).
 */
static void scene_normal_quad(void)
{
    const char *nz_s = getenv("SCENE_NZ");
    float nz = nz_s ? strtof(nz_s, NULL) : 1.0f;
    const char *mv_s = getenv("SCENE_MV_SCALE");
    common_setup();
    standard_lighting(1, 1, 1, 0);
    if (mv_s) {
        float k = strtof(mv_s, NULL);
        glMatrixMode(GL_PROJECTION);
        glScalef(1.0f / k, 1.0f / k, 1.0f / k);
        glMatrixMode(GL_MODELVIEW);
        glScalef(k, k, k);
    }
    if (getenv("SCENE_ARRAYS")) {
        static GLfloat pos[12] = {-0.5f, -0.5f, 0.0f, 0.5f, -0.5f, 0.0f, 0.5f, 0.5f, 0.0f, -0.5f, 0.5f, 0.0f};
        static GLfloat nrm[12];
        for (int k = 0; k < 4; k++) {
            nrm[3 * k] = 0.0f;
            nrm[3 * k + 1] = 0.0f;
            nrm[3 * k + 2] = nz;
        }
        glEnableClientState(GL_VERTEX_ARRAY);
        glEnableClientState(GL_NORMAL_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, pos);
        GLuint vbo = 0;
        if (getenv("SCENE_VBO")) {
            /* The normals in a buffer object, after 16 bytes of something else (the pointer is
             * an offset); SCENE_VBO=rewrite: first plain normals (0, 0, 1), drawn, then the
             * frame cleared, the buffer rewritten with SCENE_NZ's by glBufferSubData and the quad
             * drawn again. */
            int rewrite = !strcmp(getenv("SCENE_VBO"), "rewrite");
            static GLfloat plain[12] = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
            glGenBuffers(1, &vbo);
            glBindBuffer(GL_ARRAY_BUFFER, vbo);
            glBufferData(GL_ARRAY_BUFFER, 16 + sizeof nrm, NULL, GL_STATIC_DRAW);
            glBufferSubData(GL_ARRAY_BUFFER, 16, sizeof nrm, rewrite ? plain : nrm);
            glNormalPointer(GL_FLOAT, 0, (const void *)16);
            glBindBuffer(GL_ARRAY_BUFFER, 0);
            if (rewrite) {
                glDrawArrays(GL_QUADS, 0, 4);
                glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
                glBindBuffer(GL_ARRAY_BUFFER, vbo);
                glBufferSubData(GL_ARRAY_BUFFER, 16, sizeof nrm, nrm);
                glBindBuffer(GL_ARRAY_BUFFER, 0);
            }
        } else {
            glNormalPointer(GL_FLOAT, 0, nrm);
        }
        glDrawArrays(GL_QUADS, 0, 4);
        glDisableClientState(GL_NORMAL_ARRAY);
        glDisableClientState(GL_VERTEX_ARRAY);
        if (vbo) glDeleteBuffers(1, &vbo);
        return;
    }
    GLuint l = 0;
    if (getenv("SCENE_LIST")) {
        l = glGenLists(1);
        glNewList(l, GL_COMPILE);
    }
    glBegin(GL_QUADS);
    glNormal3f(0.0f, 0.0f, nz);
    glVertex3f(-0.5f, -0.5f, 0.0f);
    glVertex3f(0.5f, -0.5f, 0.0f);
    glVertex3f(0.5f, 0.5f, 0.0f);
    glVertex3f(-0.5f, 0.5f, 0.0f);
    glEnd();
    if (l) {
        glEndList();
        glCallList(l);
    }
}

/*
 * lane_attrs: lighting as sphere_dir; 120 small lit quads along the bottom edge, each its own
 * glBegin/glEnd with normal (0, 0, 1); then, outside any primitive, glNormal3f(0, 0, +inf) and
 * a quad over the middle of the frame (x, y in [-0.5, 0.5]) from a client vertex array without
 * a normal array: it takes the current normal, infinite, whose direction (0, 0, 1) is lit.
 * celgl sends the run's attributes straight to the driver (the glBegin lane): its model must
 * read the normal back before the array draw, or it takes the stale, plain normal and shades
 * the infinite one with the lean program (issue 10).
 */
/* A quad over the middle of the frame (x, y in [-0.5, 0.5]), normal (0, 0, 1). */
static void middle_quad(void)
{
    glBegin(GL_QUADS);
    glNormal3f(0.0f, 0.0f, 1.0f);
    glVertex3f(-0.5f, -0.5f, 0.0f);
    glVertex3f(0.5f, -0.5f, 0.0f);
    glVertex3f(0.5f, 0.5f, 0.0f);
    glVertex3f(-0.5f, 0.5f, 0.0f);
    glEnd();
}

/* 120 small quads along the bottom edge, each its own glBegin/glEnd with normal (0, 0, 1),
 * after a glColor3f(0, 1, 0) each when `green`. */
static void bottom_row_quads(int green)
{
    for (int i = 0; i < 120; i++) {
        float x = -1.2f + i * 0.02f;
        if (green) glColor3f(0.0f, 1.0f, 0.0f);
        glBegin(GL_QUADS);
        glNormal3f(0.0f, 0.0f, 1.0f);
        glVertex3f(x, -1.2f, 0.0f);
        glVertex3f(x + 0.02f, -1.2f, 0.0f);
        glVertex3f(x + 0.02f, -1.18f, 0.0f);
        glVertex3f(x, -1.18f, 0.0f);
        glEnd();
    }
}

static void scene_lane_attrs(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    bottom_row_quads(0);
    static const GLfloat pos[12] = {-0.5f, -0.5f, 0.0f, 0.5f, -0.5f, 0.0f, 0.5f, 0.5f, 0.0f, -0.5f, 0.5f, 0.0f};
    glNormal3f(0.0f, 0.0f, INFINITY);
    glEnableClientState(GL_VERTEX_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, pos);
    glDrawArrays(GL_QUADS, 0, 4);
    glDisableClientState(GL_VERTEX_ARRAY);
}

/*
 * lane_color: lighting as sphere_dir, GL_COLOR_MATERIAL on (ambient and diffuse track the
 * colour); 120 small quads along the bottom edge, each its own glBegin/glEnd after a
 * glColor3f(0, 1, 0), normal (0, 0, 1); then glColor3f(1, 0, 0) outside any primitive, colour
 * material off (the material keeps red, as GL tracked it) and a quad over the middle of the
 * frame (x, y in [-0.5, 0.5]), normal (0, 0, 1): lit with a red material. celgl takes those
 * colours without its model at each call (issue 10) and must still give the model the last.
 */
static void scene_lane_color(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
    glEnable(GL_COLOR_MATERIAL);
    bottom_row_quads(1);
    glColor3f(1.0f, 0.0f, 0.0f);
    glDisable(GL_COLOR_MATERIAL);
    middle_quad();
}

/*
 * colour_grid: lighting as sphere_dir, GL_COLOR_MATERIAL on (ambient and diffuse track the
 * colour); GRID x GRID small quads as material_grid's, normal (0, 0, 1), each its own
 * glBegin/glEnd after a glColor of its own (red, green, blue or white by (i + 2 j) % 4 at 0.8
 * of full), or with SCENE_GRID_COLOUR_INSIDE that glColor just after the glBegin, before the
 * first vertex (a colour per primitive all the same). Then, depth test off, the square
 * [-0.5, 0.5]^2 twice over as 4 x 4 quads, each its own glBegin/glEnd with a glColor before
 * each vertex: colour_at(x, y) = (0.2 + 0.6 (x + 0.5), 0.2 + 0.6 (y + 0.5), 0.5) at vertex
 * (x, y), linear in the position, so GL's interpolation gives colour_at at every point
 * whatever the triangulation. (Twice: the first primitive with colours inside it may be the
 * one that teaches celgl so, issue 10.)
 */
static void colour_vertex(float x, float y)
{
    glColor3f(0.2f + 0.6f * (x + 0.5f), 0.2f + 0.6f * (y + 0.5f), 0.5f);
    glVertex3f(x, y, 0.0f);
}

static void scene_colour_grid(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
    glEnable(GL_COLOR_MATERIAL);
    int n = getenv("SCENE_GRID") ? atoi(getenv("SCENE_GRID")) : 24;
    int inside = getenv("SCENE_GRID_COLOUR_INSIDE") != NULL;
    static const float cols[4][3] = {{0.8f, 0, 0}, {0, 0.8f, 0}, {0, 0, 0.8f}, {0.8f, 0.8f, 0.8f}};
    float d = 2.4f / n;
    for (int j = 0; j < n; j++) {
        for (int i = 0; i < n; i++) {
            float x = -1.2f + i * d, y = -1.2f + j * d;
            const float *c = cols[(i + 2 * j) % 4];
            if (!inside) glColor3fv(c);
            glBegin(GL_QUADS);
            if (inside) glColor3fv(c);
            glNormal3f(0.0f, 0.0f, 1.0f);
            glVertex3f(x, y, 0.0f);
            glVertex3f(x + d, y, 0.0f);
            glVertex3f(x + d, y + d, 0.0f);
            glVertex3f(x, y + d, 0.0f);
            glEnd();
        }
    }
    glDisable(GL_DEPTH_TEST);
    for (int pass = 0; pass < 2; pass++) {
        for (int j = 0; j < 4; j++) {
            for (int i = 0; i < 4; i++) {
                float x = -0.5f + i * 0.25f, y = -0.5f + j * 0.25f;
                glBegin(GL_QUADS);
                glNormal3f(0.0f, 0.0f, 1.0f);
                colour_vertex(x, y);
                colour_vertex(x + 0.25f, y);
                colour_vertex(x + 0.25f, y + 0.25f);
                colour_vertex(x, y + 0.25f);
                glEnd();
            }
        }
    }
}

/*
 * lane_light: lighting as sphere_dir; 120 small lit quads along the bottom edge, each its own
 * glBegin/glEnd with normal (0, 0, 1); then the light's direction changes outside any
 * primitive, to SCENE_LANE_LIGHT's: "away" (-1, -1, -1, 0), which leaves normal (0, 0, 1) in
 * shadow, or "none" (0, 0, 0, 0), no direction; and the middle of the frame (x, y in
 * [-0.5, 0.5]) is covered by 400 small quads, normal (0, 0, 1), each its own glBegin/glEnd. A
 * run like this is drawn by one kept toon program whose light comes from celgl's model
 * (issue 10): it must follow the change.
 */
static void scene_lane_light(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    bottom_row_quads(0);
    const char *how = getenv("SCENE_LANE_LIGHT");
    float d = (how && !strcmp(how, "none")) ? 0.0f : -1.0f;
    v4(GL_POSITION, GL_LIGHT0, d, d, d, 0.0f); /* identity modelview */
    for (int j = 0; j < 20; j++) {
        for (int i = 0; i < 20; i++) {
            float x = -0.5f + i * 0.05f, y = -0.5f + j * 0.05f;
            glBegin(GL_QUADS);
            glNormal3f(0.0f, 0.0f, 1.0f);
            glVertex3f(x, y, 0.0f);
            glVertex3f(x + 0.05f, y, 0.0f);
            glVertex3f(x + 0.05f, y + 0.05f, 0.0f);
            glVertex3f(x, y + 0.05f, 0.0f);
            glEnd();
        }
    }
}

/*
 * list_light: lighting as sphere_dir; display lists drawing lit quads with normal (0, 0, 1),
 * which change the light between their draws: the bottom row (bottom_row_quads), then the
 * light's direction set to SCENE_LIST_LIGHT's ("away" (-1, -1, -1, 0): normal (0, 0, 1) in
 * shadow; "none" (0, 0, 0, 0): no direction), then the middle quad. SCENE_LIST_CALLS=one
 * (default): all of it in one list, glCallList; "run": the row in one list, the light and the
 * middle quad in a second, both called by one glCallLists. Every draw of such a run has one
 * shading key: the toon program must not take the light from its uniforms set at the call
 * (issue 10: lists whose lights stay fixed do).
 */
static void scene_list_light(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    const char *how = getenv("SCENE_LIST_LIGHT"), *calls = getenv("SCENE_LIST_CALLS");
    float d = (how && !strcmp(how, "none")) ? 0.0f : -1.0f;
    int run = calls && !strcmp(calls, "run");
    GLuint l = glGenLists(2);
    glNewList(l, GL_COMPILE);
    bottom_row_quads(0);
    if (run) glEndList(), glNewList(l + 1, GL_COMPILE);
    v4(GL_POSITION, GL_LIGHT0, d, d, d, 0.0f); /* identity modelview */
    middle_quad();
    glEndList();
    if (run) {
        GLubyte names[2] = {0, 1};
        glListBase(l);
        glCallLists(2, GL_UNSIGNED_BYTE, names);
    } else {
        glCallList(l);
    }
}

/*
 * direct_attrs: lighting as sphere_dir, GL_COLOR_MATERIAL on (ambient and diffuse track the
 * colour), current colour green. Two long lit primitives (300 vertices of one point each, no
 * pixels), the second ending with glColor3f(1, 0, 0): under auto the second goes to the toon
 * program with its attributes straight to the driver (issue 10). Then colour material off (the
 * material keeps red, as GL tracked it) and 70 lit quads over the middle of the frame, depth
 * test off: past auto's run of program primitives the last are split on the CPU from celgl's
 * model of the material, so the centre shows the band of a red material only if the model
 * read the colour back.
 */
static void scene_direct_attrs(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
    glEnable(GL_COLOR_MATERIAL);
    glColor3f(0.0f, 1.0f, 0.0f);
    for (int k = 0; k < 2; k++) {
        glBegin(GL_TRIANGLES);
        for (int i = 0; i < 300; i++) {
            glNormal3f(0.0f, 0.0f, 1.0f);
            glVertex3f(-1.1f, -1.1f, 0.0f);
        }
        if (k == 1)
            glColor3f(1.0f, 0.0f, 0.0f);
        glEnd();
    }
    glDisable(GL_COLOR_MATERIAL);
    glDisable(GL_DEPTH_TEST);
    for (int i = 0; i < 70; i++)
        middle_quad();
}

/*
 * material_between: lighting as sphere_dir (SCENE_POSITIONAL: the light at (0, 0, 10, 1);
 * SCENE_TWO_SIDE: two-sided), each of 70 lit polygons of no area after its own glMaterialfv
 * (as xscreensaver's superquadrics draws its stripes) of the diffuse and ambient; polygons (no pixels: auto measures them vertex-bound and gives the toon program the
 * primitives after them, issue 10), then glMaterialfv(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE)
 * red and one lit quad over the middle of the frame: it must show the red material's band
 * (Mesa hands a program a glMaterial made between primitives only at its next vertex flush).
 */
static void scene_material_between(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    if (getenv("SCENE_TWO_SIDE"))
        glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, 1);
    if (getenv("SCENE_POSITIONAL"))
        v4(GL_POSITION, GL_LIGHT0, 0, 0, 10, 1); /* straight above the quad: L.n = 1 there */
    for (int i = 0; i < 70; i++) {
        mat4(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE, 0.0f, (float)(i & 1), 0.0f, 1.0f);
        glNormal3f(0.0f, 0.0f, 1.0f);
        glBegin(GL_POLYGON);
        for (int k = 0; k < 4; k++)
            glVertex3f(-1.1f, -1.1f, 0.0f);
        glEnd();
    }
    mat4(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE, 1.0f, 0.0f, 0.0f, 1.0f);
    glNormal3f(0.0f, 0.0f, 1.0f);
    glBegin(GL_POLYGON);
    glVertex3f(-0.5f, -0.5f, 0.0f);
    glVertex3f(0.5f, -0.5f, 0.0f);
    glVertex3f(0.5f, 0.5f, 0.0f);
    glVertex3f(-0.5f, 0.5f, 0.0f);
    glEnd();
}

/*
 * material_grid: GRID x GRID small quads (GRID 24, or SCENE_GRID) over [-1.2, 1.2]^2, each its
 * own glBegin/glEnd after a glMaterial of its own diffuse colour (red, green, blue or white by
 * (i + 2 j) % 4, ambient black), normal (0, 0, 1) under the standard light (1, 1, 1, 0): as
 * the benchmark's material-change scene, each quad lit with the material set just before it.
 * SCENE_GRID_POP: after each quad's glMaterial, glPushAttrib(GL_LIGHTING_BIT), another
 * material, glPopAttrib(): the quad is lit with its own material all the same.
 * SCENE_GRID_SAME: one glMaterial (red) before the grid, none between the quads.
 * SCENE_GRID_REJECT: between the second and third vertex of quad (n / 2, n / 2) and of the
 * last quad, calls GL rejects there (glDisable(GL_LIGHTING), glMatrixMode and glTranslatef of
 * the projection, glShadeModel(GL_FLAT), a nested glBegin(GL_POINTS)): they change
 * nothing, so every quad is lit as without them. glGetError() after the grid.
 * SCENE_GRID_SPEC: a white light specular and a material specular (0.5, 0.5, 0.5) before the
 * grid, and after each quad's diffuse a
 * shininess of its own, 1 where i + j is even (N.H = 0.888 under the standard light and the
 * distant viewer: a highlight from a threshold of 0.5) and 20 where it is odd (0.093: none).
 * SCENE_GRID_EMIT: from row n / 2 on, each quad's glMaterial of the diffuse is followed by
 * one of the emission, grey 0.4 (even columns) or 0.2 (odd): lit with it added.
 * SCENE_GRID_AFTER: after the grid, a yellow diffuse (the only one), depth test off and 70
 * quads over the middle of the frame (x, y in [-0.5, 0.5]) with no glMaterial: lit yellow.
 * celgl takes the glMaterials between most of the grid's quads without its model (issue 10);
 * past auto's run of program primitives the middle quads are split on the CPU from the
 * model's material.
 */
static void scene_material_grid(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    int n = getenv("SCENE_GRID") ? atoi(getenv("SCENE_GRID")) : 24;
    int pop = getenv("SCENE_GRID_POP") != NULL;
    int same = getenv("SCENE_GRID_SAME") != NULL;
    int reject = getenv("SCENE_GRID_REJECT") != NULL;
    static const float cols[4][4] = {{1, 0, 0, 1}, {0, 1, 0, 1}, {0, 0, 1, 1}, {1, 1, 1, 1}};
    mat4(GL_FRONT, GL_AMBIENT, 0.0f, 0.0f, 0.0f, 1.0f);
    if (same) glMaterialfv(GL_FRONT, GL_DIFFUSE, cols[0]);
    int spec = getenv("SCENE_GRID_SPEC") != NULL;
    if (spec) {
        v4(GL_SPECULAR, GL_LIGHT0, 1.0f, 1.0f, 1.0f, 1.0f);
        mat4(GL_FRONT, GL_SPECULAR, 0.5f, 0.5f, 0.5f, 1.0f);
    }
    float d = 2.4f / n;
    for (int j = 0; j < n; j++) {
        for (int i = 0; i < n; i++) {
            float x = -1.2f + i * d, y = -1.2f + j * d;
            int rejected_here = reject && ((i == n / 2 && j == n / 2) || (i == n - 1 && j == n - 1));
            if (!same) glMaterialfv(GL_FRONT, GL_DIFFUSE, cols[(i + 2 * j) % 4]);
            if (getenv("SCENE_GRID_EMIT") && i == 0 && j == n / 2) mat4(GL_FRONT, GL_EMISSION, 0.4f, 0.4f, 0.4f, 1.0f);
            if (spec) glMaterialf(GL_FRONT, GL_SHININESS, ((i + j) & 1) ? 20.0f : 1.0f);
            if (getenv("SCENE_GRID_EMIT") && j >= n / 2) {
                float q = (i & 1) ? 0.2f : 0.4f;
                mat4(GL_FRONT, GL_EMISSION, q, q, q, 1.0f);
            }
            if (pop) {
                /* Another material, taken back by the pop: no glMaterial says so. */
                glPushAttrib(GL_LIGHTING_BIT);
                glMaterialfv(GL_FRONT, GL_DIFFUSE, cols[(i + 2 * j + 1) % 4]);
                glPopAttrib();
            }
            glBegin(GL_QUADS);
            glNormal3f(0.0f, 0.0f, 1.0f);
            glVertex3f(x, y, 0.0f);
            glVertex3f(x + d, y, 0.0f);
            if (rejected_here) {
                glDisable(GL_LIGHTING);
                glMatrixMode(GL_PROJECTION);
                glTranslatef(5.0f, 0.0f, 0.0f);
                glShadeModel(GL_FLAT);
                glBegin(GL_POINTS); /* nested: rejected, the quad goes on */
            }
            glVertex3f(x + d, y + d, 0.0f);
            glVertex3f(x, y + d, 0.0f);
            glEnd();
        }
    }
    if (reject) glGetError();
    if (getenv("SCENE_GRID_AFTER")) {
        mat4(GL_FRONT, GL_DIFFUSE, 1.0f, 1.0f, 0.0f, 1.0f);
        glDisable(GL_DEPTH_TEST);
        for (int i = 0; i < 70; i++)
            middle_quad();
    }
}

/*
 * flat_mesh: lighting as sphere_dir under glShadeModel(GL_FLAT); a unit sphere of FLAT_LAT x
 * FLAT_LON grid cells, two GL_TRIANGLES per cell in the order of flat_vertex() below (cell
 * (i, j): (i,j) (i+1,j) (i+1,j+1), then (i,j) (i+1,j+1) (i,j+1); the third vertex provokes),
 * normal = position. Drawn in immediate mode, or from a list (SCENE_LIST). With SCENE_IDS,
 * lighting is off and triangle k has the colour (k+1) & 255, (k+1) >> 8, 0: the stock driver's
 * own map from pixels to triangles.
 */
#define FLAT_LAT 6
#define FLAT_LON 12
static int flat_cm; /* SCENE_CM: each vertex its own colour, under glColorMaterial */
static int g_flat_colors;
static void flat_vertex(int i, int j)
{
    double th = M_PI * i / FLAT_LAT, ph = 2.0 * M_PI * j / FLAT_LON;
    float x = (float)(sin(th) * cos(ph)), y = (float)(sin(th) * sin(ph)), z = (float)cos(th);
    if (flat_cm)
        glColor3f(0.5f + 0.5f * x, 0.5f + 0.5f * y, 0.5f + 0.5f * z);
    if (g_flat_colors) {
        static const float c[3][3] = {{0.9f, 0.2f, 0.2f}, {0.2f, 0.9f, 0.3f}, {0.2f, 0.3f, 0.9f}};
        glColor3fv(c[(i + j) % 3]);
    }
    glNormal3f(x, y, z);
    glVertex3f(x, y, z);
}

static void scene_flat_mesh(void)
{
    int ids = getenv("SCENE_IDS") != NULL;
    common_setup();
    standard_lighting(1, 1, 1, 0);
    flat_cm = !ids && getenv("SCENE_CM") != NULL;
    if (flat_cm) glEnable(GL_COLOR_MATERIAL);
    if (ids) glDisable(GL_LIGHTING);
    /* SCENE_FLAT_COLORS (not with SCENE_IDS): glColorMaterial (GL_AMBIENT_AND_DIFFUSE) with a
     * colour per vertex, red, green or blue by (i + j) % 3, as crackberg colours its terrain. */
    g_flat_colors = !ids && getenv("SCENE_FLAT_COLORS") != NULL;
    if (g_flat_colors) glEnable(GL_COLOR_MATERIAL);
    /* SCENE_TWO_SIDE: two-sided lighting (as crackberg); the faces seen are front faces. */
    if (getenv("SCENE_TWO_SIDE")) glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, 1);
    /* SCENE_FLAT_LIGHTS: three more directional lights, ambient 0, specular 0:
     * LIGHT1 (-1,0.3,0.5,0) diffuse (0.3,0.1,0.1), LIGHT2 (0,-1,0.4,0) diffuse (0.1,0.3,0.1),
     * LIGHT3 (-0.5,-0.5,1,0) diffuse (0.1,0.1,0.3). */
    if (!ids && getenv("SCENE_FLAT_LIGHTS")) {
        static const float pos[3][4] = {{-1, 0.3f, 0.5f, 0}, {0, -1, 0.4f, 0}, {-0.5f, -0.5f, 1, 0}};
        static const float dif[3][4] = {{0.3f, 0.1f, 0.1f, 1}, {0.1f, 0.3f, 0.1f, 1}, {0.1f, 0.1f, 0.3f, 1}};
        for (int k = 0; k < 3; k++) {
            GLenum L = GL_LIGHT1 + k;
            v4(GL_AMBIENT, L, 0, 0, 0, 1);
            v4(GL_SPECULAR, L, 0, 0, 0, 1);
            glLightfv(L, GL_DIFFUSE, dif[k]);
            glLightfv(L, GL_POSITION, pos[k]);
            glEnable(L);
        }
    }
    glShadeModel(GL_FLAT);
    GLuint l = 0;
    if (getenv("SCENE_LIST")) {
        l = glGenLists(1);
        glNewList(l, GL_COMPILE);
    }
    int k = 0;
    glBegin(GL_TRIANGLES);
    for (int i = 0; i < FLAT_LAT; i++)
        for (int j = 0; j < FLAT_LON; j++) {
            static const int tri[2][3][2] = {{{0, 0}, {1, 0}, {1, 1}}, {{0, 0}, {1, 1}, {0, 1}}};
            for (int t = 0; t < 2; t++, k++) {
                if (ids) glColor3ub((GLubyte)((k + 1) & 255), (GLubyte)((k + 1) >> 8), 0);
                for (int v = 0; v < 3; v++) flat_vertex(i + tri[t][v][0], j + tri[t][v][1]);
            }
        }
    glEnd();
    if (l) {
        glEndList();
        glCallList(l);
    }
    glShadeModel(GL_SMOOTH);
    glDisable(GL_COLOR_MATERIAL);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, 0);
    for (int k = 1; k < 4; k++) glDisable(GL_LIGHT1 + k - 1);
}

/*
 * Two directional lights, both specular 0:
 *   LIGHT0 at (1,0,0.3,0), ambient (0.1,0.1,0.1,1), diffuse (0.8,0.8,0.8,1)
 *   LIGHT1 at (-1,0,0.3,0), ambient (0.05,0.05,0.05,1), diffuse (0.3,0.4,0.5,1)
 * Materials and light model as sphere_dir.
 */
static void scene_two_lights(void)
{
    common_setup();
    standard_lighting(1, 0, 0.3f, 0);
    v4(GL_AMBIENT, GL_LIGHT1, 0.05f, 0.05f, 0.05f, 1.0f);
    v4(GL_DIFFUSE, GL_LIGHT1, 0.3f, 0.4f, 0.5f, 1.0f);
    v4(GL_SPECULAR, GL_LIGHT1, 0, 0, 0, 1.0f);
    v4(GL_POSITION, GL_LIGHT1, -1, 0, 0.3f, 0);
    glEnable(GL_LIGHT1);
    sphere(1.0, 1.0f, 0);
}

/*
 * Two-sided lighting.  Light LIGHT0 directional at (0,1,1,0) (otherwise as
 * sphere_dir).  Front material as sphere_dir; back material ambient
 * (0.1,0.2,0.3,1), diffuse (0.2,0.6,0.9,1), specular 0, emission 0.
 * Geometry (normals outward, winding CCW seen from outside):
 *   - the far hemisphere (z <= 0, phi in [pi, 2pi]) of the unit sphere: an
 *     open bowl whose inside faces the viewer, so it is back-facing and lit
 *     with the back material and normal -n = (-x, -y, -z);
 *   - the near hemisphere's left quarter (phi in [pi/2, pi], x <= 0, z >= 0):
 *     front-facing, front material, normal n.
 * So screen x < 0 shows the front material with n = (u, v, w), x > 0 the back
 * material with normal (-u, -v, w), w = sqrt(1-u^2-v^2).
 */
static void scene_two_sided(void)
{
    common_setup();
    standard_lighting(0, 1, 1, 0);
    mat4(GL_BACK, GL_AMBIENT, 0.1f, 0.2f, 0.3f, 1.0f);
    mat4(GL_BACK, GL_DIFFUSE, 0.2f, 0.6f, 0.9f, 1.0f);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
    glDisable(GL_CULL_FACE);
    sphere_part(1.0, 1.0f, 0, 0, LAT, LON / 2, LON);
    sphere_part(1.0, 1.0f, 0, 0, LAT, LON / 4, LON / 2);
}

/*
 * Variants: the sphere_dir sphere drawn with every glNormal / glVertex /
 * glColor variant.  Light LIGHT0 directional (1,1,1,0), light ambient
 * (0.1,0.05,0,1), diffuse (0.6,0.4,0.2,1), specular 0; light model ambient
 * (0.2,0.2,0.2,1); colour material GL_FRONT AMBIENT_AND_DIFFUSE, every
 * vertex colour is white (1,1,1,1) in the variant's type (exact in all of
 * them), emission 0, specular 0.  Before every band the current colour is set
 * to (0.2,0.3,0.4,1) so a colour call that is lost shows.  GL_NORMALIZE on;
 * modelview glScalef(0.001); vertex positions are round(1000 * p) (same for
 * every variant, so all patches share exact vertex positions).  Integer
 * normals are n scaled to the type's range; glVertex4 f/d use w = 2 with
 * doubled coordinates; glVertex2 variants draw only the near half (z >= 0)
 * of their band at z = 0 (identical in screen space) and the far half with
 * glVertex3f.
 * Band i (quad strip, pole bands degenerate quads) uses normal variant i%10,
 * vertex variant i%24, colour variant i%32.
 */
static void emit_normal(int kind, const double n[3])
{
    GLbyte b[3]; GLshort s[3]; GLint iv[3]; GLfloat f[3]; GLdouble d[3];
    for (int k = 0; k < 3; k++) {
        b[k] = (GLbyte)lround(n[k] * 127.0);
        s[k] = (GLshort)lround(n[k] * 32767.0);
        iv[k] = (GLint)lround(n[k] * 2147483647.0);
        f[k] = (GLfloat)n[k];
        d[k] = n[k];
    }
    switch (kind) {
    case 0: glNormal3b(b[0], b[1], b[2]); break;
    case 1: glNormal3bv(b); break;
    case 2: glNormal3s(s[0], s[1], s[2]); break;
    case 3: glNormal3sv(s); break;
    case 4: glNormal3i(iv[0], iv[1], iv[2]); break;
    case 5: glNormal3iv(iv); break;
    case 6: glNormal3f(f[0], f[1], f[2]); break;
    case 7: glNormal3fv(f); break;
    case 8: glNormal3d(d[0], d[1], d[2]); break;
    default: glNormal3dv(d); break;
    }
}

static void emit_color(int kind)
{
    const GLbyte b[4] = {127, 127, 127, 127};
    const GLshort s[4] = {32767, 32767, 32767, 32767};
    const GLint i[4] = {2147483647, 2147483647, 2147483647, 2147483647};
    const GLfloat f[4] = {1, 1, 1, 1};
    const GLdouble d[4] = {1, 1, 1, 1};
    const GLubyte ub[4] = {255, 255, 255, 255};
    const GLushort us[4] = {65535, 65535, 65535, 65535};
    const GLuint ui[4] = {4294967295u, 4294967295u, 4294967295u, 4294967295u};
    switch (kind) {
    case 0: glColor3b(b[0], b[1], b[2]); break;
    case 1: glColor3bv(b); break;
    case 2: glColor3s(s[0], s[1], s[2]); break;
    case 3: glColor3sv(s); break;
    case 4: glColor3i(i[0], i[1], i[2]); break;
    case 5: glColor3iv(i); break;
    case 6: glColor3f(f[0], f[1], f[2]); break;
    case 7: glColor3fv(f); break;
    case 8: glColor3d(d[0], d[1], d[2]); break;
    case 9: glColor3dv(d); break;
    case 10: glColor3ub(ub[0], ub[1], ub[2]); break;
    case 11: glColor3ubv(ub); break;
    case 12: glColor3us(us[0], us[1], us[2]); break;
    case 13: glColor3usv(us); break;
    case 14: glColor3ui(ui[0], ui[1], ui[2]); break;
    case 15: glColor3uiv(ui); break;
    case 16: glColor4b(b[0], b[1], b[2], b[3]); break;
    case 17: glColor4bv(b); break;
    case 18: glColor4s(s[0], s[1], s[2], s[3]); break;
    case 19: glColor4sv(s); break;
    case 20: glColor4i(i[0], i[1], i[2], i[3]); break;
    case 21: glColor4iv(i); break;
    case 22: glColor4f(f[0], f[1], f[2], f[3]); break;
    case 23: glColor4fv(f); break;
    case 24: glColor4d(d[0], d[1], d[2], d[3]); break;
    case 25: glColor4dv(d); break;
    case 26: glColor4ub(ub[0], ub[1], ub[2], ub[3]); break;
    case 27: glColor4ubv(ub); break;
    case 28: glColor4us(us[0], us[1], us[2], us[3]); break;
    case 29: glColor4usv(us); break;
    case 30: glColor4ui(ui[0], ui[1], ui[2], ui[3]); break;
    default: glColor4uiv(ui); break;
    }
}

/* kind 0..7: glVertex2 s,sv,i,iv,f,fv,d,dv; 8..15: glVertex3 ...; 16..23: glVertex4 ... */
static void emit_vertex(int kind, const long q[3])
{
    int dim = kind / 8 + 2, t = kind % 8;
    GLshort s[4] = {(GLshort)q[0], (GLshort)q[1], (GLshort)q[2], 1};
    GLint iv[4] = {(GLint)q[0], (GLint)q[1], (GLint)q[2], 1};
    double w = dim == 4 ? 2.0 : 1.0;
    GLfloat f[4] = {(GLfloat)(q[0] * w), (GLfloat)(q[1] * w), (GLfloat)(q[2] * w), (GLfloat)w};
    GLdouble d[4] = {q[0] * w, q[1] * w, q[2] * w, w};
    switch (dim * 8 + t) {
    case 16: glVertex2s(s[0], s[1]); break;
    case 17: glVertex2sv(s); break;
    case 18: glVertex2i(iv[0], iv[1]); break;
    case 19: glVertex2iv(iv); break;
    case 20: glVertex2f(f[0], f[1]); break;
    case 21: glVertex2fv(f); break;
    case 22: glVertex2d(d[0], d[1]); break;
    case 23: glVertex2dv(d); break;
    case 24: glVertex3s(s[0], s[1], s[2]); break;
    case 25: glVertex3sv(s); break;
    case 26: glVertex3i(iv[0], iv[1], iv[2]); break;
    case 27: glVertex3iv(iv); break;
    case 28: glVertex3f(f[0], f[1], f[2]); break;
    case 29: glVertex3fv(f); break;
    case 30: glVertex3d(d[0], d[1], d[2]); break;
    case 31: glVertex3dv(d); break;
    case 32: glVertex4s(s[0], s[1], s[2], s[3]); break;
    case 33: glVertex4sv(s); break;
    case 34: glVertex4i(iv[0], iv[1], iv[2], iv[3]); break;
    case 35: glVertex4iv(iv); break;
    case 36: glVertex4f(f[0], f[1], f[2], f[3]); break;
    case 37: glVertex4fv(f); break;
    case 38: glVertex4d(d[0], d[1], d[2], d[3]); break;
    default: glVertex4dv(d); break;
    }
}

static void variant_vertex(int nk, int vk, int ck, int i, int j)
{
    double p[3];
    long q[3];
    ring_point(i, j, p);
    for (int k = 0; k < 3; k++) q[k] = lround(p[k] * 1000.0);
    emit_color(ck);
    emit_normal(nk, p);
    emit_vertex(vk, q);
}

static void variant_strip(int nk, int vk, int ck, int i, int j0, int j1)
{
    glColor4f(0.2f, 0.3f, 0.4f, 1.0f);
    glBegin(GL_QUAD_STRIP);
    for (int j = j0; j <= j1; j++) {
        variant_vertex(nk, vk, ck, i + 1, j);
        variant_vertex(nk, vk, ck, i, j);
    }
    glEnd();
}

static void scene_variants(void)
{
    common_setup();
    GLfloat gamb[4] = {0.2f, 0.2f, 0.2f, 1.0f};
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, gamb);
    v4(GL_AMBIENT, GL_LIGHT0, 0.1f, 0.05f, 0.0f, 1.0f);
    v4(GL_DIFFUSE, GL_LIGHT0, 0.6f, 0.4f, 0.2f, 1.0f);
    v4(GL_SPECULAR, GL_LIGHT0, 0, 0, 0, 1.0f);
    v4(GL_POSITION, GL_LIGHT0, 1, 1, 1, 0);
    mat4(GL_FRONT_AND_BACK, GL_SPECULAR, 0, 0, 0, 1.0f);
    mat4(GL_FRONT_AND_BACK, GL_EMISSION, 0, 0, 0, 1.0f);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glEnable(GL_NORMALIZE);
    glColorMaterial(GL_FRONT, GL_AMBIENT_AND_DIFFUSE);
    glEnable(GL_COLOR_MATERIAL);
    glScalef(0.001f, 0.001f, 0.001f);
    for (int i = 0; i < LAT; i++) {
        int nk = i % 10, vk = i % 24, ck = i % 32;
        if (vk < 8) {
            variant_strip(nk, vk, ck, i, 0, LON / 2);       /* z >= 0 at z = 0 */
            variant_strip(nk, 12, ck, i, LON / 2, LON);    /* z <= 0: glVertex3f */
        } else {
            variant_strip(nk, vk, ck, i, 0, LON);
        }
    }
    glDisable(GL_COLOR_MATERIAL);
}


/* ------------------------------------------------------------------------- */
/* Display lists, vertex arrays, buffer objects, several contexts / threads.  */
/* ------------------------------------------------------------------------- */

/*
 * The ellipsoid of ellipsoid_normalize as a self-contained piece that can go
 * into a display list: push, glScalef(1, 0.5, 0.8), GL_NORMALIZE on, unit
 * sphere, pop.
 */
static void ellipsoid_piece(int normalize)
{
    glPushMatrix();
    if (normalize) glEnable(GL_NORMALIZE);
    glScalef(1.0f, 0.5f, 0.8f);
    sphere(1.0, 1.0f, 0);
    glPopMatrix();
}

/*
 * list_rotated: the ellipsoid piece compiled (GL_COMPILE) into a list at an
 * identity modelview with lighting as sphere_dir, then glRotatef(90, 0,0,1)
 * and glCallList.  The image is the ellipsoid with semi-axes (0.5, 1, 0.8)
 * (x and y swapped), lit by (1,1,1,0) in eye space.  Before compiling, the
 * modelview is a different rotation (-90 about z) and the light is set after
 * loading identity, so shading baked at compile time would show.
 */
static void scene_list_rotated(int outside)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    GLuint l = glGenLists(1);
    glPushMatrix();
    glRotatef(-90.0f, 0, 0, 1);
    glNewList(l, GL_COMPILE);
    const char *inc = getenv("SCENE_TEX_INCOMPLETE");
    if (inc && !strcmp(inc, "list_zero"))
        glBindTexture(GL_TEXTURE_2D, 0);
    ellipsoid_piece(!outside);
    glEndList();
    glPopMatrix();
    glLoadIdentity();
    glRotatef(90.0f, 0, 0, 1);
    if (outside) glEnable(GL_NORMALIZE);
    glCallList(l);
    glDisable(GL_NORMALIZE);
}

/*
 * list_rotated_cae: as list_rotated, but glRotatef(90, 0,0,1) is set first
 * and the list is built with GL_COMPILE_AND_EXECUTE: the execution during
 * compilation is the frame (the list is not called again).
 */
static void scene_list_rotated_cae(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    GLuint l = glGenLists(1);
    glRotatef(90.0f, 0, 0, 1);
    glNewList(l, GL_COMPILE_AND_EXECUTE);
    ellipsoid_piece(1);
    glEndList();
    glDisable(GL_NORMALIZE);
}

/*
 * list_material: lighting as sphere_dir; the current material is then set to
 * a third material (ambient (0,0.4,0), diffuse (0.1,0.1,0.9)) that must not
 * show.  One list holds: glMaterialfv(FRONT_AND_BACK) ambient/diffuse to the
 * standard material, the left half of the unit sphere (phi in [pi/2, 3pi/2),
 * x <= 0), then glMaterialfv to the "back" material values (ambient
 * (0.1,0.2,0.3), diffuse (0.2,0.6,0.9)) and the right half (x >= 0).
 * Called once.
 */
static void scene_list_material(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    GLuint l = glGenLists(1);
    glNewList(l, GL_COMPILE);
    mat4(GL_FRONT_AND_BACK, GL_AMBIENT, 0.3f, 0.2f, 0.1f, 1.0f);
    mat4(GL_FRONT_AND_BACK, GL_DIFFUSE, 0.9f, 0.5f, 0.2f, 1.0f);
    sphere_part(1.0, 1.0f, 0, 0, LAT, LON / 4, 3 * LON / 4);
    mat4(GL_FRONT_AND_BACK, GL_AMBIENT, 0.1f, 0.2f, 0.3f, 1.0f);
    mat4(GL_FRONT_AND_BACK, GL_DIFFUSE, 0.2f, 0.6f, 0.9f, 1.0f);
    sphere_part(1.0, 1.0f, 0, 0, LAT, 3 * LON / 4, 5 * LON / 4);
    glEndList();
    mat4(GL_FRONT_AND_BACK, GL_AMBIENT, 0.0f, 0.4f, 0.0f, 1.0f);
    mat4(GL_FRONT_AND_BACK, GL_DIFFUSE, 0.1f, 0.1f, 0.9f, 1.0f);
    glCallList(l);
}

/*
 * list_light_kind: lighting as sphere_dir. One list holds the left half of the unit sphere
 * (x <= 0) under the directional light (1,1,1,0), then glLightfv(GL_LIGHT0, GL_POSITION)
 * making the light positional at (2,0,2,1) (identity modelview when called), then the right
 * half (x >= 0). The two draws need different toon programs: celgl shades each half with its
 * own (a switch list between them).
 */
static void scene_list_light_kind(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    GLuint l = glGenLists(1);
    glNewList(l, GL_COMPILE);
    sphere_part(1.0, 1.0f, 0, 0, LAT, LON / 4, 3 * LON / 4);
    v4(GL_POSITION, GL_LIGHT0, 2.0f, 0.0f, 2.0f, 1.0f);
    sphere_part(1.0, 1.0f, 0, 0, LAT, 3 * LON / 4, 5 * LON / 4);
    glEndList();
    glCallList(l);
}

/*
 * list_nested: the colormat scene from lists.  List S = sphere(0.55).  Lists
 * base+0..3 (glGenLists(4)) each hold: the colormat state for sphere k
 * (sphere 3's list also holds the colour-material changes: disable, ambient
 * material (0.3,0.2,0.1), glColorMaterial(GL_FRONT, GL_DIFFUSE), enable),
 * glColor4fv, push, glTranslatef, glCallList(S) (nested), pop.  Colour
 * material GL_FRONT AMBIENT_AND_DIFFUSE is enabled outside the lists.  Drawn
 * with glListBase(base) and glCallLists(4, GL_UNSIGNED_BYTE, {0,1,2,3}).
 * Same expected image as colormat.
 */
static void scene_list_nested(void)
{
    static const float cols[4][4] = {
        {1.0f, 0.2f, 0.2f, 1.0f},
        {0.2f, 1.0f, 0.3f, 1.0f},
        {0.3f, 0.4f, 1.0f, 1.0f},
        {1.0f, 1.0f, 0.0f, 0.6f},
    };
    static const float ctr[4][2] = {{-0.6f, -0.6f}, {0.6f, -0.6f}, {-0.6f, 0.6f}, {0.6f, 0.6f}};
    common_setup();
    standard_lighting(1, 1, 1, 0);
    GLuint s = glGenLists(1);
    glNewList(s, GL_COMPILE);
    sphere(0.55, 1.0f, 0);
    glEndList();
    GLuint base = glGenLists(4);
    for (int k = 0; k < 4; k++) {
        glNewList(base + k, GL_COMPILE);
        if (k == 3) {
            glDisable(GL_COLOR_MATERIAL);
            mat4(GL_FRONT, GL_AMBIENT, 0.3f, 0.2f, 0.1f, 1.0f);
            glColorMaterial(GL_FRONT, GL_DIFFUSE);
            glEnable(GL_COLOR_MATERIAL);
        }
        glColor4fv(cols[k]);
        glPushMatrix();
        glTranslatef(ctr[k][0], ctr[k][1], 0.0f);
        glCallList(s);
        glPopMatrix();
        glEndList();
    }
    glColorMaterial(GL_FRONT, GL_AMBIENT_AND_DIFFUSE);
    glEnable(GL_COLOR_MATERIAL);
    static const GLubyte ids[4] = {0, 1, 2, 3};
    glListBase(base);
    glCallLists(4, GL_UNSIGNED_BYTE, ids);
    glListBase(0);
    glDisable(GL_COLOR_MATERIAL);
}

/*
 * list_base_exec: glCallLists compiled into a list names its lists with the
 * list base current when the list runs (spec 5.4).  List LIT draws the lit
 * sphere; list UNLIT disables lighting and draws it in flat grey.  List A holds
 * glCallLists(1, GL_UNSIGNED_BYTE, {0}) and is compiled while glListBase(LIT);
 * it is run under glListBase(UNLIT), or under glListBase(LIT) with
 * SCENE_BASE_LIT set.  Stock draws UNLIT's unlit sphere (or LIT's sphere).
 */
static void scene_list_base_exec(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    GLuint lit = glGenLists(2), unlit = lit + 1, a = glGenLists(1);
    glNewList(lit, GL_COMPILE);
    glEnable(GL_LIGHTING);
    sphere(1.0, 1.0f, 0);
    glEndList();
    glNewList(unlit, GL_COMPILE);
    glDisable(GL_LIGHTING);
    glColor3f(0.6f, 0.6f, 0.6f);
    sphere(1.0, 1.0f, 0);
    glEnable(GL_LIGHTING);
    glEndList();
    static const GLubyte zero[1] = {0};
    glListBase(lit);
    glNewList(a, GL_COMPILE);
    glCallLists(1, GL_UNSIGNED_BYTE, zero);
    glEndList();
    glListBase(getenv("SCENE_BASE_LIT") ? lit : unlit);
    glCallList(a);
    glListBase(0);
}

/*
 * Sphere arrays.  Grid vertex (i, j), i in [0, LAT], j in [0, LON], index
 * i * (LON + 1) + j, position r * ring_point(i, j), normal ring_point(i, j).
 * Triangles per band as the immediate sphere: caps (b0, a0, b1) and
 * (b0, a0, a1); other quads split (b0, a0, a1), (b0, a1, b1), where
 * a = ring i, b = ring i + 1, 0/1 = j, j + 1.
 */
typedef struct {
    int nv, nt;          /* grid vertices, triangles */
    float *pos, *nrm;    /* grid, 3 floats each */
    unsigned *idx;       /* 3 * nt */
    float *tpos, *tnrm;  /* un-indexed triangle list, 9 floats per triangle each */
} SphereArrays;

static void sphere_arrays(SphereArrays *sa, double r)
{
    int cols = LON + 1;
    sa->nv = (LAT + 1) * cols;
    sa->pos = malloc(sizeof(float) * 3 * sa->nv);
    sa->nrm = malloc(sizeof(float) * 3 * sa->nv);
    for (int i = 0; i <= LAT; i++)
        for (int j = 0; j <= LON; j++) {
            double p[3];
            ring_point(i, j, p);
            for (int k = 0; k < 3; k++) {
                sa->pos[(i * cols + j) * 3 + k] = (float)(p[k] * r);
                sa->nrm[(i * cols + j) * 3 + k] = (float)p[k];
            }
        }
    sa->idx = malloc(sizeof(unsigned) * 6 * LAT * LON);
    int t = 0;
    for (int i = 0; i < LAT; i++)
        for (int j = 0; j < LON; j++) {
            unsigned a0 = i * cols + j, a1 = i * cols + j + 1;
            unsigned b0 = (i + 1) * cols + j, b1 = (i + 1) * cols + j + 1;
            unsigned *q = &sa->idx[t * 3];
            if (i == 0) {
                q[0] = b0; q[1] = a0; q[2] = b1; t++;
            } else if (i == LAT - 1) {
                q[0] = b0; q[1] = a0; q[2] = a1; t++;
            } else {
                q[0] = b0; q[1] = a0; q[2] = a1;
                q[3] = b0; q[4] = a1; q[5] = b1; t += 2;
            }
        }
    sa->nt = t;
    sa->tpos = malloc(sizeof(float) * 9 * t);
    sa->tnrm = malloc(sizeof(float) * 9 * t);
    for (int k = 0; k < 3 * t; k++) {
        memcpy(&sa->tpos[k * 3], &sa->pos[sa->idx[k] * 3], sizeof(float) * 3);
        memcpy(&sa->tnrm[k * 3], &sa->nrm[sa->idx[k] * 3], sizeof(float) * 3);
    }
}

static void free_sphere_arrays(SphereArrays *sa)
{
    free(sa->pos); free(sa->nrm); free(sa->idx); free(sa->tpos); free(sa->tnrm);
}

/* The unit sphere from client arrays, glDrawArrays(GL_TRIANGLES). */
static void draw_sphere_arrays(const SphereArrays *sa)
{
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, sa->tpos);
    glNormalPointer(GL_FLOAT, 0, sa->tnrm);
    glDrawArrays(GL_TRIANGLES, 0, 3 * sa->nt);
    glDisableClientState(GL_VERTEX_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
}

/* The sphere's glDrawArrays with half-float positions (GL 3.0 / ARB_half_float_vertex: a
 * position type celgl does not read back for silhouette edges). */
static unsigned short to_half(float f)
{
    union { float f; unsigned u; } v = {f};
    unsigned sign = (v.u >> 16) & 0x8000u, e = (v.u >> 23) & 0xffu, m = v.u & 0x7fffffu;
    if (e < 113) return (unsigned short)sign; /* tiny: zero */
    if (e > 142) return (unsigned short)(sign | 0x7c00u);
    unsigned h = sign | ((e - 112) << 10) | (m >> 13);
    if (m & 0x1000u) h++; /* round half up */
    return (unsigned short)h;
}

static void draw_sphere_arrays_half(const SphereArrays *sa)
{
    int n = 9 * sa->nt;
    unsigned short *h = malloc(sizeof(unsigned short) * (size_t)n);
    for (int i = 0; i < n; i++) h[i] = to_half(sa->tpos[i]);
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, 0x140B /* GL_HALF_FLOAT */, 0, h);
    glNormalPointer(GL_FLOAT, 0, sa->tnrm);
    glDrawArrays(GL_TRIANGLES, 0, 3 * sa->nt);
    glDisableClientState(GL_VERTEX_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    free(h);
}

/* arrays_sphere: sphere_dir drawn with glDrawArrays(GL_TRIANGLES). */
static void scene_arrays_sphere(void)
{
    SphereArrays sa;
    sphere_arrays(&sa, 1.0);
    common_setup();
    standard_lighting(1, 1, 1, 0);
    draw_sphere_arrays(&sa);
    free_sphere_arrays(&sa);
}

/*
 * elements_sphere: sphere_dir from the indexed grid: the first half of the
 * triangles with glDrawElements(GL_UNSIGNED_INT), the rest with
 * glDrawRangeElements(GL_UNSIGNED_SHORT).
 */
static void scene_elements_sphere(void)
{
    SphereArrays sa;
    sphere_arrays(&sa, 1.0);
    common_setup();
    standard_lighting(1, 1, 1, 0);
    int half = sa.nt / 2;
    int rest = sa.nt - half;
    GLushort *s = malloc(sizeof(GLushort) * 3 * rest);
    for (int k = 0; k < 3 * rest; k++) s[k] = (GLushort)sa.idx[3 * half + k];
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, sa.pos);
    glNormalPointer(GL_FLOAT, 0, sa.nrm);
    glDrawElements(GL_TRIANGLES, 3 * half, GL_UNSIGNED_INT, sa.idx);
    glDrawRangeElements(GL_TRIANGLES, 0, sa.nv - 1, 3 * rest, GL_UNSIGNED_SHORT, s);
    glDisableClientState(GL_VERTEX_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    free(s);
    free_sphere_arrays(&sa);
}

/*
 * vbo_sphere: sphere_dir from buffer objects: one GL_ARRAY_BUFFER holding the
 * grid positions then normals (pointers as offsets), one
 * GL_ELEMENT_ARRAY_BUFFER of GL_UNSIGNED_INT indices, glDrawElements with a
 * zero offset.  Buffers unbound and deleted afterwards.
 */
static void scene_vbo_sphere(void)
{
    SphereArrays sa;
    sphere_arrays(&sa, 1.0);
    common_setup();
    standard_lighting(1, 1, 1, 0);
    GLuint b[2];
    glGenBuffers(2, b);
    size_t vbytes = sizeof(float) * 3 * sa.nv;
    glBindBuffer(GL_ARRAY_BUFFER, b[0]);
    glBufferData(GL_ARRAY_BUFFER, 2 * vbytes, NULL, GL_STATIC_DRAW);
    glBufferSubData(GL_ARRAY_BUFFER, 0, vbytes, sa.pos);
    glBufferSubData(GL_ARRAY_BUFFER, vbytes, vbytes, sa.nrm);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, b[1]);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof(unsigned) * 3 * sa.nt, sa.idx, GL_STATIC_DRAW);
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, (const void *)0);
    glNormalPointer(GL_FLOAT, 0, (const void *)vbytes);
    glDrawElements(GL_TRIANGLES, 3 * sa.nt, GL_UNSIGNED_INT, (const void *)0);
    glDisableClientState(GL_VERTEX_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
    glDeleteBuffers(2, b);
    free_sphere_arrays(&sa);
}

/*
 * interleaved_sphere: sphere_dir from glInterleavedArrays(GL_N3F_V3F): caps as
 * GL_TRIANGLES, each other band as one glDrawArrays(GL_QUAD_STRIP) over the
 * same vertex order as the immediate sphere (b_j, a_j, b_j+1, a_j+1, ...).
 */
static void scene_interleaved_sphere(void)
{
    int per_band = 2 * (LON + 1);
    int capn = 3 * LON;
    int total = 2 * capn + (LAT - 2) * per_band;
    float *d = malloc(sizeof(float) * 6 * total);
    int n = 0;
    double a[3], b[3], c[3];
#define PUT(p) do { for (int k_ = 0; k_ < 3; k_++) { d[n * 6 + k_] = (float)(p)[k_]; d[n * 6 + 3 + k_] = (float)(p)[k_]; } n++; } while (0)
    for (int j = 0; j < LON; j++) {
        ring_point(1, j, b); ring_point(0, j, a); ring_point(1, j + 1, c);
        PUT(b); PUT(a); PUT(c);
    }
    for (int j = 0; j < LON; j++) {
        ring_point(LAT, j, a); ring_point(LAT - 1, j, b); ring_point(LAT - 1, j + 1, c);
        PUT(a); PUT(b); PUT(c);
    }
    for (int i = 1; i < LAT - 1; i++)
        for (int j = 0; j <= LON; j++) {
            ring_point(i + 1, j, b); ring_point(i, j, a);
            PUT(b); PUT(a);
        }
#undef PUT
    common_setup();
    standard_lighting(1, 1, 1, 0);
    glInterleavedArrays(GL_N3F_V3F, 0, d);
    glDrawArrays(GL_TRIANGLES, 0, 2 * capn);
    for (int i = 1; i < LAT - 1; i++)
        glDrawArrays(GL_QUAD_STRIP, 2 * capn + (i - 1) * per_band, per_band);
    glDisableClientState(GL_VERTEX_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    free(d);
}

/*
 * colorarray_spheres: the colormat scene from arrays: a sphere of radius 0.55
 * (glDrawArrays(GL_TRIANGLES)) with a GL_FLOAT RGBA colour array, constant per
 * sphere (the colormat colours), colour material as colormat (sphere 3:
 * diffuse only, ambient material (0.3,0.2,0.1)); glTranslatef per sphere.
 * The current colour is (0,0,0,1) throughout (must not show).
 */
static void scene_colorarray_spheres(void)
{
    static const float cols[4][4] = {
        {1.0f, 0.2f, 0.2f, 1.0f},
        {0.2f, 1.0f, 0.3f, 1.0f},
        {0.3f, 0.4f, 1.0f, 1.0f},
        {1.0f, 1.0f, 0.0f, 0.6f},
    };
    static const float ctr[4][2] = {{-0.6f, -0.6f}, {0.6f, -0.6f}, {-0.6f, 0.6f}, {0.6f, 0.6f}};
    SphereArrays sa;
    sphere_arrays(&sa, 0.55);
    int nvert = 3 * sa.nt;
    float *c = malloc(sizeof(float) * 4 * nvert);
    common_setup();
    standard_lighting(1, 1, 1, 0);
    glColor4f(0, 0, 0, 1);
    glColorMaterial(GL_FRONT, GL_AMBIENT_AND_DIFFUSE);
    glEnable(GL_COLOR_MATERIAL);
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glEnableClientState(GL_COLOR_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, sa.tpos);
    glNormalPointer(GL_FLOAT, 0, sa.tnrm);
    glColorPointer(4, GL_FLOAT, 0, c);
    for (int k = 0; k < 4; k++) {
        if (k == 3) {
            glDisable(GL_COLOR_MATERIAL);
            mat4(GL_FRONT, GL_AMBIENT, 0.3f, 0.2f, 0.1f, 1.0f);
            glColorMaterial(GL_FRONT, GL_DIFFUSE);
            glEnable(GL_COLOR_MATERIAL);
        }
        for (int v = 0; v < nvert; v++) memcpy(&c[v * 4], cols[k], sizeof(float) * 4);
        glPushMatrix();
        glTranslatef(ctr[k][0], ctr[k][1], 0.0f);
        glDrawArrays(GL_TRIANGLES, 0, nvert);
        glPopMatrix();
    }
    glDisableClientState(GL_VERTEX_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    glDisableClientState(GL_COLOR_ARRAY);
    glDisable(GL_COLOR_MATERIAL);
    free(c);
    free_sphere_arrays(&sa);
}

/* Light of the second image of two_contexts / two_threads. */
#define LIGHT_B -1.0f, 0.5f, 1.0f, 0.0f

/*
 * two_contexts: a second OSMesa context B with its own buffer (OUT.b); the
 * main context A writes OUT.  Both: common setup and standard lighting, A
 * with light (1,1,1,0), B with (-1,0.5,1,0).  Sequence:
 *   A: compile the unit sphere into a list (GL_COMPILE), call it;
 *   B: the sphere with glDrawArrays;
 *   A: clear, call the list again;
 *   B: clear, the immediate-mode sphere.
 * Expected: OUT = sphere_dir, OUT.b = the sphere lit by (-1,0.5,1,0).
 */
static OSMesaContext g_ctx_a;
static unsigned char *g_buf_a;
static unsigned char *g_buf_b;

/*
 * lights: the unit sphere under lights of tests/lights.rs, all specular 0, light model
 * ambient (0.1,0.1,0.1,1), material ambient (0.5,0.5,0.5,1), diffuse (1,1,1,1), specular 0,
 * emission 0. SCENE_LIGHTS picks the lights:
 *   rgb   (default) LIGHT0 directional from +x+z (1,0,1,0), ambient (0.1,0,0,1), diffuse
 *         (0.7,0,0,1); LIGHT1 directional from +y+z (0,1,1,0), ambient (0,0,0.1,1), diffuse
 *         (0,0,0.7,1);
 *   spot  LIGHT0 at (0,0,3,1), spot direction (0,0,-1), cutoff 15, exponent 0, ambient
 *         (0.6,0.6,0.6,1), diffuse (0.8,0.8,0.8,1);
 *   dirspot LIGHT0 directional from +z (0,0,1,0) with a cone: spot direction (0,-sqrt 3,-1),
 *         cutoff 70, exponent 1 (GL's spot factor of a directional light: cos 60 = 0.5),
 *         ambient (0.4,0.4,0.4,1), diffuse (0.8,0.8,0.8,1);
 *   dir   LIGHT0 directional from (1,0.5,0.5,0), ambient (0.1,0.1,0.1,1), diffuse
 *         (0.5,0.4,0.3,1) (one light: the seed's two colours, tests/tones.rs);
 *   dirleft as dir, from (-1,0.5,0.5,0) (its highlight on the two-sided bowl's inside lies
 *         where the bowl shows, x > 0);
 *   atten LIGHT0 at (1,1,1.5,1), attenuation (0.5, 0.4, 0.3), ambient (0.6,0.3,0.3,1),
 *         diffuse (0.9,0.9,0.6,1); LIGHT1 directional from -x (-1,0,0,0), ambient 0, diffuse
 *         (0,0.5,0,1).
 * SCENE_DRAW: immediate (default), list (compiled, then called) or arrays (glDrawArrays).
 * SCENE_CLIP=1: user clip plane 0 keeps x >= 0.1 (equation (1, 0, 0, -0.1) given under the
 * identity modelview), enabled for the draw (tests/clip_planes.rs).
 * SCENE_TONE=black: every ambient 0 (light model and lights), so the seed's shadow is black;
 * SCENE_TONE=white: light 0's diffuse (3,3,3,1) and the material's ambient (0.5,0.25,0.25,1),
 * so the lit colour saturates to white (tests/tones.rs's tone maps).
 * SCENE_CM=1: the same diffuse set through glColorMaterial: GL_DIFFUSE tracks the current
 * colour (1,1,1,1).
 * SCENE_FLAT=1: glShadeModel(GL_FLAT) for the draw.
 * SCENE_SPEC=1: light and material specular colours (see the code; tests/tones.rs).
 * SCENE_SPEC_SWITCH=1 (with SCENE_SPEC, immediate or list): the specular colour and shininess
 * change inside one GL_QUADS primitive at the equator (see the code).
 * SCENE_TEX=1 (immediate or list): textured as `textured` (the 8x8 checker, GL_MODULATE,
 * s = (x+1)/2, t = (y+1)/2).
 * SCENE_TWO_SIDED=1 (immediate or list): two-sided lighting, back material ambient
 * (0.3,0.3,0.3,1), diffuse (0.5,1,0.5,1), and two_sided's geometry: the far hemisphere (a bowl
 * whose inside, back-facing, faces the viewer) and the near hemisphere's left quarter.
 */
static void scene_lights(void)
{
    const char *which = getenv("SCENE_LIGHTS");
    const char *draw = getenv("SCENE_DRAW");
    which = which ? which : "rgb";
    draw = draw ? draw : "immediate";
    SphereArrays sa;
    if (!strcmp(draw, "arrays")) sphere_arrays(&sa, 1.0);
    common_setup();
    GLfloat gamb[4] = {0.1f, 0.1f, 0.1f, 1.0f};
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, gamb);
    for (int k = 0; k < 2; k++) v4(GL_SPECULAR, GL_LIGHT0 + k, 0, 0, 0, 1.0f);
    if (!strcmp(which, "spot")) {
        v4(GL_POSITION, GL_LIGHT0, 0, 0, 3, 1);
        GLfloat dir[3] = {0, 0, -1};
        glLightfv(GL_LIGHT0, GL_SPOT_DIRECTION, dir);
        glLightf(GL_LIGHT0, GL_SPOT_CUTOFF, 15.0f);
        glLightf(GL_LIGHT0, GL_SPOT_EXPONENT, 0.0f);
        v4(GL_AMBIENT, GL_LIGHT0, 0.6f, 0.6f, 0.6f, 1.0f);
        v4(GL_DIFFUSE, GL_LIGHT0, 0.8f, 0.8f, 0.8f, 1.0f);
        glEnable(GL_LIGHT0);
    } else if (!strcmp(which, "dirspot")) {
        v4(GL_POSITION, GL_LIGHT0, 0, 0, 1, 0);
        GLfloat dir[3] = {0, -1.7320508f, -1};
        glLightfv(GL_LIGHT0, GL_SPOT_DIRECTION, dir);
        glLightf(GL_LIGHT0, GL_SPOT_CUTOFF, 70.0f);
        glLightf(GL_LIGHT0, GL_SPOT_EXPONENT, 1.0f);
        v4(GL_AMBIENT, GL_LIGHT0, 0.4f, 0.4f, 0.4f, 1.0f);
        v4(GL_DIFFUSE, GL_LIGHT0, 0.8f, 0.8f, 0.8f, 1.0f);
        glEnable(GL_LIGHT0);
    } else if (!strcmp(which, "dir") || !strcmp(which, "dirleft")) {
        v4(GL_POSITION, GL_LIGHT0, strcmp(which, "dir") ? -1 : 1, 0.5f, 0.5f, 0);
        v4(GL_AMBIENT, GL_LIGHT0, 0.1f, 0.1f, 0.1f, 1.0f);
        v4(GL_DIFFUSE, GL_LIGHT0, 0.5f, 0.4f, 0.3f, 1.0f);
        glEnable(GL_LIGHT0);
    } else if (!strcmp(which, "atten")) {
        v4(GL_POSITION, GL_LIGHT0, 1, 1, 1.5f, 1);
        glLightf(GL_LIGHT0, GL_CONSTANT_ATTENUATION, 0.5f);
        glLightf(GL_LIGHT0, GL_LINEAR_ATTENUATION, 0.4f);
        glLightf(GL_LIGHT0, GL_QUADRATIC_ATTENUATION, 0.3f);
        v4(GL_AMBIENT, GL_LIGHT0, 0.6f, 0.3f, 0.3f, 1.0f);
        v4(GL_DIFFUSE, GL_LIGHT0, 0.9f, 0.9f, 0.6f, 1.0f);
        v4(GL_POSITION, GL_LIGHT1, -1, 0, 0, 0);
        v4(GL_AMBIENT, GL_LIGHT1, 0, 0, 0, 1.0f);
        v4(GL_DIFFUSE, GL_LIGHT1, 0, 0.5f, 0, 1.0f);
        glEnable(GL_LIGHT0);
        glEnable(GL_LIGHT1);
    } else {
        v4(GL_POSITION, GL_LIGHT0, 1, 0, 1, 0);
        v4(GL_AMBIENT, GL_LIGHT0, 0.1f, 0, 0, 1.0f);
        v4(GL_DIFFUSE, GL_LIGHT0, 0.7f, 0, 0, 1.0f);
        v4(GL_POSITION, GL_LIGHT1, 0, 1, 1, 0);
        v4(GL_AMBIENT, GL_LIGHT1, 0, 0, 0.1f, 1.0f);
        v4(GL_DIFFUSE, GL_LIGHT1, 0, 0, 0.7f, 1.0f);
        glEnable(GL_LIGHT0);
        glEnable(GL_LIGHT1);
    }
    mat4(GL_FRONT_AND_BACK, GL_AMBIENT, 0.5f, 0.5f, 0.5f, 1.0f);
    mat4(GL_FRONT_AND_BACK, GL_DIFFUSE, 1, 1, 1, 1.0f);
    mat4(GL_FRONT_AND_BACK, GL_SPECULAR, 0, 0, 0, 1.0f);
    mat4(GL_FRONT_AND_BACK, GL_EMISSION, 0, 0, 0, 1.0f);
    if (getenv("SCENE_CLIP")) {
        GLdouble eq[4] = {1, 0, 0, -0.1};
        glClipPlane(GL_CLIP_PLANE0, eq);
        glEnable(GL_CLIP_PLANE0);
    }
    const char *tone = getenv("SCENE_TONE");
    if (tone && !strcmp(tone, "black")) {
        GLfloat zero[4] = {0, 0, 0, 1.0f};
        glLightModelfv(GL_LIGHT_MODEL_AMBIENT, zero);
        for (int k = 0; k < 2; k++) v4(GL_AMBIENT, GL_LIGHT0 + k, 0, 0, 0, 1.0f);
    } else if (tone && !strcmp(tone, "white")) {
        v4(GL_DIFFUSE, GL_LIGHT0, 3, 3, 3, 1.0f);
        mat4(GL_FRONT_AND_BACK, GL_AMBIENT, 0.5f, 0.25f, 0.25f, 1.0f);
    }
    if (getenv("SCENE_SPEC")) {
        /* Specular: light 0 (0.5,0.5,0.5), light 1 (0.3,0.3,0.3), material (0.8,0.6,0.4),
         * shininess SCENE_SHININESS (default 20); SCENE_LOCAL_VIEWER=1: a local viewer. */
        const char *sh = getenv("SCENE_SHININESS");
        v4(GL_SPECULAR, GL_LIGHT0, 0.5f, 0.5f, 0.5f, 1.0f);
        v4(GL_SPECULAR, GL_LIGHT1, 0.3f, 0.3f, 0.3f, 1.0f);
        mat4(GL_FRONT_AND_BACK, GL_SPECULAR, 0.8f, 0.6f, 0.4f, 1.0f);
        glMaterialf(GL_FRONT_AND_BACK, GL_SHININESS, sh ? (float)atof(sh) : 20.0f);
        if (getenv("SCENE_LOCAL_VIEWER")) glLightModeli(GL_LIGHT_MODEL_LOCAL_VIEWER, GL_TRUE);
    }
    if (getenv("SCENE_CM")) {
        /* glColorMaterial copies the current colour at once, and again at every glColor. */
        glColorMaterial(GL_FRONT_AND_BACK, GL_DIFFUSE);
        glEnable(GL_COLOR_MATERIAL);
        glColor4f(1, 1, 1, 1.0f);
    }
    if (getenv("SCENE_FLAT")) glShadeModel(GL_FLAT);
    int two = getenv("SCENE_TWO_SIDED") != NULL;
    if (two) {
        mat4(GL_BACK, GL_AMBIENT, 0.3f, 0.3f, 0.3f, 1.0f);
        mat4(GL_BACK, GL_DIFFUSE, 0.5f, 1.0f, 0.5f, 1.0f);
        glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
    }
    glEnable(GL_LIGHTING);
    if (!strcmp(draw, "arrays")) {
        draw_sphere_arrays(&sa);
        free_sphere_arrays(&sa);
    } else {
        int tex = getenv("SCENE_TEX") != NULL;
        if (tex) {
            make_checker();
            glEnable(GL_TEXTURE_2D);
        }
        GLuint l = 0;
        if (!strcmp(draw, "list")) {
            l = glGenLists(1);
            glNewList(l, GL_COMPILE);
        }
        if (two) {
            sphere_part(1.0, 1.0f, tex, 0, LAT, LON / 2, LON);
            sphere_part(1.0, 1.0f, tex, 0, LAT, LON / 4, LON / 2);
        } else if (getenv("SCENE_SPEC_SWITCH")) {
            /* The sphere's quads (rows 1..LAT-2) as one GL_QUADS primitive whose specular
             * colour and shininess change inside it, before the first quad below the
             * equator (row LAT/2): the lower hemisphere (0.2,0.6,0.9), shininess 5
             * (SCENE_SPEC_SWITCH=shininess: the shininess alone). */
            double a[3], b[3], c[3], d[3];
            sphere_part(1.0, 1.0f, tex, 0, 1, 0, LON);
            glBegin(GL_QUADS);
            for (int i = 1; i < LAT - 1; i++) {
                if (i == LAT / 2) {
                    if (strcmp(getenv("SCENE_SPEC_SWITCH"), "shininess"))
                        mat4(GL_FRONT_AND_BACK, GL_SPECULAR, 0.2f, 0.6f, 0.9f, 1.0f);
                    glMaterialf(GL_FRONT_AND_BACK, GL_SHININESS, 5.0f);
                }
                for (int j = 0; j < LON; j++) {
                    ring_point(i + 1, j, b); ring_point(i, j, a);
                    ring_point(i, j + 1, c); ring_point(i + 1, j + 1, d);
                    sphere_vertex(b, 1.0, 1.0f, tex);
                    sphere_vertex(a, 1.0, 1.0f, tex);
                    sphere_vertex(c, 1.0, 1.0f, tex);
                    sphere_vertex(d, 1.0, 1.0f, tex);
                }
            }
            glEnd();
            sphere_part(1.0, 1.0f, tex, LAT - 1, LAT, 0, LON);
        } else {
            sphere(1.0, 1.0f, tex);
        }
        if (l) {
            glEndList();
            glCallList(l);
        }
        glDisable(GL_TEXTURE_2D);
    }
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_FALSE);
    glLightModeli(GL_LIGHT_MODEL_LOCAL_VIEWER, GL_FALSE);
    glDisable(GL_COLOR_MATERIAL);
    glShadeModel(GL_SMOOTH);
}

static void clear_frame(void)
{
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
}

/*
 * list_shared: the list_rotated_outside frame, but the list is compiled in the main context
 * and called from a second context created sharing its display lists, which draws into the
 * same buffer (its lights and modelview set up anew). Expected: as list_rotated_outside.
 */
static int scene_list_shared(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    GLuint l = glGenLists(1);
    glPushMatrix();
    glRotatef(-90.0f, 0, 0, 1);
    glNewList(l, GL_COMPILE);
    ellipsoid_piece(0);
    glEndList();
    glPopMatrix();
    OSMesaContext b = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, g_ctx_a);
    if (!b || !OSMesaMakeCurrent(b, g_buf_a, GL_UNSIGNED_BYTE, W, H)) return 0;
    common_setup();
    standard_lighting(1, 1, 1, 0);
    glRotatef(90.0f, 0, 0, 1);
    glEnable(GL_NORMALIZE);
    glCallList(l);
    glDisable(GL_NORMALIZE);
    glFinish();
    return 1;
}

static int scene_two_contexts(void)
{
    OSMesaContext b = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    g_buf_b = calloc((size_t)W * H * 4, 1);
    if (!b || !g_buf_b) return 0;
    SphereArrays sa;
    sphere_arrays(&sa, 1.0);

    common_setup();
    standard_lighting(1, 1, 1, 0);
    GLuint l = glGenLists(1);
    glNewList(l, GL_COMPILE);
    sphere(1.0, 1.0f, 0);
    glEndList();
    glCallList(l);
    glFinish();

    if (!OSMesaMakeCurrent(b, g_buf_b, GL_UNSIGNED_BYTE, W, H)) return 0;
    common_setup();
    standard_lighting(LIGHT_B);
    draw_sphere_arrays(&sa);
    glFinish();

    if (!OSMesaMakeCurrent(g_ctx_a, g_buf_a, GL_UNSIGNED_BYTE, W, H)) return 0;
    clear_frame();
    glCallList(l);
    glFinish();

    if (!OSMesaMakeCurrent(b, g_buf_b, GL_UNSIGNED_BYTE, W, H)) return 0;
    clear_frame();
    sphere(1.0, 1.0f, 0);
    glFinish();
    if (glGetError() != GL_NO_ERROR) return 0;

    if (!OSMesaMakeCurrent(g_ctx_a, g_buf_a, GL_UNSIGNED_BYTE, W, H)) return 0;
    OSMesaDestroyContext(b);
    free_sphere_arrays(&sa);
    return 1;
}


/*
 * long_prims: primitives far longer than celgl's streaming chunk (4096 vertices), each in
 * one glBegin/glEnd; SCENE_LONG_SHORT=1 draws exactly the same triangles (segments) in the
 * same order as many short primitives of GL_TRIANGLES (GL_LINES) instead.
 *   left:  a GL_TRIANGLE_STRIP of LONG_ROWS rows of LONG_COLS columns, one row after another
 *          (the turn between rows makes a few long thin triangles), one-sided;
 *   right: a GL_QUAD_STRIP of one tall row of LONG_QCOLS thin quads, mirrored so that every
 *          quad faces away (nothing it draws overlaps, so the order of its pieces does not
 *          matter), with two-sided lighting (back material blue);
 *   top:   a GL_LINE_STRIP zigzag.
 * Normals: a bump, n ~ (x, y, 1 - 0.4 (x^2 + y^2)), normalised.
 */
#define LONG_COLS 60
#define LONG_ROWS 70
#define LONG_QCOLS 4500
static void long_vertex(double x, double y)
{
    float px = (float)x, py = (float)y;
    float nz = 1.0f - 0.4f * (px * px + py * py);
    float l = sqrtf(px * px + py * py + nz * nz);
    glNormal3f(px / l, py / l, nz / l);
    glVertex3f(px, py, 0);
}

/* Vertex k of the strip grid: columns left to right (x0 + c * dx, dx < 0 mirrors it). */
static void long_grid(int k, double x0, double dx, double y0, double dy)
{
    int c = (k / 2) % (LONG_COLS + 1), r = (k / 2) / (LONG_COLS + 1);
    long_vertex(x0 + c * dx, y0 + (r + ((k & 1) ? 0 : 1)) * dy);
}

static void scene_long_prims(void)
{
    const char *e = getenv("SCENE_LONG_SHORT");
    int shortp = e && *e == '1';
    int n = 2 * (LONG_COLS + 1) * LONG_ROWS; /* 8540 vertices */
    double dy = 2.2 / LONG_ROWS;
    common_setup();
    standard_lighting(1, 1, 1, 0);
    mat4(GL_BACK, GL_AMBIENT, 0.1f, 0.2f, 0.3f, 1.0f);
    mat4(GL_BACK, GL_DIFFUSE, 0.2f, 0.6f, 0.9f, 1.0f);
    glDisable(GL_CULL_FACE);
    /* left: triangle strip; triangle i = (i, i+1, i+2), odd ones (i+1, i, i+2) */
    double lx = -1.1, ldx = 1.05 / LONG_COLS;
    if (!shortp) {
        glBegin(GL_TRIANGLE_STRIP);
        for (int k = 0; k < n; k++) long_grid(k, lx, ldx, -1.1, dy);
        glEnd();
    } else {
        for (int i = 0; i + 2 < n; i++) {
            if (i % 300 == 0) glBegin(GL_TRIANGLES);
            int a = (i & 1) ? i + 1 : i, b = (i & 1) ? i : i + 1;
            long_grid(a, lx, ldx, -1.1, dy);
            long_grid(b, lx, ldx, -1.1, dy);
            long_grid(i + 2, lx, ldx, -1.1, dy);
            if (i % 300 == 299 || i + 3 == n) glEnd();
        }
    }
    /* right: quad strip, mirrored, two-sided; quad q = (2q, 2q+1, 2q+3), (2q, 2q+3, 2q+2) */
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
    int nq = 2 * (LONG_QCOLS + 1); /* 9002 vertices */
#define QV(k) long_vertex(1.1 - 1.05 * ((k) / 2) / LONG_QCOLS, ((k) & 1) ? -1.1 : 1.1)
    if (!shortp) {
        glBegin(GL_QUAD_STRIP);
        for (int k = 0; k < nq; k++) QV(k);
        glEnd();
    } else {
        for (int q = 0; 2 * q + 3 < nq; q++) {
            if (q % 100 == 0) glBegin(GL_TRIANGLES);
            int b = 2 * q;
            int idx[6] = {b, b + 1, b + 3, b, b + 3, b + 2};
            for (int t = 0; t < 6; t++) QV(idx[t]);
            if (q % 100 == 99 || 2 * q + 5 >= nq) glEnd();
        }
    }
#undef QV
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_FALSE);
    /* top: line strip zigzag, 6000 vertices, drawn over the grids */
    int m = 6000;
    if (!shortp) {
        glBegin(GL_LINE_STRIP);
        for (int k = 0; k < m; k++) long_vertex(-1.1 + 2.2 * k / m, 0.6 + ((k & 1) ? 0.3 : 0.0));
        glEnd();
    } else {
        for (int k = 1; k < m; k++) {
            if (k % 500 == 1) glBegin(GL_LINES);
            long_vertex(-1.1 + 2.2 * (k - 1) / m, 0.6 + (((k - 1) & 1) ? 0.3 : 0.0));
            long_vertex(-1.1 + 2.2 * k / m, 0.6 + ((k & 1) ? 0.3 : 0.0));
            if (k % 500 == 0 || k + 1 == m) glEnd();
        }
    }
}

/*
 * two_threads: two pthreads, each with its own OSMesa context and buffer,
 * current at the same time.  Thread 0 uses light (1,1,1,0) and writes OUT,
 * thread 1 light (-1,0.5,1,0) and writes OUT.b.  Each runs 6 frames, kept in
 * step with a barrier: clear, then the unit sphere drawn with method
 * frame % 3 (0 immediate, 1 display list compiled in frame 0, 2 glDrawArrays),
 * glFinish.  The last frame (5, arrays) is the image.
 */
typedef struct {
    int id;
    unsigned char *buf;
    int ok;
} ThreadJob;

static pthread_barrier_t g_barrier;

static void *thread_main(void *arg)
{
    ThreadJob *job = arg;
    job->ok = 0;
    OSMesaContext c = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    int made = c && OSMesaMakeCurrent(c, job->buf, GL_UNSIGNED_BYTE, W, H);
    SphereArrays sa;
    sphere_arrays(&sa, 1.0);
    GLuint l = 0;
    if (made) {
        common_setup();
        if (job->id == 0) standard_lighting(1, 1, 1, 0);
        else standard_lighting(LIGHT_B);
        l = glGenLists(1);
        glNewList(l, GL_COMPILE);
        sphere(1.0, 1.0f, 0);
        glEndList();
    }
    for (int f = 0; f < 6; f++) {
        pthread_barrier_wait(&g_barrier);
        if (!made) continue;
        clear_frame();
        switch (f % 3) {
        case 0: sphere(1.0, 1.0f, 0); break;
        case 1: glCallList(l); break;
        default: draw_sphere_arrays(&sa); break;
        }
        glFinish();
    }
    if (made && glGetError() == GL_NO_ERROR) job->ok = 1;
    free_sphere_arrays(&sa);
    if (c) {
        OSMesaMakeCurrent(NULL, NULL, GL_UNSIGNED_BYTE, 0, 0);
        OSMesaDestroyContext(c);
    }
    return NULL;
}

/*
 * thread_exit_current: a thread makes the main context current, sets up sphere_dir's state
 * (projection, lights, material) and exits with the context still current; the main thread
 * then makes the context current again and draws the sphere. The state belongs to the
 * context, not the thread: expected exactly sphere_dir's image (stock and under celgl).
 */
static void *thread_exit_main(void *arg)
{
    int *ok = arg;
    *ok = OSMesaMakeCurrent(g_ctx_a, g_buf_a, GL_UNSIGNED_BYTE, W, H);
    if (*ok) {
        common_setup();
        standard_lighting(1, 1, 1, 0);
    }
    return NULL; /* exits with the context current */
}

static int scene_thread_exit_current(void)
{
    pthread_t th;
    int ok = 0;
    OSMesaMakeCurrent(NULL, NULL, 0, 0, 0);
    if (pthread_create(&th, NULL, thread_exit_main, &ok)) return 0;
    pthread_join(th, NULL);
    if (!ok || !OSMesaMakeCurrent(g_ctx_a, g_buf_a, GL_UNSIGNED_BYTE, W, H)) return 0;
    sphere(1.0, 1.0f, 0);
    return 1;
}

static int scene_two_threads(void)
{
    ThreadJob jobs[2];
    pthread_t th[2];
    g_buf_b = calloc((size_t)W * H * 4, 1);
    unsigned char *b0 = calloc((size_t)W * H * 4, 1);
    if (!g_buf_b || !b0) return 0;
    pthread_barrier_init(&g_barrier, NULL, 2);
    jobs[0] = (ThreadJob){0, b0, 0};
    jobs[1] = (ThreadJob){1, g_buf_b, 0};
    for (int k = 0; k < 2; k++)
        if (pthread_create(&th[k], NULL, thread_main, &jobs[k])) return 0;
    for (int k = 0; k < 2; k++) pthread_join(th[k], NULL);
    pthread_barrier_destroy(&g_barrier);
    memcpy(g_buf_a, b0, (size_t)W * H * 4);
    free(b0);
    if (!jobs[0].ok || !jobs[1].ok) {
        fprintf(stderr, "two_threads: thread failed (%d %d)\n", jobs[0].ok, jobs[1].ok);
        return 0;
    }
    return 1;
}

/*
 * glMaterial between glBegin and glEnd (issue 9, item 2). Two GL_QUAD_STRIPs of 16 quads along
 * x in [-1, 1]: the upper one (y in [0.15, 0.85]) with normal (0,0,1), lit under
 * standard_lighting(1,1,1,0) (L.n = 0.577); the lower one (y in [-0.85, -0.15]) with normal
 * (-0.6,-0.6,0.529), in shadow (L.n < 0). Each strip begins with GL_AMBIENT_AND_DIFFUSE red
 * (0.9,0.1,0.1,1) (the upper one set before the list, the lower one inside its primitive) and
 * switches, inside the primitive, before the vertex pair at x = 0, to blue
 * (0.1,0.2,0.9,0.5), so the quad over x in [-0.125, 0] blends the two. Blending
 * (SRC_ALPHA, ONE_MINUS_SRC_ALPHA) over black shows the blue part's per-vertex alpha.
 * SCENE_LIST: compiled into a list and called; SCENE_LINE: glPolygonMode(GL_LINE) on both
 * faces, without blending (shared edges are drawn twice); SCENE_TWO_SIDE: two-sided lighting
 * (the strips face the viewer: the same image, by other paths), as xscreensaver's moebius;
 * SCENE_TEX: a white 1x1 texture, GL_MODULATE (the same image, by the textured paths).
 */
static void material_strip(float y0, float y1, float nx, float ny, float nz, int red_inside)
{
    glBegin(GL_QUAD_STRIP);
    if (red_inside) mat4(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE, 0.9f, 0.1f, 0.1f, 1.0f);
    glNormal3f(nx, ny, nz);
    for (int i = 0; i <= 16; i++) {
        float x = -1.0f + 0.125f * (float)i;
        if (i == 8) mat4(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE, 0.1f, 0.2f, 0.9f, 0.5f);
        glVertex3f(x, y1, 0.0f); /* top first: counter-clockwise, front-facing */
        glVertex3f(x, y0, 0.0f);
    }
    glEnd();
}

static void scene_material_strip(void)
{
    int line = getenv("SCENE_LINE") != NULL;
    common_setup();
    standard_lighting(1, 1, 1, 0);
    if (getenv("SCENE_TWO_SIDE")) glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, 1);
    if (getenv("SCENE_TEX")) {
        static const unsigned char white[4] = {255, 255, 255, 255};
        glBindTexture(GL_TEXTURE_2D, 5);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, 1, 1, 0, GL_RGBA, GL_UNSIGNED_BYTE, white);
        glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
        glEnable(GL_TEXTURE_2D);
        glTexCoord2f(0.5f, 0.5f);
    }
    glDisable(GL_DEPTH_TEST);
    if (line) {
        glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
    } else {
        glEnable(GL_BLEND);
        glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    }
    /* The upper strip begins with the red set before the list (and its primitive), the lower
     * one sets it inside its primitive. */
    mat4(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE, 0.9f, 0.1f, 0.1f, 1.0f);
    GLuint l = 0;
    if (getenv("SCENE_LIST")) {
        l = glGenLists(1);
        glNewList(l, GL_COMPILE);
    }
    material_strip(0.15f, 0.85f, 0.0f, 0.0f, 1.0f, 0);
    material_strip(-0.85f, -0.15f, -0.6f, -0.6f, 0.529f, 1);
    if (l) {
        glEndList();
        glCallList(l);
    }
    glDisable(GL_BLEND);
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, 0);
    glDisable(GL_TEXTURE_2D);
}

/*
 * piglit's dlist-color-material: under glColorMaterial(GL_FRONT_AND_BACK, P) (P = GL_DIFFUSE,
 * or GL_AMBIENT with SCENE_CM=ambient) and glColor green (0,1,0,1), a display list sets
 * glMaterial(P) red; GL keeps the tracked property following the current colour (spec
 * 2.14.3), so a quad with normal (0,0,1) over the whole view, drawn after the list (immediate
 * mode, or SCENE_LIST: inside a second list), is lit with P green. standard_lighting(1,1,1,0).
 */
static void scene_dlist_color_material(void)
{
    const char *cm = getenv("SCENE_CM");
    GLenum p = cm && !strcmp(cm, "ambient") ? GL_AMBIENT : GL_DIFFUSE;
    common_setup();
    standard_lighting(1, 1, 1, 0);
    /* Whether enabling tracks the current colour at once (the spec) or from the next glColor
     * that changes it (Mesa 22.3), only P follows the colour, and it ends green. */
    glColorMaterial(GL_FRONT_AND_BACK, p);
    glColor4f(0, 0, 0, 1);
    glEnable(GL_COLOR_MATERIAL);
    glColor4f(0, 1, 0, 1);
    GLuint l = glGenLists(2);
    glNewList(l, GL_COMPILE);
    mat4(GL_FRONT_AND_BACK, p, 1, 0, 0, 1);
    glEndList();
    glCallList(l);
    int list = getenv("SCENE_LIST") != NULL;
    if (list) glNewList(l + 1, GL_COMPILE);
    glBegin(GL_QUADS);
    glNormal3f(0, 0, 1);
    glVertex2f(-1.2f, -1.2f);
    glVertex2f(1.2f, -1.2f);
    glVertex2f(1.2f, 1.2f);
    glVertex2f(-1.2f, 1.2f);
    glEnd();
    if (list) {
        glEndList();
        glCallList(l + 1);
    }
    glDisable(GL_COLOR_MATERIAL);
}

/* The state an ink pass changes and must put back, as the program reads it (printed by
 * ink_sphere, crease_cube and open_bowl at their end). */
static void print_ink_state(void)
{
    GLfloat lw = 0, mv[16], col[4] = {0, 0, 0, 0};
    GLint pm[2] = {0, 0}, cull = 0, prog = -1, depth_func = 0;
    glGetFloatv(GL_CURRENT_COLOR, col);
    glGetIntegerv(GL_DEPTH_FUNC, &depth_func);
    printf("fixed lighting=%d texture_2d=%d fog=%d color_material=%d depth_func=0x%x color=%g,%g,%g,%g\n",
           (int)glIsEnabled(GL_LIGHTING), (int)glIsEnabled(GL_TEXTURE_2D), (int)glIsEnabled(GL_FOG),
           (int)glIsEnabled(GL_COLOR_MATERIAL), (unsigned)depth_func, col[0], col[1], col[2], col[3]);
    glGetFloatv(GL_LINE_WIDTH, &lw);
    glGetIntegerv(GL_POLYGON_MODE, pm);
    glGetIntegerv(GL_CULL_FACE_MODE, &cull);
    glGetIntegerv(GL_CURRENT_PROGRAM, &prog);
    glGetFloatv(GL_MODELVIEW_MATRIX, mv);
    printf("state line_width=%g polygon_mode=0x%x,0x%x cull=%d cull_mode=0x%x program=%d stipple=%d "
           "mv=%g,%g,%g,%g\n",
           lw, (unsigned)pm[0], (unsigned)pm[1], (int)glIsEnabled(GL_CULL_FACE), (unsigned)cull, prog,
           (int)glIsEnabled(GL_LINE_STIPPLE), mv[0], mv[1], mv[4], mv[5]);
}

/*
 * two_sided_then_one: a two-sided lit quad on the left (an open surface: outlined along its
 * border), then two-sided lighting switched off and a one-sided lit triangle on the right,
 * with nothing between them that draws a pending batch (SCENE_SEP=1: a glPushMatrix and
 * glPopMatrix between them, which does).
 */
static void scene_two_sided_then_one(void)
{
    common_setup();
    standard_lighting(0, 0, 1, 0);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, 1);
    glBegin(GL_QUADS);
    glNormal3f(0, 0, 1);
    glVertex3f(-1.0f, -0.5f, 0);
    glVertex3f(-0.2f, -0.5f, 0);
    glVertex3f(-0.2f, 0.5f, 0);
    glVertex3f(-1.0f, 0.5f, 0);
    glEnd();
    const char *sep = getenv("SCENE_SEP");
    if (sep && !strcmp(sep, "1")) {
        glPushMatrix();
        glPopMatrix();
    }
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, 0);
    glBegin(GL_TRIANGLES);
    glNormal3f(0, 0, 1);
    glVertex3f(0.2f, -0.5f, 0);
    glVertex3f(1.0f, -0.5f, 0);
    glVertex3f(0.6f, 0.5f, 0);
    glEnd();
}

/*
 * ink_sphere: the sphere_dir sphere drawn as SCENE_DRAW says: "immediate" (as sphere_dir),
 * "list" (compiled into a list with GL_COMPILE, inside glPushMatrix, a rotation about the
 * view axis and glPopMatrix, and a glMaterial, then called), "arrays" (glDrawArrays),
 * "vbo" (glDrawElements from buffers), "arrays_half" (glDrawArrays of half-float positions),
 * "list_scaled" (a list that scales the modelview
 * outside a push, drawing a sphere of radius 2 at half scale). The rotation about z leaves the silhouette the unit
 * circle. Then a lit line and lit points away from the sphere (corners, |x|,|y| > 1.05), as
 * an array draw and inside a list: lines and points get no ink. Prints the state celgl's ink
 * pass changes, as the program sees it afterwards.
 */
static void scene_ink_sphere(void)
{
    const char *draw = getenv("SCENE_DRAW");
    if (!draw) draw = "immediate";
    SphereArrays sa;
    sphere_arrays(&sa, 1.0);
    common_setup();
    standard_lighting(1, 1, 1, 0);
    glLineWidth(1.5f);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    if (!strcmp(draw, "list")) {
        GLuint l = glGenLists(1);
        glNewList(l, GL_COMPILE);
        glPushMatrix();
        glRotatef(30.0f, 0, 0, 1);
        mat4(GL_FRONT_AND_BACK, GL_DIFFUSE, 0.9f, 0.5f, 0.2f, 1.0f);
        sphere(1.0, 1.0f, 0);
        glPopMatrix();
        glEndList();
        glCallList(l);
        glDeleteLists(l, 1);
    } else if (!strcmp(draw, "list_scaled")) {
        /* A list that scales the modelview itself, outside a push (as xscreensaver's
         * molecule does): a sphere of radius 2 scaled by 0.5, normals given at length 0.5. */
        GLuint l = glGenLists(1);
        glNewList(l, GL_COMPILE);
        glScalef(0.5f, 0.5f, 0.5f);
        sphere(2.0, 0.5f, 0);
        glEndList();
        glCallList(l);
        glDeleteLists(l, 1);
    } else if (!strcmp(draw, "arrays")) {
        draw_sphere_arrays(&sa);
    } else if (!strcmp(draw, "arrays_half")) {
        draw_sphere_arrays_half(&sa);
    } else if (!strcmp(draw, "vbo")) {
        GLuint b[2];
        glGenBuffers(2, b);
        size_t vbytes = sizeof(float) * 3 * sa.nv;
        glBindBuffer(GL_ARRAY_BUFFER, b[0]);
        glBufferData(GL_ARRAY_BUFFER, 2 * vbytes, NULL, GL_STATIC_DRAW);
        glBufferSubData(GL_ARRAY_BUFFER, 0, vbytes, sa.pos);
        glBufferSubData(GL_ARRAY_BUFFER, vbytes, vbytes, sa.nrm);
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, b[1]);
        glBufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof(unsigned) * 3 * sa.nt, sa.idx, GL_STATIC_DRAW);
        glEnableClientState(GL_VERTEX_ARRAY);
        glEnableClientState(GL_NORMAL_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, (const void *)0);
        glNormalPointer(GL_FLOAT, 0, (const void *)vbytes);
        glDrawElements(GL_TRIANGLES, 3 * sa.nt, GL_UNSIGNED_INT, (const void *)0);
        glDisableClientState(GL_VERTEX_ARRAY);
        glDisableClientState(GL_NORMAL_ARRAY);
        glBindBuffer(GL_ARRAY_BUFFER, 0);
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
        glDeleteBuffers(2, b);
    } else {
        sphere(1.0, 1.0f, 0);
    }
    free_sphere_arrays(&sa);

    /* Lit lines and points in the corners, from an array and from a list (none with
     * SCENE_NO_CORNERS set: screen outlines count lit lines as lit geometry). */
    if (getenv("SCENE_NO_CORNERS")) {
        glFinish();
        return;
    }
    static const float seg[] = {-1.15f, -1.15f, 0, -1.15f, -0.5f, 0, 1.15f, 1.15f, 0, 1.15f, 0.5f, 0};
    static const float nrm[] = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, seg);
    glNormalPointer(GL_FLOAT, 0, nrm);
    glDrawArrays(GL_LINES, 0, 4);
    glDisableClientState(GL_VERTEX_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    GLuint pl = glGenLists(1);
    glNewList(pl, GL_COMPILE);
    glPointSize(3.0f);
    glBegin(GL_POINTS);
    glNormal3f(0, 0, 1);
    for (int k = 0; k < 8; k++) glVertex3f(-1.1f + 0.05f * k, 1.12f, 0);
    glEnd();
    glBegin(GL_LINES);
    glVertex3f(0.5f, -1.15f, 0);
    glVertex3f(1.15f, -1.15f, 0);
    glEnd();
    glEndList();
    glCallList(pl);
    glDeleteLists(pl, 1);
    glFinish();

    print_ink_state();
}

/*
 * crease_cube: the cube [-0.6, 0.6]^3, its faces wound counter-clockwise from outside with
 * flat normals, under glRotatef(30, 1, 0, 0) then glRotatef(40, 0, 1, 0), lit along z, drawn
 * as SCENE_DRAW says: "immediate" (one GL_QUADS primitive) or "list" (the same compiled into
 * a list with GL_COMPILE, the rotation inside it within glPushMatrix/glPopMatrix, then
 * called), or from arrays of its 24 face vertices (positions and normals): "arrays"
 * (glDrawArrays(GL_QUADS), client memory, positions as doubles), "elements"
 * (glDrawElements(GL_TRIANGLES), 36 unsigned short indices in client memory), "vbo"
 * (positions and normals in one buffer object, interleaved, 36 unsigned int indices in an
 * element buffer, glDrawRangeElements), "multi" (glMultiDrawArrays, a GL_TRIANGLE_FAN per
 * face), "multi_elements" (glMultiDrawElements, a GL_TRIANGLE_STRIP per face), "list_arrays"
 * (the glDrawArrays(GL_QUADS) of "arrays", with the rotation, compiled into a list, then
 * called). Creases: its 12 edges, the visible ones where a face
 * adjacent to them faces +z.
 */
static void scene_crease_cube(void)
{
    static const float v[8][3] = {{-0.6f, -0.6f, -0.6f}, {0.6f, -0.6f, -0.6f}, {0.6f, 0.6f, -0.6f},
                                  {-0.6f, 0.6f, -0.6f},  {-0.6f, -0.6f, 0.6f}, {0.6f, -0.6f, 0.6f},
                                  {0.6f, 0.6f, 0.6f},    {-0.6f, 0.6f, 0.6f}};
    static const int f[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {3, 7, 6, 2}, {0, 4, 7, 3}, {1, 2, 6, 5}};
    static const float n[6][3] = {{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {0, 1, 0}, {-1, 0, 0}, {1, 0, 0}};
    const char *draw = getenv("SCENE_DRAW");
    int list = draw && !strcmp(draw, "list");
    int immediate = draw && !strcmp(draw, "immediate");
    common_setup();
    standard_lighting(0, 0, 1, 0);
    int multi = draw && (!strcmp(draw, "multi") || !strcmp(draw, "multi_elements"));
    int list_arrays = draw && !strcmp(draw, "list_arrays");
    if (draw && (!strcmp(draw, "arrays") || !strcmp(draw, "elements") || !strcmp(draw, "vbo") || multi || list_arrays)) {
        double pos[24][3];
        float pn[24][6]; /* interleaved position, normal */
        float nrm[24][3];
        unsigned short idx16[36];
        unsigned idx32[36];
        for (int i = 0; i < 6; i++) {
            for (int k = 0; k < 4; k++) {
                for (int c = 0; c < 3; c++) {
                    pos[i * 4 + k][c] = v[f[i][k]][c];
                    pn[i * 4 + k][c] = v[f[i][k]][c];
                    pn[i * 4 + k][3 + c] = n[i][c];
                    nrm[i * 4 + k][c] = n[i][c];
                }
            }
            static const int q[6] = {0, 1, 2, 0, 2, 3};
            for (int k = 0; k < 6; k++) idx16[i * 6 + k] = (unsigned short)(idx32[i * 6 + k] = i * 4 + q[k]);
        }
        GLuint l = 0;
        if (list_arrays) {
            l = glGenLists(1);
            glNewList(l, GL_COMPILE);
        }
        glPushMatrix();
        glRotatef(30.0f, 1, 0, 0);
        glRotatef(40.0f, 0, 1, 0);
        glEnableClientState(GL_VERTEX_ARRAY);
        glEnableClientState(GL_NORMAL_ARRAY);
        GLuint bufs[2] = {0, 0};
        if (multi) {
            /* Each face its own draw: a fan of its 4 vertices (multi), or a strip of them as
             * 0, 1, 3, 2 (multi_elements, unsigned short indices in client memory). */
            GLint first[6], count[6] = {4, 4, 4, 4, 4, 4};
            unsigned short strips[6][4];
            const GLvoid *ptrs[6];
            for (int i = 0; i < 6; i++) {
                first[i] = 4 * i;
                strips[i][0] = 4 * i; strips[i][1] = 4 * i + 1; strips[i][2] = 4 * i + 3; strips[i][3] = 4 * i + 2;
                ptrs[i] = strips[i];
            }
            glVertexPointer(3, GL_DOUBLE, 0, pos);
            glNormalPointer(GL_FLOAT, 0, nrm);
            if (!strcmp(draw, "multi"))
                glMultiDrawArrays(GL_TRIANGLE_FAN, first, count, 6);
            else
                glMultiDrawElements(GL_TRIANGLE_STRIP, count, GL_UNSIGNED_SHORT, ptrs, 6);
        } else if (!strcmp(draw, "vbo")) {
            glGenBuffers(2, bufs);
            glBindBuffer(GL_ARRAY_BUFFER, bufs[0]);
            glBufferData(GL_ARRAY_BUFFER, sizeof pn, pn, GL_STATIC_DRAW);
            glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, bufs[1]);
            glBufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof idx32, idx32, GL_STATIC_DRAW);
            glVertexPointer(3, GL_FLOAT, 6 * sizeof(float), (const void *)0);
            glNormalPointer(GL_FLOAT, 6 * sizeof(float), (const void *)(3 * sizeof(float)));
            glBindBuffer(GL_ARRAY_BUFFER, 0);
            glDrawRangeElements(GL_TRIANGLES, 0, 23, 36, GL_UNSIGNED_INT, (const void *)0);
            glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
            glDeleteBuffers(2, bufs);
        } else {
            glVertexPointer(3, GL_DOUBLE, 0, pos);
            glNormalPointer(GL_FLOAT, 0, nrm);
            if (!strcmp(draw, "arrays") || list_arrays)
                glDrawArrays(GL_QUADS, 0, 24);
            else
                glDrawElements(GL_TRIANGLES, 36, GL_UNSIGNED_SHORT, idx16);
        }
        glDisableClientState(GL_VERTEX_ARRAY);
        glDisableClientState(GL_NORMAL_ARRAY);
        glPopMatrix();
        if (l) {
            glEndList();
            glCallList(l);
            glDeleteLists(l, 1);
        }
        glFinish();
        print_ink_state();
        return;
    }
    GLuint l = 0;
    if (list) {
        l = glGenLists(1);
        glNewList(l, GL_COMPILE);
    }
    glPushMatrix();
    glRotatef(30.0f, 1, 0, 0);
    glRotatef(40.0f, 0, 1, 0);
    glBegin(GL_QUADS);
    for (int i = 0; i < 6; i++) {
        glNormal3fv(n[i]);
        for (int k = 0; k < 4; k++) glVertex3fv(v[f[i][k]]);
    }
    glEnd();
    glPopMatrix();
    if (list) {
        glEndList();
        glCallList(l);
        glDeleteLists(l, 1);
    }
    glFinish();
    print_ink_state();
}

/*
 * gear_face: the front face of a glxgears gear, an annulus (radii 0.3 and 1) facing +z, tilted
 * 30 degrees about x, lit from +z: one GL_QUAD_STRIP as glxgears makes it (per step the inner
 * and outer vertex, then the inner one again and the outer one of the next tooth's angle), so
 * every other quad has two coincident vertices: a triangle of zero area, which GL counts as
 * back-facing. The annulus has no back face. SCENE_DRAW: list (GL_COMPILE, then called),
 * arrays (glDrawArrays of the same vertices) or immediate.
 */
static void scene_gear_face(void)
{
    const char *draw = getenv("SCENE_DRAW");
    int list = draw && !strcmp(draw, "list");
    int immediate = draw && !strcmp(draw, "immediate");
    common_setup();
    standard_lighting(0, 0, 1, 0);
    enum { TEETH = 20 };
    static float pos[(4 * TEETH + 2) * 3];
    int n = 0;
    const double r0 = 0.3, r1 = 1.0, da = 2.0 * M_PI / TEETH / 4.0;
    for (int i = 0; i <= TEETH; i++) {
        double a = i * 2.0 * M_PI / TEETH;
        double v[4][2] = {{r0 * cos(a), r0 * sin(a)}, {r1 * cos(a), r1 * sin(a)},
                          {r0 * cos(a), r0 * sin(a)}, {r1 * cos(a + 3 * da), r1 * sin(a + 3 * da)}};
        for (int k = 0; k < (i < TEETH ? 4 : 2); k++, n++) {
            pos[n * 3] = (float)v[k][0];
            pos[n * 3 + 1] = (float)v[k][1];
            pos[n * 3 + 2] = 0.0f;
        }
    }
    glPushMatrix();
    glRotatef(30, 1, 0, 0);
    glNormal3f(0, 0, 1);
    if (immediate || list) {
        GLuint l = 0;
        if (list) {
            l = glGenLists(1);
            glNewList(l, GL_COMPILE);
        }
        glBegin(GL_QUAD_STRIP);
        glNormal3f(0, 0, 1);
        for (int k = 0; k < n; k++) glVertex3fv(&pos[k * 3]);
        glEnd();
        if (list) {
            glEndList();
            glCallList(l);
            glDeleteLists(l, 1);
        }
    } else {
        glEnableClientState(GL_VERTEX_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, pos);
        glDrawArrays(GL_QUAD_STRIP, 0, n);
        glDisableClientState(GL_VERTEX_ARRAY);
    }
    glPopMatrix();
    glFinish();
}

/*
 * open_bowl: the far half (z <= 0) of the unit sphere, an open surface, from arrays
 * (glDrawElements(GL_TRIANGLES), client memory), under two-sided lighting lit from +z, the
 * back material blue-grey (ambient (0.1,0.1,0.2), diffuse (0.3,0.4,0.6)). SCENE_ROT=90: turned
 * 90 degrees about x first, so it shows its outside from the side: its upper half (y >= 0),
 * the rim edge-on along y = 0. Outline: unturned, the rim (the unit circle); turned, the fold
 * where it turns from the viewer (the upper half of the unit circle, the equator ring) and the
 * rim (the diameter y = 0). SCENE_DRAW=list: the same triangles as one glBegin(GL_TRIANGLES)
 * compiled into a list (GL_COMPILE), then called; SCENE_DRAW=immediate: the same triangles in
 * immediate mode, one glBegin(GL_TRIANGLES) per latitude row (SCENE_CALL_INSIDE=1: then a
 * small two-sided triangle in the corner with a glCallList between its vertices).
 */
static void scene_open_bowl(void)
{
    const char *rot = getenv("SCENE_ROT");
    const char *draw = getenv("SCENE_DRAW");
    int list = draw && !strcmp(draw, "list");
    int immediate = draw && !strcmp(draw, "immediate");
    common_setup();
    standard_lighting(0, 0, 1, 0);
    mat4(GL_BACK, GL_AMBIENT, 0.1f, 0.1f, 0.2f, 1.0f);
    mat4(GL_BACK, GL_DIFFUSE, 0.3f, 0.4f, 0.6f, 1.0f);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
    int cols = LON / 2 + 1, nv = (LAT + 1) * cols;
    float *pos = malloc(sizeof(float) * 3 * nv);
    unsigned *idx = malloc(sizeof(unsigned) * 6 * LAT * (LON / 2));
    for (int i = 0; i <= LAT; i++)
        for (int j = 0; j < cols; j++) {
            double p[3];
            ring_point(i, LON / 2 + j, p);
            for (int k = 0; k < 3; k++) pos[(i * cols + j) * 3 + k] = (float)p[k];
        }
    int t = 0;
    for (int i = 0; i < LAT; i++)
        for (int j = 0; j < LON / 2; j++) {
            unsigned a0 = i * cols + j, a1 = i * cols + j + 1, b0 = (i + 1) * cols + j, b1 = (i + 1) * cols + j + 1;
            if (i != 0) { idx[t++] = b0; idx[t++] = a0; idx[t++] = a1; }
            if (i != LAT - 1) { idx[t++] = b0; idx[t++] = a1; idx[t++] = b1; }
        }
    /* SCENE_CALL_INSIDE: the empty list made before anything is drawn (the calls that make
     * it would draw what celgl holds back). */
    GLuint empty = 0;
    if (immediate && getenv("SCENE_CALL_INSIDE")) {
        empty = glGenLists(1);
        glNewList(empty, GL_COMPILE);
        glEndList();
    }
    glPushMatrix();
    if (rot) glRotatef((float)atof(rot), 1, 0, 0);
    if (immediate) {
        /* One glBegin(GL_TRIANGLES) per latitude row: the open surface is made of all of
         * them (each row's own border is not the surface's). */
        int k = 0;
        for (int i = 0; i < LAT; i++) {
            int row = (i != 0) * (LON / 2) * 3 + (i != LAT - 1) * (LON / 2) * 3;
            glBegin(GL_TRIANGLES);
            for (int e = 0; e < row; e++, k++) {
                glNormal3fv(&pos[idx[k] * 3]);
                glVertex3fv(&pos[idx[k] * 3]);
            }
            glEnd();
        }
    } else if (list) {
        GLuint l = glGenLists(1);
        glNewList(l, GL_COMPILE);
        glBegin(GL_TRIANGLES);
        for (int k = 0; k < t; k++) {
            glNormal3fv(&pos[idx[k] * 3]);
            glVertex3fv(&pos[idx[k] * 3]);
        }
        glEnd();
        glEndList();
        glCallList(l);
        glDeleteLists(l, 1);
    } else {
        glEnableClientState(GL_VERTEX_ARRAY);
        glEnableClientState(GL_NORMAL_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, pos);
        glNormalPointer(GL_FLOAT, 0, pos);
        glDrawElements(GL_TRIANGLES, t, GL_UNSIGNED_INT, idx);
        glDisableClientState(GL_VERTEX_ARRAY);
        glDisableClientState(GL_NORMAL_ARRAY);
    }
    if (immediate && getenv("SCENE_CALL_INSIDE")) {
        /* One more two-sided primitive, a small triangle in the corner, with a glCallList of
         * an empty list between its vertices (GL allows it there). */
        glBegin(GL_TRIANGLES);
        glNormal3f(0, 0, 1);
        glVertex3f(1.0f, 1.0f, 0.5f);
        glCallList(empty);
        glVertex3f(1.15f, 1.0f, 0.5f);
        glVertex3f(1.15f, 1.15f, 0.5f);
        glEnd();
    }
    glPopMatrix();
    if (empty) glDeleteLists(empty, 1);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_FALSE);
    free(pos);
    free(idx);
    glFinish();
    print_ink_state();
}

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: %s NAME W H OUT.rgba\n", argv[0]);
        return 2;
    }
    const char *name = argv[1];
    W = atoi(argv[2]);
    H = atoi(argv[3]);
    if (W <= 0 || H <= 0) {
        fprintf(stderr, "bad size\n");
        return 2;
    }
    if (getenv("SCENE_LAT")) LAT = atoi(getenv("SCENE_LAT"));
    if (getenv("SCENE_LON")) LON = atoi(getenv("SCENE_LON"));
    if (LAT < 2 || LON < 4 || LON % 4 != 0) {
        fprintf(stderr, "bad SCENE_LAT/SCENE_LON (LAT >= 2, LON a multiple of 4)\n");
        return 2;
    }

    OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    if (!ctx) {
        fprintf(stderr, "OSMesaCreateContextExt failed\n");
        return 3;
    }
    unsigned char *buf = calloc((size_t)W * H * 4, 1);
    if (!buf || !OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, W, H)) {
        fprintf(stderr, "OSMesaMakeCurrent failed\n");
        return 3;
    }

    if (!strcmp(name, "sphere_dir")) scene_sphere_dir();
    else if (!strcmp(name, "sphere_turns")) scene_sphere_turns();
    else if (!strcmp(name, "sphere_pertri_kept")) scene_sphere_pertri_kept();
    else if (!strcmp(name, "sphere_pos")) scene_sphere_pos();
    else if (!strcmp(name, "pixel_transfer")) scene_pixel_transfer();
    else if (!strcmp(name, "begin_in_list")) scene_begin_in_list();
    else if (!strcmp(name, "failed_new_list_zero")) scene_failed_new_list(0);
    else if (!strcmp(name, "failed_new_list_mode")) scene_failed_new_list(1);
    else if (!strcmp(name, "failed_new_list_begin")) scene_failed_new_list(2);
    else if (!strcmp(name, "fog_immediate")) scene_fog(0);
    else if (!strcmp(name, "fog_list")) scene_fog(1);
    else if (!strcmp(name, "texgen_immediate")) scene_texgen(0);
    else if (!strcmp(name, "texgen_list")) scene_texgen(1);
    else if (!strcmp(name, "ellipsoid_normalize")) scene_ellipsoid_normalize();
    else if (!strcmp(name, "colormat")) scene_colormat();
    else if (!strcmp(name, "textured")) scene_textured();
    else if (!strcmp(name, "multitex")) scene_multitex();
    else if (!strcmp(name, "unlit")) scene_unlit();
    else if (!strcmp(name, "mixed")) scene_mixed();
    else if (!strcmp(name, "degenerate_small")) scene_degenerate(1e-30f);
    else if (!strcmp(name, "degenerate_huge")) scene_degenerate(1e30f);
    else if (!strcmp(name, "degenerate_zero")) scene_degenerate(0.0f);
    else if (!strcmp(name, "list_switch")) scene_list_switch();
    else if (!strcmp(name, "alpha_fade")) scene_alpha_fade();
    else if (!strcmp(name, "degenerate_nan")) scene_degenerate(nanf(""));
    else if (!strcmp(name, "two_lights")) scene_two_lights();
    else if (!strcmp(name, "lights")) scene_lights();
    else if (!strcmp(name, "normal_quad")) scene_normal_quad();
    else if (!strcmp(name, "direct_attrs")) scene_direct_attrs();
    else if (!strcmp(name, "material_between")) scene_material_between();
    else if (!strcmp(name, "material_grid")) scene_material_grid();
    else if (!strcmp(name, "lane_attrs")) scene_lane_attrs();
    else if (!strcmp(name, "lane_color")) scene_lane_color();
    else if (!strcmp(name, "colour_grid")) scene_colour_grid();
    else if (!strcmp(name, "lane_light")) scene_lane_light();
    else if (!strcmp(name, "list_light")) scene_list_light();
    else if (!strcmp(name, "flat_mesh")) scene_flat_mesh();
    else if (!strcmp(name, "material_strip")) scene_material_strip();
    else if (!strcmp(name, "dlist_color_material")) scene_dlist_color_material();
    else if (!strcmp(name, "two_sided")) scene_two_sided();
    else if (!strcmp(name, "long_prims")) scene_long_prims();
    else if (!strcmp(name, "variants")) scene_variants();
    else if (!strcmp(name, "list_rotated")) scene_list_rotated(0);
    else if (!strcmp(name, "list_rotated_outside")) scene_list_rotated(1);
    else if (!strcmp(name, "list_rotated_cae")) scene_list_rotated_cae();
    else if (!strcmp(name, "list_material")) scene_list_material();
    else if (!strcmp(name, "list_nested")) scene_list_nested();
    else if (!strcmp(name, "list_base_exec")) scene_list_base_exec();
    else if (!strcmp(name, "list_light_kind")) scene_list_light_kind();
    else if (!strcmp(name, "ink_sphere")) scene_ink_sphere();
    else if (!strcmp(name, "two_sided_then_one")) scene_two_sided_then_one();
    else if (!strcmp(name, "crease_cube")) scene_crease_cube();
    else if (!strcmp(name, "open_bowl")) scene_open_bowl();
    else if (!strcmp(name, "gear_face")) scene_gear_face();
    else if (!strcmp(name, "arrays_sphere")) scene_arrays_sphere();
    else if (!strcmp(name, "elements_sphere")) scene_elements_sphere();
    else if (!strcmp(name, "vbo_sphere")) scene_vbo_sphere();
    else if (!strcmp(name, "interleaved_sphere")) scene_interleaved_sphere();
    else if (!strcmp(name, "colorarray_spheres")) scene_colorarray_spheres();
    else if (!strcmp(name, "two_contexts") || !strcmp(name, "two_threads") || !strcmp(name, "list_shared")
             || !strcmp(name, "thread_exit_current")) {
        g_ctx_a = ctx;
        g_buf_a = buf;
        int ok = !strcmp(name, "two_contexts")          ? scene_two_contexts()
                 : !strcmp(name, "list_shared")         ? scene_list_shared()
                 : !strcmp(name, "thread_exit_current") ? scene_thread_exit_current()
                                                        : scene_two_threads();
        if (!ok) {
            fprintf(stderr, "%s failed\n", name);
            return 4;
        }
    }
    else {
        fprintf(stderr, "unknown scene %s\n", name);
        return 2;
    }
    glFinish();

    GLenum err = glGetError();
    if (err != GL_NO_ERROR) {
        fprintf(stderr, "GL error 0x%x\n", err);
        return 4;
    }

    /* OSMesa's default Y_UP: row 0 is the bottom row, as glReadPixels. */
    FILE *fp = fopen(argv[4], "wb");
    if (!fp || fwrite(buf, 1, (size_t)W * H * 4, fp) != (size_t)W * H * 4 || fclose(fp)) {
        fprintf(stderr, "cannot write %s\n", argv[4]);
        return 5;
    }
    /* Scenes with a second image (two_contexts, two_threads) write OUT.b. */
    if (g_buf_b) {
        size_t len = strlen(argv[4]);
        char *pb = malloc(len + 3);
        memcpy(pb, argv[4], len);
        memcpy(pb + len, ".b", 3);
        FILE *fb = fopen(pb, "wb");
        if (!fb || fwrite(g_buf_b, 1, (size_t)W * H * 4, fb) != (size_t)W * H * 4 || fclose(fb)) {
            fprintf(stderr, "cannot write %s\n", pb);
            return 5;
        }
        free(pb);
        free(g_buf_b);
    }
    OSMesaDestroyContext(ctx);
    free(buf);
    return 0;
}
