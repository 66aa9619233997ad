/*
 * bench.c - an ordinary legacy OpenGL 1.x benchmark program for `celgl bench`.
 *
 * It knows nothing about celgl: it creates an OSMesa RGBA context (24-bit depth), draws
 * FRAMES frames of one named scene, prints each frame's time in nanoseconds on its own line
 * (CLOCK_MONOTONIC around glClear + drawing + glFinish), then after a space the CPU time the
 * process's threads spent in that frame (CLOCK_PROCESS_CPUTIME_ID), and writes the last frame's raw
 * RGBA bytes (W*H*4, bottom row first) to OUT, or nothing if OUT is "-". Lines starting
 * with '#' are facts about the scene (vertices or calls per frame).
 *
 *   gcc -O2 bench.c -o bench -lOSMesa -lm
 *   bench SCENE W H FRAMES OUT.rgba
 *
 * Lighting (every lit scene): GL_LIGHT0 directional at (1,1,1,0) given with the modelview
 * identity (or the jitter rotation, see accuracy), ambient 0.1, diffuse 0.8, specular 0;
 * light model ambient 0.2; material ambient (0.3,0.2,0.1), diffuse (0.9,0.5,0.2), alpha 1.
 * Projection glOrtho(-1.2,1.2,-1.2,1.2,-10,10); depth test on (GL_LESS unless said); clear
 * colour (0,0,0,0), so background pixels have alpha 0.
 *
 * The sphere (same parameterisation as tests/scenes/scene.c; bench.rs repeats it exactly):
 *   x = sin(theta) cos(phi), y = cos(theta), z = sin(theta) sin(phi),
 *   ring i: theta = pi*i/LAT, slice j: phi = 2pi*j/LON, computed in double, sent as float;
 * each cell (i, j) is two GL_TRIANGLES (a, b, c) (a, c, d) with a = (i, j), b = (i+1, j),
 * c = (i+1, j+1), d = (i, j+1); the pole cells are one triangle (the degenerate one left out).
 * Normals = unit positions.
 *
 * Scenes:
 *   immediate  128x210 sphere (160020 vertices) as glBegin(GL_TRIANGLES), glNormal3f +
 *              glVertex3f per vertex (use W=H=64)
 *   list       the same compiled once into a display list, glCallList per frame
 *   arrays     the same from client-side arrays, glDrawArrays
 *   vbo        the same from a buffer object (one buffer, position = normal), glDrawArrays
 *   unlit      immediate with lighting off (a pass-through cost)
 *   fill       a 4x8 sphere of radius 2 (covers the viewport; normals unit), drawn 8 times
 *              per frame, glDepthFunc(GL_LEQUAL) (use W=H=1024)
 *   materials  20000 small quads (200x100 grid), each in its own glBegin/glEnd, with a
 *              glMaterialfv(GL_FRONT, GL_DIFFUSE) before each (8 colours in turn)
 *              (use W=H=256)
 *   forward    lighting off: 10,000,000 glColor4f calls outside glBegin/glEnd per frame,
 *              then one small triangle; "# calls 10000000" tells ns per call
 *   accuracy   a LAT x LON sphere (env BENCH_LAT, BENCH_LON; default 8 x 16), use W=H=256.
 *              Env BENCH_JITTER=DEG: glRotatef(DEG, 0,1,0) on the modelview *before*
 *              glLightfv, i.e. the camera moves: object and light rotate together, so the
 *              exact image is (nearly) unchanged and any band flip between BENCH_JITTER=0
 *              and a tiny angle is numerical instability in the shading.
 *   longprim   one glBegin/glEnd of BENCH_N vertices (default 1,000,000), glNormal3f +
 *              glVertex3f each, computed on the fly (the program holds none of them):
 *              BENCH_MODE=triangles (default; a 1000-column grid of cells, two triangles
 *              each) or strip (GL_TRIANGLE_STRIP, the grid's rows one after another);
 *              BENCH_TWO_SIDE=1 turns two-sided lighting on
 *   calllists  one glCallLists(BENCH_N, GL_UNSIGNED_INT, names) per frame (default 1,000,000
 *              names), every name the same list: BENCH_LIST=small (default; a glNormal3f and
 *              one lit triangle of a few pixels, the same triangle every time) or empty (a
 *              list with nothing in it)
 *   pertri     a 36x72 sphere (5040 triangles), each triangle in its own glBegin/glEnd, as
 *              xscreensaver's splodesic draws (use W=H=256)
 * Every run ends with "# maxrss_kb N", the process's peak resident memory. Env
 * BENCH_PASSES=N draws the scene N times a frame (default 1).
 */
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/resource.h>

/* Under valgrind's callgrind, each frame's counts are dumped on their own (after the frame's
 * time is taken), so scripts/bench/instructions can take the median frame: a frame in which
 * llvmpipe compiles a shader variant (tens of millions of instructions, once) does not count.
 * Outside valgrind the request is a few instructions that do nothing. */
#if defined(__has_include)
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define FRAME_DONE() CALLGRIND_DUMP_STATS_AT("frame")
#endif
#endif
#ifndef FRAME_DONE
#define FRAME_DONE() ((void)0)
#endif

static int W, H;

static float *g_pos; /* xyz per vertex; normal = position (unit sphere) or pos/R */
static float *g_nrm;
static int g_n;      /* vertices */

static void ring_point(int lat, int lon, int i, int j, double p[3])
{
    double th = M_PI * (double)i / lat;
    double ph = 2.0 * M_PI * (double)(j % lon) / lon;
    if (i == 0) { p[0] = 0; p[1] = 1; p[2] = 0; return; }
    if (i == lat) { p[0] = 0; p[1] = -1; p[2] = 0; return; }
    p[0] = sin(th) * cos(ph);
    p[1] = cos(th);
    p[2] = sin(th) * sin(ph);
}

static void put(int lat, int lon, int i, int j, double r)
{
    double p[3];
    ring_point(lat, lon, i, j, p);
    for (int k = 0; k < 3; k++) {
        g_pos[g_n * 3 + k] = (float)(p[k] * r);
        g_nrm[g_n * 3 + k] = (float)p[k];
    }
    g_n++;
}

/* Builds the triangle list of a LAT x LON sphere of radius r. */
static void build_sphere(int lat, int lon, double r)
{
    int max = lat * lon * 6;
    g_pos = malloc(sizeof(float) * 3 * max);
    g_nrm = malloc(sizeof(float) * 3 * max);
    g_n = 0;
    for (int i = 0; i < lat; i++) {
        for (int j = 0; j < lon; j++) {
            /* a=(i,j) b=(i+1,j) c=(i+1,j+1) d=(i,j+1) */
            if (i != lat - 1) { /* (a,b,c) degenerate at the south pole */
                put(lat, lon, i, j, r); put(lat, lon, i + 1, j, r); put(lat, lon, i + 1, j + 1, r);
            }
            if (i != 0) { /* (a,c,d) degenerate at the north pole */
                put(lat, lon, i, j, r); put(lat, lon, i + 1, j + 1, r); put(lat, lon, i, j + 1, r);
            }
        }
    }
}

static void draw_immediate(void)
{
    const float *p = g_pos, *n = g_nrm;
    glBegin(GL_TRIANGLES);
    for (int v = 0; v < g_n; v++, p += 3, n += 3) {
        glNormal3f(n[0], n[1], n[2]);
        glVertex3f(p[0], p[1], p[2]);
    }
    glEnd();
}

/* pertri: the same triangles, one glBegin/glEnd each (as xscreensaver's splodesic draws) */
/* Scene colormat (or BENCH_COLOR_MATERIAL=1 with pertri): the per-triangle scene under
 * GL_COLOR_MATERIAL (ambient and diffuse), a glColor before each triangle, as many programs
 * colour their primitives. */
static int g_color_material;

static void draw_per_triangle(void)
{
    const float *p = g_pos, *n = g_nrm;
    for (int v = 0; v + 2 < g_n; v += 3) {
        if (g_color_material)
            glColor3f(0.9f, (v & 255) / 255.0f, 0.2f);
        glBegin(GL_TRIANGLES);
        for (int k = 0; k < 3; k++, p += 3, n += 3) {
            glNormal3f(n[0], n[1], n[2]);
            glVertex3f(p[0], p[1], p[2]);
        }
        glEnd();
    }
}

static void lights(void)
{
    const float pos[4] = {1, 1, 1, 0};
    const float la[4] = {0.1f, 0.1f, 0.1f, 1};
    const float ld[4] = {0.8f, 0.8f, 0.8f, 1};
    const float ls[4] = {0, 0, 0, 1};
    const float ma[4] = {0.3f, 0.2f, 0.1f, 1};
    const float md[4] = {0.9f, 0.5f, 0.2f, 1};
    const float gm[4] = {0.2f, 0.2f, 0.2f, 1};
    glLightfv(GL_LIGHT0, GL_POSITION, pos);
    glLightfv(GL_LIGHT0, GL_AMBIENT, la);
    glLightfv(GL_LIGHT0, GL_DIFFUSE, ld);
    glLightfv(GL_LIGHT0, GL_SPECULAR, ls);
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, gm);
    glMaterialfv(GL_FRONT_AND_BACK, GL_AMBIENT, ma);
    glMaterialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, md);
    glEnable(GL_LIGHT0);
    glEnable(GL_LIGHTING);
}

static long long now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (long long)t.tv_sec * 1000000000LL + t.tv_nsec;
}

/* The CPU time of every thread of the process (llvmpipe's rasteriser threads included). */
static long long cpu_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (long long)t.tv_sec * 1000000000LL + t.tv_nsec;
}

static int env_int(const char *name, int def)
{
    const char *s = getenv(name);
    return s && *s ? atoi(s) : def;
}

typedef void (*gen_buffers_t)(GLsizei, GLuint *);
typedef void (*bind_buffer_t)(GLenum, GLuint);
typedef void (*buffer_data_t)(GLenum, GLsizeiptr, const void *, GLenum);

/* materials: the grid */
#define MAT_COLS 200
#define MAT_ROWS 100
static const float MAT_COLORS[8][4] = {
    {0.9f, 0.5f, 0.2f, 1}, {0.2f, 0.6f, 0.9f, 1}, {0.5f, 0.9f, 0.3f, 1}, {0.9f, 0.9f, 0.9f, 1},
    {0.8f, 0.2f, 0.5f, 1}, {0.4f, 0.4f, 0.8f, 1}, {0.7f, 0.7f, 0.1f, 1}, {0.3f, 0.8f, 0.8f, 1},
};

static void draw_materials(void)
{
    float dx = 2.2f / MAT_COLS, dy = 2.2f / MAT_ROWS;
    int k = 0;
    for (int r = 0; r < MAT_ROWS; r++) {
        for (int c = 0; c < MAT_COLS; c++, k++) {
            float x = -1.1f + c * dx, y = -1.1f + r * dy;
            float cx = x + 0.5f * dx, cy = y + 0.5f * dy;
            float nz = 1.0f - 0.4f * (cx * cx + cy * cy);
            float l = sqrtf(cx * cx + cy * cy + nz * nz);
            glMaterialfv(GL_FRONT, GL_DIFFUSE, MAT_COLORS[k & 7]);
            glBegin(GL_QUADS);
            glNormal3f(cx / l, cy / l, nz / l);
            glVertex3f(x, y, 0);
            glVertex3f(x + 0.9f * dx, y, 0);
            glVertex3f(x + 0.9f * dx, y + 0.9f * dy, 0);
            glVertex3f(x, y + 0.9f * dy, 0);
            glEnd();
        }
    }
}

/* longprim: vertex k of n, as a point and normal of the grid (see the header). */
#define LONG_COLS 1000
static void long_vertex(GLenum mode, long k, long n)
{
    double x, y;
    if (mode == GL_TRIANGLES) {
        static const int corner[6][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 0}, {1, 1}, {0, 1}};
        long cells = n / 6 > 0 ? n / 6 : 1, rows = (cells + LONG_COLS - 1) / LONG_COLS;
        long cell = k / 6, c = cell % LONG_COLS, r = cell / LONG_COLS;
        x = (double)(c + corner[k % 6][0]) / LONG_COLS;
        y = (double)(r + corner[k % 6][1]) / rows;
    } else {
        long per_row = 2 * (LONG_COLS + 1), rows = (n + per_row - 1) / per_row;
        long c = (k / 2) % (LONG_COLS + 1), r = (k / 2) / (LONG_COLS + 1);
        x = (double)c / LONG_COLS;
        y = (double)(r + ((k & 1) ? 0 : 1)) / rows;
    }
    float px = (float)(-1.1 + 2.2 * x), py = (float)(-1.1 + 2.2 * y);
    float nz = 1.0f - 0.4f * (px * px + py * py);
    float l = sqrtf(px * px + py * py + nz * nz);
    glNormal3f(px / l, py / l, nz / l);
    glVertex3f(px, py, 0);
}

int main(int argc, char **argv)
{
    if (argc != 6) {
        fprintf(stderr, "usage: bench SCENE W H FRAMES OUT.rgba|-\n");
        return 2;
    }
    const char *scene = argv[1];
    W = atoi(argv[2]);
    H = atoi(argv[3]);
    int frames = atoi(argv[4]);
    const char *out = argv[5];
    if (W <= 0 || H <= 0 || frames <= 0) {
        fprintf(stderr, "bench: bad size or frame count\n");
        return 2;
    }
    unsigned char *buf = calloc((size_t)W * H, 4);
    OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    if (!ctx || !OSMesaMakeCurrent(ctx, buf, GL_UNSIGNED_BYTE, W, H)) {
        fprintf(stderr, "bench: no OSMesa context\n");
        return 1;
    }
    glViewport(0, 0, W, H);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(-1.2, 1.2, -1.2, 1.2, -10, 10);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    glClearColor(0, 0, 0, 0);
    glEnable(GL_DEPTH_TEST);

    enum { IMMEDIATE, LIST, ARRAYS, VBO, UNLIT, FILL, MATERIALS, FORWARD, ACCURACY, LONGPRIM, CALLLISTS, PERTRI } kind;
    if (!strcmp(scene, "immediate")) kind = IMMEDIATE;
    else if (!strcmp(scene, "list")) kind = LIST;
    else if (!strcmp(scene, "arrays")) kind = ARRAYS;
    else if (!strcmp(scene, "vbo")) kind = VBO;
    else if (!strcmp(scene, "unlit")) kind = UNLIT;
    else if (!strcmp(scene, "fill")) kind = FILL;
    else if (!strcmp(scene, "materials")) kind = MATERIALS;
    else if (!strcmp(scene, "forward")) kind = FORWARD;
    else if (!strcmp(scene, "accuracy")) kind = ACCURACY;
    else if (!strcmp(scene, "longprim")) kind = LONGPRIM;
    else if (!strcmp(scene, "calllists")) kind = CALLLISTS;
    else if (!strcmp(scene, "pertri")) kind = PERTRI;
    else if (!strcmp(scene, "colormat")) kind = PERTRI, g_color_material = 1;
    else {
        fprintf(stderr, "bench: unknown scene '%s' (valid: immediate, list, arrays, vbo, unlit, "
                        "fill, materials, forward, accuracy, longprim, calllists, pertri, colormat)\n", scene);
        return 2;
    }

    if (kind == ACCURACY) {
        const char *j = getenv("BENCH_JITTER");
        double deg = j && *j ? atof(j) : 0.0;
        if (deg != 0.0)
            glRotated(deg, 0, 1, 0);
    }
    if (kind != FORWARD && kind != UNLIT)
        lights();

    GLuint list = 0;
    long long calls = 0;
    long long_n = env_int("BENCH_N", 1000000);
    const char *long_mode = getenv("BENCH_MODE");
    GLenum long_prim = long_mode && !strcmp(long_mode, "strip") ? GL_TRIANGLE_STRIP : GL_TRIANGLES;
    const char *list_kind = getenv("BENCH_LIST");
    int empty_list = list_kind && !strcmp(list_kind, "empty");
    GLuint *names = NULL;
    switch (kind) {
    case IMMEDIATE: case LIST: case ARRAYS: case VBO: case UNLIT:
        build_sphere(128, 210, 1.0);
        printf("# vertices %d\n", g_n);
        break;
    case PERTRI:
        build_sphere(36, 72, 1.0);
        g_color_material |= env_int("BENCH_COLOR_MATERIAL", 0);
        if (g_color_material) {
            glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
            glEnable(GL_COLOR_MATERIAL);
        }
        printf("# primitives %d\n", g_n / 3);
        break;
    case FILL:
        build_sphere(4, 8, 2.0);
        glDepthFunc(GL_LEQUAL);
        printf("# vertices %d\n", g_n * 8);
        /* Each layer covers every pixel (the sphere's outline lies outside the viewport). */
        printf("# fragments %lld\n", 8LL * W * H);
        break;
    case ACCURACY:
        build_sphere(env_int("BENCH_LAT", 8), env_int("BENCH_LON", 16), 1.0);
        printf("# vertices %d\n", g_n);
        break;
    case MATERIALS:
        printf("# primitives %d\n", MAT_COLS * MAT_ROWS);
        break;
    case FORWARD:
        calls = 10000000;
        printf("# calls %lld\n", calls);
        break;
    case LONGPRIM:
        printf("# vertices %ld\n", long_n);
        if (env_int("BENCH_TWO_SIDE", 0))
            glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
        break;
    case CALLLISTS:
        printf("# calls %ld\n", long_n);
        list = glGenLists(1);
        glNewList(list, GL_COMPILE);
        if (!empty_list) {
            glBegin(GL_TRIANGLES);
            glNormal3f(0.3f, 0.3f, 0.9f);
            glVertex3f(-0.05f, -0.05f, 0);
            glVertex3f(0.05f, -0.05f, 0);
            glVertex3f(0, 0.05f, 0);
            glEnd();
        }
        glEndList();
        names = malloc(sizeof(GLuint) * (size_t)(long_n > 0 ? long_n : 1));
        for (long i = 0; i < long_n; i++)
            names[i] = list;
        break;
    default:
        break;
    }
    if (kind == LIST) {
        list = glGenLists(1);
        glNewList(list, GL_COMPILE);
        draw_immediate();
        glEndList();
    }
    if (kind == ARRAYS) {
        glEnableClientState(GL_VERTEX_ARRAY);
        glEnableClientState(GL_NORMAL_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, g_pos);
        glNormalPointer(GL_FLOAT, 0, g_nrm);
    }
    if (kind == VBO) {
        gen_buffers_t gen = (gen_buffers_t)OSMesaGetProcAddress("glGenBuffers");
        bind_buffer_t bind = (bind_buffer_t)OSMesaGetProcAddress("glBindBuffer");
        buffer_data_t data = (buffer_data_t)OSMesaGetProcAddress("glBufferData");
        if (!gen || !bind || !data) {
            fprintf(stderr, "bench: no buffer objects\n");
            return 1;
        }
        GLuint b;
        gen(1, &b);
        bind(GL_ARRAY_BUFFER, b);
        data(GL_ARRAY_BUFFER, (GLsizeiptr)g_n * 3 * sizeof(float), g_pos, GL_STATIC_DRAW);
        glEnableClientState(GL_VERTEX_ARRAY);
        glEnableClientState(GL_NORMAL_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, (const void *)0);
        glNormalPointer(GL_FLOAT, 0, (const void *)0); /* unit sphere: normal = position */
    }
    setvbuf(stdout, NULL, _IOLBF, 0);

    /* BENCH_PASSES=N: the scene drawn N times a frame (default 1), to measure what one
     * extra lit pass costs (a pass the depth test rejects under GL_LESS still costs its
     * vertex work; fill's GL_LEQUAL lets it shade every pixel again). */
    int passes = getenv("BENCH_PASSES") ? atoi(getenv("BENCH_PASSES")) : 1;
    for (int f = 0; f < frames; f++) {
        long long t0 = now_ns(), c0 = cpu_ns();
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        for (int pass = 0; pass < passes; pass++)
        switch (kind) {
        case IMMEDIATE: case UNLIT: case ACCURACY:
            draw_immediate();
            break;
        case LIST:
            glCallList(list);
            break;
        case ARRAYS: case VBO:
            glDrawArrays(GL_TRIANGLES, 0, g_n);
            break;
        case FILL:
            for (int k = 0; k < 8; k++)
                draw_immediate();
            break;
        case MATERIALS:
            draw_materials();
            break;
        case PERTRI:
            draw_per_triangle();
            break;
        case LONGPRIM:
            glBegin(long_prim);
            for (long k = 0; k < long_n; k++)
                long_vertex(long_prim, k, long_n);
            glEnd();
            break;
        case CALLLISTS:
            glCallLists((GLsizei)long_n, GL_UNSIGNED_INT, names);
            break;
        case FORWARD: {
            for (long long i = 0; i < calls; i++) {
                float c = (float)(i & 255) * (1.0f / 255.0f);
                glColor4f(c, 0.5f, 1.0f - c, 1.0f);
            }
            glBegin(GL_TRIANGLES);
            glVertex3f(-0.5f, -0.5f, 0);
            glVertex3f(0.5f, -0.5f, 0);
            glVertex3f(0, 0.5f, 0);
            glEnd();
            break;
        }
        }
        glFinish();
        long long t1 = now_ns(), c1 = cpu_ns();
        printf("%lld %lld\n", t1 - t0, c1 - c0);
        FRAME_DONE();
    }

    if (strcmp(out, "-") != 0) {
        FILE *f = fopen(out, "wb");
        if (!f || fwrite(buf, 4, (size_t)W * H, f) != (size_t)W * H || fclose(f) != 0) {
            fprintf(stderr, "bench: cannot write %s\n", out);
            return 1;
        }
    }
    OSMesaDestroyContext(ctx);
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru) == 0)
        printf("# maxrss_kb %ld\n", ru.ru_maxrss);
    return 0;
}
