//! The GL enum values under their gl.xml names (`GL_TEXTURE_ENV`), for the shim's modules
//! written against them. One source: the core's generated [`celgl::gl`] (new code names
//! them `gl::TEXTURE_ENV` through `use celgl::gl;`).

pub use celgl::gl::prefixed::*;
