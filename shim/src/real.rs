//! The real driver: the generated table of GL entry points, resolved once from whatever the
//! program itself links (dlsym RTLD_NEXT), with the window-system GetProcAddress functions as
//! a fallback for names the next library does not export.

use core::ffi::{c_char, c_void, CStr};
use std::sync::{Mutex, OnceLock};

include!(concat!(env!("OUT_DIR"), "/real_gl.rs"));

/// Looks a symbol up in the libraries after the shim in the search order: what the program
/// would have bound without the preload.
pub fn next_symbol(name: &CStr) -> *const c_void {
    // SAFETY: dlsym with RTLD_NEXT and a NUL-terminated name has no preconditions beyond a
    // valid C string; it returns null when nothing is found.
    unsafe { libc::dlsym(libc::RTLD_NEXT, name.as_ptr()) as *const c_void }
}

type GetProc = unsafe extern "C" fn(*const c_char) -> *const c_void;
/// The C library's dlsym.
pub type Dlsym = unsafe extern "C" fn(*mut c_void, *const c_char) -> *mut c_void;

/// The C library's dlsym, found with dlvsym (the shim exports a dlsym of its own).
pub fn real_dlsym() -> Option<Dlsym> {
    static P: OnceLock<usize> = OnceLock::new();
    let p = *P.get_or_init(|| {
        for ver in [c"GLIBC_2.34", c"GLIBC_2.2.5", c"GLIBC_2.17"] {
            // SAFETY: dlvsym with RTLD_NEXT and valid C strings; null when absent.
            let p = unsafe { libc::dlvsym(libc::RTLD_NEXT, c"dlsym".as_ptr(), ver.as_ptr()) };
            if !p.is_null() {
                return p as usize;
            }
        }
        0
    });
    // SAFETY: the address of the C library's dlsym, whose signature is Dlsym.
    (p != 0).then(|| unsafe { std::mem::transmute::<usize, Dlsym>(p) })
}

/// Library handles a program looked GL functions up in with dlsym (it loaded libGL or
/// libOSMesa itself, possibly RTLD_LOCAL, where RTLD_NEXT cannot see them). Global because
/// libraries are per process; a handful of entries at most.
static GL_HANDLES: Mutex<Vec<usize>> = Mutex::new(Vec::new());

/// Notes a handle the program found a GL function in.
pub fn note_gl_handle(handle: *mut c_void) {
    let mut h = GL_HANDLES.lock().unwrap_or_else(|e| e.into_inner());
    if !h.contains(&(handle as usize)) && h.len() < 16 {
        h.push(handle as usize);
    }
}

/// A real function: what the program would have bound (RTLD_NEXT), or what the libraries it
/// opened itself hold.
pub fn find_real(name: &CStr) -> *const c_void {
    let p = next_symbol(name);
    if !p.is_null() {
        return p;
    }
    let Some(dl) = real_dlsym() else { return core::ptr::null() };
    let handles = GL_HANDLES.lock().unwrap_or_else(|e| e.into_inner()).clone();
    for h in handles {
        // SAFETY: the C library's dlsym on a handle the program obtained from dlopen.
        let p = unsafe { dl(h as *mut c_void, name.as_ptr()) };
        if !p.is_null() {
            return p;
        }
    }
    core::ptr::null()
}

/// Resolves a GL function of the real driver: by symbol, then through the window systems'
/// GetProcAddress.
pub fn resolve(name: &CStr) -> *const c_void {
    let p = find_real(name);
    if !p.is_null() {
        return p;
    }
    for gp in [c"OSMesaGetProcAddress", c"glXGetProcAddressARB", c"eglGetProcAddress"] {
        let g = find_real(gp);
        if g.is_null() {
            continue;
        }
        // SAFETY: these functions have the signature GetProc; called with a valid C string.
        let p = unsafe { core::mem::transmute::<*const c_void, GetProc>(g)(name.as_ptr()) };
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

/// The real GL functions where they are loaded already (no initialisation: for a hook's fast
/// path, whose general way loads them).
#[inline(always)]
pub fn gl_loaded() -> Option<&'static RealGl> {
    REAL.get()
}

/// The driver's function behind slot `slot` (`crate::generated::REALS`), for a generated hook's
/// forwarding: one load, filled at the first MakeCurrent (`crate::slots::arm`), so the table is
/// not checked for initialisation on every call. Before that, or where the driver lacks the
/// function, the table's entry through `get`.
#[inline(always)]
pub fn slot_real<F: Copy>(slot: usize, get: impl FnOnce(&'static RealGl) -> Option<F>) -> Option<F> {
    const { assert!(core::mem::size_of::<F>() == core::mem::size_of::<*mut c_void>()) };
    let p = crate::generated::REALS[slot].load(core::sync::atomic::Ordering::Relaxed);
    if p.is_null() {
        return from_table(get);
    }
    // SAFETY: REALS[slot] holds null or the driver's function of the slot's export, whose
    // type is F (`get` names the same table entry), and a function pointer has a pointer's size.
    Some(unsafe { core::mem::transmute_copy::<*mut c_void, F>(&p) })
}

/// [`slot_real`] without the table: None where the slot is not filled yet (the caller's
/// general way then calls through the table), so that a hook's fast path calls nothing before
/// its tail call. `_ty` only names the entry's type.
#[inline(always)]
pub fn slot_loaded<F: Copy>(slot: usize, _ty: impl FnOnce(&'static RealGl) -> Option<F>) -> Option<F> {
    const { assert!(core::mem::size_of::<F>() == core::mem::size_of::<*mut c_void>()) };
    let p = crate::generated::REALS[slot].load(core::sync::atomic::Ordering::Relaxed);
    // SAFETY: as in `slot_real`.
    (!p.is_null()).then(|| unsafe { core::mem::transmute_copy::<*mut c_void, F>(&p) })
}

/// Forwards a slotted export's call to the driver as the hook's last act, calling nothing
/// first (a tail call: [`slot_loaded`]); before its slot is filled, through an out-of-line
/// `call!`. For the hand-written hooks' lanes.
macro_rules! forward_tail {
    ($name:ident ( $($arg:ident : $t:ty),* $(,)? )) => {{
        // The C ABI, as the hooks': a tail call there.
        #[cold]
        #[inline(never)]
        extern "C" fn through_table($($arg: $t),*) {
            $crate::real::call!($name($($arg),*));
        }
        match $crate::real::slot_loaded($crate::generated::slot::$name, |r| r.$name) {
            // SAFETY: the real driver's function of that name (`slot_loaded`), called with
            // arguments of its GL signature, on the thread whose context the caller draws with.
            #[allow(unused_unsafe)]
            Some(f) => unsafe { f($($arg),*) },
            None => through_table($($arg),*),
        }
    }};
}
pub(crate) use forward_tail;

#[cold]
#[inline(never)]
fn from_table<F>(get: impl FnOnce(&'static RealGl) -> Option<F>) -> Option<F> {
    get(gl())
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

/// Calls the real function of a slotted export through its slot's driver pointer
/// (`crate::generated::REALS`, one load: no check that the table is initialised), as the
/// generated hooks forward; for the hand-written hooks' hot paths.
macro_rules! forward {
    ($name:ident ( $($arg:expr),* $(,)? )) => {
        if let Some(f) = $crate::real::slot_real($crate::generated::slot::$name, |r| r.$name) {
            // SAFETY: the real driver's function of that name (`slot_real`), called with
            // arguments of its GL signature, on the thread whose context the caller draws with.
            #[allow(unused_unsafe)]
            unsafe { f($($arg),*) }
        }
    };
}
pub(crate) use forward;
