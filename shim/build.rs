//! Generates the mechanical part of the shim from Khronos gl.xml (crate khronos_api):
//! - `real_gl.rs`: the table of the real driver's GL 1.0-2.1 (+ ARB_multitexture,
//!   ARB_shader_objects) entry points, typed from the XML;
//! - `variants.rs`: the exported glVertex*/glNormal*/glColor*/glTexCoord* entry points (every
//!   type and vector form), each converting its arguments to floats as the GL specification
//!   says and handing them to the hand-written hooks, then forwarding the original call
//!   unchanged; the glLight/glMaterial/glLightModel/glTexEnv/glFog/glTexGen {f,i,d,fv,iv,dv}
//!   exports, which read as many values as the parameter-count table (`FAMILIES`) gives for
//!   their pname, convert them and hand them to one hook each; a pass-through export for
//!   every other GL 1.0-2.1 command that hooks.rs does not write by hand (it draws the split
//!   path's pending batch first); and the tables of
//!   every export by name that the GetProcAddress wrappers and the dlsym hook hand back
//!   (`GL_EXPORTS`, `WINDOW_EXPORTS`), from the same scan of hooks.rs and window.rs that
//!   decides which commands are hand-written.
//!
//! Edit this generator, not the generated files.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

// FEATURES and EXTENSIONS: the GL versions and extensions whose commands are generated.
include!("../src/gl_features.rs");
struct Param {
    name: String,
    ty: String,
}

struct Command {
    ret: String,
    params: Vec<Param>,
}

fn rust_base(t: &str) -> &'static str {
    match t {
        "GLenum" | "GLbitfield" | "GLuint" | "GLhandleARB" => "u32",
        "GLboolean" | "GLubyte" => "u8",
        "GLbyte" | "GLchar" | "GLcharARB" => "i8",
        "GLshort" => "i16",
        "GLushort" | "GLhalf" => "u16",
        "GLint" | "GLsizei" => "i32",
        "GLfloat" | "GLclampf" => "f32",
        "GLdouble" | "GLclampd" => "f64",
        "GLintptr" | "GLsizeiptr" | "GLintptrARB" | "GLsizeiptrARB" => "isize",
        "GLint64" => "i64",
        "GLuint64" => "u64",
        "void" => "core::ffi::c_void",
        other => panic!("gl.xml type {other} not mapped"),
    }
}

/// Turns a C declaration like "const GLfloat *" or "const void *const*" into a Rust type.
fn rust_type(c: &str) -> String {
    let c = c.replace('*', " * ");
    let toks: Vec<&str> = c.split_whitespace().collect();
    let mut base = None;
    let mut ptrs: Vec<bool> = Vec::new(); // const-ness of each pointee level, innermost first
    let mut pending_const = false;
    for t in toks {
        match t {
            "const" => pending_const = true,
            "*" => {
                ptrs.push(pending_const);
                pending_const = false;
            }
            "struct" => {}
            ty => {
                base = Some(rust_base(ty));
            }
        }
    }
    let base = base.expect("type");
    let mut out = base.to_string();
    if ptrs.is_empty() && base == "core::ffi::c_void" {
        return "()".into();
    }
    // ptrs[i] is the const written before the i-th '*': the const-ness of what it points to.
    for is_const in ptrs {
        out = format!("*{} {}", if is_const { "const" } else { "mut" }, out);
    }
    out
}

fn text_without_name(node: roxmltree::Node) -> (String, String) {
    let mut ty = String::new();
    let mut name = String::new();
    for d in node.descendants() {
        if d.is_text() {
            let parent = d.parent().unwrap();
            if parent.tag_name().name() == "name" {
                name.push_str(d.text().unwrap());
            } else {
                ty.push_str(d.text().unwrap());
                ty.push(' ');
            }
        }
    }
    (ty, name)
}

/// The C functions a hand-written source file exports: every `fn` of an `export!` (the macro
/// of hooks.rs adds `#[no_mangle]`) and every `#[no_mangle]` `extern "C" fn`.
/// Whether GL allows the command between glBegin and glEnd (spec 2.6.3): the vertex and its
/// attributes, glArrayElement, glEvalCoord/glEvalPoint, glMaterial, glEdgeFlag, glCallList(s).
/// Any other command raises GL_INVALID_OPERATION there (see shim/src/begin_end.rs).
fn allowed_in_begin_end(name: &str) -> bool {
    let numbered = [
        "glVertexAttrib",
        "glVertex",
        "glNormal",
        "glColor",
        "glSecondaryColor",
        "glTexCoord",
        "glMultiTexCoord",
        "glEvalCoord",
        "glEvalPoint",
    ];
    let next = |prefix: &str| name.strip_prefix(prefix).and_then(|r| r.chars().next());
    numbered.iter().any(|p| next(p).is_some_and(|c| c.is_ascii_digit()))
        || next("glFogCoord").is_some_and(|c| c == 'f' || c == 'd')
        || next("glIndex").is_some_and(|c| "sifdu".contains(c))
        || name.starts_with("glMaterial")
        || ["glEdgeFlag", "glEdgeFlagv", "glArrayElement", "glCallList", "glCallLists"].contains(&name)
}

/// Allowed between glBegin and glEnd, but makes vertices celgl does not see: a recorded
/// primitive is handed to the driver first.
/// Commands that neither observe nor are shaded by the bound program: their pass-throughs
/// draw the split batch but keep a kept toon program bound (`crate::batch::flush_batch`), so a
/// frame's glClear does not cost the next frame's first draw a new binding (about 240k
/// instructions on llvmpipe), nor a glGetError after each primitive every primitive one.
fn keeps_program(name: &str) -> bool {
    matches!(
        name,
        "glClear"
            | "glClearColor"
            | "glClearDepth"
            | "glClearStencil"
            | "glClearIndex"
            | "glClearAccum"
            | "glFlush"
            | "glGetError"
            | "glViewport"
            | "glScissor"
    )
}

fn makes_vertices(name: &str) -> bool {
    allowed_in_begin_end(name)
        && (name == "glArrayElement"
            || ["glEvalCoord", "glEvalPoint", "glVertexAttrib"].iter().any(|p| name.starts_with(p)))
}

fn hand_exports(path: &str) -> BTreeSet<String> {
    let src = std::fs::read_to_string(path).unwrap();
    let mut names = BTreeSet::new();
    let (mut in_export, mut no_mangle) = (false, false);
    let ident = |rest: &str| -> Option<String> {
        let n: String = rest.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
        (!n.is_empty() && rest[n.len()..].starts_with('(')).then_some(n)
    };
    for line in src.lines() {
        let l = line.trim_start();
        if l.starts_with("export!(") {
            in_export = true;
        } else if l.starts_with("#[no_mangle]") {
            no_mangle = true;
        } else if l.starts_with("#[") || l.starts_with("///") {
            // attributes and doc comments between #[no_mangle] and the fn
        } else if let Some(rest) = l.strip_prefix("fn ").filter(|_| in_export) {
            names.extend(ident(rest));
            in_export = false;
        } else if let Some(rest) =
            l.strip_prefix("pub unsafe extern \"C\" fn ").or_else(|| l.strip_prefix("pub extern \"C\" fn "))
        {
            if no_mangle {
                names.extend(ident(rest));
            }
            no_mangle = false;
        } else {
            no_mangle = false;
        }
    }
    names
}

/// How the values of a parameter reach the hook.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// As floats; integer forms convert directly (positions, exponents, modes as numbers).
    Plain,
    /// As floats; the integer vector form maps [-2^31, 2^31-1] linearly to [-1, 1] (spec
    /// 2.14.2, colours of glLightiv, glMaterialiv, glLightModeliv).
    Colour,
    /// As a GLenum (u32), every form converted directly from its own type.
    Enum,
}

/// A family of state calls glX{f,i,d,fv,iv,dv} that differ only in the type of their values.
struct Family {
    /// The command without its type suffix.
    cmd: &'static str,
    /// The hand-written hook in hooks.rs: its leading arguments, then the values as a slice.
    hook: &'static str,
    /// Lights and materials are baked into the split path's batch: it is not drawn first.
    keep_batch: bool,
    /// The parameter-count table: pnames (names in celgl::gl), how many values each takes,
    /// and how they convert.
    rows: &'static [(&'static [&'static str], usize, Kind)],
    /// The count and kind of every other pname; count 0: celgl does not follow it (the values
    /// are not read and the hook is not called).
    other: (usize, Kind),
}

const FAMILIES: &[Family] = &[
    Family {
        cmd: "glLight",
        hook: "light",
        keep_batch: true,
        rows: &[
            (&["AMBIENT", "DIFFUSE", "SPECULAR"], 4, Kind::Colour),
            (&["POSITION"], 4, Kind::Plain),
            (&["SPOT_DIRECTION"], 3, Kind::Plain),
        ],
        other: (1, Kind::Plain),
    },
    Family {
        cmd: "glMaterial",
        hook: "material",
        keep_batch: true,
        rows: &[(&["SHININESS"], 1, Kind::Plain), (&["COLOR_INDEXES"], 3, Kind::Plain)],
        other: (4, Kind::Colour),
    },
    Family {
        cmd: "glLightModel",
        hook: "light_model",
        keep_batch: true,
        rows: &[(&["LIGHT_MODEL_AMBIENT"], 4, Kind::Colour)],
        other: (1, Kind::Plain),
    },
    Family {
        cmd: "glTexEnv",
        hook: "tex_env",
        keep_batch: false,
        rows: &[(
            &[
                "TEXTURE_ENV_MODE",
                "COMBINE_RGB",
                "COMBINE_ALPHA",
                "SRC0_RGB",
                "SRC1_RGB",
                "SRC2_RGB",
                "SOURCE3_RGB_NV",
                "SRC0_ALPHA",
                "SRC1_ALPHA",
                "SRC2_ALPHA",
                "SOURCE3_ALPHA_NV",
                "OPERAND0_RGB",
                "OPERAND1_RGB",
                "OPERAND2_RGB",
                "OPERAND3_RGB_NV",
                "OPERAND0_ALPHA",
                "OPERAND1_ALPHA",
                "OPERAND2_ALPHA",
                "OPERAND3_ALPHA_NV",
                "RGB_SCALE",
                "ALPHA_SCALE",
            ],
            1,
            Kind::Plain,
        )],
        other: (0, Kind::Plain),
    },
    Family {
        cmd: "glFog",
        hook: "fog",
        keep_batch: false,
        rows: &[(&["FOG_MODE", "FOG_COORD_SRC"], 1, Kind::Plain)],
        other: (0, Kind::Plain),
    },
    Family {
        cmd: "glTexGen",
        hook: "tex_gen",
        keep_batch: false,
        rows: &[(&["TEXTURE_GEN_MODE"], 1, Kind::Enum)],
        other: (0, Kind::Enum),
    },
];

/// Writes the exports of the [`FAMILIES`]: each reads as many values as the table says for
/// its pname, converts them and hands them to its hook, then forwards the original call. Also
/// `<hook>_count` and `<hook>_int`, the table and the integer conversion, for the exports
/// and the unit tests.
fn families(
    v: &mut String,
    commands: &BTreeMap<String, Command>,
    wanted: &BTreeSet<String>,
    hand: &BTreeSet<String>,
    exported: &mut Vec<String>,
    slots: &mut Slots,
    sig: &dyn Fn(&Command, bool) -> String,
) {
    let pat = |names: &[&str]| names.iter().map(|n| format!("celgl::gl::{n}")).collect::<Vec<_>>().join(" | ");
    for f in FAMILIES {
        let Family { cmd, hook, keep_batch, rows, other } = f;
        let enum_valued = other.1 == Kind::Enum;
        assert!(
            rows.iter().all(|r| (r.2 == Kind::Enum) == enum_valued && r.1 <= 4),
            "{cmd}: one value type, at most 4"
        );
        let ty = if enum_valued { "u32" } else { "f32" };
        writeln!(v, "\n/// How many values {cmd}*v takes for `pname` as celgl follows it (0: not followed).").unwrap();
        writeln!(v, "pub fn {hook}_count(pname: u32) -> usize {{\n    match pname {{").unwrap();
        for (names, n, _) in rows.iter() {
            writeln!(v, "        {} => {n},", pat(names)).unwrap();
        }
        writeln!(v, "        _ => {},\n    }}\n}}", other.0).unwrap();
        let colour: Vec<&str> = rows.iter().filter(|r| r.2 == Kind::Colour).flat_map(|r| r.0.iter().copied()).collect();
        let plain: Vec<&str> = rows.iter().filter(|r| r.2 != Kind::Colour).flat_map(|r| r.0.iter().copied()).collect();
        let normalised = "((2.0 * x as f64 + 1.0) / 4294967295.0) as f32";
        writeln!(
            v,
            "\n/// One integer value of {cmd}iv for `pname` as celgl records it (colours normalised, spec 2.14.2)."
        )
        .unwrap();
        writeln!(v, "pub fn {hook}_int(pname: u32, x: i32) -> {ty} {{").unwrap();
        if other.1 == Kind::Colour {
            writeln!(
                v,
                "    if matches!(pname, {}) {{\n        x as f32\n    }} else {{\n        {normalised}\n    }}\n}}",
                pat(&plain)
            )
            .unwrap();
        } else if !colour.is_empty() {
            writeln!(
                v,
                "    if matches!(pname, {}) {{\n        {normalised}\n    }} else {{\n        x as f32\n    }}\n}}",
                pat(&colour)
            )
            .unwrap();
        } else {
            writeln!(v, "    let _ = pname;\n    x as {ty}\n}}").unwrap();
        }
        for suffix in ["f", "i", "d", "fv", "iv", "dv"] {
            let name = format!("{cmd}{suffix}");
            if !wanted.contains(&name) {
                continue;
            }
            assert!(!hand.contains(&name), "{name} is generated: remove it from hooks.rs");
            let c = &commands[&name];
            let (last, lead) = c.params.split_last().unwrap();
            assert!(lead.iter().any(|p| p.name == "pname"), "{name} has a pname");
            let lead_args: Vec<String> = lead.iter().map(|p| format!("p_{}", p.name)).collect();
            let call_args: Vec<String> = c.params.iter().map(|p| format!("p_{}", p.name)).collect();
            let vector = suffix.ends_with('v');
            let conv = |x: &str| -> String {
                match (suffix.chars().next().unwrap(), enum_valued) {
                    ('i', _) if vector => format!("{hook}_int(p_pname, {x})"),
                    ('f', false) => x.to_string(),
                    _ => format!("{x} as {ty}"),
                }
            };
            writeln!(
                v,
                "\n/// Exported `{name}`: its values (by the count table) to `hooks::{hook}`, then the driver's."
            )
            .unwrap();
            let slot = slotted(v, slots, &name, c, Slot::State, sig);
            if !allowed_in_begin_end(&name) {
                // Only forwarded between glBegin and glEnd: the driver rejects it.
                writeln!(v, "    if crate::begin_end::rejected() {{").unwrap();
                writeln!(v, "        if let Some(f) = crate::real::slot_real({slot}, |r| r.{name}) {{").unwrap();
                writeln!(v, "            // SAFETY: the real driver's function, with the caller's arguments.").unwrap();
                writeln!(
                    v,
                    "            unsafe {{ f({}) }};\n        }}\n        return;\n    }}",
                    call_args.join(", ")
                )
                .unwrap();
            }
            if !keep_batch {
                writeln!(v, "    crate::batch::flush_pending();").unwrap();
            }
            let p = format!("p_{}", last.name);
            if name == "glMaterialfv" {
                // Between the glBegin lane's primitives maybe kept from the driver for now; the
                // rest out of line, so that this needs no stack frame of the rest's size.
                // The one-property call first, ending in the driver's call (a tail call).
                writeln!(v, "    // SAFETY: the caller's arguments, as this hook's contract.").unwrap();
                writeln!(
                    v,
                    "    if let Some((f, index, values)) = unsafe {{ crate::context::lane_material_fv(p_face, p_pname, {p}) }} {{"
                )
                .unwrap();
                writeln!(
                    v,
                    "        // SAFETY: the driver's glVertexAttrib4fv, with the attribute and the four values"
                )
                .unwrap();
                writeln!(
                    v,
                    "        // `lane_material_fv` kept in this thread's cell, which nothing changes meanwhile."
                )
                .unwrap();
                writeln!(v, "        return unsafe {{ f(index, values) }};\n    }}").unwrap();
                writeln!(v, "    // SAFETY: the caller's arguments, as this hook's contract.").unwrap();
                writeln!(v, "    unsafe {{ rest_glMaterialfv(p_face, p_pname, {p}) }}\n}}").unwrap();
                writeln!(v, "\n/// `hook_glMaterialfv` past its one-property lane.\n///\n/// # Safety\n/// As the export's: `{p}` holds the values GL reads for `p_pname`.").unwrap();
                writeln!(
                    v,
                    "#[inline(never)]\nunsafe extern \"C\" fn rest_glMaterialfv(p_face: u32, p_pname: u32, {p}: *const f32) {{"
                )
                .unwrap();
                writeln!(v, "    if crate::hooks::material_fv(p_face, p_pname, {p}) {{\n        return;\n    }}")
                    .unwrap();
            }
            if vector {
                writeln!(v, "    let n = {hook}_count(p_pname);\n    if n > 0 {{").unwrap();
                writeln!(v, "        let raw: &[_] = if {p}.is_null() {{\n            &[]\n        }} else {{")
                    .unwrap();
                writeln!(v, "            // SAFETY: the GL contract for {name}: {p} holds the n values pname takes; null was checked.").unwrap();
                writeln!(v, "            unsafe {{ core::slice::from_raw_parts({p}, n) }}\n        }};").unwrap();
                writeln!(v, "        let mut v = [0 as {ty}; 4];").unwrap();
                writeln!(
                    v,
                    "        for (o, &x) in v.iter_mut().zip(raw) {{\n            *o = {};\n        }}",
                    conv("x")
                )
                .unwrap();
                writeln!(v, "        crate::hooks::{hook}({}, &v[..raw.len()]);\n    }}", lead_args.join(", "))
                    .unwrap();
            } else {
                writeln!(v, "    if {hook}_count(p_pname) > 0 {{").unwrap();
                writeln!(v, "        crate::hooks::{hook}({}, &[{}]);\n    }}", lead_args.join(", "), conv(&p))
                    .unwrap();
            }
            writeln!(v, "    if let Some(f) = crate::real::slot_real({slot}, |r| r.{name}) {{").unwrap();
            writeln!(
                v,
                "        // SAFETY: the real driver's function of the same signature, with the caller's arguments."
            )
            .unwrap();
            writeln!(v, "        unsafe {{ f({}) }}\n    }}\n}}", call_args.join(", ")).unwrap();
            exported.push(name);
        }
    }
}

/// How a slotted export's slot is switched (see shim/src/slots.rs).
#[derive(Clone, Copy, PartialEq)]
enum Slot {
    /// Needed only while a current context is followed: the real function while none is.
    Follow,
    /// A state call the model must always see: the real function only under mode=off.
    State,
    /// A vertex attribute (glVertex, glNormal, glColor, glTexCoord): as `Follow`, and also the
    /// real function while the one followed context draws a primitive whose attributes
    /// celgl does not need (`slots::direct_attributes`).
    Attr,
    /// glColor: as `Attr`, except while the drawing side watches the colours of a primitive
    /// whose band colours travel flat (`slots::direct_attributes`: its hook, or `watch_` for
    /// the glBegin lane's primitives).
    Color,
}

/// The slotted exports so far: (name, how its slot is switched), in slot order.
type Slots = Vec<(String, Slot)>;

/// Writes the exported `name` as a trampoline through its slot (x86-64: one `jmp`), and the
/// head of its hook `hook_<name>` (the caller writes the body and the closing brace).
fn slotted(
    v: &mut String,
    slots: &mut Slots,
    name: &str,
    c: &Command,
    kind: Slot,
    sig: &dyn Fn(&Command, bool) -> String,
) -> usize {
    let index = slots.len();
    slots.push((name.to_string(), kind));
    let call_args: Vec<String> = c.params.iter().map(|p| format!("p_{}", p.name)).collect();
    writeln!(v, "\n/// Exported `{name}`: a jump through its slot (`hook_{name}` or the driver's `{name}`).").unwrap();
    writeln!(v, "#[cfg(target_arch = \"x86_64\")]\n#[unsafe(naked)]\n#[no_mangle]").unwrap();
    writeln!(v, "pub unsafe extern \"C\" fn {name}{} {{", sig(c, true)).unwrap();
    writeln!(
        v,
        "    // SAFETY: a tail jump to the slot's target, a function of this signature (the hook or the driver's): arguments, stack and return address are the caller's."
    )
    .unwrap();
    writeln!(
        v,
        "    core::arch::naked_asm!(\"jmp qword ptr [rip + {{slots}} + {}]\", slots = sym crate::generated::SLOTS)\n}}",
        index * 8
    )
    .unwrap();
    writeln!(v, "\n/// Exported `{name}` (no trampoline on this architecture): its hook.").unwrap();
    writeln!(v, "#[cfg(not(target_arch = \"x86_64\"))]\n#[no_mangle]").unwrap();
    writeln!(v, "pub unsafe extern \"C\" fn {name}{} {{", sig(c, true)).unwrap();
    writeln!(v, "    // SAFETY: the hook of the same signature, with the caller's arguments.").unwrap();
    writeln!(v, "    unsafe {{ hook_{name}({}) }}\n}}", call_args.join(", ")).unwrap();
    writeln!(v, "\n/// The hook behind `{name}`'s slot.").unwrap();
    writeln!(v, "pub unsafe extern \"C\" fn hook_{name}{} {{", sig(c, true)).unwrap();
    index
}

fn main() {
    let xml = std::str::from_utf8(khronos_api::GL_XML).unwrap();
    let doc = roxmltree::Document::parse(xml).unwrap();
    let mut commands: BTreeMap<String, Command> = BTreeMap::new();
    for c in doc
        .descendants()
        .filter(|n| n.has_tag_name("command") && n.parent().map(|p| p.has_tag_name("commands")).unwrap_or(false))
    {
        let proto = c.children().find(|n| n.has_tag_name("proto")).unwrap();
        let (ret, name) = text_without_name(proto);
        let params = c
            .children()
            .filter(|n| n.has_tag_name("param"))
            .map(|p| {
                let (ty, name) = text_without_name(p);
                Param { name, ty }
            })
            .collect();
        commands.insert(name, Command { ret, params });
    }
    let mut wanted: BTreeSet<String> = BTreeSet::new();
    for f in doc.descendants().filter(|n| n.has_tag_name("feature") || n.has_tag_name("extension")) {
        let name = f.attribute("name").unwrap_or("");
        let core = f.has_tag_name("feature") && f.attribute("api") == Some("gl") && FEATURES.contains(&name);
        let ext = EXTENSIONS.contains(&name);
        if !(core || ext) {
            continue;
        }
        for r in f.children().filter(|n| n.has_tag_name("require")) {
            for cmd in r.children().filter(|n| n.has_tag_name("command")) {
                wanted.insert(cmd.attribute("name").unwrap().to_string());
            }
        }
    }

    let sig = |c: &Command, with_names: bool| -> String {
        let ps: Vec<String> = c
            .params
            .iter()
            .map(|p| if with_names { format!("p_{}: {}", p.name, rust_type(&p.ty)) } else { rust_type(&p.ty) })
            .collect();
        let ret = rust_type(&c.ret);
        if ret == "()" {
            format!("({})", ps.join(", "))
        } else {
            format!("({}) -> {}", ps.join(", "), ret)
        }
    };

    // The real-function table.
    let mut t = String::new();
    writeln!(t, "// @generated by shim/build.rs from Khronos gl.xml: edit the generator, not this file.").unwrap();
    writeln!(
        t,
        "/// The real driver's entry points ({} commands of GL 1.0-2.1, ARB_multitexture and ARB_shader_objects).",
        wanted.len()
    )
    .unwrap();
    writeln!(t, "#[allow(non_snake_case, dead_code, clippy::type_complexity)]\npub struct RealGl {{").unwrap();
    for name in &wanted {
        let c = &commands[name];
        writeln!(t, "    pub {name}: Option<unsafe extern \"C\" fn{}>,", sig(c, false)).unwrap();
    }
    writeln!(t, "}}\n\nimpl RealGl {{").unwrap();
    writeln!(t, "    /// Resolves every entry point through `resolve` (null: absent).\n    ///\n    /// # Safety\n    /// `resolve` must return either null or the address of the GL function of that name.").unwrap();
    writeln!(t, "    pub unsafe fn load(resolve: &mut dyn FnMut(&core::ffi::CStr) -> *const core::ffi::c_void) -> RealGl {{\n        RealGl {{").unwrap();
    for name in &wanted {
        // SAFETY note emitted once: a nullable function pointer has the layout of a raw pointer.
        writeln!(
            t,
            "            {name}: core::mem::transmute::<*const core::ffi::c_void, Option<_>>(resolve(c\"{name}\")),"
        )
        .unwrap();
    }
    writeln!(t, "        }}\n    }}\n}}").unwrap();

    // The variant entry points.
    let mut v = String::new();
    writeln!(v, "// @generated by shim/build.rs from Khronos gl.xml: edit the generator, not this file.").unwrap();
    let re_families: [(&str, &str); 4] =
        [("glVertex", "vertex"), ("glNormal", "normal"), ("glColor", "color"), ("glTexCoord", "texcoord")];
    let mut exported = Vec::new();
    let mut slots: Slots = Vec::new();
    for name in &wanted {
        let Some((prefix, hook)) = re_families.iter().find(|(p, _)| name.starts_with(p)) else {
            continue;
        };
        let rest = &name[prefix.len()..];
        let mut chars = rest.chars();
        let Some(n) = chars.next().and_then(|c| c.to_digit(10)) else {
            continue;
        };
        let mut suffix: String = chars.collect();
        let vector = suffix.ends_with('v');
        if vector {
            suffix.pop();
        }
        if !["b", "s", "i", "f", "d", "ub", "us", "ui"].contains(&suffix.as_str()) || suffix.ends_with("ARB") {
            continue;
        }
        let n = n as usize;
        let c = &commands[name];
        // Conversion of one component to float (spec 2.1 table 2.9 for normals and colours;
        // vertices are converted directly).
        let conv = |x: &str| -> String {
            if *hook == "vertex" || *hook == "texcoord" {
                return format!("{x} as f32");
            }
            match suffix.as_str() {
                "f" => x.to_string(),
                "d" => format!("{x} as f32"),
                "ub" => format!("({x} as f32 / 255.0)"),
                "us" => format!("({x} as f32 / 65535.0)"),
                "ui" => format!("({x} as f64 / 4294967295.0) as f32"),
                "b" => format!("((2.0 * {x} as f32 + 1.0) / 255.0)"),
                "s" => format!("((2.0 * {x} as f32 + 1.0) / 65535.0)"),
                "i" => format!("((2.0 * {x} as f64 + 1.0) / 4294967295.0) as f32"),
                _ => unreachable!(),
            }
        };
        let comps: Vec<String> = if vector {
            (0..n).map(|i| conv(&format!("v[{i}]"))).collect()
        } else {
            c.params.iter().map(|p| conv(&format!("p_{}", p.name))).collect()
        };
        let args = match *hook {
            "vertex" => {
                let mut a = comps.clone();
                if n < 3 {
                    a.push("0.0".into());
                }
                if n < 4 {
                    a.push("1.0".into());
                }
                format!("[{}]", a.join(", "))
            }
            "normal" => format!("[{}]", comps.join(", ")),
            "texcoord" => {
                let mut a = comps.clone();
                while a.len() < 3 {
                    a.push("0.0".into());
                }
                if a.len() < 4 {
                    a.push("1.0".into());
                }
                format!("[{}]", a.join(", "))
            }
            _ => {
                let mut a = comps.clone();
                if n < 4 {
                    a.push("1.0".into());
                }
                format!("[{}]", a.join(", "))
            }
        };
        let call_args: Vec<String> = c.params.iter().map(|p| format!("p_{}", p.name)).collect();
        writeln!(
            v,
            "\n/// Exported `{name}`: converted and handed to `hooks::{hook}`, then forwarded unless consumed."
        )
        .unwrap();
        let kind = if *hook == "color" { Slot::Color } else { Slot::Attr };
        let slot = slotted(&mut v, &mut slots, name, c, kind, &sig);
        // The hook in two halves: the fast one inline, with the arguments in their registers
        // and the forwarding a tail call; the slow one (the model, the drawing side) out of
        // line, forwarding itself.
        let prelude = |v: &mut String| {
            if vector {
                let p = &c.params[0].name;
                writeln!(v, "    if p_{p}.is_null() {{\n        return;\n    }}").unwrap();
                writeln!(
                    v,
                    "    // SAFETY: the GL contract for {name}: the pointer addresses {n} values; null was checked."
                )
                .unwrap();
                writeln!(v, "    let v = unsafe {{ core::slice::from_raw_parts(p_{p}, {n}) }};").unwrap();
            }
        };
        let forward = |v: &mut String, indent: &str| {
            writeln!(v, "{indent}if let Some(f) = crate::real::slot_real({slot}, |r| r.{name}) {{").unwrap();
            writeln!(
                v,
                "{indent}    // SAFETY: the real driver's function of the same signature, with the caller's arguments."
            )
            .unwrap();
            writeln!(v, "{indent}    unsafe {{ f({}) }}\n{indent}}}", call_args.join(", ")).unwrap();
        };
        prelude(&mut v);
        writeln!(v, "    match crate::hooks::{hook}_fast({args}) {{").unwrap();
        writeln!(v, "        Some(true) => {{}}").unwrap();
        writeln!(v, "        Some(false) => {{").unwrap();
        forward(&mut v, "            ");
        writeln!(v, "        }}").unwrap();
        writeln!(v, "        // SAFETY: the caller's arguments, as this hook was given them.").unwrap();
        writeln!(v, "        None => unsafe {{ slow_{name}({}) }},\n    }}\n}}", call_args.join(", ")).unwrap();
        writeln!(v, "\n/// The slow half of `hook_{name}`: the model and the drawing side, then the forwarding unless consumed.").unwrap();
        writeln!(v, "#[inline(never)]\nunsafe fn slow_{name}{} {{", sig(c, true)).unwrap();
        prelude(&mut v);
        writeln!(v, "    if crate::hooks::{hook}_slow({args}) {{\n        return;\n    }}").unwrap();
        forward(&mut v, "    ");
        writeln!(v, "}}").unwrap();
        if kind == Slot::Color {
            writeln!(v, "\n/// `{name}` while the glBegin lane's attributes go to the driver and the drawing side watches its colours (`crate::slots::Colours::Watch`): the driver's between the lane's primitives, the hook inside one.").unwrap();
            // The quick form calls nothing before its tail call (the colour stays in its
            // registers); the general one, out of line, looks the thread up first.
            writeln!(v, "unsafe extern \"C\" fn watch_{name}{} {{", sig(c, true)).unwrap();
            writeln!(v, "    match crate::context::lane_open_quick() {{").unwrap();
            writeln!(v, "        // SAFETY: the caller's arguments, as this function was given them.").unwrap();
            writeln!(v, "        Some(true) => unsafe {{ hook_{name}({}) }},", call_args.join(", ")).unwrap();
            writeln!(v, "        Some(false) => match crate::real::slot_loaded({slot}, |r| r.{name}) {{").unwrap();
            writeln!(v, "            // SAFETY: the driver's {name}, with the caller's arguments.").unwrap();
            writeln!(v, "            Some(f) => unsafe {{ f({}) }},", call_args.join(", ")).unwrap();
            writeln!(v, "            // SAFETY: the caller's arguments.").unwrap();
            writeln!(
                v,
                "            None => unsafe {{ watch_general_{name}({}) }},\n        }},",
                call_args.join(", ")
            )
            .unwrap();
            writeln!(v, "        // SAFETY: the caller's arguments.").unwrap();
            writeln!(v, "        None => unsafe {{ watch_general_{name}({}) }},\n    }}\n}}", call_args.join(", "))
                .unwrap();
            writeln!(v, "\n/// `watch_{name}` past its quick form.\n#[cold]\n#[inline(never)]").unwrap();
            writeln!(v, "unsafe extern \"C\" fn watch_general_{name}{} {{", sig(c, true)).unwrap();
            writeln!(v, "    if crate::context::lane_primitive_open() {{").unwrap();
            writeln!(v, "        // SAFETY: the caller's arguments, as this function was given them.").unwrap();
            writeln!(v, "        return unsafe {{ hook_{name}({}) }};\n    }}", call_args.join(", ")).unwrap();
            forward(&mut v, "    ");
            writeln!(v, "}}").unwrap();
        }
        exported.push(name.clone());
    }
    let hand = hand_exports("src/hooks.rs");
    let window = hand_exports("src/window.rs");
    families(&mut v, &commands, &wanted, &hand, &mut exported, &mut slots, &sig);

    // Every other GL command: a pass-through that first draws the split path's pending batch,
    // so the batch keeps its place in the program's command order. Hand-written hooks
    // (shim/src/hooks.rs) are skipped.
    for name in &wanted {
        if exported.contains(name) || hand.contains(name) {
            continue;
        }
        let c = &commands[name];
        let call_args: Vec<String> = c.params.iter().map(|p| format!("p_{}", p.name)).collect();
        let ret = rust_type(&c.ret);
        writeln!(v, "\n/// Exported `{name}`: the pending batch first, then the driver's.").unwrap();
        let slot = slotted(&mut v, &mut slots, name, c, Slot::Follow, &sig);
        if makes_vertices(name) {
            writeln!(v, "    crate::begin_end::hand_over();").unwrap();
            writeln!(v, "    crate::batch::flush_pending();").unwrap();
        } else if keeps_program(name) {
            writeln!(v, "    if !crate::begin_end::rejected() {{\n        crate::batch::flush_batch();\n    }}")
                .unwrap();
        } else if allowed_in_begin_end(name) {
            writeln!(v, "    crate::batch::flush_pending();").unwrap();
        } else {
            // Between glBegin and glEnd the driver gets it as is, and rejects it.
            writeln!(v, "    if !crate::begin_end::rejected() {{\n        crate::batch::flush_pending();\n    }}")
                .unwrap();
        }
        writeln!(v, "    match crate::real::slot_real({slot}, |r| r.{name}) {{").unwrap();
        writeln!(
            v,
            "        // SAFETY: the real driver's function of the same signature, with the caller's arguments."
        )
        .unwrap();
        writeln!(v, "        Some(f) => unsafe {{ f({}) }},", call_args.join(", ")).unwrap();
        if ret == "()" {
            writeln!(v, "        None => {{}}").unwrap();
        } else {
            writeln!(v, "        // SAFETY: the driver lacks the function: an all-zero value (0, null) of its type.")
                .unwrap();
            writeln!(v, "        None => unsafe {{ core::mem::zeroed() }},").unwrap();
        }
        writeln!(v, "    }}\n}}").unwrap();
        exported.push(name.clone());
    }
    // The hand-written exports of hooks.rs are trampolines too (its `export!` macro): state
    // slots, whose hooks are `crate::hooks::<name>::hook`; their offsets by name.
    writeln!(v, "\n/// The slot of each hand-written export of hooks.rs, by name.\n#[allow(non_upper_case_globals)]\npub mod slot {{").unwrap();
    for h in &hand {
        writeln!(v, "    pub const {h}: usize = {};", slots.len()).unwrap();
        slots.push((h.clone(), Slot::State));
    }
    writeln!(v, "}}").unwrap();
    let hook_path = |name: &str| {
        if hand.contains(name) {
            format!("crate::hooks::{name}::hook")
        } else {
            format!("hook_{name}")
        }
    };
    // The slots, and the switch between each slot's hook and its real function.
    writeln!(v, "\n/// The slot of every slotted export, in the order of `SLOT_NAMES`: the address its trampoline jumps to (its hook until `retarget`).").unwrap();
    writeln!(v, "pub static SLOTS: [core::sync::atomic::AtomicPtr<core::ffi::c_void>; {}] = [", slots.len()).unwrap();
    for (name, _) in &slots {
        writeln!(v, "    core::sync::atomic::AtomicPtr::new({} as *mut core::ffi::c_void),", hook_path(name)).unwrap();
    }
    writeln!(v, "];").unwrap();
    writeln!(v, "\n/// The driver's function of every slot, for the hooks' forwarding (null until `retarget` runs at the first MakeCurrent, or where the driver lacks it; see `crate::real::slot_real`).").unwrap();
    writeln!(v, "pub static REALS: [core::sync::atomic::AtomicPtr<core::ffi::c_void>; {}] = [const {{ core::sync::atomic::AtomicPtr::new(core::ptr::null_mut()) }}; {}];", slots.len(), slots.len()).unwrap();
    writeln!(v, "\n/// The slotted exports by name, in slot order, with whether each is a state call (`true`: the real function only under mode=off).").unwrap();
    writeln!(v, "pub const SLOT_NAMES: &[(&str, bool)] = &[").unwrap();
    for (name, kind) in &slots {
        writeln!(v, "    (\"{name}\", {}),", *kind == Slot::State).unwrap();
    }
    writeln!(v, "];").unwrap();
    writeln!(v, "\n/// Points every slot at its hook, or at the driver's function (where it has one) for the slots that need no hook now: with `follow_real` the ones needed only while a context is followed, with `state_real` the state calls too, with `attr_real` the vertex attributes. Also fills `REALS`, the hooks' way to the driver.").unwrap();
    writeln!(v, "pub fn retarget(r: &crate::real::RealGl, follow_real: bool, state_real: bool, attr_real: bool) {{")
        .unwrap();
    writeln!(v, "    use core::ffi::c_void;\n    let set = |i: usize, hook: *mut c_void, real: Option<*mut c_void>, to_real: bool| {{").unwrap();
    writeln!(v, "        let target = if to_real {{ real.unwrap_or(hook) }} else {{ hook }};").unwrap();
    writeln!(v, "        SLOTS[i].store(target, core::sync::atomic::Ordering::Relaxed);").unwrap();
    writeln!(v, "        REALS[i].store(real.unwrap_or(core::ptr::null_mut()), core::sync::atomic::Ordering::Relaxed);\n    }};").unwrap();
    for (i, (name, kind)) in slots.iter().enumerate() {
        let flag = match kind {
            Slot::State => "state_real",
            Slot::Follow => "follow_real",
            Slot::Attr | Slot::Color => "attr_real",
        };
        writeln!(v, "    set({i}, {} as *mut c_void, r.{name}.map(|f| f as *mut c_void), {flag});", hook_path(name))
            .unwrap();
    }
    writeln!(v, "}}").unwrap();
    writeln!(v, "\n/// Points the vertex-attribute slots at the driver's functions (`to_real`, where `retarget` found one) or at their hooks, glColor's (with `to_real`) as `colours` says; the other slots stay as they are.").unwrap();
    writeln!(v, "pub fn retarget_attributes(to_real: bool, colours: crate::slots::Colours) {{").unwrap();
    writeln!(v, "    use crate::slots::Colours;").unwrap();
    writeln!(v, "    use core::ffi::c_void;\n    use core::sync::atomic::Ordering::Relaxed;").unwrap();
    writeln!(v, "    let set = |i: usize, hook: *mut c_void, to_real: bool| {{\n        let real = REALS[i].load(Relaxed);\n        SLOTS[i].store(if to_real && !real.is_null() {{ real }} else {{ hook }}, Relaxed);\n    }};").unwrap();
    for (i, (name, kind)) in slots.iter().enumerate() {
        match kind {
            Slot::Attr => writeln!(v, "    set({i}, {} as *mut c_void, to_real);", hook_path(name)).unwrap(),
            Slot::Color => writeln!(
                v,
                "    match colours {{\n        Colours::Watch if to_real => SLOTS[{i}].store(watch_{name} as *mut c_void, Relaxed),\n        c => set({i}, {} as *mut c_void, to_real && c == Colours::Driver),\n    }}",
                hook_path(name)
            )
            .unwrap(),
            _ => {}
        }
    }
    writeln!(v, "}}").unwrap();
    println!("cargo:rerun-if-changed=src/hooks.rs");
    println!("cargo:rerun-if-changed=src/window.rs");

    // The tables the GetProcAddress wrappers and the dlsym hook hand out, from the same lists
    // that made the exports: sorted by name for a binary search.
    let mut gl_table: Vec<(String, String)> = exported.iter().map(|e| (e.clone(), e.clone())).collect();
    gl_table.extend(hand.iter().map(|h| (h.clone(), format!("crate::hooks::{h}"))));
    let window_table: Vec<(String, String)> = window
        .iter()
        .filter(|w| w.starts_with("gl") || w.starts_with("egl") || w.starts_with("OSMesa"))
        .map(|w| (w.clone(), format!("crate::window::{w}")))
        .collect();
    for (table, doc) in [
        (
            (gl_table, "GL_EXPORTS"),
            "Every GL export (generated here or hand-written in hooks.rs) by name, sorted: what the GetProcAddress wrappers hand back.",
        ),
        (
            (window_table, "WINDOW_EXPORTS"),
            "The window-system exports of window.rs by name, sorted: what the dlsym hook also hands back.",
        ),
    ] {
        let ((mut rows, name), doc) = (table, doc);
        rows.sort();
        for w in rows.windows(2) {
            assert!(w[0].0 != w[1].0, "{} exported twice", w[0].0);
        }
        writeln!(v, "\n/// {doc}").unwrap();
        writeln!(v, "pub const {name}: &[(&str, *const core::ffi::c_void)] = &[").unwrap();
        for (n, path) in &rows {
            writeln!(v, "    (\"{n}\", {path} as *const core::ffi::c_void),").unwrap();
        }
        writeln!(v, "];").unwrap();
    }

    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").unwrap());
    std::fs::write(out.join("real_gl.rs"), t).unwrap();
    std::fs::write(out.join("variants.rs"), v).unwrap();
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=../src/gl_features.rs");
}
