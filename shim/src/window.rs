//! The window-system entry points: MakeCurrent and Destroy of OSMesa, GLX and EGL (so state
//! follows the context), and the GetProcAddress functions (so pointers a program fetches at
//! run time reach the shim's hooks too).

use crate::context;
use crate::real::find_real;
use celgl::gl;
use std::ffi::{c_char, c_void, CStr};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A lazily resolved real function of the window system. The OnceLock holds the address
/// (global: the dynamic linker's answer is process-wide and never changes).
macro_rules! real_fn {
    ($getter:ident, $sym:literal, $ty:ty) => {
        fn $getter() -> Option<$ty> {
            // Cached once found; looked up again while absent (the library may be dlopened
            // by the program later).
            static P: AtomicUsize = AtomicUsize::new(0);
            let mut p = P.load(Ordering::Acquire);
            if p == 0 {
                p = find_real($sym) as usize;
                P.store(p, Ordering::Release);
            }
            // SAFETY: non-null addresses come from dlsym for a symbol whose specified
            // signature is $ty.
            (p != 0).then(|| unsafe { std::mem::transmute::<usize, $ty>(p) })
        }
    };
}

type OsmMake = unsafe extern "C" fn(*mut c_void, *mut c_void, u32, i32, i32) -> u8;
type OsmDestroy = unsafe extern "C" fn(*mut c_void);
type GetProc = unsafe extern "C" fn(*const c_char) -> *const c_void;
type GlxMake = unsafe extern "C" fn(*mut c_void, usize, *mut c_void) -> i32;
type GlxMakeCtx = unsafe extern "C" fn(*mut c_void, usize, usize, *mut c_void) -> i32;
type GlxDestroy = unsafe extern "C" fn(*mut c_void, *mut c_void);
type EglMake = unsafe extern "C" fn(*mut c_void, *mut c_void, *mut c_void, *mut c_void) -> u32;
type EglDestroy = unsafe extern "C" fn(*mut c_void, *mut c_void) -> u32;
type EglReleaseThread = unsafe extern "C" fn() -> u32;

real_fn!(real_osmesa_make_current, c"OSMesaMakeCurrent", OsmMake);
real_fn!(real_osmesa_destroy, c"OSMesaDestroyContext", OsmDestroy);
real_fn!(real_osmesa_get_proc, c"OSMesaGetProcAddress", GetProc);
real_fn!(real_glx_make_current, c"glXMakeCurrent", GlxMake);
real_fn!(real_glx_make_context_current, c"glXMakeContextCurrent", GlxMakeCtx);
real_fn!(real_glx_destroy, c"glXDestroyContext", GlxDestroy);
real_fn!(real_glx_get_proc, c"glXGetProcAddress", GetProc);
real_fn!(real_glx_get_proc_arb, c"glXGetProcAddressARB", GetProc);
real_fn!(real_egl_make_current, c"eglMakeCurrent", EglMake);
real_fn!(real_egl_destroy, c"eglDestroyContext", EglDestroy);
real_fn!(real_egl_release_thread, c"eglReleaseThread", EglReleaseThread);
real_fn!(real_egl_get_proc, c"eglGetProcAddress", GetProc);
real_fn!(real_glx_swap, c"glXSwapBuffers", GlxSwap);
real_fn!(real_glx_query_drawable, c"glXQueryDrawable", GlxQuery);
real_fn!(real_egl_swap, c"eglSwapBuffers", EglSwap);
real_fn!(real_egl_query_surface, c"eglQuerySurface", EglQuery);
real_fn!(real_osmesa_create_ext, c"OSMesaCreateContextExt", OsmCreateExt);
real_fn!(real_osmesa_create, c"OSMesaCreateContext", OsmCreate);
real_fn!(real_glx_create, c"glXCreateContext", GlxCreate);
real_fn!(real_glx_create_new, c"glXCreateNewContext", GlxCreateNew);
real_fn!(real_egl_create, c"eglCreateContext", EglCreate);

type GlxSwap = unsafe extern "C" fn(*mut c_void, usize);
type GlxQuery = unsafe extern "C" fn(*mut c_void, usize, i32, *mut u32);
type EglSwap = unsafe extern "C" fn(*mut c_void, *mut c_void) -> u32;
type EglQuery = unsafe extern "C" fn(*mut c_void, *mut c_void, i32, *mut i32) -> u32;
type OsmCreateExt = unsafe extern "C" fn(u32, i32, i32, i32, *mut c_void) -> *mut c_void;
type OsmCreate = unsafe extern "C" fn(u32, *mut c_void) -> *mut c_void;
type GlxCreate = unsafe extern "C" fn(*mut c_void, *mut c_void, *mut c_void, i32) -> *mut c_void;
type GlxCreateNew = unsafe extern "C" fn(*mut c_void, *mut c_void, i32, *mut c_void, i32) -> *mut c_void;
type EglCreate = unsafe extern "C" fn(*mut c_void, *mut c_void, *mut c_void, *const i32) -> *mut c_void;

/// Exported glXSwapBuffers: capture (when asked) before the real swap.
#[no_mangle]
pub unsafe extern "C" fn glXSwapBuffers(dpy: *mut c_void, drawable: usize) {
    let generation = before_swap_flush();
    let size = || {
        real_glx_query_drawable().map(|q| {
            let (mut w, mut h) = (0u32, 0u32);
            // SAFETY: glXQueryDrawable with the program's display and drawable; GLX_WIDTH and
            // GLX_HEIGHT write one unsigned int each.
            unsafe {
                q(dpy, drawable, gl::GLX_WIDTH, &mut w);
                q(dpy, drawable, gl::GLX_HEIGHT, &mut h);
            }
            (w as i32, h as i32)
        })
    };
    crate::draw::screen::at_swap();
    let _ = std::panic::catch_unwind(|| crate::capture::before_swap(size));
    let _ = std::panic::catch_unwind(|| {
        crate::config::at_frame();
        // SAFETY: the program's display, as it passed it to glXSwapBuffers (or null).
        unsafe { crate::keys::at_glx_swap(dpy) };
    });
    after_frame(generation);
    if let Some(f) = real_glx_swap() {
        // SAFETY: the real function with the caller's arguments.
        unsafe { f(dpy, drawable) }
    }
}

/// Exported eglSwapBuffers: capture (when asked) before the real swap.
#[no_mangle]
pub unsafe extern "C" fn eglSwapBuffers(dpy: *mut c_void, surface: *mut c_void) -> u32 {
    let generation = before_swap_flush();
    let size = || {
        real_egl_query_surface().map(|q| {
            let (mut w, mut h) = (0i32, 0i32);
            // SAFETY: eglQuerySurface with the program's display and surface; EGL_WIDTH and
            // EGL_HEIGHT write one int each.
            unsafe {
                q(dpy, surface, gl::EGL_WIDTH, &mut w);
                q(dpy, surface, gl::EGL_HEIGHT, &mut h);
            }
            (w, h)
        })
    };
    crate::draw::screen::at_swap();
    let _ = std::panic::catch_unwind(|| crate::capture::before_swap(size));
    let _ = std::panic::catch_unwind(crate::config::at_frame);
    after_frame(generation);
    match real_egl_swap() {
        // SAFETY: the real function with the caller's arguments.
        Some(f) => unsafe { f(dpy, surface) },
        None => 0,
    }
}

/// Before a swap: the split batch drawn (it belongs to the context current now); a kept toon
/// program stays bound (a swap observes no binding) unless screen outlines are on (their pass
/// binds its own program). The settings' generation now, for [`after_frame`].
fn before_swap_flush() -> u32 {
    let s = crate::config::settings();
    if s.outline > 0 && s.outline_method == celgl::settings::OutlineMethod::Screen {
        crate::batch::flush_pending();
    } else {
        crate::batch::flush_batch();
    }
    crate::config::generation()
}

/// After the frame's settings were looked at: where they changed or cel-shading was toggled,
/// nothing of the old plan stays bound.
fn after_frame(generation: u32) {
    if crate::config::generation() != generation {
        crate::batch::flush_pending();
    }
}

/// Exported OSMesaCreateContextExt: the real one, then the share group is noted.
#[no_mangle]
pub unsafe extern "C" fn OSMesaCreateContextExt(
    format: u32,
    depth: i32,
    stencil: i32,
    accum: i32,
    share: *mut c_void,
) -> *mut c_void {
    let Some(f) = real_osmesa_create_ext() else {
        return std::ptr::null_mut();
    };
    // SAFETY: the real function with the caller's arguments.
    let ctx = unsafe { f(format, depth, stencil, accum, share) };
    guard(|| context::created(ctx as usize, share as usize));
    ctx
}

/// Exported OSMesaCreateContext.
#[no_mangle]
pub unsafe extern "C" fn OSMesaCreateContext(format: u32, share: *mut c_void) -> *mut c_void {
    let Some(f) = real_osmesa_create() else {
        return std::ptr::null_mut();
    };
    // SAFETY: the real function with the caller's arguments.
    let ctx = unsafe { f(format, share) };
    guard(|| context::created(ctx as usize, share as usize));
    ctx
}

/// Exported glXCreateContext.
#[no_mangle]
pub unsafe extern "C" fn glXCreateContext(
    dpy: *mut c_void,
    vis: *mut c_void,
    share: *mut c_void,
    direct: i32,
) -> *mut c_void {
    let Some(f) = real_glx_create() else {
        return std::ptr::null_mut();
    };
    // SAFETY: the real function with the caller's arguments.
    let ctx = unsafe { f(dpy, vis, share, direct) };
    guard(|| context::created(ctx as usize, share as usize));
    ctx
}

/// Exported glXCreateNewContext.
#[no_mangle]
pub unsafe extern "C" fn glXCreateNewContext(
    dpy: *mut c_void,
    config: *mut c_void,
    ty: i32,
    share: *mut c_void,
    direct: i32,
) -> *mut c_void {
    let Some(f) = real_glx_create_new() else {
        return std::ptr::null_mut();
    };
    // SAFETY: the real function with the caller's arguments.
    let ctx = unsafe { f(dpy, config, ty, share, direct) };
    guard(|| context::created(ctx as usize, share as usize));
    ctx
}

/// Exported eglCreateContext.
#[no_mangle]
pub unsafe extern "C" fn eglCreateContext(
    dpy: *mut c_void,
    config: *mut c_void,
    share: *mut c_void,
    attribs: *const i32,
) -> *mut c_void {
    let Some(f) = real_egl_create() else {
        return std::ptr::null_mut();
    };
    // SAFETY: the real function with the caller's arguments.
    let ctx = unsafe { f(dpy, config, share, attribs) };
    guard(|| context::created(ctx as usize, share as usize));
    ctx
}

/// Runs celgl's bookkeeping for a window-system call; a failure in it is contained (the real
/// call has been or will be made regardless).
fn guard(f: impl FnOnce() + std::panic::UnwindSafe) {
    let _ = std::panic::catch_unwind(f);
}

/// The shim's own function for a name asked of GetProcAddress, if it hooks it: GL functions,
/// and the window-system ones (glXSwapBuffers, glXMakeCurrent, eglSwapBuffers, ...), which
/// programs such as SDL2 fetch this way; without them celgl would miss those swaps and
/// context changes.
fn own_function(name: *const c_char) -> Option<*const c_void> {
    if name.is_null() {
        return None;
    }
    // SAFETY: GetProcAddress takes a NUL-terminated string; null was checked.
    let name = unsafe { CStr::from_ptr(name) }.to_bytes();
    let window = name.starts_with(b"glX") || name.starts_with(b"egl") || name.starts_with(b"OSMesa");
    own_by_name(name, window)
}

/// Looks a name up among the shim's exports: the GL ones, and with `window` also the
/// window-system ones (for dlsym on a library handle). The tables are generated by
/// shim/build.rs from the exports themselves, so every hook is in them.
pub fn own_by_name(name: &[u8], window: bool) -> Option<*const c_void> {
    let find = |table: &[(&str, *const c_void)]| {
        table.binary_search_by(|(n, _)| n.as_bytes().cmp(name)).ok().map(|i| table[i].1)
    };
    find(crate::generated::GL_EXPORTS).or_else(|| if window { find(crate::generated::WINDOW_EXPORTS) } else { None })
}

/// The C library's dlsym, for the exported dlsym's jump (0 until the shim's constructor has
/// run). Global because the jump runs before any context exists; written once at load.
static REAL_DLSYM: AtomicUsize = AtomicUsize::new(0);

/// Runs when the shim is loaded: finds the C library's dlsym for the exported dlsym's jump.
extern "C" fn find_real_dlsym() {
    if let Some(f) = crate::real::real_dlsym() {
        REAL_DLSYM.store(f as usize, Ordering::Release);
    }
}

/// The loader runs the functions in .init_array when it loads the shim.
#[used]
#[link_section = ".init_array"]
static FIND_REAL_DLSYM: extern "C" fn() = find_real_dlsym;

/// Exported dlsym: programs that dlopen libGL or libOSMesa themselves (SDL, GLEW, glad) and
/// look GL functions up in that handle get the shim's hooks, as a plain preload gives them to
/// programs linked with the library.
///
/// Lookups in RTLD_NEXT and RTLD_DEFAULT jump straight to the C library's dlsym, leaving the
/// caller's return address in place: glibc answers RTLD_NEXT relative to the object that
/// called it, so a preload loaded after celgl that wraps a function with
/// dlsym(RTLD_NEXT, name) gets the next definition after itself, not its own (it recursed).
/// A call through Rust code would make celgl the caller, hence the jump.
#[cfg(target_arch = "x86_64")]
#[unsafe(naked)]
#[no_mangle]
pub unsafe extern "C" fn dlsym(handle: *mut c_void, name: *const c_char) -> *mut c_void {
    // SAFETY (the whole body): only the handle register is read; the C library's dlsym is
    // entered with the caller's arguments, stack and return address untouched (a tail jump),
    // and the Rust path is entered the same way, as if the caller had called it.
    core::arch::naked_asm!(
        "test rdi, rdi", // RTLD_DEFAULT
        "je 2f",
        "cmp rdi, -1", // RTLD_NEXT
        "jne 3f",
        "2:",
        "mov rax, qword ptr [rip + {real}]",
        "test rax, rax",
        "jz 3f", // before the constructor ran: the Rust path (answers relative to celgl)
        "jmp rax",
        "3:",
        "jmp {hooked}",
        real = sym REAL_DLSYM,
        hooked = sym dlsym_hooked,
    )
}

/// Exported dlsym where the shim cannot jump (not x86-64): RTLD_NEXT is answered relative to
/// celgl.
#[cfg(not(target_arch = "x86_64"))]
#[no_mangle]
pub unsafe extern "C" fn dlsym(handle: *mut c_void, name: *const c_char) -> *mut c_void {
    // SAFETY: the caller's arguments, passed on.
    unsafe { dlsym_hooked(handle, name) }
}

/// dlsym on a library handle: the C library's answer, or the shim's hook for GL, EGL, GLX and
/// OSMesa names. Names that are not GL are the C library's answer unchanged.
unsafe extern "C" fn dlsym_hooked(handle: *mut c_void, name: *const c_char) -> *mut c_void {
    let Some(real) = crate::real::real_dlsym() else { return std::ptr::null_mut() };
    // SAFETY: the C library's dlsym with the caller's arguments.
    let p = unsafe { real(handle, name) };
    if p.is_null() || name.is_null() || handle == libc::RTLD_NEXT || handle == libc::RTLD_DEFAULT {
        return p;
    }
    // SAFETY: dlsym takes a NUL-terminated name; null was checked.
    let n = unsafe { CStr::from_ptr(name) }.to_bytes();
    if !(n.starts_with(b"gl") || n.starts_with(b"egl") || n.starts_with(b"OSMesa")) {
        return p;
    }
    let h = handle as usize;
    guard(|| crate::real::note_gl_handle(h as *mut c_void));
    std::panic::catch_unwind(|| own_by_name(n, true)).ok().flatten().map(|o| o as *mut c_void).unwrap_or(p)
}

fn wrap_get_proc(real: Option<GetProc>, name: *const c_char) -> *const c_void {
    if let Some(p) = own_function(name) {
        return p;
    }
    match real {
        // SAFETY: the real GetProcAddress with the caller's argument.
        Some(f) => unsafe { f(name) },
        None => std::ptr::null(),
    }
}

/// Exported OSMesaGetProcAddress.
#[no_mangle]
pub unsafe extern "C" fn OSMesaGetProcAddress(name: *const c_char) -> *const c_void {
    wrap_get_proc(real_osmesa_get_proc(), name)
}

/// Exported glXGetProcAddress.
#[no_mangle]
pub unsafe extern "C" fn glXGetProcAddress(name: *const c_char) -> *const c_void {
    wrap_get_proc(real_glx_get_proc(), name)
}

/// Exported glXGetProcAddressARB.
#[no_mangle]
pub unsafe extern "C" fn glXGetProcAddressARB(name: *const c_char) -> *const c_void {
    wrap_get_proc(real_glx_get_proc_arb(), name)
}

/// Exported eglGetProcAddress.
#[no_mangle]
pub unsafe extern "C" fn eglGetProcAddress(name: *const c_char) -> *const c_void {
    wrap_get_proc(real_egl_get_proc(), name)
}

/// Exported OSMesaMakeCurrent: the real one, then the shim follows the context.
#[no_mangle]
pub unsafe extern "C" fn OSMesaMakeCurrent(ctx: *mut c_void, buffer: *mut c_void, ty: u32, w: i32, h: i32) -> u8 {
    crate::batch::flush_pending(); // the batch belongs to the context current now
    let Some(f) = real_osmesa_make_current() else {
        return 0;
    };
    // SAFETY: the real function with the caller's arguments.
    let ok = unsafe { f(ctx, buffer, ty, w, h) };
    if ok != 0 {
        guard(|| context::make_current(ctx as usize));
    }
    ok
}

/// Exported OSMesaDestroyContext.
#[no_mangle]
pub unsafe extern "C" fn OSMesaDestroyContext(ctx: *mut c_void) {
    crate::batch::flush_pending(); // the batch belongs to the context current now
    guard(|| context::destroy(ctx as usize));
    if let Some(f) = real_osmesa_destroy() {
        // SAFETY: the real function with the caller's argument.
        unsafe { f(ctx) }
    }
}

/// Exported glXMakeCurrent.
#[no_mangle]
pub unsafe extern "C" fn glXMakeCurrent(dpy: *mut c_void, drawable: usize, ctx: *mut c_void) -> i32 {
    crate::batch::flush_pending(); // the batch belongs to the context current now
    let Some(f) = real_glx_make_current() else {
        return 0;
    };
    // SAFETY: the real function with the caller's arguments.
    let ok = unsafe { f(dpy, drawable, ctx) };
    if ok != 0 {
        guard(|| context::make_current(ctx as usize));
    }
    ok
}

/// Exported glXMakeContextCurrent.
#[no_mangle]
pub unsafe extern "C" fn glXMakeContextCurrent(dpy: *mut c_void, draw: usize, read: usize, ctx: *mut c_void) -> i32 {
    crate::batch::flush_pending(); // the batch belongs to the context current now
    let Some(f) = real_glx_make_context_current() else {
        return 0;
    };
    // SAFETY: the real function with the caller's arguments.
    let ok = unsafe { f(dpy, draw, read, ctx) };
    if ok != 0 {
        guard(|| context::make_current(ctx as usize));
    }
    ok
}

/// Exported glXDestroyContext.
#[no_mangle]
pub unsafe extern "C" fn glXDestroyContext(dpy: *mut c_void, ctx: *mut c_void) {
    crate::batch::flush_pending(); // the batch belongs to the context current now
    guard(|| context::destroy(ctx as usize));
    if let Some(f) = real_glx_destroy() {
        // SAFETY: the real function with the caller's arguments.
        unsafe { f(dpy, ctx) }
    }
}

/// Exported eglMakeCurrent.
#[no_mangle]
pub unsafe extern "C" fn eglMakeCurrent(
    dpy: *mut c_void,
    draw: *mut c_void,
    read: *mut c_void,
    ctx: *mut c_void,
) -> u32 {
    crate::batch::flush_pending(); // the batch belongs to the context current now
    let Some(f) = real_egl_make_current() else {
        return 0;
    };
    // SAFETY: the real function with the caller's arguments.
    let ok = unsafe { f(dpy, draw, read, ctx) };
    if ok != 0 {
        guard(|| context::make_current(ctx as usize));
    }
    ok
}

/// Exported eglReleaseThread: it releases the thread's current context, as eglMakeCurrent with
/// no context does, so celgl hands the context's state to the driver first and follows it no
/// more (else the same context made current again would look unchanged to celgl, and what it
/// had kept back for the driver would have gone to no context).
#[no_mangle]
pub unsafe extern "C" fn eglReleaseThread() -> u32 {
    crate::batch::flush_pending(); // the batch belongs to the context current now
    let Some(f) = real_egl_release_thread() else {
        return 0;
    };
    // SAFETY: the real function (it takes no arguments).
    let ok = unsafe { f() };
    if ok != 0 {
        guard(|| context::make_current(0));
    }
    ok
}

/// Exported eglDestroyContext.
#[no_mangle]
pub unsafe extern "C" fn eglDestroyContext(dpy: *mut c_void, ctx: *mut c_void) -> u32 {
    crate::batch::flush_pending(); // the batch belongs to the context current now
    guard(|| context::destroy(ctx as usize));
    match real_egl_destroy() {
        // SAFETY: the real function with the caller's arguments.
        Some(f) => unsafe { f(dpy, ctx) },
        None => 0,
    }
}
