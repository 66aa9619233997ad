//! Free forwarding. Most exports (shim/build.rs: the generated ones) are trampolines, one
//! `jmp *slot(%rip)` on x86-64, through a process-wide slot that holds either the export's
//! hook or the driver's function. A slot points at the driver's function only while no call
//! of that export can matter to celgl in any thread:
//! - `Follow` slots (vertex attributes and every pass-through): while no current context is
//!   followed ([`crate::context::TRACKING`] is zero). Their hooks do something only for a
//!   followed context: the attribute hooks return at once when TRACKING is zero, and the
//!   pass-throughs only draw a pending split batch or hand a recorded primitive over, both of
//!   which exist only on a lit, current, unbroken context, which is followed. The current
//!   attributes missed meanwhile are read back from the driver when following starts.
//! - `State` slots (the state calls the model follows): only under mode=off, where the model
//!   is never used.
//!
//! Hooks are always correct; the real function is the optimisation. So the slots start at
//! the hooks and are switched only once the driver's table has been resolved, at the first
//! MakeCurrent ([`arm`]); every later change of TRACKING goes through [`track`], which
//! switches them under one lock when TRACKING leaves or reaches zero, before the thread that
//! changed it makes its next call. A hook is still entered by threads whose context is not
//! followed while another's is: each checks its own thread's context (as before).

use crate::context::TRACKING;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::Mutex;

/// The vertex-attribute slots point at the driver while the one followed context draws a
/// primitive whose attributes celgl does not need ([`direct_attributes`]). Global because
/// the slots are; changed only under [`SWITCH`].
static DIRECT: AtomicBool = AtomicBool::new(false);

/// With [`DIRECT`]: where glColor's slots point ([`Colours`] as u8). Global and changed as
/// `DIRECT`.
static DIRECT_COLOURS: AtomicU8 = AtomicU8::new(Colours::Driver as u8);

/// Where [`direct_attributes`] points glColor's slots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Colours {
    /// At their hooks: the drawing side watches for a colour change in its primitive in
    /// progress (`crate::context::WATCH_NOW`).
    Hooks = 0,
    /// At `watch_` functions: the driver's between the glBegin lane's primitives, the hooks
    /// inside one (`crate::context::WATCH_LANE`).
    Watch = 1,
    /// At the driver, as the other attributes.
    Driver = 2,
}

impl Colours {
    fn of(v: u8) -> Colours {
        match v {
            0 => Colours::Hooks,
            1 => Colours::Watch,
            _ => Colours::Driver,
        }
    }
}

/// Whether the slots have been armed (the driver's table is resolved). Global because the
/// slots are process-wide; the lock also orders every change of TRACKING with the switch.
static SWITCH: Mutex<bool> = Mutex::new(false);

/// Points the slots at what the current TRACKING and settings allow (nothing before arming).
fn apply(armed: bool) {
    if !armed {
        return;
    }
    let off = crate::config::started_off();
    let followed = TRACKING.load(Ordering::Acquire);
    let direct = DIRECT.load(Ordering::Relaxed) && followed == 1;
    let idle = off || followed == 0;
    crate::generated::retarget(crate::real::gl(), idle, off, idle || direct);
    let colours = Colours::of(DIRECT_COLOURS.load(Ordering::Relaxed));
    if direct && !idle && colours != Colours::Driver {
        crate::generated::retarget_attributes(true, colours);
    }
    crate::callsites::mirror();
}

/// `on`: points the vertex-attribute slots (glVertex, glNormal, glColor, glTexCoord) at the
/// driver, so a primitive's vertices cost nothing in celgl; true when done, which needs the
/// slots armed and exactly one followed context (the caller's: every other thread's hooks
/// would forward anyway); glColor's as `colours` says (the caller may watch for a colour
/// change inside a primitive, `crate::context::Fast::color_watch`). `!on`: back
/// to the hooks (where a context is followed). While direct, the model's current attributes
/// are stale: the caller reads them back after. Another context becoming followed meanwhile
/// puts the hooks back ([`track`]).
pub fn direct_attributes(on: bool, colours: Colours) -> bool {
    let armed = SWITCH.lock().unwrap_or_else(|e| e.into_inner());
    if !*armed {
        return false;
    }
    let followed = TRACKING.load(Ordering::Acquire);
    if on {
        if followed != 1 {
            return false;
        }
        DIRECT.store(true, Ordering::Relaxed);
        DIRECT_COLOURS.store(colours as u8, Ordering::Relaxed);
        crate::generated::retarget_attributes(true, colours);
        crate::callsites::mirror();
    } else if DIRECT.swap(false, Ordering::Relaxed) {
        let idle = crate::config::started_off() || followed == 0;
        crate::generated::retarget_attributes(idle, Colours::Driver);
        crate::callsites::mirror();
    }
    true
}

/// At MakeCurrent: the driver is loaded; from now on the slots follow TRACKING.
pub fn arm() {
    let mut armed = SWITCH.lock().unwrap_or_else(|e| e.into_inner());
    if !*armed {
        *armed = true;
        apply(true);
    }
}

/// Counts a context in or out of TRACKING (`start`: in), switching the slots when it
/// reaches or leaves zero.
pub fn track(start: bool) {
    let armed = SWITCH.lock().unwrap_or_else(|e| e.into_inner());
    let before = if start { TRACKING.fetch_add(1, Ordering::AcqRel) } else { TRACKING.fetch_sub(1, Ordering::AcqRel) };
    let after = if start { before + 1 } else { before - 1 };
    let direct_changes = DIRECT.load(Ordering::Relaxed) && (before == 1) != (after == 1);
    if (before == 0) != (after == 0) || direct_changes {
        apply(*armed);
    }
}

#[cfg(test)]
mod tests {
    use super::Colours;
    use crate::generated::{retarget, REALS, SLOTS, SLOT_NAMES};
    use core::ffi::c_void;
    use std::sync::atomic::Ordering;

    extern "C" fn stand_in() {}

    /// `retarget` gives the hooks their way to the driver (REALS) whichever way the slot points;
    /// before this was filled, every forwarded call looked the driver's table up again.
    #[test]
    fn retarget_fills_the_hooks_way_to_the_driver() {
        let fake = stand_in as *const c_void;
        // SAFETY: the resolver returns null or one valid function address; the table is only
        // compared, never called (its glNormal3f entry would not have the right signature).
        let r = unsafe {
            crate::real::RealGl::load(&mut |n| {
                if n == c"glNormal3f" || n == c"glColor3f" {
                    fake
                } else {
                    core::ptr::null()
                }
            })
        };
        let i = SLOT_NAMES.iter().position(|(n, _)| *n == "glNormal3f").expect("glNormal3f is slotted");
        let j = SLOT_NAMES.iter().position(|(n, _)| *n == "glVertex3f").expect("glVertex3f is slotted");
        retarget(&r, false, false, false);
        assert_eq!(
            REALS[i].load(Ordering::Relaxed),
            fake as *mut c_void,
            "hooked slot: REALS holds the driver's function"
        );
        assert_ne!(
            SLOTS[i].load(Ordering::Relaxed),
            fake as *mut c_void,
            "hooked slot: the trampoline goes to the hook"
        );
        assert!(REALS[j].load(Ordering::Relaxed).is_null(), "a function the driver lacks stays null");
        retarget(&r, true, false, true);
        assert_eq!(
            SLOTS[i].load(Ordering::Relaxed),
            fake as *mut c_void,
            "followed-only slot, nothing followed: the driver's"
        );
        assert_eq!(REALS[i].load(Ordering::Relaxed), fake as *mut c_void);
        // The attribute slots alone: to the hooks and back to the driver.
        crate::generated::retarget_attributes(false, Colours::Driver);
        assert_ne!(SLOTS[i].load(Ordering::Relaxed), fake as *mut c_void, "attributes to their hooks");
        crate::generated::retarget_attributes(true, Colours::Driver);
        assert_eq!(SLOTS[i].load(Ordering::Relaxed), fake as *mut c_void, "attributes to the driver");
        // glColor's as told: with the others, at its hook, or at the lane's watch.
        let k = SLOT_NAMES.iter().position(|(n, _)| *n == "glColor3f").expect("glColor3f is slotted");
        crate::generated::retarget_attributes(false, Colours::Driver);
        let hook_again = SLOTS[k].load(Ordering::Relaxed);
        assert_eq!(REALS[k].load(Ordering::Relaxed), fake as *mut c_void);
        assert_ne!(hook_again, fake as *mut c_void, "glColor at its hook");
        crate::generated::retarget_attributes(true, Colours::Hooks);
        assert_eq!(SLOTS[k].load(Ordering::Relaxed), hook_again, "kept at its hook");
        assert_eq!(SLOTS[i].load(Ordering::Relaxed), fake as *mut c_void, "the others to the driver");
        crate::generated::retarget_attributes(true, Colours::Watch);
        let watch = SLOTS[k].load(Ordering::Relaxed);
        assert!(watch != hook_again && !std::ptr::eq(watch, fake as *mut c_void), "glColor at its watch");
        crate::generated::retarget_attributes(true, Colours::Driver);
        assert_eq!(SLOTS[k].load(Ordering::Relaxed), fake as *mut c_void, "glColor to the driver");
        retarget(&r, false, false, false);
    }
}
