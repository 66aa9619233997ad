/*
 * own_shader.c - a GL 2 program with lighting enabled that draws a sphere (immediate mode,
 * then a display list, then client arrays) with a GLSL program of its own bound. celgl must
 * leave every one of those draws exactly as the driver draws them. Knows nothing of celgl.
 * OWN_SHADER_UNLIT=1: the same with GL_LIGHTING off (the shader lights it: hypertorus, klein).
 *   gcc own_shader.c -o own_shader -lOSMesa -lm
 *   own_shader W H OUT.rgba
 */
#define GL_GLEXT_PROTOTYPES
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static const char *VS = "#version 120\nvarying vec3 n;\nvoid main(){ n = gl_NormalMatrix * gl_Normal; gl_Position = ftransform(); }\n";
static const char *FS = "#version 120\nvarying vec3 n;\nvoid main(){ gl_FragColor = vec4(0.5 + 0.5 * normalize(n), 1.0); }\n";

static GLuint compile(GLenum type, const char *src)
{
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, NULL);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) { fprintf(stderr, "shader compile failed\n"); exit(3); }
    return s;
}

#define LAT 16
#define LON 32
static float verts[LAT * LON * 6 * 3];

static void build(void)
{
    int k = 0;
    for (int i = 0; i < LAT; i++)
        for (int j = 0; j < LON; j++) {
            int idx[6][2] = {{i, j}, {i + 1, j}, {i + 1, j + 1}, {i, j}, {i + 1, j + 1}, {i, j + 1}};
            for (int v = 0; v < 6; v++) {
                double th = M_PI * idx[v][0] / LAT, ph = 2 * M_PI * idx[v][1] / LON;
                verts[k++] = (float)(sin(th) * cos(ph));
                verts[k++] = (float)cos(th);
                verts[k++] = (float)(sin(th) * sin(ph));
            }
        }
}

int main(int argc, char **argv)
{
    if (argc != 4) return 2;
    int w = atoi(argv[1]), h = atoi(argv[2]);
    unsigned char *buf = calloc((size_t)w * h, 4);
    OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    if (!ctx || !OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, w, h)) return 3;
    build();
    GLuint p = glCreateProgram();
    glAttachShader(p, compile(GL_VERTEX_SHADER, VS));
    glAttachShader(p, compile(GL_FRAGMENT_SHADER, FS));
    glLinkProgram(p);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    if (!getenv("OWN_SHADER_UNLIT"))
        glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glMatrixMode(GL_PROJECTION);
    glOrtho(-3.6, 3.6, -1.2, 1.2, -10, 10);
    glMatrixMode(GL_MODELVIEW);
    glUseProgram(p);
    GLuint list = glGenLists(1);
    glNewList(list, GL_COMPILE);
    glBegin(GL_TRIANGLES);
    for (int i = 0; i < LAT * LON * 6; i++) { glNormal3fv(&verts[3 * i]); glVertex3fv(&verts[3 * i]); }
    glEnd();
    glEndList();
    glTranslatef(-2.4f, 0, 0);
    glBegin(GL_TRIANGLES);
    for (int i = 0; i < LAT * LON * 6; i++) { glNormal3fv(&verts[3 * i]); glVertex3fv(&verts[3 * i]); }
    glEnd();
    glTranslatef(2.4f, 0, 0);
    glCallList(list);
    glTranslatef(2.4f, 0, 0);
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, verts);
    glNormalPointer(GL_FLOAT, 0, verts);
    glDrawArrays(GL_TRIANGLES, 0, LAT * LON * 6);
    glFinish();
    if (glGetError() != GL_NO_ERROR) return 5;
    FILE *f = fopen(argv[3], "wb");
    if (!f || fwrite(buf, 4, (size_t)w * h, f) != (size_t)w * h) return 4;
    fclose(f);
    return 0;
}
