//! The toggle key (`toggle-key`, default Shift+F12): switches cel-shading off and on in a
//! running X program. Read at GLX swaps the way vkBasalt reads its key: celgl opens its own
//! connection to the program's X display and asks for the keyboard's state (XQueryKeymap), at
//! most every [`EVERY`]; the press of the combination toggles. The program's own connection,
//! its event queue and its windows are never touched (Xlib connections are not thread-safe
//! unless the program asked for it; a second connection is), and libX11 is used only where
//! the program has already loaded it (a GLX program has): celgl never loads it itself.

use libloading::os::unix::{Library, RTLD_NOW};
use std::ffi::{c_char, c_int, c_void, CString};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How often the keyboard is looked at: a round trip to the X server each time, so not every
/// frame of a fast program; a key press lasts longer than this.
const EVERY: Duration = Duration::from_millis(25);

type OpenDisplay = unsafe extern "C" fn(*const c_char) -> *mut c_void;
type DisplayString = unsafe extern "C" fn(*mut c_void) -> *const c_char;
type QueryKeymap = unsafe extern "C" fn(*mut c_void, *mut c_char) -> c_int;
type StringToKeysym = unsafe extern "C" fn(*const c_char) -> u64;
type KeysymToKeycode = unsafe extern "C" fn(*mut c_void, u64) -> u8;

const SHIFT: [u64; 2] = [0xffe1, 0xffe2];
const CONTROL: [u64; 2] = [0xffe3, 0xffe4];
const ALT: [u64; 2] = [0xffe9, 0xffea];

/// celgl's connection and the key codes of the combination.
struct Keyboard {
    /// Keeps libX11's functions valid (it was loaded by the program; this adds a reference).
    _lib: Library,
    dpy: *mut c_void,
    query: QueryKeymap,
    /// The key's codes (any one down counts) and each modifier's (left, right) codes: a
    /// modifier not asked for is empty.
    key: Vec<u8>,
    modifiers: Vec<Vec<u8>>,
    /// The combination was down at the last look.
    down: bool,
    next: Instant,
}

// SAFETY: the display connection is celgl's own, used only by whoever holds KEYBOARD's lock.
unsafe impl Send for Keyboard {}

enum State {
    Untried,
    /// No key set, no libX11 in the process, or the display could not be opened: never
    /// tried again.
    Off,
    Ready(Keyboard),
}

/// The keyboard. Global because the toggle is for the whole program, and the connection is
/// one per process; taken only at swaps, with try_lock.
static KEYBOARD: Mutex<State> = Mutex::new(State::Untried);

/// At a GLX swap on the program's display `dpy`: toggles cel-shading when the combination has
/// just been pressed.
///
/// # Safety
/// `dpy` is null or an open Xlib display (the program's, as it passed it to glXSwapBuffers).
pub unsafe fn at_glx_swap(dpy: *mut c_void) {
    if dpy.is_null() {
        return;
    }
    let Ok(mut st) = KEYBOARD.try_lock() else { return };
    if let State::Untried = *st {
        // SAFETY: `dpy` is not null, so an open display (this function's contract).
        *st = match unsafe { open(dpy) } {
            Some(k) => State::Ready(k),
            None => State::Off,
        };
    }
    let State::Ready(k) = &mut *st else { return };
    let now = Instant::now();
    if now < k.next {
        return;
    }
    k.next = now + EVERY;
    let mut keys = [0 as c_char; 32];
    // SAFETY: celgl's own open display; XQueryKeymap writes 32 bytes.
    unsafe { (k.query)(k.dpy, keys.as_mut_ptr()) };
    let is_down = |code: u8| code != 0 && (keys[code as usize / 8] as u8) & (1 << (code % 8)) != 0;
    let down = k.key.iter().any(|&c| is_down(c)) && k.modifiers.iter().all(|m| m.iter().any(|&c| is_down(c)));
    if down && !k.down {
        crate::config::toggle();
    }
    k.down = down;
}

/// Opens celgl's connection to the display the program draws on and finds the key codes.
///
/// # Safety
/// `dpy` must be an open Xlib display.
unsafe fn open(dpy: *mut c_void) -> Option<Keyboard> {
    let want = crate::config::settings().toggle_key.clone()?;
    // SAFETY: RTLD_NOLOAD only finds a libX11 the program already loaded; nothing is run.
    let lib = unsafe { Library::open(Some("libX11.so.6"), RTLD_NOW | libc::RTLD_NOLOAD) }.ok()?;
    // SAFETY: the symbols have these signatures in Xlib (X11/Xlib.h); the pointers stay valid
    // while `lib` is held.
    let (open_display, display_string, query, to_keysym, to_keycode) = unsafe {
        (
            *lib.get::<OpenDisplay>(b"XOpenDisplay\0").ok()?,
            *lib.get::<DisplayString>(b"XDisplayString\0").ok()?,
            *lib.get::<QueryKeymap>(b"XQueryKeymap\0").ok()?,
            *lib.get::<StringToKeysym>(b"XStringToKeysym\0").ok()?,
            *lib.get::<KeysymToKeycode>(b"XKeysymToKeycode\0").ok()?,
        )
    };
    // SAFETY: XDisplayString reads the name of the program's open display (no request is
    // sent); XOpenDisplay makes a new connection to it, celgl's own.
    let own = unsafe {
        let name = display_string(dpy);
        if name.is_null() {
            return None;
        }
        open_display(name)
    };
    if own.is_null() {
        crate::config::log("toggle-key: cannot open a connection to the display; no toggle key");
        return None;
    }
    let name = CString::new(want.key.clone()).ok()?;
    // SAFETY: a NUL-terminated keysym name; celgl's own display.
    let sym = unsafe { to_keysym(name.as_ptr()) };
    let code = |s: u64| {
        // SAFETY: celgl's own display.
        unsafe { to_keycode(own, s) }
    };
    let mut key: Vec<u8> = vec![code(sym)];
    if want.key.chars().count() == 1 {
        // A letter: its upper-case keysym (what X reports with Shift) is the same key.
        if let Ok(up) = CString::new(want.key.to_ascii_uppercase()) {
            // SAFETY: as above.
            key.push(code(unsafe { to_keysym(up.as_ptr()) }));
        }
    }
    key.retain(|&c| c != 0);
    if sym == 0 || key.is_empty() {
        crate::config::problem(&format!("toggle-key: no key '{}' on this keyboard; no toggle key", want.key));
        return None;
    }
    let mut modifiers = Vec::new();
    for (on, syms) in [(want.shift, SHIFT), (want.ctrl, CONTROL), (want.alt, ALT)] {
        if on {
            modifiers.push(syms.iter().map(|&s| code(s)).filter(|&c| c != 0).collect());
        }
    }
    crate::config::log(&format!("toggle-key: {:?} switches cel-shading", want));
    Some(Keyboard { _lib: lib, dpy: own, query, key, modifiers, down: false, next: Instant::now() })
}
