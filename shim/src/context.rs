//! Per-context state and which context is current on each thread.
//!
//! A GL context is current on at most one thread at a time, so its state lives in that
//! thread's slot while current (no lock on the hot path) and is parked in the registry while
//! not. MakeCurrent moves it between the two.

use crate::config;
use crate::draw::Draw;
use celgl::ops::{DisplayLists, StateOp};
use celgl::state::GlState;
use std::cell::RefCell;
use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex, MutexGuard};

/// The display lists of one share group (contexts created sharing lists share this).
pub type SharedLists = Arc<Mutex<DisplayLists>>;

/// Everything celgl keeps for one GL context.
pub struct Context {
    /// Which context this is (the window system's handle), 0 before any MakeCurrent was seen.
    pub key: usize,
    /// The fixed-function state as the program set it.
    pub state: GlState,
    /// The drawing side: ramps, the primitive in progress.
    pub draw: Draw,
    /// Set after an internal failure: every call of this context passes through from then on.
    pub broken: bool,
    /// The state effects of this share group's display lists.
    pub lists: SharedLists,
    /// A list begun with GL_COMPILE_AND_EXECUTE: compiled only, then called at glEndList so
    /// that its execution is shaded like any glCallList.
    pub deferred_execute: Option<u32>,
    /// A primitive abandoned after an internal failure: put back after the program's glEnd.
    pub pending_restore: Option<crate::draw::PendingRestore>,
}

impl Context {
    fn new(key: usize) -> Box<Context> {
        install_quiet_hook();
        let lists = with_groups(|g| g.get(&key).cloned()).unwrap_or_default();
        Box::new(Context {
            key,
            state: GlState::default(),
            draw: Draw::new(),
            broken: false,
            lists,
            deferred_execute: None,
            pending_restore: None,
        })
    }

    /// The share group's lists, locked (a panic elsewhere cannot leave them half-updated in
    /// a way that matters, so a poisoned lock is taken over).
    pub fn lists(&self) -> MutexGuard<'_, DisplayLists> {
        self.lists.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A state call: recorded into the list being compiled, and applied to the model unless
    /// the list is only compiled.
    pub fn track(&mut self, op: StateOp) {
        if self.state.list_mode.is_some() {
            self.lists().record(op.clone());
            if self.state.compiling_only() {
                return;
            }
        }
        self.state.apply(&op);
    }
}

/// Which share group each context belongs to, by handle. Global because sharing is between
/// contexts, which can be current on any thread; taken only at create and destroy time.
static GROUPS: Mutex<Option<HashMap<usize, SharedLists>>> = Mutex::new(None);

fn with_groups<R>(f: impl FnOnce(&mut HashMap<usize, SharedLists>) -> R) -> R {
    let mut g = GROUPS.lock().unwrap_or_else(|e| e.into_inner());
    f(g.get_or_insert_with(HashMap::new))
}

/// Called after a context is created: `share` (0: none) is the context it shares lists with.
pub fn created(key: usize, share: usize) {
    if key == 0 {
        return;
    }
    // The share context's group: registered at its creation, or taken from its state.
    let of_share = if share == 0 {
        None
    } else {
        with_groups(|g| g.get(&share).cloned())
            .or_else(|| with_parked(|p| p.get(&share).map(|c| c.lists.clone())))
            .or_else(|| {
                CURRENT
                    .try_with(|slot| {
                        slot.try_borrow()
                            .ok()
                            .and_then(|s| s.as_ref().filter(|c| c.key == share).map(|c| c.lists.clone()))
                    })
                    .ok()
                    .flatten()
            })
    };
    let group = of_share.unwrap_or_default();
    with_groups(|g| {
        if share != 0 {
            g.entry(share).or_insert_with(|| group.clone());
        }
        g.insert(key, group);
    });
}

/// Contexts not current on any thread, by handle. Global because contexts move between
/// threads; the mutex is taken only in MakeCurrent and Destroy, never per draw call.
static PARKED: Mutex<Option<HashMap<usize, Box<Context>>>> = Mutex::new(None);

thread_local! {
    /// The context current on this thread.
    static CURRENT: RefCell<Option<Box<Context>>> = const { RefCell::new(None) };
}

fn with_parked<R>(f: impl FnOnce(&mut HashMap<usize, Box<Context>>) -> R) -> R {
    let mut g = PARKED.lock().unwrap_or_else(|e| e.into_inner());
    f(g.get_or_insert_with(HashMap::new))
}

/// Called after a successful MakeCurrent of `key` (0: no context) on this thread.
pub fn make_current(key: usize) {
    let _ = CURRENT.try_with(|slot| {
        let Ok(mut slot) = slot.try_borrow_mut() else {
            return;
        };
        if slot.as_ref().map(|c| c.key) == Some(key) && key != 0 {
            return;
        }
        let old = slot.take();
        let new = (key != 0).then(|| with_parked(|p| p.remove(&key)).unwrap_or_else(|| Context::new(key)));
        if let Some(old) = old {
            if old.key != 0 {
                with_parked(|p| p.insert(old.key, old));
            }
        }
        *slot = new;
    });
}

/// Called when a context is destroyed: its state goes (its GL objects die with it).
pub fn destroy(key: usize) {
    with_parked(|p| p.remove(&key));
    with_groups(|g| g.remove(&key));
    let _ = CURRENT.try_with(|slot| {
        if let Ok(mut slot) = slot.try_borrow_mut() {
            if slot.as_ref().map(|c| c.key) == Some(key) {
                *slot = None;
            }
        }
    });
}

/// After the program's glEnd on a context that failed inside that primitive: put back what
/// the abandoned primitive changed.
pub fn finish_abandoned_primitive() {
    let pending = CURRENT
        .try_with(|slot| slot.try_borrow_mut().ok().and_then(|mut s| s.as_mut().and_then(|c| c.pending_restore.take())))
        .ok()
        .flatten();
    if let Some(p) = pending {
        let _ = catch_unwind(AssertUnwindSafe(|| p.run()));
    }
}

thread_local! {
    /// Set while celgl's own code runs on this thread, so the panic hook stays quiet about
    /// celgl's (caught and logged) panics and leaves the program's own to its hook.
    static IN_CELGL: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Installs, once, a panic hook that is silent for panics inside celgl (they are caught and
/// logged) and hands every other panic to the hook that was there before.
fn install_quiet_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !IN_CELGL.try_with(|f| f.get()).unwrap_or(false) {
                previous(info);
            }
        }));
    });
}

/// Runs `f` on the current context. None when there is nothing to do it on (no context
/// slot, re-entered, context broken, thread exiting) or when `f` panicked: the caller then
/// passes the call through. A panic marks the context broken and is logged once.
#[inline]
pub fn with_current<R>(f: impl FnOnce(&mut Context) -> R) -> Option<R> {
    CURRENT
        .try_with(|slot| {
            let mut slot = slot.try_borrow_mut().ok()?;
            let ctx = slot.get_or_insert_with(|| Context::new(0));
            if ctx.broken {
                return None;
            }
            let _ = IN_CELGL.try_with(|f| f.set(true));
            let r = catch_unwind(AssertUnwindSafe(|| f(ctx)));
            let _ = IN_CELGL.try_with(|f| f.set(false));
            match r {
                Ok(r) => Some(r),
                Err(e) => {
                    ctx.broken = true;
                    let msg = e
                        .downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| e.downcast_ref::<String>().cloned())
                        .unwrap_or_default();
                    config::log(&format!("internal error ({msg}); context {:#x} passes through from now on", ctx.key));
                    let st = &ctx.state;
                    let draw = &mut ctx.draw;
                    ctx.pending_restore = catch_unwind(AssertUnwindSafe(|| draw.abandon(st))).ok().flatten();
                    None
                }
            }
        })
        .ok()
        .flatten()
}
