//! The fixed-function state model: what the GL specification (2.1, compatibility) says the
//! driver holds for lighting, materials, matrices, enables and the attribute stack, updated
//! from the calls the shim sees. One `GlState` per GL context.

use crate::gl::{self, GLenum};
use glam::{Mat3, Mat4, Vec3, Vec4};

/// One light source (spec 2.14.1). Position and spot direction are stored in eye coordinates,
/// transformed by the modelview current at the glLight call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub enabled: bool,
    pub ambient: Vec4,
    pub diffuse: Vec4,
    pub specular: Vec4,
    pub position: Vec4,
    pub spot_direction: Vec3,
    pub spot_exponent: f32,
    pub spot_cutoff: f32,
    pub attenuation: [f32; 3],
}

impl Light {
    fn default_for(index: usize) -> Light {
        let one = if index == 0 { Vec4::ONE } else { Vec4::new(0.0, 0.0, 0.0, 1.0) };
        Light {
            enabled: false,
            ambient: Vec4::new(0.0, 0.0, 0.0, 1.0),
            diffuse: one,
            specular: one,
            position: Vec4::new(0.0, 0.0, 1.0, 0.0),
            spot_direction: Vec3::new(0.0, 0.0, -1.0),
            spot_exponent: 0.0,
            spot_cutoff: 180.0,
            attenuation: [1.0, 0.0, 0.0],
        }
    }
}

/// A material (front or back).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub ambient: Vec4,
    pub diffuse: Vec4,
    pub specular: Vec4,
    pub emission: Vec4,
    pub shininess: f32,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            ambient: Vec4::new(0.2, 0.2, 0.2, 1.0),
            diffuse: Vec4::new(0.8, 0.8, 0.8, 1.0),
            specular: Vec4::new(0.0, 0.0, 0.0, 1.0),
            emission: Vec4::new(0.0, 0.0, 0.0, 1.0),
            shininess: 0.0,
        }
    }
}

/// Light model parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightModel {
    pub ambient: Vec4,
    pub two_side: bool,
    pub local_viewer: bool,
    pub separate_specular: bool,
}

impl Default for LightModel {
    fn default() -> Self {
        LightModel {
            ambient: Vec4::new(0.2, 0.2, 0.2, 1.0),
            two_side: false,
            local_viewer: false,
            separate_specular: false,
        }
    }
}

/// The lighting attribute group (GL_LIGHTING_BIT).
#[derive(Clone, Debug, PartialEq)]
pub struct Lighting {
    pub enabled: bool,
    pub lights: [Light; gl::MAX_LIGHTS],
    pub model: LightModel,
    /// [front, back].
    pub materials: [Material; 2],
    pub color_material: bool,
    pub color_material_face: GLenum,
    pub color_material_mode: GLenum,
}

impl Default for Lighting {
    fn default() -> Self {
        Lighting {
            enabled: false,
            lights: std::array::from_fn(Light::default_for),
            model: LightModel::default(),
            materials: [Material::default(); 2],
            color_material: false,
            color_material_face: gl::FRONT_AND_BACK,
            color_material_mode: gl::AMBIENT_AND_DIFFUSE,
        }
    }
}

/// Per texture unit: which targets are enabled (the bits the shim must know to leave alone).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TexUnit {
    pub enabled_1d: bool,
    pub enabled_2d: bool,
    pub enabled_3d: bool,
    pub enabled_cube: bool,
    /// Any of GL_TEXTURE_GEN_S/T/R/Q on.
    pub texgen: [bool; 4],
    /// GL_TEXTURE_GEN_MODE of S, T, R, Q (0 means the default, GL_EYE_LINEAR).
    pub texgen_mode: [GLenum; 4],
    /// GL_TEXTURE_ENV_MODE (0 means the default, GL_MODULATE).
    pub env_mode: GLenum,
    /// GL_COMBINE's parameters (used when `env_mode` is GL_COMBINE).
    pub combine: TexCombine,
    /// The texture names bound to GL_TEXTURE_1D, 2D, 3D and CUBE_MAP ([`TexUnit::target_index`]).
    pub bound: [u32; 4],
}

/// A unit's GL_COMBINE parameters (GL 2.1 section 3.8.13, tables 3.24-3.25; with
/// ARB_texture_env_crossbar's GL_TEXTUREn sources and NV_texture_env_combine4's fourth
/// argument), as the driver keeps them: a value GL rejects leaves the parameter as it was.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TexCombine {
    /// GL_COMBINE_RGB and GL_COMBINE_ALPHA.
    pub function: [GLenum; 2],
    /// GL_SRCn_RGB, then GL_SRCn_ALPHA (n = 3: GL_SOURCE3_*_NV).
    pub source: [[GLenum; 4]; 2],
    /// GL_OPERANDn_RGB, then GL_OPERANDn_ALPHA (n = 3: GL_OPERAND3_*_NV).
    pub operand: [[GLenum; 4]; 2],
    /// GL_RGB_SCALE and GL_ALPHA_SCALE: 1, 2 or 4.
    pub scale: [u8; 2],
}

impl Default for TexCombine {
    fn default() -> Self {
        TexCombine {
            function: [gl::MODULATE; 2],
            // The fourth argument's initial values are Mesa's (glGetTexEnv answers
            // GL_CONSTANT and GL_SRC_ALPHA for it on llvmpipe).
            source: [[gl::TEXTURE, gl::PREVIOUS, gl::CONSTANT, gl::CONSTANT]; 2],
            operand: [[gl::SRC_COLOR, gl::SRC_COLOR, gl::SRC_ALPHA, gl::SRC_ALPHA], [gl::SRC_ALPHA; 4]],
            scale: [1; 2],
        }
    }
}

/// GL_MODULATE_ADD_ATI and the two others of ATI_texture_env_combine3.
const COMBINE3_ATI: std::ops::RangeInclusive<GLenum> = 0x8744..=0x8746;

impl TexCombine {
    /// glTexEnv(GL_TEXTURE_ENV, pname, v) for a combine parameter; false for another pname.
    pub fn set(&mut self, pname: GLenum, v: f32) -> bool {
        let e = v as GLenum;
        let (group, index) = match pname {
            gl::COMBINE_RGB | gl::COMBINE_ALPHA => {
                let rgb = pname == gl::COMBINE_RGB;
                let ok =
                    matches!(e, gl::REPLACE | gl::MODULATE | gl::ADD | gl::ADD_SIGNED | gl::INTERPOLATE | gl::SUBTRACT)
                        || (rgb && matches!(e, gl::DOT3_RGB | gl::DOT3_RGBA | 0x8740 | 0x8741))
                        || COMBINE3_ATI.contains(&e);
                if ok {
                    self.function[!rgb as usize] = e;
                }
                return true;
            }
            gl::RGB_SCALE | gl::ALPHA_SCALE => {
                if v == 1.0 || v == 2.0 || v == 4.0 {
                    self.scale[(pname == gl::ALPHA_SCALE) as usize] = v as u8;
                }
                return true;
            }
            // n = 0..=3: GL_SOURCE3_RGB_NV etc. follow GL_SRC2_RGB etc.
            p if (gl::SRC0_RGB..=gl::SOURCE3_RGB_NV).contains(&p) => (0, p - gl::SRC0_RGB),
            p if (gl::SRC0_ALPHA..=gl::SOURCE3_ALPHA_NV).contains(&p) => (1, p - gl::SRC0_ALPHA),
            p if (gl::OPERAND0_RGB..=gl::OPERAND3_RGB_NV).contains(&p) => (2, p - gl::OPERAND0_RGB),
            p if (gl::OPERAND0_ALPHA..=gl::OPERAND3_ALPHA_NV).contains(&p) => (3, p - gl::OPERAND0_ALPHA),
            _ => return false,
        };
        let i = index as usize;
        match group {
            0 | 1 => {
                let ok =
                    matches!(e, gl::TEXTURE | gl::CONSTANT | gl::PRIMARY_COLOR | gl::PREVIOUS | gl::ZERO | gl::ONE)
                        || (gl::TEXTURE0..gl::TEXTURE0 + gl::MAX_TEXTURE_UNITS as GLenum).contains(&e);
                if ok {
                    self.source[group][i] = e;
                }
            }
            2 => {
                if matches!(e, gl::SRC_COLOR | gl::ONE_MINUS_SRC_COLOR | gl::SRC_ALPHA | gl::ONE_MINUS_SRC_ALPHA) {
                    self.operand[0][i] = e;
                }
            }
            _ => {
                if matches!(e, gl::SRC_ALPHA | gl::ONE_MINUS_SRC_ALPHA) {
                    self.operand[1][i] = e;
                }
            }
        }
        true
    }
}

impl TexUnit {
    /// Any target enabled on this unit.
    pub fn any(&self) -> bool {
        self.enabled_1d || self.enabled_2d || self.enabled_3d || self.enabled_cube
    }

    /// The index of a texture target in [`TexUnit::bound`].
    pub fn target_index(target: GLenum) -> Option<usize> {
        match target {
            gl::TEXTURE_1D => Some(0),
            gl::TEXTURE_2D => Some(1),
            gl::TEXTURE_3D => Some(2),
            gl::TEXTURE_CUBE_MAP => Some(3),
            _ => None,
        }
    }

    /// Any texture coordinate generated on this unit.
    pub fn any_texgen(&self) -> bool {
        self.texgen.iter().any(|&g| g)
    }
}

/// Transform-related state (GL_TRANSFORM_BIT holds matrix mode and the normal enables).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Transform {
    pub matrix_mode: GLenum,
    pub normalize: bool,
    pub rescale_normal: bool,
    /// The enabled user clip planes, bit i for GL_CLIP_PLANE0 + i (in the transform and
    /// enable groups).
    pub clip_planes: u32,
}

/// A matrix stack with the specification's depth limit. Overflow and underflow are GL errors
/// that change nothing; the model does the same.
#[derive(Clone, Debug, PartialEq)]
pub struct MatrixStack {
    stack: Vec<Mat4>,
    max: usize,
}

impl MatrixStack {
    fn new(max: usize) -> Self {
        MatrixStack { stack: vec![Mat4::IDENTITY], max }
    }
    /// The current (top) matrix.
    pub fn top(&self) -> Mat4 {
        *self.stack.last().expect("stack never empty")
    }
    fn top_mut(&mut self) -> &mut Mat4 {
        self.stack.last_mut().expect("stack never empty")
    }
    /// Depth, 1 when nothing is pushed.
    pub fn depth(&self) -> usize {
        self.stack.len()
    }
    fn push(&mut self) -> bool {
        if self.stack.len() >= self.max {
            return false;
        }
        let t = self.top();
        self.stack.push(t);
        true
    }
    fn pop(&mut self) -> bool {
        if self.stack.len() <= 1 {
            return false;
        }
        self.stack.pop();
        true
    }
}

/// What glPushAttrib saved: the mask and a copy of the groups it names.
#[derive(Clone, Debug)]
struct SavedAttrib {
    mask: u32,
    lighting: Lighting,
    transform: Transform,
    units: Vec<TexUnit>,
    active_texture: usize,
    color: Vec4,
    normal: Vec3,
    texcoord: Vec4,
    shade_model: GLenum,
    polygon_mode: [GLenum; 2],
    cull_face: bool,
    cull_face_mode: GLenum,
    depth_test: bool,
    color_sum: bool,
    fog: bool,
    blend: bool,
    fog_mode: GLenum,
    fog_coord: bool,
}

/// Everything celgl tracks for one GL context.
#[derive(Clone, Debug)]
pub struct GlState {
    pub lighting: Lighting,
    pub transform: Transform,
    pub modelview: MatrixStack,
    pub projection: MatrixStack,
    pub texture_matrices: Vec<MatrixStack>,
    /// GL_COLOR's stack (imaging subset): tracked so it never aliases another.
    pub color_matrix: MatrixStack,
    pub units: Vec<TexUnit>,
    /// Index of the active texture unit (glActiveTexture - GL_TEXTURE0). It may be past the
    /// [`gl::MAX_TEXTURE_UNITS`] units the model keeps (a driver with more combined units, used by
    /// shaders only): the calls scoped to such a unit are not followed (the driver answers their
    /// queries), and celgl's draws put it back as the program had it.
    pub active_texture: usize,
    /// How many units glActiveTexture accepts (the larger of GL_MAX_TEXTURE_COORDS and
    /// GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS); GL rejects a unit past them. The shim sets it
    /// from the driver the first time a program selects a unit past the model's.
    pub unit_limit: usize,
    /// Whether the driver has NV_texture_env_combine4 (GL_COMBINE4_NV is GL_INVALID_ENUM
    /// without it). The shim asks the driver the first time a program sets that mode.
    pub combine4: bool,
    /// Absorbs the texture-matrix calls made while a unit past the model's is active (GL
    /// rejects them there: no fixed-function unit has that index); never read.
    beyond_matrix: MatrixStack,
    /// Highest texture unit the program has ever selected, plus one (0: none but unit 0 used).
    pub units_touched: usize,
    /// Bumped by every applied op that may change the immediate-mode plan or the variant
    /// ([`crate::ops::StateOp::may_change_plan`]) and by the shim's direct changes of what the
    /// plan reads ([`GlState::touch`]): a plan made at one serial holds while it is the same.
    pub serial: u64,
    /// Bumped by every glMaterial the model takes (`StateOp::Material`).
    pub material_serial: u64,
    pub color: Vec4,
    pub normal: Vec3,
    pub cull_face: bool,
    /// glCullFace's face.
    pub cull_face_mode: GLenum,
    /// GL_DEPTH_TEST enable (ink outlines need it: their hidden half is hidden by depth).
    pub depth_test: bool,
    /// GL_COLOR_SUM enable.
    pub color_sum: bool,
    attrib_stack: Vec<SavedAttrib>,
    /// Some(mode) between glNewList and glEndList.
    pub list_mode: Option<GLenum>,
    /// Bumped on every change that can change material colours (ramp cache key helper).
    pub color_epoch: u64,
    /// GL_FOG enable.
    pub fog: bool,
    /// GL_BLEND enable (not used for shading: for the census of what a program uses).
    pub blend: bool,
    /// GL_FOG_MODE (GL_EXP by default).
    pub fog_mode: GLenum,
    /// GL_FOG_COORD_SRC is GL_FOG_COORD (not the fragment depth).
    pub fog_coord: bool,
    /// The program object glUseProgram made current (0: fixed function).
    pub program: u32,
    /// glListBase.
    pub list_base: u32,
    /// The current texture coordinate of unit 0.
    pub texcoord: Vec4,
    /// glShadeModel.
    pub shade_model: GLenum,
    /// glPolygonMode of [front, back].
    pub polygon_mode: [GLenum; 2],
    /// glEnableClientState(GL_NORMAL_ARRAY): normals may come from an array, which the
    /// per-vertex CPU path cannot see.
    pub normal_array: bool,
}

impl GlState {
    /// Notes a change the plan may read made outside [`GlState::apply`] (the list mode, the
    /// normal array, a state replaced by a list's walk).
    pub fn touch(&mut self) {
        self.serial = self.serial.wrapping_add(1);
    }

    /// Whether a list or array draw seeing this state may be shaded by the toon program
    /// without its per-vertex robustness, as far as the state tells (the caller knows the
    /// draw's own normals): the current normal (which a draw without normals of its own
    /// takes) plain, the modelview plain, and every directional light (enabled or not: a
    /// display list may enable one) of a plain direction. See
    /// [`crate::toon::plain_modelview`]. (Immediate mode keeps the robust program: its
    /// normals arrive after the program is bound.)
    pub fn plain_normals(&self) -> bool {
        crate::toon::plain_direction(self.normal.to_array())
            && crate::toon::plain_modelview(&self.modelview.top())
            && self.plain_lights()
    }

    /// Whether every directional light (enabled or not) has a plain direction
    /// ([`crate::toon::plain_direction`] of its eye-space position), which the toon program
    /// may then normalize without its robust selects.
    pub fn plain_lights(&self) -> bool {
        self.lighting
            .lights
            .iter()
            .all(|l| l.position.w != 0.0 || crate::toon::plain_direction(l.position.truncate().to_array()))
    }
}

impl Default for GlState {
    fn default() -> Self {
        GlState {
            lighting: Lighting::default(),
            transform: Transform {
                matrix_mode: gl::MODELVIEW,
                normalize: false,
                rescale_normal: false,
                clip_planes: 0,
            },
            modelview: MatrixStack::new(gl::MAX_MODELVIEW_STACK_DEPTH),
            projection: MatrixStack::new(gl::MAX_PROJECTION_STACK_DEPTH),
            color_matrix: MatrixStack::new(gl::MAX_COLOR_STACK_DEPTH),
            texture_matrices: (0..gl::MAX_TEXTURE_UNITS)
                .map(|_| MatrixStack::new(gl::MAX_TEXTURE_STACK_DEPTH))
                .collect(),
            units: vec![TexUnit::default(); gl::MAX_TEXTURE_UNITS],
            active_texture: 0,
            unit_limit: gl::MAX_TEXTURE_UNITS,
            combine4: true,
            beyond_matrix: MatrixStack::new(gl::MAX_TEXTURE_STACK_DEPTH),
            units_touched: 1,
            serial: 0,
            material_serial: 0,
            color: Vec4::ONE,
            normal: Vec3::Z,
            cull_face: false,
            cull_face_mode: gl::BACK,
            depth_test: false,
            color_sum: false,
            attrib_stack: Vec::new(),
            list_mode: None,
            color_epoch: 0,
            fog: false,
            blend: false,
            fog_mode: gl::EXP,
            fog_coord: false,
            program: 0,
            list_base: 0,
            normal_array: false,
            texcoord: Vec4::new(0.0, 0.0, 0.0, 1.0),
            shade_model: gl::SMOOTH,
            polygon_mode: [gl::FILL; 2],
        }
    }
}

fn faces(face: GLenum) -> &'static [usize] {
    match face {
        gl::FRONT => &[0],
        gl::BACK => &[1],
        gl::FRONT_AND_BACK => &[0, 1],
        _ => &[],
    }
}

impl GlState {
    /// True while a list is compiled without being executed: state calls only go into the
    /// list, so the model must not apply them.
    pub fn compiling_only(&self) -> bool {
        self.list_mode == Some(gl::COMPILE)
    }

    /// The matrix stack glMatrixMode currently selects.
    pub fn current_stack(&mut self) -> &mut MatrixStack {
        match self.transform.matrix_mode {
            gl::PROJECTION => &mut self.projection,
            gl::TEXTURE => match self.texture_matrices.get_mut(self.active_texture) {
                Some(m) => m,
                None => &mut self.beyond_matrix,
            },
            gl::COLOR => &mut self.color_matrix,
            _ => &mut self.modelview,
        }
    }

    /// glEnable / glDisable. Returns whether the model knows the capability.
    pub fn set_enabled(&mut self, cap: GLenum, on: bool) -> bool {
        match cap {
            gl::LIGHTING => self.lighting.enabled = on,
            c if (gl::LIGHT0..gl::LIGHT0 + gl::MAX_LIGHTS as u32).contains(&c) => {
                self.lighting.lights[(c - gl::LIGHT0) as usize].enabled = on;
                self.color_epoch += 1;
            }
            gl::NORMALIZE => self.transform.normalize = on,
            gl::RESCALE_NORMAL => self.transform.rescale_normal = on,
            c if (gl::CLIP_PLANE0..gl::CLIP_PLANE0 + gl::CLIP_PLANES).contains(&c) => {
                let bit = 1 << (c - gl::CLIP_PLANE0);
                self.transform.clip_planes =
                    if on { self.transform.clip_planes | bit } else { self.transform.clip_planes & !bit };
            }
            gl::COLOR_MATERIAL => {
                self.lighting.color_material = on;
                if on {
                    self.track_color();
                }
            }
            gl::CULL_FACE => self.cull_face = on,
            gl::DEPTH_TEST => self.depth_test = on,
            gl::COLOR_SUM => self.color_sum = on,
            gl::FOG => self.fog = on,
            gl::BLEND => self.blend = on,
            c if (gl::TEXTURE_GEN_S..=gl::TEXTURE_GEN_Q).contains(&c) => {
                if let Some(u) = self.active_unit_mut() {
                    u.texgen[(c - gl::TEXTURE_GEN_S) as usize] = on
                }
            }
            gl::TEXTURE_1D => self.active_unit_mut().into_iter().for_each(|u| u.enabled_1d = on),
            gl::TEXTURE_2D => self.active_unit_mut().into_iter().for_each(|u| u.enabled_2d = on),
            gl::TEXTURE_3D => self.active_unit_mut().into_iter().for_each(|u| u.enabled_3d = on),
            gl::TEXTURE_CUBE_MAP => self.active_unit_mut().into_iter().for_each(|u| u.enabled_cube = on),
            _ => return false,
        }
        true
    }

    /// glActiveTexture(GL_TEXTUREi).
    /// A unit past [`GlState::unit_limit`] is GL_INVALID_ENUM and changes nothing; one past the
    /// model's units becomes active without counting as touched (fixed function has none there).
    pub fn active_texture(&mut self, unit: GLenum) {
        let i = unit.wrapping_sub(gl::TEXTURE0) as usize;
        if i < self.unit_limit {
            self.active_texture = i;
            if i < gl::MAX_TEXTURE_UNITS {
                self.units_touched = self.units_touched.max(i + 1);
            }
        }
    }

    /// The active unit's state, None while a unit past the model's is active.
    pub fn active_unit(&self) -> Option<&TexUnit> {
        self.units.get(self.active_texture)
    }

    fn active_unit_mut(&mut self) -> Option<&mut TexUnit> {
        self.units.get_mut(self.active_texture)
    }

    /// Notes that the program used unit `i` (glMultiTexCoord, glClientActiveTexture).
    pub fn touch_unit(&mut self, unit: GLenum) {
        let i = unit.wrapping_sub(gl::TEXTURE0) as usize;
        if i < gl::MAX_TEXTURE_UNITS {
            self.units_touched = self.units_touched.max(i + 1);
        }
    }

    /// glColor*: the current colour, tracked into the material under GL_COLOR_MATERIAL.
    pub fn set_color(&mut self, c: Vec4) {
        self.color = c;
        if self.lighting.color_material {
            self.track_color();
        }
    }

    fn track_color(&mut self) {
        let c = self.color;
        let mode = self.lighting.color_material_mode;
        for &f in faces(self.lighting.color_material_face) {
            let m = &mut self.lighting.materials[f];
            match mode {
                gl::AMBIENT => m.ambient = c,
                gl::DIFFUSE => m.diffuse = c,
                gl::SPECULAR => m.specular = c,
                gl::EMISSION => m.emission = c,
                gl::AMBIENT_AND_DIFFUSE => {
                    m.ambient = c;
                    m.diffuse = c;
                }
                _ => {}
            }
        }
        self.color_epoch += 1;
    }

    /// glColorMaterial(face, mode). Invalid enums are GL errors that change nothing.
    pub fn color_material(&mut self, face: GLenum, mode: GLenum) {
        if faces(face).is_empty() {
            return;
        }
        if ![gl::AMBIENT, gl::DIFFUSE, gl::SPECULAR, gl::EMISSION, gl::AMBIENT_AND_DIFFUSE].contains(&mode) {
            return;
        }
        self.lighting.color_material_face = face;
        self.lighting.color_material_mode = mode;
        if self.lighting.color_material {
            self.track_color();
        }
    }

    /// glMaterial{f,i}[v]. `v` holds 1 or 4 values as the parameter needs.
    /// While GL_COLOR_MATERIAL is on, the properties it tracks follow the current colour
    /// (spec 2.14.3): a glMaterial of one of them changes nothing, as Mesa ignores it
    /// (piglit's dlist-color-material), the others still change.
    pub fn material(&mut self, face: GLenum, pname: GLenum, v: &[f32]) {
        let v4 = || Vec4::new(v[0], v[1], v[2], v[3]);
        let l = &self.lighting;
        let tracked_faces = if l.color_material { faces(l.color_material_face) } else { &[] };
        let cm = l.color_material_mode;
        for &f in faces(face) {
            let tracked = tracked_faces.contains(&f);
            let (amb, dif) = (
                !(tracked && matches!(cm, gl::AMBIENT | gl::AMBIENT_AND_DIFFUSE)),
                !(tracked && matches!(cm, gl::DIFFUSE | gl::AMBIENT_AND_DIFFUSE)),
            );
            let m = &mut self.lighting.materials[f];
            match pname {
                gl::AMBIENT if v.len() >= 4 && amb => m.ambient = v4(),
                gl::DIFFUSE if v.len() >= 4 && dif => m.diffuse = v4(),
                gl::SPECULAR if v.len() >= 4 && !(tracked && cm == gl::SPECULAR) => m.specular = v4(),
                gl::EMISSION if v.len() >= 4 && !(tracked && cm == gl::EMISSION) => m.emission = v4(),
                gl::AMBIENT_AND_DIFFUSE if v.len() >= 4 => {
                    if amb {
                        m.ambient = v4();
                    }
                    if dif {
                        m.diffuse = v4();
                    }
                }
                gl::SHININESS if !v.is_empty() && (0.0..=128.0).contains(&v[0]) => m.shininess = v[0],
                _ => {}
            }
        }
        self.color_epoch += 1;
    }

    /// glLight{f,i}[v]. Positions and spot directions are taken to eye space by the current
    /// modelview, as the specification says.
    pub fn light(&mut self, light: GLenum, pname: GLenum, v: &[f32]) {
        let i = light.wrapping_sub(gl::LIGHT0) as usize;
        if i >= gl::MAX_LIGHTS || v.is_empty() {
            return;
        }
        let mv = self.modelview.top();
        let l = &mut self.lighting.lights[i];
        let v4 = || {
            if v.len() >= 4 {
                Some(Vec4::new(v[0], v[1], v[2], v[3]))
            } else {
                None
            }
        };
        match pname {
            gl::AMBIENT => l.ambient = v4().unwrap_or(l.ambient),
            gl::DIFFUSE => l.diffuse = v4().unwrap_or(l.diffuse),
            gl::SPECULAR => l.specular = v4().unwrap_or(l.specular),
            gl::POSITION => {
                if let Some(p) = v4() {
                    l.position = mv * p
                }
            }
            gl::SPOT_DIRECTION if v.len() >= 3 => {
                l.spot_direction = Mat3::from_mat4(mv) * Vec3::new(v[0], v[1], v[2]);
            }
            gl::SPOT_EXPONENT if (0.0..=128.0).contains(&v[0]) => l.spot_exponent = v[0],
            gl::SPOT_CUTOFF if (0.0..=90.0).contains(&v[0]) || v[0] == 180.0 => l.spot_cutoff = v[0],
            gl::CONSTANT_ATTENUATION if v[0] >= 0.0 => l.attenuation[0] = v[0],
            gl::LINEAR_ATTENUATION if v[0] >= 0.0 => l.attenuation[1] = v[0],
            gl::QUADRATIC_ATTENUATION if v[0] >= 0.0 => l.attenuation[2] = v[0],
            _ => {}
        }
        self.color_epoch += 1;
    }

    /// glLightModel{f,i}[v].
    pub fn light_model(&mut self, pname: GLenum, v: &[f32]) {
        if v.is_empty() {
            return;
        }
        let m = &mut self.lighting.model;
        match pname {
            gl::LIGHT_MODEL_AMBIENT if v.len() >= 4 => m.ambient = Vec4::new(v[0], v[1], v[2], v[3]),
            gl::LIGHT_MODEL_TWO_SIDE => m.two_side = v[0] != 0.0,
            gl::LIGHT_MODEL_LOCAL_VIEWER => m.local_viewer = v[0] != 0.0,
            gl::LIGHT_MODEL_COLOR_CONTROL => m.separate_specular = v[0] as u32 == gl::SEPARATE_SPECULAR_COLOR,
            _ => {}
        }
        self.color_epoch += 1;
    }

    /// glMatrixMode.
    pub fn matrix_mode(&mut self, mode: GLenum) {
        if [gl::MODELVIEW, gl::PROJECTION, gl::TEXTURE, gl::COLOR].contains(&mode) {
            self.transform.matrix_mode = mode;
        }
    }

    /// glLoadIdentity / glLoadMatrix.
    pub fn load_matrix(&mut self, m: Mat4) {
        *self.current_stack().top_mut() = m;
    }

    /// glMultMatrix and everything built on it (rotate, translate, scale, frustum, ortho):
    /// the current matrix is post-multiplied, C = C * M.
    pub fn mult_matrix(&mut self, m: Mat4) {
        let top = self.current_stack().top_mut();
        *top *= m;
    }

    /// glPushMatrix. False on overflow (GL_STACK_OVERFLOW, nothing changes).
    pub fn push_matrix(&mut self) -> bool {
        self.current_stack().push()
    }

    /// glPopMatrix. False on underflow.
    pub fn pop_matrix(&mut self) -> bool {
        self.current_stack().pop()
    }

    /// glPushAttrib: saves the groups celgl models (lighting, enable, texture, transform,
    /// current). False on overflow.
    pub fn push_attrib(&mut self, mask: u32) -> bool {
        if self.attrib_stack.len() >= gl::MAX_ATTRIB_STACK_DEPTH {
            return false;
        }
        self.attrib_stack.push(SavedAttrib {
            mask,
            lighting: self.lighting.clone(),
            transform: self.transform,
            units: self.units.clone(),
            active_texture: self.active_texture,
            color: self.color,
            normal: self.normal,
            texcoord: self.texcoord,
            shade_model: self.shade_model,
            polygon_mode: self.polygon_mode,
            cull_face: self.cull_face,
            cull_face_mode: self.cull_face_mode,
            depth_test: self.depth_test,
            color_sum: self.color_sum,
            fog: self.fog,
            blend: self.blend,
            fog_mode: self.fog_mode,
            fog_coord: self.fog_coord,
        });
        true
    }

    /// glPopAttrib: restores exactly the groups the matching push named. False on underflow.
    pub fn pop_attrib(&mut self) -> bool {
        let Some(s) = self.attrib_stack.pop() else {
            return false;
        };
        let m = s.mask;
        if m & gl::LIGHTING_BIT != 0 {
            // The material may change with it.
            self.material_serial = self.material_serial.wrapping_add(1);
            self.lighting = s.lighting.clone();
        } else if m & gl::ENABLE_BIT != 0 {
            // The enable group holds the lighting enables but not the light parameters.
            self.lighting.enabled = s.lighting.enabled;
            self.lighting.color_material = s.lighting.color_material;
            for (l, sl) in self.lighting.lights.iter_mut().zip(s.lighting.lights.iter()) {
                l.enabled = sl.enabled;
            }
        }
        if m & (gl::ENABLE_BIT | gl::TRANSFORM_BIT) != 0 {
            self.transform.normalize = s.transform.normalize;
            self.transform.rescale_normal = s.transform.rescale_normal;
            self.transform.clip_planes = s.transform.clip_planes;
        }
        if m & gl::TRANSFORM_BIT != 0 {
            self.transform.matrix_mode = s.transform.matrix_mode;
        }
        if m & (gl::ENABLE_BIT | gl::TEXTURE_BIT) != 0 {
            let bound: Vec<[u32; 4]> = self.units.iter().map(|u| u.bound).collect();
            let now: Vec<(GLenum, TexCombine)> = self.units.iter().map(|u| (u.env_mode, u.combine)).collect();
            self.units = s.units.clone();
            if m & gl::TEXTURE_BIT == 0 {
                // The enable group holds no bindings and no environments.
                self.units.iter_mut().zip(bound).zip(now).for_each(|((u, b), (mode, combine))| {
                    u.bound = b;
                    u.env_mode = mode;
                    u.combine = combine;
                });
            }
        }
        if m & (gl::ENABLE_BIT | gl::DEPTH_BUFFER_BIT) != 0 {
            self.depth_test = s.depth_test;
        }
        if m & (gl::ENABLE_BIT | gl::COLOR_BUFFER_BIT) != 0 {
            self.blend = s.blend;
        }
        if m & gl::ENABLE_BIT != 0 {
            self.cull_face = s.cull_face;
            self.color_sum = s.color_sum;
            self.fog = s.fog;
        }
        if m & gl::POLYGON_BIT != 0 {
            self.cull_face = s.cull_face;
            self.cull_face_mode = s.cull_face_mode;
        }
        if m & gl::FOG_BIT != 0 {
            self.color_sum = s.color_sum;
            self.fog = s.fog;
            self.fog_mode = s.fog_mode;
            self.fog_coord = s.fog_coord;
        }
        if m & gl::TEXTURE_BIT != 0 {
            self.active_texture = s.active_texture;
        }
        if m & gl::CURRENT_BIT != 0 {
            self.color = s.color;
            self.normal = s.normal;
            self.texcoord = s.texcoord;
        }
        if m & gl::LIGHTING_BIT != 0 {
            self.shade_model = s.shade_model;
        }
        if m & gl::POLYGON_BIT != 0 {
            self.polygon_mode = s.polygon_mode;
        }
        self.color_epoch += 1;
        true
    }

    /// glFog with GL_FOG_MODE or GL_FOG_COORD_SRC (other parameters live in the driver).
    pub fn fog_param(&mut self, pname: GLenum, v: f32) {
        match pname {
            gl::FOG_MODE if [gl::LINEAR, gl::EXP, gl::EXP2].contains(&(v as GLenum)) => self.fog_mode = v as GLenum,
            // GL rejects any other source (the fog coordinate stays as it was).
            gl::FOG_COORD_SRC if [gl::FOG_COORD, gl::FRAGMENT_DEPTH].contains(&(v as GLenum)) => {
                self.fog_coord = v as GLenum == gl::FOG_COORD
            }
            _ => {}
        }
    }

    /// glTexGen(coord, GL_TEXTURE_GEN_MODE, mode) on the active unit.
    pub fn texgen_mode(&mut self, coord: GLenum, mode: GLenum) {
        let i = coord.wrapping_sub(gl::S) as usize;
        if i < 4 {
            if let Some(u) = self.active_unit_mut() {
                u.texgen_mode[i] = mode;
            }
        }
    }

    /// glBindTexture on the active unit (unknown targets are GL errors and change nothing).
    pub fn bind_texture(&mut self, target: GLenum, name: u32) {
        if let Some(i) = TexUnit::target_index(target) {
            if let Some(u) = self.active_unit_mut() {
                u.bound[i] = name;
            }
        }
    }

    /// glDeleteTextures: a deleted name bound on any unit reverts to 0 there (GL 2.1 3.8.12).
    pub fn textures_deleted(&mut self, names: &[u32]) {
        for u in self.units.iter_mut() {
            for b in u.bound.iter_mut() {
                if *b != 0 && names.contains(b) {
                    *b = 0;
                }
            }
        }
    }

    /// glTexEnv(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, mode) on the active unit.
    /// A mode GL rejects leaves the environment as it was (GL_REPLACE_EXT is GL_REPLACE).
    pub fn tex_env_mode(&mut self, mode: GLenum) {
        const REPLACE_EXT: GLenum = 0x8062;
        let mode = if mode == REPLACE_EXT { gl::REPLACE } else { mode };
        if matches!(mode, gl::MODULATE | gl::REPLACE | gl::DECAL | gl::ADD | gl::BLEND | gl::COMBINE)
            || (mode == gl::COMBINE4_NV && self.combine4)
        {
            if let Some(u) = self.active_unit_mut() {
                u.env_mode = mode;
            }
        }
    }

    /// glTexEnv(GL_TEXTURE_ENV, pname, v) of a GL_COMBINE parameter on the active unit.
    pub fn tex_combine(&mut self, pname: GLenum, v: f32) {
        if let Some(u) = self.active_unit_mut() {
            u.combine.set(pname, v);
        }
    }

    /// glPolygonMode.
    pub fn polygon_mode(&mut self, face: GLenum, mode: GLenum) {
        if [gl::POINT_MODE, gl::LINE_MODE, gl::FILL].contains(&mode) {
            for &f in faces(face) {
                self.polygon_mode[f] = mode;
            }
        }
    }

    /// glShadeModel.
    pub fn shade_model(&mut self, mode: GLenum) {
        if mode == gl::SMOOTH || mode == gl::FLAT {
            self.shade_model = mode;
        }
    }

    /// glCullFace.
    pub fn cull_face(&mut self, mode: GLenum) {
        if [gl::FRONT, gl::BACK, gl::FRONT_AND_BACK].contains(&mode) {
            self.cull_face_mode = mode;
        }
    }

    /// Depth of the attribute stack.
    pub fn attrib_depth(&self) -> usize {
        self.attrib_stack.len()
    }
}

/// glRotate's matrix (spec 2.11.2): angle in degrees about (x, y, z), normalised; a zero axis
/// gives the identity.
pub fn rotation(angle_deg: f32, x: f32, y: f32, z: f32) -> Mat4 {
    let axis = Vec3::new(x, y, z);
    let len = axis.length();
    if !(len > 0.0) || !len.is_finite() || !angle_deg.is_finite() {
        return Mat4::IDENTITY;
    }
    Mat4::from_axis_angle(axis / len, angle_deg.to_radians())
}

/// glFrustum's matrix.
pub fn frustum(l: f64, r: f64, b: f64, t: f64, n: f64, f: f64) -> Mat4 {
    let m = [
        2.0 * n / (r - l),
        0.0,
        0.0,
        0.0,
        0.0,
        2.0 * n / (t - b),
        0.0,
        0.0,
        (r + l) / (r - l),
        (t + b) / (t - b),
        -(f + n) / (f - n),
        -1.0,
        0.0,
        0.0,
        -2.0 * f * n / (f - n),
        0.0,
    ];
    Mat4::from_cols_array(&m.map(|v| v as f32))
}

/// glOrtho's matrix.
pub fn ortho(l: f64, r: f64, b: f64, t: f64, n: f64, f: f64) -> Mat4 {
    let m = [
        2.0 / (r - l),
        0.0,
        0.0,
        0.0,
        0.0,
        2.0 / (t - b),
        0.0,
        0.0,
        0.0,
        0.0,
        -2.0 / (f - n),
        0.0,
        -(r + l) / (r - l),
        -(t + b) / (t - b),
        -(f + n) / (f - n),
        1.0,
    ];
    Mat4::from_cols_array(&m.map(|v| v as f32))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec4, b: Vec4) -> bool {
        (a - b).abs().max_element() < 1e-5
    }

    #[test]
    fn blend_is_saved_by_the_enable_and_colour_buffer_groups_only() {
        for (mask, kept) in [(gl::ENABLE_BIT, true), (gl::COLOR_BUFFER_BIT, true), (gl::LIGHTING_BIT, false)] {
            let mut s = GlState::default();
            s.set_enabled(gl::BLEND, true);
            s.push_attrib(mask);
            s.set_enabled(gl::BLEND, false);
            s.pop_attrib();
            assert_eq!(s.blend, kept, "mask {mask:#x}");
        }
    }

    #[test]
    fn defaults_follow_the_spec() {
        let s = GlState::default();
        assert_eq!(s.lighting.lights[0].diffuse, Vec4::ONE);
        assert_eq!(s.lighting.lights[1].diffuse, Vec4::new(0.0, 0.0, 0.0, 1.0));
        assert_eq!(s.lighting.lights[0].position, Vec4::new(0.0, 0.0, 1.0, 0.0));
        assert_eq!(s.lighting.materials[0].ambient, Vec4::new(0.2, 0.2, 0.2, 1.0));
        assert_eq!(s.lighting.materials[1].diffuse, Vec4::new(0.8, 0.8, 0.8, 1.0));
        assert_eq!(s.lighting.model.ambient, Vec4::new(0.2, 0.2, 0.2, 1.0));
        assert_eq!(s.lighting.color_material_mode, gl::AMBIENT_AND_DIFFUSE);
        assert_eq!(s.transform.matrix_mode, gl::MODELVIEW);
    }

    #[test]
    fn light_position_uses_modelview_at_call_time() {
        let mut s = GlState::default();
        s.mult_matrix(Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0)));
        s.light(gl::LIGHT0, gl::POSITION, &[0.0, 0.0, 0.0, 1.0]);
        s.light(gl::LIGHT0 + 1, gl::POSITION, &[0.0, 0.0, 1.0, 0.0]);
        // Later changes to the modelview do not move the light.
        s.load_matrix(Mat4::IDENTITY);
        assert!(close(s.lighting.lights[0].position, Vec4::new(1.0, 2.0, 3.0, 1.0)));
        // Directions ignore translation.
        assert!(close(s.lighting.lights[1].position, Vec4::new(0.0, 0.0, 1.0, 0.0)));
    }

    #[test]
    fn spot_direction_uses_upper_3x3() {
        let mut s = GlState::default();
        s.mult_matrix(rotation(90.0, 0.0, 0.0, 1.0) * Mat4::from_translation(Vec3::splat(5.0)));
        s.light(gl::LIGHT0, gl::SPOT_DIRECTION, &[1.0, 0.0, 0.0]);
        assert!((s.lighting.lights[0].spot_direction - Vec3::Y).length() < 1e-6);
        s.light(gl::LIGHT0, gl::SPOT_CUTOFF, &[120.0]); // invalid: ignored
        assert_eq!(s.lighting.lights[0].spot_cutoff, 180.0);
        s.light(gl::LIGHT0, gl::SPOT_CUTOFF, &[30.0]);
        assert_eq!(s.lighting.lights[0].spot_cutoff, 30.0);
    }

    #[test]
    fn matrix_ops_post_multiply_and_stacks_limit() {
        let mut s = GlState::default();
        s.mult_matrix(Mat4::from_translation(Vec3::X));
        s.mult_matrix(Mat4::from_scale(Vec3::splat(2.0)));
        let p = s.modelview.top() * Vec4::new(1.0, 0.0, 0.0, 1.0);
        assert!(close(p, Vec4::new(3.0, 0.0, 0.0, 1.0)));
        assert!(!s.pop_matrix(), "underflow changes nothing");
        for _ in 1..gl::MAX_MODELVIEW_STACK_DEPTH {
            assert!(s.push_matrix());
        }
        assert!(!s.push_matrix(), "overflow");
        s.matrix_mode(gl::PROJECTION);
        s.load_matrix(ortho(-1.0, 1.0, -1.0, 1.0, -1.0, 1.0));
        assert_eq!(s.modelview.depth(), gl::MAX_MODELVIEW_STACK_DEPTH);
        assert_eq!(s.projection.top().z_axis.z, -1.0);
        s.matrix_mode(0x1234); // invalid enum: no change
        assert_eq!(s.transform.matrix_mode, gl::PROJECTION);
    }

    #[test]
    fn color_material_tracks_every_mode() {
        for (mode, check) in [
            (gl::AMBIENT, 0usize),
            (gl::DIFFUSE, 1),
            (gl::SPECULAR, 2),
            (gl::EMISSION, 3),
            (gl::AMBIENT_AND_DIFFUSE, 4),
        ] {
            let mut s = GlState::default();
            s.color_material(gl::FRONT, mode);
            s.set_color(Vec4::new(0.1, 0.2, 0.3, 0.4)); // not enabled: no tracking
            assert_eq!(s.lighting.materials[0], Material::default());
            s.set_enabled(gl::COLOR_MATERIAL, true); // enabling tracks the current colour at once
            let c = Vec4::new(0.1, 0.2, 0.3, 0.4);
            let m = s.lighting.materials[0];
            let got = match check {
                0 => m.ambient,
                1 => m.diffuse,
                2 => m.specular,
                3 => m.emission,
                _ => {
                    assert_eq!(m.ambient, c);
                    m.diffuse
                }
            };
            assert_eq!(got, c, "mode {mode:#x}");
            assert_eq!(s.lighting.materials[1], Material::default(), "back untouched");
        }
    }

    #[test]
    fn a_material_of_a_tracked_property_changes_nothing_while_colour_material_is_on() {
        let red = [1.0, 0.0, 0.0, 1.0];
        let mut s = GlState::default();
        s.color_material(gl::FRONT, gl::DIFFUSE);
        s.set_enabled(gl::COLOR_MATERIAL, true);
        s.set_color(Vec4::new(0.0, 1.0, 0.0, 1.0));
        s.material(gl::FRONT_AND_BACK, gl::AMBIENT_AND_DIFFUSE, &red);
        let [front, back] = &s.lighting.materials;
        assert_eq!(front.diffuse, Vec4::new(0.0, 1.0, 0.0, 1.0), "tracked: follows the colour");
        assert_eq!(front.ambient, Vec4::from_array(red), "untracked property changes");
        assert_eq!(back.diffuse, Vec4::from_array(red), "untracked face changes");
        s.set_enabled(gl::COLOR_MATERIAL, false);
        s.material(gl::FRONT, gl::DIFFUSE, &red);
        assert_eq!(s.lighting.materials[0].diffuse, Vec4::from_array(red), "colour material off");
    }

    #[test]
    fn push_pop_attrib_restores_named_groups_only() {
        let mut s = GlState::default();
        s.push_attrib(gl::ENABLE_BIT);
        s.set_enabled(gl::LIGHTING, true);
        s.set_enabled(gl::LIGHT0 + 3, true);
        s.material(gl::FRONT, gl::DIFFUSE, &[1.0, 0.0, 0.0, 1.0]);
        s.set_enabled(gl::NORMALIZE, true);
        assert!(s.pop_attrib());
        assert!(!s.lighting.enabled && !s.lighting.lights[3].enabled && !s.transform.normalize);
        // ENABLE_BIT does not hold materials.
        assert_eq!(s.lighting.materials[0].diffuse, Vec4::new(1.0, 0.0, 0.0, 1.0));

        s.push_attrib(gl::LIGHTING_BIT);
        s.material(gl::FRONT, gl::DIFFUSE, &[0.0, 1.0, 0.0, 1.0]);
        s.light(gl::LIGHT0, gl::DIFFUSE, &[0.5, 0.5, 0.5, 1.0]);
        s.set_enabled(gl::LIGHTING, true);
        s.set_enabled(gl::NORMALIZE, true);
        assert!(s.pop_attrib());
        assert_eq!(s.lighting.materials[0].diffuse, Vec4::new(1.0, 0.0, 0.0, 1.0));
        assert_eq!(s.lighting.lights[0].diffuse, Vec4::ONE);
        assert!(!s.lighting.enabled);
        assert!(s.transform.normalize, "LIGHTING_BIT does not hold NORMALIZE");
        assert!(!s.pop_attrib(), "underflow");

        s.push_attrib(gl::TRANSFORM_BIT | gl::TEXTURE_BIT | gl::CURRENT_BIT);
        s.matrix_mode(gl::PROJECTION);
        s.active_texture(gl::TEXTURE0 + 2);
        s.set_enabled(gl::TEXTURE_2D, true);
        s.set_color(Vec4::ZERO);
        s.pop_attrib();
        assert_eq!(s.transform.matrix_mode, gl::MODELVIEW);
        assert_eq!(s.active_texture, 0);
        assert!(!s.units[2].enabled_2d);
        assert_eq!(s.color, Vec4::ONE);
        assert_eq!(s.units_touched, 3, "the program used unit 2 once: never pick it");
    }

    #[test]
    fn attrib_stack_limit() {
        let mut s = GlState::default();
        for _ in 0..gl::MAX_ATTRIB_STACK_DEPTH {
            assert!(s.push_attrib(gl::ALL_ATTRIB_BITS));
        }
        assert!(!s.push_attrib(gl::ALL_ATTRIB_BITS));
        assert_eq!(s.attrib_depth(), gl::MAX_ATTRIB_STACK_DEPTH);
    }

    #[test]
    fn invalid_material_values_are_ignored() {
        let mut s = GlState::default();
        s.material(gl::FRONT, gl::SHININESS, &[200.0]);
        assert_eq!(s.lighting.materials[0].shininess, 0.0);
        s.material(0x9999, gl::DIFFUSE, &[1.0, 1.0, 1.0, 1.0]);
        assert_eq!(s.lighting.materials, [Material::default(); 2]);
    }

    #[test]
    fn frustum_and_ortho_match_the_spec() {
        let o = ortho(-2.0, 2.0, -1.0, 1.0, 1.0, 3.0);
        let p = o * Vec4::new(2.0, 1.0, -3.0, 1.0);
        assert!(close(p, Vec4::new(1.0, 1.0, 1.0, 1.0)));
        let f = frustum(-1.0, 1.0, -1.0, 1.0, 1.0, 10.0);
        let p = f * Vec4::new(1.0, 1.0, -1.0, 1.0);
        assert!(close(p / p.w, Vec4::new(1.0, 1.0, -1.0, 1.0)));
    }

    #[test]
    fn a_unit_past_the_models_is_active_but_not_followed_and_one_past_the_limit_is_rejected() {
        let mut s = GlState { unit_limit: 96, ..GlState::default() };
        s.active_texture(gl::TEXTURE0 + 1);
        s.active_texture(gl::TEXTURE0 + 40);
        assert_eq!(s.active_texture, 40);
        assert_eq!(s.units_touched, 2, "no fixed-function unit 40: never counted");
        s.set_enabled(gl::TEXTURE_2D, true);
        s.bind_texture(gl::TEXTURE_2D, 7);
        s.tex_env_mode(gl::ADD);
        s.matrix_mode(gl::TEXTURE);
        s.load_matrix(Mat4::from_scale(Vec3::splat(2.0)));
        assert!(s.units.iter().all(|u| !u.enabled_2d && u.bound == TexUnit::default().bound && u.env_mode == 0));
        assert!(s.texture_matrices.iter().all(|m| m.top() == Mat4::IDENTITY));
        assert!(s.active_unit().is_none());
        s.active_texture(gl::TEXTURE0 + 96); // GL_INVALID_ENUM
        assert_eq!(s.active_texture, 40);
        s.active_texture(gl::TEXTURE0 + 95);
        assert_eq!(s.active_texture, 95);
    }
}
