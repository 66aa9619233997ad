//! The GL enum values the core needs, from the OpenGL 1.x specification (gl.xml).
//! The core is GL-free: it only needs these numbers to interpret the calls the shim forwards.

pub type GLenum = u32;

// Begin/End modes
pub const POINTS: GLenum = 0x0000;
pub const LINES: GLenum = 0x0001;
pub const LINE_LOOP: GLenum = 0x0002;
pub const LINE_STRIP: GLenum = 0x0003;
pub const TRIANGLES: GLenum = 0x0004;
pub const TRIANGLE_STRIP: GLenum = 0x0005;
pub const TRIANGLE_FAN: GLenum = 0x0006;
pub const QUADS: GLenum = 0x0007;
pub const QUAD_STRIP: GLenum = 0x0008;
pub const POLYGON: GLenum = 0x0009;

// Enables
pub const LIGHTING: GLenum = 0x0B50;
pub const LIGHT0: GLenum = 0x4000;
pub const NORMALIZE: GLenum = 0x0BA1;
pub const RESCALE_NORMAL: GLenum = 0x803A;
pub const COLOR_MATERIAL: GLenum = 0x0B57;
pub const TEXTURE_1D: GLenum = 0x0DE0;
pub const TEXTURE_2D: GLenum = 0x0DE1;
pub const TEXTURE_3D: GLenum = 0x806F;
pub const TEXTURE_CUBE_MAP: GLenum = 0x8513;
pub const CULL_FACE: GLenum = 0x0B44;
pub const COLOR_SUM: GLenum = 0x8458;
pub const FOG: GLenum = 0x0B60;
pub const FOG_MODE: GLenum = 0x0B65;
pub const FOG_COORD_SRC: GLenum = 0x8450;
pub const FOG_COORD: GLenum = 0x8451;
pub const LINEAR: GLenum = 0x2601;
pub const EXP: GLenum = 0x0800;
pub const EXP2: GLenum = 0x0801;
pub const TEXTURE_GEN_S: GLenum = 0x0C60;
pub const TEXTURE_GEN_Q: GLenum = 0x0C63;
pub const S: GLenum = 0x2000;
pub const EYE_LINEAR: GLenum = 0x2400;
pub const OBJECT_LINEAR: GLenum = 0x2401;
pub const SPHERE_MAP: GLenum = 0x2402;
pub const MODULATE: GLenum = 0x2100;
pub const SMOOTH: GLenum = 0x1D01;
pub const FLAT: GLenum = 0x1D00;
pub const POINT_MODE: GLenum = 0x1B00;
pub const LINE_MODE: GLenum = 0x1B01;
pub const FILL: GLenum = 0x1B02;
pub const REPLACE: GLenum = 0x1E01;
pub const DECAL: GLenum = 0x2101;

// Faces
pub const FRONT: GLenum = 0x0404;
pub const BACK: GLenum = 0x0405;
pub const FRONT_AND_BACK: GLenum = 0x0408;

// Light parameters
pub const AMBIENT: GLenum = 0x1200;
pub const DIFFUSE: GLenum = 0x1201;
pub const SPECULAR: GLenum = 0x1202;
pub const POSITION: GLenum = 0x1203;
pub const SPOT_DIRECTION: GLenum = 0x1204;
pub const SPOT_EXPONENT: GLenum = 0x1205;
pub const SPOT_CUTOFF: GLenum = 0x1206;
pub const CONSTANT_ATTENUATION: GLenum = 0x1207;
pub const LINEAR_ATTENUATION: GLenum = 0x1208;
pub const QUADRATIC_ATTENUATION: GLenum = 0x1209;

// Material parameters
pub const EMISSION: GLenum = 0x1600;
pub const SHININESS: GLenum = 0x1601;
pub const AMBIENT_AND_DIFFUSE: GLenum = 0x1602;
pub const COLOR_INDEXES: GLenum = 0x1603;

// Light model
pub const LIGHT_MODEL_LOCAL_VIEWER: GLenum = 0x0B51;
pub const LIGHT_MODEL_TWO_SIDE: GLenum = 0x0B52;
pub const LIGHT_MODEL_AMBIENT: GLenum = 0x0B53;
pub const LIGHT_MODEL_COLOR_CONTROL: GLenum = 0x81F8;

// Matrices
pub const MODELVIEW: GLenum = 0x1700;
pub const PROJECTION: GLenum = 0x1701;
pub const TEXTURE: GLenum = 0x1702;
pub const COLOR: GLenum = 0x1800;

// Texture units
pub const TEXTURE0: GLenum = 0x84C0;

// Display lists
pub const COMPILE: GLenum = 0x1300;
pub const COMPILE_AND_EXECUTE: GLenum = 0x1301;

// glPushAttrib bits
pub const CURRENT_BIT: u32 = 0x0000_0001;
pub const LIGHTING_BIT: u32 = 0x0000_0040;
pub const ENABLE_BIT: u32 = 0x0000_2000;
pub const TEXTURE_BIT: u32 = 0x0004_0000;
pub const TRANSFORM_BIT: u32 = 0x0000_1000;
pub const POLYGON_BIT: u32 = 0x0000_0008;
pub const FOG_BIT: u32 = 0x0000_0080;
pub const ALL_ATTRIB_BITS: u32 = 0xFFFF_FFFF;

// Maximum depths the specification requires at least; Mesa's limits are used.
pub const MAX_LIGHTS: usize = 8;
pub const MAX_TEXTURE_UNITS: usize = 32;
pub const MAX_MODELVIEW_STACK_DEPTH: usize = 32;
pub const MAX_PROJECTION_STACK_DEPTH: usize = 32;
pub const MAX_TEXTURE_STACK_DEPTH: usize = 10;
pub const MAX_COLOR_STACK_DEPTH: usize = 10;
pub const MAX_ATTRIB_STACK_DEPTH: usize = 16;
