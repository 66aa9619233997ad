/* Mesa 22.3 crashes (a null pointer) at the glEndList of a display list that calls a list
 * that does not exist, when the list replays through its loopback: stock, with no celgl.
 *
 * A vertex attribute first given after a vertex of the list's vertex store (here the texture
 * coordinate after the first glVertex) makes Mesa replay the list through its loopback; at
 * glEndList it then follows every list the list calls, however deep, to mark theirs too
 * (replace_op_vertex_list_recursively in src/mesa/main/dlist.c), and a name without a list
 * is a null pointer there. GL lets a list call a list defined later.
 *
 *   gcc -O1 fuzz/mesa/loopback-list-calls-missing-list.c -o /tmp/lb -lOSMesa
 *   /tmp/lb 1     # Segmentation fault
 *   /tmp/lb 0     # done (the texture coordinate before the first vertex: no loopback)
 */
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv) {
    int after = argc > 1 ? atoi(argv[1]) : 1;
    OSMesaContext c = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, NULL);
    static unsigned char buf[32 * 32 * 4];
    if (!c || !OSMesaMakeCurrent(c, buf, GL_UNSIGNED_BYTE, 32, 32))
        return 1;
    glNewList(1, GL_COMPILE);
    glBegin(GL_LINE_STRIP);
    if (!after)
        glTexCoord1f(0.5f);
    glVertex2f(0, 0);
    if (after)
        glTexCoord1f(0.5f);
    glVertex2f(1, 1);
    glEnd();
    glCallList(7); /* no list 7 */
    glEndList();
    glCallList(1);
    glFinish();
    printf("done\n");
    return 0;
}
