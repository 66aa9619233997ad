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

const VERTEX: &str = r#"
uniform int u_light[8];
uniform int u_cm_mode;   // 0 none, 1 ambient, 2 diffuse, 3 ambient and diffuse, 4 emission
uniform int u_cm_front;
uniform int u_cm_back;
uniform int u_nmode;     // 0 as given, 1 GL_NORMALIZE, 2 GL_RESCALE_NORMAL
varying vec3 v_n;
varying vec3 v_eye;
varying vec4 v_cs;
varying vec4 v_ci;
varying vec4 v_cs_b;
varying vec4 v_ci_b;
varying vec2 v_t;

TERMS

void colours(bool back, out vec4 cs, out vec4 ci) {
    vec4 am = back ? gl_BackMaterial.ambient : gl_FrontMaterial.ambient;
    vec4 dm = back ? gl_BackMaterial.diffuse : gl_FrontMaterial.diffuse;
    vec4 em = back ? gl_BackMaterial.emission : gl_FrontMaterial.emission;
    if ((back ? u_cm_back : u_cm_front) != 0) {
        if (u_cm_mode == 1 || u_cm_mode == 3) am = gl_Color;
        if (u_cm_mode == 2 || u_cm_mode == 3) dm = gl_Color;
        if (u_cm_mode == 4) em = gl_Color;
    }
    vec3 amb = gl_LightModel.ambient.rgb;
    vec3 dif = vec3(0.0);
    for (int i = 0; i < 8; i++) {
        if (u_light[i] != 0) {
            amb += gl_LightSource[i].ambient.rgb;
            dif += gl_LightSource[i].diffuse.rgb;
        }
    }
    vec3 base = em.rgb + amb * am.rgb;
    cs = vec4(clamp(base, 0.0, 1.0), clamp(dm.a, 0.0, 1.0));
    ci = vec4(clamp(base + dif * dm.rgb, 0.0, 1.0), cs.a);
}

void main() {
    vec4 eye = gl_ModelViewMatrix * gl_Vertex;
    gl_Position = ftransform();
    gl_ClipVertex = eye;
    gl_TexCoord[0] = gl_TextureMatrix[0] * gl_MultiTexCoord0;
    vec3 n = gl_NormalMatrix * gl_Normal;
    if (u_nmode == 2) n *= gl_NormalScale;
    vec4 dn = direction(n);
    if (u_nmode == 1 || dn.w < 0.5) n = dn.xyz; // normalised, or degenerate length
    v_n = n;
    v_eye = eye.w != 0.0 ? eye.xyz / eye.w : eye.xyz;
    v_t = dn.w > 0.0 ? terms(n, v_eye) : vec2(-2.0);
    colours(false, v_cs, v_ci);
    colours(true, v_cs_b, v_ci_b);
    gl_FrontColor = v_ci;
}
"#;

/// Shared by both stages: the robust direction of a vector and the signed diffuse terms.
const TERMS: &str = r#"
uniform int u_light_t[8];
// xyz: unit direction; w: 1 usable as is, 0.25 usable but degenerate length, 0 none.
vec4 direction(vec3 v) {
    float m = max(abs(v.x), max(abs(v.y), abs(v.z)));
    if (!(m > 0.0) || m > 3.0e38) return vec4(0.0);
    vec3 u = v / m;
    float l = length(u);
    if (!(l > 0.0)) return vec4(0.0);
    return vec4(u / l, (m > 1.0e-12 && m < 1.0e12) ? 1.0 : 0.25);
}
vec2 terms(vec3 n, vec3 p) {
    float f = -3.0e38;
    float b = -3.0e38;
    for (int i = 0; i < 8; i++) {
        if (u_light_t[i] != 0) {
            vec4 lp = gl_LightSource[i].position;
            vec3 d = lp.w == 0.0 ? lp.xyz : lp.xyz / lp.w - p;
            vec4 dl = direction(d);
            if (dl.w > 0.0 && lp.w != 0.0 && gl_LightSource[i].spotCutoff != 180.0) {
                vec4 sd = direction(gl_LightSource[i].spotDirection);
                if (dot(-dl.xyz, sd.xyz) < gl_LightSource[i].spotCosCutoff) dl.w = 0.0;
            }
            if (dl.w > 0.0) {
                float t = dot(dl.xyz, n);
                f = max(f, t);
                b = max(b, -t);
            }
        }
    }
    if (f < -1.0e38) f = -2.0; // no light reaches: below every threshold
    if (b < -1.0e38) b = -2.0;
    return clamp(vec2(f, b), -2.0, 2.0);
}
"#;

const FRAGMENT: &str = r#"
uniform sampler1D u_ramp;
uniform sampler2D u_tex;
uniform int u_tex_mode;  // 0 none, 1 modulate, 2 replace, 3 decal
uniform int u_per_pixel;
uniform int u_two_side;
uniform vec2 u_ramp_map;
varying vec3 v_n;
varying vec3 v_eye;
varying vec4 v_cs;
varying vec4 v_ci;
varying vec4 v_cs_b;
varying vec4 v_ci_b;
varying vec2 v_t;

TERMS

void main() {
    bool back = u_two_side != 0 && !gl_FrontFacing;
    float t;
    if (u_per_pixel != 0) {
        vec4 dn = direction(v_n);
        t = dn.w > 0.0 ? terms(back ? -dn.xyz : dn.xyz, v_eye).x : -2.0;
    } else {
        t = back ? v_t.y : v_t.x;
    }
    float w = texture1D(u_ramp, t * u_ramp_map.x + u_ramp_map.y).r;
    vec4 cs = back ? v_cs_b : v_cs;
    vec4 ci = back ? v_ci_b : v_ci;
    vec4 c = vec4(mix(cs.rgb, ci.rgb, w), ci.a);
    if (u_tex_mode != 0) {
        vec4 tx = texture2D(u_tex, gl_TexCoord[0].st);
        if (u_tex_mode == 1) c *= tx;
        else if (u_tex_mode == 2) c = tx;
        else c = vec4(mix(c.rgb, tx.rgb, tx.a), c.a);
    }
    gl_FragColor = c;
}
"#;

/// Why the shader path declined a draw (then it is drawn as stock).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Decline {
    ProgramShader,
    Fog,
    TexGen,
    OtherTextureUnits,
    NoGlsl,
}

impl Decline {
    /// For the log and reports.
    pub fn reason(self) -> &'static str {
        match self {
            Decline::ProgramShader => "the program's own shader is bound",
            Decline::Fog => "fog is on",
            Decline::TexGen => "texture coordinate generation is on",
            Decline::OtherTextureUnits => "textures on units other than 0, or not 2D",
            Decline::NoGlsl => "the driver has no GLSL 1.20",
        }
    }
}

#[derive(Default, PartialEq, Clone)]
struct Uniforms {
    light: [i32; 8],
    cm_mode: i32,
    cm_front: i32,
    cm_back: i32,
    nmode: i32,
    tex_mode: i32,
    per_pixel: i32,
    two_side: i32,
}

/// The linked program and its uniform locations.
pub struct ToonProgram {
    program: glow::NativeProgram,
    loc: Vec<Option<glow::NativeUniformLocation>>,
    last: Option<Uniforms>,
}

const NAMES: &[&str] = &[
    "u_light",
    "u_light_t",
    "u_cm_mode",
    "u_cm_front",
    "u_cm_back",
    "u_nmode",
    "u_tex_mode",
    "u_per_pixel",
    "u_two_side",
    "u_ramp",
    "u_tex",
    "u_ramp_map",
];

impl ToonProgram {
    /// Compiles and links the program. Err carries the driver's log.
    pub fn new(g: &glow::Context, ramp_unit: u32, ramp_map: (f32, f32)) -> Result<ToonProgram, String> {
        let v = g.version();
        if (v.major, v.minor) < (2, 0) || v.is_embedded {
            return Err("GL below 2.0".into());
        }
        let header = "#version 120\n";
        let vs = format!("{header}{}", VERTEX.replace("TERMS", TERMS));
        let fs = format!("{header}{}", FRAGMENT.replace("TERMS", TERMS));
        // SAFETY: plain GL object creation on the current context; every object is checked
        // and deleted on failure.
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
            let loc: Vec<_> = NAMES.iter().map(|n| g.get_uniform_location(p, n)).collect();
            // Constant uniforms, set once. glUseProgram is restored by the caller's protocol:
            // this runs only while the program has no program of its own bound.
            g.use_program(Some(p));
            g.uniform_1_i32(loc[9].as_ref(), ramp_unit as i32);
            g.uniform_1_i32(loc[10].as_ref(), 0);
            g.uniform_2_f32(loc[11].as_ref(), ramp_map.0, ramp_map.1);
            g.use_program(None);
            Ok(ToonProgram { program: p, loc, last: None })
        }
    }

    /// Whether the program can shade a draw made with this state.
    pub fn check(st: &GlState) -> Result<(), Decline> {
        if st.program != 0 {
            return Err(Decline::ProgramShader);
        }
        if st.fog {
            return Err(Decline::Fog);
        }
        let used = &st.units[..st.units_touched.max(1)];
        if used.iter().any(|u| u.any_texgen() && u.any()) {
            return Err(Decline::TexGen);
        }
        let u0 = used[0];
        if used[1..].iter().any(|u| u.any()) || u0.enabled_1d && !u0.enabled_2d || u0.enabled_3d || u0.enabled_cube {
            return Err(Decline::OtherTextureUnits);
        }
        Ok(())
    }

    /// Binds the program with uniforms for this state.
    pub fn bind(&mut self, g: &glow::Context, st: &GlState, per_pixel: bool) {
        let l = &st.lighting;
        let cm = if l.color_material {
            match l.color_material_mode {
                e::AMBIENT => 1,
                e::DIFFUSE => 2,
                e::AMBIENT_AND_DIFFUSE => 3,
                e::EMISSION => 4,
                _ => 0,
            }
        } else {
            0
        };
        let u0 = st.units[0];
        let u = Uniforms {
            light: std::array::from_fn(|i| l.lights[i].enabled as i32),
            cm_mode: cm,
            cm_front: (l.color_material_face != e::BACK) as i32,
            cm_back: (l.color_material_face != e::FRONT) as i32,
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
            per_pixel: per_pixel as i32,
            two_side: l.model.two_side as i32,
        };
        // SAFETY: the program is a valid linked program of this context; uniforms match the
        // declared types.
        unsafe {
            g.use_program(Some(self.program));
            if self.last.as_ref() != Some(&u) {
                g.uniform_1_i32_slice(self.loc[0].as_ref(), &u.light);
                g.uniform_1_i32_slice(self.loc[1].as_ref(), &u.light);
                g.uniform_1_i32(self.loc[2].as_ref(), u.cm_mode);
                g.uniform_1_i32(self.loc[3].as_ref(), u.cm_front);
                g.uniform_1_i32(self.loc[4].as_ref(), u.cm_back);
                g.uniform_1_i32(self.loc[5].as_ref(), u.nmode);
                g.uniform_1_i32(self.loc[6].as_ref(), u.tex_mode);
                g.uniform_1_i32(self.loc[7].as_ref(), u.per_pixel);
                g.uniform_1_i32(self.loc[8].as_ref(), u.two_side);
                self.last = Some(u);
            }
        }
    }

    /// Unbinds (the program had none of its own bound, see `check`).
    pub fn unbind(&self, g: &glow::Context) {
        // SAFETY: returning to fixed function, the state `check` found.
        unsafe { g.use_program(None) }
    }
}
