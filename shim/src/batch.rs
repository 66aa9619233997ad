//! The split path's batch: consecutive split primitives are not drawn one by one (each draw
//! would switch lighting off and on, and the driver revalidates its state every time) but
//! collected and drawn together by the next call that could observe or change how they are
//! drawn. Every GL entry point the shim exports, generated or hand-written, calls
//! [`flush_pending`] first, except the ones that cannot: vertex attributes, glBegin/glEnd of
//! further split primitives, lights and materials (baked into the batch's colours).

use crate::context::with_current;
use std::sync::atomic::{AtomicUsize, Ordering};

/// How many contexts hold a batch not yet drawn. Global so that the check on every GL call is
/// one relaxed load and touches no thread-local while nothing is pending anywhere.
pub static PENDING: AtomicUsize = AtomicUsize::new(0);

/// Draws the current context's pending batch, if any context has one.
#[inline]
pub fn flush_pending() {
    if PENDING.load(Ordering::Relaxed) != 0 {
        flush_now();
    }
}

#[cold]
fn flush_now() {
    with_current(|c| c.draw.flush(&c.state));
}

/// Notes that a context's batch became pending (true) or was drawn or dropped (false).
pub fn set_pending(was: bool, now: bool) {
    match (was, now) {
        (false, true) => {
            PENDING.fetch_add(1, Ordering::AcqRel);
        }
        (true, false) => {
            PENDING.fetch_sub(1, Ordering::AcqRel);
        }
        _ => {}
    }
}
