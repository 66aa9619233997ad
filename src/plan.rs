//! The draw plan: for each draw the program makes, what celgl does with it. One pure function,
//! [`plan`], of the settings, the state model, what the driver can do and the kind of draw,
//! decides the path (split, the CPU ramp, the toon program per vertex or per pixel, or stock
//! with a reason), the passes, and the resources the path needs. The shim's executors
//! (`shim/src/draw/`) carry the plan out and decide nothing themselves.
//!
//! Which path when (the README's table):
//!
//! | draw | mode | when | path |
//! |---|---|---|---|
//! | any | any | lighting off, `mode=off`, a list compiling | stock, silently |
//! | immediate | any | the program's own shader bound | stock: [`PassReason::ProgramShader`] |
//! | immediate | split, auto | polygons filled, no texgen, textures on unit 0 only, normals from glNormal (specular highlights are one more cut) | [`Path::Split`] |
//! | immediate | smooth | as split | [`Path::Smooth`] |
//! | immediate | pixel, smooth; GL_FLAT; textured where split does not apply; or normals from an array (glArrayElement) | the program can shade it | [`Path::Program`] (per pixel in pixel mode, per vertex otherwise) |
//! | immediate | pixel, smooth | the driver has no GLSL | [`Path::CpuRamp`] |
//! | immediate | vertex; split or auto where split does not apply | several lights, an attenuated or spot light, or a specular highlight the CPU ramp cannot draw (textured, or fewer than two free units), and the program can shade it | [`Path::Program`] (per vertex; the CPU ramp has one coordinate) |
//! | immediate | vertex; split or auto where split does not apply | | [`Path::CpuRamp`] (weights untextured, with the specular ramp on the last unit where a highlight shows; per-material ramp textured, where the program cannot) |
//! | list | not off, `lists=on` | every draw of the list has one [`ShadingKey`] | [`Path::Program`] (per pixel in pixel and smooth mode, per vertex under GL_FLAT) |
//! | arrays | not off, `arrays=on` | | [`Path::Program`] (per pixel in pixel and smooth mode, per vertex under GL_FLAT) |
//!
//! The program path and the CPU ramp need the ramp's texture unit (the last one, if the
//! program leaves it free) and the program path needs GLSL 1.20; otherwise the draw is stock
//! with the reason. The program reproduces textures of every target on units 0-7 with the
//! modulate, replace, decal, add, blend and combine environments and every coordinate
//! generation mode (GL_COMBINE4_NV too); a texture past unit 7, or a combine source naming one,
//! is stock with the reason.

use crate::settings::Mode;
use crate::shading::{ShadingKey, Unsupported};
use crate::state::GlState;
use crate::{gl, split};

/// The kind of draw call.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrawKind {
    /// glBegin with this primitive mode.
    Immediate(gl::GLenum),
    /// glCallList(s); `uniform`: every draw inside sees the same shading key.
    List {
        /// Every draw of the lists has the same [`ShadingKey`].
        uniform: bool,
        /// Some draw of the lists is flat-shaded.
        flat: bool,
        /// Some primitive of the lists changes the material between glBegin and glEnd.
        vertex_material: bool,
        /// Calling the lists a second time is harmless (`crate::ink::repeatable`): they can
        /// be outlined. Only asked for when outlines are on.
        repeatable: bool,
    },
    /// glDraw*, glMultiDraw*.
    Arrays,
}

/// What the driver offers, found once per context.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Driver {
    /// 1D textures and multitexture (glTexImage1D, glActiveTexture, glMultiTexCoord1f).
    pub multitexture: bool,
    /// GL_MAX_TEXTURE_UNITS.
    pub max_units: u32,
    /// GLSL 1.20 (GL 2.0 or later, not ES).
    pub glsl: bool,
}

/// What the plan may ask of the driver, asked only for draws that need it (the split path
/// needs nothing of it). A closure returning the capabilities serves where every texture is
/// complete (the unit tests).
pub trait Facts {
    /// The driver's capabilities; None when it lacks what celgl's own GL objects need.
    fn driver(&mut self) -> Option<Driver>;
    /// The base format of the texture of `target` bound on unit `unit`, None when it is
    /// incomplete. GL samples an incomplete texture (texture 0, a name with no image, a
    /// mipmap filter without the mipmaps) as if texturing were off on that unit, and combines
    /// a complete one by its base format; the toon program must do the same.
    fn texture_format(&mut self, unit: usize, target: crate::shading::TexTarget) -> Option<crate::shading::TexFormat>;
    /// Whether an immediate-mode primitive drawn by the toon program may see glMaterial
    /// between its glBegin and glEnd (the driver gives a program the material as it was at
    /// glBegin, so such a primitive reads it from per-vertex attributes, at a cost). True
    /// unless the context knows better.
    fn materials_in_primitives(&mut self) -> bool {
        true
    }
}

impl<F: FnMut() -> Option<Driver>> Facts for F {
    fn driver(&mut self) -> Option<Driver> {
        self()
    }

    fn texture_format(
        &mut self,
        _unit: usize,
        _target: crate::shading::TexTarget,
    ) -> Option<crate::shading::TexFormat> {
        Some(crate::shading::TexFormat::Rgba)
    }
}

/// The settings the plan depends on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlanSettings {
    /// The `mode` setting.
    pub mode: Mode,
    /// `lists=on`.
    pub lists: bool,
    /// `arrays=on`.
    pub arrays: bool,
    /// `outline` above 0: lit polygons get an ink pass (under `outline-method=screen` only
    /// with `crease`, for the creases).
    pub outline: bool,
    /// `specular=on`: immediate-mode draws whose lights and material have a specular colour
    /// and that the split path does not take go to the toon program, which draws the
    /// highlights (the split path cuts them itself).
    pub specular: bool,
    /// `border=W` above 0 (smoothed borders) or `tints=` (a weight per channel), which the
    /// split path's pieces, one scalar weight each, cannot draw (immediate mode then takes the
    /// per-vertex ramp, or the program per pixel).
    pub smooth: bool,
    /// `immediate=program`: auto mode draws immediate-mode primitives with the toon program
    /// per vertex (the vertices go to the driver untouched) instead of splitting them.
    pub immediate_program: bool,
    /// A tone map whose lit colour can fall below its shadow colour (`style=gooch`): the CPU
    /// ramp's weights (C_i - C_s as the primary colour, which GL clamps at 0) cannot draw it,
    /// so immediate mode on that path takes the toon program, or without one the
    /// per-material ramp texture.
    pub crossing_tone: bool,
    /// `rim=W` (a view-dependent band, N.V) or `hatch=on` (strokes per pixel), which neither
    /// the split path (cut along L.n alone) nor the CPU ramp (one coordinate) can draw:
    /// immediate mode takes the program.
    pub rim: bool,
    /// `rim=W` without `hatch=on`: what the CPU ramp can draw without GLSL
    /// ([`Path::CpuRamp`]'s `rim`).
    pub fixed_rim: bool,
}

impl From<&crate::settings::Settings> for PlanSettings {
    fn from(s: &crate::settings::Settings) -> PlanSettings {
        PlanSettings {
            mode: s.mode,
            lists: s.lists,
            arrays: s.arrays,
            specular: s.specular,
            smooth: s.border > 0.0 || s.tints.is_some(),
            immediate_program: s.immediate_program,
            // Screen outlines are drawn at the swap, not as a pass of each draw; creases are
            // (drawn by the ink pass, without silhouettes under the screen method).
            outline: s.outline > 0
                && (s.outline_method != crate::settings::OutlineMethod::Screen || s.crease.is_some()),
            crossing_tone: s.style == crate::settings::Style::Gooch,
            rim: s.rim.is_some() || s.hatch,
            fixed_rim: s.rim.is_some() && !s.hatch,
        }
    }
}

/// How the CPU ramp path colours its bands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CpuColors {
    /// A ramp texture of the material's own shadow and lit colours, primary colour white: the
    /// seed's per-material texture; exact under the program's own texture (GL_MODULATE), where
    /// the material of the primitive is the one at glBegin.
    PerMaterial,
    /// Untextured: a ramp of weights, with C_i - C_s as primary and C_s as secondary colour,
    /// set again whenever the material changes (glMaterial, or glColor under glColorMaterial,
    /// between glBegin and glEnd).
    Weights,
}

/// Where a shaded draw is evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    /// Immediate mode cut along the band boundaries on the CPU, pieces in flat band colours.
    Split,
    /// As [`Path::Split`], each triangle first refined where its vertex normals diverge, with
    /// the normals of the smooth surface they describe (`crate::smooth`).
    Smooth,
    /// Immediate mode with lighting off and a ramp coordinate per vertex (the seed's path).
    CpuRamp {
        /// How the bands get their colours.
        colors: CpuColors,
        /// Two-sided lighting: the primitive is recorded and drawn once per face.
        two_side: bool,
        /// Specular highlights (`specular=on`, one light with a specular colour, weights):
        /// the seed's second ramp, over GL's specular term, on the unit after the ramp's.
        specular: bool,
        /// The rim light without GLSL (`rim=W`, no hatching, one-sided, no highlight): a cube
        /// map of N.V over the eye-space normal (GL_NORMAL_MAP texture coordinate generation)
        /// under GL_DECAL on the unit after the ramp's, the colours per-material ramps.
        rim: bool,
    },
    /// The toon GLSL program bound around the draw.
    Program {
        /// Bands decided per pixel from the interpolated normal (else per vertex).
        per_pixel: bool,
        /// Some draw is flat-shaded: t travels in a varying the driver flat-shades (costs a
        /// little on llvmpipe, so only then).
        flat: bool,
        /// The material may change between glBegin and glEnd: the program reads it from
        /// generic vertex attributes the executor keeps equal to the material (the driver
        /// gives a program gl_FrontMaterial as it was at glBegin). Immediate mode always (it
        /// cannot be known at glBegin), lists that do it.
        vertex_material: bool,
    },
}

/// One pass over the draw's geometry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    /// The toon bands.
    Bands,
    /// Ink outlines, after the bands (`crate::ink`): the geometry again, front faces culled,
    /// back faces as wide lines in the ink colour from a program of its own. Only for filled
    /// polygons under the depth test, one-sided lighting; lists and arrays where the driver has
    /// GLSL (the ink program), immediate mode also without (the fixed-function outline); for
    /// immediate mode, polygon primitives whose vertices celgl sees; for lists, lists that can
    /// be called again ([`DrawKind::List`]'s `repeatable`).
    Ink,
}

/// What a shaded draw needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    /// The path.
    pub path: Path,
    /// The passes, in order.
    pub passes: &'static [Pass],
    /// The texture unit the ramp goes on (the program path and the CPU ramp).
    pub ramp_unit: Option<u32>,
    /// The shading key (the program path builds its variant from it); None for the split
    /// path, which needs none (not computing it per primitive keeps glBegin cheap).
    pub key: Option<ShadingKey>,
    /// Why this path, for the log (said once per distinct note).
    pub note: Option<&'static str>,
}

/// Why a lit draw is drawn as stock, counted in the reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PassReason {
    /// The program's own shader draws it.
    ProgramShader,
    /// Texture generation the program cannot reproduce.
    TexGen,
    /// Textures on units past the ones the program reproduces.
    OtherTextureUnits,
    /// A texture environment the program does not reproduce (a combine source past unit 7).
    TexCombine,
    /// No GLSL 1.20.
    NoGlsl,
    /// No multitexture or 1D textures.
    NoMultitexture,
    /// No texture unit left for the ramp.
    AllUnitsUsed,
    /// A list's draws need different programs.
    ListNotUniform,
    /// The toon program failed to build (logged).
    ProgramFailed,
}

impl PassReason {
    /// For the log and reports.
    pub fn text(self) -> &'static str {
        match self {
            PassReason::ProgramShader => "the program draws with its own shaders: left as it is",
            PassReason::TexGen => "texture coordinate generation in a mode GL does not allow for the coordinate",
            PassReason::OtherTextureUnits => "textures on units past the eighth",
            PassReason::TexCombine => "a texture environment the program does not reproduce (a combine source past the eighth unit)",
            PassReason::NoGlsl => "the driver has no GLSL 1.20",
            PassReason::NoMultitexture => "the driver lacks multitexture or 1D textures",
            PassReason::AllUnitsUsed => "the program uses every texture unit",
            PassReason::ListNotUniform => {
                "a display list changes lighting, lights, normalisation, colour material, texturing or fog between its draws"
            }
            PassReason::ProgramFailed => "the toon program could not be built",
        }
    }
}

impl From<Unsupported> for PassReason {
    fn from(u: Unsupported) -> PassReason {
        match u {
            Unsupported::TexGen => PassReason::TexGen,
            Unsupported::OtherTextureUnits => PassReason::OtherTextureUnits,
            Unsupported::TexCombine => PassReason::TexCombine,
        }
    }
}

/// Why a draw is not shaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stock {
    /// Nothing to shade (lighting off, mode=off, lists or arrays switched off, a list that
    /// draws nothing, an invalid primitive the driver will report): not counted.
    Silent,
    /// Being compiled into a display list: shaded when the list is called.
    Compiling,
    /// A lit draw celgl cannot shade, counted with its reason.
    Pass(PassReason),
}

/// The decision for one draw.
// Copy, made once per draw and read where it is: a Box would allocate per draw.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decision {
    /// Shade it so.
    Shade(Plan),
    /// Draw it as stock.
    Stock(Stock),
}

const BANDS: &[Pass] = &[Pass::Bands];
const BANDS_INK: &[Pass] = &[Pass::Bands, Pass::Ink];

/// The passes of a shaded draw: the bands, and ink where outlines are on and apply (see
/// [`Pass::Ink`]). The driver is asked only where outlines are on.
fn passes(s: PlanSettings, st: &GlState, kind: DrawKind, facts: &mut dyn Facts) -> &'static [Pass] {
    // Immediate mode without GLSL takes the fixed-function outline (its inked primitives are
    // polygons); lists and arrays need the ink program (it spares their lines and points).
    let immediate = matches!(kind, DrawKind::Immediate(_));
    if !s.outline || !ink_applies(st, kind) || !immediate && !facts.driver().is_some_and(|d| d.glsl) {
        return BANDS;
    }
    BANDS_INK
}

/// Whether an ink pass applies to a lit draw, from the state alone. Two-sided lighting marks
/// open surfaces whose back faces show (moebius, a leaf): outlining back faces would cover
/// them, so they get the open surface's outline instead, its border and folds found from the
/// vertices the draw read, the list's recorded primitives or immediate mode's consecutive
/// primitives (`crate::ink::open_outline`). Without the depth test the lines behind the front surface
/// would show. Lines and points have no faces; under glPolygonMode lines or points the
/// program draws edges itself.
fn ink_applies(st: &GlState, kind: DrawKind) -> bool {
    let geometry = match kind {
        DrawKind::Immediate(mode) => !st.normal_array && split::output_for(mode) == Some(split::Output::Triangles),
        DrawKind::List { repeatable, .. } => repeatable,
        DrawKind::Arrays => true,
    };
    geometry && st.depth_test && st.polygon_mode == [gl::FILL; 2]
}

/// Whether a list or array draw that [`plan`] leaves to the driver (for want of GLSL, which
/// the shim checks) still gets the classic fixed-function outline, the draw again with its
/// front faces culled and its back faces as lines: outlines on, lit, the lists shaded at all
/// (`lists=on`, one shading key) or the arrays (`arrays=on`), no program of the program's own,
/// and the ink applying as it does with the ink program ([`ink_applies`]: lists repeatable,
/// the depth test, filled polygons). Two-sided lighting (the back faces show) gets the open
/// outline's lines instead, creases their lines, both drawn by the shim. What
/// the ink program's discard would spare, the shim leaves out itself: lists with points,
/// lines or colours of their own (`crate::ink::fixed_repeatable`), array draws of points or
/// lines.
pub fn fixed_ink(s: PlanSettings, st: &GlState, kind: DrawKind) -> bool {
    let shaded = match kind {
        DrawKind::List { uniform, .. } => s.lists && uniform,
        DrawKind::Arrays => s.arrays,
        DrawKind::Immediate(_) => false,
    };
    shaded
        && s.outline
        && s.mode != Mode::Off
        && st.lighting.enabled
        && st.list_mode.is_none()
        && st.program == 0
        && ink_applies(st, kind)
}

/// Whether a shaded draw counts as lit geometry for screen outlines
/// (`outline-method=screen`): filled polygons under the depth test (the outlines are found in
/// the depth buffer). Lines and points drawn alone have no silhouette of their own.
pub fn screen_ink_applies(st: &GlState, kind: DrawKind) -> bool {
    let polygons = match kind {
        DrawKind::Immediate(mode) => split::output_for(mode) == Some(split::Output::Triangles),
        DrawKind::List { .. } | DrawKind::Arrays => true,
    };
    polygons && st.depth_test && st.polygon_mode == [gl::FILL; 2]
}

/// The plan for one draw made with state `st` (for a list: the state its first draw sees).
/// `facts` is asked only for draws that need it (the split path needs nothing of it).
pub fn plan(s: PlanSettings, st: &GlState, kind: DrawKind, mut facts: impl Facts) -> Decision {
    use Decision::Stock as No;
    if !st.lighting.enabled || s.mode == Mode::Off {
        return No(Stock::Silent);
    }
    if st.list_mode.is_some() {
        return No(Stock::Compiling);
    }
    if let DrawKind::Immediate(mode) = kind {
        if split::output_for(mode).is_none() {
            return No(Stock::Silent); // GL_INVALID_ENUM: the driver reports it
        }
        if st.program != 0 {
            return No(Stock::Pass(PassReason::ProgramShader));
        }
        let auto_split = matches!(s.mode, Mode::Split | Mode::Smooth) || (s.mode == Mode::Auto && !s.immediate_program);
        if auto_split && !s.smooth && !s.rim && splittable(st) && st.shade_model != gl::FLAT {
            return split_plan(s, passes(s, st, kind, &mut facts));
        }
    }
    let key = ShadingKey::of(st);
    // Under glShadeModel(GL_FLAT) GL lights each face once, at its provoking vertex: the
    // per-vertex program, whose t the driver flat-shades, is exactly that, in pixel mode too.
    // mode=smooth: where the CPU does not refine the draw, the per-pixel program comes nearest.
    let pixel_mode = matches!(s.mode, Mode::Pixel | Mode::Smooth);
    let per_pixel = pixel_mode && st.shade_model != gl::FLAT;
    let flat = match kind {
        DrawKind::List { flat, .. } => flat,
        _ => st.shade_model == gl::FLAT,
    };
    let vertex_material = match kind {
        DrawKind::List { vertex_material, .. } => vertex_material,
        // Per pixel (the accuracy mode) always; otherwise where glMaterial inside a
        // primitive can happen, as far as the context knows.
        DrawKind::Immediate(_) => per_pixel || facts.materials_in_primitives(),
        DrawKind::Arrays => false,
    };
    let passes = passes(s, st, kind, &mut facts);
    let shade = |path, ramp_unit, key, note| Decision::Shade(Plan { path, passes, ramp_unit, key: Some(key), note });
    // The program samples the texture itself: an incomplete one must count as none, as GL
    // counts it.
    let program_key = |facts: &mut dyn Facts| {
        let mut k = key;
        for (i, u) in key.textured_units() {
            match facts.texture_format(i, u.target) {
                Some(f) => k.units[i].format = f,
                None => k = k.without_unit(i),
            }
        }
        k
    };
    match kind {
        DrawKind::Immediate(_) => {
            let d = facts.driver();
            let textured = st.units[..st.units_touched].iter().any(|u| u.any());
            // Per-pixel bands, normals the CPU cannot see (glArrayElement), flat shading (the
            // program's t is flat-shaded by the driver with GL's own provoking vertex), or a
            // texture (the CPU ramp's per-material texture would keep the material of glBegin
            // where a glMaterial or a tracked glColor changes it inside the primitive): the
            // program.
            let program_first = s.mode == Mode::Auto && s.immediate_program;
            if pixel_mode || st.normal_array || st.shade_model == gl::FLAT || textured || program_first {
                match program_unit(st, &key, d) {
                    Ok(unit) => {
                        let path = Path::Program { per_pixel, flat, vertex_material };
                        let note = match () {
                            _ if s.mode == Mode::Smooth => {
                                Some("smooth: immediate mode the split path cannot take: the toon program, per pixel")
                            }
                            _ if s.mode == Mode::Pixel || st.normal_array => None,
                            _ if program_first => {
                                Some("auto: long immediate-mode primitives (or immediate=program) take the toon program, per vertex")
                            }
                            _ if st.shade_model == gl::FLAT => {
                                Some("flat-shaded immediate mode takes the toon program, per vertex")
                            }
                            _ => {
                                Some("textured immediate mode the split path cannot take: the toon program, per vertex")
                            }
                        };
                        return shade(path, Some(unit), program_key(&mut facts), note);
                    }
                    Err(PassReason::NoGlsl) if !st.normal_array => {} // per vertex on the CPU instead
                    Err(why) if st.normal_array || pixel_mode => return No(Stock::Pass(why)),
                    Err(_) => {} // flat or textured, state the program cannot reproduce: the CPU
                }
                // No program for it: split where that can draw it (also under immediate=program).
                if matches!(s.mode, Mode::Split | Mode::Auto | Mode::Smooth) && !s.smooth && !s.rim && splittable(st) {
                    return split_plan(s, passes);
                }
            }
            // The CPU ramp has one coordinate per vertex: several lights' bands, or a light
            // whose factor varies, take the program where the driver has one (without, the CPU
            // ramp follows the best-lit light, unattenuated).
            if let Some(unit) = per_light_program_unit(st, &key, d, s) {
                let note = Some("several lights, an attenuated or spot light, or specular highlights: immediate mode takes the toon program, which gives each light its band and highlight");
                return shade(
                    Path::Program { per_pixel, flat, vertex_material },
                    Some(unit),
                    program_key(&mut facts),
                    note,
                );
            }
            // Weights whenever untextured: the colours then travel per vertex, so a glMaterial
            // (or a tracked glColor) between glBegin and glEnd shows from the next vertex on.
            let colors = if !textured && !s.crossing_tone { CpuColors::Weights } else { CpuColors::PerMaterial };
            // Specular highlights on the unit after the ramp's, where two are free.
            let spec_unit = (colors == CpuColors::Weights).then(|| cpu_specular_unit(s, st, d)).flatten();
            // Else the rim light there (one-sided: the two-sided record keeps no normals),
            // with per-material ramps (the weights' colour sum would add C_s after the rim).
            let rim_unit =
                (spec_unit.is_none() && s.fixed_rim && !key.two_side).then(|| cpu_second_unit(st, d)).flatten();
            let colors = if rim_unit.is_some() { CpuColors::PerMaterial } else { colors };
            let unit = match spec_unit.or(rim_unit).map_or_else(|| ramp_unit(st, d), Ok) {
                Ok(u) => u,
                Err(why) => return No(Stock::Pass(why)),
            };
            let note = match s.mode {
                Mode::Auto => Some("auto: polygon mode lines or points, texgen, or several texture units: immediate mode takes the per-vertex ramp coordinate"),
                Mode::Pixel => Some("mode=pixel needs GLSL 1.20, which this driver lacks: immediate mode falls back to vertex"),
                Mode::Smooth => Some("smooth: polygon mode lines or points, texgen, or several texture units: immediate mode takes the per-vertex ramp coordinate"),
                _ => None,
            };
            shade(
                Path::CpuRamp {
                    colors,
                    two_side: key.two_side,
                    specular: spec_unit.is_some(),
                    rim: rim_unit.is_some(),
                },
                Some(unit),
                key,
                note,
            )
        }
        DrawKind::List { .. } if !s.lists => No(Stock::Silent),
        DrawKind::Arrays if !s.arrays => No(Stock::Silent),
        DrawKind::List { uniform: false, .. } => No(Stock::Pass(PassReason::ListNotUniform)),
        DrawKind::List { .. } | DrawKind::Arrays => {
            if key.own_program {
                return No(Stock::Pass(PassReason::ProgramShader));
            }
            match program_unit(st, &key, facts.driver()) {
                Ok(unit) => {
                    let note = match s.mode {
                        Mode::Auto => Some("auto: display lists and array draws take the toon program, per vertex"),
                        Mode::Smooth => Some("smooth: display lists and array draws take the toon program per pixel (celgl does not see their vertices)"),
                        _ => None,
                    };
                    shade(Path::Program { per_pixel, flat, vertex_material }, Some(unit), program_key(&mut facts), note)
                }
                Err(why) => No(Stock::Pass(why)),
            }
        }
    }
}

/// The ramp's unit for the toon program where the lights need more than the CPU ramp's one
/// coordinate and the program can shade the draw. Out of line: it keeps [`plan`] as small as
/// before for the draws it does not concern (the split path's glBegin).
#[inline(never)]
fn per_light_program_unit(st: &GlState, key: &ShadingKey, d: Option<Driver>, s: PlanSettings) -> Option<u32> {
    if crate::toon::needs_per_light(&st.lighting)
        || (s.specular && crate::toon::has_specular(&st.lighting) && cpu_specular_unit(s, st, d).is_none())
        || s.crossing_tone
        || s.rim
    {
        program_unit(st, key, d).ok()
    } else {
        None
    }
}

/// The CPU ramp's unit where it draws specular highlights (`specular=on` and some light and
/// the material have a specular colour): the one before the last, the specular ramp going on
/// the last (GL_ADD after the bands: the ramp's weights modulate only the diffuse part). Needs
/// one light without a factor (the CPU ramp has one coordinate per ramp) and two units the
/// program never selected; None otherwise.
fn cpu_specular_unit(s: PlanSettings, st: &GlState, d: Option<Driver>) -> Option<u32> {
    if !(s.specular && crate::toon::has_specular(&st.lighting)) || crate::toon::needs_per_light(&st.lighting) {
        return None;
    }
    cpu_second_unit(st, d)
}

/// The ramp's unit when the unit after it, the last, carries a second texture (the specular
/// ramp, the rim): both never selected by the program.
fn cpu_second_unit(st: &GlState, d: Option<Driver>) -> Option<u32> {
    let d = d.filter(|d| d.multitexture)?;
    let last = free_unit(d, st.units_touched).ok()?;
    let unit = last - 1;
    (unit >= 1 && unit as usize >= st.units_touched).then_some(unit)
}

fn split_plan(s: PlanSettings, passes: &'static [Pass]) -> Decision {
    let (path, note) = match s.mode {
        Mode::Auto => (Path::Split, Some("auto: immediate-mode primitives are split into bands on the CPU")),
        Mode::Smooth => (
            Path::Smooth,
            Some("smooth: immediate-mode triangles refined where their normals diverge, then split into bands on the CPU"),
        ),
        _ => (Path::Split, None),
    };
    Decision::Shade(Plan { path, passes, ramp_unit: None, key: None, note })
}

/// Whether an immediate-mode primitive can be split on the CPU: filled polygons, no texture
/// coordinate generation, textures (if any) on unit 0 only, normals from glNormal.
fn splittable(st: &GlState) -> bool {
    let used = &st.units[..st.units_touched.max(1)];
    st.polygon_mode == [gl::FILL; 2]
        && !used.iter().any(|u| u.any_texgen() && u.any())
        && !used[1..].iter().any(|u| u.any())
        && !st.normal_array
}

/// The ramp's unit for the toon program, or why the program cannot shade.
fn program_unit(st: &GlState, key: &ShadingKey, d: Option<Driver>) -> Result<u32, PassReason> {
    if let Some(u) = key.unsupported {
        return Err(u.into());
    }
    let Some(d) = d.filter(|d| d.multitexture) else {
        return Err(PassReason::NoMultitexture);
    };
    let unit = free_unit(d, st.units_touched)?;
    if !d.glsl {
        return Err(PassReason::NoGlsl);
    }
    Ok(unit)
}

/// The ramp's unit for the CPU path.
fn ramp_unit(st: &GlState, d: Option<Driver>) -> Result<u32, PassReason> {
    let Some(d) = d.filter(|d| d.multitexture) else {
        return Err(PassReason::NoMultitexture);
    };
    free_unit(d, st.units_touched)
}

/// The last texture unit, when the program has never selected it.
fn free_unit(d: Driver, units_touched: usize) -> Result<u32, PassReason> {
    let unit = d.max_units.saturating_sub(1);
    if unit == 0 || (unit as usize) < units_touched {
        return Err(PassReason::AllUnitsUsed);
    }
    Ok(unit)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::{TexTarget, UnitKey};

    const GOOD: Driver = Driver { multitexture: true, max_units: 8, glsl: true };

    fn settings(mode: Mode) -> PlanSettings {
        PlanSettings {
            mode,
            lists: true,
            arrays: true,
            specular: false,
            smooth: false,
            immediate_program: false,
            outline: false,
            crossing_tone: false,
            rim: false,
            fixed_rim: false,
        }
    }

    fn lit() -> GlState {
        let mut st = GlState::default();
        st.set_enabled(gl::LIGHTING, true);
        st.set_enabled(gl::LIGHT0, true);
        st
    }

    fn path(d: Decision) -> Path {
        match d {
            Decision::Shade(p) => p.path,
            other => panic!("expected a shaded draw, got {other:?}"),
        }
    }

    fn reason(d: Decision) -> PassReason {
        match d {
            Decision::Stock(Stock::Pass(r)) => r,
            other => panic!("expected a counted pass-through, got {other:?}"),
        }
    }

    const TRI: DrawKind = DrawKind::Immediate(gl::TRIANGLES);
    const LIST: DrawKind = DrawKind::List { uniform: true, flat: false, vertex_material: false, repeatable: true };
    const MODES: [Mode; 4] = [Mode::Auto, Mode::Split, Mode::Vertex, Mode::Pixel];

    #[test]
    fn unlit_off_and_compiling_are_stock_silently() {
        let unlit = GlState::default();
        for m in MODES {
            for k in [TRI, LIST, DrawKind::Arrays] {
                assert_eq!(plan(settings(m), &unlit, k, || Some(GOOD)), Decision::Stock(Stock::Silent));
            }
        }
        for k in [TRI, LIST, DrawKind::Arrays] {
            assert_eq!(plan(settings(Mode::Off), &lit(), k, || Some(GOOD)), Decision::Stock(Stock::Silent));
        }
        let mut compiling = lit();
        compiling.list_mode = Some(gl::COMPILE);
        assert_eq!(plan(settings(Mode::Auto), &compiling, TRI, || Some(GOOD)), Decision::Stock(Stock::Compiling));
        let invalid = DrawKind::Immediate(0x0F00);
        assert_eq!(plan(settings(Mode::Vertex), &lit(), invalid, || Some(GOOD)), Decision::Stock(Stock::Silent));
    }

    /// Facts of a context that has seen no glMaterial inside a primitive.
    struct NoMaterialsInside;

    impl Facts for NoMaterialsInside {
        fn driver(&mut self) -> Option<Driver> {
            Some(GOOD)
        }

        fn texture_format(&mut self, _: usize, _: TexTarget) -> Option<crate::shading::TexFormat> {
            Some(crate::shading::TexFormat::Rgba)
        }

        fn materials_in_primitives(&mut self) -> bool {
            false
        }
    }

    #[test]
    fn immediate_program_draws_read_the_material_per_vertex_unless_the_context_knows_better() {
        let mut program = settings(Mode::Auto);
        program.immediate_program = true;
        let want = |vertex_material| Path::Program { per_pixel: false, flat: false, vertex_material };
        assert_eq!(path(plan(program, &lit(), TRI, || Some(GOOD))), want(true), "by default");
        assert_eq!(path(plan(program, &lit(), TRI, NoMaterialsInside)), want(false), "none seen");
        // Per pixel (the accuracy mode) always per vertex.
        let d = plan(settings(Mode::Pixel), &lit(), TRI, NoMaterialsInside);
        assert_eq!(path(d), Path::Program { per_pixel: true, flat: false, vertex_material: true });
    }

    #[test]
    fn immediate_split_and_auto_split_filled_polygons_without_asking_the_driver() {
        for m in [Mode::Auto, Mode::Split] {
            let d = plan(settings(m), &lit(), TRI, || panic!("split needs nothing of the driver"));
            assert_eq!(path(d), Path::Split);
        }
        // A 2D texture on unit 0 still splits (texel x band colour).
        let mut st = lit();
        st.set_enabled(gl::TEXTURE_2D, true);
        assert_eq!(path(plan(settings(Mode::Auto), &st, TRI, || None)), Path::Split);
    }

    #[test]
    fn smooth_refines_immediate_mode_and_draws_lists_and_arrays_per_pixel() {
        let sm = settings(Mode::Smooth);
        let d = plan(sm, &lit(), TRI, || panic!("the smooth split needs nothing of the driver"));
        assert_eq!(path(d), Path::Smooth);
        let Decision::Shade(p) = d else { unreachable!() };
        assert!(p.note.is_some_and(|n| n.starts_with("smooth:")), "{:?}", p.note);
        for st in [GlState::default(), lit()] {
            let unlit = !st.lighting.enabled;
            for k in [TRI, LIST, DrawKind::Arrays] {
                let d = plan(sm, &st, k, || Some(GOOD));
                assert_eq!(unlit, d == Decision::Stock(Stock::Silent), "{k:?}");
            }
        }
        // Lists and arrays, whose vertices celgl does not see: the per-pixel program.
        for k in [LIST, DrawKind::Arrays] {
            let want = Path::Program { per_pixel: true, flat: false, vertex_material: false };
            assert_eq!(path(plan(sm, &lit(), k, || Some(GOOD))), want, "{k:?}");
        }
        // Where split does not apply (lines, a texture on unit 1, smoothed borders): per pixel;
        // flat-shaded: per vertex (GL lights a flat face at its provoking vertex).
        let mut lines = lit();
        lines.polygon_mode = [gl::LINE; 2];
        let mut unit1 = lit();
        unit1.apply(&crate::ops::StateOp::ActiveTexture(gl::TEXTURE0 + 1));
        unit1.set_enabled(gl::TEXTURE_2D, true);
        let per_pixel = Path::Program { per_pixel: true, flat: false, vertex_material: true };
        for st in [&lines, &unit1] {
            assert_eq!(path(plan(sm, st, TRI, || Some(GOOD))), per_pixel);
        }
        let borders = PlanSettings { smooth: true, ..sm };
        assert_eq!(path(plan(borders, &lit(), TRI, || Some(GOOD))), per_pixel);
        let mut flat = lit();
        flat.shade_model = gl::FLAT;
        let d = plan(sm, &flat, TRI, || Some(GOOD));
        assert_eq!(path(d), Path::Program { per_pixel: false, flat: true, vertex_material: true });
        // Without GLSL, where split does not apply: the CPU ramp, as mode=pixel.
        let no_glsl = Driver { glsl: false, ..GOOD };
        assert!(matches!(path(plan(sm, &lines, TRI, || Some(no_glsl))), Path::CpuRamp { .. }));
    }

    #[test]
    fn immediate_where_split_does_not_apply_takes_the_cpu_ramp() {
        let one_sided = Path::CpuRamp { colors: CpuColors::Weights, two_side: false, specular: false, rim: false };
        let mut lines = lit();
        lines.polygon_mode = [gl::LINE; 2];
        let mut texgen = lit();
        texgen.set_enabled(gl::TEXTURE_2D, true);
        texgen.set_enabled(gl::TEXTURE_GEN_S, true);
        let mut unit1 = lit();
        unit1.apply(&crate::ops::StateOp::ActiveTexture(gl::TEXTURE0 + 1));
        unit1.set_enabled(gl::TEXTURE_2D, true);
        let mut unit6 = lit();
        unit6.apply(&crate::ops::StateOp::ActiveTexture(gl::TEXTURE0 + 6));
        unit6.set_enabled(gl::TEXTURE_2D, true);
        unit6.tex_env_mode(gl::COMBINE);
        let mut combine4 = unit6.clone();
        combine4.tex_env_mode(gl::COMBINE4_NV);
        let mut crossbar9 = unit6.clone();
        crossbar9.tex_combine(gl::SRC1_RGB, (gl::TEXTURE0 + 9) as f32);
        let per_material =
            Path::CpuRamp { colors: CpuColors::PerMaterial, two_side: false, specular: false, rim: false };
        let program = Path::Program { per_pixel: false, flat: false, vertex_material: true };
        let no_glsl = Driver { glsl: false, ..GOOD };
        for m in [Mode::Auto, Mode::Split] {
            // Textured where split does not apply: the program (texgen, combine and units
            // 0-7 it reproduces, GL_COMBINE4_NV); with an environment it does not (a source
            // past unit 7), or without GLSL, the per-material ramp.
            for (st, want, without_glsl) in [
                (&lines, one_sided, one_sided),
                (&texgen, program, per_material),
                (&unit1, program, per_material),
                (&unit6, program, per_material),
                (&combine4, program, per_material),
                (&crossbar9, per_material, per_material),
            ] {
                for (d, want) in [(GOOD, want), (no_glsl, without_glsl)] {
                    let d = plan(settings(m), st, TRI, || Some(d));
                    assert_eq!(path(d), want, "{m:?}");
                    let Decision::Shade(p) = d else { unreachable!() };
                    assert_eq!(p.ramp_unit, Some(7), "the last unit");
                }
            }
        }
        assert_eq!(path(plan(settings(Mode::Vertex), &lit(), TRI, || Some(GOOD))), one_sided);
    }

    #[test]
    fn several_lights_or_a_varying_factor_take_the_program_instead_of_the_cpu_ramp() {
        let mut two = lit();
        two.set_enabled(gl::LIGHT0 + 1, true);
        let mut spot = lit();
        spot.light(gl::LIGHT0, gl::POSITION, &[0.0, 0.0, 2.0, 1.0]);
        spot.light(gl::LIGHT0, gl::SPOT_CUTOFF, &[30.0]);
        let mut lines = two.clone();
        lines.polygon_mode = [gl::LINE; 2];
        for (m, st) in [(Mode::Vertex, &two), (Mode::Vertex, &spot), (Mode::Auto, &lines), (Mode::Split, &lines)] {
            let d = plan(settings(m), st, TRI, || Some(GOOD));
            assert_eq!(path(d), Path::Program { per_pixel: false, flat: false, vertex_material: true }, "{m:?}");
        }
        // Split cuts along every light's boundary itself.
        for m in [Mode::Auto, Mode::Split] {
            assert_eq!(path(plan(settings(m), &two, TRI, || Some(GOOD))), Path::Split);
            assert_eq!(path(plan(settings(m), &spot, TRI, || Some(GOOD))), Path::Split);
        }
        // Without GLSL the CPU ramp stays.
        let no_glsl = Driver { glsl: false, ..GOOD };
        assert!(matches!(path(plan(settings(Mode::Vertex), &two, TRI, || Some(no_glsl))), Path::CpuRamp { .. }));
        // One directional light: the CPU ramp, as before.
        assert!(matches!(path(plan(settings(Mode::Vertex), &lit(), TRI, || Some(GOOD))), Path::CpuRamp { .. }));
    }

    #[test]
    fn cpu_ramp_colours_follow_colour_material_and_texturing() {
        let mut cm = lit();
        cm.set_enabled(gl::COLOR_MATERIAL, true);
        let d = plan(settings(Mode::Vertex), &cm, TRI, || Some(GOOD));
        assert_eq!(path(d), Path::CpuRamp { colors: CpuColors::Weights, two_side: false, specular: false, rim: false });
        cm.set_enabled(gl::TEXTURE_2D, true);
        let d = plan(settings(Mode::Vertex), &cm, TRI, || Some(Driver { glsl: false, ..GOOD }));
        assert_eq!(
            path(d),
            Path::CpuRamp { colors: CpuColors::PerMaterial, two_side: false, specular: false, rim: false },
            "textured, no GLSL"
        );
        let d = plan(settings(Mode::Vertex), &cm, TRI, || Some(GOOD));
        assert_eq!(path(d), Path::Program { per_pixel: false, flat: false, vertex_material: true }, "textured");
        let d = plan(settings(Mode::Vertex), &lit(), TRI, || Some(GOOD));
        assert_eq!(
            path(d),
            Path::CpuRamp { colors: CpuColors::Weights, two_side: false, specular: false, rim: false },
            "untextured: weights"
        );
        let mut two = lit();
        two.light_model(gl::LIGHT_MODEL_TWO_SIDE, &[1.0]);
        let d = plan(settings(Mode::Vertex), &two, TRI, || Some(GOOD));
        assert_eq!(path(d), Path::CpuRamp { colors: CpuColors::Weights, two_side: true, specular: false, rim: false });
    }

    #[test]
    fn immediate_pixel_takes_the_program_and_falls_back_without_glsl() {
        let d = plan(settings(Mode::Pixel), &lit(), TRI, || Some(GOOD));
        assert_eq!(path(d), Path::Program { per_pixel: true, flat: false, vertex_material: true });
        let no_glsl = Driver { glsl: false, ..GOOD };
        let d = plan(settings(Mode::Pixel), &lit(), TRI, || Some(no_glsl));
        assert!(matches!(path(d), Path::CpuRamp { .. }));
        // Normals from an array (glArrayElement) only the program sees: per vertex in vertex
        // mode, and stock without GLSL.
        let mut arr = lit();
        arr.normal_array = true;
        for m in MODES {
            let d = plan(settings(m), &arr, TRI, || Some(GOOD));
            assert_eq!(path(d), Path::Program { per_pixel: m == Mode::Pixel, flat: false, vertex_material: true });
        }
        assert_eq!(reason(plan(settings(Mode::Auto), &arr, TRI, || Some(no_glsl))), PassReason::NoGlsl);
    }

    #[test]
    fn lists_and_arrays_take_the_program() {
        for m in MODES {
            for k in [LIST, DrawKind::Arrays] {
                let d = plan(settings(m), &lit(), k, || Some(GOOD));
                let Decision::Shade(p) = d else { panic!("{d:?}") };
                assert_eq!(p.path, Path::Program { per_pixel: m == Mode::Pixel, flat: false, vertex_material: false });
                assert_eq!(p.ramp_unit, Some(7));
                assert_eq!(p.passes, &[Pass::Bands]);
                assert_eq!(p.key, Some(ShadingKey::of(&lit())));
            }
        }
        let mut textured = lit();
        textured.set_enabled(gl::TEXTURE_2D, true);
        let Decision::Shade(p) = plan(settings(Mode::Auto), &textured, DrawKind::Arrays, || Some(GOOD)) else {
            panic!()
        };
        assert_eq!(p.key.expect("a program plan has a key").units[0].target, TexTarget::D2);
    }

    struct Incomplete;

    impl Facts for Incomplete {
        fn driver(&mut self) -> Option<Driver> {
            Some(GOOD)
        }

        fn texture_format(&mut self, unit: usize, _target: TexTarget) -> Option<crate::shading::TexFormat> {
            (unit != 0).then_some(crate::shading::TexFormat::Alpha)
        }
    }

    #[test]
    fn an_incomplete_texture_counts_as_none_on_the_program_path() {
        let mut st = lit();
        st.set_enabled(gl::TEXTURE_2D, true);
        st.set_enabled(gl::TEXTURE_GEN_S, true);
        st.active_texture(gl::TEXTURE0 + 1);
        st.set_enabled(gl::TEXTURE_1D, true);
        st.active_texture(gl::TEXTURE0);
        for (m, k) in [(Mode::Auto, LIST), (Mode::Auto, DrawKind::Arrays), (Mode::Pixel, TRI), (Mode::Vertex, TRI)] {
            let Decision::Shade(p) = plan(settings(m), &st, k, Incomplete) else { panic!() };
            let key = p.key.expect("a program plan has a key");
            assert_eq!(key.units[0], UnitKey::NONE, "{m:?} {k:?}: unit 0 incomplete, texgen with it");
            assert_eq!(key.units[1].target, TexTarget::D1, "{m:?} {k:?}: unit 1 complete");
            let Decision::Shade(p) = plan(settings(m), &st, k, || Some(GOOD)) else { panic!() };
            assert_eq!(p.key.expect("a program plan has a key").units[0].target, TexTarget::D2, "complete: textured");
        }
    }

    #[test]
    fn flat_shading_takes_the_per_vertex_program_in_every_mode() {
        let mut flat = lit();
        flat.shade_model = gl::FLAT;
        let flat_list = DrawKind::List { uniform: true, flat: true, vertex_material: false, repeatable: true };
        for m in MODES {
            for k in [TRI, flat_list, DrawKind::Arrays] {
                assert_eq!(
                    path(plan(settings(m), &flat, k, || Some(GOOD))),
                    Path::Program { per_pixel: false, flat: true, vertex_material: k == TRI },
                    "{m:?} {k:?}"
                );
            }
        }
        // A list whose first draw is smooth but a later one flat needs the flat-capable
        // variant too.
        let d = plan(settings(Mode::Auto), &lit(), flat_list, || Some(GOOD));
        assert_eq!(path(d), Path::Program { per_pixel: false, flat: true, vertex_material: false });
        // Without GLSL, or with state the program cannot reproduce, flat immediate mode is
        // split or takes the CPU ramp as before (smooth bands).
        let no_glsl = Driver { glsl: false, ..GOOD };
        assert_eq!(path(plan(settings(Mode::Auto), &flat, TRI, || Some(no_glsl))), Path::Split);
        let mut texgen_r = flat.clone();
        texgen_r.set_enabled(gl::TEXTURE_2D, true);
        texgen_r.set_enabled(gl::TEXTURE_GEN_S + 2, true);
        texgen_r.texgen_mode(gl::R, gl::SPHERE_MAP); // a mode GL refuses for R: not reproduced
        assert!(matches!(path(plan(settings(Mode::Auto), &texgen_r, TRI, || Some(GOOD))), Path::CpuRamp { .. }));
        assert!(matches!(path(plan(settings(Mode::Vertex), &flat, TRI, || Some(no_glsl))), Path::CpuRamp { .. }));
    }

    #[test]
    fn lists_that_change_the_material_inside_a_primitive_read_it_per_vertex() {
        let k = DrawKind::List { uniform: true, flat: false, vertex_material: true, repeatable: true };
        for m in MODES {
            let d = plan(settings(m), &lit(), k, || Some(GOOD));
            assert_eq!(path(d), Path::Program { per_pixel: m == Mode::Pixel, flat: false, vertex_material: true });
        }
    }

    fn passes_of(d: Decision) -> &'static [Pass] {
        match d {
            Decision::Shade(p) => p.passes,
            other => panic!("expected a shaded draw, got {other:?}"),
        }
    }

    #[test]
    fn screen_outlines_are_no_pass_of_a_draw_and_count_filled_polygons_under_the_depth_test() {
        let mut set = crate::settings::Settings { outline: 2, ..Default::default() };
        assert!(PlanSettings::from(&set).outline, "lines: an ink pass");
        set.outline_method = crate::settings::OutlineMethod::Screen;
        assert!(!PlanSettings::from(&set).outline, "screen: drawn at the swap, no pass");
        set.crease = Some(60.0);
        assert!(PlanSettings::from(&set).outline, "screen with creases: an ink pass for them");
        let mut st = lit();
        assert!(!screen_ink_applies(&st, TRI), "no depth test: no depth edges to find");
        st.set_enabled(gl::DEPTH_TEST, true);
        for k in [TRI, DrawKind::Immediate(gl::QUAD_STRIP), LIST, DrawKind::Arrays] {
            assert!(screen_ink_applies(&st, k), "{k:?}");
        }
        for mode in [gl::LINES, gl::LINE_STRIP, gl::POINTS] {
            assert!(!screen_ink_applies(&st, DrawKind::Immediate(mode)), "{mode:#x}");
        }
        st.polygon_mode = [gl::LINE; 2];
        assert!(!screen_ink_applies(&st, DrawKind::Arrays), "wireframe");
    }

    #[test]
    fn outlines_add_an_ink_pass_to_lit_filled_polygons_under_the_depth_test() {
        let ink = |m| PlanSettings { outline: true, ..settings(m) };
        let mut st = lit();
        st.set_enabled(gl::DEPTH_TEST, true);
        let both: &[Pass] = &[Pass::Bands, Pass::Ink];
        let quads = DrawKind::Immediate(gl::QUADS);
        // Every path: split, CPU ramp, program per vertex and per pixel, lists, arrays.
        for m in MODES {
            for k in [
                TRI,
                quads,
                DrawKind::Immediate(gl::TRIANGLE_STRIP),
                DrawKind::Immediate(gl::POLYGON),
                LIST,
                DrawKind::Arrays,
            ] {
                assert_eq!(passes_of(plan(ink(m), &st, k, || Some(GOOD))), both, "{m:?} {k:?}");
                assert_eq!(passes_of(plan(settings(m), &st, k, || Some(GOOD))), BANDS, "outline off: {m:?} {k:?}");
            }
        }
        let mut flat = st.clone();
        flat.shade_model = gl::FLAT;
        let mut textured = st.clone();
        textured.set_enabled(gl::TEXTURE_2D, true);
        let mut lines = st.clone();
        lines.set_enabled(gl::LIGHT0 + 1, true);
        for (what, st) in [("flat", &flat), ("textured", &textured), ("two lights", &lines)] {
            for k in [TRI, LIST, DrawKind::Arrays] {
                assert_eq!(passes_of(plan(ink(Mode::Auto), st, k, || Some(GOOD))), both, "{what} {k:?}");
            }
        }
        // None on lines, points, GL_LINE/GL_POINT polygon modes (two-sided lighting: the open
        // outline), without the depth test, for glArrayElement's normals, for lists that cannot be called again,
        // (without GLSL: below).
        for mode in [gl::POINTS, gl::LINES, gl::LINE_STRIP, gl::LINE_LOOP] {
            for m in MODES {
                assert_eq!(passes_of(plan(ink(m), &st, DrawKind::Immediate(mode), || Some(GOOD))), BANDS, "{mode:#x}");
            }
        }
        let mut wire = st.clone();
        wire.polygon_mode = [gl::LINE; 2];
        let mut dots = st.clone();
        dots.polygon_mode = [gl::FILL, gl::POINT];
        let mut two_side = st.clone();
        two_side.light_model(gl::LIGHT_MODEL_TWO_SIDE, &[1.0]);
        let no_depth = lit();
        let mut elements = st.clone();
        elements.normal_array = true;
        for (what, st) in [("lines", &wire), ("points", &dots), ("two-sided", &two_side), ("no depth test", &no_depth)]
        {
            for m in MODES {
                for k in [TRI, LIST, DrawKind::Arrays] {
                    // Two-sided draws get the open surface's outline.
                    let want = if what == "two-sided" { both } else { BANDS };
                    assert_eq!(passes_of(plan(ink(m), st, k, || Some(GOOD))), want, "{what} {m:?} {k:?}");
                }
            }
        }
        assert_eq!(passes_of(plan(ink(Mode::Auto), &elements, TRI, || Some(GOOD))), BANDS, "glArrayElement");
        assert_eq!(passes_of(plan(ink(Mode::Auto), &elements, DrawKind::Arrays, || Some(GOOD))), both);
        let moving = DrawKind::List { uniform: true, flat: false, vertex_material: false, repeatable: false };
        assert_eq!(passes_of(plan(ink(Mode::Auto), &st, moving, || Some(GOOD))), BANDS);
        // Without GLSL immediate mode keeps its ink pass (the fixed-function outline); lists
        // and arrays are stock there.
        let no_glsl = Driver { glsl: false, ..GOOD };
        for m in [Mode::Auto, Mode::Vertex, Mode::Split] {
            assert_eq!(passes_of(plan(ink(m), &st, TRI, || Some(no_glsl))), both, "{m:?}");
            for k in [LIST, DrawKind::Arrays] {
                assert_eq!(plan(ink(m), &st, k, || Some(no_glsl)), Decision::Stock(Stock::Pass(PassReason::NoGlsl)));
            }
        }
        // The split path asks the driver only for the ink program.
        assert_eq!(passes_of(plan(settings(Mode::Auto), &st, TRI, || panic!("not asked"))), BANDS);
        // Unlit and stock draws have no passes at all.
        let mut unlit = st.clone();
        unlit.set_enabled(gl::LIGHTING, false);
        assert_eq!(plan(ink(Mode::Auto), &unlit, TRI, || Some(GOOD)), Decision::Stock(Stock::Silent));
    }

    #[test]
    fn lists_and_arrays_left_stock_keep_the_fixed_function_outline_where_it_applies() {
        let ink = |m| PlanSettings { outline: true, ..settings(m) };
        let mut st = lit();
        st.set_enabled(gl::DEPTH_TEST, true);
        let moving = DrawKind::List { uniform: true, flat: false, vertex_material: false, repeatable: false };
        let mixed = DrawKind::List { uniform: false, flat: false, vertex_material: false, repeatable: true };
        for m in [Mode::Auto, Mode::Vertex, Mode::Pixel, Mode::Split, Mode::Smooth] {
            for k in [LIST, DrawKind::Arrays] {
                assert!(fixed_ink(ink(m), &st, k), "{m:?} {k:?}");
                assert!(!fixed_ink(settings(m), &st, k), "outline off: {m:?} {k:?}");
            }
            assert!(!fixed_ink(ink(m), &st, TRI), "immediate mode has its own ink pass");
            assert!(!fixed_ink(ink(m), &st, moving), "a list that cannot be called again");
            assert!(!fixed_ink(ink(m), &st, mixed), "a list of draws of several keys");
        }
        assert!(!fixed_ink(ink(Mode::Off), &st, LIST));
        assert!(!fixed_ink(PlanSettings { lists: false, ..ink(Mode::Auto) }, &st, LIST));
        assert!(!fixed_ink(PlanSettings { arrays: false, ..ink(Mode::Auto) }, &st, DrawKind::Arrays));
        let mut two_side = st.clone();
        two_side.light_model(gl::LIGHT_MODEL_TWO_SIDE, &[1.0]);
        let mut wire = st.clone();
        wire.polygon_mode = [gl::LINE; 2];
        let mut unlit = st.clone();
        unlit.set_enabled(gl::LIGHTING, false);
        let mut shader = st.clone();
        shader.program = 3;
        for k in [LIST, DrawKind::Arrays] {
            assert!(fixed_ink(ink(Mode::Auto), &two_side, k), "two-sided: the open outline {k:?}");
        }
        for (what, s2) in [("lines", &wire), ("no depth", &lit()), ("unlit", &unlit), ("own shader", &shader)] {
            for k in [LIST, DrawKind::Arrays] {
                assert!(!fixed_ink(ink(Mode::Auto), s2, k), "{what} {k:?}");
            }
        }
    }

    #[test]
    fn lists_and_arrays_switched_off_are_stock_silently() {
        let off = PlanSettings {
            mode: Mode::Auto,
            lists: false,
            arrays: false,
            specular: false,
            smooth: false,
            immediate_program: false,
            outline: false,
            crossing_tone: false,
            rim: false,
            fixed_rim: false,
        };
        for k in [
            LIST,
            DrawKind::List { uniform: false, flat: false, vertex_material: false, repeatable: true },
            DrawKind::Arrays,
        ] {
            assert_eq!(plan(off, &lit(), k, || Some(GOOD)), Decision::Stock(Stock::Silent));
        }
    }

    #[test]
    fn every_reason_for_passing_through() {
        let s = settings(Mode::Auto);
        let mut own = lit();
        own.program = 3;
        for k in [TRI, LIST, DrawKind::Arrays] {
            assert_eq!(reason(plan(s, &own, k, || Some(GOOD))), PassReason::ProgramShader);
        }
        let mut texgen_r = lit();
        texgen_r.set_enabled(gl::TEXTURE_2D, true);
        texgen_r.set_enabled(gl::TEXTURE_GEN_S + 2, true);
        texgen_r.texgen_mode(gl::R, gl::SPHERE_MAP);
        assert_eq!(reason(plan(s, &texgen_r, DrawKind::Arrays, || Some(GOOD))), PassReason::TexGen);
        let mut unit8 = lit();
        unit8.active_texture(gl::TEXTURE0 + 8);
        unit8.set_enabled(gl::TEXTURE_3D, true);
        assert_eq!(reason(plan(s, &unit8, LIST, || Some(GOOD))), PassReason::OtherTextureUnits);
        let mut combine = lit();
        combine.set_enabled(gl::TEXTURE_2D, true);
        combine.tex_env_mode(gl::COMBINE);
        assert!(matches!(plan(s, &combine, LIST, || Some(GOOD)), Decision::Shade(_)), "GL_COMBINE is shaded");
        combine.tex_env_mode(gl::COMBINE4_NV);
        assert!(matches!(plan(s, &combine, LIST, || Some(GOOD)), Decision::Shade(_)), "GL_COMBINE4_NV is shaded");
        combine.tex_combine(gl::SRC0_ALPHA, (gl::TEXTURE0 + 9) as f32);
        assert_eq!(reason(plan(s, &combine, LIST, || Some(GOOD))), PassReason::TexCombine);
        let no_glsl = Driver { glsl: false, ..GOOD };
        assert_eq!(reason(plan(s, &lit(), DrawKind::Arrays, || Some(no_glsl))), PassReason::NoGlsl);
        let no_mt = Driver { multitexture: false, ..GOOD };
        assert_eq!(reason(plan(s, &lit(), DrawKind::Arrays, || Some(no_mt))), PassReason::NoMultitexture);
        assert_eq!(reason(plan(settings(Mode::Vertex), &lit(), TRI, || None)), PassReason::NoMultitexture);
        let mut all_units = lit();
        all_units.apply(&crate::ops::StateOp::ActiveTexture(gl::TEXTURE0 + 7));
        for (m, k) in [(Mode::Vertex, TRI), (Mode::Auto, LIST), (Mode::Auto, DrawKind::Arrays)] {
            assert_eq!(reason(plan(settings(m), &all_units, k, || Some(GOOD))), PassReason::AllUnitsUsed);
        }
        let one_unit = Driver { max_units: 1, ..GOOD };
        assert_eq!(reason(plan(settings(Mode::Vertex), &lit(), TRI, || Some(one_unit))), PassReason::AllUnitsUsed);
        assert_eq!(
            reason(plan(
                s,
                &lit(),
                DrawKind::List { uniform: false, flat: false, vertex_material: false, repeatable: true },
                || Some(GOOD)
            )),
            PassReason::ListNotUniform
        );
        // ProgramFailed comes from the executor (the driver refused the generated program).
        for r in [
            PassReason::ProgramShader,
            PassReason::TexGen,
            PassReason::OtherTextureUnits,
            PassReason::TexCombine,
            PassReason::NoGlsl,
            PassReason::NoMultitexture,
            PassReason::AllUnitsUsed,
            PassReason::ListNotUniform,
            PassReason::ProgramFailed,
        ] {
            assert!(!r.text().is_empty());
        }
    }

    #[test]
    fn specular_highlights_keep_split_and_take_the_cpu_ramp_to_the_program_only_where_they_show() {
        let spec = |mode| PlanSettings { specular: true, ..settings(mode) };
        let mut st = lit();
        // LIGHT0's specular is white by default; the material's is black: nothing to draw.
        for m in [Mode::Auto, Mode::Split] {
            assert_eq!(path(plan(spec(m), &st, TRI, || Some(GOOD))), Path::Split);
        }
        assert!(matches!(path(plan(spec(Mode::Vertex), &st, TRI, || Some(GOOD))), Path::CpuRamp { .. }));
        st.material(gl::FRONT, gl::SPECULAR, &[0.5, 0.5, 0.5, 1.0]);
        // The split path cuts the highlight itself, with or without GLSL.
        for m in [Mode::Auto, Mode::Split] {
            assert_eq!(path(plan(spec(m), &st, TRI, || Some(GOOD))), Path::Split);
            assert_eq!(path(plan(spec(m), &st, TRI, || Some(Driver { glsl: false, ..GOOD }))), Path::Split);
        }
        // The CPU ramp draws it on a second unit, with or without GLSL: the ramp one before
        // the last.
        let no_glsl = Driver { glsl: false, ..GOOD };
        let cpu_spec = Path::CpuRamp { colors: CpuColors::Weights, two_side: false, specular: true, rim: false };
        for d in [GOOD, no_glsl] {
            let p = plan(spec(Mode::Vertex), &st, TRI, || Some(d));
            let Decision::Shade(ref sh) = p else { panic!("{p:?}") };
            assert_eq!((sh.path, sh.ramp_unit), (cpu_spec, Some(6)));
        }
        // Off (the default), the path is as before.
        assert_eq!(
            path(plan(settings(Mode::Vertex), &st, TRI, || Some(GOOD))),
            Path::CpuRamp { colors: CpuColors::Weights, two_side: false, specular: false, rim: false }
        );
        // Two units are needed: with one free, the program (or, without GLSL, no highlight).
        let two_units = Driver { max_units: 2, ..GOOD };
        assert!(matches!(path(plan(spec(Mode::Vertex), &st, TRI, || Some(two_units))), Path::Program { .. }));
        let p = path(plan(spec(Mode::Vertex), &st, TRI, || Some(Driver { glsl: false, ..two_units })));
        assert_eq!(p, Path::CpuRamp { colors: CpuColors::Weights, two_side: false, specular: false, rim: false });
        // Several lights: the program (the CPU ramp has one coordinate).
        st.set_enabled(gl::LIGHT0 + 1, true);
        assert!(matches!(path(plan(spec(Mode::Vertex), &st, TRI, || Some(GOOD))), Path::Program { .. }));
        st.set_enabled(gl::LIGHT0 + 1, false);
        // A light without specular: nothing to draw.
        st.light(gl::LIGHT0, gl::SPECULAR, &[0.0, 0.0, 0.0, 1.0]);
        assert_eq!(path(plan(spec(Mode::Auto), &st, TRI, || Some(GOOD))), Path::Split);
    }

    #[test]
    fn smoothed_borders_take_immediate_mode_off_the_split_path() {
        let smooth = |mode| PlanSettings { smooth: true, ..settings(mode) };
        for m in [Mode::Auto, Mode::Split, Mode::Vertex] {
            assert!(matches!(path(plan(smooth(m), &lit(), TRI, || Some(GOOD))), Path::CpuRamp { .. }), "{m:?}");
        }
        assert!(matches!(
            path(plan(smooth(Mode::Pixel), &lit(), TRI, || Some(GOOD))),
            Path::Program { per_pixel: true, .. }
        ));
        assert_eq!(path(plan(settings(Mode::Auto), &lit(), TRI, || Some(GOOD))), Path::Split);
    }

    #[test]
    fn gooch_keeps_the_split_path_and_takes_the_cpu_ramp_to_the_program_or_colour_textures() {
        let gooch = |mode| PlanSettings { crossing_tone: true, ..settings(mode) };
        assert_eq!(path(plan(gooch(Mode::Auto), &lit(), TRI, || Some(GOOD))), Path::Split);
        assert!(matches!(
            path(plan(gooch(Mode::Vertex), &lit(), TRI, || Some(GOOD))),
            Path::Program { per_pixel: false, .. }
        ));
        let no_glsl = Driver { glsl: false, ..GOOD };
        assert!(matches!(
            path(plan(gooch(Mode::Vertex), &lit(), TRI, || Some(no_glsl))),
            Path::CpuRamp { colors: CpuColors::PerMaterial, .. }
        ));
    }

    #[test]
    fn rim_light_takes_immediate_mode_to_the_program() {
        let rim = |mode| PlanSettings { rim: true, fixed_rim: true, ..settings(mode) };
        for m in [Mode::Auto, Mode::Split, Mode::Vertex] {
            assert!(
                matches!(path(plan(rim(m), &lit(), TRI, || Some(GOOD))), Path::Program { per_pixel: false, .. }),
                "{m:?}"
            );
            // Without GLSL the CPU ramp draws it on a second unit, with per-material ramps;
            // not two-sided, not with hatching.
            let no_glsl = Driver { glsl: false, ..GOOD };
            let want = Path::CpuRamp { colors: CpuColors::PerMaterial, two_side: false, specular: false, rim: true };
            match plan(rim(m), &lit(), TRI, || Some(no_glsl)) {
                Decision::Shade(p) => assert_eq!((p.path, p.ramp_unit), (want, Some(GOOD.max_units - 2)), "{m:?}"),
                other => panic!("{other:?}"),
            }
            let hatch = PlanSettings { fixed_rim: false, ..rim(m) };
            assert!(matches!(path(plan(hatch, &lit(), TRI, || Some(no_glsl))), Path::CpuRamp { rim: false, .. }));
            let mut two = lit();
            two.light_model(gl::LIGHT_MODEL_TWO_SIDE, &[1.0]);
            assert!(matches!(path(plan(rim(m), &two, TRI, || Some(no_glsl))), Path::CpuRamp { rim: false, .. }));
        }
    }
}
