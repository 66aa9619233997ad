//! celgl's GL-free core: the fixed-function state model ([`state`]), the toon math
//! ([`toon`]), ramps ([`ramp`]) and settings ([`settings`]). Nothing here calls GL; the shim
//! (`shim/`) feeds it the calls it intercepts and turns its answers into GL.
#![deny(missing_docs)]

#[allow(missing_docs)]
pub mod gl;
#[allow(missing_docs)]
pub mod ops;
pub mod ramp;
pub mod settings;
#[allow(missing_docs)]
pub mod state;
pub mod toon;
