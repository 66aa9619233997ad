/* egl_release: an EGL program (Mesa's surfaceless platform, a 64x64 pbuffer) that draws a run of
 * 301 small lit quads, each after a glMaterialfv of its diffuse, calls eglReleaseThread, makes
 * the same context current again and prints the diffuse the driver gives back (the last one).
 *   gcc egl_release.c -o egl_release -lEGL -lGL
 */
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <stdio.h>
int main(void)
{
    PFNEGLGETPLATFORMDISPLAYEXTPROC get = (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    EGLDisplay d = get ? get(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL) : EGL_NO_DISPLAY;
    if (d == EGL_NO_DISPLAY || !eglInitialize(d, NULL, NULL)) { fprintf(stderr, "no display\n"); return 2; }
    eglBindAPI(EGL_OPENGL_API);
    EGLint ca[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_RED_SIZE, 8, EGL_DEPTH_SIZE, 16, EGL_NONE};
    EGLConfig cfg; EGLint n = 0;
    if (!eglChooseConfig(d, ca, &cfg, 1, &n) || n < 1) { fprintf(stderr, "no config\n"); return 2; }
    EGLint pa[] = {EGL_WIDTH, 64, EGL_HEIGHT, 64, EGL_NONE};
    EGLSurface s = eglCreatePbufferSurface(d, cfg, pa);
    EGLContext c = eglCreateContext(d, cfg, EGL_NO_CONTEXT, NULL);
    if (s == EGL_NO_SURFACE || c == EGL_NO_CONTEXT || !eglMakeCurrent(d, s, s, c)) { fprintf(stderr, "no context\n"); return 2; }
    glEnable(GL_LIGHTING); glEnable(GL_LIGHT0); glEnable(GL_DEPTH_TEST);
    static const float cols[3][4] = {{0.9f, 0.2f, 0.1f, 1}, {0.1f, 0.8f, 0.3f, 1}, {0.2f, 0.3f, 0.9f, 1}};
    for (int k = 0; k < 301; k++) {
        float x = -1.0f + (k % 100) * 0.02f, y = -0.9f + (k / 100) * 0.02f;
        glMaterialfv(GL_FRONT, GL_DIFFUSE, cols[k % 3]);
        glBegin(GL_QUADS);
        glNormal3f(0.0f, 0.0f, 1.0f);
        glVertex2f(x, y); glVertex2f(x + 0.005f, y); glVertex2f(x + 0.005f, y + 0.005f); glVertex2f(x, y + 0.005f);
        glEnd();
    }
    eglReleaseThread();
    if (!eglMakeCurrent(d, s, s, c)) { fprintf(stderr, "not current again\n"); return 2; }
    float m[4];
    glGetMaterialfv(GL_FRONT, GL_DIFFUSE, m);
    printf("diffuse after eglReleaseThread: %.4f %.4f %.4f %.4f\n", m[0], m[1], m[2], m[3]);
    eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglTerminate(d);
    return 0;
}
