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

use celgl::shading::{
    ColorProperty, CombineFn, CombineKey, CombineOperand, CombineSource, FogMode, LightKind, NormalMode, ShadingKey,
    SpecularKey, TexEnv, TexFormat, TexGen, TexTarget, UnitKey,
};
use glow::HasContext;
use std::fmt::Write as _;

/// Everything the generated program depends on: the draw's shading key and where the band is
/// decided. Each distinct variant is compiled once per context and cached: the program has no
/// loops over absent lights and no branches on state; its only per-draw uniforms are those of
/// [`Variant::model_uniforms`], set where they changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Variant {
    /// The draw's shading key.
    pub key: ShadingKey,
    /// Bands per pixel (else per vertex).
    pub per_pixel: bool,
    /// Some draw is flat-shaded (per vertex only): t travels in the secondary colour.
    pub flat: bool,
    /// The material may change between glBegin and glEnd: its emission, ambient and diffuse
    /// come from the generic attributes [`MATERIAL_ATTRIBS`] (the driver gives a program
    /// gl_FrontMaterial as it was at glBegin), which the executor keeps equal to the material.
    pub vertex_material: bool,
    /// Specular highlights are drawn (`specular=on`; never on flat variants), so.
    pub specular: Option<SpecularKey>,
    /// The draw's input is plain (`GlState::plain_normals`, and normals the executor could
    /// vouch for): the vertex shader takes the normal and the directional lights' directions
    /// without the robust selects, which then always pick the plain arithmetic (on llvmpipe
    /// they cost about as much as the rest of the vertex shader). Only where
    /// [`Variant::lean_normals_apply`]; false elsewhere, so equal programs share a variant.
    pub plain: bool,
    /// The draw covers many pixels per vertex (auto measures it for short immediate-mode
    /// primitives): the band colours travel as vertex varyings even where the fragment shader
    /// could compute them from the built-in light products, which on llvmpipe costs about 10
    /// instructions a fragment (each uniform float it reads, about 20 a block of 16). Only where
    /// [`Variant::fragment_colours_apply`]; false elsewhere.
    pub fill: bool,
    /// With `vertex_material`: the material changes only between primitives (immediate mode,
    /// no glMaterial seen inside one on this context), so where the other terms are the same
    /// at every vertex ([`Variant::uniform_colour_terms`]) the band colours are the same at
    /// every vertex of a primitive. False elsewhere.
    pub between: bool,
    /// Under colour material, without `vertex_material`: glColor changes the colour only
    /// between primitives (immediate mode, auto's measured run, no colour change after a
    /// primitive's first vertex seen on this context), so where the other terms are the same at
    /// every vertex ([`Variant::uniform_light_terms`]) the band colours are the same at every
    /// vertex of a primitive, and travel flat. False elsewhere.
    pub colours_between: bool,
    /// With `vertex_material`: which of the material's properties come from the attributes,
    /// bit `3 * face + property` (emission, ambient, diffuse; [`MATERIAL_ATTRIBS`]); the rest
    /// from gl_FrontMaterial / gl_BackMaterial, which the driver gives as at the program's
    /// binding (a vertex flush). Every property ([`ALL_MATERIAL_ATTRS`]) unless `between`;
    /// with it, those a glMaterial changed between the program's primitives: fewer attributes
    /// make a smaller vertex, which the driver copies at every glVertex (the benchmark's
    /// material scene: a third of its page faults). 0 elsewhere.
    pub material_attrs: u8,
    /// The directional lights' directions are plain (`GlState::plain_lights`) and stay so for
    /// the draw (immediate mode and arrays: no glLight inside): the vertex shader normalizes
    /// them without the robust selects, whatever the normals (about 5 instructions a vertex on
    /// llvmpipe). Implied by `plain`; only where [`Variant::lean_normals_apply`].
    pub plain_lights: bool,
    /// The modelview is plain (`celgl::toon::plain_modelview`) and stays so for the draw
    /// (immediate mode and arrays), the normals not known to be: the vertex shader's normal
    /// robustness is the cheap bounded form ([`NormalInput::Bounded`]; on llvmpipe the full
    /// selects cost about 4% of the immediate-mode scene). False where [`Variant::plain`].
    pub plain_modelview: bool,
    /// The lights are fixed for the draw (immediate mode, arrays) and all directional, without
    /// spot cones: the light directions and the light sums or band colours come from uniforms
    /// celgl sets from its model (`celgl::toon::ModelUniforms`, the model uniforms ([`ModelSlots`])) when it
    /// binds the program or finds them changed, not from GL's built-ins at every vertex or
    /// fragment. Only where [`Variant::lean_normals_apply`]; `plain_lights` is then false.
    pub model_uniforms: bool,
    /// With `model_uniforms`: the enabled lights with no direction (bit i for light i,
    /// `celgl::toon::ModelUniforms::no_direction`), left out of the terms. 0 elsewhere.
    pub model_dark: u8,
}

/// What of the ramp the generated sources depend on beyond its texture and coordinate map
/// (one ramp per process, so the same for every variant of a context).
#[derive(Clone, Debug, PartialEq)]
pub struct RampGlsl {
    /// The weight texture holds weight / this ([`celgl::ramp::Ramp::weight_scale`]): 1, or
    /// 2 or 4 for a highlight band above the lit colour. At 1 the sources are as without it.
    pub weight_scale: f32,
    /// The specular ramp's threshold in (N.H)^shininess (`specular=on`).
    pub specular: Option<f32>,
    /// `border=W` in pixels for per-pixel variants, with the band steps (boundary, weight
    /// step) it smooths: the weight is then computed, not sampled.
    pub border: Option<(f32, Vec<(f32, f32)>)>,
    /// The weight of the first band.
    pub first: f32,
    /// The tone map of the band colours (`celgl::tone`): the identity adds nothing.
    pub tone: celgl::tone::ToneMap,
    /// `rim=W`: the rim band where N.V < W, and its colour (None: the lit colour brightened).
    pub rim: Option<(f32, Option<[u8; 3]>)>,
    /// `tints=`: the ramp texture holds a weight per channel (rgb), the weight is a vec3.
    pub tinted: bool,
    /// `hatch=on`: Some(strokes in object space).
    pub hatch: Option<bool>,
    /// Where every texel of the (hard, untinted) weight texture is 0 or 255 and the texels
    /// are a power of two: (s at which a run of texels starts, its weight) for each run after
    /// the first, and the first weight. The weight is then a compare on s, not a sample:
    /// NEAREST picks texel floor(s * texels), and floor(s * texels) >= k exactly where
    /// s >= k / texels (a power-of-two scale is exact, and so is any power-of-two fixed point
    /// the sampler may round s to), and 0 and 255 are exactly 0.0 and 1.0.
    pub compare: Option<(f32, Vec<(f32, f32)>)>,
    /// The driver compiles GLSL 1.30 (GL 3.0 or later, a compatibility context): a
    /// [`Variant::fill`] variant's band colours, the same at every vertex of a draw, then
    /// travel as flat varyings, which llvmpipe neither interpolates per fragment nor sets up
    /// per triangle (about an eighth of the per-triangle scene's fragment shader).
    pub flat_varyings: bool,
    /// The ramp coordinate of t, s = t * map.0 + map.1 ([`celgl::ramp::Ramp::coord_map`]),
    /// one per process: constants of the sources (on llvmpipe each uniform float a fragment
    /// shader reads costs about 20 instructions a block of 16 pixels; glxgears 4.50 -> 4.30 M
    /// instructions a frame).
    pub map: (f32, f32),
}

impl Default for RampGlsl {
    fn default() -> Self {
        RampGlsl {
            weight_scale: 1.0,
            specular: None,
            border: None,
            first: 0.0,
            tone: Default::default(),
            rim: None,
            tinted: false,
            hatch: None,
            compare: None,
            flat_varyings: false,
            map: (0.5, 0.25),
        }
    }
}

impl RampGlsl {
    /// For a ramp.
    pub fn of(ramp: &celgl::ramp::Ramp) -> RampGlsl {
        let b = ramp.bands();
        let steps = (1..b.len()).map(|k| (b[k].start, b[k].weight - b[k - 1].weight)).collect();
        RampGlsl {
            weight_scale: ramp.weight_scale(),
            specular: ramp.specular(),
            border: (ramp.border() > 0.0).then(|| (ramp.border(), steps)),
            first: b[0].weight,
            tone: ramp.tone(),
            rim: ramp.rim(),
            tinted: ramp.tinted(),
            hatch: ramp.hatch(),
            compare: RampGlsl::compare_of(ramp),
            flat_varyings: false,
            map: ramp.coord_map(),
        }
    }

    /// [`RampGlsl::compare`] for a ramp, where it applies.
    fn compare_of(ramp: &celgl::ramp::Ramp) -> Option<(f32, Vec<(f32, f32)>)> {
        if ramp.border() > 0.0 || ramp.tinted() || !ramp.texel_count().is_power_of_two() {
            return None;
        }
        let texels = ramp.weight_texels();
        let w = |t: &[u8; 4]| match t[0] {
            0 => Some(0.0f32),
            255 => Some(1.0f32),
            _ => None,
        };
        let first = w(texels.first()?)?;
        let mut runs = Vec::new();
        let mut last = first;
        for (k, t) in texels.iter().enumerate().skip(1) {
            let x = w(t)?;
            if x != last {
                runs.push((k as f32 / texels.len() as f32, x));
                last = x;
            }
        }
        // A handful of boundaries at most; a ramp of many is left to the texture.
        (runs.len() <= 8).then_some((first, runs))
    }

    /// The band weight at `t` per pixel: with a border, each boundary b a linear ramp of
    /// `border` pixels, from the screen-space derivative of t (fwidth), the no-light band
    /// hard; without, [`RampGlsl::weight`].
    fn weight_per_pixel(&self, t: &str) -> String {
        let Some((px, steps)) = &self.border else { return self.weight(t) };
        if self.tinted {
            // Computed borders carry no tint (the texture's rgb does): one weight for every
            // channel.
            return format!("vec3{}", RampGlsl { tinted: false, ..self.clone() }.weight_per_pixel(t));
        }
        let mut e = format!("({:?}", self.first);
        for &(b, step) in steps {
            if b == celgl::ramp::NO_LIGHT_EDGE {
                write!(e, " + {step:?} * step({b:?}, {t})").expect("a String takes every write");
            } else {
                write!(e, " + {step:?} * clamp(({t} - {b:?}) / max({px:?} * fwidth({t}), 1.0e-6) + 0.5, 0.0, 1.0)")
                    .expect("a String takes every write");
            }
        }
        e.push(')');
        e
    }

    /// The band weight at ramp coordinate of `t` (a GLSL float expression).
    fn weight(&self, t: &str) -> String {
        if let Some((first, runs)) = &self.compare {
            let s = self.coord(t);
            let mut e = format!("{first:?}");
            for (b, w) in runs {
                e = format!("({s} >= {b:?} ? {w:?} : {e})");
            }
            return self.scaled(e);
        }
        self.scaled(format!("texture1D(u_ramp, {}).{}", self.coord(t), self.channels()))
    }

    /// The ramp coordinate of `t` (a GLSL float expression), the map's constants exact (the
    /// shortest decimal that reads back as the f32).
    fn coord(&self, t: &str) -> String {
        format!("({t} * {:?} + {:?})", self.map.0, self.map.1)
    }

    /// As `weight`, in a vertex shader (the ramp's base level).
    fn weight_lod(&self, t: &str) -> String {
        self.scaled(format!("texture1DLod(u_ramp, {}, 0.0).{}", self.coord(t), self.channels()))
    }

    /// The ramp texture's channels that hold the weight: one, or one per colour channel
    /// (`tints=`).
    fn channels(&self) -> &'static str {
        if self.tinted {
            "rgb"
        } else {
            "r"
        }
    }

    fn scaled(&self, lookup: String) -> String {
        if self.weight_scale == 1.0 {
            lookup
        } else {
            format!("({lookup} * {:.1})", self.weight_scale)
        }
    }
}

/// The rim light's parts (`rim=W`): (vertex varying declaration, vertex statement, fragment
/// statement) for a variant: N.V with N the unit normal (`dn`, -N on back faces) and V towards
/// the eye, (0, 0, 1) under a parallel projection (the projection's last row (0, 0, 0, 1)) and
/// from the point to the eye otherwise; per vertex N.V is interpolated, per pixel computed from
/// the interpolated normal. Where N.V < W the colour before texturing is the rim colour: the
/// one given, else `lit` brightened halfway to white. None without a rim.
fn rim_parts(r: &RampGlsl, per_pixel: bool, lit: &str) -> Option<(String, String, String)> {
    let (w, colour) = r.rim?;
    let view = |p: &str| format!("(gl_ProjectionMatrix[2][3] == 0.0 ? vec3(0.0, 0.0, 1.0) : direction(-{p}).xyz)");
    let colour = match colour {
        Some(c) => {
            let c = c.map(|x| x as f32 / 255.0);
            format!("vec3({:?}, {:?}, {:?})", c[0], c[1], c[2])
        }
        None => format!("mix({lit}, vec3(1.0), 0.5)"),
    };
    let (decl, vs, nv) = if per_pixel {
        (String::new(), String::new(), format!("(dn.w > 0.0 ? dot(back ? -dn.xyz : dn.xyz, {}) : 1.0)", view("v_eye")))
    } else {
        (
            "varying float v_nv;\n".to_string(),
            format!("    v_nv = dn.w > 0.0 ? dot(dn.xyz, {}) : 1.0;\n", view("eye3")),
            "(back ? -v_nv : v_nv)".to_string(),
        )
    };
    Some((decl, vs, format!("    if ({nv} < {w:?}) c.rgb = {colour};\n")))
}

/// Hatching's stroke spacing in window pixels (`hatch-space=screen`).
pub const HATCH_SPACING_PX: f32 = 6.0;
/// Hatching's stroke spacing in object units (`hatch-space=object`).
pub const HATCH_SPACING_OBJECT: f32 = 0.06;
/// The share of each stroke period that is ink.
pub const HATCH_STROKE: f32 = 0.3;
/// The ink's colour: this times the lit colour.
pub const HATCH_INK: f32 = 0.3;

/// Pencil-sketch hatching (`hatch=on`, after Lake et al. 2000's pencil sketch shading):
/// (vertex varying declaration, vertex statement, fragment statement). The band weight w picks
/// the stroke texture: k = floor(4 (1 - w) + 0.5) of four stroke directions (none in a fully
/// lit band, all four where w = 0), each a set of parallel strokes HATCH_STROKE of a period
/// wide, generated here (no texture files), in window pixels (gl_FragCoord, period
/// HATCH_SPACING_PX) or in object space (planes through the object position, period
/// HATCH_SPACING_OBJECT, so the strokes stay on the surface as it moves). Ink is HATCH_INK
/// times the lit colour, the paper the lit colour. None without hatching.
fn hatch_parts(r: &RampGlsl, w: &str, lit: &str) -> Option<(String, String, String)> {
    let object = r.hatch?;
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let (decl, vs, p, dirs) = if object {
        (
            "varying vec3 v_obj;\n".to_string(),
            "    v_obj = gl_Vertex.w != 0.0 ? gl_Vertex.xyz / gl_Vertex.w : gl_Vertex.xyz;\n".to_string(),
            format!("v_obj / {HATCH_SPACING_OBJECT:?}"),
            [
                format!("vec3({h:?}, {h:?}, 0.0)"),
                format!("vec3({h:?}, -{h:?}, 0.0)"),
                format!("vec3(0.0, {h:?}, {h:?})"),
                format!("vec3({h:?}, 0.0, -{h:?})"),
            ],
        )
    } else {
        (
            String::new(),
            String::new(),
            format!("gl_FragCoord.xy / {HATCH_SPACING_PX:?}"),
            [
                format!("vec2({h:?}, {h:?})"),
                format!("vec2({h:?}, -{h:?})"),
                "vec2(1.0, 0.0)".to_string(),
                "vec2(0.0, 1.0)".to_string(),
            ],
        )
    };
    let mut fs = format!(
        "    {{ float hk = floor((1.0 - clamp({w}, 0.0, 1.0)) * 4.0 + 0.5);\n\
         \x20     float ink = 0.0;\n"
    );
    for (j, d) in dirs.iter().enumerate() {
        writeln!(fs, "      if (hk > {j}.5 && fract(dot({p}, {d})) < {HATCH_STROKE:?}) ink = 1.0;")
            .expect("a String takes every write");
    }
    writeln!(fs, "      c.rgb = ink > 0.5 ? {lit} * {HATCH_INK:?} : {lit}; }}").expect("a String takes every write");
    Some((decl, vs, fs))
}

/// The generic vertex attributes that carry the material to a `vertex_material` variant, per
/// face: emission, ambient, diffuse. High indices, which programs rarely use (GL 2.0 has at
/// least 16).
pub const MATERIAL_ATTRIBS: [[u32; 3]; 2] = [[10, 11, 12], [13, 14, 15]];

/// Every material property of both faces from the attributes ([`Variant::material_attrs`]).
pub const ALL_MATERIAL_ATTRS: u8 = 0x3f;

/// The bits of [`Variant::material_attrs`] a glMaterial(face, pname) sets (0 for a face or
/// property no attribute carries).
pub fn material_attr_bits(face: u32, pname: u32) -> u8 {
    let props: u8 = match pname {
        celgl::gl::EMISSION => 1,
        celgl::gl::AMBIENT => 2,
        celgl::gl::DIFFUSE => 4,
        celgl::gl::AMBIENT_AND_DIFFUSE => 6,
        _ => 0,
    };
    match face {
        celgl::gl::FRONT => props,
        celgl::gl::BACK => props << 3,
        celgl::gl::FRONT_AND_BACK => props | props << 3,
        _ => 0,
    }
}

/// The slots (bit indices, as [`material_attr_bits`]) set in `bits`, lowest first.
#[inline]
pub fn material_slots(mut bits: u8) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (bits != 0).then(|| {
            let slot = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            slot
        })
    })
}

/// The generic attribute of material slot `slot` ([`MATERIAL_ATTRIBS`]).
#[inline]
pub fn material_attrib(slot: usize) -> u32 {
    // The attributes follow the slots in order (checked below): one add, for the hooks'
    // glMaterial between the lane's primitives.
    const {
        let mut i = 0;
        while i < 6 {
            assert!(MATERIAL_ATTRIBS[i / 3][i % 3] == MATERIAL_ATTRIBS[0][0] + i as u32);
            i += 1;
        }
    }
    MATERIAL_ATTRIBS[0][0] + slot as u32
}

/// The model's value of material slot `slot` (its face's emission, ambient or diffuse).
pub fn material_slot_value(st: &celgl::state::GlState, slot: usize) -> glam::Vec4 {
    let m = &st.lighting.materials[slot / 3];
    [m.emission, m.ambient, m.diffuse][slot % 3]
}

/// The face and pname of material slot `slot`, as one glMaterial sets it alone.
pub fn material_slot_call(slot: usize) -> (u32, u32) {
    let face = if slot < 3 { celgl::gl::FRONT } else { celgl::gl::BACK };
    (face, [celgl::gl::EMISSION, celgl::gl::AMBIENT, celgl::gl::DIFFUSE][slot % 3])
}

/// The GLSL names of [`MATERIAL_ATTRIBS`].
const MATERIAL_ATTRIB_NAMES: [[&str; 3]; 2] =
    [["celgl_e0", "celgl_a0", "celgl_d0"], ["celgl_e1", "celgl_a1", "celgl_d1"]];

/// Robust direction of a vector (w: 1 for a usable length, 0.25 for extreme ones, 0 for none).
const DIRECTION: &str = "vec4 direction(vec3 v) {\n\
    \x20   // Selects, no early exit: llvmpipe runs every branch of a shader under a lane\n\
    \x20   // mask, so the fewer operations in all, the cheaper (0 for no usable length).\n\
    \x20   float m = max(abs(v.x), max(abs(v.y), abs(v.z)));\n\
    \x20   vec3 u = v / m;\n\
    \x20   float l = length(u);\n\
    \x20   bool usable = m > 0.0 && m <= 3.0e38 && l > 0.0;\n\
    \x20   return usable ? vec4(u / l, (m > 1.0e-12 && m < 1.0e12) ? 1.0 : 0.25) : vec4(0.0);\n\
    }\n";

impl Variant {
    /// Whether [`Variant::plain`] changes the sources of a variant like this one: the
    /// one-band-per-draw sources (not the per-light or specular ones, which keep their
    /// robustness).
    pub fn lean_normals_apply(&self) -> bool {
        !per_light_bands(self) && self.specular.is_none()
    }

    /// How this variant's vertex shader takes the normal to eye space.
    fn normal_input(&self) -> NormalInput {
        if self.plain && self.lean_normals_apply() {
            NormalInput::Plain
        } else if self.plain_modelview {
            NormalInput::Bounded
        } else {
            NormalInput::Robust
        }
    }

    /// Whether the band colours are the same at every vertex of a draw (no colour material,
    /// no material per vertex, directional lights only, one face, no highlights, not flat), so
    /// the fragment shader may compute them (unless [`Variant::fill`]).
    pub fn fragment_colours_apply(&self) -> bool {
        !self.vertex_material && self.uniform_colour_terms()
    }

    /// Whether the band colours depend on nothing that changes between a draw's (or with
    /// `vertex_material`, a primitive's) vertices but the material: one band a draw, not flat,
    /// no colour material, one face, no highlights, directional lights only.
    pub fn uniform_colour_terms(&self) -> bool {
        self.key.color_material.is_none() && self.uniform_light_terms()
    }

    /// [`Variant::uniform_colour_terms`] but for colour material: the band colours depend on
    /// nothing that changes between vertices but the material and the current colour.
    pub fn uniform_light_terms(&self) -> bool {
        !per_light_bands(self)
            && !self.flat
            && !self.key.two_side
            && self.specular.is_none()
            && self.key.enabled_lights().all(|(_, k)| k == LightKind::Directional)
    }

    /// The GLSL 1.20 sources (vertex, fragment).
    /// Whether this variant's back faces take the back colour varyings, which the driver
    /// picks only with GL_VERTEX_PROGRAM_TWO_SIDE on: the flat two-sided variant of the seed's
    /// two bands (the executor enables it around the draw).
    pub fn back_colours(&self) -> bool {
        self.flat && !self.per_pixel && self.key.two_side
    }

    #[cfg(test)]
    fn sources(&self) -> (String, String) {
        self.sources_for(&RampGlsl::default())
    }

    /// The GLSL 1.20 sources (vertex, fragment) for the ramp `r`.
    fn sources_for(&self, r: &RampGlsl) -> (String, String) {
        let key = &self.key;
        if per_light_bands(self) {
            return self.per_light_sources(r);
        }
        let spec = Specular::of(self, r);
        let plain = self.plain && self.lean_normals_apply();
        let model = self.model_uniforms && self.lean_normals_apply();
        let terms = light_terms(
            key,
            plain || (self.plain_lights && self.lean_normals_apply()),
            model.then_some(self.model_dark),
        );
        let model_decl = if model { model_declarations(key) } else { String::new() };
        let two = key.two_side;
        // Lean: where the band colours are the same at every vertex of a draw (no colour
        // material, no material per vertex, directional lights only, one face), the fragment
        // shader computes them from GL's built-in light and material products, which the
        // driver sets per draw (a glMaterial between a list's draws included), and t is the
        // only thing the vertices hand on: on llvmpipe every vertex output costs per vertex
        // and per fragment, the arithmetic little. Not for flat draws: their colours already
        // travel in flat colour varyings, which cost the fragments nothing to interpolate, and
        // computing them per fragment instead made glxgears (flat, fill-heavy) 1.4x slower.
        // Where the draw covers many pixels a vertex (`fill`), the colours travel as varyings
        // after all: per vertex they cost about 30 instructions, per fragment 10.
        let lean = self.fragment_colours_apply() && spec.is_none() && !self.fill;
        let mut varyings = String::from(if lean { "" } else { "varying vec4 v_cs;\nvarying vec4 v_ci;\n" });
        if two {
            varyings.push_str("varying vec4 v_cs_b;\nvarying vec4 v_ci_b;\n");
        }
        if self.per_pixel {
            varyings.push_str("varying vec3 v_n;\nvarying vec3 v_eye;\n");
        } else if !self.flat {
            varyings.push_str(if !two { "varying float v_t;\n" } else { "varying vec2 v_t;\n" });
            if spec.is_some() {
                varyings.push_str(&Specular::varyings(key));
            }
        }
        // Flat: the highlight is decided per vertex and added to both band colours, which the
        // driver flat-shades (per pixel nothing is flat).
        let flat_spec = spec.as_ref().filter(|_| self.flat && !self.per_pixel);
        let spec = spec.as_ref().filter(|_| !self.flat || self.per_pixel);
        // With flat draws, t travels in the secondary colour instead, a built-in colour
        // varying, so that glShadeModel(GL_FLAT) flat-shades it as GL flat-shades lit colour:
        // one band per face, from the provoking vertex; mapped from [-2, 2] into the colour
        // range. (Only then: on llvmpipe it costs about a tenth on vertex-bound draws.)
        let normal = normal_treatment(key.normal, self.normal_input());
        // One face per vertex: t alone travels (one component, not the back face's too).
        let one_t = !two && !self.per_pixel && !self.flat;
        // The terms at the vertex, `tt`; with the bounded normal, of the unscaled eye normal
        // and then scaled by its inverse length where it is not used as given (the terms are
        // linear in the normal: on llvmpipe a select of the scaled terms costs less than
        // scaling the normal, by about 6 instructions a vertex).
        let bounded = self.normal_input() == NormalInput::Bounded;
        let (tt, t1, t2) = if bounded {
            (
                "    vec2 tt = raw_terms(n_raw, eye3);\n    tt = given ? tt : tt * nk;\n",
                "usable ? clamp(tt.x, -2.0, 2.0) : -2.0",
                "usable ? clamp(tt, -2.0, 2.0) : vec2(-2.0)",
            )
        } else {
            ("    vec2 tt = dn.w > 0.0 ? terms(n, eye3) : vec2(-2.0);\n", "tt.x", "tt")
        };
        let per_vertex_terms = if self.per_pixel {
            "    v_n = n;\n    v_eye = eye3;\n".to_string()
        } else if self.flat {
            format!("{tt}    tt = {t2};\n    gl_FrontSecondaryColor = vec4(tt * 0.25 + 0.5, 0.0, 1.0);\n")
        } else if one_t {
            format!("{tt}    v_t = {t1};\n")
        } else {
            format!("{tt}    v_t = {t2};\n")
        };
        let mut colours = colours(key, self.vertex_material, self.material_attrs, model);
        if let Some(sp) = flat_spec {
            colours.push_str(&sp.flat_vertex(key));
            colours.push_str("    v_cs.rgb += hl0;\n    v_ci.rgb += hl0;\n");
            if two {
                colours.push_str("    v_cs_b.rgb += hl1;\n    v_ci_b.rgb += hl1;\n");
            }
        }
        let fs_colours = if lean {
            format!("    vec4 v_cs;\n    vec4 v_ci;\n{}", std::mem::take(&mut colours))
        } else {
            String::new()
        };
        if self.flat && !self.per_pixel && !lean {
            // Flat: the colours travel flat-shaded too (GL fills a flat face with the
            // provoking vertex's lit colour, colour material included): C_i in the primary
            // colour, C_s beside t in the secondary; two-sided, the back face's in the back
            // colours, which the driver picks for back faces (the executor enables
            // GL_VERTEX_PROGRAM_TWO_SIDE for this variant).
            colours.push_str("    gl_FrontSecondaryColor.gba = v_cs.rgb;\n");
            if two {
                colours.push_str(
                    "    gl_BackSecondaryColor = vec4(tt.y * 0.25 + 0.5, v_cs_b.rgb);\n    gl_BackColor = v_ci_b;\n",
                );
            }
        }
        let attributes = if self.vertex_material {
            let faces = if two { 2 } else { 1 };
            MATERIAL_ATTRIB_NAMES[..faces].iter().flatten().map(|n| format!("attribute vec4 {n};\n")).collect()
        } else {
            String::new()
        };
        let tex = texture_coordinates(key);
        let (fog_vs, fog_fs) = fog(key);
        let (spec_vs_fns, spec_vs, spec_fs_fns) = match (spec, flat_spec) {
            (Some(sp), _) if self.per_pixel => (String::new(), String::new(), sp.functions(key)),
            (Some(sp), _) => (sp.functions(key), Specular::vertex(key), String::new()),
            (None, Some(sp)) => (sp.functions(key), String::new(), String::new()),
            (None, None) => (String::new(), String::new(), String::new()),
        };
        let (rim_decl, rim_vs, rim_fs) = rim_parts(r, self.per_pixel, "ci.rgb").unwrap_or_default();
        varyings.push_str(&rim_decl);
        let hatch_w = if r.tinted { "dot(w, vec3(1.0 / 3.0))" } else { "w" };
        let (hatch_decl, hatch_vs, hatch_fs) = hatch_parts(r, hatch_w, "ci.rgb").unwrap_or_default();
        varyings.push_str(&hatch_decl);
        let rim_vs = format!("{rim_vs}{hatch_vs}");
        let rim_fs = format!("{hatch_fs}{rim_fs}");
        let (samplers, texturing) = texturing(key);
        // A weight above 1 (a highlight) goes past C_i: clamped as GL clamps the lit colour.
        let mixed = match &spec {
            None if r.weight_scale == 1.0 => "mix(cs.rgb, ci.rgb, w)",
            None => "clamp(mix(cs.rgb, ci.rgb, w), 0.0, 1.0)",
            Some(_) => "clamp(mix(cs.rgb, ci.rgb, w) + spec, 0.0, 1.0)",
        };
        let tone = r.tone.glsl("cs.rgb", "ci.rgb");
        // Flat, one face, a hard ramp (a compare, no texture) and nothing per fragment after
        // the band (no tone map, rim, hatching, texture or fog): the face's colour is decided
        // at its provoking vertex, so the vertex shader picks it, from the same t the fragment
        // shader would read back from the secondary colour, and the fragments take it as fixed
        // function's do (glxgears: the fragment shader's two colour varyings cost about 0.1 M
        // instructions a frame).
        let flat_final = self.flat
            && !self.per_pixel
            && !two
            && r.compare.is_some()
            && !r.tinted
            && tone.is_empty()
            && rim_fs.is_empty()
            && texturing.is_empty()
            && fog_fs.is_empty();
        let front = if lean {
            String::new()
        } else if flat_final {
            format!(
                "    float tf = clamp(tt.x * 0.25 + 0.5, 0.0, 1.0) * 4.0 - 2.0;\n    float w = {};\n\
                 \x20   vec4 cs = v_cs;\n    vec4 ci = v_ci;\n    gl_FrontColor = vec4({mixed}, ci.a);\n",
                r.weight("tf")
            )
        } else {
            "    gl_FrontColor = v_ci;\n".to_string()
        };
        let vs = vertex_shader(
            &format!("{attributes}{varyings}{model_decl}{DIRECTION}{terms}{spec_vs_fns}"),
            &format!("{tex}{fog_vs}"),
            &format!("{normal}{per_vertex_terms}{colours}{spec_vs}{rim_vs}{front}"),
            key.clip,
            self.normal_input(),
        );
        if flat_final {
            return (vs, "#version 120\nvoid main() {\n    gl_FragColor = gl_Color;\n}\n".to_string());
        }
        let back = if two { "!gl_FrontFacing" } else { "false" };
        let t = if self.per_pixel {
            "    vec4 dn = direction(v_n);\n    float t = dn.w > 0.0 ? terms(back ? -dn.xyz : dn.xyz, v_eye).x : -2.0;\n"
        } else if self.flat {
            "    float t = gl_SecondaryColor.r * 4.0 - 2.0;\n"
        } else if two {
            "    float t = back ? v_t.y : v_t.x;\n"
        } else {
            "    float t = v_t;\n"
        };
        let pick = if lean {
            "    vec4 cs = v_cs;\n    vec4 ci = v_ci;\n"
        } else if self.flat && !self.per_pixel {
            "    vec4 ci = gl_Color;\n    vec4 cs = vec4(gl_SecondaryColor.gba, gl_Color.a);\n"
        } else if two {
            "    vec4 cs = back ? v_cs_b : v_cs;\n    vec4 ci = back ? v_ci_b : v_ci;\n"
        } else {
            "    vec4 cs = v_cs;\n    vec4 ci = v_ci;\n"
        };
        let fs_terms = if self.per_pixel { format!("{DIRECTION}{terms}{spec_fs_fns}") } else { String::new() };
        let weight = if self.per_pixel { r.weight_per_pixel("t") } else { r.weight("t") };
        // The specular highlight adds to the band's colour before texturing, as GL's
        // single-colour light model adds specular to the lit colour.
        let spec_fs = match &spec {
            // One directional light per pixel: its factor is 1; the unit normal and point.
            Some(sp) if self.per_pixel => {
                format!(
                    "    vec3 n = back ? -dn.xyz : dn.xyz;\n    vec3 p = v_eye;\n{}",
                    sp.fragment(key, true, |_| String::new())
                )
            }
            Some(sp) => sp.fragment(key, false, |_| String::new()),
            None => String::new(),
        };
        let wty = if r.tinted { "vec3" } else { "float" };
        // The colours the same at every vertex of a draw (`fill`) or primitive (`between`,
        // `colours_between`).
        let flat_colours = r.flat_varyings
            && !lean
            && !self.per_pixel
            && (self.colours_between
                || self.uniform_colour_terms() && if self.vertex_material { self.between } else { self.fill });
        let fs = format!(
            "#version 120\nuniform sampler1D u_ramp;\n{samplers}{varyings}{model_decl}{fs_terms}\
             void main() {{\n\
             \x20   bool back = {back};\n\
             {t}\
             \x20   {wty} w = {weight};\n\
             {fs_colours}{pick}{tone}{spec_fs}\
             \x20   vec4 c = vec4({mixed}, ci.a);\n\
             {rim_fs}{texturing}{fog_fs}\
             \x20   gl_FragColor = c;\n\
             }}\n"
        );
        if flat_colours {
            // The colours are the same at every vertex of the draw: flat varyings (GLSL 1.30,
            // whose compatibility profile keeps every built-in used here).
            let flat = |src: String, q: &str| {
                src.replacen("#version 120\n", "#version 130\n", 1).replacen(
                    "varying vec4 v_cs;\nvarying vec4 v_ci;\n",
                    &format!("flat {q} vec4 v_cs;\nflat {q} vec4 v_ci;\n"),
                    1,
                )
            };
            return (flat(vs, "out"), flat(fs, "in"));
        }
        (vs, fs)
    }
}

/// [`NormalInput::Bounded`]'s `dn`, `given` (used as given: never with GL_NORMALIZE), `usable`,
/// `nk` (the inverse length) and `n_raw` (the normal before its treatment): `object_scale` is
/// 1 for an object normal of ordinary length (and for NaN, which stays NaN: no direction); nd
/// is finite and above f32's normal minimum for every other input but zero.
fn bounded_dn(normalize: bool) -> String {
    let (given, w) = if normalize {
        ("false", "1.0")
    } else {
        ("object_scale == 1.0 && nd >= 1.0e-24 && nd <= 1.0e24", "given ? 1.0 : 0.25")
    };
    format!(
        "    float nd = dot(n, n);\n\
         \x20   float nk = inversesqrt(nd);\n\
         \x20   bool given = {given};\n\
         \x20   bool usable = nd > 0.0 && nd <= 3.0e38;\n\
         \x20   vec4 dn = usable ? vec4(n * nk, {w}) : vec4(0.0);\n\
         \x20   vec3 n_raw = n;\n"
    )
}

/// How a vertex shader takes the object normal to eye space, by what is known of the draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum NormalInput {
    /// The normals and the modelview are plain ([`Variant::plain`]): no robustness.
    Plain,
    /// The modelview is plain for the whole draw ([`Variant::plain_modelview`]), the normals
    /// anything: the object normal is scaled into range by its squared length (one of three
    /// factors), after which the plain matrix keeps every eye normal's squared length finite
    /// and of f32's normal range, so one inverse square root gives its direction. About a
    /// fifth of [`NormalInput::Robust`]'s selects on llvmpipe.
    Bounded,
    /// Anything (a singular or extreme modelview): the full robust selects.
    Robust,
}

/// The eye-space normal's treatment (`n` in, `n` and its robust direction `dn` out), as the
/// driver's GL_NORMALIZE, GL_RESCALE_NORMAL or neither. Without GL_NORMALIZE a normal is used
/// as given unless its object-space or eye-space length is outside [1e-12, 1e12] (dn.w 0.25:
/// degenerate input, whose direction is used, as `celgl::toon::NormalTransform::eye_normal`
/// does); dn.w 0 where it has none.
fn normal_treatment(mode: NormalMode, input: NormalInput) -> String {
    let rescale = if mode == NormalMode::Rescale { "    n *= gl_NormalScale;\n" } else { "" };
    let dn = match input {
        // The eye-space normal is finite and of moderate length (`toon::plain_modelview`):
        // `dn` is its direction, always usable (its xyz is only computed where read).
        NormalInput::Plain if mode == NormalMode::Normalize => {
            return "    n = normalize(n);\n    vec4 dn = vec4(n, 1.0);\n".into();
        }
        NormalInput::Plain => return format!("{rescale}    vec4 dn = vec4(normalize(n), 1.0);\n"),
        NormalInput::Bounded => bounded_dn(mode == NormalMode::Normalize),
        NormalInput::Robust => {
            "    vec4 dn = direction(n);\n    dn.w = object_scale == 1.0 ? dn.w : min(dn.w, 0.25);\n".into()
        }
    };
    let use_dn = match mode {
        NormalMode::Normalize => "    n = dn.xyz;\n",
        _ => "    if (dn.w < 0.5) n = dn.xyz; // degenerate length: the direction\n",
    };
    format!("{rescale}{dn}{use_dn}")
}

/// A vertex shader of the toon program: the declarations, then in main the eye-space position,
/// the clip position, `coords` (texture coordinates and fog), the eye-space point `eye3` and
/// normal `n`, then `body`.
/// gl_ClipVertex is written only with `clip` (a user clip plane is on: GLSL 1.20 clips
/// against them through it alone; on llvmpipe the extra vertex output costs every vertex).
fn vertex_shader(decls: &str, coords: &str, body: &str, clip: bool, input: NormalInput) -> String {
    let normal = match input {
        NormalInput::Plain => "    vec3 n = gl_NormalMatrix * gl_Normal;\n",
        // Infinities to the largest float (their direction); lengths beyond 1e12 or below
        // 1e-12 (zero included) scaled by 1e-24 or 1e24 into (1e-12, 5.2e14] or
        // [1.1e-14, 1e12), whose direction is used; NaN (of object_d, taken before the clamp,
        // which may drop it) scales to NaN: no direction. Through a plain normal matrix
        // (singular values in [1e-4, 1e4]) an eye normal of length (1e-16, 5.2e18] or
        // [1.1e-18, 1e16), whose square f32 holds; through another, `direction` copes.
        NormalInput::Bounded | NormalInput::Robust => {
            "    float object_d = dot(gl_Normal, gl_Normal);\n\
             \x20   float object_scale = object_d > 1.0e24 ? 1.0e-24\n\
             \x20       : (object_d < 1.0e-24 ? 1.0e24 : (object_d <= 1.0e24 ? 1.0 : object_d));\n\
             \x20   vec3 n = gl_NormalMatrix * (clamp(gl_Normal, -3.0e38, 3.0e38) * object_scale);\n"
        }
    };
    format!(
        "#version 120\n{decls}void main() {{\n\
         \x20   vec4 eye = gl_ModelViewMatrix * gl_Vertex;\n\
         \x20   gl_Position = ftransform();\n\
         {}\
         {coords}\
         \x20   vec3 eye3 = eye.w != 0.0 ? eye.xyz / eye.w : eye.xyz;\n\
         {normal}\
         {body}\
         }}\n",
        if clip { "    gl_ClipVertex = eye;\n" } else { "" }
    )
}

/// `terms(n, p)`: the signed diffuse terms (front, back) of the enabled lights at eye position
/// p (this form serves at most one light: several take [`Variant::per_light_sources`]); -2
/// where no light reaches. A spot light's cone is in its factor (`factor{i}`), not here: t is
/// L.n, as in `celgl::toon::Lights::per_light`. Also the factor functions of the positional
/// lights.
fn light_terms(key: &ShadingKey, plain: bool, model: Option<u8>) -> String {
    let mut terms = light_factors(key);
    // raw_terms: unclamped, -3e38 where no light reaches (below every threshold once clamped,
    // also after a positive scale of at most 1e19).
    terms.push_str(
        "vec2 raw_terms(vec3 n, vec3 p) {\n\
         \x20   float f = -3.0e38;\n\
         \x20   float b = -3.0e38;\n\
         \x20   vec4 dl;\n",
    );
    // No term written yet: the first unconditional one is assigned, not taken as the max with
    // -3e38, which is the same for every finite t (each caller uses the terms only where the
    // normal is finite, and the model's directions are) and cost llvmpipe about 2.6
    // instructions a vertex (the benchmark's material scene: 0.2 M a frame).
    let mut first = true;
    for (i, kind) in key.enabled_lights() {
        if let Some(dark) = model.filter(|_| kind == LightKind::Directional) {
            // From the model, a unit direction; a light without one is left out (no test of
            // it, which costs llvmpipe a lane mask at every vertex).
            if dark & 1 << i == 0 {
                let (f, b) = if first { ("t", "-t") } else { ("max(f, t)", "max(b, -t)") };
                writeln!(terms, "    {{ float t = dot(celgl_light{i}.xyz, n); f = {f}; b = {b}; }}")
                    .expect("a String takes every write");
                first = false;
            }
            continue;
        }
        first = false;
        terms.push_str(&light_vector(i, kind, plain));
        terms.push_str("    if (dl.w > 0.0) { float t = dot(dl.xyz, n); f = max(f, t); b = max(b, -t); }\n");
    }
    terms.push_str(
        "    return vec2(f, b);\n\
         }\n\
         vec2 terms(vec3 n, vec3 p) {\n\
         \x20   return clamp(raw_terms(n, p), -2.0, 2.0);\n\
         }\n",
    );
    terms
}

/// The band colours C_s and C_i of each face, into v_cs/v_ci (and v_cs_b/v_ci_b). With
/// `vertex_material`, the material's untracked properties in `attrs`
/// ([`Variant::material_attrs`]) come from the attributes.
fn colours(key: &ShadingKey, vertex_material: bool, attrs: u8, model: bool) -> String {
    let mut out = String::new();
    let w = "a String takes every write";
    // Positional lights are attenuated (and coned) at the vertex, ambient included, as GL
    // does; a directional light's factor is 1 and costs nothing.
    for (i, kind) in key.enabled_lights() {
        if kind != LightKind::Directional {
            writeln!(out, "    float f{i} = factor{i}(eye3);").expect(w);
        }
    }
    for (face, name) in [(0, "Front"), (1, "Back")] {
        if face == 1 && !key.two_side {
            break;
        }
        let cm = key.color_material.filter(|c| if face == 0 { c.front } else { c.back });
        let mat = if face == 0 { "gl_FrontMaterial" } else { "gl_BackMaterial" };
        let vary = if face == 0 { ("v_cs", "v_ci") } else { ("v_cs_b", "v_ci_b") };
        match cm {
            // From the model, clamped there ([`Variant::model_uniforms`]: no positional light).
            None if !vertex_material && model => {
                writeln!(out, "    {} = celgl_cs{face};\n    {} = celgl_ci{face};", vary.0, vary.1).expect(w);
                continue;
            }
            None if !vertex_material => {
                // The driver's own products of light and material, as the list or draw sets them.
                let base = sum_over_lights(key, &format!("gl_{name}LightModelProduct.sceneColor.rgb"), |i| {
                    format!("{}gl_{name}LightProduct[{i}].ambient.rgb", factor(key, i))
                });
                let lit = sum_over_lights(key, &format!("base{face}"), |i| {
                    format!("{}gl_{name}LightProduct[{i}].diffuse.rgb", factor(key, i))
                });
                writeln!(out, "    vec3 base{face} = {base};\n    vec3 lit{face} = {lit};").expect(w);
                writeln!(out, "    float a{face} = {mat}.diffuse.a;").expect(w);
            }
            _ => {
                let names = &MATERIAL_ATTRIB_NAMES[face];
                let from_attr = |prop: usize| vertex_material && attrs & (1 << (3 * face + prop)) != 0;
                let source = |tracked: bool, prop: usize, field: &str| match (tracked, from_attr(prop)) {
                    (true, _) => "gl_Color".to_string(),
                    (false, true) => names[prop].to_string(),
                    (false, false) => format!("{mat}.{field}"),
                };
                let p = cm.map(|c| c.property);
                let am = source(p.is_some_and(|p| p.ambient()), 1, "ambient");
                let dm = source(p.is_some_and(|p| p.diffuse()), 2, "diffuse");
                let em = source(p == Some(ColorProperty::Emission), 0, "emission");
                let (amb, dif) = if model {
                    ("celgl_amb".to_string(), "celgl_dif".to_string())
                } else {
                    (
                        sum_over_lights(key, "gl_LightModel.ambient.rgb", |i| {
                            format!("{}gl_LightSource[{i}].ambient.rgb", factor(key, i))
                        }),
                        sum_over_lights(key, "vec3(0.0)", |i| {
                            format!("{}gl_LightSource[{i}].diffuse.rgb", factor(key, i))
                        }),
                    )
                };
                writeln!(out, "    vec3 amb{face} = {amb};\n    vec3 dif{face} = {dif};").expect(w);
                // Emission and ambient both the model's (neither tracked nor from attributes):
                // their part of the colours is the model's too.
                let fixed = |c: &str| c.starts_with("gl_") && c != "gl_Color";
                if model && fixed(&em) && fixed(&am) {
                    writeln!(out, "    vec3 base{face} = celgl_base{face};").expect(w);
                } else {
                    writeln!(out, "    vec3 base{face} = {em}.rgb + amb{face} * {am}.rgb;").expect(w);
                }
                writeln!(out, "    vec3 lit{face} = base{face} + dif{face} * {dm}.rgb;").expect(w);
                writeln!(out, "    float a{face} = {dm}.a;").expect(w);
            }
        }
        writeln!(out, "    {} = vec4(clamp(base{face}, 0.0, 1.0), clamp(a{face}, 0.0, 1.0));", vary.0).expect(w);
        writeln!(out, "    {} = vec4(clamp(lit{face}, 0.0, 1.0), {}.a);", vary.1, vary.0).expect(w);
    }
    out
}

/// The declarations of the model uniforms ([`ModelSlots`]) a variant of `key` may read (both stages declare
/// them: per pixel the terms and the colours are the fragment shader's).
fn model_declarations(key: &ShadingKey) -> String {
    let mut out = String::new();
    for (i, _) in key.enabled_lights() {
        out.push_str(&format!("uniform vec4 celgl_light{i};\n"));
    }
    for face in 0..(1 + usize::from(key.two_side)) {
        out.push_str(&format!("uniform vec4 celgl_cs{face};\nuniform vec4 celgl_ci{face};\n"));
        out.push_str(&format!("uniform vec3 celgl_base{face};\n"));
    }
    out.push_str("uniform vec3 celgl_amb;\nuniform vec3 celgl_dif;\n");
    out
}

/// `"f{i} * "` for a positional light i (its factor, a local of `main`), "" for a directional one.
fn factor(key: &ShadingKey, i: usize) -> String {
    if key.lights[i] == LightKind::Directional {
        String::new()
    } else {
        format!("f{i} * ")
    }
}

/// `dl = ...;`: the robust direction from eye position p to light i (w 0: none).
fn light_vector(i: usize, kind: LightKind, plain: bool) -> String {
    let src = format!("gl_LightSource[{i}]");
    match kind {
        // A plain direction (`GlState::plain_normals`): no zero, huge or NaN one to catch.
        LightKind::Directional | LightKind::DirectionalSpot if plain => {
            format!("    dl = vec4(normalize({src}.position.xyz), 1.0);\n")
        }
        LightKind::Directional | LightKind::DirectionalSpot => format!("    dl = direction({src}.position.xyz);\n"),
        _ => format!("    dl = direction({src}.position.xyz / {src}.position.w - p);\n"),
    }
}

/// `float factor{i}(vec3 p)` for each positional light i: GL's attenuation
/// 1 / (k0 + k1 d + k2 d^2) times the spot factor (0 outside the cone, max(-L.axis, 0)^exponent
/// inside), read from gl_LightSource as the draw executes (`celgl::toon::Lights::per_light`).
fn light_factors(key: &ShadingKey) -> String {
    let mut out = String::new();
    for (i, kind) in key.enabled_lights() {
        if kind == LightKind::Directional {
            continue;
        }
        let src = format!("gl_LightSource[{i}]");
        let spot = format!("{src}.spotExponent > 0.0 ? pow(max(c, 1.0e-30), {src}.spotExponent) : 1.0) : 0.0;\n");
        if kind == LightKind::DirectionalSpot {
            // Never attenuated; coned by its direction (one factor for the draw).
            write!(
                out,
                "float factor{i}(vec3 p) {{\n\
                 \x20   float c = dot(-direction({src}.position.xyz).xyz, direction({src}.spotDirection).xyz);\n\
                 \x20   return c >= {src}.spotCosCutoff ? ({spot}}}\n"
            )
            .expect("a String takes every write");
            continue;
        }
        write!(
            out,
            "float factor{i}(vec3 p) {{\n\
             \x20   vec3 v = {src}.position.xyz / {src}.position.w - p;\n\
             \x20   float d = length(v);\n\
             \x20   float den = {src}.constantAttenuation + d * ({src}.linearAttenuation + d * {src}.quadraticAttenuation);\n\
             \x20   float f = 1.0 / max(den, 1.0e-6);\n"
        )
        .expect("a String takes every write");
        if kind == LightKind::Spot {
            write!(
                out,
                "    float c = dot(-direction(v).xyz, direction({src}.spotDirection).xyz);\n\
                 \x20   f *= c >= {src}.spotCosCutoff ? ({spot}"
            )
            .expect("a String takes every write");
        }
        out.push_str("    return f;\n}\n");
    }
    out
}

/// Whether a variant gives each light its own band ([`Variant::per_light_sources`]): several
/// lights, or per pixel a positional light (whose factor then varies per pixel). One
/// directional light keeps the seed's two-colour form, unchanged.
fn per_light_bands(v: &Variant) -> bool {
    let mut lights = v.key.enabled_lights();
    let first = lights.next();
    lights.next().is_some() || (v.per_pixel && first.is_some_and(|(_, k)| k != LightKind::Directional))
}

impl Variant {
    /// The material of a face as GLSL: (emission, ambient, diffuse) vec4 expressions.
    fn material_exprs(&self, face: usize) -> (String, String, String) {
        let cm = self.key.color_material.filter(|c| if face == 0 { c.front } else { c.back });
        let mat = if face == 0 { "gl_FrontMaterial" } else { "gl_BackMaterial" };
        let names = &MATERIAL_ATTRIB_NAMES[face];
        // Tracked by glColorMaterial: the colour; else the material, from the attributes
        // where it may change inside a primitive.
        let attr = |k: usize| self.vertex_material && self.material_attrs & (1 << (3 * face + k)) != 0;
        let pick = |yes: bool, k: usize, prop: &str| match (yes, attr(k)) {
            (true, _) => "gl_Color".to_string(),
            (false, true) => names[k].to_string(),
            (false, false) => format!("{mat}.{prop}"),
        };
        let p = cm.map(|c| c.property);
        (
            pick(p == Some(ColorProperty::Emission), 0, "emission"),
            pick(p.is_some_and(|p| p.ambient()), 1, "ambient"),
            pick(p.is_some_and(|p| p.diffuse()), 2, "diffuse"),
        )
    }

    /// The flat per-light variant: the vertex shader computes each face's whole toon colour
    /// (every light's t_i, f_i and ramp weight, looked up in the vertex shader) into the
    /// built-in colours, which the driver flat-shades from the provoking vertex as it does lit
    /// colour; two-sided, the back face's into the back colours (with -t_i and the back
    /// material; the executor enables GL_VERTEX_PROGRAM_TWO_SIDE). The fragment shader only
    /// textures and fogs that colour. Any number of lights, colour material included.
    fn per_light_flat_sources(&self, r: &RampGlsl) -> (String, String) {
        let key = &self.key;
        let w = "a String takes every write";
        let lights: Vec<(usize, LightKind)> = key.enabled_lights().collect();
        let positional = |k: LightKind| k != LightKind::Directional;
        let faces: &[usize] = if key.two_side { &[0, 1] } else { &[0] };
        let mut body = String::from("    vec4 dl;\n");
        for &(i, kind) in &lights {
            body.push_str(&light_vector(i, kind, false).replace("- p)", "- eye3)"));
            writeln!(body, "    float t{i} = (dl.w > 0.0 && dn.w > 0.0) ? clamp(dot(dl.xyz, n), -2.0, 2.0) : -2.0;")
                .expect(w);
            if positional(kind) {
                writeln!(body, "    float f{i} = factor{i}(eye3);").expect(w);
            }
        }
        // The highlights, decided at the vertex as GL lights a flat face at its provoking
        // vertex: one decision per face, inside the clamp as GL adds specular.
        let spec = Specular::of(self, r);
        if let Some(sp) = &spec {
            body.push_str(&sp.flat_vertex(key));
        }
        for &face in faces {
            let (em, am, dm) = self.material_exprs(face);
            let mut amb = String::from("gl_LightModel.ambient.rgb");
            let mut dif = String::from("vec3(0.0)");
            for &(i, kind) in &lights {
                let f = if positional(kind) { format!("f{i} * ") } else { String::new() };
                write!(amb, " + {f}gl_LightSource[{i}].ambient.rgb").expect(w);
                // No light at the vertex (-2) stays no light on the back face.
                let t = if face == 0 { format!("t{i}") } else { format!("(t{i} > -2.0 ? -t{i} : t{i})") };
                write!(dif, " + {f}{} * gl_LightSource[{i}].diffuse.rgb", r.weight_lod(&t)).expect(w);
            }
            let out = if face == 0 { "gl_FrontColor" } else { "gl_BackColor" };
            let sp = if spec.is_some() { format!(" + hl{face}") } else { String::new() };
            writeln!(
                body,
                "    {out} = vec4(clamp({em}.rgb + ({amb}) * {am}.rgb + ({dif}) * {dm}.rgb{sp}, 0.0, 1.0), \
                 clamp({dm}.a, 0.0, 1.0));"
            )
            .expect(w);
        }
        let attributes: String = if self.vertex_material {
            MATERIAL_ATTRIB_NAMES[..faces.len()].iter().flatten().map(|n| format!("attribute vec4 {n};\n")).collect()
        } else {
            String::new()
        };
        let tex = texture_coordinates(key);
        let (fog_vs, fog_fs) = fog(key);
        let factors = light_factors(key);
        let normal = normal_treatment(key.normal, self.normal_input());
        let spec_fns = spec.as_ref().map(|sp| sp.functions(key)).unwrap_or_default();
        let vs = vertex_shader(
            &format!("uniform sampler1D u_ramp;\n{attributes}{DIRECTION}{factors}{spec_fns}"),
            &format!("{tex}{fog_vs}"),
            &format!("{normal}{body}"),
            key.clip,
            self.normal_input(),
        );
        let (samplers, texturing) = texturing(key);
        let fs = format!(
            "#version 120\nuniform sampler1D u_ramp;\n{samplers}\
             void main() {{\n\
             \x20   vec4 c = gl_Color;\n\
             {texturing}{fog_fs}\
             \x20   gl_FragColor = c;\n\
             }}\n"
        );
        (vs, fs)
    }

    /// The sources of a variant where each light gets its own band:
    /// C = e_m + a_m (a_scene + sum_i f_i a_i) + d_m sum_i w(t_i) f_i d_i, clamped
    /// (`celgl::toon::LightColors`). Per vertex the vertex shader computes t_i, f_i and the
    /// band-independent part; per pixel the fragment shader computes t_i and f_i from the
    /// interpolated normal and position. The fragment shader looks up each light's weight in the
    /// ramp. The back face takes -t_i and its own material.
    fn per_light_sources(&self, r: &RampGlsl) -> (String, String) {
        if self.flat && !self.per_pixel {
            return self.per_light_flat_sources(r);
        }
        let key = &self.key;
        let w = "a String takes every write";
        let two = key.two_side;
        let spec = Specular::of(self, r);
        let lights: Vec<(usize, LightKind)> = key.enabled_lights().collect();
        let positional = |k: LightKind| k != LightKind::Directional;
        let faces: &[usize] = if two { &[0, 1] } else { &[0] };
        // Varyings: per face the band-independent colour (rgb, alpha), the ambient material (per
        // pixel) and the diffuse material; per light t (per vertex) and f (positional, per vertex).
        let mut varyings = String::new();
        for &face in faces {
            writeln!(varyings, "varying vec4 v_base{face};\nvarying vec3 v_dm{face};").expect(w);
            if self.per_pixel {
                writeln!(varyings, "varying vec3 v_am{face};").expect(w);
            }
        }
        if self.per_pixel {
            varyings.push_str("varying vec3 v_n;\nvarying vec3 v_eye;\n");
        } else {
            for &(i, kind) in &lights {
                writeln!(varyings, "varying float v_t{i};").expect(w);
                if positional(kind) {
                    writeln!(varyings, "varying float v_f{i};").expect(w);
                }
            }
            if spec.is_some() {
                varyings.push_str(&Specular::varyings(key));
            }
        }
        let normal = normal_treatment(key.normal, self.normal_input());
        // Per light: t_i and f_i at a point (vertex or pixel) into locals t{i}, f{i}.
        let eval = |pos: &str, nrm: &str, has_n: &str| {
            let mut e = String::from("    vec4 dl;\n");
            for &(i, kind) in &lights {
                e.push_str(&light_vector(i, kind, false).replace("- p)", &format!("- {pos})")));
                writeln!(e, "    float t{i} = (dl.w > 0.0 && {has_n}) ? clamp(dot(dl.xyz, {nrm}), -2.0, 2.0) : -2.0;")
                    .expect(w);
                if positional(kind) {
                    writeln!(e, "    float f{i} = factor{i}({pos});").expect(w);
                }
            }
            e
        };
        let material = |face: usize| self.material_exprs(face);
        let mut vs_body = String::new();
        if self.per_pixel {
            vs_body.push_str("    v_n = n;\n    v_eye = eye3;\n");
        } else {
            vs_body.push_str(&eval("eye3", "n", "dn.w > 0.0"));
            for &(i, kind) in &lights {
                writeln!(vs_body, "    v_t{i} = t{i};").expect(w);
                if positional(kind) {
                    writeln!(vs_body, "    v_f{i} = f{i};").expect(w);
                }
            }
        }
        for &face in faces {
            let (em, am, dm) = material(face);
            let mut amb = String::from("gl_LightModel.ambient.rgb");
            if !self.per_pixel {
                for &(i, kind) in &lights {
                    let f = if positional(kind) { format!("f{i} * ") } else { String::new() };
                    write!(amb, " + {f}gl_LightSource[{i}].ambient.rgb").expect(w);
                }
            }
            writeln!(vs_body, "    v_base{face} = vec4({em}.rgb + ({amb}) * {am}.rgb, {dm}.a);").expect(w);
            writeln!(vs_body, "    v_dm{face} = {dm}.rgb;").expect(w);
            if self.per_pixel {
                writeln!(vs_body, "    v_am{face} = {am}.rgb;").expect(w);
            }
        }
        let tex = texture_coordinates(key);
        let (fog_vs, fog_fs) = fog(key);
        let factors = light_factors(key);
        let vs_factors = match &spec {
            Some(sp) if !self.per_pixel => format!("{factors}{}", sp.functions(key)),
            _ if self.per_pixel => String::new(),
            _ => factors.clone(),
        };
        if spec.is_some() && !self.per_pixel {
            vs_body.push_str(&Specular::vertex(key));
        }
        let attributes: String = if self.vertex_material {
            MATERIAL_ATTRIB_NAMES[..faces.len()].iter().flatten().map(|n| format!("attribute vec4 {n};\n")).collect()
        } else {
            String::new()
        };
        let rim = rim_parts(r, self.per_pixel, "rl");
        if let Some((decl, vs, _)) = &rim {
            varyings.push_str(decl);
            vs_body.push_str(vs);
        }
        // Hatching: the strokes of the best-lit light's weight, over the all-lit colour.
        let hatch = hatch_parts(r, "hw", "rl");
        if let Some((decl, vs, _)) = &hatch {
            varyings.push_str(decl);
            vs_body.push_str(vs);
        }
        let vs = vertex_shader(
            &format!("{attributes}{varyings}{DIRECTION}{vs_factors}"),
            &format!("{tex}{fog_vs}"),
            &format!("{normal}{vs_body}    gl_FrontColor = vec4(clamp(v_base0.rgb, 0.0, 1.0), v_base0.a);\n"),
            key.clip,
            self.normal_input(),
        );
        // Fragment: t_i, f_i (per pixel: evaluated here), then the sum over the lights.
        let back = if two { "!gl_FrontFacing" } else { "false" };
        let mut fs_body = String::new();
        if self.per_pixel {
            fs_body.push_str(
                "    vec4 dn = direction(v_n);\n    vec3 p = v_eye;\n    vec3 n = back ? -dn.xyz : dn.xyz;\n",
            );
            fs_body.push_str(&eval("p", "n", "dn.w > 0.0"));
        } else {
            for &(i, kind) in &lights {
                writeln!(fs_body, "    float t{i} = v_t{i};").expect(w);
                if !self.per_pixel && two {
                    // No light at the vertex (-2) stays no light on the back face.
                    writeln!(fs_body, "    if (back && t{i} > -2.0) t{i} = -t{i};").expect(w);
                }
                if positional(kind) {
                    writeln!(fs_body, "    float f{i} = v_f{i};").expect(w);
                }
            }
        }
        fs_body.push_str("    vec3 amb = vec3(0.0);\n    vec3 dif = vec3(0.0);\n");
        let toned = !r.tone.is_identity();
        let lit_all = rim.is_some() || hatch.is_some();
        let dall = toned || lit_all;
        if dall {
            fs_body.push_str("    vec3 dall = vec3(0.0);\n");
        }
        if hatch.is_some() {
            fs_body.push_str("    float hw = 0.0;\n");
        }
        for &(i, kind) in &lights {
            let f = if positional(kind) { format!("f{i} * ") } else { String::new() };
            if dall {
                writeln!(fs_body, "    dall += {f}gl_LightSource[{i}].diffuse.rgb;").expect(w);
            }
            if self.per_pixel {
                writeln!(fs_body, "    amb += {f}gl_LightSource[{i}].ambient.rgb;").expect(w);
            }
            let wt = if self.per_pixel { r.weight_per_pixel(&format!("t{i}")) } else { r.weight(&format!("t{i}")) };
            writeln!(fs_body, "    dif += {f}{wt} * gl_LightSource[{i}].diffuse.rgb;").expect(w);
            if hatch.is_some() {
                let scalar = if r.tinted { format!("dot({wt}, vec3(1.0 / 3.0))") } else { wt.clone() };
                writeln!(fs_body, "    hw = max(hw, {scalar});").expect(w);
            }
        }
        let pick = |v: &str| if two { format!("(back ? {v}1 : {v}0)") } else { format!("{v}0") };
        let mut am_part = if self.per_pixel { format!(" + amb * {}", pick("v_am")) } else { String::new() };
        if lit_all {
            // The colour with every light's weight 1 (the rim's default, brightened; the
            // hatching's paper).
            writeln!(
                fs_body,
                "    vec3 rl = clamp({}.rgb{am_part} + dall * {}, 0.0, 1.0);",
                pick("v_base"),
                pick("v_dm")
            )
            .expect(w);
        }
        if toned {
            // The tone map between the colour with every weight 0 and with every weight 1;
            // the specular highlight adds after it.
            let (base, dm) = (pick("v_base"), pick("v_dm"));
            writeln!(
                fs_body,
                "    vec3 tb = {base}.rgb{am_part};\n    vec3 tc = clamp(tb + dif * {dm}, 0.0, 1.0);\n    vec3 tcs = clamp(tb, 0.0, 1.0);\n    vec3 tci = clamp(tb + dall * {dm}, 0.0, 1.0);\n{}",
                r.tone.glsl_between("tc", "tcs", "tci")
            )
            .expect(w);
            if lit_all {
                fs_body.push_str("    rl = tci;\n");
            }
            // The colour is then tc (plus specular): written as a base of tc and no diffuse.
            am_part = String::new();
        }
        if let Some(sp) = &spec {
            fs_body.push_str(&sp.fragment(key, self.per_pixel, |i| factor(key, i)));
            am_part.push_str(" + spec");
        }
        if toned {
            writeln!(
                fs_body,
                "    vec4 base = {};\n    vec4 c = vec4(clamp(tc{am_part}, 0.0, 1.0), clamp(base.a, 0.0, 1.0));",
                pick("v_base")
            )
            .expect(w);
        } else {
            writeln!(
            fs_body,
            "    vec4 base = {};\n    vec4 c = vec4(clamp(base.rgb{am_part} + dif * {}, 0.0, 1.0), clamp(base.a, 0.0, 1.0));",
            pick("v_base"),
            pick("v_dm")
        )
        .expect(w);
        }
        for (_, _, fs) in [&hatch, &rim].into_iter().flatten() {
            fs_body.push_str(fs);
        }
        let (samplers, texturing) = texturing(key);
        let spec_fns = match &spec {
            Some(sp) if self.per_pixel => sp.functions(key),
            _ => String::new(),
        };
        let fs_fns = if self.per_pixel { format!("{DIRECTION}{factors}{spec_fns}") } else { String::new() };
        let fs = format!(
            "#version 120\nuniform sampler1D u_ramp;\n{samplers}{varyings}{fs_fns}\
             void main() {{\n\
             \x20   bool back = {back};\n\
             {fs_body}{texturing}{fog_fs}\
             \x20   gl_FragColor = c;\n\
             }}\n"
        );
        (vs, fs)
    }
}

/// The specular part of a variant that draws highlights (`Variant::specular` and the ramp's
/// threshold): the second ramp of the seed, over GL's specular term.
struct Specular {
    key: SpecularKey,
    threshold: f32,
}

impl Specular {
    fn of(v: &Variant, r: &RampGlsl) -> Option<Specular> {
        match (v.specular, r.specular) {
            (Some(key), Some(threshold)) => Some(Specular { key, threshold }),
            _ => None,
        }
    }

    /// `float spec{i}(vec3 n, vec3 p, float shin)` for every enabled light: GL's specular term
    /// (max(n.h, 0))^shin with h the unit bisector of the unit light and eye directions (eye
    /// (0, 0, 1), or from p towards the eye under GL_LIGHT_MODEL_LOCAL_VIEWER), where
    /// n.L > 0 (GL's rule); -1, below every threshold, elsewhere.
    fn functions(&self, key: &ShadingKey) -> String {
        let eye = if self.key.local_viewer { "direction(-p).xyz" } else { "vec3(0.0, 0.0, 1.0)" };
        let mut out = String::new();
        for (i, kind) in key.enabled_lights() {
            write!(
                out,
                "float spec{i}(vec3 n, vec3 p, float shin) {{\n\
                 \x20   vec4 dl;\n{}\
                 \x20   if (!(dl.w > 0.0) || !(dot(dl.xyz, n) > 0.0)) return -1.0;\n\
                 \x20   vec4 h = direction(dl.xyz + {eye});\n\
                 \x20   if (!(h.w > 0.0)) return -1.0;\n\
                 \x20   float nh = max(dot(n, h.xyz), 0.0);\n\
                 \x20   return shin > 0.0 ? pow(nh, shin) : 1.0;\n\
                 }}\n",
                light_vector(i, kind, false)
            )
            .expect("a String takes every write");
        }
        out
    }

    /// Whether light i's specular product (light times material) is non-zero for either face:
    /// a uniform condition, so a material without specular skips the term.
    fn any(key: &ShadingKey, i: usize) -> String {
        let front = format!("gl_FrontLightProduct[{i}].specular.rgb != vec3(0.0)");
        if key.two_side {
            format!("({front} || gl_BackLightProduct[{i}].specular.rgb != vec3(0.0))")
        } else {
            front
        }
    }

    /// Per vertex: the varyings `v_s{i}` (front term, back term, light factor).
    fn varyings(key: &ShadingKey) -> String {
        key.enabled_lights().map(|(i, _)| format!("varying vec3 v_s{i};\n")).collect()
    }

    /// Per vertex: sets `v_s{i}` at the vertex (n, eye3; the factor f{i} of a positional light
    /// already computed).
    fn vertex(key: &ShadingKey) -> String {
        let mut out = String::new();
        for (i, kind) in key.enabled_lights() {
            let back =
                if key.two_side { format!("spec{i}(-n, eye3, gl_BackMaterial.shininess)") } else { "-1.0".into() };
            let f = if kind == LightKind::Directional { "1.0".to_string() } else { format!("f{i}") };
            writeln!(
                out,
                "    v_s{i} = {} ? vec3(spec{i}(n, eye3, gl_FrontMaterial.shininess), {back}, {f}) : vec3(-1.0, -1.0, 0.0);",
                Specular::any(key, i)
            )
            .expect("a String takes every write");
        }
        out
    }

    /// Flat variants, in the vertex shader: `vec3 hl{face}` for each face, the sum over the
    /// lights of the specular product (times the light's factor) where the term at this vertex
    /// reaches the threshold. The driver flat-shades the colours it is added to from the
    /// provoking vertex, as it flat-shades GL's lit colour: one highlight decision per face.
    fn flat_vertex(&self, key: &ShadingKey) -> String {
        let th = self.threshold;
        let faces: &[usize] = if key.two_side { &[0, 1] } else { &[0] };
        let mut out = String::new();
        for &face in faces {
            let (side, n) = if face == 0 { ("Front", "n") } else { ("Back", "-n") };
            writeln!(out, "    vec3 hl{face} = vec3(0.0);").expect("a String takes every write");
            for (i, kind) in key.enabled_lights() {
                let f = if kind == LightKind::Directional { String::new() } else { format!("f{i} * ") };
                writeln!(
                    out,
                    "    if (gl_{side}LightProduct[{i}].specular.rgb != vec3(0.0))                      hl{face} += step({th:?}, spec{i}({n}, eye3, gl_{side}Material.shininess)) * {f}gl_{side}LightProduct[{i}].specular.rgb;"
                )
                .expect("a String takes every write");
            }
        }
        out
    }

    /// The fragment part: `vec3 spec`, the sum over the lights of the specular product (times
    /// the light's factor) where its term reaches the threshold. Per pixel the terms are
    /// evaluated here at unit normal `n` and point `p` (`factor(i)`: the light's factor
    /// expression with its `*`, or "").
    fn fragment(&self, key: &ShadingKey, per_pixel: bool, factor: impl Fn(usize) -> String) -> String {
        let mut out = String::from("    vec3 spec = vec3(0.0);\n");
        let th = self.threshold;
        for (i, _) in key.enabled_lights() {
            let product = if key.two_side {
                format!("(back ? gl_BackLightProduct[{i}].specular.rgb : gl_FrontLightProduct[{i}].specular.rgb)")
            } else {
                format!("gl_FrontLightProduct[{i}].specular.rgb")
            };
            let (s, f) = if per_pixel {
                let shin = if key.two_side {
                    "back ? gl_BackMaterial.shininess : gl_FrontMaterial.shininess"
                } else {
                    "gl_FrontMaterial.shininess"
                };
                (format!("{} ? spec{i}(n, p, {shin}) : -1.0", Specular::any(key, i)), factor(i))
            } else {
                (format!("back ? v_s{i}.y : v_s{i}.x"), format!("v_s{i}.z * "))
            };
            writeln!(out, "    float s{i} = {s};\n    spec += step({th:?}, s{i}) * {f}{product};")
                .expect("a String takes every write");
        }
        out
    }
}

/// `first` plus `term(i)` for every enabled light i, as a GLSL expression.
fn sum_over_lights(key: &ShadingKey, first: &str, term: impl Fn(usize) -> String) -> String {
    let mut e = first.to_string();
    for (i, _) in key.enabled_lights() {
        e.push_str(" + ");
        e.push_str(&term(i));
    }
    e
}

/// The program's texture coordinates on every textured unit, generated and transformed as
/// fixed function would (spec 2.11.4): object and eye linear planes, the sphere map, the
/// normal and reflection maps, then the unit's texture matrix.
fn texture_coordinates(key: &ShadingKey) -> String {
    let mut t = String::new();
    let w = "a String takes every write";
    let uses = |g: TexGen| key.textured_units().any(|(_, u)| u.texgen.contains(&g));
    if uses(TexGen::SphereMap) || uses(TexGen::NormalMap) || uses(TexGen::ReflectionMap) {
        // The eye-space unit normal and the reflection of the eye direction about it.
        t.push_str(
            "    vec3 gn = normalize(gl_NormalMatrix * gl_Normal);\n\
             \x20   vec3 gr = reflect(normalize(eye.xyz), gn);\n",
        );
    }
    if uses(TexGen::SphereMap) {
        // Sphere map: m = 2 |r + (0,0,1)|, (s, t) = r.xy / m + 1/2.
        t.push_str("    vec2 sm = gr.xy / (2.0 * length(gr + vec3(0.0, 0.0, 1.0))) + 0.5;\n");
    }
    for (i, u) in key.textured_units() {
        writeln!(t, "    vec4 tc{i} = gl_MultiTexCoord{i};").expect(w);
        for (c, (name, plane)) in [("s", "S"), ("t", "T"), ("p", "R"), ("q", "Q")].into_iter().enumerate() {
            let xyz = ["x", "y", "z", "w"][c];
            match u.texgen[c] {
                TexGen::ObjectLinear => writeln!(t, "    tc{i}.{name} = dot(gl_ObjectPlane{plane}[{i}], gl_Vertex);"),
                TexGen::EyeLinear => writeln!(t, "    tc{i}.{name} = dot(gl_EyePlane{plane}[{i}], eye);"),
                TexGen::SphereMap => writeln!(t, "    tc{i}.{name} = sm.{xyz};"),
                TexGen::NormalMap => writeln!(t, "    tc{i}.{name} = gn.{xyz};"),
                TexGen::ReflectionMap => writeln!(t, "    tc{i}.{name} = gr.{xyz};"),
                TexGen::Off => Ok(()),
            }
            .expect(w);
        }
        writeln!(t, "    gl_TexCoord[{i}] = gl_TextureMatrix[{i}] * tc{i};").expect(w);
    }
    t
}

/// The samplers of the textured units (`uniform samplerXD u_texI;`), and the fragment part
/// that applies each unit in turn to the colour `c`, as fixed-function texture
/// environments do (spec table 3.22; for RGBA textures). Every texel is sampled first: a
/// combine environment may read another unit's (ARB_texture_env_crossbar).
fn texturing(key: &ShadingKey) -> (String, String) {
    let (mut decl, mut apply) = (String::new(), String::new());
    let w = "a String takes every write";
    for (i, u) in key.textured_units() {
        let (ty, sample) = sampler(&u, i);
        writeln!(decl, "uniform {ty} u_tex{i};").expect(w);
        writeln!(apply, "    vec4 tx{i} = {sample};").expect(w);
    }
    let primary = |c: &CombineKey| c.args.iter().flatten().any(|a| a.source() == CombineSource::Primary);
    if key.textured_units().any(|(_, u)| matches!(u.env, TexEnv::Combine(c) if primary(&c))) {
        apply.push_str(
            "    vec4 c0 = c;
",
        );
    }
    for (i, u) in key.textured_units() {
        match u.env {
            TexEnv::Combine(c) => apply.push_str(&combine(&c, key, i)),
            env => apply.push_str(&tex_env(env, u.format, &format!("tx{i}"), i)),
        }
    }
    (decl, apply)
}

/// Unit `i`'s GL_COMBINE (or GL_COMBINE4_NV) environment on the colour `c` (GL 2.1 section
/// 3.8.13, tables 3.24-3.25; NV_texture_env_combine4): each argument its source (a unit's texel `txN`, the environment colour, the
/// primary colour `c0`, the previous unit's `c`) through its operand; the RGB and alpha
/// functions; the scales, then the clamp to [0, 1]. A source naming a unit that samples no
/// texture disables the unit's environment (ARB_texture_env_crossbar): `c` passes through.
fn combine(c: &CombineKey, key: &ShadingKey, i: usize) -> String {
    if c.textures().any(|u| key.units[u].target == TexTarget::None) {
        return String::new();
    }
    let source = |s: CombineSource| match s {
        CombineSource::Texture(u) => format!("tx{u}"),
        CombineSource::Constant => format!("gl_TextureEnvColor[{i}]"),
        CombineSource::Primary => "c0".to_string(),
        CombineSource::Previous => "c".to_string(),
        CombineSource::Zero => "vec4(0.0)".to_string(),
        CombineSource::One => "vec4(1.0)".to_string(),
    };
    let arg = |g: usize, a: usize| {
        let s = source(c.args[g][a].source());
        match (g, c.args[g][a].operand()) {
            (0, CombineOperand::Colour) => format!("{s}.rgb"),
            (0, CombineOperand::OneMinusColour) => format!("(1.0 - {s}.rgb)"),
            (0, CombineOperand::Alpha) => format!("vec3({s}.a)"),
            (0, CombineOperand::OneMinusAlpha) => format!("vec3(1.0 - {s}.a)"),
            (_, CombineOperand::OneMinusAlpha) => format!("(1.0 - {s}.a)"),
            _ => format!("{s}.a"),
        }
    };
    let function = |g: usize| {
        let (a0, a1, a2, a3) = (arg(g, 0), arg(g, 1), arg(g, 2), arg(g, 3));
        match c.function[g] {
            CombineFn::Replace => a0,
            CombineFn::Modulate => format!("{a0} * {a1}"),
            CombineFn::Add => format!("{a0} + {a1}"),
            CombineFn::AddSigned => format!("{a0} + {a1} - 0.5"),
            CombineFn::Interpolate => format!("mix({a1}, {a0}, {a2})"),
            CombineFn::Subtract => format!("{a0} - {a1}"),
            CombineFn::ModulateAdd => format!("{a0} * {a2} + {a1}"),
            CombineFn::ModulateSignedAdd => format!("{a0} * {a2} + {a1} - 0.5"),
            CombineFn::ModulateSubtract => format!("{a0} * {a2} - {a1}"),
            CombineFn::AddProducts => format!("{a0} * {a1} + {a2} * {a3}"),
            CombineFn::AddProductsSigned => format!("{a0} * {a1} + {a2} * {a3} - 0.5"),
            CombineFn::Dot3Rgb | CombineFn::Dot3Rgba => {
                // The dot product of the RGB arguments, in every component it writes.
                let d = format!("4.0 * dot({} - 0.5, {} - 0.5)", arg(0, 0), arg(0, 1));
                if g == 0 {
                    format!("vec3({d})")
                } else {
                    d
                }
            }
        }
    };
    let [rs, als] = c.scale.map(|x| x as f32);
    format!(
        "    c = clamp(vec4(({}) * {rs:?}, ({}) * {als:?}), 0.0, 1.0);
",
        function(0),
        function(1)
    )
}

/// One unit's texture environment on the colour `c`, by the texture's base format (GL 2.1
/// tables 3.22-3.23), with `x` the sampled texel as GLSL gives it: (0, 0, 0, A) for ALPHA,
/// (L, L, L, 1) for LUMINANCE, (L, L, L, A), (I, I, I, I), (R, G, B, 1), (R, G, B, A). A
/// format without colour leaves the colour, one without alpha the alpha (except INTENSITY,
/// whose alpha is I), and DECAL (defined for RGB and RGBA only) mixes by the texel's alpha.
fn tex_env(env: TexEnv, format: TexFormat, x: &str, i: usize) -> String {
    match (env, format) {
        (TexEnv::Modulate, TexFormat::Rgba) => return format!("    c *= {x};\n"),
        (TexEnv::Replace, TexFormat::Rgba) => return format!("    c = {x};\n"),
        _ => {}
    }
    let no_colour = format == TexFormat::Alpha;
    let no_alpha = matches!(format, TexFormat::Luminance | TexFormat::Rgb);
    let intensity = format == TexFormat::Intensity;
    let cc = format!("gl_TextureEnvColor[{i}]");
    let (rgb, a) = match env {
        TexEnv::Modulate => (format!("c.rgb * {x}.rgb"), format!("c.a * {x}.a")),
        TexEnv::Replace => (format!("{x}.rgb"), format!("{x}.a")),
        TexEnv::Decal => (format!("mix(c.rgb, {x}.rgb, {x}.a)"), "c.a".to_string()),
        TexEnv::Add => (
            format!("min(c.rgb + {x}.rgb, 1.0)"),
            if intensity { format!("min(c.a + {x}.a, 1.0)") } else { format!("c.a * {x}.a") },
        ),
        TexEnv::Blend => (
            format!("mix(c.rgb, {cc}.rgb, {x}.rgb)"),
            if intensity { format!("mix(c.a, {cc}.a, {x}.a)") } else { format!("c.a * {x}.a") },
        ),
        TexEnv::Combine(_) => ("c.rgb".to_string(), "c.a".to_string()), // `combine` writes it
    };
    let rgb = if no_colour && env != TexEnv::Decal { "c.rgb".to_string() } else { rgb };
    let a = if no_alpha && env != TexEnv::Decal { "c.a".to_string() } else { a };
    match (rgb.as_str(), a.as_str()) {
        ("c.rgb", "c.a") => String::new(),
        ("c.rgb", a) => format!("    c.a = {a};\n"),
        (rgb, "c.a") => format!("    c.rgb = {rgb};\n"),
        (rgb, a) => format!("    c = vec4({rgb}, {a});\n"),
    }
}

/// The sampler type and the sampling expression of unit `i` (projective where GL divides by
/// q: every target but the cube map, whose coordinate is a direction).
fn sampler(u: &UnitKey, i: usize) -> (&'static str, String) {
    match u.target {
        TexTarget::D1 => ("sampler1D", format!("texture1DProj(u_tex{i}, gl_TexCoord[{i}])")),
        TexTarget::D3 => ("sampler3D", format!("texture3DProj(u_tex{i}, gl_TexCoord[{i}])")),
        TexTarget::Cube => ("samplerCube", format!("textureCube(u_tex{i}, gl_TexCoord[{i}].stp)")),
        TexTarget::D2 | TexTarget::None => ("sampler2D", format!("texture2DProj(u_tex{i}, gl_TexCoord[{i}])")),
    }
}

/// Fog as the fixed-function pipeline fogs: (vertex part, fragment part).
fn fog(key: &ShadingKey) -> (&'static str, String) {
    let Some(f) = key.fog else { return ("", String::new()) };
    let vs = if f.coord { "    gl_FogFragCoord = gl_FogCoord;\n" } else { "    gl_FogFragCoord = abs(eye.z);\n" };
    let factor = match f.mode {
        FogMode::Linear => "    float fog = (gl_Fog.end - gl_FogFragCoord) * gl_Fog.scale;\n",
        FogMode::Exp => "    float fog = exp(-gl_Fog.density * gl_FogFragCoord);\n",
        FogMode::Exp2 => "    float fog = exp(-pow(gl_Fog.density * gl_FogFragCoord, 2.0));\n",
    };
    (vs, format!("{factor}    c.rgb = mix(gl_Fog.color.rgb, c.rgb, clamp(fog, 0.0, 1.0));\n"))
}

/// A built toon program, with where its the model uniforms ([`ModelSlots`]) are.
struct Built {
    program: glow::NativeProgram,
    /// Some for a [`Variant::model_uniforms`] program.
    model: Option<ModelSlots>,
}

/// A program's model uniforms ([`Variant::model_uniforms`], as `celgl::toon::ModelUniforms`
/// holds them: `celgl_light{i}` (vec4) for each light, `celgl_cs{face}` and `celgl_ci{face}`
/// (vec4), `celgl_base{face}`, `celgl_amb` and `celgl_dif` (vec3)): their locations (None: the program does not read it) and
/// the values last set (None: none yet).
struct ModelSlots {
    lights: [Option<glow::NativeUniformLocation>; celgl::gl::MAX_LIGHTS],
    shadow: [Option<glow::NativeUniformLocation>; 2],
    lit: [Option<glow::NativeUniformLocation>; 2],
    base: [Option<glow::NativeUniformLocation>; 2],
    ambient: Option<glow::NativeUniformLocation>,
    diffuse: Option<glow::NativeUniformLocation>,
    last: Option<celgl::toon::ModelUniforms>,
}

impl ModelSlots {
    /// The locations in the linked program `p`.
    fn of(g: &glow::Context, p: glow::NativeProgram) -> ModelSlots {
        // SAFETY: queries of a linked program of this context.
        let at = |name: &str| unsafe { g.get_uniform_location(p, name) };
        ModelSlots {
            lights: std::array::from_fn(|i| at(&format!("celgl_light{i}"))),
            shadow: std::array::from_fn(|f| at(&format!("celgl_cs{f}"))),
            lit: std::array::from_fn(|f| at(&format!("celgl_ci{f}"))),
            base: std::array::from_fn(|f| at(&format!("celgl_base{f}"))),
            ambient: at("celgl_amb"),
            diffuse: at("celgl_dif"),
            last: None,
        }
    }

    /// Sets the bound program's uniforms that differ from `u` (all, the first time).
    fn set(&mut self, g: &glow::Context, u: &celgl::toon::ModelUniforms) {
        let last = self.last.as_ref();
        // One uniform (a vec4 or vec3 by `new`'s length) where the program reads it and its
        // value changed.
        let put = |at: &Option<glow::NativeUniformLocation>, old: Option<&[f32]>, new: &[f32]| {
            if at.is_none() || old == Some(new) {
                return;
            }
            // SAFETY: a uniform update of the program bound on this context (the caller bound
            // it), at a location queried from it, with as many floats as the uniform's type.
            unsafe {
                match new.len() {
                    4 => g.uniform_4_f32_slice(at.as_ref(), new),
                    _ => g.uniform_3_f32_slice(at.as_ref(), new),
                }
            }
        };
        for (i, at) in self.lights.iter().enumerate() {
            put(at, last.map(|l| &l.lights[i][..]), &u.lights[i]);
        }
        for f in 0..2 {
            put(&self.shadow[f], last.map(|l| &l.shadow[f][..]), &u.shadow[f]);
            put(&self.lit[f], last.map(|l| &l.lit[f][..]), &u.lit[f]);
            put(&self.base[f], last.map(|l| &l.base[f][..]), &u.base[f]);
        }
        put(&self.ambient, last.map(|l| &l.ambient[..]), &u.ambient);
        put(&self.diffuse, last.map(|l| &l.diffuse[..]), &u.diffuse);
        self.last = Some(*u);
    }
}

/// The toon programs of one context, by variant.
pub struct ToonPrograms {
    ramp_unit: u32,
    ramp: RampGlsl,
    cache: crate::lists::FxHashMap<Variant, Option<Built>>,
    /// How many times the cache started over (a program name taken before may be gone).
    drains: u32,
}

/// At most this many variants per context; past it the cache starts over.
const MAX_VARIANTS: usize = 64;

impl ToonPrograms {
    /// For the ramp on `ramp_unit` (sampled at `ramp.map`).
    pub fn new(ramp_unit: u32, ramp: RampGlsl) -> ToonPrograms {
        ToonPrograms { ramp_unit, ramp, cache: Default::default(), drains: 0 }
    }

    /// Deletes every program (none may be bound: called between draws).
    pub fn delete(self, g: &glow::Context) {
        for b in self.cache.into_values().flatten() {
            // SAFETY: a program this context created; celgl binds programs only around its
            // draws, so none of these is bound now.
            unsafe { g.delete_program(b.program) };
        }
    }

    /// Binds the program for this variant, building it on first use, with its
    /// the model uniforms ([`ModelSlots`]) set to `model` (a [`Variant::model_uniforms`] variant's). False when
    /// it cannot be built (logged once per variant).
    pub fn bind(&mut self, g: &glow::Context, v: &Variant, model: Option<&celgl::toon::ModelUniforms>) -> bool {
        let Some(b) = self.built(g, v) else { return false };
        // SAFETY: a linked program of this context; the program had none of its own bound
        // (the plan passes such draws through).
        unsafe { g.use_program(Some(b.program)) };
        if let (Some(slots), Some(u)) = (b.model.as_mut(), model) {
            slots.set(g, u);
        }
        true
    }

    /// Sets the the model uniforms ([`ModelSlots`]) of this variant's program, which is bound, to `u` where
    /// they differ (a kept binding's next draw).
    pub fn set_model(&mut self, g: &glow::Context, v: &Variant, u: &celgl::toon::ModelUniforms) {
        if let Some(Some(Built { model: Some(slots), .. })) = self.cache.get_mut(v) {
            slots.set(g, u);
        }
    }

    /// The program of this variant, built on first use (building binds it to set its
    /// constant uniforms and unbinds it: nothing of celgl's may be bound meanwhile).
    pub fn program(&mut self, g: &glow::Context, v: &Variant) -> Option<glow::NativeProgram> {
        self.built(g, v).map(|b| b.program)
    }

    fn built(&mut self, g: &glow::Context, v: &Variant) -> Option<&mut Built> {
        if !self.cache.contains_key(v) {
            if self.cache.len() >= MAX_VARIANTS {
                self.drains += 1;
                for (_, b) in self.cache.drain() {
                    if let Some(b) = b {
                        // SAFETY: a program this context created and no longer binds.
                        unsafe { g.delete_program(b.program) };
                    }
                }
            }
            let b = build(g, v, self.ramp_unit, &self.ramp)
                .map_err(|log| crate::config::log(&format!("cannot build the toon program: {}", log.trim())))
                .ok()
                .map(|p| Built { program: p, model: v.model_uniforms.then(|| ModelSlots::of(g, p)) });
            self.cache.insert(*v, b);
        }
        self.cache.get_mut(v).and_then(|b| b.as_mut())
    }

    /// How many times the cache started over so far.
    pub fn drains(&self) -> u32 {
        self.drains
    }
}

fn build(g: &glow::Context, v: &Variant, ramp_unit: u32, ramp: &RampGlsl) -> Result<glow::NativeProgram, String> {
    let (vs, fs) = v.sources_for(ramp);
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
        for (face, names) in MATERIAL_ATTRIB_NAMES.iter().enumerate() {
            for (i, name) in names.iter().enumerate() {
                g.bind_attrib_location(p, MATERIAL_ATTRIBS[face][i], name);
            }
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
        for (i, _) in v.key.textured_units() {
            g.uniform_1_i32(g.get_uniform_location(p, &format!("u_tex{i}")).as_ref(), i as i32);
        }
        g.use_program(None);
        Ok(p)
    }
}

/// The ink program's sources (`celgl::ink`): the position as fixed function computes it
/// (ftransform, so the lines lie exactly where the bands' pass put the surface), the clip
/// vertex for the program's clip planes, and one constant colour, so nothing a display list
/// sets (glColor, glMaterial, textures, fog) changes it. Fragments of front-facing primitives
/// are discarded: GL counts points and lines as front-facing, so a lit line or point inside a
/// list or an array draw gets no ink, while the back faces drawn as lines (the outline) keep
/// theirs.
///
/// The lines variant also discards the fragments of back faces whose normal turns toward the
/// viewer (the cosine between the eye-space normal and the direction to the eye above
/// `u_facing`): a triangle of no area counts as back-facing in GL, and so does one wound
/// against its normal; either lies in a surface the viewer sees, and its edges are not the
/// outline (glxgears' faces hold such triangles). The shim sets `u_facing` for each draw: 0.5
/// for lists and arrays (a back face at the silhouette has a normal within 60 degrees of the
/// view plane on any mesh whose steps are under 30 degrees), above 1 (nothing discarded) for
/// immediate mode, which is drawn again from positions only (its triangles of no area are
/// left out on the CPU: `celgl::ink::faced_triangles`).
///
/// The hull variant moves each vertex out along its normal's direction on the screen by
/// `u_offset` (the width in clip units per pixel, x and y, scaled by w so it is in pixels at
/// any distance): back faces then show as a band of that width beyond the silhouette.
pub fn ink_sources(rgb: [u8; 3], hull: bool) -> (String, String) {
    let c = rgb.map(|x| x as f32 / 255.0);
    let vs = if hull {
        "#version 120\nuniform vec2 u_offset;\nvoid main() {\n    vec4 p = ftransform();\n    \
         vec2 d = (gl_ProjectionMatrix * vec4(gl_NormalMatrix * gl_Normal, 0.0)).xy;\n    \
         float l = length(d);\n    if (l > 0.0) p.xy += d / l * u_offset * p.w;\n    gl_Position = p;\n    \
         gl_ClipVertex = gl_ModelViewMatrix * gl_Vertex;\n}\n"
            .to_string()
    } else {
        "#version 120\nvarying float v_facing;\nvoid main() {\n    gl_Position = ftransform();\n    \
         vec4 e = gl_ModelViewMatrix * gl_Vertex;\n    gl_ClipVertex = e;\n    \
         vec3 n = gl_NormalMatrix * gl_Normal;\n    \
         vec3 v = gl_ProjectionMatrix[2][3] == 0.0 ? vec3(0.0, 0.0, 1.0) : -e.xyz * sign(e.w);\n    \
         float l = length(n) * length(v);\n    v_facing = l > 0.0 ? dot(n, v) / l : 0.0;\n}\n"
            .to_string()
    };
    let fs = if hull {
        format!(
            "#version 120\nvoid main() {{\n    if (gl_FrontFacing) discard;\n    gl_FragColor = vec4({:?}, {:?}, {:?}, 1.0);\n}}\n",
            c[0], c[1], c[2]
        )
    } else {
        format!(
            "#version 120\nuniform float u_facing;\nvarying float v_facing;\nvoid main() {{\n    \
             if (gl_FrontFacing || v_facing > u_facing) discard;\n    gl_FragColor = vec4({:?}, {:?}, {:?}, 1.0);\n}}\n",
            c[0], c[1], c[2]
        )
    };
    (vs, fs)
}

/// Builds the ink program of colour `rgb` (see [`ink_sources`]).
pub fn build_ink(g: &glow::Context, rgb: [u8; 3], hull: bool) -> Result<glow::NativeProgram, String> {
    let (vs, fs) = ink_sources(rgb, hull);
    build_from(g, &vs, &fs)
}

/// Builds a program of celgl's own from its vertex and fragment shader sources.
pub fn build_from(g: &glow::Context, vs: &str, fs: &str) -> Result<glow::NativeProgram, String> {
    // SAFETY: plain GL object creation on the current context; every object is checked and
    // deleted on failure.
    unsafe {
        let p = g.create_program()?;
        let mut shaders = Vec::new();
        for (ty, src) in [(glow::VERTEX_SHADER, vs), (glow::FRAGMENT_SHADER, fs)] {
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
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The per-vertex variant of `st`'s key, nothing else set.
    fn variant_of(st: &celgl::state::GlState) -> Variant {
        Variant {
            key: ShadingKey::of(st),
            per_pixel: false,
            flat: false,
            vertex_material: false,
            specular: None,
            plain: false,
            fill: false,
            between: false,
            colours_between: false,
            material_attrs: 0,
            plain_lights: false,
            plain_modelview: false,
            model_uniforms: false,
            model_dark: 0,
        }
    }

    #[test]
    fn the_ink_colour_is_a_constant_of_the_program() {
        let (vs, fs) = ink_sources([255, 0, 51], false);
        assert!(vs.contains("ftransform()") && vs.contains("gl_ClipVertex"), "{vs}");
        assert!(fs.contains("vec4(1.0, 0.0, 0.2, 1.0)") && fs.contains("gl_FrontFacing"), "{fs}");
    }

    #[test]
    fn combine_environments_are_generated_from_the_key() {
        use celgl::gl as e;
        use celgl::state::GlState;
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        for u in [0, 5] {
            st.active_texture(e::TEXTURE0 + u);
            st.set_enabled(e::TEXTURE_2D, true);
        }
        st.tex_env_mode(e::COMBINE); // unit 5
        st.tex_combine(e::COMBINE_RGB, e::INTERPOLATE as f32);
        st.tex_combine(e::SRC1_RGB, e::TEXTURE0 as f32);
        st.tex_combine(e::OPERAND1_RGB, e::ONE_MINUS_SRC_COLOR as f32);
        st.tex_combine(e::SRC2_RGB, e::PRIMARY_COLOR as f32);
        st.tex_combine(e::ALPHA_SCALE, 2.0);
        let v = variant_of(&st);
        let fs = v.sources().1;
        // Every texel first, then each unit in order; the primary colour kept for the source.
        let (t0, t5, c0) =
            (fs.find("vec4 tx0 =").unwrap(), fs.find("vec4 tx5 =").unwrap(), fs.find("vec4 c0 = c;").unwrap());
        assert!(t0 < t5 && t5 < c0, "{fs}");
        assert!(fs.contains("c *= tx0;"), "unit 0 keeps GL_MODULATE");
        assert!(
            fs.contains(
                "c = clamp(vec4((mix((1.0 - tx0.rgb), tx5.rgb, vec3(c0.a))) * 1.0, (tx5.a * c.a) * 2.0), 0.0, 1.0);"
            ),
            "{fs}"
        );
        // No PRIMARY_COLOR source: no copy of it.
        st.tex_combine(e::SRC2_RGB, e::CONSTANT as f32);
        let fs = Variant { key: ShadingKey::of(&st), ..v }.sources().1;
        assert!(!fs.contains("c0") && fs.contains("vec3(gl_TextureEnvColor[5].a)"), "{fs}");
        // A source on a unit that samples nothing turns the unit's environment off.
        st.tex_combine(e::SRC1_RGB, (e::TEXTURE0 + 3) as f32);
        let fs = Variant { key: ShadingKey::of(&st), ..v }.sources().1;
        assert!(fs.contains("vec4 tx5 =") && !fs.contains("clamp(vec4("), "{fs}");
        // GL_COMBINE4_NV's ADD: the sum of two products, the fourth argument included.
        st.tex_env_mode(e::COMBINE4_NV);
        st.tex_combine(e::COMBINE_RGB, e::ADD as f32);
        st.tex_combine(e::SRC1_RGB, e::TEXTURE0 as f32);
        st.tex_combine(e::SOURCE3_RGB_NV, e::ZERO as f32);
        st.tex_combine(e::OPERAND3_RGB_NV, e::ONE_MINUS_SRC_COLOR as f32);
        let fs = Variant { key: ShadingKey::of(&st), ..v }.sources().1;
        let want = "((tx5.rgb * (1.0 - tx0.rgb) + vec3(gl_TextureEnvColor[5].a) * (1.0 - vec4(0.0).rgb)) * 1.0";
        assert!(fs.contains(want), "{fs}");
    }

    /// The lean variant for plain input: the normal and the light's direction without the
    /// robust selects (GL_NORMALIZE and as given); everything else as the robust one. The
    /// per-light sources keep their robustness and share the variant.
    #[test]
    fn plain_variants_drop_the_robust_selects_only() {
        use celgl::gl as e;
        use celgl::state::GlState;
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        for normalize in [false, true] {
            st.set_enabled(e::NORMALIZE, normalize);
            let robust = variant_of(&st);
            let lean = Variant { plain: true, ..robust };
            assert!(lean.lean_normals_apply());
            let (rv, rf) = robust.sources();
            let (lv, lf) = lean.sources();
            let main = |vs: &str| vs[vs.find("void main()").expect("a main")..].to_string();
            assert!(
                main(&rv).contains("object_scale")
                    && main(&rv).contains("direction(n)")
                    && rv.contains("direction(gl_LightSource[0].position.xyz)")
            );
            assert!(!main(&lv).contains("object_scale") && !main(&lv).contains("direction(n)"), "{lv}");
            assert!(lv.contains("normalize(gl_LightSource[0].position.xyz)"), "{lv}");
            assert_eq!(rf, lf, "the fragment shader is the same");
            // Plain lights alone: the light's direction normalized, the normal robust.
            let (pv, _) = Variant { plain_lights: true, ..robust }.sources();
            assert!(main(&pv).contains("object_scale") && main(&pv).contains("direction(n)"), "{pv}");
            assert!(pv.contains("normalize(gl_LightSource[0].position.xyz)") && !pv.contains("direction(gl_Light"));
        }
        st.set_enabled(e::LIGHT0 + 1, true);
        let two = Variant { plain: true, ..variant_of(&st) };
        assert!(!two.lean_normals_apply(), "per-light bands keep their robustness");
    }

    /// A plain modelview with normals of unknown kind (immediate mode, arrays): the bounded
    /// normal (the object normal scaled into range, one inverse square root), in the one-band
    /// sources and the per-light ones alike; the terms of the unscaled normal then scaled
    /// where it is not used as given; never the robust direction of the normal.
    #[test]
    fn model_uniform_variants_read_the_lights_and_colours_from_uniforms() {
        use celgl::gl as e;
        use celgl::state::GlState;
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0 + 2, true);
        let main = |src: &str| src[src.find("void main()").expect("a main")..].to_string();
        let model = Variant { model_uniforms: true, plain_modelview: true, ..variant_of(&st) };
        let (vs, fs) = model.sources();
        // The lean variant: t from the uniforms' directions, the colours the model's.
        assert!(vs.contains("{ float t = dot(celgl_light2.xyz, n); f = t; b = -t; }"), "{vs}");
        assert!(!vs.contains("gl_LightSource") && !vs.contains("direction(gl_"), "{vs}");
        let fmain = main(&fs);
        assert!(fmain.contains("v_cs = celgl_cs0;") && fmain.contains("v_ci = celgl_ci0;"), "{fs}");
        assert!(!fs.contains("gl_FrontLightProduct") && !fs.contains("gl_FrontLightModelProduct"), "{fs}");
        // A light without a direction is left out: no light reaches.
        let dark = Variant { model_dark: 0b100, ..model };
        let vs = dark.sources().0;
        assert!(!vs.contains("celgl_light2.xyz") && vs.contains("return vec2(f, b);"), "{vs}");
        // Per pixel: the terms in the fragment shader, which declares the uniforms too.
        let fs = Variant { per_pixel: true, ..model }.sources().1;
        assert!(fs.contains("uniform vec4 celgl_light2;") && fs.contains("dot(celgl_light2.xyz, n)"), "{fs}");
        // The material from attributes (diffuse only): the light sums and the model's part of
        // the colours that does not change, C_s before its clamp.
        let between = Variant { vertex_material: true, between: true, material_attrs: 4, ..model };
        let vs = main(&between.sources().0);
        assert!(vs.contains("vec3 base0 = celgl_base0;") && vs.contains("vec3 dif0 = celgl_dif;"), "{vs}");
        assert!(vs.contains("dif0 * celgl_d0.rgb") && !vs.contains("gl_LightSource"), "{vs}");
        // The ambient from attributes too: the sum, not the model's product.
        let vs = main(&Variant { material_attrs: 6, ..between }.sources().0);
        assert!(vs.contains("amb0 * celgl_a0.rgb") && vs.contains("vec3 amb0 = celgl_amb;"), "{vs}");
        // Colour material: the sums, times the colour.
        st.set_enabled(e::COLOR_MATERIAL, true);
        let cm = Variant { model_uniforms: true, plain_modelview: true, ..variant_of(&st) };
        let vs = main(&cm.sources().0);
        assert!(vs.contains("vec3 amb0 = celgl_amb;") && vs.contains("amb0 * gl_Color.rgb"), "{vs}");
        // Without: the built-ins, as before.
        let (vs, _) = Variant { model_uniforms: false, ..cm }.sources();
        assert!(!vs.contains("celgl_") && vs.contains("gl_LightSource[2]"), "{vs}");
    }

    #[test]
    fn a_plain_modelview_takes_the_bounded_normal() {
        use celgl::gl as e;
        use celgl::state::GlState;
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        let main = |vs: &str| vs[vs.find("void main()").expect("a main")..].to_string();
        for normalize in [false, true] {
            st.set_enabled(e::NORMALIZE, normalize);
            let bounded = Variant { plain_modelview: true, ..variant_of(&st) };
            assert_eq!(bounded.normal_input(), NormalInput::Bounded);
            let vs = main(&bounded.sources().0);
            assert!(
                vs.contains("object_scale") && vs.contains("inversesqrt(nd)") && !vs.contains("direction(n)"),
                "{vs}"
            );
            assert!(vs.contains("raw_terms(n_raw, eye3)") && vs.contains("given ? tt : tt * nk"), "{vs}");
            assert_eq!(vs.contains("bool given = false;"), normalize, "{vs}");
            // Plain normals too: no robustness at all.
            let plain = Variant { plain: true, ..bounded };
            assert_eq!(plain.normal_input(), NormalInput::Plain);
            // Per pixel: the bounded normal handed on.
            let pp = Variant { per_pixel: true, ..bounded };
            assert!(main(&pp.sources().0).contains("inversesqrt(nd)"));
        }
        st.set_enabled(e::LIGHT0 + 1, true);
        let two = Variant { plain_modelview: true, ..variant_of(&st) };
        let vs = main(&two.sources().0);
        assert!(vs.contains("inversesqrt(nd)") && !vs.contains("direction(n)"), "per-light: {vs}");
    }

    #[test]
    fn variants_follow_the_state() {
        use celgl::gl as e;
        use celgl::state::GlState;
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        st.set_enabled(e::LIGHT0 + 2, true);
        st.light(e::LIGHT0 + 2, e::POSITION, &[1.0, 2.0, 3.0, 1.0]);
        let v = variant_of(&st);
        let lights: Vec<_> = v.key.enabled_lights().collect();
        assert_eq!(lights, vec![(0, LightKind::Directional), (2, LightKind::Positional)]);
        let (vs, fs) = v.sources();
        assert!(vs.contains("gl_LightSource[2].position.xyz / gl_LightSource[2].position.w"));
        assert!(!vs.contains("gl_LightSource[1]"), "absent lights cost nothing");
        assert!(!fs.contains("terms("), "per-vertex variant: no per-pixel terms");
        assert!(!vs.contains("v_cs_b"), "one-sided: no back colours");
        let p = Variant { per_pixel: true, ..v };
        assert!(p.sources().1.contains("direction(v_n)"), "per-pixel: the terms in the fragment shader");
        st.set_enabled(e::COLOR_MATERIAL, true);
        assert!(Variant { key: ShadingKey::of(&st), ..v }.sources().0.contains("gl_Color"));
        // Flat with several lights: the whole colour at the vertex, in the flat colour.
        let f = Variant { flat: true, ..v };
        let (fvs, ffs) = f.sources();
        assert!(fvs.contains("gl_FrontColor = vec4(clamp(") && fvs.contains("texture1DLod(u_ramp, (t2 * "));
        assert!(!fvs.contains("v_t") && ffs.contains("vec4 c = gl_Color;"));
        assert!(!v.sources().0.contains("celgl_d0"), "the material from gl_FrontLightProduct");
        let m = Variant { vertex_material: true, material_attrs: ALL_MATERIAL_ATTRS, ..v };
        assert!(m.sources().0.contains("attribute vec4 celgl_d0") && !m.sources().0.contains("gl_FrontLightProduct"));
    }

    /// A material per primitive (`between`) takes from the attributes only the properties
    /// named in `material_attrs`, the rest from the driver's material.
    #[test]
    fn a_material_per_primitive_reads_only_the_changing_properties_from_attributes() {
        let mut st = celgl::state::GlState::default();
        st.set_enabled(celgl::gl::LIGHTING, true);
        st.set_enabled(celgl::gl::LIGHT0, true);
        let v = Variant { vertex_material: true, between: true, ..variant_of(&st) };
        let body = |attrs: u8| {
            let vs = Variant { material_attrs: attrs, ..v }.sources().0;
            vs[vs.find("void main()").expect("a main")..].to_string()
        };
        let diffuse = body(material_attr_bits(celgl::gl::FRONT, celgl::gl::DIFFUSE));
        assert!(diffuse.contains("celgl_d0.rgb") && diffuse.contains("celgl_d0.a"), "{diffuse}");
        assert!(
            diffuse.contains("gl_FrontMaterial.emission.rgb") && diffuse.contains("* gl_FrontMaterial.ambient.rgb")
        );
        assert!(!diffuse.contains("celgl_e0") && !diffuse.contains("celgl_a0"), "{diffuse}");
        let all = body(ALL_MATERIAL_ATTRS);
        assert!(all.contains("celgl_e0.rgb") && all.contains("celgl_a0.rgb") && !all.contains("gl_FrontMaterial"));
        assert_eq!(material_attr_bits(celgl::gl::FRONT_AND_BACK, celgl::gl::AMBIENT_AND_DIFFUSE), 0b110_110);
        assert_eq!(material_attr_bits(celgl::gl::FRONT, celgl::gl::SPECULAR), 0);
    }

    #[test]
    fn each_light_gets_its_band_and_positional_lights_their_factor() {
        use celgl::gl as e;
        use celgl::state::GlState;
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        let one = variant_of(&st);
        let (vs, fs) = one.sources();
        assert!(!vs.contains("factor") && !fs.contains("factor"), "one directional light: no factor");
        assert_eq!(fs.matches("texture1D(u_ramp").count(), 1);
        assert!(fs.contains("mix(cs.rgb, ci.rgb, w)"), "one light: the seed's two colours");
        st.set_enabled(e::LIGHT0 + 1, true);
        st.light(e::LIGHT0 + 1, e::POSITION, &[0.0, 0.0, 3.0, 1.0]);
        st.light(e::LIGHT0 + 1, e::SPOT_CUTOFF, &[20.0]);
        for per_pixel in [false, true] {
            let two = Variant { per_pixel, ..variant_of(&st) };
            let (vs, fs) = two.sources();
            assert_eq!(fs.matches("texture1D(u_ramp").count(), 2, "a ramp weight per light");
            let fns = if per_pixel { &fs } else { &vs };
            assert!(fns.contains("float factor1(vec3 p)") && fns.contains("spotCosCutoff"));
            assert!(!fns.contains("factor0"), "the directional light has none");
            assert!(fs.contains("dif += f1 * texture1D"), "the factor scales the diffuse");
            assert!(fns.contains("f1 * gl_LightSource[1].ambient"), "and the ambient");
        }
        // The flat variant computes every light's band at the vertex into the flat colour
        // (the back face's too, two-sided, for GL_VERTEX_PROGRAM_TWO_SIDE).
        let flat = Variant { flat: true, ..variant_of(&st) };
        let (vs, fs) = flat.sources();
        assert!(vs.contains("texture1DLod(u_ramp, (t0 * ") && vs.contains("texture1DLod(u_ramp, (t1 * "));
        assert!(!fs.contains("texture1D(u_ramp"), "the fragments only texture and fog the colour");
        st.light_model(e::LIGHT_MODEL_TWO_SIDE, &[1.0]);
        let two = Variant { key: ShadingKey::of(&st), ..flat };
        assert!(two.back_colours() && two.sources().0.contains("gl_BackColor = vec4(clamp("));
    }

    #[test]
    fn weights_above_one_are_scaled_and_clamped_and_the_default_is_unchanged() {
        use celgl::gl as e;
        use celgl::state::GlState;
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        let one = variant_of(&st);
        let (_, fs) = one.sources_for(&RampGlsl::default());
        assert!(fs.contains("float w = texture1D(u_ramp, (t * 0.5 + 0.25)).r;\n"), "{fs}");
        assert!(fs.contains("vec4 c = vec4(mix(cs.rgb, ci.rgb, w), ci.a);"));
        let scaled = RampGlsl { weight_scale: 2.0, ..RampGlsl::default() };
        let (_, fs) = one.sources_for(&scaled);
        assert!(fs.contains("float w = (texture1D(u_ramp, (t * 0.5 + 0.25)).r * 2.0);"), "{fs}");
        assert!(fs.contains("clamp(mix(cs.rgb, ci.rgb, w), 0.0, 1.0)"), "clamped before texturing, as GL clamps");
        st.set_enabled(e::LIGHT0 + 1, true);
        let two = Variant { key: ShadingKey::of(&st), ..one };
        let (_, fs) = two.sources_for(&scaled);
        assert_eq!(fs.matches(".r * 2.0)").count(), 2, "{fs}");
    }

    /// Flat variants decide the highlight in the vertex shader, per face, and add it to the
    /// colours the driver flat-shades; their fragment shader has no specular part.
    #[test]
    fn flat_specular_variants_add_the_highlight_per_vertex() {
        use celgl::gl as e;
        use celgl::state::GlState;
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        let on = RampGlsl { specular: Some(0.5), ..RampGlsl::default() };
        let flat = Variant { flat: true, specular: Some(SpecularKey { local_viewer: false }), ..variant_of(&st) };
        let (vs, fs) = flat.sources_for(&on);
        assert!(vs.contains("float spec0(vec3 n, vec3 p, float shin)"), "{vs}");
        assert!(vs.contains("hl0 += step(0.5, spec0(n, eye3, gl_FrontMaterial.shininess))"), "{vs}");
        assert!(vs.contains("v_ci.rgb += hl0;"), "{vs}");
        assert!(!fs.contains("spec"), "{fs}");
        st.set_enabled(e::LIGHT0 + 1, true);
        let two = Variant { key: ShadingKey::of(&st), ..flat };
        let (vs, fs) = two.sources_for(&on);
        assert!(vs.contains("float spec1(vec3 n, vec3 p, float shin)"), "{vs}");
        assert!(vs.contains("hl0 += step(0.5, spec1(n, eye3, gl_FrontMaterial.shininess))"), "{vs}");
        assert!(vs.contains(" + hl0, 0.0, 1.0)"), "{vs}");
        assert!(!fs.contains("spec"), "{fs}");
    }

    #[test]
    fn specular_variants_add_the_second_ramp_and_others_are_unchanged() {
        use celgl::gl as e;
        use celgl::state::GlState;
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        let plain = variant_of(&st);
        let on = RampGlsl { specular: Some(0.5), ..RampGlsl::default() };
        assert_eq!(plain.sources_for(&on), plain.sources(), "no specular key: the sources as before");
        let infinite = SpecularKey { local_viewer: false };
        for per_pixel in [false, true] {
            let v = Variant { per_pixel, specular: Some(infinite), ..plain };
            let (vs, fs) = v.sources_for(&on);
            let fns = if per_pixel { &fs } else { &vs };
            assert!(fns.contains("float spec0(vec3 n, vec3 p, float shin)") && fns.contains("vec3(0.0, 0.0, 1.0)"));
            assert!(
                fs.contains("spec += step(0.5, s0) * ") && fs.contains("gl_FrontLightProduct[0].specular.rgb;"),
                "{fs}"
            );
            assert!(fs.contains("+ spec, 0.0, 1.0)"));
            assert!(fns.contains("gl_FrontLightProduct[0].specular.rgb != vec3(0.0) ?"), "skipped without specular");
            let local = Variant { specular: Some(SpecularKey { local_viewer: true }), ..v };
            let (vs, fs) = local.sources_for(&on);
            assert!((if per_pixel { &fs } else { &vs }).contains("direction(-p).xyz"));
            // Without the setting, the variant draws none.
            assert_eq!(v.sources_for(&RampGlsl::default()), v.sources());
            assert!(!v.sources().1.contains("spec"));
        }
        st.set_enabled(e::LIGHT0 + 1, true);
        let two = Variant { key: ShadingKey::of(&st), specular: Some(infinite), ..plain };
        let (_, fs) = two.sources_for(&on);
        assert!(fs.contains("s1 = back ? v_s1.y : v_s1.x") && fs.contains("+ spec + dif"), "{fs}");
        // Flat variants carry their colours in the built-in ones: no highlight.
        let flat = Variant { flat: true, ..two };
        assert!(!flat.sources_for(&on).1.contains("spec"));
    }

    #[test]
    fn borders_per_pixel_use_the_screen_derivative() {
        use celgl::gl as e;
        use celgl::state::GlState;
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        let (s, _) = celgl::settings::Settings::load(Some(b"border=3"), None);
        let r = RampGlsl::of(&celgl::ramp::Ramp::from_settings(&s));
        let v = Variant { per_pixel: true, ..variant_of(&st) };
        let fs = v.sources_for(&r).1;
        assert!(
            fs.contains("float w = (0.0 + 1.0 * clamp((t - 0.5) / max(3.0 * fwidth(t), 1.0e-6) + 0.5, 0.0, 1.0));"),
            "{fs}"
        );
        // Per vertex the texture (filtered linearly) smooths: the sources are as without.
        let pv = Variant { per_pixel: false, ..v };
        assert_eq!(pv.sources_for(&r), pv.sources_for(&RampGlsl { border: None, ..r.clone() }));
    }

    #[test]
    fn hard_ramps_of_whole_weights_are_a_compare_that_agrees_with_nearest_sampling() {
        use celgl::ramp::{Band, Ramp};
        let band = |start, weight| Band { start, weight };
        // The seed's two bands (two texels), and three bands with whole weights on the fine
        // ramp (1024 texels): compared. A half weight, a border: sampled.
        let two = Ramp::from_bands(vec![band(0.0, 0.0), band(0.3, 1.0)]);
        let three = Ramp::from_bands(vec![band(0.0, 0.0), band(-0.2, 1.0), band(0.6, 0.0)]);
        for ramp in [&two, &three] {
            let (first, runs) = RampGlsl::compare_of(ramp).expect("whole weights, hard");
            let weight = |s: f32| runs.iter().rfind(|(b, _)| s >= *b).map_or(first, |r| r.1);
            // At and beside every texel edge, and at fixed pseudo-random coordinates: the
            // weight NEAREST sampling of the texture gives (Ramp::weight_at_coord).
            let n = ramp.texel_count();
            let mut x = 12345u32;
            let mut probes: Vec<f32> = (0..=n)
                .flat_map(|k| {
                    let e = k as f32 / n as f32;
                    [e, e.next_down(), e.next_up()]
                })
                .collect();
            probes.extend((0..2000).map(|_| {
                x = x.wrapping_mul(1664525).wrapping_add(1013904223);
                x as f32 / u32::MAX as f32 * 1.2 - 0.1
            }));
            for s in probes {
                assert_eq!(weight(s), ramp.weight_at_coord(s), "s = {s:?}, texels {n}");
            }
            let glsl = RampGlsl { compare: Some((first, runs)), ..RampGlsl::default() };
            assert!(!glsl.weight("t").contains("texture1D"), "{}", glsl.weight("t"));
        }
        let half = Ramp::from_bands(vec![band(0.0, 0.0), band(0.0, 0.5), band(0.5, 1.0)]);
        assert!(RampGlsl::compare_of(&half).is_none());
        assert!(RampGlsl::of(&half).weight("t").contains("texture1D"));
    }

    #[test]
    fn robustness_takes_no_branch_and_one_face_hands_on_one_component() {
        use celgl::gl as e;
        use celgl::state::GlState;
        // llvmpipe runs both sides of every branch under a lane mask: the robust direction
        // and the object normal's scaling are selects.
        let body = |f: &str| {
            let start = DIRECTION.find(f).expect("the function is there");
            let end = start + DIRECTION[start..].find("\n}\n").expect("it ends");
            DIRECTION[start..end].to_string()
        };
        let b = body("vec4 direction(");
        assert_eq!(b.matches("return").count(), 1, "one return, no early one:\n{b}");
        assert!(!b.contains("if ("), "no branch:\n{b}");
        for input in [NormalInput::Bounded, NormalInput::Robust] {
            let v = vertex_shader("", "", "", false, input);
            assert!(v.contains("object_scale") && !v.contains("if ("), "no branch:\n{v}");
        }
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        let v = variant_of(&st);
        let (vs, fs) = v.sources();
        assert!(vs.contains("varying float v_t;") && fs.contains("float t = v_t;"), "{vs}\n{fs}");
        // Two-sided: both faces' terms travel.
        st.light_model(e::LIGHT_MODEL_TWO_SIDE, &[1.0]);
        let two = Variant { key: ShadingKey::of(&st), ..v };
        assert!(two.sources().0.contains("varying vec2 v_t;"));
    }

    #[test]
    fn lean_variants_hand_on_only_t_where_the_colours_are_per_draw() {
        use celgl::gl as e;
        use celgl::state::GlState;
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        let v = |st: &GlState, flat, vertex_material| Variant { flat, vertex_material, ..variant_of(st) };
        let (vs, fs) = v(&st, false, false).sources();
        assert!(!vs.contains("gl_ClipVertex"), "no clip plane, no clip vertex:\n{vs}");
        let mut clip = st.clone();
        clip.set_enabled(e::CLIP_PLANE0, true);
        assert!(v(&clip, false, false).sources().0.contains("gl_ClipVertex = eye;"));
        assert!(!vs.contains("v_cs") && !vs.contains("gl_FrontColor"), "lean vertex shader:\n{vs}");
        assert!(fs.contains("gl_FrontLightProduct[0].diffuse"), "colours per fragment:\n{fs}");
        // Many pixels a vertex: the same colours, computed per vertex and handed on.
        let (fvs, ffs) = Variant { fill: true, ..v(&st, false, false) }.sources();
        assert!(fvs.contains("v_ci = vec4(clamp(lit0, 0.0, 1.0), v_cs.a);"), "colours per vertex:\n{fvs}");
        assert!(!ffs.contains("gl_FrontLightProduct") && ffs.contains("varying vec4 v_ci;"), "{ffs}");
        assert!(fvs.starts_with("#version 120\n"), "GLSL 1.20 unless the driver has 1.30");
        // With GLSL 1.30, flat varyings: the colours are the same at every vertex.
        let r130 = RampGlsl { flat_varyings: true, ..RampGlsl::default() };
        let (fvs, ffs) = Variant { fill: true, ..v(&st, false, false) }.sources_for(&r130);
        assert!(
            fvs.starts_with("#version 130\n") && fvs.contains("flat out vec4 v_cs;\nflat out vec4 v_ci;\n"),
            "{fvs}"
        );
        assert!(ffs.starts_with("#version 130\n") && ffs.contains("flat in vec4 v_cs;\nflat in vec4 v_ci;\n"), "{ffs}");
        let (lvs, _) = v(&st, false, false).sources_for(&r130);
        assert!(lvs.starts_with("#version 120\n"), "only the fill variant takes GLSL 1.30:\n{lvs}");
        // Flat with a hard ramp: the vertex shader picks the face's band colour, the fragments
        // take it; with a sampled ramp (no compare) the fragments still pick it.
        let hard = RampGlsl { compare: Some((0.0, vec![(0.5, 1.0)])), ..RampGlsl::default() };
        let (fvs, ffs) = v(&st, true, false).sources_for(&hard);
        assert_eq!(ffs, "#version 120\nvoid main() {\n    gl_FragColor = gl_Color;\n}\n");
        assert!(fvs.contains("float tf = clamp(tt.x * 0.25 + 0.5, 0.0, 1.0) * 4.0 - 2.0;"), "{fvs}");
        assert!(fvs.contains("gl_FrontColor = vec4(mix(cs.rgb, ci.rgb, w), ci.a);"), "{fvs}");
        assert!(v(&st, true, false).sources().1.contains("texture1D(u_ramp"), "a sampled ramp: per fragment");
        // A material per vertex set only between primitives: flat too; set inside one: not.
        let between = Variant { between: true, ..v(&st, false, true) };
        assert!(between.sources_for(&r130).0.contains("flat out vec4 v_ci;"));
        assert!(!v(&st, false, true).sources_for(&r130).0.contains("flat out"));
        // Flat: the colours in the flat colour varyings, as before.
        assert!(v(&st, true, false).sources().0.contains("gl_FrontSecondaryColor.gba = v_cs.rgb;"));
        // A material per vertex, colour material, a positional light: the colours per vertex.
        assert!(v(&st, false, true).sources().0.contains("v_cs ="));
        let mut cm = st.clone();
        cm.set_enabled(e::COLOR_MATERIAL, true);
        assert!(v(&cm, false, false).sources().0.contains("v_cs ="));
        let mut pos = st.clone();
        pos.light(e::LIGHT0, e::POSITION, &[1.0, 2.0, 3.0, 1.0]);
        assert!(v(&pos, false, false).sources().0.contains("v_cs ="));
    }

    #[test]
    fn tone_maps_rims_hatching_and_tints_add_to_the_sources_only_when_set() {
        use celgl::gl as e;
        use celgl::state::GlState;
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        let one = variant_of(&st);
        st.set_enabled(e::LIGHT0 + 1, true);
        let two = Variant { key: ShadingKey::of(&st), ..one };
        let of = |list: &str| {
            let (s, errors) = celgl::settings::Settings::load(Some(list.as_bytes()), None);
            assert!(errors.is_empty(), "{errors:?}");
            RampGlsl::of(&celgl::ramp::Ramp::from_settings(&s))
        };
        for v in [one, two, Variant { per_pixel: true, ..one }, Variant { per_pixel: true, ..two }] {
            // (The default ramp's weight is a compare, tested on its own.)
            let plain = v.sources_for(&RampGlsl { compare: None, ..of("") });
            assert_eq!(plain, v.sources(), "the defaults add nothing");
            let (_, fs) = v.sources_for(&of("shadow=darker:0.4,style=gooch"));
            assert!(fs.contains("* 0.4)") && fs.contains("vec3(0.0, 0.0, 0.4) + gd * 0.2"), "{fs}");
            let (vs, fs) = v.sources_for(&of("rim=0.3"));
            assert!(fs.contains("< 0.3) c.rgb = mix("), "{fs}");
            assert_eq!(vs.contains("v_nv ="), !v.per_pixel, "N.V per vertex, interpolated");
            let (vs, fs) = v.sources_for(&of("hatch=on,hatch-space=object"));
            assert!(vs.contains("v_obj =") && fs.contains("fract(dot(v_obj / 0.06"), "{fs}");
            assert!(v.sources_for(&of("hatch=on")).1.contains("gl_FragCoord.xy / 6.0"));
            let (_, fs) = v.sources_for(&of("tints=ffffff:ff8000"));
            assert!(fs.contains(" * 0.5 + 0.25)).rgb"), "a weight per channel: {fs}");
        }
    }
}
