//! The driver-side toon path: a GLSL 1.20 compatibility program that reads the fixed-function
//! light and material state built-ins (gl_LightSource, gl_FrontMaterial, gl_LightModel,
//! gl_NormalMatrix) as they are when the driver executes the draw. Display lists, vertex
//! arrays and buffer objects therefore need nothing special: their geometry is shaded with the
//! state of the moment of execution. Two variants share the source:
//! - per vertex (`mode=vertex`): t = L.n at each vertex, interpolated signed, as the CPU path;
//! - per pixel (`mode=pixel`): t from the interpolated, renormalised normal at each pixel.
//!
//! The band weight comes from the same ramp texture as the CPU path, so the boundary and the
//! colours are the same.

use celgl::gl as e;
use celgl::state::GlState;
use glow::HasContext;
use std::collections::HashMap;

/// How one enabled light enters the program.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum LightKind {
    Directional,
    Positional,
    Spot,
}

/// Everything the generated program depends on. Each distinct variant is compiled once per
/// context and cached: the program has no loops over absent lights, no branches on state, and
/// no per-draw uniforms.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Variant {
    per_pixel: bool,
    lights: Vec<(u8, LightKind)>,
    /// Colour material: (0 ambient, 1 diffuse, 2 both, 3 emission; front; back).
    color_material: Option<(u8, bool, bool)>,
    /// 0 as given, 1 GL_NORMALIZE, 2 GL_RESCALE_NORMAL.
    nmode: u8,
    /// 0 none, 1 modulate, 2 replace, 3 decal: the program's texture on unit 0.
    tex_mode: u8,
    two_side: bool,
    /// Fog: 0 none, 1 linear, 2 exp, 3 exp2; and whether its distance is glFogCoord's.
    fog: (u8, bool),
    /// Texture coordinate generation of S and T on unit 0: 0 off, 1 object linear, 2 eye linear,
    /// 3 sphere map.
    texgen: [u8; 2],
}

impl Variant {
    /// The variant for a draw made with this state.
    pub fn for_state(st: &GlState, per_pixel: bool) -> Variant {
        let l = &st.lighting;
        let lights = l
            .lights
            .iter()
            .enumerate()
            .filter(|(_, x)| x.enabled)
            .map(|(i, x)| {
                let kind = if x.position.w == 0.0 {
                    LightKind::Directional
                } else if x.spot_cutoff != 180.0 {
                    LightKind::Spot
                } else {
                    LightKind::Positional
                };
                (i as u8, kind)
            })
            .collect();
        let color_material = l
            .color_material
            .then(|| {
                let mode = match l.color_material_mode {
                    e::AMBIENT => 0,
                    e::DIFFUSE => 1,
                    e::AMBIENT_AND_DIFFUSE => 2,
                    e::EMISSION => 3,
                    _ => return None,
                };
                Some((mode, l.color_material_face != e::BACK, l.color_material_face != e::FRONT))
            })
            .flatten();
        let u0 = st.units[0];
        Variant {
            per_pixel,
            lights,
            color_material,
            nmode: if st.transform.normalize {
                1
            } else if st.transform.rescale_normal {
                2
            } else {
                0
            },
            tex_mode: if !u0.enabled_2d {
                0
            } else {
                match u0.env_mode {
                    e::REPLACE => 2,
                    e::DECAL => 3,
                    _ => 1,
                }
            },
            two_side: l.model.two_side,
            texgen: std::array::from_fn(|i| {
                if !u0.texgen[i] {
                    0
                } else {
                    match u0.texgen_mode[i] {
                        e::OBJECT_LINEAR => 1,
                        e::SPHERE_MAP => 3,
                        _ => 2,
                    }
                }
            }),
            fog: if !st.fog {
                (0, false)
            } else {
                let mode = match st.fog_mode {
                    e::LINEAR => 1,
                    e::EXP2 => 3,
                    _ => 2,
                };
                (mode, st.fog_coord)
            },
        }
    }

    /// The GLSL 1.20 sources (vertex, fragment).
    fn sources(&self) -> (String, String) {
        use std::fmt::Write as _;
        let mut terms = String::from(
            "vec4 direction(vec3 v) {\n\
             \x20   float m = max(abs(v.x), max(abs(v.y), abs(v.z)));\n\
             \x20   if (!(m > 0.0) || m > 3.0e38) return vec4(0.0);\n\
             \x20   vec3 u = v / m;\n\
             \x20   float l = length(u);\n\
             \x20   if (!(l > 0.0)) return vec4(0.0);\n\
             \x20   return vec4(u / l, (m > 1.0e-12 && m < 1.0e12) ? 1.0 : 0.25);\n\
             }\n\
             vec2 terms(vec3 n, vec3 p) {\n\
             \x20   float f = -3.0e38;\n\
             \x20   float b = -3.0e38;\n\
             \x20   vec4 dl;\n",
        );
        for &(i, kind) in &self.lights {
            let src = format!("gl_LightSource[{i}]");
            match kind {
                LightKind::Directional => writeln!(terms, "    dl = direction({src}.position.xyz);").unwrap(),
                _ => writeln!(terms, "    dl = direction({src}.position.xyz / {src}.position.w - p);").unwrap(),
            }
            if kind == LightKind::Spot {
                writeln!(
                    terms,
                    "    if (dl.w > 0.0 && dot(-dl.xyz, direction({src}.spotDirection).xyz) < {src}.spotCosCutoff) dl.w = 0.0;"
                )
                .unwrap();
            }
            terms.push_str("    if (dl.w > 0.0) { float t = dot(dl.xyz, n); f = max(f, t); b = max(b, -t); }\n");
        }
        terms.push_str(
            "    if (f < -1.0e38) f = -2.0; // no light reaches: below every threshold\n\
             \x20   if (b < -1.0e38) b = -2.0;\n\
             \x20   return clamp(vec2(f, b), -2.0, 2.0);\n\
             }\n",
        );
        let mut colours = String::new();
        for (face, name) in [(0, "Front"), (1, "Back")] {
            if face == 1 && !self.two_side {
                break;
            }
            let cm = self.color_material.filter(|&(_, f, b)| if face == 0 { f } else { b });
            let mat = if face == 0 { "gl_FrontMaterial" } else { "gl_BackMaterial" };
            let out = if face == 0 { ("v_cs", "v_ci") } else { ("v_cs_b", "v_ci_b") };
            match cm {
                None => {
                    // The driver's own products of light and material, as the list or draw sets them.
                    write!(colours, "    vec3 base{face} = gl_{name}LightModelProduct.sceneColor.rgb").unwrap();
                    for &(i, _) in &self.lights {
                        write!(colours, " + gl_{name}LightProduct[{i}].ambient.rgb").unwrap();
                    }
                    colours.push_str(";\n");
                    write!(colours, "    vec3 lit{face} = base{face}").unwrap();
                    for &(i, _) in &self.lights {
                        write!(colours, " + gl_{name}LightProduct[{i}].diffuse.rgb").unwrap();
                    }
                    colours.push_str(";\n");
                    writeln!(colours, "    float a{face} = {mat}.diffuse.a;").unwrap();
                }
                Some((mode, _, _)) => {
                    let am = if mode == 0 || mode == 2 { "gl_Color".to_string() } else { format!("{mat}.ambient") };
                    let dm = if mode == 1 || mode == 2 { "gl_Color".to_string() } else { format!("{mat}.diffuse") };
                    let em = if mode == 3 { "gl_Color".to_string() } else { format!("{mat}.emission") };
                    write!(colours, "    vec3 amb{face} = gl_LightModel.ambient.rgb").unwrap();
                    for &(i, _) in &self.lights {
                        write!(colours, " + gl_LightSource[{i}].ambient.rgb").unwrap();
                    }
                    colours.push_str(";\n");
                    write!(colours, "    vec3 dif{face} = vec3(0.0)").unwrap();
                    for &(i, _) in &self.lights {
                        write!(colours, " + gl_LightSource[{i}].diffuse.rgb").unwrap();
                    }
                    colours.push_str(";\n");
                    writeln!(colours, "    vec3 base{face} = {em}.rgb + amb{face} * {am}.rgb;").unwrap();
                    writeln!(colours, "    vec3 lit{face} = base{face} + dif{face} * {dm}.rgb;").unwrap();
                    writeln!(colours, "    float a{face} = {dm}.a;").unwrap();
                }
            }
            writeln!(colours, "    {} = vec4(clamp(base{face}, 0.0, 1.0), clamp(a{face}, 0.0, 1.0));", out.0).unwrap();
            writeln!(colours, "    {} = vec4(clamp(lit{face}, 0.0, 1.0), {}.a);", out.1, out.0).unwrap();
        }
        let two = self.two_side;
        let mut varyings = String::from("varying vec4 v_cs;\nvarying vec4 v_ci;\n");
        if two {
            varyings.push_str("varying vec4 v_cs_b;\nvarying vec4 v_ci_b;\n");
        }
        if self.per_pixel {
            varyings.push_str("varying vec3 v_n;\nvarying vec3 v_eye;\n");
        } else {
            varyings.push_str("varying vec2 v_t;\n");
        }
        let normal = match self.nmode {
            1 => "    vec4 dn = direction(n);\n    n = dn.xyz;\n",
            2 => "    n *= gl_NormalScale;\n    vec4 dn = direction(n);\n    if (dn.w < 0.5) n = dn.xyz;\n",
            _ => "    vec4 dn = direction(n);\n    if (dn.w < 0.5) n = dn.xyz; // degenerate length: the direction\n",
        };
        let per_vertex_terms = if self.per_pixel {
            "    v_n = n;\n    v_eye = eye3;\n".to_string()
        } else {
            "    v_t = dn.w > 0.0 ? terms(n, eye3) : vec2(-2.0);\n".to_string()
        };
        let tex = if self.tex_mode == 0 {
            String::new()
        } else {
            let mut t = String::from("    vec4 tc = gl_MultiTexCoord0;\n");
            if self.texgen.contains(&3) {
                // Sphere map (spec 2.11.4): r = u - 2 n (n.u), m = 2 |r + (0,0,1)|.
                t.push_str(
                    "    vec3 su = normalize(eye.xyz);\n\
                     \x20   vec3 sr = reflect(su, normalize(gl_NormalMatrix * gl_Normal));\n\
                     \x20   vec2 sm = sr.xy / (2.0 * length(sr + vec3(0.0, 0.0, 1.0))) + 0.5;\n",
                );
            }
            for (i, (c, plane)) in [("s", "S"), ("t", "T")].into_iter().enumerate() {
                match self.texgen[i] {
                    1 => t.push_str(&format!("    tc.{c} = dot(gl_ObjectPlane{plane}[0], gl_Vertex);\n")),
                    2 => t.push_str(&format!("    tc.{c} = dot(gl_EyePlane{plane}[0], eye);\n")),
                    3 => t.push_str(&format!("    tc.{c} = sm.{};\n", if i == 0 { "x" } else { "y" })),
                    _ => {}
                }
            }
            t.push_str("    gl_TexCoord[0] = gl_TextureMatrix[0] * tc;\n");
            t
        };
        let fog_vs = match self.fog {
            (0, _) => "",
            (_, true) => "    gl_FogFragCoord = gl_FogCoord;\n",
            _ => "    gl_FogFragCoord = abs(eye.z);\n",
        };
        // As the fixed-function pipeline fogs: the fog colour mixed in by the fog factor.
        let fog_factor = match self.fog.0 {
            1 => "    float fog = (gl_Fog.end - gl_FogFragCoord) * gl_Fog.scale;\n",
            2 => "    float fog = exp(-gl_Fog.density * gl_FogFragCoord);\n",
            3 => "    float fog = exp(-pow(gl_Fog.density * gl_FogFragCoord, 2.0));\n",
            _ => "",
        };
        let fog_fs = if fog_factor.is_empty() {
            String::new()
        } else {
            format!("{fog_factor}    c.rgb = mix(gl_Fog.color.rgb, c.rgb, clamp(fog, 0.0, 1.0));\n")
        };
        let vs = format!(
            "#version 120\n{varyings}{terms}void main() {{\n\
             \x20   vec4 eye = gl_ModelViewMatrix * gl_Vertex;\n\
             \x20   gl_Position = ftransform();\n\
             \x20   gl_ClipVertex = eye;\n\
             {tex}{fog_vs}\
             \x20   vec3 eye3 = eye.w != 0.0 ? eye.xyz / eye.w : eye.xyz;\n\
             \x20   vec3 n = gl_NormalMatrix * gl_Normal;\n\
             {normal}{per_vertex_terms}{colours}\
             \x20   gl_FrontColor = v_ci;\n\
             }}\n"
        );
        let back = if two { "!gl_FrontFacing" } else { "false" };
        let t = if self.per_pixel {
            "    vec4 dn = direction(v_n);\n    float t = dn.w > 0.0 ? terms(back ? -dn.xyz : dn.xyz, v_eye).x : -2.0;\n"
        } else if two {
            "    float t = back ? v_t.y : v_t.x;\n"
        } else {
            "    float t = v_t.x;\n"
        };
        let pick = if two {
            "    vec4 cs = back ? v_cs_b : v_cs;\n    vec4 ci = back ? v_ci_b : v_ci;\n"
        } else {
            "    vec4 cs = v_cs;\n    vec4 ci = v_ci;\n"
        };
        let texturing = match self.tex_mode {
            1 => "    c *= texture2D(u_tex, gl_TexCoord[0].st);\n",
            2 => "    c = texture2D(u_tex, gl_TexCoord[0].st);\n",
            3 => "    vec4 tx = texture2D(u_tex, gl_TexCoord[0].st);\n    c = vec4(mix(c.rgb, tx.rgb, tx.a), c.a);\n",
            _ => "",
        };
        let fs_terms = if self.per_pixel { terms.as_str() } else { "" };
        let fs = format!(
            "#version 120\nuniform sampler1D u_ramp;\nuniform sampler2D u_tex;\nuniform vec2 u_ramp_map;\n{varyings}{fs_terms}\
             void main() {{\n\
             \x20   bool back = {back};\n\
             {t}\
             \x20   float w = texture1D(u_ramp, t * u_ramp_map.x + u_ramp_map.y).r;\n\
             {pick}\
             \x20   vec4 c = vec4(mix(cs.rgb, ci.rgb, w), ci.a);\n\
             {texturing}{fog_fs}\
             \x20   gl_FragColor = c;\n\
             }}\n"
        );
        (vs, fs)
    }
}

/// Why the shader path declined a draw (then it is drawn as stock).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Decline {
    ProgramShader,
    TexGen,
    OtherTextureUnits,
    NoGlsl,
}

impl Decline {
    /// For the log and reports.
    pub fn reason(self) -> &'static str {
        match self {
            Decline::ProgramShader => "the program's own shader is bound",
            Decline::TexGen => "texture coordinate generation other than S/T object, eye or sphere map on unit 0",
            Decline::OtherTextureUnits => "textures on units other than 0, or not 2D",
            Decline::NoGlsl => "the driver has no GLSL 1.20",
        }
    }
}

/// The toon programs of one context, by variant.
pub struct ToonPrograms {
    ramp_unit: u32,
    ramp_map: (f32, f32),
    cache: HashMap<Variant, Option<glow::NativeProgram>>,
    /// The driver offers GLSL 1.20 (GL 2.0 or later, not ES).
    pub available: bool,
}

/// At most this many variants per context; past it the cache starts over.
const MAX_VARIANTS: usize = 64;

impl ToonPrograms {
    /// For the ramp on `ramp_unit`, sampled at s = t * map.0 + map.1.
    pub fn new(g: &glow::Context, ramp_unit: u32, ramp_map: (f32, f32)) -> ToonPrograms {
        let v = g.version();
        ToonPrograms {
            ramp_unit,
            ramp_map,
            cache: HashMap::new(),
            available: (v.major, v.minor) >= (2, 0) && !v.is_embedded,
        }
    }

    /// Whether the program can shade a draw made with this state.
    pub fn check(st: &GlState) -> Result<(), Decline> {
        if st.program != 0 {
            return Err(Decline::ProgramShader);
        }
        let used = &st.units[..st.units_touched.max(1)];
        // Generated S and T on unit 0 (object, eye linear, sphere map) are reproduced; R, Q,
        // other modes and other units are not.
        let u0 = used[0];
        let supported = |i: usize| {
            !u0.texgen[i] || matches!(u0.texgen_mode[i], 0 | e::EYE_LINEAR | e::OBJECT_LINEAR | e::SPHERE_MAP)
        };
        if u0.any() && (u0.texgen[2] || u0.texgen[3] || !supported(0) || !supported(1)) {
            return Err(Decline::TexGen);
        }
        if used[1..].iter().any(|u| u.any_texgen() && u.any()) {
            return Err(Decline::TexGen);
        }
        let u0 = used[0];
        if used[1..].iter().any(|u| u.any()) || u0.enabled_1d && !u0.enabled_2d || u0.enabled_3d || u0.enabled_cube {
            return Err(Decline::OtherTextureUnits);
        }
        Ok(())
    }

    /// Binds the program for this variant, building it on first use. False when it cannot be
    /// built (logged once per variant).
    pub fn bind(&mut self, g: &glow::Context, v: &Variant) -> bool {
        if !self.available {
            return false;
        }
        if !self.cache.contains_key(v) {
            if self.cache.len() >= MAX_VARIANTS {
                for (_, p) in self.cache.drain() {
                    if let Some(p) = p {
                        // SAFETY: a program this context created and no longer binds.
                        unsafe { g.delete_program(p) };
                    }
                }
            }
            let p = build(g, v, self.ramp_unit, self.ramp_map)
                .map_err(|log| crate::config::log(&format!("cannot build the toon program: {}", log.trim())))
                .ok();
            self.cache.insert(v.clone(), p);
        }
        match self.cache.get(v).copied().flatten() {
            Some(p) => {
                // SAFETY: a linked program of this context.
                unsafe { g.use_program(Some(p)) };
                true
            }
            None => false,
        }
    }

    /// Unbinds (the program had none of its own bound, see `check`).
    pub fn unbind(&self, g: &glow::Context) {
        // SAFETY: returning to fixed function, the state `check` found.
        unsafe { g.use_program(None) }
    }
}

fn build(g: &glow::Context, v: &Variant, ramp_unit: u32, ramp_map: (f32, f32)) -> Result<glow::NativeProgram, String> {
    let (vs, fs) = v.sources();
    // SAFETY: plain GL object creation on the current context; every object is checked and
    // deleted on failure. The program is bound only to set its constant uniforms, while the
    // program has none of its own bound (the caller's protocol), and unbound again.
    unsafe {
        let p = g.create_program()?;
        let mut shaders = Vec::new();
        for (ty, src) in [(glow::VERTEX_SHADER, &vs), (glow::FRAGMENT_SHADER, &fs)] {
            let s = g.create_shader(ty)?;
            g.shader_source(s, src);
            g.compile_shader(s);
            if !g.get_shader_compile_status(s) {
                let log = g.get_shader_info_log(s);
                g.delete_shader(s);
                g.delete_program(p);
                return Err(log);
            }
            g.attach_shader(p, s);
            shaders.push(s);
        }
        g.link_program(p);
        for s in shaders {
            g.detach_shader(p, s);
            g.delete_shader(s);
        }
        if !g.get_program_link_status(p) {
            let log = g.get_program_info_log(p);
            g.delete_program(p);
            return Err(log);
        }
        g.use_program(Some(p));
        g.uniform_1_i32(g.get_uniform_location(p, "u_ramp").as_ref(), ramp_unit as i32);
        g.uniform_1_i32(g.get_uniform_location(p, "u_tex").as_ref(), 0);
        g.uniform_2_f32(g.get_uniform_location(p, "u_ramp_map").as_ref(), ramp_map.0, ramp_map.1);
        g.use_program(None);
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variants_follow_the_state() {
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        st.set_enabled(e::LIGHT0 + 2, true);
        st.light(e::LIGHT0 + 2, e::POSITION, &[1.0, 2.0, 3.0, 1.0]);
        let v = Variant::for_state(&st, false);
        assert_eq!(v.lights, vec![(0, LightKind::Directional), (2, LightKind::Positional)]);
        let (vs, fs) = v.sources();
        assert!(vs.contains("gl_LightSource[2].position.xyz / gl_LightSource[2].position.w"));
        assert!(!vs.contains("gl_LightSource[1]"), "absent lights cost nothing");
        assert!(!fs.contains("terms("), "per-vertex variant: no per-pixel terms");
        assert!(!vs.contains("v_cs_b"), "one-sided: no back colours");
        let p = Variant::for_state(&st, true);
        assert!(p.sources().1.contains("terms("));
        st.set_enabled(e::COLOR_MATERIAL, true);
        assert!(Variant::for_state(&st, false).sources().0.contains("gl_Color"));
    }
}
