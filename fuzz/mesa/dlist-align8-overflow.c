/* Mesa 22.3's display-list allocator writes 4 bytes past a list block, stock, with no celgl.
 *
 * dlist_alloc (src/mesa/main/dlist.c) pads an 8-byte-aligned instruction (a vertex list) to an
 * even node when the block's next free node is odd, and only then tests whether the
 * instruction and a continuation (1 opcode node and a 2-node pointer) fit in the 256-node
 * block with `>`. An instruction that ends at node 253 passes that test; the next aligned one
 * pads to 254, finds no room, and writes the continuation's pointer into nodes 255 and 256:
 * the last 4 bytes of its 8 lie past the 1024-byte block. (A later Mesa tests `>=`.)
 *
 * Here: glRotatef (5 nodes) and 124 glCallList (2 each) end at node 253; the triangle's vertex
 * list, made at glEndList, is the aligned instruction.
 *
 *   gcc -O1 fuzz/mesa/dlist-align8-overflow.c -o /tmp/pad -lOSMesa
 *   valgrind /tmp/pad 124      # Invalid write of size 8, 1,020 bytes inside a block of 1,024
 *   valgrind /tmp/pad 123      # clean
 *   LD_PRELOAD=/lib/x86_64-linux-gnu/libc_malloc_debug.so.0 MALLOC_CHECK_=3 /tmp/pad 124
 *                              # free(): invalid pointer, at glDeleteLists
 *
 * With glibc's ordinary malloc the bytes land in the block's usable slack (malloc_usable_size
 * of 1024 bytes is 1032), so nothing is corrupted; an allocator without slack would have the
 * next object's first 4 bytes overwritten.
 */
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv) {
    int calls = argc > 1 ? atoi(argv[1]) : 124;
    OSMesaContext c = OSMesaCreateContextExt(OSMESA_RGBA, 16, 0, 0, NULL);
    static unsigned char buf[64 * 64 * 4];
    if (!c || !OSMesaMakeCurrent(c, buf, GL_UNSIGNED_BYTE, 64, 64))
        return 1;
    glNewList(1, GL_COMPILE);
    glRotatef(1, 0, 0, 1);
    for (int i = 0; i < calls; i++)
        glCallList(2);
    glBegin(GL_TRIANGLES);
    glVertex2f(0, 0);
    glVertex2f(1, 0);
    glVertex2f(0, 1);
    glEnd();
    glEndList();
    glCallList(1);
    glDeleteLists(1, 1);
    glFinish();
    printf("done %d\n", calls);
    return 0;
}
