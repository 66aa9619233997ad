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
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// The vertex-attribute slots point at the driver while the one followed context draws a
/// primitive whose attributes celgl does not need ([`direct_attributes`]). Global because
/// the slots are; changed only under [`SWITCH`].
static DIRECT: AtomicBool = AtomicBool::new(false);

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
    crate::generated::retarget(crate::real::gl(), off || followed == 0, off, off || followed == 0 || direct);
    crate::callsites::mirror();
}

/// `on`: points the vertex-attribute slots (glVertex, glNormal, glColor, glTexCoord) at the
/// driver, so a primitive's vertices cost nothing in celgl; true when done, which needs the
/// slots armed and exactly one followed context (the caller's: every other thread's hooks
/// would forward anyway). `!on`: back to the hooks (where a context is followed). While
/// direct, the model's current attributes are stale: the caller reads them back after.
/// Another context becoming followed meanwhile puts the hooks back ([`track`]).
pub fn direct_attributes(on: bool) -> bool {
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
        crate::generated::retarget_attributes(true);
        crate::callsites::mirror();
    } else if DIRECT.swap(false, Ordering::Relaxed) {
        crate::generated::retarget_attributes(crate::config::started_off() || followed == 0);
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
        let r =
            unsafe { crate::real::RealGl::load(&mut |n| if n == c"glNormal3f" { fake } else { core::ptr::null() }) };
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
        crate::generated::retarget_attributes(false);
        assert_ne!(SLOTS[i].load(Ordering::Relaxed), fake as *mut c_void, "attributes to their hooks");
        crate::generated::retarget_attributes(true);
        assert_eq!(SLOTS[i].load(Ordering::Relaxed), fake as *mut c_void, "attributes to the driver");
        retarget(&r, false, false, false);
    }
}
