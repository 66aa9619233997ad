/* Mesa 22.3 reads past a heap block when it executes a display list whose compile ended
 * inside glBegin/glEnd after a vertex and a later attribute, stock, with no celgl.
 *
 *   gcc -O1 fuzz/mesa/list-ended-inside-primitive.c -o /tmp/op -lOSMesa
 *   valgrind /tmp/op           # Invalid read of size 2, at glCallList
 *
 * A program that compiles such a list with GL_COMPILE_AND_EXECUTE and never calls it again
 * does not reach the read; celgl compiles a GL_COMPILE_AND_EXECUTE list and calls it at
 * glEndList (so that its first execution is shaded), which is where the fuzz input
 * invalid-read-list-ended-inside-primitive reaches it.
 */
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <stdio.h>

int main(void) {
    OSMesaContext c = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, NULL);
    static unsigned char buf[32 * 32 * 4];
    if (!c || !OSMesaMakeCurrent(c, buf, GL_UNSIGNED_BYTE, 32, 32))
        return 1;
    glNewList(1, GL_COMPILE);
    glBegin(GL_TRIANGLES);
    glVertex2f(0.5f, 0.5f);
    glTexCoord3f(1, 0, 0);
    glEndList();
    glCallList(1);
    glFinish();
    glDeleteLists(1, 1);
    printf("done\n");
    return 0;
}
