/* tex_formats FORMAT ENV HOW: a lit, textured quad in an OSMesa RGBA buffer; prints the centre
 * pixel "R G B A". The texture is 1x1 (NEAREST, complete) of base format FORMAT (alpha,
 * luminance, luminance_alpha, intensity, rgb, rgba) with texel components
 * R = 0.6, G = 0.3, B = 0.9, A = 0.5 (luminance and intensity take R = 0.6), combined under
 * texture environment ENV (modulate, replace, decal, blend, add; GL_TEXTURE_ENV_COLOR
 * (0.2, 0.4, 0.6, 0.7)). HOW: immediate or list. The quad's normal (0, 0.6, 0.8) against the
 * light direction (0, 0, 1) gives L.n = 0.8; material diffuse (0.8, 0.4, 0.2, 0.75), GL's
 * default ambient terms; no blending, so the buffer holds the fragment's alpha.
 *   gcc tex_formats.c -o tex_formats -lOSMesa
 */
#include <GL/gl.h>
#include <GL/osmesa.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const struct { const char *name; GLenum e; } formats[] = {
    {"alpha", GL_ALPHA}, {"luminance", GL_LUMINANCE}, {"luminance_alpha", GL_LUMINANCE_ALPHA},
    {"intensity", GL_INTENSITY}, {"rgb", GL_RGB}, {"rgba", GL_RGBA},
};
static const struct { const char *name; GLenum e; } envs[] = {
    {"modulate", GL_MODULATE}, {"replace", GL_REPLACE}, {"decal", GL_DECAL}, {"blend", GL_BLEND}, {"add", GL_ADD},
};

static void quad(void)
{
    glBegin(GL_QUADS);
    glNormal3f(0.0f, 0.6f, 0.8f);
    glTexCoord2f(0.5f, 0.5f);
    glVertex2f(-1, -1);
    glVertex2f(1, -1);
    glVertex2f(1, 1);
    glVertex2f(-1, 1);
    glEnd();
}

int main(int argc, char **argv)
{
    enum { W = 16, H = 16 };
    if (argc != 4)
        return 2;
    GLenum fmt = 0, env = 0;
    for (unsigned i = 0; i < sizeof formats / sizeof *formats; i++)
        if (!strcmp(argv[1], formats[i].name)) fmt = formats[i].e;
    for (unsigned i = 0; i < sizeof envs / sizeof *envs; i++)
        if (!strcmp(argv[2], envs[i].name)) env = envs[i].e;
    int list = !strcmp(argv[3], "list");
    if (!fmt || !env || (!list && strcmp(argv[3], "immediate")))
        return 2;
    unsigned char *buf = calloc(W * H, 4);
    OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 16, 0, 0, NULL);
    if (!buf || !ctx || !OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, W, H))
        return 1;
    GLfloat texel[4] = {0.6f, 0.3f, 0.9f, 0.5f};
    GLfloat envcolor[4] = {0.2f, 0.4f, 0.6f, 0.7f};
    GLuint tex;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexImage2D(GL_TEXTURE_2D, 0, fmt, 1, 1, 0, GL_RGBA, GL_FLOAT, texel);
    glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, env);
    glTexEnvfv(GL_TEXTURE_ENV, GL_TEXTURE_ENV_COLOR, envcolor);
    glEnable(GL_TEXTURE_2D);
    GLfloat dir[] = {0.0f, 0.0f, 1.0f, 0.0f};
    GLfloat diffuse[] = {0.8f, 0.4f, 0.2f, 0.75f};
    glClearColor(0, 0, 0, 0);
    glClear(GL_COLOR_BUFFER_BIT);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glLightfv(GL_LIGHT0, GL_POSITION, dir);
    glMaterialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, diffuse);
    if (list) {
        glNewList(1, GL_COMPILE);
        quad();
        glEndList();
        glCallList(1);
    } else {
        quad();
    }
    glFinish();
    if (glGetError() != GL_NO_ERROR)
        return 1;
    unsigned char *p = buf + ((H / 2) * W + W / 2) * 4;
    printf("%d %d %d %d\n", p[0], p[1], p[2], p[3]);
    OSMesaDestroyContext(ctx);
    return 0;
}
