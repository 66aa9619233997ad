//! Between glBegin and glEnd GL accepts only the commands that specify a vertex and its
//! attributes (spec 2.6.3: glVertex, glColor, glSecondaryColor, glIndex, glNormal,
//! glFogCoord, glTexCoord, glMultiTexCoord, glVertexAttrib, glEvalCoord, glEvalPoint,
//! glArrayElement, glMaterial, glEdgeFlag, glCallList(s)); any other command is ignored and
//! raises GL_INVALID_OPERATION (a query answers nothing, glGetError itself answers 0).
//!
//! The program must see that exactly as stock, but a split primitive is recorded, not
//! begun in the driver (and a two-sided CPU primitive too), so the driver would accept such
//! a command. Every export of a command not allowed there therefore starts with
//! [`rejected`]: while the program is between glBegin and glEnd it first hands a recorded
//! primitive to the driver (the real glBegin and the vertices so far, `Draw::hand_over`;
//! that primitive then draws as stock, like one abandoned after a failure), and the export
//! then only forwards the call, so the driver itself rejects it, and celgl's model and
//! drawing side never see it (glDisable(GL_LIGHTING) there changes nothing). Allowed commands
//! that make vertices celgl cannot record (glArrayElement, glEvalCoord/Point,
//! glVertexAttrib, glCallList(s)) hand the primitive over with [`hand_over`] and go on.
//!
//! A glBegin compiled into a list counts too, until its glEnd or the glEndList (GL ends both
//! there, so glEndList is allowed): the driver compiles what the export forwards, and the
//! model records nothing of it (executed, GL would reject it).
//!
//! Which commands are allowed is decided once, by name, in shim/build.rs for the generated
//! exports and by the `export!` form in hooks.rs for the hand-written ones.

use crate::context::with_current;
use std::sync::atomic::{AtomicUsize, Ordering};

/// How many contexts' programs are between glBegin and glEnd as their drawing sides know it
/// (a primitive of the glBegin lane is not counted until a call folds it into its context:
/// each thread's own flag, `crate::context::lane_primitive_open`, so that the lane's glBegin
/// and glEnd make no locked update of a shared counter). Global so that the check every
/// export of a command not allowed there makes is one relaxed load while none is, and one
/// thread-local flag.
static INSIDE: AtomicUsize = AtomicUsize::new(0);

/// One context's part of [`INSIDE`]: the mode of the primitive its program began (as GL
/// accepted it: a valid mode, outside any other primitive).
#[derive(Debug, Default)]
pub struct Inside {
    mode: Option<u32>,
}

impl Inside {
    /// The program began a primitive GL accepts.
    pub fn enter(&mut self, mode: u32) {
        if self.mode.is_none() {
            INSIDE.fetch_add(1, Ordering::AcqRel);
        }
        self.mode = Some(mode);
    }

    /// The program's glEnd (or the context stops following it).
    pub fn leave(&mut self) {
        if self.mode.take().is_some() {
            INSIDE.fetch_sub(1, Ordering::AcqRel);
        }
    }

    /// A primitive the glBegin lane began (not counted in [`INSIDE`] until now) becomes this
    /// context's.
    pub fn adopt(&mut self, mode: u32) {
        self.enter(mode); // (already inside cannot happen: the lane needs it outside)
    }

    /// Whether the program is between glBegin and glEnd.
    pub fn is_inside(&self) -> bool {
        self.mode.is_some()
    }
}

impl Drop for Inside {
    fn drop(&mut self) {
        self.leave();
    }
}

/// The prologue of every export of a command GL does not allow between glBegin and glEnd.
/// True when the current context's program is between them: a recorded primitive has been
/// handed to the driver, and the caller must only forward the call (the driver rejects it).
#[inline]
pub fn rejected() -> bool {
    (INSIDE.load(Ordering::Relaxed) != 0 || crate::context::lane_primitive_open()) && rejected_now()
}

#[cold]
fn rejected_now() -> bool {
    with_current(|c| c.draw.hand_over(&c.state)) == Some(true)
}

/// The prologue of the allowed commands that make vertices celgl does not see: a recorded
/// primitive is handed to the driver first, so they land in it as stock.
#[inline]
pub fn hand_over() {
    if INSIDE.load(Ordering::Relaxed) != 0 || crate::context::lane_primitive_open() {
        hand_over_now();
    }
}

/// [`hand_over`] inside a primitive: those vertices' normals (an evaluator's, an array's, a
/// list's, a generic attribute's) are not seen, so a list being compiled keeps the toon
/// program's robustness (`DisplayLists::mark_odd`).
#[cold]
fn hand_over_now() {
    with_current(|c| {
        if c.state.list_mode.is_some() {
            c.lists().mark_odd();
        }
        c.draw.unseen_vertices(&c.state);
    });
    rejected_now();
}
