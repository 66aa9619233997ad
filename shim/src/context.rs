//! Per-context state and which context is current on each thread.
//!
//! A GL context is current on at most one thread at a time, so its state lives in that
//! thread's slot while current (no lock on the hot path) and is parked in the registry while
//! not. MakeCurrent moves it between the two.

use crate::config;
use crate::draw::Draw;
use crate::lists::Lists;
use celgl::gl as e;
use celgl::ops::StateOp;
use celgl::state::GlState;
use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

/// The display lists of one share group (contexts created sharing lists share this).
pub type SharedLists = Arc<Mutex<Lists>>;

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
    /// A list begun with e::COMPILE_AND_EXECUTE: compiled only, then called at glEndList so
    /// that its execution is shaded like any glCallList.
    pub deferred_execute: Option<u32>,
    /// A primitive abandoned after an internal failure: put back after the program's glEnd.
    pub pending_restore: Option<crate::draw::PendingRestore>,
    /// Counted in [`TRACKING`]: this context's current attributes are being followed.
    tracked: bool,
    /// mode=off when the program started (fixed: see `config::started_off`).
    off: bool,
    /// Whether `state.unit_limit` holds the driver's limit (asked at the first glActiveTexture
    /// of a unit other than 0).
    unit_limit_known: bool,
    /// Whether `state.combine4` holds the driver's answer.
    combine4_known: bool,
    /// Material properties (bits as `Fast::material_pending`) the hooks kept from the driver
    /// (`Fast::material_deferred`) that the model holds but the driver has not been given yet:
    /// given from the model at the next call made while the context is current
    /// ([`driver_materials_out`]).
    driver_materials: u8,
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
            tracked: false,
            off: config::started_off(),
            unit_limit_known: false,
            combine4_known: false,
            driver_materials: 0,
        })
    }

    /// The share group's lists, locked (a panic elsewhere cannot leave them half-updated in
    /// a way that matters, so a poisoned lock is taken over).
    pub fn lists(&self) -> MutexGuard<'_, Lists> {
        self.lists.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Before a glActiveTexture of `unit` (outside glBegin/glEnd: its export's prologue forwards
    /// it alone there): the first time a unit other than 0 is selected, how many units the
    /// driver accepts, so that the model rejects a unit past them as GL does and follows one
    /// past its own 32 as the active unit.
    pub fn learn_unit_limit(&mut self, unit: u32) {
        if self.unit_limit_known || unit == e::TEXTURE0 {
            return;
        }
        self.unit_limit_known = true;
        let mut n = 0i32;
        crate::real::call!(glGetIntegerv(e::prefixed::GL_MAX_TEXTURE_UNITS, &mut n));
        let mut limit = n.max(1) as usize;
        // GL 2.0's limits, asked only of a driver that says it is GL 2.0 or later (an older
        // one would answer GL_INVALID_ENUM, an error the program never made).
        if gl_version() >= (2, 0) {
            for pname in [e::prefixed::GL_MAX_TEXTURE_COORDS, e::prefixed::GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS] {
                let mut k = 0i32;
                crate::real::call!(glGetIntegerv(pname, &mut k));
                limit = limit.max(k.max(0) as usize);
            }
        }
        self.state.unit_limit = limit;
        self.state.touch();
    }

    /// Before a glTexEnv(GL_TEXTURE_ENV_MODE, GL_COMBINE4_NV): the first time, whether the
    /// driver has NV_texture_env_combine4 (without it GL rejects the mode, and so must the model).
    pub fn learn_combine4(&mut self) {
        if self.combine4_known {
            return;
        }
        self.combine4_known = true;
        // A core or forward-compatible context has no GL_EXTENSIONS string (asking is
        // GL_INVALID_ENUM, an error the program would see first) and no fixed-function texture
        // environment either.
        if !extensions_string() {
            return;
        }
        self.state.combine4 = gl_string(e::EXTENSIONS)
            .is_some_and(|x| x.split_ascii_whitespace().any(|n| n == "GL_NV_texture_env_combine4"));
    }

    /// A state call: recorded into the list being compiled, and applied to the model unless
    /// the list is only compiled.
    pub fn track(&mut self, op: StateOp) {
        if self.state.list_mode.is_some() {
            self.draw.crease_recorded(&op);
            self.lists().record(op.clone());
            if self.state.compiling_only() {
                return;
            }
        }
        let lit = self.state.lighting.enabled;
        self.state.apply(&op);
        if lit && !self.state.lighting.enabled && self.state.list_mode.is_none() {
            // Screen outlines copy the lit depth (never while a list compiles: the copy would
            // be compiled into it).
            self.draw.screen_lighting_off();
        }
    }
}

impl Drop for Context {
    /// A context going away (destroyed, or its thread exiting while it is current) stops
    /// counting in the hot path's counters.
    fn drop(&mut self) {
        if self.tracked {
            crate::slots::track(false);
        }
        // Nothing may be drawn or put back on a context that is going away.
        self.draw.forget();
        if let Some(p) = self.pending_restore.take() {
            p.forget();
        }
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
                THREAD
                    .try_with(|t| {
                        t.slot
                            .try_borrow()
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

/// A thread's share of celgl: its current context and the hot hooks' state, in one
/// thread-local so that a hook costs one thread-local lookup. Rust's thread-locals in a shared
/// library are general-dynamic (a `__tls_get_addr` call each) and stable Rust cannot ask for
/// the initial-exec model, so on x86-64 the hooks find this through [`ie`], an initial-exec
/// pointer of celgl's own (two instructions), and fall back to the thread-local.
///
/// The model belongs to the context, not the thread: a thread that exits with a context
/// still current parks it, as MakeCurrent would, so the context made current elsewhere later
/// keeps its state.
pub struct Thread {
    /// The per-vertex hooks' state (see [`Fast`]).
    pub fast: Fast,
    /// The context current on this thread.
    slot: RefCell<Option<Box<Context>>>,
}

impl Drop for Thread {
    fn drop(&mut self) {
        ie::set(core::ptr::null()); // from here on the hooks go the thread-local's way (gone)
        let Some(mut c) = self.slot.get_mut().take() else { return };
        if c.key == 0 {
            return; // never made current through a hooked MakeCurrent: nothing to find it by
        }
        let fast = &self.fast;
        let _ = catch_unwind(AssertUnwindSafe(|| {
            if !c.broken {
                sync_in_from(fast, &mut c, false); // the fast path's attributes
            }
            update_tracking(&mut c, false);
        }));
        // No GL call here: the driver's own per-thread state may be gone already. A pending
        // batch stays pending and is drawn by the next call on the context, wherever it is.
        with_parked(|p| p.insert(c.key, c));
    }
}

thread_local! {
    /// This thread's current context and hot-hook state.
    static THREAD: Thread = const {
        Thread {
            fast: Fast {
                vertex_slow: Cell::new(false),
                attr_mode: Cell::new(FORWARD),
                color_mode: Cell::new(FORWARD),
                color_dirty: Cell::new(false),
                normal: Cell::new([0.0, 0.0, 1.0]),
                color: Cell::new([1.0; 4]),
                texcoord: Cell::new([0.0, 0.0, 0.0, 1.0]),
                in_celgl: Cell::new(false),
                made_current: Cell::new(false),
                lane: Cell::new(NO_LANE),
                lane_budget: Cell::new(0),
                lane_generation: Cell::new(0),
                lane_open: Cell::new(false),
                lane_done: Cell::new(0),
                lane_direct: Cell::new(false),
                lane_material: Cell::new(0),
                material_pending: Cell::new(0),
                material_values: [const { Cell::new([0.0; 4]) }; 6],
                material_deferred: Cell::new(0),
                color_watch: Cell::new(0),
            },
            slot: RefCell::new(None),
        }
    };
}

/// Runs `f` on this thread's [`Thread`]; None while the thread-local is gone (thread exit).
#[inline(always)]
fn with_thread<R>(f: impl FnOnce(&Thread) -> R) -> Option<R> {
    let mut p = ie::get();
    if p.is_null() {
        p = thread_address();
        if p.is_null() {
            return None;
        }
    }
    // SAFETY: `p` is the address of this thread's THREAD: from `ie`, which holds null or that
    // address, stored by `thread_address` while it was alive and cleared first thing in its
    // destructor, or from `thread_address` just now. It stays alive until this thread's
    // thread-local destructors run, never during `f`; only shared references are made (its
    // fields are Cells and a RefCell), on this thread.
    Some(f(unsafe { &*p }))
}

/// The address of this thread's THREAD through the thread-local (null once it is gone), noted
/// in `ie` for the next lookup: the first time on a thread, or every time where there is no
/// initial-exec pointer. Out of line and closure-free, so the hooks' arguments stay in their
/// registers on the fast path.
#[cold]
#[inline(never)]
fn thread_address() -> *const Thread {
    THREAD
        .try_with(|t| {
            ie::set(t);
            t as *const Thread
        })
        .unwrap_or(core::ptr::null())
}

/// Runs `f` on this thread's hot-hook state; None while the thread-local is gone (thread exit).
#[inline(always)]
pub fn with_fast<R>(f: impl FnOnce(&Fast) -> R) -> Option<R> {
    with_thread(|t| f(&t.fast))
}

/// The thread's [`Thread`] address in an initial-exec thread-local of celgl's own, defined in
/// assembly (stable Rust has no `#[thread_local]` static): read with one GOT load and one
/// %fs-relative load. Initial-exec is valid for a library loaded at start-up (LD_PRELOAD, or
/// linked): the dynamic linker gives it static TLS space; glibc's surplus covers these 8
/// bytes if the library is ever dlopen()ed. Only this module touches the symbol (global for the
/// other codegen units the accessors are inlined into, hidden: not exported from the library).
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
mod ie {
    use super::Thread;

    core::arch::global_asm!(
        ".section .tbss,\"awT\",@nobits",
        ".p2align 3",
        ".globl celgl_ie_thread",
        ".hidden celgl_ie_thread",
        ".type celgl_ie_thread,@object",
        ".size celgl_ie_thread,8",
        "celgl_ie_thread:",
        ".zero 8",
        ".text",
    );

    /// This thread's pointer (null until [`set`]).
    #[inline(always)]
    pub fn get() -> *const Thread {
        let p: *const Thread;
        // SAFETY: reads the calling thread's 8-byte TLS slot defined above through its
        // initial-exec offset (the linker's GOT entry): no writes, no stack, flags untouched.
        unsafe {
            core::arch::asm!(
                "mov {p}, qword ptr [rip + celgl_ie_thread@GOTTPOFF]",
                "mov {p}, qword ptr fs:[{p}]",
                p = out(reg) p,
                options(nostack, readonly, preserves_flags),
            );
        }
        p
    }

    /// Sets this thread's pointer.
    #[inline(always)]
    pub fn set(t: *const Thread) {
        // SAFETY: writes the calling thread's own 8-byte TLS slot defined above (initial-exec
        // offset from the GOT); nothing else refers to it.
        unsafe {
            core::arch::asm!(
                "mov {o}, qword ptr [rip + celgl_ie_thread@GOTTPOFF]",
                "mov qword ptr fs:[{o}], {t}",
                o = out(reg) _,
                t = in(reg) t,
                options(nostack, preserves_flags),
            );
        }
    }
}

/// Elsewhere: no pointer, every lookup through the thread-local.
#[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
mod ie {
    use super::Thread;

    #[inline(always)]
    pub fn get() -> *const Thread {
        core::ptr::null()
    }

    #[inline(always)]
    pub fn set(_: *const Thread) {}
}

fn with_parked<R>(f: impl FnOnce(&mut HashMap<usize, Box<Context>>) -> R) -> R {
    let mut g = PARKED.lock().unwrap_or_else(|e| e.into_inner());
    f(g.get_or_insert_with(HashMap::new))
}

/// Called after a successful MakeCurrent of `key` (0: no context) on this thread.
pub fn make_current(key: usize) {
    crate::slots::arm();
    // A primitive left unfinished with its attributes going straight to the driver: the
    // hooks again (the context that began it reads them back at its glEnd, if ever).
    crate::slots::direct_attributes(false, crate::slots::Colours::Driver);
    config::install_toggle_signal();
    let _ = THREAD.try_with(|t| {
        let Ok(mut slot) = t.slot.try_borrow_mut() else {
            return;
        };
        if slot.as_ref().map(|c| c.key) == Some(key) && key != 0 {
            return;
        }
        let mut old = slot.take();
        if let Some(o) = old.as_mut() {
            if !o.broken {
                sync_in_from(&t.fast, o, false); // its current attributes live in the fast path while current
            }
            update_tracking(o, false); // not current: nothing to follow
        }
        let mut new = (key != 0).then(|| {
            with_parked(|p| p.remove(&key)).unwrap_or_else(|| {
                CONTEXTS_SEEN.fetch_add(1, Ordering::Relaxed);
                Context::new(key)
            })
        });
        if key != 0 && !t.fast.made_current.replace(true) {
            THREADS_SEEN.fetch_add(1, Ordering::Relaxed);
        }
        if let Some(old) = old {
            if old.key != 0 {
                with_parked(|p| p.insert(old.key, old));
            }
        }
        sync_out_to(&t.fast, new.as_deref_mut());
        *slot = new;
    });
}

/// Contexts celgl has followed, and threads that made one current: for the report. Global:
/// counts of the process; only ever incremented.
pub static CONTEXTS_SEEN: AtomicUsize = AtomicUsize::new(0);
pub static THREADS_SEEN: AtomicUsize = AtomicUsize::new(0);

/// The counts of every context not current on another thread (this thread's and the parked
/// ones), summed, for the report: (what celgl did, what the program drew with).
pub fn counts() -> (crate::draw::Stats, crate::census::Census) {
    let mut stats = crate::draw::Stats::default();
    let mut census = crate::census::Census::default();
    let _ = THREAD.try_with(|t| {
        if let Ok(slot) = t.slot.try_borrow() {
            if let Some(c) = slot.as_ref() {
                stats.add(&c.draw.stats);
                stats.program_binds += c.draw.program_binds();
                census.add(&c.draw.census);
            }
        }
    });
    with_parked(|p| {
        for c in p.values() {
            stats.add(&c.draw.stats);
            stats.program_binds += c.draw.program_binds();
            census.add(&c.draw.census);
        }
    });
    (stats, census)
}

/// Called when a context is destroyed: its state goes (its GL objects die with it).
pub fn destroy(key: usize) {
    with_parked(|p| p.remove(&key));
    with_groups(|g| g.remove(&key));
    let _ = THREAD.try_with(|t| {
        if let Ok(mut slot) = t.slot.try_borrow_mut() {
            if slot.as_ref().map(|c| c.key) == Some(key) {
                if let Some(c) = slot.as_mut() {
                    fold_lane(&t.fast, c, false); // a lane primitive in progress: adopted, then dropped with it
                    update_tracking(c, false);
                }
                *slot = None;
                sync_out_to(&t.fast, None);
            }
        }
    });
}

/// After the program's glEnd on a context that failed inside that primitive: put back what
/// the abandoned primitive changed.
pub fn finish_abandoned_primitive() {
    let pending = THREAD
        .try_with(|t| t.slot.try_borrow_mut().ok().and_then(|mut s| s.as_mut().and_then(|c| c.pending_restore.take())))
        .ok()
        .flatten();
    if let Some(p) = pending {
        let _ = catch_unwind(AssertUnwindSafe(|| p.run()));
    }
}

/// Installs, once, a panic hook that is silent for panics inside celgl (they are caught and
/// logged) and hands every other panic to the hook that was there before.
fn install_quiet_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !with_fast(|f| f.in_celgl.get()).unwrap_or(false) {
                previous(info);
            }
        }));
    });
}

/// What the per-vertex hooks do with an attribute, decided after every slow-path call.
pub const FORWARD: u8 = 0; // remember it and let it reach the driver
pub const CONSUME: u8 = 1; // remember it; the shim supplies it to the driver itself
pub const SLOW: u8 = 2; // the state model must see it now (a list compiles, colour material on a CPU path)
/// glColor under colour material while no CPU path colours vertices: remember it and let it
/// reach the driver; the model takes the last one (the material tracks it) at the next call
/// that reaches the context (`Fast::color_dirty`). Only the last colour matters there: the
/// tracked material is the current colour, and a glMaterial comes through that call.
pub const TRACK: u8 = 3;

/// The current context's current attributes and what the hot hooks must do, per thread, so
/// that glNormal/glColor/glTexCoord/glVertex outside shaded primitives cost one thread-local
/// load and store (part of [`Thread`], const-initialised). The context's `GlState` is brought
/// up to date from it on every slow-path call.
pub struct Fast {
    /// A shaded primitive is in progress: vertices take the slow path.
    pub vertex_slow: Cell<bool>,
    /// For glNormal and glTexCoord: FORWARD, CONSUME or SLOW.
    pub attr_mode: Cell<u8>,
    /// For glColor: FORWARD, CONSUME, SLOW or TRACK.
    pub color_mode: Cell<u8>,
    /// A glColor in TRACK mode since the model last took the colour.
    pub color_dirty: Cell<bool>,
    pub normal: Cell<[f32; 3]>,
    pub color: Cell<[f32; 4]>,
    pub texcoord: Cell<[f32; 4]>,
    /// Set while celgl's own code runs on this thread, so the panic hook stays quiet about
    /// celgl's (caught and logged) panics and leaves the program's own to its hook.
    in_celgl: Cell<bool>,
    /// This thread has made a context current (counted once in THREADS_SEEN).
    made_current: Cell<bool>,
    /// The glBegin lane ([`lane_begin`]): the mode it takes ([`NO_LANE`]: none), how many
    /// more primitives, under which settings generation (`crate::draw::Lane`).
    lane: Cell<u32>,
    lane_budget: Cell<u32>,
    lane_generation: Cell<u32>,
    /// A lane primitive is between glBegin and glEnd.
    lane_open: Cell<bool>,
    /// Lane primitives begun since the context's drawing side last took them in.
    lane_done: Cell<u32>,
    /// The lane's primitives send their vertex attributes straight to the driver now
    /// ([`LANE_STREAK`]).
    lane_direct: Cell<bool>,
    /// The material properties a glMaterial between the lane's primitives may set and be
    /// taken by the hooks alone ([`lane_material`]): those the kept program reads from the
    /// attributes where `Draw::lane_material_ok` when the lane was published, else none.
    lane_material: Cell<u8>,
    /// The glMaterials [`lane_material`] took, for the model at the next call that reaches
    /// the context ([`materials_in`]): bit `3 * face + property` (emission, ambient, diffuse)
    /// says `material_values` holds that property's last value. Only the last matters: a
    /// material property is its last value, and the properties are independent.
    material_pending: Cell<u8>,
    material_values: [Cell<[f32; 4]>; 6],
    /// Of those, the ones a glMaterialfv the hooks did not hand to the driver either
    /// ([`lane_material`] with `defer`): the driver takes them from the model later, so that
    /// its vertices do not carry the material (Mesa puts a glMaterial between primitives into
    /// every vertex after it, and reallocates its vertex store as the layout changes: the
    /// benchmark's material scene ran 1.4x stock's time for it). No undeferred glMaterial is
    /// taken while any is, so the driver gets the calls in the program's order.
    material_deferred: Cell<u8>,
    /// Under TRACK, what a glColor that changes the colour must be taken to the context for
    /// (`Draw::colour_watch`, published with the lane): [`WATCH_NOW`] (a primitive whose band
    /// colours travel flat is in progress), [`WATCH_LANE`] (the lane's primitives draw so:
    /// while one is open, `lane_open`), or 0. The drawing side then interpolates the colours
    /// from the next primitive on (`Draw::colour_call`).
    pub color_watch: Cell<u8>,
}

impl Fast {
    /// A lane primitive is between glBegin and glEnd (`lane_open`).
    #[inline(always)]
    pub fn lane_open(&self) -> bool {
        self.lane_open.get()
    }
}

/// [`Fast::color_watch`]: the drawing side's primitive in progress takes its colours flat.
pub const WATCH_NOW: u8 = 1;
/// [`Fast::color_watch`]: the glBegin lane's primitives take their colours flat.
pub const WATCH_LANE: u8 = 2;

/// No glBegin lane (not a primitive mode).
const NO_LANE: u32 = u32::MAX;

/// glBegin's lane: while nothing has reached the current context's drawing side since it
/// said the next primitive of this mode would be planned, bound and counted as the last
/// (`crate::draw::Draw::lane`), the hooks only count it, mark it begun (for the exports GL
/// forbids inside it) and let the caller hand the glBegin to the driver: a few loads and
/// stores where the drawing side's fast lane costs some 300 instructions. True: taken.
#[inline(always)]
pub fn lane_begin(mode: u32) -> bool {
    with_thread(|t| {
        let f = &t.fast;
        let budget = f.lane_budget.get();
        if f.lane.get() != mode || budget == 0 || f.lane_open.get() || f.lane_generation.get() != config::generation() {
            return false;
        }
        f.lane_budget.set(budget - 1);
        f.lane_open.set(true);
        let done = f.lane_done.get().wrapping_add(1);
        f.lane_done.set(done);
        if done == LANE_STREAK {
            lane_direct(f);
        }
        true
    })
    .unwrap_or(false)
}

/// [`lane_begin`] where it takes the glBegin without calling anything: the thread's pointer
/// set (`ie`), the lane open for `mode`, and this primitive not the one that ends its streak
/// ([`LANE_STREAK`]). False: nothing changed, and the caller takes the general way (`lane_begin`,
/// then the drawing side) in a tail call, so that the hook keeps its argument in its register
/// and needs no stack frame.
#[inline(always)]
pub fn lane_begin_quick(mode: u32) -> bool {
    let Some(f) = fast_ie() else { return false };
    let budget = f.lane_budget.get();
    let done = f.lane_done.get().wrapping_add(1);
    if f.lane.get() != mode
        || budget == 0
        || f.lane_open.get()
        || done == LANE_STREAK
        || f.lane_generation.get() != config::generation()
    {
        return false;
    }
    f.lane_budget.set(budget - 1);
    f.lane_open.set(true);
    f.lane_done.set(done);
    true
}

/// [`lane_end`] through the thread's pointer alone: Some(whether it took the glEnd) where the
/// pointer is set, None where the caller takes the general way ([`lane_end`]).
#[inline(always)]
pub fn lane_end_quick() -> Option<bool> {
    fast_ie().map(|f| f.lane_open.replace(false))
}

/// [`lane_primitive_open`] through the thread's pointer alone (None where it is not set: the
/// caller takes the general way), for the `watch_` functions' fast path.
#[inline(always)]
pub fn lane_open_quick() -> Option<bool> {
    fast_ie().map(|f| f.lane_open.get())
}

/// This thread's [`Fast`] through the initial-exec pointer alone (None where it is not set
/// yet: the callers' general way looks the thread up), calling nothing.
#[inline(always)]
fn fast_ie() -> Option<&'static Fast> {
    let t = ie::get();
    // SAFETY: as in `with_thread`: `ie` holds null or this thread's live THREAD, which lives
    // until this thread's thread-local destructors run (which clear `ie` first); the caller
    // uses the reference at once, on this thread, and only shared references are made.
    (!t.is_null()).then(|| unsafe { &(*t).fast })
}

/// glEnd's lane: the lane's primitive in progress ends with nothing having reached the
/// drawing side since its glBegin. True: taken (the caller hands the glEnd to the driver).
#[inline(always)]
pub fn lane_end() -> bool {
    with_thread(|t| t.fast.lane_open.replace(false)).unwrap_or(false)
}

/// Whether this thread's glBegin lane has a primitive between glBegin and glEnd that its
/// context's drawing side does not know of yet (the exports GL forbids there look:
/// `crate::begin_end::rejected`). A thread that never followed a context has none.
#[inline(always)]
pub fn lane_primitive_open() -> bool {
    with_fast(|f| f.lane_open.get()).unwrap_or(false)
}

/// Runs `f` on the current context between two of the glBegin lane's primitives (the lane
/// open for more, none in progress), without taking the lane's primitives in or publishing
/// anything: for a call that changes nothing the lane depends on (`f` checks that and says
/// whether it did the call: false, and the caller takes the usual way). False where there is
/// no such lane or context, or `f` panicked (the context then passes through).
#[inline]
pub fn between_lane_primitives(f: impl FnOnce(&mut Context) -> bool) -> bool {
    with_thread(|t| {
        let fast = &t.fast;
        if fast.lane.get() == NO_LANE || fast.lane_open.get() {
            return false;
        }
        t.run(f, Publish::Quiet).unwrap_or(false)
    })
    .unwrap_or(false)
}

/// glMaterial between two of the glBegin lane's primitives, where the kept program takes the
/// material per vertex from attributes in step with the model (`Fast::lane_material`): the
/// attributes it sets (as `draw::program::material_call`) and the value kept for the model,
/// which takes it at the next call that reaches the context ([`materials_in`]); some 300
/// instructions less than the model's update per call on a program that sets a material
/// before every primitive. True: taken; then with `defer` (a glMaterialfv, whose values these
/// are exactly) the caller hands the call to nobody, the driver gets the property's last value
/// later (`Fast::material_deferred`); without, the caller hands it to the driver. Emission,
/// ambient, diffuse or both of the last, on a valid face only, whose four `values` are read
/// only then; the rest goes the usual way.
#[inline]
pub fn lane_material(face: u32, pname: u32, values: impl FnOnce() -> Option<[f32; 4]>, defer: bool) -> bool {
    with_thread(|t| {
        let f = &t.fast;
        let Some(slots) = lane_takes_material(f, face, pname) else { return false };
        let deferred = f.material_deferred.get();
        if !defer && deferred != 0 {
            // (Undeferred while some are deferred: those reach the driver first, the usual way.)
            return false;
        }
        let (Some(v), Some(attrib)) = (values(), crate::real::gl().glVertexAttrib4fv) else { return false };
        f.material_pending.set(f.material_pending.get() | slots);
        if defer {
            f.material_deferred.set(deferred | slots);
        }
        // One property of one face (the usual call): no loop, so that the hook needs no stack
        // frame and the driver's call ends it.
        let slot = slots.trailing_zeros() as usize;
        match f.material_values.get(slot) {
            Some(cell) if slots & (slots - 1) == 0 => {
                cell.set(v);
                // SAFETY: the driver's glVertexAttrib4fv, with an index below GL 2.0's minimum
                // of 16 attributes and a pointer to the four floats just stored in this
                // thread's cell, which nothing changes while the driver reads them.
                unsafe { attrib(crate::shader::material_attrib(slot), cell.as_ptr().cast()) };
            }
            _ => lane_material_slots(f, slots, v, attrib),
        }
        true
    })
    .unwrap_or(false)
}

/// The material slots a glMaterial(face, pname) sets (bit 3 * face + property, as
/// `Fast::material_pending`) where the glBegin lane takes it: a lane open for all of them,
/// between its primitives. None elsewhere, and for a pname or face it does not take.
#[inline(always)]
fn lane_takes_material(f: &Fast, face: u32, pname: u32) -> Option<u8> {
    // Zero unless a lane is open for it: the first check, so that a program drawing no such
    // run pays a load here.
    let open = f.lane_material.get();
    if open == 0 || f.lane.get() == NO_LANE || f.lane_open.get() {
        return None;
    }
    let slots = crate::shader::material_attr_bits(face, pname);
    (slots != 0 && slots & !open == 0).then_some(slots)
}

/// The driver's glVertexAttrib4fv, for [`lane_material_fv`]'s caller to call last.
pub type AttribFv = unsafe extern "C" fn(u32, *const f32);

/// [`lane_material`] with `defer` for a glMaterialfv of one property of one face (the usual
/// call), without making the call: Some((the driver's glVertexAttrib4fv, the attribute, the
/// four values kept in this thread's cell)) where taken, for the export to call last, so that
/// it needs no stack frame (a tail call). None: not taken here, where the general way
/// ([`lane_material`], then the model) decides, also for a thread whose context was never
/// looked up through the initial-exec pointer yet, or a driver table not loaded yet.
///
/// # Safety
/// `params` is null or holds the four values GL reads for `pname` (every pname taken here).
#[inline(always)]
pub unsafe fn lane_material_fv(face: u32, pname: u32, params: *const f32) -> Option<(AttribFv, u32, *const f32)> {
    let t = ie::get();
    if t.is_null() || params.is_null() {
        return None;
    }
    // SAFETY: as in `with_thread`: `ie` holds null or this thread's live THREAD; only shared
    // references, on this thread.
    let f = unsafe { &(*t).fast };
    let slots = lane_takes_material(f, face, pname)?;
    if slots & (slots - 1) != 0 {
        return None; // several: the general way
    }
    let attrib = crate::real::gl_loaded()?.glVertexAttrib4fv?;
    let slot = slots.trailing_zeros() as usize;
    let cell = f.material_values.get(slot)?;
    // SAFETY: non-null, and by the caller's contract four readable floats.
    cell.set(unsafe { params.cast::<[f32; 4]>().read_unaligned() });
    f.material_pending.set(f.material_pending.get() | slots);
    f.material_deferred.set(f.material_deferred.get() | slots);
    Some((attrib, crate::shader::material_attrib(slot), cell.as_ptr().cast()))
}

/// [`lane_material`]'s attributes for a call that sets several (both faces, or ambient and
/// diffuse).
#[inline(never)]
fn lane_material_slots(f: &Fast, slots: u8, v: [f32; 4], attrib: unsafe extern "C" fn(u32, *const f32)) {
    for slot in crate::shader::material_slots(slots) {
        f.material_values[slot].set(v);
        // SAFETY: the driver's glVertexAttrib4fv, with an index below GL 2.0's minimum of 16
        // attributes and a pointer to four floats.
        unsafe { attrib(crate::shader::material_attrib(slot), v.as_ptr()) };
    }
}

/// The glMaterials [`lane_material`] kept, into the model, and the material attributes (set
/// as they came) in step with it; the deferred ones to the driver where `live` (the context is
/// current: a hook's call on it), else at its next such call. Part of bringing a context up to
/// date from the fast path.
#[cold]
#[inline(never)]
fn materials_in(f: &Fast, ctx: &mut Context, live: bool) {
    for slot in crate::shader::material_slots(f.material_pending.replace(0)) {
        let (face, pname) = crate::shader::material_slot_call(slot);
        ctx.track(StateOp::Material(face, pname, f.material_values[slot].get(), 4));
    }
    ctx.draw.lane_materials_in(&ctx.state);
    ctx.driver_materials |= f.material_deferred.replace(0);
    if live {
        driver_materials_out(ctx);
    }
}

/// Gives the driver the material properties it was kept from (`Context::driver_materials`),
/// from the model, which holds their last values (a property colour material tracks: the
/// model's, which the driver ignores as it ignored the call). The context is current.
#[cold]
#[inline(never)]
fn driver_materials_out(ctx: &mut Context) {
    for slot in crate::shader::material_slots(std::mem::take(&mut ctx.driver_materials)) {
        let (face, pname) = crate::shader::material_slot_call(slot);
        let c = crate::shader::material_slot_value(&ctx.state, slot).to_array();
        crate::real::call!(glMaterialfv(face, pname, c.as_ptr()));
    }
}

/// A colour the hooks took under TRACK, into the model (the material tracks it).
#[cold]
#[inline(never)]
fn tracked_colour_in(f: &Fast, ctx: &mut Context, color: glam::Vec4) {
    f.color_dirty.set(false);
    let s = &mut ctx.state;
    s.set_color(color);
    if s.lighting.color_material && !ctx.draw.is_inside() {
        // Maybe outside a primitive (as `hooks::color_slow`): the next split primitive asks
        // the driver for it first.
        ctx.draw.color_unflushed = true;
    }
}

/// Hands the lane's primitives to the context's drawing side (`Draw::lane_fold`) and closes
/// the lane until the next publication reopens it. Part of bringing a context up to date
/// from the fast path.
#[cold]
#[inline(never)]
fn fold_lane(f: &Fast, ctx: &mut Context, live: bool) -> bool {
    f.lane.set(NO_LANE);
    let done = f.lane_done.replace(0);
    let open = f.lane_open.replace(false);
    let direct = f.lane_direct.replace(false);
    if direct {
        crate::slots::direct_attributes(false, crate::slots::Colours::Driver);
    }
    if done != 0 || open {
        ctx.draw.lane_fold(&ctx.state, done, open, direct);
    }
    let fetch = direct && !open && live;
    if fetch {
        fetch_current_attributes(&mut ctx.state);
    }
    fetch
}

/// Lane primitives in a row, with nothing reaching the drawing side, after which the vertex
/// attribute slots point at the driver for the rest of the run ([`lane_begin`]): switching
/// them costs a lock and some hundred stores, and the read-back when the run ends a flush of
/// the driver's vertex batch, which a run this long repays (some 60 instructions a vertex).
const LANE_STREAK: u32 = 8;

/// The lane's streak is long: the attributes go straight to the driver from here on.
#[cold]
#[inline(never)]
fn lane_direct(f: &Fast) {
    // Only where every attribute hook would just forward (no list compiling, no colour
    // material, no path recording or colouring vertices: see `sync_out_to`).
    let colour = f.color_mode.get();
    let forwarding = f.attr_mode.get() == FORWARD && (colour == FORWARD || colour == TRACK) && !f.vertex_slow.get();
    // Where the lane's colours travel flat, glColor inside a lane primitive goes to its hook,
    // which watches for a change (`Fast::color_watch`).
    let colours = if f.color_watch.get() == 0 { crate::slots::Colours::Driver } else { crate::slots::Colours::Watch };
    if forwarding && crate::slots::direct_attributes(true, colours) {
        f.lane_direct.set(true);
    }
}

/// How many current contexts need their current attributes followed (lighting on, or a list
/// being compiled). While none does, the per-vertex hooks forward at the cost of one relaxed
/// load: no thread-local access at all (a preloaded library's thread-locals go through
/// __tls_get_addr). Global because the hooks must decide before they know their context.
pub static TRACKING: AtomicUsize = AtomicUsize::new(0);

/// Whether a context's current attributes must be followed.
fn needs_tracking(c: &Context) -> bool {
    !c.broken && !c.off && (c.state.lighting.enabled || c.state.list_mode.is_some())
}

/// Starts or stops counting a context in TRACKING. On start, the current colour, normal and
/// texture coordinate (not followed while untracked) are read back from the driver once.
fn update_tracking(c: &mut Context, need: bool) {
    if need == c.tracked {
        return;
    }
    c.tracked = need;
    crate::slots::track(need);
    if need {
        fetch_current_attributes(&mut c.state);
        if c.driver_materials != 0 {
            driver_materials_out(c);
        }
    }
}

/// The driver's glGetString(name), None if it has none.
fn gl_string(name: u32) -> Option<String> {
    let get = crate::real::gl().glGetString?;
    // SAFETY: the real driver's glGetString, called with a valid name while a context is current.
    let p = unsafe { get(name) };
    if p.is_null() {
        return None;
    }
    // SAFETY: GL returns a NUL-terminated static string while a context is current (checked
    // non-null above); it is only read here, before any other GL call.
    Some(unsafe { std::ffi::CStr::from_ptr(p.cast()) }.to_string_lossy().into_owned())
}

/// Whether glGetString(GL_EXTENSIONS) is valid in the current context: not in a core profile
/// (GL 3.2 on: GL_CONTEXT_PROFILE_MASK's core bit) nor a forward-compatible one (GL 3.0 on:
/// GL_CONTEXT_FLAGS' forward-compatible bit). Each query only where its GL version has it.
fn extensions_string() -> bool {
    const CONTEXT_FLAGS: u32 = 0x821E;
    const FORWARD_COMPATIBLE_BIT: i32 = 0x1;
    const CONTEXT_PROFILE_MASK: u32 = 0x9126;
    const CORE_PROFILE_BIT: i32 = 0x1;
    let (major, minor) = gl_version();
    if major >= 3 {
        let mut flags = 0i32;
        crate::real::call!(glGetIntegerv(CONTEXT_FLAGS, &mut flags));
        if flags & FORWARD_COMPATIBLE_BIT != 0 {
            return false;
        }
    }
    if (major, minor) >= (3, 2) {
        let mut mask = 0i32;
        crate::real::call!(glGetIntegerv(CONTEXT_PROFILE_MASK, &mut mask));
        if mask & CORE_PROFILE_BIT != 0 {
            return false;
        }
    }
    true
}

/// The current context's GL version (major, minor) from GL_VERSION; (0, 0) if unreadable.
fn gl_version() -> (u32, u32) {
    let Some(v) = gl_string(e::VERSION) else { return (0, 0) };
    let mut it = v.split(|c: char| !c.is_ascii_digit()).filter(|x| !x.is_empty()).map(|x| x.parse().unwrap_or(0));
    (it.next().unwrap_or(0), it.next().unwrap_or(0))
}

/// Reads the current colour, normal and (unit 0 active) texture coordinate back from the
/// driver into the model (colour material follows the colour, as GL did).
pub fn fetch_current_attributes(s: &mut GlState) {
    if s.list_mode == Some(celgl::gl::COMPILE) {
        return; // the queries would not be compiled, but nothing drawn needs them yet either
    }
    let mut c = [0f32; 4];
    let mut n = [0f32; 3];
    let mut t = [0f32; 4];
    crate::real::call!(glGetFloatv(e::CURRENT_COLOR, c.as_mut_ptr()));
    crate::real::call!(glGetFloatv(e::CURRENT_NORMAL, n.as_mut_ptr()));
    s.set_color(glam::Vec4::from_array(c));
    s.normal = glam::Vec3::from_array(n);
    if s.active_texture == 0 {
        crate::real::call!(glGetFloatv(e::CURRENT_TEXTURE_COORDS, t.as_mut_ptr()));
        s.texcoord = glam::Vec4::from_array(t);
    }
}

/// Copies the fast path's attributes into the model.
/// `live`: the context is the driver's current one (a hook's call on it), so attributes the
/// glBegin lane sent straight to the driver are read back; otherwise (it stops being current
/// or followed) they are read back when it is followed again (`update_tracking`).
/// True when the model's attributes were read back from the driver (the fast path's are then
/// stale until published).
#[inline(always)]
fn sync_in_from(f: &Fast, ctx: &mut Context, live: bool) -> bool {
    sync_attributes_in(f, ctx);
    if f.material_pending.get() != 0 {
        materials_in(f, ctx, live);
    } else if live && ctx.driver_materials != 0 {
        driver_materials_out(ctx);
    }
    f.lane.set(NO_LANE);
    if f.lane_done.get() == 0 && !f.lane_open.get() && !f.lane_direct.get() {
        return false; // nothing to take in (most calls)
    }
    fold_lane(f, ctx, live)
}

/// The fast path's current attributes into the model (a colour under TRACK with its material).
/// Per vertex on the CPU paths: inlined.
#[inline(always)]
fn sync_attributes_in(f: &Fast, ctx: &mut Context) {
    let s = &mut ctx.state;
    s.normal = glam::Vec3::from_array(f.normal.get());
    let color = glam::Vec4::from_array(f.color.get());
    if f.color_dirty.get() {
        tracked_colour_in(f, ctx, color);
    } else {
        s.color = color;
    }
    ctx.state.texcoord = glam::Vec4::from_array(f.texcoord.get());
}

/// Opens the glBegin lane where the drawing side says it may (`Draw::lane`).
fn arm_lane(f: &Fast, c: &Context) {
    let lane = c.draw.lane(&c.state);
    let material = lane.is_some() && c.draw.lane_material_ok(&c.state, 0);
    f.lane_material.set(if material { c.draw.kept_material_attrs() } else { 0 });
    f.lane.set(lane.map_or(NO_LANE, |l| l.mode));
    f.lane_budget.set(lane.map_or(0, |l| l.budget));
    f.lane_generation.set(lane.map_or(0, |l| l.generation));
    f.color_watch.set(c.draw.colour_watch());
}

/// Publishes the model's attributes and the hooks' modes to the fast path, and counts the
/// context in TRACKING when it needs following.
fn sync_out_to(f: &Fast, mut ctx: Option<&mut Context>) {
    if let Some(c) = ctx.as_deref_mut() {
        let need = needs_tracking(c);
        update_tracking(c, need);
    }
    let ctx = ctx.as_deref();
    match ctx {
        Some(c) if !c.broken => {
            let s = &c.state;
            f.normal.set(s.normal.to_array());
            f.color.set(s.color.to_array());
            f.texcoord.set(s.texcoord.to_array());
            f.vertex_slow.set(c.draw.takes_vertices());
            arm_lane(f, c);
            let compiling = s.list_mode.is_some();
            f.attr_mode.set(if compiling {
                SLOW
            } else if c.draw.consumes_attributes() {
                CONSUME
            } else {
                FORWARD
            });
            let cpu_colours = c.draw.consumes_color();
            f.color_mode.set(if compiling || (s.lighting.color_material && cpu_colours) {
                SLOW
            } else if cpu_colours {
                CONSUME
            } else if s.lighting.color_material {
                TRACK
            } else {
                FORWARD
            });
        }
        _ => {
            f.lane.set(NO_LANE);
            f.color_watch.set(0);
            f.vertex_slow.set(false);
            f.attr_mode.set(FORWARD);
            f.color_mode.set(FORWARD);
        }
    }
}

/// Runs `f` on the current context. None when there is nothing to do it on (no context
/// slot, re-entered, context broken, thread exiting) or when `f` panicked: the caller then
/// passes the call through. A panic marks the context broken and is logged once.
#[inline]
pub fn with_current<R>(f: impl FnOnce(&mut Context) -> R) -> Option<R> {
    with_thread(|t| t.run(f, Publish::All)).flatten()
}

/// [`with_current`] for a state call that changes neither the current attributes nor what the
/// attribute hooks do nor whether the context is followed (`StateOp::keeps_hooks`: lights,
/// materials, matrices, ...): afterwards only the glBegin lane is published again, which
/// saves the rest of a publication on calls a program makes between every two primitives.
#[inline]
pub fn with_current_state<R>(f: impl FnOnce(&mut Context) -> R) -> Option<R> {
    with_thread(|t| t.run(f, Publish::Lane)).flatten()
}

/// What [`Thread::run`] publishes to the fast path afterwards.
#[derive(Clone, Copy, PartialEq)]
enum Publish {
    /// Nothing (a vertex).
    None,
    /// The glBegin lane only (`with_current_state`), or everything where the model's
    /// attributes were read back meanwhile.
    Lane,
    All,
    /// Nothing taken in beforehand either (`between_lane_primitives`: the lane stays as it is).
    Quiet,
}

/// The glVertex hook on a followed context: while the thread's context has a shaded primitive
/// in progress, the vertex goes to its drawing side. One thread-local lookup, and the hooks'
/// state is not published again afterwards (a vertex changes neither the current attributes
/// nor what the hooks must do). True: consumed.
/// The check is inlined into the hooks ([`vertex_fast`]: Some(false), forward it, unless the
/// vertex must go to the drawing side) and the work is out of line ([`vertex_taken`]): a
/// vertex the driver takes untouched (the program path) costs a load and a compare.
#[inline(always)]
pub fn vertex_fast() -> Option<bool> {
    match with_thread(|t| t.fast.vertex_slow.get()) {
        Some(true) => None,
        _ => Some(false),
    }
}

/// The vertex on the drawing side (see [`vertex_fast`]). True: consumed.
#[inline]
pub fn vertex_taken(v: [f32; 4]) -> bool {
    with_thread(|t| t.fast.vertex_slow.get() && t.run(|c| c.draw.vertex(&c.state, v), Publish::None).unwrap_or(false))
        .unwrap_or(false)
}

impl Thread {
    /// [`with_current`] on this thread's slot; with `publish` the hooks' state is published
    /// from the model afterwards (every call that may change the current attributes, the
    /// primitive in progress or the tracking).
    #[inline(always)]
    fn run<R>(&self, f: impl FnOnce(&mut Context) -> R, publish: Publish) -> Option<R> {
        let fast = &self.fast;
        let mut slot = self.slot.try_borrow_mut().ok()?;
        let ctx = slot.get_or_insert_with(|| Context::new(0));
        if ctx.broken {
            return None;
        }
        fast.in_celgl.set(true);
        // Taking the fast path's state in (the lane's fold among it) is celgl's work too: a
        // panic there is caught with the call's.
        let r = catch_unwind(AssertUnwindSafe(|| {
            // A vertex (Publish::None) comes only inside a primitive the drawing side records
            // or samples, begun through its glBegin, which took the lane in (the lane opens only
            // while no primitive is in progress): only the attributes to copy.
            let fetched = if publish == Publish::Quiet {
                if fast.material_pending.get() != 0 {
                    materials_in(fast, ctx, true);
                }
                false
            } else if publish == Publish::None {
                // A colour under TRACK (a sampled program primitive's) stays pending, for the
                // next call that reaches the context to take with its material.
                debug_assert!(fast.lane_done.get() == 0 && !fast.lane_open.get() && !fast.lane_direct.get());
                let s = &mut ctx.state;
                s.normal = glam::Vec3::from_array(fast.normal.get());
                s.color = glam::Vec4::from_array(fast.color.get());
                s.texcoord = glam::Vec4::from_array(fast.texcoord.get());
                false
            } else {
                sync_in_from(fast, ctx, true)
            };
            (fetched, f(ctx))
        }));
        fast.in_celgl.set(false);
        match r {
            Ok((fetched, r)) => {
                match publish {
                    Publish::All => sync_out_to(fast, Some(ctx)),
                    Publish::Lane if fetched => sync_out_to(fast, Some(ctx)),
                    Publish::Lane => arm_lane(fast, ctx),
                    Publish::None | Publish::Quiet => {}
                }
                Some(r)
            }
            Err(e) => {
                failed(fast, ctx, e);
                None
            }
        }
    }
}

/// After a panic in celgl on `ctx`: it is marked broken and passes through from now on.
#[cold]
#[inline(never)]
fn failed(fast: &Fast, ctx: &mut Context, e: Box<dyn std::any::Any + Send>) {
    ctx.broken = true;
    let msg = e
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| e.downcast_ref::<String>().cloned())
        .unwrap_or_default();
    config::log(&format!("internal error ({msg}); context {:#x} passes through from now on", ctx.key));
    let st = &ctx.state;
    let draw = &mut ctx.draw;
    ctx.pending_restore = catch_unwind(AssertUnwindSafe(|| {
        draw.flush(st); // what was batched before the failure is drawn
        draw.abandon(st)
    }))
    .ok()
    .flatten();
    let _ = catch_unwind(AssertUnwindSafe(|| ctx.draw.fail()));
    // Materials kept from the driver reach it now, in the order they came (the context is
    // current: a hook's call failed on it); the model is not needed any more.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        driver_materials_out(ctx);
        fast.material_pending.set(0);
        for slot in crate::shader::material_slots(fast.material_deferred.replace(0)) {
            let (face, pname) = crate::shader::material_slot_call(slot);
            let v = fast.material_values[slot].get();
            crate::real::call!(glMaterialfv(face, pname, v.as_ptr()));
        }
    }));
    sync_out_to(fast, Some(ctx)); // broken: every hook forwards from now on
}
