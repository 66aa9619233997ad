/*
 * scene.c - a small, ordinary legacy OpenGL 1.x program used by celgl's tests.
 *
 * It knows nothing about celgl: it creates an OSMesa RGBA context, draws one
 * named scene with immediate-mode GL 1.x and writes the raw RGBA bytes
 * (W*H*4, bottom row first, as glReadPixels/OSMesa give them) to OUT.
 *
 *   gcc -O1 scene.c -o scene -lOSMesa -lGLU -lm
 *   scene NAME W H OUT.rgba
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
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glu.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
}

static void standard_lighting(float lx, float ly, float lz, float lw)
{
    GLfloat gamb[4] = {0.2f, 0.2f, 0.2f, 1.0f};
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, gamb);
    v4(GL_AMBIENT, GL_LIGHT0, 0.1f, 0.1f, 0.1f, 1.0f);
    v4(GL_DIFFUSE, GL_LIGHT0, 0.8f, 0.8f, 0.8f, 1.0f);
    v4(GL_SPECULAR, GL_LIGHT0, 0, 0, 0, 1.0f);
    v4(GL_POSITION, GL_LIGHT0, lx, ly, lz, lw); /* identity modelview */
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

static void scene_textured(void)
{
    common_setup();
    standard_lighting(1, 1, 1, 0);
    make_checker();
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
    else if (!strcmp(name, "sphere_pos")) scene_sphere_pos();
    else if (!strcmp(name, "ellipsoid_normalize")) scene_ellipsoid_normalize();
    else if (!strcmp(name, "colormat")) scene_colormat();
    else if (!strcmp(name, "textured")) scene_textured();
    else if (!strcmp(name, "unlit")) scene_unlit();
    else if (!strcmp(name, "mixed")) scene_mixed();
    else if (!strcmp(name, "degenerate_small")) scene_degenerate(1e-30f);
    else if (!strcmp(name, "degenerate_huge")) scene_degenerate(1e30f);
    else if (!strcmp(name, "degenerate_zero")) scene_degenerate(0.0f);
    else if (!strcmp(name, "degenerate_nan")) scene_degenerate(nanf(""));
    else if (!strcmp(name, "two_lights")) scene_two_lights();
    else if (!strcmp(name, "two_sided")) scene_two_sided();
    else if (!strcmp(name, "variants")) scene_variants();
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
    OSMesaDestroyContext(ctx);
    free(buf);
    return 0;
}
