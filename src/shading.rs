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

/// The program's texture environment on unit 0 (2D textures).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TexEnv {
    /// No texture.
    None,
    /// GL_MODULATE (and modes celgl treats as it).
    Modulate,
    /// GL_REPLACE.
    Replace,
    /// GL_DECAL.
    Decal,
}

/// Texture coordinate generation of one coordinate on unit 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TexGen {
    /// Not generated.
    Off,
    /// GL_OBJECT_LINEAR.
    ObjectLinear,
    /// GL_EYE_LINEAR.
    EyeLinear,
    /// GL_SPHERE_MAP.
    SphereMap,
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
    /// Texture coordinate generation of R or Q, of another mode, or on another unit.
    TexGen,
    /// Textures on units other than 0, or not 2D.
    OtherTextureUnits,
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
    /// The texture environment on unit 0.
    pub tex_env: TexEnv,
    /// Generation of S and T on unit 0 (Off when no texture uses them).
    pub texgen: [TexGen; 2],
    /// Two-sided lighting.
    pub two_side: bool,
    /// Fog, when enabled.
    pub fog: Option<Fog>,
}

impl ShadingKey {
    /// The key of a draw made now with this state.
    pub fn of(st: &GlState) -> ShadingKey {
        let l = &st.lighting;
        let u0 = st.units[0];
        let tex_env = if !u0.enabled_2d {
            TexEnv::None
        } else {
            match u0.env_mode {
                gl::REPLACE => TexEnv::Replace,
                gl::DECAL => TexEnv::Decal,
                _ => TexEnv::Modulate,
            }
        };
        ShadingKey {
            lit: l.enabled,
            own_program: st.program != 0,
            unsupported: unsupported(st),
            lights: std::array::from_fn(|i| {
                let x = &l.lights[i];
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
            }),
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
            tex_env,
            texgen: std::array::from_fn(|i| {
                if tex_env == TexEnv::None || !u0.texgen[i] {
                    TexGen::Off
                } else {
                    match u0.texgen_mode[i] {
                        gl::OBJECT_LINEAR => TexGen::ObjectLinear,
                        gl::SPHERE_MAP => TexGen::SphereMap,
                        _ => TexGen::EyeLinear,
                    }
                }
            }),
            two_side: l.model.two_side,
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

    /// The same key with unit 0's texture counted as absent (it is incomplete, so GL draws
    /// as if texturing were off).
    pub fn untextured(self) -> ShadingKey {
        ShadingKey { tex_env: TexEnv::None, texgen: [TexGen::Off; 2], ..self }
    }

    /// The enabled lights, by index, with their kinds.
    pub fn enabled_lights(&self) -> impl Iterator<Item = (usize, LightKind)> + '_ {
        self.lights.iter().copied().enumerate().filter(|&(_, k)| k != LightKind::Off)
    }
}

/// What the toon program cannot reproduce in this state. Generated S and T on unit 0 (object,
/// eye linear, sphere map) are reproduced; R, Q, other modes and other units are not.
fn unsupported(st: &GlState) -> Option<Unsupported> {
    let used = &st.units[..st.units_touched.max(1)];
    let u0 = used[0];
    let supported = |i: usize| {
        !u0.texgen[i] || matches!(u0.texgen_mode[i], 0 | gl::EYE_LINEAR | gl::OBJECT_LINEAR | gl::SPHERE_MAP)
    };
    if u0.any() && (u0.texgen[2] || u0.texgen[3] || !supported(0) || !supported(1)) {
        return Some(Unsupported::TexGen);
    }
    if used[1..].iter().any(|u| u.any_texgen() && u.any()) {
        return Some(Unsupported::TexGen);
    }
    if used[1..].iter().any(|u| u.any()) || u0.enabled_1d && !u0.enabled_2d || u0.enabled_3d || u0.enabled_cube {
        return Some(Unsupported::OtherTextureUnits);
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
        assert_eq!(ShadingKey::of(&st).tex_env, TexEnv::Modulate);
        st.set_enabled(gl::TEXTURE_GEN_S + 2, true); // R
        assert_eq!(ShadingKey::of(&st).unsupported, Some(Unsupported::TexGen));
        let mut st = lit();
        st.set_enabled(gl::TEXTURE_3D, true);
        assert_eq!(ShadingKey::of(&st).unsupported, Some(Unsupported::OtherTextureUnits));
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
