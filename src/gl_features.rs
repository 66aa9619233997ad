// The GL versions and extensions celgl covers: the enums the core's build script generates and
// the commands the shim's build script generates come from these features of gl.xml. Included
// by both build scripts (not a module of the crate).

/// The GL versions covered.
const FEATURES: &[&str] = &[
    "GL_VERSION_1_0",
    "GL_VERSION_1_1",
    "GL_VERSION_1_2",
    "GL_VERSION_1_3",
    "GL_VERSION_1_4",
    "GL_VERSION_1_5",
    "GL_VERSION_2_0",
    "GL_VERSION_2_1",
];

/// The extensions covered.
const EXTENSIONS: &[&str] = &["GL_ARB_multitexture", "GL_ARB_shader_objects"];
