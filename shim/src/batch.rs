//! The export side of the split path's batch (`draw/split.rs`): consecutive split primitives
//! are not drawn one by one (each draw would switch lighting off and on, and the driver
//! revalidates its state every time) but collected and drawn together by the next call that
//! could observe or change how they are drawn. Every GL entry point the shim exports,
//! generated or hand-written, calls [`flush_pending`] first, except the ones that cannot:
//! vertex attributes, glBegin/glEnd of further split primitives, lights and materials (baked
//! into the batch's colours).

use crate::context::with_current;

/// Draws the current context's pending batch and unbinds its kept program, if any context
/// has either.
#[inline]
pub fn flush_pending() {
    if crate::draw::split::any_pending() || crate::draw::program::any_kept() || crate::draw::cpu::any_kept() {
        flush_now();
    }
}

/// Draws the current context's pending batch, keeping a kept program bound: for the calls
/// the toon program follows through GL's built-in state (matrices) and the draws, which
/// reuse the kept program or unbind it themselves.
#[inline]
pub fn flush_batch() {
    if crate::draw::split::any_pending() || crate::draw::cpu::any_kept() {
        flush_batch_now();
    }
}

#[cold]
fn flush_now() {
    with_current(|c| c.draw.flush(&c.state));
}

#[cold]
fn flush_batch_now() {
    with_current(|c| c.draw.flush_batch(&c.state));
}
