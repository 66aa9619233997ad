/* kept CASE FIRST OUT.rgba: after a lit display list on the left half (FIRST=1; celgl shades it
 * with its toon program, and keeps the program bound for the next draw), CASE on the right
 * half, then the 64x32 OSMesa buffer's raw RGBA (row 0 at the bottom) to OUT. The right half
 * must come out as if the list had not been drawn before it:
 * With KEPT_CLEAR set, glClear(depth), glFlush, glFinish, glViewport, glScissor and glGetError
 * come between the list and CASE (calls after which celgl keeps its program bound).
 *   rect        a lit glRectf (a call celgl passes through)
 *   list_unlit  glCallList of a list that turns lighting off inside itself and draws
 *   arrays_unlit  glDisable(GL_LIGHTING), glDrawArrays, glEnable(GL_LIGHTING)
 *   immediate   a lit glBegin/glEnd quad (celgl's split path: fixed function)
 *   translated  glTranslatef, then the lit list again (the kept program is reused)
 *   long        a lit GL_TRIANGLE_STRIP of 600 vertices, twice over the same place (under
 *               mode=auto celgl splits the first, and gives the second, after a long one,
 *               to its toon program)
 *   long_material  the same two strips, each begun with the diffuse (0.8, 0.4, 0.2) and
 *               switched to (0.2, 0.8, 0.4) by a glMaterial halfway along it, between its
 *               glBegin and glEnd
 *   gcc kept.c -o kept -lOSMesa
 */
#include <GL/gl.h>
#include <GL/osmesa.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

static void quad(float x0, float x1)
{
    glBegin(GL_QUADS);
    glNormal3f(0.0f, 0.6f, 0.8f);
    glVertex2f(x0, -0.8f);
    glNormal3f(0.6f, 0.0f, 0.8f);
    glVertex2f(x1, -0.8f);
    glNormal3f(0.0f, -0.3f, 0.95f);
    glVertex2f(x1, 0.8f);
    glNormal3f(-0.5f, 0.0f, 0.86f);
    glVertex2f(x0, 0.8f);
    glEnd();
}

int main(int argc, char **argv)
{
    enum { W = 64, H = 32 };
    if (argc != 4)
        return 2;
    const char *c = argv[1];
    unsigned char *buf = calloc(W * H, 4);
    OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 16, 0, 0, NULL);
    if (!buf || !ctx || !OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, W, H))
        return 1;
    GLfloat dir[] = {0.0f, 0.3f, 1.0f, 0.0f};
    GLfloat diffuse[] = {0.8f, 0.4f, 0.2f, 1.0f};
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glLightfv(GL_LIGHT0, GL_POSITION, dir);
    glMaterialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, diffuse);
    glNewList(1, GL_COMPILE);
    quad(-0.95f, -0.05f);
    glEndList();
    glNewList(2, GL_COMPILE);
    glDisable(GL_LIGHTING);
    glColor3f(0.3f, 0.6f, 0.9f);
    quad(0.05f, 0.95f);
    glEnable(GL_LIGHTING);
    glEndList();
    if (atoi(argv[2]))
        glCallList(1);
    if (getenv("KEPT_CLEAR")) {
        /* Calls that keep celgl's program bound (they neither observe nor are shaded by it). */
        glClear(GL_DEPTH_BUFFER_BIT);
        glFlush();
        glFinish();
        glViewport(0, 0, W, H);
        glScissor(0, 0, W, H);
        if (glGetError() != GL_NO_ERROR) {
            fprintf(stderr, "kept: a GL error before the case\n");
            return 1;
        }
    }
    if (!strcmp(c, "rect")) {
        glNormal3f(0.0f, 0.6f, 0.8f);
        glRectf(0.05f, -0.8f, 0.95f, 0.8f);
    } else if (!strcmp(c, "list_unlit")) {
        glCallList(2);
    } else if (!strcmp(c, "arrays_unlit")) {
        GLfloat v[] = {0.05f, -0.8f, 0.95f, -0.8f, 0.95f, 0.8f, 0.05f, 0.8f};
        glDisable(GL_LIGHTING);
        glColor3f(0.3f, 0.6f, 0.9f);
        glEnableClientState(GL_VERTEX_ARRAY);
        glVertexPointer(2, GL_FLOAT, 0, v);
        glDrawArrays(GL_QUADS, 0, 4);
        glDisableClientState(GL_VERTEX_ARRAY);
        glEnable(GL_LIGHTING);
    } else if (!strcmp(c, "immediate")) {
        quad(0.05f, 0.95f);
    } else if (!strcmp(c, "long") || !strcmp(c, "long_material")) {
        int material = !strcmp(c, "long_material");
        GLfloat green[] = {0.2f, 0.8f, 0.4f, 1.0f};
        for (int k = 0; k < 2; k++) {
            glMaterialfv(GL_FRONT, GL_DIFFUSE, diffuse);
            glBegin(GL_TRIANGLE_STRIP);
            for (int i = 0; i < 300; i++) {
                if (material && i == 150)
                    glMaterialfv(GL_FRONT, GL_DIFFUSE, green);
                float x = 0.05f + 0.9f * i / 299.0f, a = -1.2f + 2.4f * i / 299.0f;
                glNormal3f(sinf(a), 0.0f, cosf(a));
                glVertex2f(x, -0.8f);
                glVertex2f(x, 0.8f);
            }
            glEnd();
        }
    } else if (!strcmp(c, "translated")) {
        glTranslatef(1.0f, 0.0f, 0.0f);
        glCallList(1);
    } else {
        return 2;
    }
    glFinish();
    if (glGetError() != GL_NO_ERROR)
        return 1;
    FILE *f = fopen(argv[3], "wb");
    if (!f || fwrite(buf, 1, W * H * 4, f) != (size_t)W * H * 4 || fclose(f))
        return 1;
    OSMesaDestroyContext(ctx);
    return 0;
}
