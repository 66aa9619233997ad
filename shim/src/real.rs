//! The real driver: the generated table of GL entry points, resolved once from whatever the
//! program itself links (dlsym RTLD_NEXT), with the window-system GetProcAddress functions as
//! a fallback for names the next library does not export.

use core::ffi::{c_char, c_void, CStr};
use std::sync::OnceLock;

include!(concat!(env!("OUT_DIR"), "/real_gl.rs"));

/// Looks a symbol up in the libraries after the shim in the search order: what the program
/// would have bound without the preload.
pub fn next_symbol(name: &CStr) -> *const c_void {
    // SAFETY: dlsym with RTLD_NEXT and a NUL-terminated name has no preconditions beyond a
    // valid C string; it returns null when nothing is found.
    unsafe { libc::dlsym(libc::RTLD_NEXT, name.as_ptr()) as *const c_void }
}

type GetProc = unsafe extern "C" fn(*const c_char) -> *const c_void;

/// The real GetProcAddress functions of the window systems, in the order tried.
fn get_procs() -> &'static [GetProc] {
    static PROCS: OnceLock<Vec<GetProc>> = OnceLock::new();
    PROCS.get_or_init(|| {
        [c"OSMesaGetProcAddress", c"glXGetProcAddressARB", c"eglGetProcAddress"]
            .iter()
            .filter_map(|n| {
                let p = next_symbol(n);
                // SAFETY: these names have the signature GetProc in their specifications.
                (!p.is_null()).then(|| unsafe { core::mem::transmute::<*const c_void, GetProc>(p) })
            })
            .collect()
    })
}

/// Resolves a GL function of the real driver.
pub fn resolve(name: &CStr) -> *const c_void {
    let p = next_symbol(name);
    if !p.is_null() {
        return p;
    }
    for gp in get_procs() {
        // SAFETY: a real GetProcAddress called with a valid C string.
        let p = unsafe { gp(name.as_ptr()) };
        if !p.is_null() {
            return p;
        }
    }
    core::ptr::null()
}

/// The process-wide table of real GL functions. Global because the driver's entry points are
/// process-global (the dynamic linker binds them once); set once, read-only afterwards.
static REAL: OnceLock<RealGl> = OnceLock::new();

/// The real GL functions.
#[inline]
pub fn gl() -> &'static RealGl {
    REAL.get_or_init(|| {
        // SAFETY: `resolve` returns null or the driver's function of that name.
        unsafe { RealGl::load(&mut |n| resolve(n)) }
    })
}

/// Calls a real GL function if the driver has it; does nothing otherwise.
macro_rules! call {
    ($name:ident ( $($arg:expr),* $(,)? )) => {
        if let Some(f) = $crate::real::gl().$name {
            // SAFETY: the real driver's function, called with arguments of its GL signature,
            // on the thread whose context the caller is drawing with.
            #[allow(unused_unsafe)]
            unsafe { f($($arg),*) }
        }
    };
}
pub(crate) use call;
