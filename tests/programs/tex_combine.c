/* tex_combine HOW UNITS [U:PNAME=VALUE ...]: a lit quad textured on several units in an OSMesa
 * RGBA buffer; prints the centre pixel "R G B A".
 *
 * HOW: immediate, list or arrays. UNITS: the units that get their texture and GL_TEXTURE_2D
 * enabled, as digits (e.g. 0125). Each unit u has a 1x1 texture (NEAREST, complete) of
 *   u0 RGBA (0.6, 0.3, 0.9, 0.5)      u1 RGBA (0.2, 0.8, 0.4, 0.7)
 *   u2 LUMINANCE_ALPHA (0.35, 0.45)   u5 RGBA (0.9, 0.1, 0.5, 0.25)
 *   u6 RGB (0.15, 0.55, 0.75)         (others: RGBA (0.5, 0.5, 0.5, 0.5))
 * and GL_TEXTURE_ENV_COLOR (0.1 + 0.1u, 0.5, 0.9 - 0.1u, 0.3 + 0.05u). Then each argument
 * U:PNAME=VALUE is glTexEnvi(GL_TEXTURE_ENV, PNAME, VALUE) on unit U (glTexEnvf for the
 * scales), names without GL_ (e.g. 1:COMBINE_RGB=INTERPOLATE, 0:SRC1_RGB=TEXTURE5,
 * 2:RGB_SCALE=2). The quad's normal (0, 0.6, 0.8) against the light direction (0, 0, 1)
 * gives L.n = 0.8; material diffuse (0.8, 0.4, 0.2, 0.75), GL's default ambient terms; no
 * blending, so the buffer holds the fragment's alpha.
 *   gcc tex_combine.c -o tex_combine -lOSMesa
 */
#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const struct { const char *name; GLenum e; } names[] = {
    {"TEXTURE_ENV_MODE", GL_TEXTURE_ENV_MODE}, {"COMBINE_RGB", GL_COMBINE_RGB},
    {"COMBINE_ALPHA", GL_COMBINE_ALPHA}, {"SRC0_RGB", GL_SRC0_RGB}, {"SRC1_RGB", GL_SRC1_RGB},
    {"SRC2_RGB", GL_SRC2_RGB}, {"SRC0_ALPHA", GL_SRC0_ALPHA}, {"SRC1_ALPHA", GL_SRC1_ALPHA},
    {"SRC2_ALPHA", GL_SRC2_ALPHA}, {"OPERAND0_RGB", GL_OPERAND0_RGB}, {"OPERAND1_RGB", GL_OPERAND1_RGB},
    {"OPERAND2_RGB", GL_OPERAND2_RGB}, {"OPERAND0_ALPHA", GL_OPERAND0_ALPHA},
    {"OPERAND1_ALPHA", GL_OPERAND1_ALPHA}, {"OPERAND2_ALPHA", GL_OPERAND2_ALPHA},
    {"RGB_SCALE", GL_RGB_SCALE}, {"ALPHA_SCALE", GL_ALPHA_SCALE}, {"COMBINE", GL_COMBINE},
    {"MODULATE", GL_MODULATE}, {"REPLACE", GL_REPLACE}, {"DECAL", GL_DECAL}, {"ADD", GL_ADD},
    {"BLEND", GL_BLEND}, {"ADD_SIGNED", GL_ADD_SIGNED}, {"INTERPOLATE", GL_INTERPOLATE},
    {"SUBTRACT", GL_SUBTRACT}, {"DOT3_RGB", GL_DOT3_RGB}, {"DOT3_RGBA", GL_DOT3_RGBA},
    {"TEXTURE", GL_TEXTURE}, {"CONSTANT", GL_CONSTANT}, {"PRIMARY_COLOR", GL_PRIMARY_COLOR},
    {"PREVIOUS", GL_PREVIOUS}, {"SRC_COLOR", GL_SRC_COLOR}, {"ONE_MINUS_SRC_COLOR", GL_ONE_MINUS_SRC_COLOR},
    {"SRC_ALPHA", GL_SRC_ALPHA}, {"ONE_MINUS_SRC_ALPHA", GL_ONE_MINUS_SRC_ALPHA},
    {"TEXTURE0", GL_TEXTURE0}, {"TEXTURE1", GL_TEXTURE1}, {"TEXTURE2", GL_TEXTURE2},
    {"TEXTURE3", GL_TEXTURE3}, {"TEXTURE4", GL_TEXTURE4}, {"TEXTURE5", GL_TEXTURE5},
    {"TEXTURE6", GL_TEXTURE6}, {"TEXTURE7", GL_TEXTURE7}, {"ZERO", GL_ZERO}, {"ONE", GL_ONE},
    {"MODULATE_ADD_ATI", 0x8744}, {"MODULATE_SIGNED_ADD_ATI", 0x8745}, {"MODULATE_SUBTRACT_ATI", 0x8746},
    {"DOT3_RGB_EXT", 0x8740}, {"DOT3_RGBA_EXT", 0x8741},
    /* NV_texture_env_combine4 */
    {"COMBINE4_NV", 0x8503}, {"SOURCE3_RGB_NV", 0x8583}, {"SOURCE3_ALPHA_NV", 0x858B},
    {"OPERAND3_RGB_NV", 0x8593}, {"OPERAND3_ALPHA_NV", 0x859B},
};

static int lookup(const char *s, GLenum *e)
{
    for (unsigned i = 0; i < sizeof names / sizeof *names; i++)
        if (!strcmp(s, names[i].name)) {
            *e = names[i].e;
            return 1;
        }
    return 0;
}

static int units[8], nunits;

static void quad(void)
{
    static const float xy[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    glBegin(GL_QUADS);
    glNormal3f(0.0f, 0.6f, 0.8f);
    for (int v = 0; v < 4; v++) {
        for (int k = 0; k < nunits; k++)
            glMultiTexCoord2f(GL_TEXTURE0 + units[k], 0.5f, 0.5f);
        glVertex2f(xy[v][0], xy[v][1]);
    }
    glEnd();
}

static void arrays(void)
{
    static const float xy[] = {-1, -1, 1, -1, 1, 1, -1, 1};
    static const float n[] = {0, 0.6f, 0.8f, 0, 0.6f, 0.8f, 0, 0.6f, 0.8f, 0, 0.6f, 0.8f};
    static const float st[] = {0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f};
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(2, GL_FLOAT, 0, xy);
    glNormalPointer(GL_FLOAT, 0, n);
    for (int k = 0; k < nunits; k++) {
        glClientActiveTexture(GL_TEXTURE0 + units[k]);
        glEnableClientState(GL_TEXTURE_COORD_ARRAY);
        glTexCoordPointer(2, GL_FLOAT, 0, st);
    }
    glDrawArrays(GL_QUADS, 0, 4);
}

int main(int argc, char **argv)
{
    enum { W = 16, H = 16 };
    if (argc < 3)
        return 2;
    const char *how = argv[1];
    for (const char *p = argv[2]; *p; p++) {
        if (*p < '0' || *p > '7' || nunits == 8)
            return 2;
        units[nunits++] = *p - '0';
    }
    unsigned char *buf = calloc(W * H, 4);
    OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 16, 0, 0, NULL);
    if (!buf || !ctx || !OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, W, H))
        return 1;
    for (int k = 0; k < nunits; k++) {
        int u = units[k];
        GLfloat texel[4] = {0.5f, 0.5f, 0.5f, 0.5f};
        GLenum fmt = GL_RGBA;
        static const GLfloat t0[4] = {0.6f, 0.3f, 0.9f, 0.5f}, t1[4] = {0.2f, 0.8f, 0.4f, 0.7f},
                             t2[4] = {0.35f, 0.0f, 0.0f, 0.45f}, t5[4] = {0.9f, 0.1f, 0.5f, 0.25f},
                             t6[4] = {0.15f, 0.55f, 0.75f, 1.0f};
        const GLfloat *t = u == 0 ? t0 : u == 1 ? t1 : u == 2 ? t2 : u == 5 ? t5 : u == 6 ? t6 : NULL;
        if (t)
            memcpy(texel, t, sizeof texel);
        if (u == 2)
            fmt = GL_LUMINANCE_ALPHA;
        if (u == 6)
            fmt = GL_RGB;
        GLfloat envcolor[4] = {0.1f + 0.1f * u, 0.5f, 0.9f - 0.1f * u, 0.3f + 0.05f * u};
        glActiveTexture(GL_TEXTURE0 + u);
        GLuint tex;
        glGenTextures(1, &tex);
        glBindTexture(GL_TEXTURE_2D, tex);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        if (u == 2) {
            GLfloat la[2] = {texel[0], texel[3]};
            glTexImage2D(GL_TEXTURE_2D, 0, fmt, 1, 1, 0, GL_LUMINANCE_ALPHA, GL_FLOAT, la);
        } else {
            glTexImage2D(GL_TEXTURE_2D, 0, fmt, 1, 1, 0, GL_RGBA, GL_FLOAT, texel);
        }
        glTexEnvfv(GL_TEXTURE_ENV, GL_TEXTURE_ENV_COLOR, envcolor);
        glEnable(GL_TEXTURE_2D);
    }
    for (int i = 3; i < argc; i++) {
        char unit, pname[64], value[64];
        GLenum p, v;
        if (sscanf(argv[i], "%c:%63[A-Z0-9_]=%63s", &unit, pname, value) != 3 || unit < '0' || unit > '7')
            return 2;
        glActiveTexture(GL_TEXTURE0 + (unit - '0'));
        if (!lookup(pname, &p))
            return 2;
        if (p == GL_RGB_SCALE || p == GL_ALPHA_SCALE)
            glTexEnvf(GL_TEXTURE_ENV, p, (GLfloat)atof(value));
        else if (lookup(value, &v))
            glTexEnvi(GL_TEXTURE_ENV, p, (GLint)v);
        else
            return 2;
    }
    /* TEX_COMBINE_REJECTED=1: parameters the driver rejects (an extension it lacks) are
     * expected; their errors are taken here, any later one still fails. */
    if (getenv("TEX_COMBINE_REJECTED"))
        while (glGetError() != GL_NO_ERROR)
            ;
    glActiveTexture(GL_TEXTURE0);
    GLfloat dir[] = {0.0f, 0.0f, 1.0f, 0.0f};
    GLfloat diffuse[] = {0.8f, 0.4f, 0.2f, 0.75f};
    glClearColor(0, 0, 0, 0);
    glClear(GL_COLOR_BUFFER_BIT);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glLightfv(GL_LIGHT0, GL_POSITION, dir);
    glMaterialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, diffuse);
    if (!strcmp(how, "list")) {
        glNewList(1, GL_COMPILE);
        quad();
        glEndList();
        glCallList(1);
    } else if (!strcmp(how, "immediate")) {
        quad();
    } else if (!strcmp(how, "arrays")) {
        arrays();
    } else {
        return 2;
    }
    glFinish();
    GLenum err = glGetError();
    if (err != GL_NO_ERROR) {
        fprintf(stderr, "GL error 0x%x\n", err);
        return 1;
    }
    unsigned char *p = buf + ((H / 2) * W + W / 2) * 4;
    printf("%d %d %d %d\n", p[0], p[1], p[2], p[3]);
    OSMesaDestroyContext(ctx);
    return 0;
}
