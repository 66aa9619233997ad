//! celgl's GL-free core: the fixed-function state model ([`state`]), the toon math
//! ([`toon`]), ramps ([`ramp`]) and settings ([`settings`]). Nothing here calls GL; the shim
//! (`shim/`) feeds it the calls it intercepts and turns its answers into GL.
#![deny(missing_docs)]
// `!(x > 0.0)` is used on purpose throughout: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod fxhash;
#[allow(missing_docs)]
pub mod gl;
pub mod ink;
#[allow(missing_docs)]
pub mod ops;
pub mod plan;
pub mod query;
pub mod ramp;
pub mod settings;
pub mod shading;
pub mod smooth;
#[allow(missing_docs)]
pub mod split;
#[allow(missing_docs)]
pub mod state;
pub mod tone;
pub mod toon;
