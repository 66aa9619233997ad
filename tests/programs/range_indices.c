/* range_indices CASE [lit_first]: a small OSMesa program that makes lit glDrawRangeElements
 * and glDrawElements calls whose indices fall outside [start, end] and past the end of the
 * arrays (undefined results in GL, but stock Mesa survives them), then prints the GL error,
 * whether its element buffer is still bound, and "done". The test runs it stock and under
 * celgl and requires the same exit status, no signal and the same output.
 *   vbo       positions and normals in a VBO, indices in an element buffer
 *   client    client arrays and client indices (indices past [start, end] only: reading
 *             client memory past the arrays would be the program's own fault)
 *   elements  glDrawElements from an element buffer with indices past the VBO
 * With lit_first, a lit immediate-mode triangle is drawn before the array draws.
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

static const GLfloat pos[4 * 3] = {-1, -1, 0, 1, -1, 0, 0, 1, 0, 1, 1, 0};
static const GLfloat nrm[4 * 3] = {0, 0, 1, 0, 0, 1, 0.5f, 0.5f, 0.7f, 0, 0.6f, 0.8f};

static void lit_triangle(void)
{
    glBegin(GL_TRIANGLES);
    for (int i = 0; i < 3; i++) {
        glNormal3fv(nrm + 3 * i);
        glVertex3fv(pos + 3 * i);
    }
    glEnd();
}

int main(int argc, char **argv)
{
    const char *c = argc > 1 ? argv[1] : "";
    int lit_first = argc > 2 && !strcmp(argv[2], "lit_first");
    OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 16, 0, 0, NULL);
    static unsigned char buf[W * H * 4];
    if (!ctx || !OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, W, H)) return 2;
    GLfloat lpos[4] = {1, 1, 1, 0};
    glLightfv(GL_LIGHT0, GL_POSITION, lpos);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    if (lit_first) lit_triangle();
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    if (!strcmp(c, "vbo") || !strcmp(c, "elements")) {
        GLuint b[2];
        glGenBuffers(2, b);
        glBindBuffer(GL_ARRAY_BUFFER, b[0]);
        glBufferData(GL_ARRAY_BUFFER, sizeof pos + sizeof nrm, NULL, GL_STATIC_DRAW);
        glBufferSubData(GL_ARRAY_BUFFER, 0, sizeof pos, pos);
        glBufferSubData(GL_ARRAY_BUFFER, sizeof pos, sizeof nrm, nrm);
        glVertexPointer(3, GL_FLOAT, 0, (void *)0);
        glNormalPointer(GL_FLOAT, 0, (void *)sizeof pos);
        /* Four vertices; indices far past them and past [start, end] = [0, 2] (glDrawElements
         * gets one past 2^16 too). The buffer holds more indices than the draws read. */
        static const GLuint idx[16] = {0, 1, 2, 1, 3, 2, 0, 33000, 2, 1, 1, 2, 0, 1, 2, 3000000};
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, b[1]);
        glBufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof idx, idx, GL_STATIC_DRAW);
        for (int k = 0; k < 4; k++) {
            if (!strcmp(c, "vbo"))
                glDrawRangeElements(GL_TRIANGLES, 0, 2, 12, GL_UNSIGNED_INT, (void *)0);
            else
                glDrawElements(GL_TRIANGLES, 16, GL_UNSIGNED_INT, (void *)0);
            lit_triangle();
        }
        GLint bound = 0;
        glGetIntegerv(GL_ELEMENT_ARRAY_BUFFER_BINDING, &bound);
        printf("element buffer %s\n", bound == (GLint)b[1] ? "still bound" : "changed");
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
        glBindBuffer(GL_ARRAY_BUFFER, 0);
    } else if (!strcmp(c, "client")) {
        static GLfloat cpos[64 * 3], cnrm[64 * 3];
        for (int i = 0; i < 64 * 3; i++) {
            cpos[i] = pos[i % 12];
            cnrm[i] = nrm[i % 12];
        }
        glVertexPointer(3, GL_FLOAT, 0, cpos);
        glNormalPointer(GL_FLOAT, 0, cnrm);
        static const GLushort idx[12] = {0, 1, 2, 1, 3, 2, 0, 33000, 2, 1, 1, 2};
        for (int k = 0; k < 4; k++) {
            glDrawRangeElements(GL_TRIANGLES, 0, 2, 12, GL_UNSIGNED_SHORT, idx);
            lit_triangle();
        }
    } else {
        fprintf(stderr, "unknown case %s\n", c);
        return 2;
    }
    glFinish();
    printf("error 0x%04x\n", glGetError());
    glDisableClientState(GL_NORMAL_ARRAY);
    glDisableClientState(GL_VERTEX_ARRAY);
    OSMesaDestroyContext(ctx);
    printf("done\n");
    return 0;
}
