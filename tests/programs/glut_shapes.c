/*
 * glut_shapes.c - an ordinary freeglut program: lit glutSolid* shapes (freeglut draws them
 * from vertex arrays), redrawn continuously. Used by celgl's Xvfb tests; knows nothing of celgl.
 *   gcc glut_shapes.c -o glut_shapes -lglut -lGLU -lGL -lm
 */
#include <GL/freeglut.h>

static void display(void)
{
    static const GLfloat pos[4] = {1.0f, 1.0f, 1.0f, 0.0f};
    static const GLfloat red[4] = {0.9f, 0.2f, 0.2f, 1.0f};
    static const GLfloat green[4] = {0.2f, 0.8f, 0.3f, 1.0f};
    static const GLfloat blue[4] = {0.3f, 0.4f, 1.0f, 1.0f};
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glEnable(GL_NORMALIZE);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(-2, 2, -2, 2, -10, 10);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    glLightfv(GL_LIGHT0, GL_POSITION, pos);
    glPushMatrix();
    glTranslatef(-1.0f, 1.0f, 0.0f);
    glMaterialfv(GL_FRONT, GL_AMBIENT_AND_DIFFUSE, red);
    glutSolidSphere(0.8, 32, 16);
    glPopMatrix();
    glPushMatrix();
    glTranslatef(1.0f, 1.0f, 0.0f);
    glRotatef(30.0f, 1.0f, 0.0f, 0.0f);
    glMaterialfv(GL_FRONT, GL_AMBIENT_AND_DIFFUSE, green);
    glutSolidTorus(0.3, 0.6, 24, 32);
    glPopMatrix();
    glPushMatrix();
    glTranslatef(0.0f, -1.0f, 0.0f);
    glMaterialfv(GL_FRONT, GL_AMBIENT_AND_DIFFUSE, blue);
    glutSolidTeapot(0.7);
    glPopMatrix();
    glutSwapBuffers();
    glutPostRedisplay();
}

int main(int argc, char **argv)
{
    glutInit(&argc, argv);
    glutInitDisplayMode(GLUT_RGBA | GLUT_DOUBLE | GLUT_DEPTH);
    glutInitWindowSize(300, 300);
    glutCreateWindow("glut_shapes");
    glutDisplayFunc(display);
    glutMainLoop();
    return 0;
}
