//! The export side of the split path's batch (`draw/split.rs`): consecutive split primitives
//! are not drawn one by one (each draw would switch lighting off and on, and the driver
//! revalidates its state every time) but collected and drawn together by the next call that
//! could observe or change how they are drawn. Every GL entry point the shim exports,
//! generated or hand-written, calls [`flush_pending`] first, except the ones that cannot:
//! vertex attributes, glBegin/glEnd of further split primitives, lights and materials (baked
//! into the batch's colours).

use crate::context::with_current;

/// Draws the current context's pending batch, if any context has one.
#[inline]
pub fn flush_pending() {
    if crate::draw::split::any_pending() {
        flush_now();
    }
}

#[cold]
fn flush_now() {
    with_current(|c| c.draw.flush(&c.state));
}
