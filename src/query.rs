//! Queries answered from the state model, for the one place where the driver's answer lags
//! what the program did: inside a GL_COMPILE_AND_EXECUTE list, which celgl compiles with
//! GL_COMPILE and executes at glEndList (so that its execution is shaded like any
//! glCallList). Stock GL executes each call as it is compiled, so a glIsEnabled or glGet
//! there sees the list's own calls; the driver has not run them yet, the model has.
//!
//! Only state the model follows exactly, as the program gave it, is answered: enables, the
//! current colour, normal and texture coordinate, materials, light colours and attenuation,
//! the light model, and the enum-valued state (matrix mode, shade model, cull face, colour
//! material, fog mode and coordinate source, polygon mode, list mode and base, the blend
//! enable, the active texture unit and its
//! bindings), the texture environment's mode and combine parameters (glGetTexEnv) and the
//! coordinate generation modes (glGetTexGen). Nothing computed (matrices, light
//! positions, which the driver transforms in its own arithmetic), and no colour as an
//! integer (GL's integer mapping of colours is the driver's): those the driver answers.

use crate::gl::{self, GLenum};
use crate::state::GlState;
use glam::Vec4;

/// A value of the model, with how GL converts it for glGetBooleanv/Integerv/Float(Double)v.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Value {
    /// The values, `n` of them.
    pub v: [f32; 4],
    /// How many.
    pub n: usize,
    /// Integers, enums or booleans (exact as integers); otherwise colours, normals or
    /// coordinates, which glGetIntegerv converts in the driver's own way (not answered).
    pub integral: bool,
}

impl Value {
    fn floats(v: Vec4, n: usize) -> Value {
        Value { v: v.to_array(), n, integral: false }
    }

    fn int(x: u32) -> Value {
        Value { v: [x as f32, 0.0, 0.0, 0.0], n: 1, integral: true }
    }

    fn bool(b: bool) -> Value {
        Value::int(b as u32)
    }

    /// As glGetFloatv writes it.
    pub fn as_f32(&self) -> &[f32] {
        &self.v[..self.n]
    }

    /// As glGetIntegerv writes it; None for colours and coordinates.
    pub fn as_i32(&self) -> Option<Vec<i32>> {
        self.integral.then(|| self.as_f32().iter().map(|&x| x as i32).collect())
    }

    /// As glGetBooleanv writes it (GL_TRUE for every non-zero value).
    pub fn as_bool(&self) -> Vec<u8> {
        self.as_f32().iter().map(|&x| (x != 0.0) as u8).collect()
    }
}

/// glIsEnabled(cap), for the capabilities the model follows.
pub fn is_enabled(st: &GlState, cap: GLenum) -> Option<bool> {
    let unit = st.active_unit();
    Some(match cap {
        gl::LIGHTING => st.lighting.enabled,
        c if (gl::LIGHT0..gl::LIGHT0 + gl::MAX_LIGHTS as u32).contains(&c) => {
            st.lighting.lights[(c - gl::LIGHT0) as usize].enabled
        }
        gl::NORMALIZE => st.transform.normalize,
        gl::RESCALE_NORMAL => st.transform.rescale_normal,
        c if (gl::CLIP_PLANE0..gl::CLIP_PLANE0 + gl::CLIP_PLANES).contains(&c) => {
            st.transform.clip_planes & (1 << (c - gl::CLIP_PLANE0)) != 0
        }
        gl::COLOR_MATERIAL => st.lighting.color_material,
        gl::CULL_FACE => st.cull_face,
        gl::DEPTH_TEST => st.depth_test,
        gl::COLOR_SUM => st.color_sum,
        gl::FOG => st.fog,
        gl::BLEND => st.blend,
        c if (gl::TEXTURE_GEN_S..=gl::TEXTURE_GEN_Q).contains(&c) => unit?.texgen[(c - gl::TEXTURE_GEN_S) as usize],
        gl::TEXTURE_1D => unit?.enabled_1d,
        gl::TEXTURE_2D => unit?.enabled_2d,
        gl::TEXTURE_3D => unit?.enabled_3d,
        gl::TEXTURE_CUBE_MAP => unit?.enabled_cube,
        _ => return None,
    })
}

/// glGet*v(pname), for the state the model follows as given.
pub fn get(st: &GlState, pname: GLenum) -> Option<Value> {
    if let Some(on) = is_enabled(st, pname) {
        return Some(Value::bool(on));
    }
    let l = &st.lighting;
    Some(match pname {
        gl::CURRENT_COLOR => Value::floats(st.color, 4),
        gl::CURRENT_NORMAL => Value::floats(st.normal.extend(0.0), 3),
        gl::CURRENT_TEXTURE_COORDS if st.active_texture == 0 => Value::floats(st.texcoord, 4),
        gl::LIGHT_MODEL_AMBIENT => Value::floats(l.model.ambient, 4),
        gl::LIGHT_MODEL_TWO_SIDE => Value::bool(l.model.two_side),
        gl::LIGHT_MODEL_LOCAL_VIEWER => Value::bool(l.model.local_viewer),
        gl::COLOR_MATERIAL_FACE => Value::int(l.color_material_face),
        gl::COLOR_MATERIAL_PARAMETER => Value::int(l.color_material_mode),
        gl::MATRIX_MODE => Value::int(st.transform.matrix_mode),
        gl::SHADE_MODEL => Value::int(st.shade_model),
        gl::CULL_FACE_MODE => Value::int(st.cull_face_mode),
        gl::FOG_MODE => Value::int(st.fog_mode),
        gl::FOG_COORD_SRC => Value::int(if st.fog_coord { gl::FOG_COORD } else { gl::FRAGMENT_DEPTH }),
        gl::POLYGON_MODE => {
            Value { v: [st.polygon_mode[0] as f32, st.polygon_mode[1] as f32, 0.0, 0.0], n: 2, integral: true }
        }
        gl::LIST_MODE => Value::int(st.list_mode.unwrap_or(0)),
        gl::LIST_BASE => Value::int(st.list_base),
        gl::ACTIVE_TEXTURE => Value::int(gl::TEXTURE0 + st.active_texture as u32),
        t @ (gl::TEXTURE_BINDING_1D
        | gl::TEXTURE_BINDING_2D
        | gl::TEXTURE_BINDING_3D
        | gl::TEXTURE_BINDING_CUBE_MAP) => {
            let target = match t {
                gl::TEXTURE_BINDING_1D => gl::TEXTURE_1D,
                gl::TEXTURE_BINDING_2D => gl::TEXTURE_2D,
                gl::TEXTURE_BINDING_3D => gl::TEXTURE_3D,
                _ => gl::TEXTURE_CUBE_MAP,
            };
            let i = crate::state::TexUnit::target_index(target)?;
            Value::int(st.active_unit()?.bound[i])
        }
        _ => return None,
    })
}

/// glGetMaterialfv(face, pname); None for an invalid face (the driver reports it).
pub fn material(st: &GlState, face: GLenum, pname: GLenum) -> Option<Value> {
    let m = match face {
        gl::FRONT => &st.lighting.materials[0],
        gl::BACK => &st.lighting.materials[1],
        _ => return None,
    };
    Some(match pname {
        gl::AMBIENT => Value::floats(m.ambient, 4),
        gl::DIFFUSE => Value::floats(m.diffuse, 4),
        gl::SPECULAR => Value::floats(m.specular, 4),
        gl::EMISSION => Value::floats(m.emission, 4),
        gl::SHININESS => Value::floats(Vec4::splat(m.shininess), 1),
        _ => return None,
    })
}

/// glGetLightfv(light, pname), for the colours and the parameters GL stores as given.
pub fn light(st: &GlState, light: GLenum, pname: GLenum) -> Option<Value> {
    let i = light.wrapping_sub(gl::LIGHT0) as usize;
    let l = st.lighting.lights.get(i)?;
    let one = |x: f32| Value::floats(Vec4::splat(x), 1);
    Some(match pname {
        gl::AMBIENT => Value::floats(l.ambient, 4),
        gl::DIFFUSE => Value::floats(l.diffuse, 4),
        gl::SPECULAR => Value::floats(l.specular, 4),
        gl::SPOT_EXPONENT => one(l.spot_exponent),
        gl::SPOT_CUTOFF => one(l.spot_cutoff),
        gl::CONSTANT_ATTENUATION => one(l.attenuation[0]),
        gl::LINEAR_ATTENUATION => one(l.attenuation[1]),
        gl::QUADRATIC_ATTENUATION => one(l.attenuation[2]),
        _ => return None,
    })
}

/// glGetTexEnv{f,i}v(GL_TEXTURE_ENV, pname) on the active unit, for the parameters the model
/// follows: the mode and GL_COMBINE's functions, sources, operands (NV_texture_env_combine4's
/// fourth too) and scales. Not the environment colour (the model does not keep it).
pub fn tex_env(st: &GlState, target: GLenum, pname: GLenum) -> Option<Value> {
    if target != gl::TEXTURE_ENV {
        return None;
    }
    let u = st.active_unit()?;
    let c = &u.combine;
    Some(Value::int(match pname {
        gl::TEXTURE_ENV_MODE if u.env_mode == 0 => gl::MODULATE,
        gl::TEXTURE_ENV_MODE => u.env_mode,
        gl::COMBINE_RGB => c.function[0],
        gl::COMBINE_ALPHA => c.function[1],
        gl::RGB_SCALE => c.scale[0] as u32,
        gl::ALPHA_SCALE => c.scale[1] as u32,
        p if (gl::SRC0_RGB..=gl::SOURCE3_RGB_NV).contains(&p) => c.source[0][(p - gl::SRC0_RGB) as usize],
        p if (gl::SRC0_ALPHA..=gl::SOURCE3_ALPHA_NV).contains(&p) => c.source[1][(p - gl::SRC0_ALPHA) as usize],
        p if (gl::OPERAND0_RGB..=gl::OPERAND3_RGB_NV).contains(&p) => c.operand[0][(p - gl::OPERAND0_RGB) as usize],
        p if (gl::OPERAND0_ALPHA..=gl::OPERAND3_ALPHA_NV).contains(&p) => {
            c.operand[1][(p - gl::OPERAND0_ALPHA) as usize]
        }
        _ => return None,
    }))
}

/// glGetTexGen{i,f,d}v(coord, GL_TEXTURE_GEN_MODE) on the active unit, where the model holds
/// a mode GL accepts for that coordinate (the planes are the driver's: the eye plane is
/// transformed).
pub fn tex_gen(st: &GlState, coord: GLenum, pname: GLenum) -> Option<Value> {
    let i = coord.wrapping_sub(gl::S) as usize;
    if pname != gl::TEXTURE_GEN_MODE || i >= 4 {
        return None;
    }
    let mode = match st.active_unit()?.texgen_mode[i] {
        0 => gl::EYE_LINEAR,
        m @ (gl::EYE_LINEAR | gl::OBJECT_LINEAR) => m,
        gl::SPHERE_MAP if i < 2 => gl::SPHERE_MAP,
        m @ (gl::NORMAL_MAP | gl::REFLECTION_MAP) if i < 3 => m,
        _ => return None,
    };
    Some(Value::int(mode))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ops::StateOp;

    #[test]
    fn the_model_answers_what_it_follows_as_given() {
        let mut st = GlState::default();
        st.list_mode = Some(gl::COMPILE_AND_EXECUTE);
        st.apply(&StateOp::Enable(gl::NORMALIZE, true));
        st.apply(&StateOp::Color(Vec4::new(0.5, 0.25, 1.0, 1.0)));
        st.apply(&StateOp::Material(gl::FRONT, gl::DIFFUSE, [0.1, 0.2, 0.3, 1.0], 4));
        st.apply(&StateOp::ShadeModel(gl::FLAT));
        assert_eq!(is_enabled(&st, gl::NORMALIZE), Some(true));
        assert_eq!(get(&st, gl::NORMALIZE).unwrap().as_bool(), [1]);
        assert_eq!(get(&st, gl::CURRENT_COLOR).unwrap().as_f32(), [0.5, 0.25, 1.0, 1.0]);
        assert_eq!(get(&st, gl::CURRENT_COLOR).unwrap().as_i32(), None, "the driver converts colours");
        assert_eq!(material(&st, gl::FRONT, gl::DIFFUSE).unwrap().as_f32(), [0.1, 0.2, 0.3, 1.0]);
        assert_eq!(material(&st, gl::BACK, gl::DIFFUSE).unwrap().as_f32(), [0.8, 0.8, 0.8, 1.0]);
        assert_eq!(material(&st, gl::FRONT_AND_BACK, gl::DIFFUSE), None, "GL_INVALID_ENUM");
        assert_eq!(get(&st, gl::SHADE_MODEL).unwrap().as_i32(), Some(vec![gl::FLAT as i32]));
        assert_eq!(get(&st, gl::LIST_MODE).unwrap().as_i32(), Some(vec![gl::COMPILE_AND_EXECUTE as i32]));
        assert_eq!(get(&st, gl::MODELVIEW_MATRIX), None, "computed: the driver answers");
        assert_eq!(light(&st, gl::LIGHT0, gl::POSITION), None, "transformed: the driver answers");
        assert_eq!(light(&st, gl::LIGHT0, gl::DIFFUSE).unwrap().as_f32(), [1.0; 4]);
    }

    #[test]
    fn texture_environment_and_generation_modes_are_answered_for_the_active_unit() {
        let mut st = GlState::default();
        assert_eq!(
            tex_env(&st, gl::TEXTURE_ENV, gl::TEXTURE_ENV_MODE).unwrap().as_i32(),
            Some(vec![gl::MODULATE as i32])
        );
        assert_eq!(tex_gen(&st, gl::T, gl::TEXTURE_GEN_MODE).unwrap().as_i32(), Some(vec![gl::EYE_LINEAR as i32]));
        st.apply(&StateOp::ActiveTexture(gl::TEXTURE0 + 2));
        st.apply(&StateOp::TexEnvMode(gl::COMBINE4_NV));
        st.apply(&StateOp::TexCombine(gl::SOURCE3_ALPHA_NV, gl::ZERO as f32));
        st.apply(&StateOp::TexCombine(gl::RGB_SCALE, 4.0));
        st.apply(&StateOp::TexGenMode(gl::S, gl::SPHERE_MAP));
        st.apply(&StateOp::TexGenMode(gl::R, gl::SPHERE_MAP)); // GL rejects it for R
        st.apply(&StateOp::BindTexture(gl::TEXTURE_3D, 7));
        let int = |v: Option<Value>| v.and_then(|v| v.as_i32());
        assert_eq!(int(tex_env(&st, gl::TEXTURE_ENV, gl::TEXTURE_ENV_MODE)), Some(vec![gl::COMBINE4_NV as i32]));
        assert_eq!(int(tex_env(&st, gl::TEXTURE_ENV, gl::SOURCE3_ALPHA_NV)), Some(vec![gl::ZERO as i32]));
        assert_eq!(int(tex_env(&st, gl::TEXTURE_ENV, gl::OPERAND3_RGB_NV)), Some(vec![gl::SRC_ALPHA as i32]));
        assert_eq!(tex_env(&st, gl::TEXTURE_ENV, gl::RGB_SCALE).unwrap().as_f32(), [4.0]);
        assert_eq!(tex_env(&st, gl::TEXTURE_ENV, gl::TEXTURE_ENV_COLOR), None, "not followed");
        assert_eq!(tex_env(&st, gl::TEXTURE_FILTER_CONTROL, gl::TEXTURE_LOD_BIAS), None);
        assert_eq!(int(tex_gen(&st, gl::S, gl::TEXTURE_GEN_MODE)), Some(vec![gl::SPHERE_MAP as i32]));
        assert_eq!(tex_gen(&st, gl::R, gl::TEXTURE_GEN_MODE), None, "the driver kept its mode");
        assert_eq!(tex_gen(&st, gl::S, gl::EYE_PLANE), None);
        assert_eq!(int(get(&st, gl::ACTIVE_TEXTURE)), Some(vec![gl::TEXTURE0 as i32 + 2]));
        assert_eq!(int(get(&st, gl::TEXTURE_BINDING_3D)), Some(vec![7]));
        assert_eq!(int(get(&st, gl::TEXTURE_BINDING_2D)), Some(vec![0]));
        st.apply(&StateOp::Fog(gl::FOG_COORD_SRC, gl::FOG_COORD as f32));
        st.apply(&StateOp::Fog(gl::FOG_COORD_SRC, gl::FOG as f32)); // rejected
        assert_eq!(int(get(&st, gl::FOG_COORD_SRC)), Some(vec![gl::FOG_COORD as i32]));
    }
}
