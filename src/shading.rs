//! The shading key: everything about the state of a lit draw that decides how celgl can shade
//! it. One type serves both questions that depend on it:
//! - whether a display list's draws can all be shaded by one toon program binding (every draw
//!   in the list has the same key, see [`crate::ops::DisplayLists::draw_state`]);
//! - which generated toon program variant shades a draw (the shim's program cache is keyed by
//!   it, plus per-pixel or per-vertex evaluation).
//!
//! It is built in one place, [`ShadingKey::of`], from the state model.

use crate::gl;
use crate::state::GlState;

/// How one light enters the shading.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LightKind {
    /// Disabled.
    Off,
    /// w = 0: a direction.
    Directional,
    /// w = 0 with a cone: GL applies the spot factor to a directional light too, from its
    /// direction (one factor for the whole draw).
    DirectionalSpot,
    /// A point light (cut-off 180).
    Positional,
    /// A point light with a cone.
    Spot,
}

impl LightKind {
    /// How light `x` enters the shading now.
    pub fn of(x: &crate::state::Light) -> LightKind {
        if !x.enabled {
            LightKind::Off
        } else if x.position.w == 0.0 && x.spot_cutoff != 180.0 {
            LightKind::DirectionalSpot
        } else if x.position.w == 0.0 {
            LightKind::Directional
        } else if x.spot_cutoff != 180.0 {
            LightKind::Spot
        } else {
            LightKind::Positional
        }
    }
}

/// How normals are transformed before L.n.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NormalMode {
    /// As given (the normal matrix only).
    AsGiven,
    /// GL_NORMALIZE (it wins over GL_RESCALE_NORMAL).
    Normalize,
    /// GL_RESCALE_NORMAL.
    Rescale,
}

/// Which material property glColorMaterial replaces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorProperty {
    /// GL_AMBIENT.
    Ambient,
    /// GL_DIFFUSE.
    Diffuse,
    /// GL_AMBIENT_AND_DIFFUSE.
    AmbientAndDiffuse,
    /// GL_EMISSION.
    Emission,
}

impl ColorProperty {
    /// Whether the current colour stands in for the ambient material.
    pub fn ambient(self) -> bool {
        matches!(self, ColorProperty::Ambient | ColorProperty::AmbientAndDiffuse)
    }

    /// Whether the current colour stands in for the diffuse material.
    pub fn diffuse(self) -> bool {
        matches!(self, ColorProperty::Diffuse | ColorProperty::AmbientAndDiffuse)
    }
}

/// glColorMaterial as it affects shading.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ColorMaterial {
    /// The property the colour replaces.
    pub property: ColorProperty,
    /// Whether it replaces the front material's.
    pub front: bool,
    /// Whether it replaces the back material's.
    pub back: bool,
}

/// The texture units the toon program reproduces (every fixed-function unit of Mesa's
/// drivers and of GLSL 1.20's gl_MultiTexCoord0-7); a texture on a unit past them is
/// [`Unsupported::OtherTextureUnits`].
pub const KEY_UNITS: usize = 8;

/// The texture target a unit samples: the enabled target of the highest priority (cube map,
/// then 3D, 2D, 1D, as GL picks).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TexTarget {
    /// No texturing on the unit (none enabled, or the one enabled is incomplete).
    None,
    /// GL_TEXTURE_1D.
    D1,
    /// GL_TEXTURE_2D.
    D2,
    /// GL_TEXTURE_3D.
    D3,
    /// GL_TEXTURE_CUBE_MAP.
    Cube,
}

/// A unit's texture environment (GL_TEXTURE_ENV_MODE), fixed-function spec table 3.22.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TexEnv {
    /// GL_MODULATE.
    Modulate,
    /// GL_REPLACE.
    Replace,
    /// GL_DECAL.
    Decal,
    /// GL_ADD.
    Add,
    /// GL_BLEND (with the unit's environment colour).
    Blend,
    /// GL_COMBINE, or GL_COMBINE4_NV (whose ADD and ADD_SIGNED are [`CombineFn::AddProducts`]
    /// and [`CombineFn::AddProductsSigned`]).
    Combine(CombineKey),
}

/// GL_DOT3_RGB_EXT and GL_DOT3_RGBA_EXT (EXT_texture_env_dot3).
const DOT3_RGB_EXT: u32 = 0x8740;
const DOT3_RGBA_EXT: u32 = 0x8741;
/// ATI_texture_env_combine3's functions.
const MODULATE_ADD_ATI: u32 = 0x8744;
const MODULATE_SIGNED_ADD_ATI: u32 = 0x8745;
const MODULATE_SUBTRACT_ATI: u32 = 0x8746;

/// A GL_COMBINE function (GL 2.1 table 3.24; ATI_texture_env_combine3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CombineFn {
    /// Arg0.
    Replace,
    /// Arg0 Arg1.
    Modulate,
    /// Arg0 + Arg1.
    Add,
    /// Arg0 + Arg1 - 0.5.
    AddSigned,
    /// Arg0 Arg2 + Arg1 (1 - Arg2).
    Interpolate,
    /// Arg0 - Arg1.
    Subtract,
    /// 4 ((r0 - 0.5)(r1 - 0.5) + (g0 - 0.5)(g1 - 0.5) + (b0 - 0.5)(b1 - 0.5)) in R, G, B.
    Dot3Rgb,
    /// The same in R, G, B and A (GL_COMBINE_ALPHA is then ignored).
    Dot3Rgba,
    /// Arg0 Arg2 + Arg1 (GL_MODULATE_ADD_ATI, ATI_texture_env_combine3).
    ModulateAdd,
    /// Arg0 Arg2 + Arg1 - 0.5 (GL_MODULATE_SIGNED_ADD_ATI).
    ModulateSignedAdd,
    /// Arg0 Arg2 - Arg1 (GL_MODULATE_SUBTRACT_ATI).
    ModulateSubtract,
    /// Arg0 Arg1 + Arg2 Arg3 (GL_ADD under GL_COMBINE4_NV, NV_texture_env_combine4).
    AddProducts,
    /// Arg0 Arg1 + Arg2 Arg3 - 0.5 (GL_ADD_SIGNED under GL_COMBINE4_NV).
    AddProductsSigned,
}

impl CombineFn {
    /// How many arguments it reads.
    pub fn arguments(self) -> usize {
        match self {
            CombineFn::Replace => 1,
            CombineFn::Interpolate
            | CombineFn::ModulateAdd
            | CombineFn::ModulateSignedAdd
            | CombineFn::ModulateSubtract => 3,
            CombineFn::AddProducts | CombineFn::AddProductsSigned => 4,
            _ => 2,
        }
    }
}

/// Where a combine argument comes from (GL 2.1 table 3.25).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CombineSource {
    /// The texel of a unit: GL_TEXTURE (the unit's own) or GL_TEXTUREn
    /// (ARB_texture_env_crossbar).
    Texture(u8),
    /// GL_CONSTANT: the unit's GL_TEXTURE_ENV_COLOR.
    Constant,
    /// GL_PRIMARY_COLOR: the fragment's colour before texturing (the toon colour).
    Primary,
    /// GL_PREVIOUS: the previous unit's result (the primary colour on the first).
    Previous,
    /// GL_ZERO (ATI_texture_env_combine3, NV_texture_env_combine4).
    Zero,
    /// GL_ONE (ATI_texture_env_combine3).
    One,
}

/// How a combine argument takes its source (GL 2.1 table 3.25).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CombineOperand {
    /// GL_SRC_COLOR.
    Colour,
    /// GL_ONE_MINUS_SRC_COLOR.
    OneMinusColour,
    /// GL_SRC_ALPHA.
    Alpha,
    /// GL_ONE_MINUS_SRC_ALPHA.
    OneMinusAlpha,
}

/// One combine argument: its source and operand, in one byte (the key is copied and hashed
/// per draw, with eight units).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct CombineArg(u8);

impl CombineArg {
    /// What an argument the function does not read is keyed as.
    pub const UNUSED: CombineArg = CombineArg::new(CombineSource::Previous, CombineOperand::Alpha);

    /// The argument of this source and operand.
    pub const fn new(source: CombineSource, operand: CombineOperand) -> CombineArg {
        let s = match source {
            CombineSource::Texture(u) => u & 7,
            CombineSource::Constant => 8,
            CombineSource::Primary => 9,
            CombineSource::Previous => 10,
            CombineSource::Zero => 11,
            CombineSource::One => 12,
        };
        CombineArg(s | (operand as u8) << 4)
    }

    /// Where it comes from.
    pub fn source(self) -> CombineSource {
        match self.0 & 15 {
            u @ 0..=7 => CombineSource::Texture(u),
            8 => CombineSource::Constant,
            9 => CombineSource::Primary,
            10 => CombineSource::Previous,
            11 => CombineSource::Zero,
            _ => CombineSource::One,
        }
    }

    /// How it takes its source.
    pub fn operand(self) -> CombineOperand {
        match self.0 >> 4 {
            0 => CombineOperand::Colour,
            1 => CombineOperand::OneMinusColour,
            2 => CombineOperand::Alpha,
            _ => CombineOperand::OneMinusAlpha,
        }
    }
}

impl std::fmt::Debug for CombineArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}/{:?}", self.source(), self.operand())
    }
}

/// A unit's GL_COMBINE environment as the toon program reproduces it: the functions, then
/// per function its arguments (those past the function's count are [`CombineArg::UNUSED`],
/// so that environments differing only there share a program), and the scales (1, 2 or 4).
/// Index 0 is RGB, 1 alpha.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CombineKey {
    /// GL_COMBINE_RGB, GL_COMBINE_ALPHA.
    pub function: [CombineFn; 2],
    /// GL_SRCn_RGB with GL_OPERANDn_RGB, GL_SRCn_ALPHA with GL_OPERANDn_ALPHA (the fourth
    /// for GL_COMBINE4_NV's two functions only).
    pub args: [[CombineArg; 4]; 2],
    /// GL_RGB_SCALE, GL_ALPHA_SCALE.
    pub scale: [u8; 2],
}

impl CombineKey {
    /// The key of unit `unit`'s parameters (ARB_texture_env_combine, _crossbar and _dot3,
    /// ATI_texture_env_combine3, EXT_texture_env_dot3, whose functions ignore GL_RGB_SCALE and,
    /// for DOT3_RGBA_EXT, GL_ALPHA_SCALE); None for a GL_TEXTUREn past [`KEY_UNITS`]. With
    /// `four` (GL_TEXTURE_ENV_MODE GL_COMBINE4_NV) GL_ADD and GL_ADD_SIGNED are
    /// NV_texture_env_combine4's sums of two products; the other functions are GL_COMBINE's,
    /// as Mesa has them under GL_COMBINE4_NV (the extension defines only those two).
    pub fn of(c: &crate::state::TexCombine, unit: usize, four: bool) -> Option<CombineKey> {
        let function = |e| {
            Some(match e {
                gl::REPLACE => CombineFn::Replace,
                gl::MODULATE => CombineFn::Modulate,
                gl::ADD if four => CombineFn::AddProducts,
                gl::ADD_SIGNED if four => CombineFn::AddProductsSigned,
                gl::ADD => CombineFn::Add,
                gl::ADD_SIGNED => CombineFn::AddSigned,
                gl::INTERPOLATE => CombineFn::Interpolate,
                gl::SUBTRACT => CombineFn::Subtract,
                gl::DOT3_RGB | DOT3_RGB_EXT => CombineFn::Dot3Rgb,
                gl::DOT3_RGBA | DOT3_RGBA_EXT => CombineFn::Dot3Rgba,
                MODULATE_ADD_ATI => CombineFn::ModulateAdd,
                MODULATE_SIGNED_ADD_ATI => CombineFn::ModulateSignedAdd,
                MODULATE_SUBTRACT_ATI => CombineFn::ModulateSubtract,
                _ => return None,
            })
        };
        let rgb = function(c.function[0])?;
        // Under DOT3_RGBA the alpha is the dot product too: GL_COMBINE_ALPHA is ignored.
        let alpha = if rgb == CombineFn::Dot3Rgba { CombineFn::Dot3Rgba } else { function(c.function[1])? };
        // EXT_texture_env_dot3's functions ignore the RGB scale, DOT3_RGBA_EXT the alpha's too.
        let scale = match c.function[0] {
            DOT3_RGB_EXT => [1, c.scale[1]],
            DOT3_RGBA_EXT => [1, 1],
            _ => c.scale,
        };
        let mut key = CombineKey { function: [rgb, alpha], args: [[CombineArg::UNUSED; 4]; 2], scale };
        for g in 0..2 {
            let n = if key.function[g] == CombineFn::Dot3Rgba && g == 1 { 0 } else { key.function[g].arguments() };
            for a in 0..n {
                let source = match c.source[g][a] {
                    gl::TEXTURE => CombineSource::Texture(unit as u8),
                    gl::CONSTANT => CombineSource::Constant,
                    gl::PRIMARY_COLOR => CombineSource::Primary,
                    gl::PREVIOUS => CombineSource::Previous,
                    gl::ZERO => CombineSource::Zero,
                    gl::ONE => CombineSource::One,
                    e if (gl::TEXTURE0..gl::TEXTURE0 + KEY_UNITS as u32).contains(&e) => {
                        CombineSource::Texture((e - gl::TEXTURE0) as u8)
                    }
                    _ => return None,
                };
                let operand = match c.operand[g][a] {
                    gl::SRC_COLOR => CombineOperand::Colour,
                    gl::ONE_MINUS_SRC_COLOR => CombineOperand::OneMinusColour,
                    gl::ONE_MINUS_SRC_ALPHA => CombineOperand::OneMinusAlpha,
                    _ => CombineOperand::Alpha,
                };
                key.args[g][a] = CombineArg::new(source, operand);
            }
        }
        Some(key)
    }

    /// The units whose texels it reads.
    pub fn textures(&self) -> impl Iterator<Item = usize> + '_ {
        self.args.iter().flatten().filter_map(|a| match a.source() {
            CombineSource::Texture(u) => Some(u as usize),
            _ => None,
        })
    }
}

/// The base format of a unit's texture, which decides how its texel combines with the
/// fragment (GL 2.1 tables 3.22-3.23). Known only to the program path, which asks the driver
/// per draw; from the model alone it is `Rgba`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TexFormat {
    /// GL_ALPHA: no colour components (the fragment keeps its colour).
    Alpha,
    /// GL_LUMINANCE (and depth textures, sampled as luminance by default): no alpha.
    Luminance,
    /// GL_LUMINANCE_ALPHA.
    LuminanceAlpha,
    /// GL_INTENSITY: one value for all four components.
    Intensity,
    /// GL_RGB: no alpha.
    Rgb,
    /// GL_RGBA.
    Rgba,
}

impl TexFormat {
    /// The base format of a texture's internal format (the value of
    /// GL_TEXTURE_INTERNAL_FORMAT: 1-4, a base or sized format of GL 1.x-2.1, or a compressed
    /// one); None for one this table does not know.
    pub fn of_internal(f: u32) -> Option<TexFormat> {
        use crate::gl::prefixed as g;
        Some(match f {
            g::GL_ALPHA | g::GL_ALPHA4 | g::GL_ALPHA8 | g::GL_ALPHA12 | g::GL_ALPHA16 | g::GL_COMPRESSED_ALPHA => {
                TexFormat::Alpha
            }
            1
            | g::GL_LUMINANCE
            | g::GL_LUMINANCE4
            | g::GL_LUMINANCE8
            | g::GL_LUMINANCE12
            | g::GL_LUMINANCE16
            | g::GL_COMPRESSED_LUMINANCE
            | g::GL_SLUMINANCE
            | g::GL_SLUMINANCE8
            | g::GL_COMPRESSED_SLUMINANCE
            | g::GL_DEPTH_COMPONENT
            | g::GL_DEPTH_COMPONENT16
            | g::GL_DEPTH_COMPONENT24
            | g::GL_DEPTH_COMPONENT32 => TexFormat::Luminance,
            2
            | g::GL_LUMINANCE_ALPHA
            | g::GL_LUMINANCE4_ALPHA4
            | g::GL_LUMINANCE6_ALPHA2
            | g::GL_LUMINANCE8_ALPHA8
            | g::GL_LUMINANCE12_ALPHA4
            | g::GL_LUMINANCE12_ALPHA12
            | g::GL_LUMINANCE16_ALPHA16
            | g::GL_COMPRESSED_LUMINANCE_ALPHA
            | g::GL_SLUMINANCE_ALPHA
            | g::GL_SLUMINANCE8_ALPHA8
            | g::GL_COMPRESSED_SLUMINANCE_ALPHA => TexFormat::LuminanceAlpha,
            g::GL_INTENSITY
            | g::GL_INTENSITY4
            | g::GL_INTENSITY8
            | g::GL_INTENSITY12
            | g::GL_INTENSITY16
            | g::GL_COMPRESSED_INTENSITY => TexFormat::Intensity,
            3
            | g::GL_RGB
            | g::GL_R3_G3_B2
            | g::GL_RGB4
            | g::GL_RGB5
            | g::GL_RGB8
            | g::GL_RGB10
            | g::GL_RGB12
            | g::GL_RGB16
            | g::GL_COMPRESSED_RGB
            | g::GL_SRGB
            | g::GL_SRGB8
            | g::GL_COMPRESSED_SRGB => TexFormat::Rgb,
            4
            | g::GL_RGBA
            | g::GL_RGBA2
            | g::GL_RGBA4
            | g::GL_RGB5_A1
            | g::GL_RGBA8
            | g::GL_RGB10_A2
            | g::GL_RGBA12
            | g::GL_RGBA16
            | g::GL_COMPRESSED_RGBA
            | g::GL_SRGB_ALPHA
            | g::GL_SRGB8_ALPHA8
            | g::GL_COMPRESSED_SRGB_ALPHA => TexFormat::Rgba,
            _ => return None,
        })
    }

    /// The base format from the component sizes the driver reports (red, alpha, luminance,
    /// intensity; for a format [`TexFormat::of_internal`] does not know, e.g. S3TC).
    pub fn of_sizes(red: i32, alpha: i32, luminance: i32, intensity: i32) -> TexFormat {
        match () {
            _ if intensity > 0 => TexFormat::Intensity,
            _ if luminance > 0 && alpha > 0 => TexFormat::LuminanceAlpha,
            _ if luminance > 0 => TexFormat::Luminance,
            _ if red > 0 && alpha > 0 => TexFormat::Rgba,
            _ if red > 0 => TexFormat::Rgb,
            _ if alpha > 0 => TexFormat::Alpha,
            _ => TexFormat::Luminance, // depth
        }
    }
}

/// Texture coordinate generation of one coordinate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TexGen {
    /// Not generated.
    Off,
    /// GL_OBJECT_LINEAR.
    ObjectLinear,
    /// GL_EYE_LINEAR.
    EyeLinear,
    /// GL_SPHERE_MAP (S and T only).
    SphereMap,
    /// GL_NORMAL_MAP (S, T, R).
    NormalMap,
    /// GL_REFLECTION_MAP (S, T, R).
    ReflectionMap,
}

/// One texture unit as it affects shading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnitKey {
    /// What the unit samples.
    pub target: TexTarget,
    /// How its texel combines with the colour so far.
    pub env: TexEnv,
    /// Generation of S, T, R, Q (all Off when the unit samples nothing).
    pub texgen: [TexGen; 4],
    /// The texture's base format (set by the program path, see [`TexFormat`]).
    pub format: TexFormat,
}

/// Every unit that samples nothing is [`UnitKey::NONE`] (the key is hashed per draw, and most
/// of its units sample nothing): one word for those.
impl std::hash::Hash for UnitKey {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        if self.target == TexTarget::None {
            h.write_u8(0);
        } else {
            (self.target, self.env, self.texgen, self.format).hash(h);
        }
    }
}

impl UnitKey {
    /// A unit that samples nothing.
    pub const NONE: UnitKey =
        UnitKey { target: TexTarget::None, env: TexEnv::Modulate, texgen: [TexGen::Off; 4], format: TexFormat::Rgba };
}

/// The fog equation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FogMode {
    /// GL_LINEAR.
    Linear,
    /// GL_EXP.
    Exp,
    /// GL_EXP2.
    Exp2,
}

/// Fog as it affects shading.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Fog {
    /// The equation.
    pub mode: FogMode,
    /// The distance is glFogCoord's (else the fragment depth).
    pub coord: bool,
}

/// What in the state the toon program cannot reproduce (the draw is then drawn as stock).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Unsupported {
    /// Texture coordinate generation of a mode GL does not allow for the coordinate (sphere
    /// map of R or Q, normal or reflection map of Q) or unknown.
    TexGen,
    /// A texture on a unit past [`KEY_UNITS`].
    OtherTextureUnits,
    /// A texture environment the program does not reproduce (unknown modes, a crossbar source
    /// past the key's units).
    TexCombine,
}

/// What of the state decides how specular highlights are drawn (`specular=on`; the shim's
/// program variant carries it beside the [`ShadingKey`], which it leaves alone, so that the
/// draws and lists of programs without highlights are keyed, cached and shaded as before).
/// Whether a material or light has a specular colour is not part of it: the program skips a
/// light's term on a uniform test of its specular product, so a material without specular
/// costs no variant and almost nothing per fragment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SpecularKey {
    /// GL_LIGHT_MODEL_LOCAL_VIEWER: the eye direction from each point (else (0, 0, 1)).
    pub local_viewer: bool,
}

impl SpecularKey {
    /// The key of a draw made now with this state.
    pub fn of(st: &GlState) -> SpecularKey {
        SpecularKey { local_viewer: st.lighting.model.local_viewer }
    }
}

/// Everything about the state that decides how a lit draw is shaded (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ShadingKey {
    /// GL_LIGHTING.
    pub lit: bool,
    /// The program has its own shader bound.
    pub own_program: bool,
    /// Why the toon program cannot reproduce this state, if it cannot.
    pub unsupported: Option<Unsupported>,
    /// Each light's kind.
    pub lights: [LightKind; gl::MAX_LIGHTS],
    /// The normal's treatment.
    pub normal: NormalMode,
    /// glColorMaterial, when enabled with a known property.
    pub color_material: Option<ColorMaterial>,
    /// Texture units 0 .. KEY_UNITS.
    pub units: [UnitKey; KEY_UNITS],
    /// Two-sided lighting.
    pub two_side: bool,
    /// Fog, when enabled.
    pub fog: Option<Fog>,
    /// A user clip plane is enabled: the program writes gl_ClipVertex (GLSL 1.20 clips
    /// against the planes only through it; one more vertex output, so only then).
    pub clip: bool,
}

impl ShadingKey {
    /// The key of a draw made now with this state.
    pub fn of(st: &GlState) -> ShadingKey {
        let l = &st.lighting;
        ShadingKey {
            lit: l.enabled,
            own_program: st.program != 0,
            unsupported: unsupported(st),
            lights: std::array::from_fn(|i| LightKind::of(&l.lights[i])),
            normal: if st.transform.normalize {
                NormalMode::Normalize
            } else if st.transform.rescale_normal {
                NormalMode::Rescale
            } else {
                NormalMode::AsGiven
            },
            color_material: if !l.color_material {
                None
            } else {
                let property = match l.color_material_mode {
                    gl::AMBIENT => Some(ColorProperty::Ambient),
                    gl::DIFFUSE => Some(ColorProperty::Diffuse),
                    gl::AMBIENT_AND_DIFFUSE => Some(ColorProperty::AmbientAndDiffuse),
                    gl::EMISSION => Some(ColorProperty::Emission),
                    _ => None,
                };
                property.map(|property| ColorMaterial {
                    property,
                    front: l.color_material_face != gl::BACK,
                    back: l.color_material_face != gl::FRONT,
                })
            },
            // Units the program never selected sample nothing (most programs use unit 0 alone).
            units: std::array::from_fn(
                |i| if i < st.units_touched { unit_key(&st.units[i], i) } else { UnitKey::NONE },
            ),
            two_side: l.model.two_side,
            clip: st.transform.clip_planes != 0,
            fog: st.fog.then_some(Fog {
                mode: match st.fog_mode {
                    gl::LINEAR => FogMode::Linear,
                    gl::EXP2 => FogMode::Exp2,
                    _ => FogMode::Exp,
                },
                coord: st.fog_coord,
            }),
        }
    }

    /// The same key with unit `i`'s texture counted as absent (it is incomplete, so GL draws
    /// as if texturing were off on that unit).
    pub fn without_unit(mut self, i: usize) -> ShadingKey {
        self.units[i] = UnitKey::NONE;
        self
    }

    /// The units that sample a texture, by index.
    pub fn textured_units(&self) -> impl Iterator<Item = (usize, UnitKey)> + '_ {
        self.units.iter().copied().enumerate().filter(|(_, u)| u.target != TexTarget::None)
    }

    /// Whether some unit samples a texture.
    pub fn textured(&self) -> bool {
        self.textured_units().next().is_some()
    }

    /// The enabled lights, by index, with their kinds.
    pub fn enabled_lights(&self) -> impl Iterator<Item = (usize, LightKind)> + '_ {
        self.lights.iter().copied().enumerate().filter(|&(_, k)| k != LightKind::Off)
    }
}

/// Unit `unit`'s key from the model (before completeness, which only the driver knows).
fn unit_key(u: &crate::state::TexUnit, unit: usize) -> UnitKey {
    let target = if u.enabled_cube {
        TexTarget::Cube
    } else if u.enabled_3d {
        TexTarget::D3
    } else if u.enabled_2d {
        TexTarget::D2
    } else if u.enabled_1d {
        TexTarget::D1
    } else {
        return UnitKey::NONE;
    };
    let env = match u.env_mode {
        gl::REPLACE => TexEnv::Replace,
        gl::DECAL => TexEnv::Decal,
        gl::ADD => TexEnv::Add,
        gl::BLEND => TexEnv::Blend,
        // Unreproduced parameters are Unsupported.
        gl::COMBINE | gl::COMBINE4_NV => {
            CombineKey::of(&u.combine, unit, u.env_mode == gl::COMBINE4_NV).map_or(TexEnv::Modulate, TexEnv::Combine)
        }
        _ => TexEnv::Modulate, // GL_MODULATE, the default (0); others are Unsupported
    };
    let texgen = std::array::from_fn(|i| match (u.texgen[i], u.texgen_mode[i]) {
        (false, _) => TexGen::Off,
        (true, gl::OBJECT_LINEAR) => TexGen::ObjectLinear,
        (true, gl::SPHERE_MAP) => TexGen::SphereMap,
        (true, gl::NORMAL_MAP) => TexGen::NormalMap,
        (true, gl::REFLECTION_MAP) => TexGen::ReflectionMap,
        (true, _) => TexGen::EyeLinear,
    });
    UnitKey { target, env, texgen, format: TexFormat::Rgba }
}

/// What the toon program cannot reproduce in this state: a texture past [`KEY_UNITS`], a
/// texture environment other than the five fixed-function modes and GL_COMBINE ([`CombineKey`]),
/// or a coordinate generated
/// in a mode GL does not allow for it. Everything else about textures is reproduced, on
/// every unit up to [`KEY_UNITS`] and for every target.
fn unsupported(st: &GlState) -> Option<Unsupported> {
    let used = &st.units[..st.units_touched.max(1)];
    if used.iter().skip(KEY_UNITS).any(|u| u.any()) {
        return Some(Unsupported::OtherTextureUnits);
    }
    for (i, u) in used.iter().enumerate().take(KEY_UNITS).filter(|(_, u)| u.any()) {
        let reproduced = match u.env_mode {
            0 | gl::MODULATE | gl::REPLACE | gl::DECAL | gl::ADD | gl::BLEND => true,
            gl::COMBINE | gl::COMBINE4_NV => CombineKey::of(&u.combine, i, u.env_mode == gl::COMBINE4_NV).is_some(),
            _ => false,
        };
        if !reproduced {
            return Some(Unsupported::TexCombine);
        }
        for i in 0..4 {
            let ok = match u.texgen_mode[i] {
                0 | gl::EYE_LINEAR | gl::OBJECT_LINEAR => true,
                gl::SPHERE_MAP => i < 2,
                gl::NORMAL_MAP | gl::REFLECTION_MAP => i < 3,
                _ => false,
            };
            if u.texgen[i] && !ok {
                return Some(Unsupported::TexGen);
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lit() -> GlState {
        let mut st = GlState::default();
        st.set_enabled(gl::LIGHTING, true);
        st.set_enabled(gl::LIGHT0, true);
        st
    }

    #[test]
    fn light_kinds_are_in_the_key() {
        let mut st = lit();
        let k0 = ShadingKey::of(&st);
        assert_eq!(k0.lights[0], LightKind::Directional);
        assert_eq!(k0.lights[1], LightKind::Off);
        st.light(gl::LIGHT0, gl::POSITION, &[1.0, 2.0, 3.0, 1.0]);
        let k1 = ShadingKey::of(&st);
        assert_eq!(k1.lights[0], LightKind::Positional);
        assert_ne!(k0, k1, "a change of light kind changes the key");
        st.light(gl::LIGHT0, gl::SPOT_CUTOFF, &[30.0]);
        assert_eq!(ShadingKey::of(&st).lights[0], LightKind::Spot);
        st.light(gl::LIGHT0, gl::POSITION, &[1.0, 2.0, 3.0, 0.0]);
        assert_eq!(ShadingKey::of(&st).lights[0], LightKind::DirectionalSpot, "GL cones directional lights too");
    }

    #[test]
    fn a_clip_plane_enable_is_in_the_key_through_the_attribute_stack() {
        let mut st = lit();
        assert!(!ShadingKey::of(&st).clip);
        st.set_enabled(gl::CLIP_PLANE0 + 3, true);
        assert!(ShadingKey::of(&st).clip);
        st.push_attrib(gl::TRANSFORM_BIT);
        st.set_enabled(gl::CLIP_PLANE0 + 3, false);
        assert!(!ShadingKey::of(&st).clip);
        st.pop_attrib();
        assert!(ShadingKey::of(&st).clip, "glPopAttrib(GL_TRANSFORM_BIT) restores the enable");
        st.push_attrib(gl::ENABLE_BIT);
        st.set_enabled(gl::CLIP_PLANE0 + 3, false);
        st.pop_attrib();
        assert!(ShadingKey::of(&st).clip, "and so does GL_ENABLE_BIT");
        st.push_attrib(gl::LIGHTING_BIT);
        st.set_enabled(gl::CLIP_PLANE0 + 3, false);
        st.pop_attrib();
        assert!(!ShadingKey::of(&st).clip, "the lighting group holds no clip enables");
        assert_eq!(crate::query::is_enabled(&st, gl::CLIP_PLANE0 + 3), Some(false));
    }

    #[test]
    fn state_the_program_ignores_leaves_the_key_alone() {
        let mut st = lit();
        let k0 = ShadingKey::of(&st);
        // Texture generation without a texture to use it, and the normal scale's enable
        // under GL_NORMALIZE, do not change the program.
        st.set_enabled(gl::TEXTURE_GEN_S, true);
        assert_eq!(ShadingKey::of(&st), k0);
        st.set_enabled(gl::NORMALIZE, true);
        let k1 = ShadingKey::of(&st);
        assert_eq!(k1.normal, NormalMode::Normalize);
        st.set_enabled(gl::RESCALE_NORMAL, true);
        assert_eq!(ShadingKey::of(&st), k1);
    }

    #[test]
    fn what_the_program_cannot_do_is_named() {
        let mut st = lit();
        st.set_enabled(gl::TEXTURE_2D, true);
        assert_eq!(ShadingKey::of(&st).unsupported, None);
        assert_eq!(ShadingKey::of(&st).units[0], UnitKey { target: TexTarget::D2, ..UnitKey::NONE });
        st.set_enabled(gl::TEXTURE_GEN_S + 2, true); // R, eye linear: reproduced
        assert_eq!(ShadingKey::of(&st).unsupported, None);
        st.texgen_mode(gl::R, gl::SPHERE_MAP); // GL rejects this mode for R
        assert_eq!(ShadingKey::of(&st).unsupported, Some(Unsupported::TexGen));
        let mut st = lit();
        st.set_enabled(gl::TEXTURE_3D, true);
        st.set_enabled(gl::TEXTURE_2D, true);
        st.tex_env_mode(gl::COMBINE);
        assert_eq!(ShadingKey::of(&st).units[0].target, TexTarget::D3, "3D wins over 2D");
        assert_eq!(ShadingKey::of(&st).unsupported, None, "GL_COMBINE is reproduced");
        st.tex_combine(gl::COMBINE_RGB, 0x8744 as f32); // GL_MODULATE_ADD_ATI
        st.tex_combine(gl::SRC1_RGB, gl::ONE as f32);
        let TexEnv::Combine(c) = ShadingKey::of(&st).units[0].env else { panic!("combine") };
        assert_eq!(c.function[0], CombineFn::ModulateAdd);
        assert_eq!(c.args[0][1].source(), CombineSource::One);
        st.tex_combine(gl::RGB_SCALE, 4.0);
        st.tex_combine(gl::COMBINE_RGB, 0x8741 as f32); // GL_DOT3_RGBA_EXT: no scales
        let TexEnv::Combine(c) = ShadingKey::of(&st).units[0].env else { panic!("combine") };
        assert_eq!((c.function, c.scale), ([CombineFn::Dot3Rgba; 2], [1, 1]));
        st.tex_combine(gl::RGB_SCALE, 1.0);
        st.tex_combine(gl::COMBINE_RGB, gl::DOT3_RGB as f32);
        st.tex_combine(gl::SRC1_RGB, gl::TEXTURE0 as f32 + 9.0);
        assert_eq!(ShadingKey::of(&st).unsupported, Some(Unsupported::TexCombine), "unit 9 is past the key");
        st.tex_combine(gl::SRC1_RGB, gl::TEXTURE0 as f32 + 5.0);
        assert_eq!(ShadingKey::of(&st).unsupported, None);
        let TexEnv::Combine(c) = ShadingKey::of(&st).units[0].env else { panic!("combine") };
        assert_eq!(c.function, [CombineFn::Dot3Rgb, CombineFn::Modulate]);
        assert_eq!(c.args[0].map(CombineArg::source)[..2], [CombineSource::Texture(0), CombineSource::Texture(5)]);
        assert_eq!(c.args[0][2], CombineArg::UNUSED);
        assert_eq!(c.textures().collect::<Vec<_>>(), vec![0, 5, 0], "RGB reads units 0 and 5, alpha unit 0");
        st.tex_env_mode(gl::COMBINE4_NV); // DOT3_RGB and MODULATE as under GL_COMBINE
        let TexEnv::Combine(c4) = ShadingKey::of(&st).units[0].env else { panic!("combine4") };
        assert_eq!((c4, ShadingKey::of(&st).unsupported), (c, None));
        // ADD is the sum of two products, reading the fourth argument (initially
        // GL_CONSTANT / GL_SRC_ALPHA); under GL_COMBINE the same parameters are Arg0 + Arg1.
        st.tex_combine(gl::COMBINE_RGB, gl::ADD as f32);
        st.tex_combine(gl::COMBINE_ALPHA, gl::ADD_SIGNED as f32);
        st.tex_combine(gl::SOURCE3_RGB_NV, gl::ZERO as f32);
        st.tex_combine(gl::OPERAND3_RGB_NV, gl::ONE_MINUS_SRC_COLOR as f32);
        st.tex_combine(gl::OPERAND3_ALPHA_NV, gl::ONE_MINUS_SRC_COLOR as f32); // rejected for alpha
        let TexEnv::Combine(c4) = ShadingKey::of(&st).units[0].env else { panic!("combine4") };
        assert_eq!(c4.function, [CombineFn::AddProducts, CombineFn::AddProductsSigned]);
        assert_eq!(c4.args[0][3], CombineArg::new(CombineSource::Zero, CombineOperand::OneMinusColour));
        assert_eq!(c4.args[1][3], CombineArg::new(CombineSource::Constant, CombineOperand::Alpha));
        st.tex_env_mode(gl::COMBINE);
        let TexEnv::Combine(c2) = ShadingKey::of(&st).units[0].env else { panic!("combine") };
        assert_eq!(
            (c2.function, [c2.args[0][2], c2.args[0][3]], c2.args[1][3]),
            ([CombineFn::Add, CombineFn::AddSigned], [CombineArg::UNUSED; 2], CombineArg::UNUSED)
        );
        st.tex_env_mode(0x8502); // not a mode: GL keeps GL_COMBINE
        assert_eq!(ShadingKey::of(&st).units[0].env, TexEnv::Combine(c2));
        let mut st = lit();
        st.active_texture(gl::TEXTURE0 + KEY_UNITS as u32);
        st.set_enabled(gl::TEXTURE_CUBE_MAP, true);
        assert_eq!(ShadingKey::of(&st).unsupported, Some(Unsupported::OtherTextureUnits));
        let mut st = lit();
        st.active_texture(gl::TEXTURE0 + 2);
        st.set_enabled(gl::TEXTURE_CUBE_MAP, true);
        st.set_enabled(gl::TEXTURE_GEN_S, true);
        st.texgen_mode(gl::S, gl::REFLECTION_MAP);
        st.tex_env_mode(gl::ADD);
        let k = ShadingKey::of(&st);
        assert_eq!(k.unsupported, None);
        assert_eq!(k.units[2].target, TexTarget::Cube);
        assert_eq!((k.units[2].env, k.units[2].texgen[0]), (TexEnv::Add, TexGen::ReflectionMap));
        assert_eq!(k.textured_units().map(|(i, _)| i).collect::<Vec<_>>(), vec![2]);
        assert!(!k.without_unit(2).textured());
    }

    #[test]
    fn combine_parameters_follow_gl_and_only_what_the_function_reads_is_keyed() {
        let mut st = lit();
        st.active_texture(gl::TEXTURE0 + 6);
        st.set_enabled(gl::TEXTURE_2D, true);
        st.tex_env_mode(gl::COMBINE);
        let k0 = ShadingKey::of(&st);
        let TexEnv::Combine(c) = k0.units[6].env else { panic!("combine") };
        // GL's defaults: MODULATE of (TEXTURE, PREVIOUS) colour, scales 1.
        assert_eq!(c.function, [CombineFn::Modulate; 2]);
        assert_eq!(c.args[0].map(CombineArg::source)[..2], [CombineSource::Texture(6), CombineSource::Previous]);
        assert_eq!(c.args[0].map(CombineArg::operand)[..2], [CombineOperand::Colour; 2]);
        assert_eq!(c.args[1].map(CombineArg::operand)[..2], [CombineOperand::Alpha; 2]);
        assert_eq!(c.scale, [1, 1]);
        // The third argument is not read by MODULATE: changing it keeps the key.
        st.tex_combine(gl::SRC2_RGB, gl::PRIMARY_COLOR as f32);
        assert_eq!(ShadingKey::of(&st), k0);
        st.tex_combine(gl::COMBINE_RGB, gl::INTERPOLATE as f32);
        let TexEnv::Combine(c) = ShadingKey::of(&st).units[6].env else { panic!("combine") };
        assert_eq!(c.args[0][2], CombineArg::new(CombineSource::Primary, CombineOperand::Alpha));
        for s in [
            CombineSource::Texture(7),
            CombineSource::Constant,
            CombineSource::Primary,
            CombineSource::Previous,
            CombineSource::Zero,
            CombineSource::One,
        ] {
            for o in [
                CombineOperand::Colour,
                CombineOperand::OneMinusColour,
                CombineOperand::Alpha,
                CombineOperand::OneMinusAlpha,
            ] {
                assert_eq!((CombineArg::new(s, o).source(), CombineArg::new(s, o).operand()), (s, o));
            }
        }
        // Values GL rejects change nothing.
        let before = ShadingKey::of(&st);
        st.tex_combine(gl::RGB_SCALE, 3.0);
        st.tex_combine(gl::OPERAND0_ALPHA, gl::SRC_COLOR as f32);
        st.tex_combine(gl::SRC0_RGB, gl::LIGHTING as f32);
        assert_eq!(ShadingKey::of(&st), before);
        st.tex_combine(gl::ALPHA_SCALE, 4.0);
        let TexEnv::Combine(c) = ShadingKey::of(&st).units[6].env else { panic!("combine") };
        assert_eq!(c.scale, [1, 4]);
        // They are texture state: glPopAttrib(GL_TEXTURE_BIT) restores them, the enable group
        // does not.
        st.push_attrib(gl::TEXTURE_BIT);
        st.tex_combine(gl::ALPHA_SCALE, 2.0);
        st.pop_attrib();
        assert_eq!(st.units[6].combine.scale, [1, 4]);
        st.push_attrib(gl::ENABLE_BIT);
        st.tex_combine(gl::ALPHA_SCALE, 2.0);
        st.tex_env_mode(gl::MODULATE);
        st.pop_attrib();
        assert_eq!((st.units[6].combine.scale, st.units[6].env_mode), ([1, 2], gl::MODULATE));
    }

    #[test]
    fn color_material_and_fog() {
        let mut st = lit();
        st.set_enabled(gl::COLOR_MATERIAL, true);
        let cm = ShadingKey::of(&st).color_material.expect("enabled");
        assert_eq!(cm.property, ColorProperty::AmbientAndDiffuse);
        assert!(cm.front && cm.back);
        st.color_material(gl::FRONT, gl::EMISSION);
        let cm = ShadingKey::of(&st).color_material.expect("enabled");
        assert_eq!((cm.property, cm.front, cm.back), (ColorProperty::Emission, true, false));
        st.set_enabled(gl::FOG, true);
        assert_eq!(ShadingKey::of(&st).fog, Some(Fog { mode: FogMode::Exp, coord: false }));
    }
}
