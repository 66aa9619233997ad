/*
 * forwarding.c - where each of a few GL exports sends the program's calls, at each point of a
 * small lit/unlit program. For every name it prints the phase, the name and one of:
 *   driver   the export is celgl's one-instruction trampoline (jmp *slot(%rip)) and the slot
 *            holds a function of another library (the driver's);
 *   celgl    the trampoline's slot holds a function of celgl (its hook);
 *   stock    the name is not celgl's (no preload);
 *   other    celgl's export is not such a trampoline.
 * and on a second line ("PHASE NAME site WHERE") where the program's own call site (its PLT's
 * GOT word for the name) sends the call: "driver" (a function of another library), "celgl"
 * (celgl's export), "unbound" (still the program's own PLT stub, before the first call) or
 * "none" (no such word).
 *
 * The program calls glClear four times outside the threads case (once after each of the
 * phases unlit, lit, unlit_again and compiled).
 *
 * With the argument "threads": two threads, each with its own context current. Thread A turns
 * lighting on and off; thread B, unlit throughout, prints where the exports go at each step
 * (slots are process-wide: A's lighting decides) and draws an unlit, coloured triangle each
 * time, then prints a checksum of its image, which celgl must leave exactly as stock.
 *
 *   gcc forwarding.c -o forwarding -lOSMesa -ldl -lpthread
 */
#define _GNU_SOURCE
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <dlfcn.h>
#include <link.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *NAMES[] = {"glVertex3f", "glNormal3f", "glColor4f", "glTexCoord2f", "glClear",
                              "glViewport", "glEnable", "glLightfv", "glMaterialfv", "glBegin",
                              "glCallList"};

static int in_celgl(const void *p)
{
    Dl_info info;
    return dladdr(p, &info) && info.dli_fname && strstr(info.dli_fname, "libcelgl_shim");
}

extern ElfW(Dyn) _DYNAMIC[];

static int first_object(struct dl_phdr_info *info, size_t size, void *data)
{
    (void)size;
    *(ElfW(Addr) *)data = info->dlpi_addr;
    return 1;
}

/* The GOT word of this program's PLT entry for `name`, found from its own dynamic section. */
static void *const *got_word(const char *name)
{
    ElfW(Addr) base = 0;
    dl_iterate_phdr(first_object, &base);
    const ElfW(Rela) *rel = NULL;
    const ElfW(Sym) *sym = NULL;
    const char *str = NULL;
    size_t relsz = 0;
    for (const ElfW(Dyn) *d = _DYNAMIC; d->d_tag != DT_NULL; d++) {
        /* the loader relocates these in place; take them either way */
        ElfW(Addr) a = d->d_un.d_ptr < base ? d->d_un.d_ptr + base : d->d_un.d_ptr;
        if (d->d_tag == DT_JMPREL) rel = (const void *)a;
        if (d->d_tag == DT_SYMTAB) sym = (const void *)a;
        if (d->d_tag == DT_STRTAB) str = (const void *)a;
        if (d->d_tag == DT_PLTRELSZ) relsz = d->d_un.d_val;
    }
    if (!rel || !sym || !str) return NULL;
    for (size_t i = 0; i < relsz / sizeof *rel; i++) {
        if (ELF64_R_TYPE(rel[i].r_info) == R_X86_64_JUMP_SLOT &&
            !strcmp(str + sym[ELF64_R_SYM(rel[i].r_info)].st_name, name))
            return (void *const *)(base + rel[i].r_offset);
    }
    return NULL;
}

static const char *site(const char *name)
{
    void *const *w = got_word(name);
    if (!w) return "none";
    Dl_info info, self;
    if (in_celgl(*w)) return "celgl";
    if (dladdr(*w, &info) && dladdr((void *)got_word, &self) && info.dli_fbase == self.dli_fbase) return "unbound";
    return "driver";
}

static void where(const char *phase)
{
    for (size_t i = 0; i < sizeof NAMES / sizeof *NAMES; i++) {
        const unsigned char *p = dlsym(RTLD_DEFAULT, NAMES[i]);
        const char *w;
        if (!p || !in_celgl(p)) {
            w = "stock";
        } else if (p[0] != 0xff || p[1] != 0x25) {
            w = "other";
        } else {
            int32_t d;
            memcpy(&d, p + 2, 4);
            void *const *slot = (void *const *)(p + 6 + d);
            w = in_celgl(*slot) ? "celgl" : "driver";
        }
        printf("%s %s %s\n", phase, NAMES[i], w);
        printf("%s %s site %s\n", phase, NAMES[i], site(NAMES[i]));
    }
}

static pthread_barrier_t step;

static void *thread_a(void *arg)
{
    (void)arg;
    static unsigned char buf[16 * 16 * 4];
    OSMesaContext c = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    int ok = c && OSMesaMakeCurrent(c, buf, GL_UNSIGNED_BYTE, 16, 16);
    pthread_barrier_wait(&step); /* 1: both current, A unlit */
    pthread_barrier_wait(&step);
    if (ok) glEnable(GL_LIGHTING);
    pthread_barrier_wait(&step); /* 2: A lit */
    pthread_barrier_wait(&step);
    if (ok) glDisable(GL_LIGHTING);
    pthread_barrier_wait(&step); /* 3: A unlit again */
    pthread_barrier_wait(&step);
    if (c) {
        OSMesaMakeCurrent(NULL, NULL, GL_UNSIGNED_BYTE, 0, 0);
        OSMesaDestroyContext(c);
    }
    return NULL;
}

static void b_draws(unsigned char *buf, const char *phase)
{
    where(phase);
    glClear(GL_COLOR_BUFFER_BIT);
    glBegin(GL_TRIANGLES);
    glColor4f(0.25f, 0.5f, 1.0f, 1.0f);
    glNormal3f(0, 0, 1);
    glVertex3f(-1, -1, 0);
    glColor4f(1.0f, 0.5f, 0.25f, 1.0f);
    glVertex3f(1, -1, 0);
    glVertex3f(0, 1, 0);
    glEnd();
    glFinish();
    unsigned long sum = 0;
    for (int i = 0; i < 16 * 16 * 4; i++) sum = sum * 31 + buf[i];
    printf("%s image %lu\n", phase, sum);
}

static int threads(void)
{
    static unsigned char buf[16 * 16 * 4];
    pthread_t a;
    pthread_barrier_init(&step, NULL, 2);
    if (pthread_create(&a, NULL, thread_a, NULL)) return 1;
    OSMesaContext c = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    int ok = c && OSMesaMakeCurrent(c, buf, GL_UNSIGNED_BYTE, 16, 16);
    pthread_barrier_wait(&step);
    if (ok) b_draws(buf, "b_a_unlit");
    pthread_barrier_wait(&step);
    pthread_barrier_wait(&step);
    if (ok) b_draws(buf, "b_a_lit");
    pthread_barrier_wait(&step);
    pthread_barrier_wait(&step);
    if (ok) b_draws(buf, "b_a_unlit_again");
    pthread_barrier_wait(&step);
    pthread_join(a, NULL);
    if (c) OSMesaDestroyContext(c);
    return ok ? 0 : 1;
}

int main(int argc, char **argv)
{
    if (argc > 99) { /* never run: gives every name of NAMES a PLT entry */
        GLfloat v[4] = {0};
        glTexCoord2f(0, 0);
        glViewport(0, 0, 1, 1);
        glLightfv(GL_LIGHT0, GL_POSITION, v);
        glMaterialfv(GL_FRONT, GL_DIFFUSE, v);
        glCallList(1);
    }
    if (argc > 1 && !strcmp(argv[1], "threads")) return threads();
    static unsigned char buf[16 * 16 * 4];
    OSMesaContext c = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    if (!c || !OSMesaMakeCurrent(c, buf, GL_UNSIGNED_BYTE, 16, 16)) return 1;
    where("unlit");
    glClear(GL_COLOR_BUFFER_BIT);
    /* FORWARDING_DLOPEN=LIB: a library loaded and unloaded here (the loader's object list
     * changes while the call sites go straight to the driver). */
    const char *lib = getenv("FORWARDING_DLOPEN");
    if (lib) {
        void *h = dlopen(lib, RTLD_NOW);
        if (!h) {
            fprintf(stderr, "dlopen %s: %s\n", lib, dlerror());
            return 2;
        }
        dlclose(h);
    }
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    where("lit");
    glClear(GL_COLOR_BUFFER_BIT);
    glBegin(GL_TRIANGLES);
    glNormal3f(0, 0, 1);
    glVertex3f(0, 0, 0);
    glVertex3f(1, 0, 0);
    glVertex3f(0, 1, 0);
    glEnd();
    glDisable(GL_LIGHTING);
    where("unlit_again");
    glClear(GL_COLOR_BUFFER_BIT);
    GLuint l = glGenLists(1);
    glNewList(l, GL_COMPILE);
    where("compiling");
    glNormal3f(0, 1, 0);
    glEndList();
    where("compiled");
    glClear(GL_COLOR_BUFFER_BIT);
    OSMesaMakeCurrent(NULL, NULL, GL_UNSIGNED_BYTE, 0, 0);
    where("none_current");
    glFinish();
    OSMesaDestroyContext(c);
    return 0;
}
