//! The part of the launcher that the root package's tests share: compiling the small C
//! programs (`tests/scenes/scene.c`, `scripts/bench/bench.c`, `tests/programs/*.c`) that
//! `celgl demo`, `celgl bench` and the tests run.

pub mod cc;
pub mod model;
pub mod x11;
