/* host_state CASE: a small OSMesa program that draws lit geometry (immediate mode, a display
 * list and a vertex array) in ways that stress the state celgl must not disturb, then prints
 * the GL errors and the state it can query. The test runs it stock and under celgl and
 * compares the printed lines: celgl may change colours, never these.
 *   client_stack_full  the client-attribute stack full during lit draws
 *   high_unit          GL_TEXTURE15 selected once before lit draws
 *   invalid_begin_in_list  a list holding a glBegin of an invalid mode, then a light
 *                      switched off and a lit draw (Mesa 22.3 crashes at glEndList if a call
 *                      of a list not made yet follows such a glBegin: celgl must add none)
 *   late_attribute_in_list  a list holding a lit triangle, a second light switched on (a
 *                      change of the shading state: celgl calls a switch list there) and the
 *                      triangle again with its normals given after each vertex, the first
 *                      before the second vertex (Mesa 22.3 replays such a list through its
 *                      loopback, which at glEndList follows every list it calls: one not made
 *                      yet crashed it)
 *   core_combine4      a core-profile context: glTexEnvi(GL_COMBINE4_NV) and GL_COMBINE's errors
 *   nested_begin_in_list  a GL_COMPILE_AND_EXECUTE list with a glBegin inside a glBegin,
 *                      lights switched and an array draw inside it, then lit draws
 *   unit_beyond_32     the last unit the driver has (past 32 where it has more) selected
 *                      during lit draws, and then one past it (GL_INVALID_ENUM): the active
 *                      unit and its binding after each
 *   own_texture_names  texture names chosen by the program (1, 2) without glGenTextures
 *   secondary_colour   the secondary colour and the texture bound on the last unit
 *   begin_end          calls GL rejects between glBegin and glEnd (a state change, matrix
 *                      calls, glGetError, a nested glBegin, glDrawArrays, glNewList)
 *   begin_end_two_sided  the same with two-sided lighting
 *   begin_end_vertices   glCallList and glArrayElement between glBegin and glEnd
 *   compile_and_execute  queries inside a GL_COMPILE_AND_EXECUTE list see its calls
 *   compile_and_execute_texture  the same for the texture environment, coordinate
 *                      generation, active unit and bindings (glGetTexEnv, glGetTexGen)
 *   delete_bound_in_list  a bound texture deleted inside a GL_COMPILE_AND_EXECUTE list: the
 *                      binding queried there is 0
 *   picked_names       after lit draws, names 1-12 picked without glGenTextures: glIsTexture
 *                      and binding each as a 2D texture (celgl's textures are not the program's)
 *   color_material_mode  textured lit primitives under GL_COLOR_MATERIAL, then
 *                      glColorMaterial(GL_AMBIENT): the material's diffuse keeps the colour it
 *                      tracked (celgl's own colour calls must not reach it)
 *   vbo_normals        lit draws with the normals in buffer objects
 *   material_run       300 small lit quads, each after a glMaterialfv of its diffuse (celgl
 *                      keeps those from the driver during such a run), then the material as
 *                      the driver gives it: after the run, after a glGetError and a glClear,
 *                      through glPushAttrib/glPopAttrib around another one, after a
 *                      glMaterialiv in a second run, and a lit glRectf (which celgl passes
 *                      through) lit with it
 */
#define GL_GLEXT_PROTOTYPES
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define W 64
#define H 64

static void errors(const char *where)
{
    GLenum e;
    int n = 0;
    printf("%s: errors", where);
    while ((e = glGetError()) != GL_NO_ERROR && n < 8) {
        printf(" 0x%04x", e);
        n++;
    }
    printf("%s\n", n ? "" : " none");
}

static unsigned char *fb;

/* Whether a few points inside the test triangle were drawn (not the colours: celgl's differ). */
static void samples(const char *what)
{
    static const int pts[4][2] = {{32, 20}, {20, 10}, {44, 10}, {32, 40}};
    glFinish();
    printf("%s drawn at", what);
    for (int i = 0; i < 4; i++) {
        const unsigned char *p = fb + (pts[i][1] * W + pts[i][0]) * 4;
        printf(" %s", p[0] | p[1] | p[2] ? "yes" : "no");
    }
    printf("\n");
}

/* The texture state a program may ask for inside a GL_COMPILE_AND_EXECUTE list. */
static void texture_queries(const char *where)
{
    static const GLenum env[] = {GL_TEXTURE_ENV_MODE, GL_COMBINE_RGB, GL_COMBINE_ALPHA, GL_SOURCE3_RGB_NV,
                                 GL_OPERAND3_ALPHA_NV, GL_RGB_SCALE, GL_ALPHA_SCALE};
    GLint i = 0;
    GLfloat f = 0;
    GLdouble d = 0;
    printf("%s: blend %s", where, glIsEnabled(GL_BLEND) ? "on" : "off");
    glGetIntegerv(GL_FOG_COORD_SRC, &i);
    printf(", fog coordinate 0x%x", i);
    glGetIntegerv(GL_ACTIVE_TEXTURE, &i);
    printf(", active 0x%x", i);
    glGetIntegerv(GL_TEXTURE_BINDING_2D, &i);
    printf(", bound %d", i);
    for (unsigned k = 0; k < sizeof env / sizeof *env; k++) {
        glGetTexEnviv(GL_TEXTURE_ENV, env[k], &i);
        glGetTexEnvfv(GL_TEXTURE_ENV, env[k], &f);
        printf(", env 0x%x = 0x%x %g", env[k], i, f);
    }
    for (GLenum c = GL_S; c <= GL_Q; c++) {
        glGetTexGeniv(c, GL_TEXTURE_GEN_MODE, &i);
        glGetTexGenfv(c, GL_TEXTURE_GEN_MODE, &f);
        glGetTexGendv(c, GL_TEXTURE_GEN_MODE, &d);
        printf(", gen 0x%x = 0x%x %g %g", c, i, f, d);
    }
    printf("\n");
}

/* The state item 8 queries, inside and after a GL_COMPILE_AND_EXECUTE list. */
static void cae_queries(const char *where)
{
    GLfloat f[4] = {0, 0, 0, 0};
    GLdouble d[4] = {0, 0, 0, 0};
    GLboolean b = 0;
    GLint i[2] = {0, 0};
    printf("%s: normalize %s", where, glIsEnabled(GL_NORMALIZE) ? "on" : "off");
    glGetBooleanv(GL_CULL_FACE, &b);
    printf(", cull face %s", b ? "on" : "off");
    glGetFloatv(GL_CURRENT_COLOR, f);
    printf(", colour %.3f %.3f %.3f %.3f", f[0], f[1], f[2], f[3]);
    /* Not after the list: under celgl the current normal after a shaded glCallList is the
     * list's last one outside glBegin/glEnd, not its last one (a separate issue). */
    if (strcmp(where, "after")) {
        glGetDoublev(GL_CURRENT_NORMAL, d);
        printf(", normal %.3f %.3f %.3f", d[0], d[1], d[2]);
    }
    glGetMaterialfv(GL_FRONT, GL_DIFFUSE, f);
    printf(", front diffuse %.3f %.3f %.3f %.3f", f[0], f[1], f[2], f[3]);
    glGetLightfv(GL_LIGHT1, GL_DIFFUSE, f);
    printf(", light 1 diffuse %.3f %.3f %.3f", f[0], f[1], f[2]);
    glGetIntegerv(GL_SHADE_MODEL, i);
    printf(", shade model 0x%04x", i[0]);
    glGetIntegerv(GL_LIST_MODE, i);
    printf(", list mode 0x%04x\n", i[0]);
}

static void lit_setup(void)
{
    GLfloat pos[4] = {1, 1, 1, 0};
    glLightfv(GL_LIGHT0, GL_POSITION, pos);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
}

static const GLfloat tri[9] = {-1, -1, 0, 1, -1, 0, 0, 1, 0};
static const GLfloat nrm[9] = {0, 0, 1, 0, 0, 1, 0.5f, 0.5f, 0.7f};

/* The triangle in one glBegin/glEnd, a normal per vertex. */
static void tri_immediate(void)
{
    glBegin(GL_TRIANGLES);
    for (int i = 0; i < 3; i++) {
        glNormal3fv(nrm + 3 * i);
        glVertex3fv(tri + 3 * i);
    }
    glEnd();
}

/* The triangle from client arrays (vertex and normal), the arrays off again. */
static void tri_arrays(void)
{
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, tri);
    glNormalPointer(GL_FLOAT, 0, nrm);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glDisableClientState(GL_NORMAL_ARRAY);
    glDisableClientState(GL_VERTEX_ARRAY);
}

static void lit_draws(GLuint list)
{
    tri_immediate();
    glCallList(list);
    tri_arrays();
    glFinish();
}

static GLuint make_list(void)
{
    GLuint l = glGenLists(1);
    glNewList(l, GL_COMPILE);
    tri_immediate();
    glEndList();
    return l;
}

int main(int argc, char **argv)
{
    const char *c = argc > 1 ? argv[1] : "";
    OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 16, 0, 0, NULL);
    static unsigned char buf[W * H * 4];
    if (!ctx || !OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, W, H)) return 2;
    fb = buf;
    GLuint list = make_list();
    lit_setup();
    errors("setup");
    if (!strcmp(c, "client_stack_full")) {
        GLint max = 0, depth = 0;
        glGetIntegerv(GL_MAX_CLIENT_ATTRIB_STACK_DEPTH, &max);
        for (int i = 0; i < max; i++) glPushClientAttrib(GL_CLIENT_VERTEX_ARRAY_BIT);
        errors("pushed");
        lit_draws(list);
        errors("lit draws");
        glGetIntegerv(GL_CLIENT_ATTRIB_STACK_DEPTH, &depth);
        printf("depth %d of %d\n", depth, max);
        for (int i = 0; i < max; i++) glPopClientAttrib();
        errors("popped");
    } else if (!strcmp(c, "high_unit")) {
        glActiveTexture(GL_TEXTURE15);
        glClientActiveTexture(GL_TEXTURE15);
        errors("selected unit 15");
        glActiveTexture(GL_TEXTURE0);
        glClientActiveTexture(GL_TEXTURE0);
        for (int k = 0; k < 3; k++) {
            lit_draws(list);
            errors("lit draws");
        }
    } else if (!strcmp(c, "unit_beyond_32")) {
        GLint coords = 0, combined = 0, active = 0, bound = 0;
        glGetIntegerv(GL_MAX_TEXTURE_COORDS, &coords);
        glGetIntegerv(GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS, &combined);
        GLint k = coords > combined ? coords : combined;
        printf("units %d\n", k);
        /* A texture on the last unit, bound there by the program (a shader's unit). */
        GLuint t = 0, t0 = 0;
        static const unsigned char grey[4 * 4] = {200, 200, 200, 255, 200, 200, 200, 255, 200, 200, 200, 255, 200, 200, 200, 255};
        glGenTextures(1, &t0);
        glBindTexture(GL_TEXTURE_2D, t0);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, 2, 2, 0, GL_RGBA, GL_UNSIGNED_BYTE, grey);
        glGenTextures(1, &t);
        glActiveTexture(GL_TEXTURE0 + k - 1);
        glBindTexture(GL_TEXTURE_2D, t);
        errors("last unit");
        for (int pass = 0; pass < 4; pass++) {
            /* passes 1 and 3 also select one past the last unit, which GL rejects (the last
             * stays active); passes 2 and 3 draw with a texture on unit 0 (the CPU ramp and
             * the program then select units of their own) */
            glActiveTexture(GL_TEXTURE0);
            if (pass & 2) glEnable(GL_TEXTURE_2D); else glDisable(GL_TEXTURE_2D);
            glActiveTexture(GL_TEXTURE0 + k - 1);
            if (pass & 1) glActiveTexture(GL_TEXTURE0 + k);
            lit_draws(list);
            lit_draws(list);
            printf("pass %d: ", pass);
            errors("lit draws");
            glGetIntegerv(GL_ACTIVE_TEXTURE, &active);
            glGetIntegerv(GL_TEXTURE_BINDING_2D, &bound);
            printf("active unit %d, bound %s\n", (int)(active - GL_TEXTURE0), bound == (GLint)t ? "the program's" : "another");
        }
    } else if (!strcmp(c, "own_texture_names")) {
        lit_draws(list);
        errors("lit draws");
        /* GL 1.1: names need not come from glGenTextures. */
        unsigned char red[4 * 4] = {255, 0, 0, 255, 255, 0, 0, 255, 255, 0, 0, 255, 255, 0, 0, 255};
        unsigned char blue[4 * 4] = {0, 0, 255, 255, 0, 0, 255, 255, 0, 0, 255, 255, 0, 0, 255, 255};
        glBindTexture(GL_TEXTURE_2D, 1);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, 2, 2, 0, GL_RGBA, GL_UNSIGNED_BYTE, red);
        glBindTexture(GL_TEXTURE_2D, 2);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, 2, 2, 0, GL_RGBA, GL_UNSIGNED_BYTE, blue);
        errors("own textures");
        lit_draws(list);
        glDisable(GL_LIGHTING);
        glBindTexture(GL_TEXTURE_2D, 1);
        glEnable(GL_TEXTURE_2D);
        glClear(GL_COLOR_BUFFER_BIT);
        glBegin(GL_QUADS);
        glTexCoord2f(0, 0); glVertex2f(-1, -1);
        glTexCoord2f(1, 0); glVertex2f(1, -1);
        glTexCoord2f(1, 1); glVertex2f(1, 1);
        glTexCoord2f(0, 1); glVertex2f(-1, 1);
        glEnd();
        glFinish();
        errors("textured quad");
        printf("centre %d %d %d\n", buf[(H / 2 * W + W / 2) * 4], buf[(H / 2 * W + W / 2) * 4 + 1], buf[(H / 2 * W + W / 2) * 4 + 2]);
        printf("texture 1 is %s\n", glIsTexture(1) ? "a texture" : "not a texture");
    } else if (!strcmp(c, "current_after_list")) {
        /* The current normal and colour after a lit list are the list's last ones, set inside
         * its glBegin/glEnd after one set outside. */
        GLuint l2 = glGenLists(1);
        glNewList(l2, GL_COMPILE);
        glNormal3f(0.0f, 0.6f, 0.8f);
        glColor4f(0.5f, 0.5f, 0.5f, 1.0f);
        glBegin(GL_TRIANGLES);
        glNormal3f(0.5f, 0.5f, 0.7f);
        glColor4f(0.25f, 0.5f, 0.75f, 1.0f);
        glVertex2f(0, 0);
        glVertex2f(1, 0);
        glVertex2f(0, 1);
        glEnd();
        glEndList();
        glNormal3f(1, 0, 0);
        glColor4f(1, 1, 1, 1);
        glCallList(l2);
        GLfloat n[3], col[4];
        glGetFloatv(GL_CURRENT_NORMAL, n);
        glGetFloatv(GL_CURRENT_COLOR, col);
        printf("normal %.3f %.3f %.3f\n", n[0], n[1], n[2]);
        printf("colour %.3f %.3f %.3f %.3f\n", col[0], col[1], col[2], col[3]);
        errors("queries");
    } else if (!strcmp(c, "core_combine4")) {
        /* A core-profile context (no GL_EXTENSIONS string, no texture environment): the
         * errors a glTexEnvi(GL_COMBINE4_NV) and a GL_COMBINE mode give there. */
        int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 16, OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                         OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
        OSMesaContext core = OSMesaCreateContextAttribs(attribs, NULL);
        static unsigned char cbuf[W * H * 4];
        if (!core || !OSMesaMakeCurrent(core, cbuf, GL_UNSIGNED_BYTE, W, H)) {
            printf("no core context\n");
        } else {
            errors("core current");
            glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, 0x8503 /* GL_COMBINE4_NV */);
            errors("combine4");
            glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_COMBINE);
            errors("combine");
            OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, W, H);
            OSMesaDestroyContext(core);
            errors("back");
        }
    } else if (!strcmp(c, "nested_begin_in_list")) {
        /* GL_COMPILE_AND_EXECUTE: a glBegin inside a glBegin (GL_INVALID_OPERATION, the outer
         * primitive goes on), a light switched off and on, then lit draws, inside and after. */
        glNewList(32, GL_COMPILE_AND_EXECUTE);
        glBegin(GL_LINE_LOOP);
        glNormal3fv(nrm);
        glVertex3fv(tri);
        glDisable(GL_LIGHT0);
        glEnable(GL_LIGHT0);
        glBegin(GL_QUAD_STRIP);
        for (int i = 0; i < 3; i++) {
            glNormal3fv(nrm + 3 * i);
            glVertex3fv(tri + 3 * i);
        }
        glDisable(GL_LIGHT0);
        glEnable(GL_LIGHT0);
        tri_arrays();
        glEnd();
        glDisable(GL_LIGHT0);
        glEnable(GL_LIGHT0);
        tri_immediate();
        glEndList();
        errors("compiled");
        glClear(GL_COLOR_BUFFER_BIT);
        glCallList(32);
        errors("called");
        samples("list");
    } else if (!strcmp(c, "invalid_begin_in_list")) {
        static const GLubyte idx[3] = {0, 1, 2};
        glEnableClientState(GL_VERTEX_ARRAY);
        glEnableClientState(GL_NORMAL_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, tri);
        glNormalPointer(GL_FLOAT, 0, nrm);
        glNewList(30, GL_COMPILE);
        glBegin(0x000A); /* no such mode */
        glDisable(GL_LIGHT0);
        glEnable(GL_LIGHT0);
        glDrawElements(GL_TRIANGLES, 3, GL_UNSIGNED_BYTE, idx);
        glEnd();
        tri_immediate();
        glEndList();
        glDisableClientState(GL_NORMAL_ARRAY);
        glDisableClientState(GL_VERTEX_ARRAY);
        errors("compiled");
        glClear(GL_COLOR_BUFFER_BIT);
        glCallList(30);
        errors("called");
        samples("list");
    } else if (!strcmp(c, "late_attribute_in_list")) {
        glNewList(31, GL_COMPILE);
        tri_immediate();
        glEnable(GL_LIGHT1);
        glBegin(GL_TRIANGLES);
        for (int i = 0; i < 3; i++) {
            glVertex3fv(tri + 3 * i);
            glNormal3fv(nrm + 3 * ((i + 1) % 3));
        }
        glEnd();
        glEndList();
        errors("compiled");
        glClear(GL_COLOR_BUFFER_BIT);
        glCallList(31);
        errors("called");
        samples("list");
    } else if (!strcmp(c, "self_calling_list")) {
        /* A GL_COMPILE_AND_EXECUTE list that calls itself twice: stock runs the inner calls
         * against the name's old (empty) contents and finishes at once. Then the same with no
         * context current, where GL ignores every call. */
        glNewList(20, GL_COMPILE_AND_EXECUTE);
        glCallList(20);
        glCallList(20);
        glEndList();
        errors("self-calling list");
        OSMesaMakeCurrent(NULL, NULL, 0, 0, 0);
        glNewList(21, GL_COMPILE_AND_EXECUTE);
        glCallList(21);
        glCallList(21);
        glEndList();
        if (!OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, W, H)) return 3;
        errors("no context");
        lit_draws(list);
        errors("lit draws");
    } else if (!strcmp(c, "secondary_colour")) {
        glEnable(GL_COLOR_MATERIAL);
        glSecondaryColor3f(0.25f, 0.5f, 0.75f);
        lit_draws(list);
        errors("lit draws");
        GLfloat s[4];
        glGetFloatv(GL_CURRENT_SECONDARY_COLOR, s);
        printf("secondary %.3f %.3f %.3f\n", s[0], s[1], s[2]);
        GLint units = 0;
        glGetIntegerv(GL_MAX_TEXTURE_UNITS, &units);
        for (int u = 0; u < units; u++) {
            GLint b1 = 0;
            glActiveTexture(GL_TEXTURE0 + u);
            glGetIntegerv(GL_TEXTURE_BINDING_1D, &b1);
            printf("unit %d: 1D binding %d, 1D %s\n", u, b1, glIsEnabled(GL_TEXTURE_1D) ? "on" : "off");
        }
        glActiveTexture(GL_TEXTURE0);
        errors("queries");
    } else if (!strcmp(c, "begin_end") || !strcmp(c, "begin_end_two_sided")) {
        /* Issue 8 item 10: each rejected call raises GL_INVALID_OPERATION and changes nothing;
         * glGetError there answers 0; the triangle is still drawn. Two-sided lighting: the
         * CPU ramp records the primitive too. */
        glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, !strcmp(c, "begin_end_two_sided"));
        glClear(GL_COLOR_BUFFER_BIT);
        glBegin(GL_TRIANGLES);
        glNormal3fv(nrm);
        glVertex3fv(tri);
        glDisable(GL_LIGHTING);
        glMatrixMode(GL_PROJECTION);
        glTranslatef(5, 0, 0);
        GLfloat unread[4] = {-1, -1, -1, -1};
        glGetFloatv(GL_CURRENT_NORMAL, unread);
        GLenum inside = glGetError();
        glNormal3fv(nrm + 3);
        glVertex3fv(tri + 3);
        glBegin(GL_POINTS); /* nested: rejected, the triangle goes on */
        glNormal3fv(nrm + 6);
        glVertex3fv(tri + 6);
        glEnd();
        printf("glGetError inside: 0x%04x, glGetFloatv inside wrote %s\n", inside, unread[0] == -1 ? "nothing" : "a value");
        errors("rejected calls");
        samples("triangle");
        GLint mm = 0;
        GLfloat m[16];
        glGetIntegerv(GL_MATRIX_MODE, &mm);
        glGetFloatv(GL_MODELVIEW_MATRIX, m);
        printf("lighting %s, matrix mode 0x%04x, modelview x %.2f\n", glIsEnabled(GL_LIGHTING) ? "on" : "off", mm, m[12]);
        glEnd();
        errors("a second glEnd");

        glClear(GL_COLOR_BUFFER_BIT);
        glEnableClientState(GL_VERTEX_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, tri);
        glBegin(GL_TRIANGLES);
        glNormal3fv(nrm);
        glVertex3fv(tri);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glNewList(list + 1, GL_COMPILE);
        glVertex3fv(tri + 3);
        glVertex3fv(tri + 6);
        glEnd();
        glDisableClientState(GL_VERTEX_ARRAY);
        errors("glDrawArrays and glNewList inside");
        samples("triangle");
        printf("list %s\n", glIsList(list + 1) ? "made" : "not made");
        glEndList();
        errors("glEndList");

        /* Still lit afterwards. */
        glClear(GL_COLOR_BUFFER_BIT);
        lit_draws(list);
        errors("lit draws after");
        samples("lit draws");
        printf("lighting %s\n", glIsEnabled(GL_LIGHTING) ? "on" : "off");
    } else if (!strcmp(c, "begin_end_vertices")) {
        /* Allowed between glBegin and glEnd, and making vertices celgl cannot record: a
         * list's, glArrayElement's. They land in the primitive, as stock. */
        GLuint vl = glGenLists(1);
        glNewList(vl, GL_COMPILE);
        glNormal3fv(nrm + 3);
        glVertex3fv(tri + 3);
        glEndList();
        glClear(GL_COLOR_BUFFER_BIT);
        glEnableClientState(GL_VERTEX_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, tri);
        glBegin(GL_TRIANGLES);
        glNormal3fv(nrm);
        glVertex3fv(tri);
        glCallList(vl);
        glArrayElement(2);
        glEnd();
        glDisableClientState(GL_VERTEX_ARRAY);
        errors("glCallList and glArrayElement inside");
        samples("triangle");

        lit_draws(list);
        errors("lit draws after");
    } else if (!strcmp(c, "compile_and_execute")) {
        /* Issue 8 item 8: stock GL executes each call as it is compiled. */
        GLuint l = glGenLists(1);
        GLfloat diffuse[4] = {0.1f, 0.2f, 0.3f, 1}, light[4] = {0.5f, 0.5f, 0.25f, 1};
        glClear(GL_COLOR_BUFFER_BIT);
        cae_queries("before");
        glNewList(l, GL_COMPILE_AND_EXECUTE);
        glEnable(GL_NORMALIZE);
        glEnable(GL_CULL_FACE);
        glColor4f(0.5f, 0.25f, 1, 1);
        glNormal3f(0, 0.6f, 0.8f);
        glMaterialfv(GL_FRONT, GL_DIFFUSE, diffuse);
        glLightfv(GL_LIGHT1, GL_DIFFUSE, light);
        glShadeModel(GL_FLAT);
        cae_queries("inside");
        tri_immediate();
        glEndList();
        errors("list");
        samples("list");
        cae_queries("after");
    } else if (!strcmp(c, "compile_and_execute_texture")) {
        GLuint l = glGenLists(1), tex[2];
        glGenTextures(2, tex);
        glClear(GL_COLOR_BUFFER_BIT);
        texture_queries("before");
        glNewList(l, GL_COMPILE_AND_EXECUTE);
        glActiveTexture(GL_TEXTURE1);
        glBindTexture(GL_TEXTURE_2D, tex[1]);
        glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_COMBINE4_NV);
        glTexEnvi(GL_TEXTURE_ENV, GL_COMBINE_RGB, GL_ADD);
        glTexEnvi(GL_TEXTURE_ENV, GL_SOURCE3_RGB_NV, GL_PRIMARY_COLOR);
        glTexEnvi(GL_TEXTURE_ENV, GL_OPERAND3_ALPHA_NV, GL_ONE_MINUS_SRC_ALPHA);
        glTexEnvi(GL_TEXTURE_ENV, GL_OPERAND3_ALPHA_NV, GL_SRC_COLOR); /* rejected for alpha */
        glTexEnvf(GL_TEXTURE_ENV, GL_RGB_SCALE, 2.0f);
        glTexEnvf(GL_TEXTURE_ENV, GL_ALPHA_SCALE, 3.0f); /* rejected */
        glTexGeni(GL_S, GL_TEXTURE_GEN_MODE, GL_SPHERE_MAP);
        glTexGeni(GL_R, GL_TEXTURE_GEN_MODE, GL_NORMAL_MAP);
        glEnable(GL_BLEND);
        glFogi(GL_FOG_COORD_SRC, GL_FOG_COORD);
        glFogi(GL_FOG_COORD_SRC, GL_FOG); /* rejected */
        texture_queries("inside");
        tri_immediate();
        glEndList();
        errors("list");
        samples("list");
        texture_queries("after");
    } else if (!strcmp(c, "end_list_inside_cae") || !strcmp(c, "end_list_inside_cae_unlit")) {
        /* piglit gl-1.0-beginend-coverage: a GL_COMPILE_AND_EXECUTE list's glBegin is
         * executed, so a glEndList before its glEnd is rejected and the list goes on. */
        GLuint l = glGenLists(1);
        if (strstr(c, "unlit"))
            glDisable(GL_LIGHTING);
        glClear(GL_COLOR_BUFFER_BIT);
        glNewList(l, GL_COMPILE_AND_EXECUTE);
        glBegin(GL_TRIANGLES);
        glEndList();
        for (int k = 0; k < 3; k++) {
            glNormal3fv(nrm + 3 * k);
            glVertex3fv(tri + 3 * k);
        }
        glEnd();
        errors("inside");
        glEndList();
        errors("list");
        samples("list");
        glClear(GL_COLOR_BUFFER_BIT);
        glCallList(l);
        errors("call");
        samples("call");
    } else if (!strcmp(c, "delete_bound_in_list")) {
        GLuint t;
        GLint b = -1;
        glGenTextures(1, &t);
        glBindTexture(GL_TEXTURE_2D, t);
        lit_draws(list);
        GLuint l = glGenLists(1);
        glNewList(l, GL_COMPILE_AND_EXECUTE);
        glDeleteTextures(1, &t);
        glGetIntegerv(GL_TEXTURE_BINDING_2D, &b);
        glEndList();
        printf("binding after the delete inside the list: %d\n", b);
        errors("delete");
    } else if (!strcmp(c, "picked_names")) {
        lit_draws(list);
        lit_draws(list);
        errors("lit draws");
        for (GLuint n = 1; n <= 12; n++) {
            printf("name %u: glIsTexture %d", n, glIsTexture(n));
            glBindTexture(GL_TEXTURE_2D, n);
            errors(", bound as 2D");
        }
        glBindTexture(GL_TEXTURE_2D, 0);
    } else if (!strcmp(c, "color_material_mode")) {
        GLfloat f[4];
        unsigned char white[4] = {255, 255, 255, 255};
        GLuint t;
        glGenTextures(1, &t);
        glBindTexture(GL_TEXTURE_2D, t);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, 1, 1, 0, GL_RGBA, GL_UNSIGNED_BYTE, white);
        glEnable(GL_COLOR_MATERIAL); /* GL_AMBIENT_AND_DIFFUSE */
        glColor3f(0.1f, 0.2f, 0.6f);
        for (int textured = 0; textured < 2; textured++) {
            if (textured) glEnable(GL_TEXTURE_2D);
            tri_immediate();
            glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT);
            glGetMaterialfv(GL_FRONT, GL_DIFFUSE, f);
            printf("textured %d: diffuse after glColorMaterial(GL_AMBIENT) %.3f %.3f %.3f %.3f\n", textured, f[0],
                   f[1], f[2], f[3]);
            glGetMaterialfv(GL_FRONT, GL_AMBIENT, f);
            printf("textured %d: ambient %.3f %.3f %.3f %.3f\n", textured, f[0], f[1], f[2], f[3]);
            glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
        }
        glDisable(GL_TEXTURE_2D);
        glDisable(GL_COLOR_MATERIAL);
        errors("color material");
    } else if (!strcmp(c, "vbo_normals")) {
        /* Lit draws with the normals in buffer objects (which celgl reads on llvmpipe): the
         * program's buffer bindings, mappings and contents and its error state stay its own,
         * also with one buffer mapped by the program while another is drawn from, and one
         * deleted after. */
        GLuint b[3];
        GLint v = 0;
        glGenBuffers(3, b);
        glBindBuffer(GL_ARRAY_BUFFER, b[0]);
        glBufferData(GL_ARRAY_BUFFER, sizeof nrm, nrm, GL_STATIC_DRAW);
        glBindBuffer(GL_ARRAY_BUFFER, b[1]);
        glBufferData(GL_ARRAY_BUFFER, sizeof nrm, nrm, GL_DYNAMIC_DRAW);
        glBindBuffer(GL_ARRAY_BUFFER, 0);
        glEnableClientState(GL_VERTEX_ARRAY);
        glEnableClientState(GL_NORMAL_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, tri); /* positions from client memory */
        glBindBuffer(GL_ARRAY_BUFFER, b[2]); /* the program's own binding, never drawn from */
        for (int k = 0; k < 2; k++) {
            glBindBuffer(GL_ARRAY_BUFFER, b[k]);
            glNormalPointer(GL_FLOAT, 0, (const void *)0);
            glBindBuffer(GL_ARRAY_BUFFER, b[2]);
            glDrawArrays(GL_TRIANGLES, 0, 3);
        }
        glGetIntegerv(GL_ARRAY_BUFFER_BINDING, &v);
        printf("array buffer binding after: %s\n", v == (GLint)b[2] ? "the program's" : "changed");
        errors("vbo draws");
        samples("triangle");
        /* b[1] mapped by the program for writing while b[0] is drawn from; then b[1] drawn
         * from while mapped (an error, as stock). */
        glBindBuffer(GL_ARRAY_BUFFER, b[1]);
        float *m = glMapBuffer(GL_ARRAY_BUFFER, GL_WRITE_ONLY);
        glBindBuffer(GL_ARRAY_BUFFER, b[0]);
        glNormalPointer(GL_FLOAT, 0, (const void *)0);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        errors("drawn while another is mapped");
        glBindBuffer(GL_ARRAY_BUFFER, b[1]);
        glNormalPointer(GL_FLOAT, 0, (const void *)0);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        errors("drawn from the mapped one");
        if (m) memcpy(m, nrm, sizeof nrm);
        GLint mapped = 0;
        glGetBufferParameteriv(GL_ARRAY_BUFFER, GL_BUFFER_MAPPED, &mapped);
        printf("still mapped: %d, unmap: %d\n", mapped, (int)glUnmapBuffer(GL_ARRAY_BUFFER));
        float back[9] = {0};
        glGetBufferSubData(GL_ARRAY_BUFFER, 0, sizeof back, back);
        printf("contents kept: %s\n", memcmp(back, nrm, sizeof back) ? "no" : "yes");
        glDeleteBuffers(1, &b[0]);
        glDisableClientState(GL_NORMAL_ARRAY);
        glDisableClientState(GL_VERTEX_ARRAY);
        glBindBuffer(GL_ARRAY_BUFFER, 0);
        lit_draws(list);
        errors("lit draws after");
    } else if (!strcmp(c, "material_run")) {
        static const float cols[3][4] = {{0.9f, 0.2f, 0.1f, 1}, {0.1f, 0.8f, 0.3f, 1}, {0.2f, 0.3f, 0.9f, 1}};
        float m[4];
        for (int run = 0; run < 2; run++) {
            for (int k = 0; k < 300; k++) {
                float x = -1.0f + (k % 100) * 0.02f, y = -0.9f + (k / 100) * 0.02f;
                if (run == 1 && k == 150) {
                    static const GLint half[4] = {0x3fffffff, 0x3fffffff, 0, 0x7fffffff};
                    glMaterialiv(GL_FRONT, GL_DIFFUSE, half); /* not a float call: to the driver */
                } else {
                    glMaterialfv(GL_FRONT, GL_DIFFUSE, cols[(k + run) % 3]);
                }
                glBegin(GL_QUADS);
                glNormal3f(0.0f, 0.0f, 1.0f);
                glVertex2f(x, y);
                glVertex2f(x + 0.005f, y);
                glVertex2f(x + 0.005f, y + 0.005f);
                glVertex2f(x, y + 0.005f);
                glEnd();
                if (run == 1 && k == 200) {
                    glGetMaterialfv(GL_FRONT, GL_DIFFUSE, m);
                    printf("diffuse inside the second run: %.4f %.4f %.4f %.4f\n", m[0], m[1], m[2], m[3]);
                }
            }
            glGetMaterialfv(GL_FRONT, GL_DIFFUSE, m);
            printf("diffuse after run %d: %.4f %.4f %.4f %.4f\n", run, m[0], m[1], m[2], m[3]);
            glGetError();
            glClear(GL_DEPTH_BUFFER_BIT);
            glGetMaterialfv(GL_FRONT, GL_DIFFUSE, m);
            printf("after glGetError and glClear: %.4f %.4f %.4f %.4f\n", m[0], m[1], m[2], m[3]);
        }
        glPushAttrib(GL_LIGHTING_BIT);
        glMaterialfv(GL_FRONT, GL_DIFFUSE, cols[0]);
        glPopAttrib();
        glGetMaterialfv(GL_FRONT, GL_DIFFUSE, m);
        printf("after a pushed and popped one: %.4f %.4f %.4f %.4f\n", m[0], m[1], m[2], m[3]);
        errors("material runs");
        /* The material as fixed function lights it: celgl passes glRectf through. */
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glNormal3f(0.0f, 0.0f, 1.0f);
        glRectf(-1.0f, -1.0f, 1.0f, 1.0f);
        glFinish();
        const unsigned char *px = fb + (32 * W + 32) * 4;
        printf("a lit glRectf: %d %d %d\n", px[0], px[1], px[2]);
        lit_draws(list);
        errors("lit draws after");
    } else {
        fprintf(stderr, "unknown case %s\n", c);
        return 2;
    }
    OSMesaDestroyContext(ctx);
    return 0;
}
