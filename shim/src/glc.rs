//! The GL enum values of the shim's own calls (names as in gl.xml).
#![allow(missing_docs)]

pub const GL_ARRAY_BUFFER: u32 = 0x8892;
pub const GL_BACK: u32 = 0x0405;
pub const GL_CLIENT_VERTEX_ARRAY_BIT: u32 = 0x0000_0002;
pub const GL_COLOR_ARRAY: u32 = 0x8076;
pub const GL_COLOR_SUM: u32 = 0x8458;
pub const GL_CURRENT_COLOR: u32 = 0x0B00;
pub const GL_CURRENT_NORMAL: u32 = 0x0B02;
pub const GL_CURRENT_TEXTURE_COORDS: u32 = 0x0B03;
pub const GL_FLOAT: u32 = 0x1406;
pub const GL_MAX_TEXTURE_UNITS: u32 = 0x84E2;
pub const GL_MODULATE: u32 = 0x2100;
pub const GL_NORMAL_ARRAY: u32 = 0x8075;
pub const GL_PACK_ALIGNMENT: u32 = 0x0D05;
pub const GL_PACK_ROW_LENGTH: u32 = 0x0D02;
pub const GL_PACK_SKIP_PIXELS: u32 = 0x0D04;
pub const GL_PACK_SKIP_ROWS: u32 = 0x0D03;
pub const GL_PIXEL_PACK_BUFFER: u32 = 0x88EB;
pub const GL_PIXEL_PACK_BUFFER_BINDING: u32 = 0x88ED;
pub const GL_PIXEL_UNPACK_BUFFER: u32 = 0x88EC;
pub const GL_PIXEL_UNPACK_BUFFER_BINDING: u32 = 0x88EF;
pub const GL_READ_BUFFER: u32 = 0x0C02;
pub const GL_RGBA: u32 = 0x1908;
pub const GL_TEXTURE_COORD_ARRAY: u32 = 0x8078;
pub const GL_TEXTURE_ENV: u32 = 0x2300;
pub const GL_TEXTURE_ENV_MODE: u32 = 0x2200;
pub const GL_UNSIGNED_BYTE: u32 = 0x1401;
pub const GL_VERTEX_ARRAY: u32 = 0x8074;
pub const GL_VIEWPORT: u32 = 0x0BA2;
