//! libcelgl_shim.so: the preload library. It exports the GL entry points celgl intercepts,
//! keeps celgl's state model per GL context, and draws lit immediate-mode geometry with the
//! toon ramp through the real driver. See ARCHITECTURE.md.
//!
//! Safety rules of this crate: every exported function catches panics (through
//! `context::with_current`) and falls back to calling the real driver; every `unsafe` block
//! says why it is sound.
#![allow(clippy::missing_safety_doc)] // The exports' contract is the GL specification's.

pub mod batch;
pub mod begin_end;
pub mod callsites;
pub mod capture;
pub mod census;
pub mod config;
pub mod context;
pub mod draw;
pub mod gpu;
pub mod hooks;
pub mod keys;
pub mod lists;
pub mod real;
pub mod shader;
pub mod slots;
pub mod window;

/// The generated entry points (glVertex*, glNormal*, glColor*, glTexCoord*, the pass-throughs)
/// and the tables of every export by name.
#[allow(non_snake_case, clippy::all)]
pub mod generated {
    include!(concat!(env!("OUT_DIR"), "/variants.rs"));
}
