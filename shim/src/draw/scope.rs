//! GL state changed for a draw and put back by scopes: each guard changes the state in its
//! constructor and restores what the program had in `Drop`, so no path can change a piece of
//! state and forget to put it back (after apitrace's FakeUnpackScope and glutin's
//! MakeCurrentGuard). Guards that live across hook calls (a primitive from glBegin to glEnd)
//! are stored with the primitive; a context that goes away with a primitive in progress
//! forgets them instead of touching a context that may be gone (see `Draw::forget`).
//!
//! The current colour, normal and texture coordinate are not in a guard: they are put back
//! from the model at the end of the draw (the program may set them inside the primitive).

use crate::real::call;
use celgl::gl as e;
use celgl::state::GlState;

/// Another texture unit selected; the program's active unit selected again on drop.
pub struct ActiveUnit {
    back: u32,
}

impl ActiveUnit {
    /// Selects `unit` (an index) until dropped; `st` says which unit the program had active.
    pub fn select(unit: u32, st: &GlState) -> ActiveUnit {
        call!(glActiveTexture(e::TEXTURE0 + unit));
        ActiveUnit { back: st.active_texture as u32 }
    }
}

/// Texture 0 bound to a target of the active unit; the program's texture bound again on drop.
pub struct BoundTexture {
    target: u32,
    back: u32,
}

impl BoundTexture {
    /// Binds texture 0 to `target` until dropped; `back` is the name bound now.
    pub fn zero(target: u32, back: u32) -> BoundTexture {
        call!(glBindTexture(target, 0));
        BoundTexture { target, back }
    }
}

impl Drop for BoundTexture {
    fn drop(&mut self) {
        call!(glBindTexture(self.target, self.back));
    }
}

impl Drop for ActiveUnit {
    fn drop(&mut self) {
        call!(glActiveTexture(e::TEXTURE0 + self.back));
    }
}

/// A capability switched off; switched on again on drop when the program had it on.
struct CapOff {
    cap: u32,
    was_on: bool,
}

impl CapOff {
    /// Switches `cap` off: always, or (`always` false) only when the program has it on.
    fn new(cap: u32, was_on: bool, always: bool) -> CapOff {
        if was_on || always {
            call!(glDisable(cap));
        }
        CapOff { cap, was_on }
    }
}

impl Drop for CapOff {
    fn drop(&mut self) {
        if self.was_on {
            call!(glEnable(self.cap));
        }
    }
}

/// Lighting switched off; switched on again on drop when the program had it on.
pub struct LightingOff {
    _cap: CapOff,
}

impl LightingOff {
    /// Switches fixed-function lighting off (whatever the model says: the driver's is what
    /// must be off for the draw).
    pub fn new(st: &GlState) -> LightingOff {
        LightingOff { _cap: CapOff::new(e::LIGHTING, st.lighting.enabled, true) }
    }
}

/// GL_COLOR_MATERIAL switched off while the program has it on, so that celgl's own colour
/// calls (the CPU ramp's white or band weights, the split batch's colours) do not reach the
/// program's material through it; on again on drop (GL then applies the current colour to the
/// material, which the caller sets back to the program's right after).
pub struct ColorMaterialOff {
    _cap: CapOff,
}

impl ColorMaterialOff {
    pub fn new(st: &GlState) -> ColorMaterialOff {
        ColorMaterialOff { _cap: CapOff::new(e::COLOR_MATERIAL, st.lighting.color_material, false) }
    }
}

/// Flat shading while the program's is smooth (when `wanted`).
pub struct FlatShading {
    active: bool,
}

impl FlatShading {
    /// Flat shading if `wanted` and the program's model is smooth.
    pub fn new(wanted: bool, st: &GlState) -> FlatShading {
        let active = wanted && st.shade_model == e::SMOOTH;
        if active {
            call!(glShadeModel(e::FLAT));
        }
        FlatShading { active }
    }
}

impl Drop for FlatShading {
    fn drop(&mut self) {
        if self.active {
            call!(glShadeModel(e::SMOOTH));
        }
    }
}

/// Face culling changed for drawing one face at a time; the program's enable and face back
/// on drop.
pub struct Culling {
    enabled: bool,
    mode: u32,
}

impl Culling {
    /// Enables culling (the faces are chosen with [`Culling::cull`]).
    pub fn new(st: &GlState) -> Culling {
        call!(glEnable(e::CULL_FACE));
        Culling { enabled: st.cull_face, mode: st.cull_face_mode }
    }

    /// Culls `face`.
    pub fn cull(&self, face: u32) {
        call!(glCullFace(face));
    }
}

impl Drop for Culling {
    fn drop(&mut self) {
        if !self.enabled {
            call!(glDisable(e::CULL_FACE));
        }
        call!(glCullFace(self.mode));
    }
}

/// Whether the program culls `face` itself (then celgl draws nothing for it).
pub fn program_culls(st: &GlState, face: u32) -> bool {
    st.cull_face && (st.cull_face_mode == face || st.cull_face_mode == e::FRONT_AND_BACK)
}

/// One client array's pointer as the program set it.
struct Pointer {
    size: i32,
    ty: i32,
    stride: i32,
    ptr: *mut std::ffi::c_void,
    buffer: i32,
}

impl Pointer {
    /// Reads an array's size, type, stride, pointer and buffer, given those five queries.
    fn query([size, ty, stride, ptr, buffer]: [u32; 5]) -> Pointer {
        let mut p = Pointer { size: 4, ty: 0, stride: 0, ptr: std::ptr::null_mut(), buffer: 0 };
        call!(glGetIntegerv(size, &mut p.size));
        call!(glGetIntegerv(ty, &mut p.ty));
        call!(glGetIntegerv(stride, &mut p.stride));
        call!(glGetPointerv(ptr, &mut p.ptr));
        call!(glGetIntegerv(buffer, &mut p.buffer));
        p
    }
}

/// The client vertex-array state celgl's own array draw changes, read from the driver and put
/// back on drop. Saved by queries, not glPushClientAttrib, so a program whose client-attribute
/// stack is full (or that counts on its depth) is not disturbed. celgl's draw uses the vertex,
/// colour and unit-0 texture coordinate arrays with lighting off and textures on unit 0 only,
/// so the other arrays either cannot affect it (normals, colour index, edge flags, other
/// units' coordinates) or are disabled for it (fog coordinate, secondary colour).
pub struct ClientArrays {
    array_buffer: i32,
    client_unit: i32,
    enabled: [bool; 5],
    vertex: Pointer,
    color: Pointer,
    texcoord: Pointer,
}

/// The arrays whose enables celgl changes: vertex, colour, texture coordinate (unit 0), fog
/// coordinate, secondary colour.
const CHANGED_ARRAYS: [u32; 5] =
    [e::VERTEX_ARRAY, e::COLOR_ARRAY, e::TEXTURE_COORD_ARRAY, e::FOG_COORD_ARRAY, e::SECONDARY_COLOR_ARRAY];

impl ClientArrays {
    /// Saves the client state celgl's draw changes, and selects client unit 0.
    pub fn save() -> ClientArrays {
        let mut array_buffer = 0;
        let mut client_unit = e::TEXTURE0 as i32;
        call!(glGetIntegerv(e::ARRAY_BUFFER_BINDING, &mut array_buffer));
        call!(glGetIntegerv(e::CLIENT_ACTIVE_TEXTURE, &mut client_unit));
        if client_unit != e::TEXTURE0 as i32 {
            call!(glClientActiveTexture(e::TEXTURE0));
        }
        let enabled = CHANGED_ARRAYS.map(|a| {
            let mut on = 0u8;
            call!(glGetBooleanv(a, &mut on));
            on != 0
        });
        ClientArrays {
            array_buffer,
            client_unit,
            enabled,
            vertex: Pointer::query([
                e::VERTEX_ARRAY_SIZE,
                e::VERTEX_ARRAY_TYPE,
                e::VERTEX_ARRAY_STRIDE,
                e::VERTEX_ARRAY_POINTER,
                e::VERTEX_ARRAY_BUFFER_BINDING,
            ]),
            color: Pointer::query([
                e::COLOR_ARRAY_SIZE,
                e::COLOR_ARRAY_TYPE,
                e::COLOR_ARRAY_STRIDE,
                e::COLOR_ARRAY_POINTER,
                e::COLOR_ARRAY_BUFFER_BINDING,
            ]),
            texcoord: Pointer::query([
                e::TEXTURE_COORD_ARRAY_SIZE,
                e::TEXTURE_COORD_ARRAY_TYPE,
                e::TEXTURE_COORD_ARRAY_STRIDE,
                e::TEXTURE_COORD_ARRAY_POINTER,
                e::TEXTURE_COORD_ARRAY_BUFFER_BINDING,
            ]),
        }
    }
}

impl Drop for ClientArrays {
    fn drop(&mut self) {
        let set = |p: &Pointer, f: fn(&Pointer)| {
            call!(glBindBuffer(e::ARRAY_BUFFER, p.buffer as u32));
            f(p);
        };
        set(&self.vertex, |p| call!(glVertexPointer(p.size, p.ty as u32, p.stride, p.ptr)));
        set(&self.color, |p| call!(glColorPointer(p.size, p.ty as u32, p.stride, p.ptr)));
        set(&self.texcoord, |p| call!(glTexCoordPointer(p.size, p.ty as u32, p.stride, p.ptr)));
        call!(glBindBuffer(e::ARRAY_BUFFER, self.array_buffer as u32));
        for (&a, &on) in CHANGED_ARRAYS.iter().zip(self.enabled.iter()) {
            if on {
                call!(glEnableClientState(a));
            } else {
                call!(glDisableClientState(a));
            }
        }
        if self.client_unit != e::TEXTURE0 as i32 {
            call!(glClientActiveTexture(self.client_unit as u32));
        }
    }
}

/// The weight ramp bound on the ramp unit for a program draw; unbound on drop (the program
/// never selected that unit, so its binding there is the default).
pub struct RampBound {
    unit: u32,
    back: u32,
}

impl RampBound {
    /// Binds `tex` on `unit` (made by `tex` while the unit is active).
    pub fn new(unit: u32, st: &GlState, tex: impl FnOnce() -> u32) -> RampBound {
        let _unit = ActiveUnit::select(unit, st);
        call!(glBindTexture(e::TEXTURE_1D, tex()));
        RampBound { unit, back: st.active_texture as u32 }
    }
}

impl Drop for RampBound {
    fn drop(&mut self) {
        call!(glActiveTexture(e::TEXTURE0 + self.unit));
        call!(glBindTexture(e::TEXTURE_1D, 0));
        call!(glActiveTexture(e::TEXTURE0 + self.back));
    }
}

/// A toon program bound in place of fixed function (the program had none of its own bound:
/// the plan passes such draws through); fixed function again on drop.
pub struct ProgramBound(());

impl ProgramBound {
    /// Marks the program the caller has just bound.
    pub fn bound() -> ProgramBound {
        ProgramBound(())
    }
}

impl Drop for ProgramBound {
    fn drop(&mut self) {
        call!(glUseProgram(0));
    }
}

/// The CPU ramp path's texture unit: 1D texturing with the ramp, e::MODULATE, and (weights)
/// colour sum; all switched off on drop, the ramp unbound, the colour sum and the secondary
/// colour as the program had them.
pub struct RampUnit {
    unit: u32,
    /// The program's active unit (it cannot change inside a primitive).
    back: u32,
    weights: bool,
    /// GL_COMBINE with this RGB_SCALE instead of GL_MODULATE (2 or 4: weights above 1,
    /// stored divided by it); 1: GL_MODULATE.
    scale: f32,
    color_sum: bool,
    /// The program's secondary colour (weights carry C_s in it).
    secondary: [f32; 4],
}

impl RampUnit {
    /// Sets the unit up for the ramp texture that `tex` makes (it runs while the unit is
    /// active); `weights` also enables colour sum. `scale` (1, 2 or 4) multiplies texel x
    /// colour: above 1 the unit combines (GL_COMBINE's defaults are GL_MODULATE of the texture
    /// and the previous unit's colour) with that RGB_SCALE.
    pub fn new(unit: u32, weights: bool, scale: f32, st: &GlState, tex: impl FnOnce() -> u32) -> RampUnit {
        let _unit = ActiveUnit::select(unit, st);
        call!(glEnable(e::TEXTURE_1D));
        // The unit is celgl's own; e::MODULATE makes texel x toon colour.
        if scale == 1.0 {
            call!(glTexEnvi(e::TEXTURE_ENV, e::TEXTURE_ENV_MODE, e::MODULATE as i32));
        } else {
            call!(glTexEnvi(e::TEXTURE_ENV, e::TEXTURE_ENV_MODE, e::COMBINE as i32));
            call!(glTexEnvf(e::TEXTURE_ENV, e::RGB_SCALE, scale));
        }
        call!(glBindTexture(e::TEXTURE_1D, tex()));
        let mut secondary = [0f32; 4];
        if weights {
            call!(glEnable(e::COLOR_SUM));
            call!(glGetFloatv(e::CURRENT_SECONDARY_COLOR, secondary.as_mut_ptr()));
        }
        RampUnit { unit, back: st.active_texture as u32, weights, scale, color_sum: st.color_sum, secondary }
    }

    /// Binds another ramp texture on the unit.
    pub fn bind(&self, tex: u32, st: &GlState) {
        let _unit = ActiveUnit::select(self.unit, st);
        call!(glBindTexture(e::TEXTURE_1D, tex));
    }
}

impl Drop for RampUnit {
    fn drop(&mut self) {
        call!(glActiveTexture(e::TEXTURE0 + self.unit));
        call!(glDisable(e::TEXTURE_1D));
        if self.scale != 1.0 {
            // Back to the defaults, which the program may find if it ever selects the unit.
            call!(glTexEnvf(e::TEXTURE_ENV, e::RGB_SCALE, 1.0));
            call!(glTexEnvi(e::TEXTURE_ENV, e::TEXTURE_ENV_MODE, e::MODULATE as i32));
        }
        // The program never selected this unit: its binding there is the default.
        call!(glBindTexture(e::TEXTURE_1D, 0));
        call!(glActiveTexture(e::TEXTURE0 + self.back));
        if self.weights {
            if !self.color_sum {
                call!(glDisable(e::COLOR_SUM));
            }
            let c = self.secondary;
            call!(glSecondaryColor3f(c[0], c[1], c[2]));
        }
    }
}

/// The CPU ramp's specular unit (the one after the ramp's): 1D texturing with the specular
/// ramp under GL_ADD, so the highlight adds to the bands the ramp unit made (and the colour
/// sum adds C_s after both). Switched off on drop, the texture unbound, the environment back
/// to GL's default, the program's active unit selected again.
pub struct SpecularUnit {
    unit: u32,
    back: u32,
}

impl SpecularUnit {
    /// Sets `unit` up with the texture that `tex` makes (it runs while the unit is active).
    pub fn new(unit: u32, st: &GlState, tex: impl FnOnce() -> u32) -> SpecularUnit {
        let _unit = ActiveUnit::select(unit, st);
        call!(glEnable(e::TEXTURE_1D));
        call!(glTexEnvi(e::TEXTURE_ENV, e::TEXTURE_ENV_MODE, e::ADD as i32));
        call!(glBindTexture(e::TEXTURE_1D, tex()));
        SpecularUnit { unit, back: st.active_texture as u32 }
    }

    /// Binds another specular texture on the unit.
    pub fn bind(&self, tex: u32, st: &GlState) {
        let _unit = ActiveUnit::select(self.unit, st);
        call!(glBindTexture(e::TEXTURE_1D, tex));
    }
}

impl Drop for SpecularUnit {
    fn drop(&mut self) {
        call!(glActiveTexture(e::TEXTURE0 + self.unit));
        call!(glDisable(e::TEXTURE_1D));
        call!(glTexEnvi(e::TEXTURE_ENV, e::TEXTURE_ENV_MODE, e::MODULATE as i32));
        // The program never selected this unit: its binding there is the default.
        call!(glBindTexture(e::TEXTURE_1D, 0));
        call!(glActiveTexture(e::TEXTURE0 + self.back));
    }
}

/// The rim light's unit for the CPU ramp (`Gpu::rim_cube`): its luminance cube map under
/// GL_BLEND with the rim colour as the environment colour (C = Cf (1 - L) + rim L, alpha the
/// fragment's), the coordinates generated from the eye-space normal (GL_NORMAL_MAP on S, T,
/// R). The program never selected the unit: its defaults are put back on drop (texgen off
/// and GL_EYE_LINEAR, cube map off and unbound, GL_MODULATE, environment colour 0).
pub struct RimUnit {
    unit: u32,
    back: u32,
}

impl RimUnit {
    /// Sets `unit` up with the cube map that `tex` makes (it runs while the unit is active)
    /// and the rim colour `rgb`.
    pub fn new(unit: u32, st: &GlState, rgb: [u8; 3], tex: impl FnOnce() -> u32) -> RimUnit {
        let _unit = ActiveUnit::select(unit, st);
        call!(glEnable(e::TEXTURE_CUBE_MAP));
        call!(glTexEnvi(e::TEXTURE_ENV, e::TEXTURE_ENV_MODE, e::BLEND as i32));
        let c = [rgb[0] as f32 / 255.0, rgb[1] as f32 / 255.0, rgb[2] as f32 / 255.0, 1.0];
        // `c` holds the four floats GL reads for GL_TEXTURE_ENV_COLOR.
        call!(glTexEnvfv(e::TEXTURE_ENV, e::TEXTURE_ENV_COLOR, c.as_ptr()));
        for (coord, gen) in [(e::S, e::TEXTURE_GEN_S), (e::T, e::TEXTURE_GEN_T), (e::R, e::TEXTURE_GEN_R)] {
            call!(glTexGeni(coord, e::TEXTURE_GEN_MODE, e::NORMAL_MAP as i32));
            call!(glEnable(gen));
        }
        call!(glBindTexture(e::TEXTURE_CUBE_MAP, tex()));
        RimUnit { unit, back: st.active_texture as u32 }
    }
}

impl Drop for RimUnit {
    fn drop(&mut self) {
        call!(glActiveTexture(e::TEXTURE0 + self.unit));
        call!(glDisable(e::TEXTURE_CUBE_MAP));
        call!(glTexEnvi(e::TEXTURE_ENV, e::TEXTURE_ENV_MODE, e::MODULATE as i32));
        let zero = [0.0f32; 4];
        // `zero` holds the four floats GL reads for GL_TEXTURE_ENV_COLOR.
        call!(glTexEnvfv(e::TEXTURE_ENV, e::TEXTURE_ENV_COLOR, zero.as_ptr()));
        for (coord, gen) in [(e::S, e::TEXTURE_GEN_S), (e::T, e::TEXTURE_GEN_T), (e::R, e::TEXTURE_GEN_R)] {
            call!(glDisable(gen));
            call!(glTexGeni(coord, e::TEXTURE_GEN_MODE, e::EYE_LINEAR as i32));
        }
        call!(glBindTexture(e::TEXTURE_CUBE_MAP, 0));
        call!(glActiveTexture(e::TEXTURE0 + self.back));
    }
}

/// The state glReadPixels depends on (read buffer, pack alignment, row length and skips, the
/// pack buffer) set for reading the back buffer tightly into client memory; the program's
/// values put back on drop.
pub struct ReadBackDefaults {
    saved: [i32; 6],
}

const READ_BACK_STATE: [u32; 6] = [
    e::READ_BUFFER,
    e::PACK_ALIGNMENT,
    e::PACK_ROW_LENGTH,
    e::PACK_SKIP_ROWS,
    e::PACK_SKIP_PIXELS,
    e::PIXEL_PACK_BUFFER_BINDING,
];

impl ReadBackDefaults {
    /// Reads the back buffer, RGBA rows packed with no padding, into client memory.
    pub fn set() -> ReadBackDefaults {
        let mut saved = [0i32; 6];
        for (v, &p) in saved.iter_mut().zip(READ_BACK_STATE.iter()) {
            call!(glGetIntegerv(p, v));
        }
        if saved[5] != 0 {
            call!(glBindBuffer(e::PIXEL_PACK_BUFFER, 0));
        }
        call!(glReadBuffer(e::BACK));
        call!(glPixelStorei(e::PACK_ALIGNMENT, 1));
        call!(glPixelStorei(e::PACK_ROW_LENGTH, 0));
        call!(glPixelStorei(e::PACK_SKIP_ROWS, 0));
        call!(glPixelStorei(e::PACK_SKIP_PIXELS, 0));
        ReadBackDefaults { saved }
    }
}

impl Drop for ReadBackDefaults {
    fn drop(&mut self) {
        let s = self.saved;
        call!(glReadBuffer(s[0] as u32));
        for (&p, &v) in READ_BACK_STATE[1..5].iter().zip(s[1..5].iter()) {
            call!(glPixelStorei(p, v));
        }
        if s[5] != 0 {
            call!(glBindBuffer(e::PIXEL_PACK_BUFFER, s[5] as u32));
        }
    }
}

/// The state of the ink pass (`celgl::ink`): front faces culled, the ink program bound and,
/// for lines, both faces as lines of the ink width with line stipple and smoothing off; for
/// the hull, its offset set from the viewport. On drop the program's culling, polygon modes,
/// line width, stipple and smoothing are put back and fixed function is current again (the
/// program had no program of its own bound: the plan passes such draws through). Culling and
/// polygon modes come from the model; the line state, which the model does not follow, is
/// read from the driver.
pub struct InkState {
    _culling: Culling,
    /// What the lines changed (None for the hull).
    lines: Option<LineState>,
    /// Fixed-function ink (no program bound: none to unbind); dropped after the lines.
    fixed: Option<FixedInk>,
}

/// The classic fixed-function outline's state besides the lines (a driver without GLSL, or
/// where the ink program cannot be built): lighting, texturing on every unit the program
/// enabled, fog, colour sum and colour material off, the depth test GL_LEQUAL, the current
/// colour the ink's. Put back on drop: the enables as the model has them, the depth function
/// as the driver had it (asked once), the current colour from the model.
pub struct FixedInk {
    _lighting: LightingOff,
    /// The units whose texture targets were switched off, with the targets (1D, 2D, 3D, cube).
    textures: Vec<(u32, [bool; 4])>,
    active_unit: u32,
    fog: bool,
    color_sum: bool,
    color_material: bool,
    depth_func: i32,
    color: [f32; 4],
}

const TEXTURE_TARGETS: [u32; 4] = [e::TEXTURE_1D, e::TEXTURE_2D, e::TEXTURE_3D, e::TEXTURE_CUBE_MAP];

impl FixedInk {
    pub fn set(st: &GlState, rgb: [u8; 3]) -> FixedInk {
        let lighting = LightingOff::new(st);
        let mut textures = Vec::new();
        for (i, u) in st.units.iter().enumerate().filter(|(_, u)| u.any()) {
            let on = [u.enabled_1d, u.enabled_2d, u.enabled_3d, u.enabled_cube];
            if st.units.len() > 1 {
                call!(glActiveTexture(e::TEXTURE0 + i as u32));
            }
            for (t, _) in TEXTURE_TARGETS.iter().zip(on).filter(|(_, on)| *on) {
                call!(glDisable(*t));
            }
            textures.push((i as u32, on));
        }
        if !textures.is_empty() && st.units.len() > 1 {
            call!(glActiveTexture(e::TEXTURE0 + st.active_texture as u32));
        }
        for (cap, on) in
            [(e::FOG, st.fog), (e::COLOR_SUM, st.color_sum), (e::COLOR_MATERIAL, st.lighting.color_material)]
        {
            if on {
                call!(glDisable(cap));
            }
        }
        let mut depth_func = e::LESS as i32;
        call!(glGetIntegerv(e::DEPTH_FUNC, &mut depth_func));
        call!(glDepthFunc(e::LEQUAL));
        call!(glColor4ub(rgb[0], rgb[1], rgb[2], 255));
        let c = st.color;
        FixedInk {
            _lighting: lighting,
            textures,
            active_unit: st.active_texture as u32,
            fog: st.fog,
            color_sum: st.color_sum,
            color_material: st.lighting.color_material,
            depth_func,
            color: [c.x, c.y, c.z, c.w],
        }
    }
}

impl Drop for FixedInk {
    fn drop(&mut self) {
        // The colour first: colour material, enabled again, takes it into the material.
        let c = self.color;
        call!(glColor4f(c[0], c[1], c[2], c[3]));
        call!(glDepthFunc(self.depth_func as u32));
        for (cap, on) in [(e::FOG, self.fog), (e::COLOR_SUM, self.color_sum), (e::COLOR_MATERIAL, self.color_material)]
        {
            if on {
                call!(glEnable(cap));
            }
        }
        for &(unit, on) in &self.textures {
            call!(glActiveTexture(e::TEXTURE0 + unit));
            for (t, _) in TEXTURE_TARGETS.iter().zip(on).filter(|(_, on)| *on) {
                call!(glEnable(*t));
            }
        }
        if !self.textures.is_empty() {
            call!(glActiveTexture(e::TEXTURE0 + self.active_unit));
        }
        // Lighting: `LightingOff` as the field drops.
    }
}

struct LineState {
    polygon_mode: [u32; 2],
    _wide: WideLines,
}

/// Lines `width` pixels wide without stipple or smoothing (the ink's and the creases' lines);
/// the program's width, stipple and smoothing put back on drop.
pub struct WideLines {
    line_width: f32,
    stipple: bool,
    smooth: bool,
}

impl WideLines {
    pub fn set(width: f32) -> WideLines {
        let mut line_width = 1.0f32;
        call!(glGetFloatv(e::LINE_WIDTH, &mut line_width));
        call!(glLineWidth(width));
        let enabled = |cap: u32| {
            let mut on = 0u8;
            call!(glGetBooleanv(cap, &mut on));
            if on != 0 {
                call!(glDisable(cap));
            }
            on != 0
        };
        let (stipple, smooth) = (enabled(e::LINE_STIPPLE), enabled(e::LINE_SMOOTH));
        WideLines { line_width, stipple, smooth }
    }
}

impl Drop for WideLines {
    fn drop(&mut self) {
        call!(glLineWidth(self.line_width));
        if self.stipple {
            call!(glEnable(e::LINE_STIPPLE));
        }
        if self.smooth {
            call!(glEnable(e::LINE_SMOOTH));
        }
    }
}

impl InkState {
    /// Sets the ink state with `program` bound: lines `width` pixels wide (`facing`: the
    /// location and value of its `u_facing`), or (`hull`: the location of its offset uniform)
    /// faces pushed out `width` pixels.
    pub fn new(st: &GlState, program: u32, width: f32, hull: Option<i32>, facing: Option<(i32, f32)>) -> InkState {
        let culling = Culling::new(st);
        culling.cull(e::FRONT);
        call!(glUseProgram(program));
        if let Some((loc, v)) = facing {
            call!(glUniform1f(loc, v));
        }
        if let Some(loc) = hull {
            let mut vp = [0i32; 4];
            call!(glGetIntegerv(e::VIEWPORT, vp.as_mut_ptr()));
            let per = |n: i32| if n > 0 { 2.0 * width / n as f32 } else { 0.0 };
            call!(glUniform2f(loc, per(vp[2]), per(vp[3])));
            return InkState { _culling: culling, lines: None, fixed: None };
        }
        call!(glPolygonMode(e::FRONT_AND_BACK, e::LINE));
        let lines = LineState { polygon_mode: st.polygon_mode, _wide: WideLines::set(width) };
        InkState { _culling: culling, lines: Some(lines), fixed: None }
    }

    /// The fixed-function ink state (no program): front faces culled, back faces as lines
    /// `width` pixels wide in the colour `rgb`, the rest as [`FixedInk`] says.
    pub fn fixed(st: &GlState, rgb: [u8; 3], width: f32) -> InkState {
        let culling = Culling::new(st);
        culling.cull(e::FRONT);
        call!(glPolygonMode(e::FRONT_AND_BACK, e::LINE));
        let lines = LineState { polygon_mode: st.polygon_mode, _wide: WideLines::set(width) };
        InkState { _culling: culling, lines: Some(lines), fixed: Some(FixedInk::set(st, rgb)) }
    }
}

impl Drop for InkState {
    fn drop(&mut self) {
        if self.fixed.is_none() {
            call!(glUseProgram(0));
        }
        let Some(l) = self.lines.as_ref() else { return };
        let [front, back] = l.polygon_mode;
        if front == back {
            call!(glPolygonMode(e::FRONT_AND_BACK, front));
        } else {
            call!(glPolygonMode(e::FRONT, front));
            call!(glPolygonMode(e::BACK, back));
        }
        // The line width, stipple and smoothing: `WideLines` as the field drops.
    }
}

/// The modelview matrix of a display list's first call loaded for its second (the ink
/// pass's), on a place of its own on the modelview stack: the list moves the matrix itself
/// (`celgl::ink::Repeat::FromTheModelview`), and the matrix it left is popped back on drop.
/// The matrix mode is modelview (the list ends in it).
pub struct ModelviewAgain(());

impl ModelviewAgain {
    /// Pushes the modelview stack and loads `m` (column-major, as glGetFloatv gives it).
    pub fn load(m: [f32; 16]) -> ModelviewAgain {
        call!(glPushMatrix());
        call!(glLoadMatrixf(m.as_ptr()));
        ModelviewAgain(())
    }
}

impl Drop for ModelviewAgain {
    fn drop(&mut self) {
        call!(glPopMatrix());
    }
}

/// The program's colour array switched off for a draw of celgl's (the fixed-function outline
/// draws the program's arrays again in the current colour), switched on again on drop where
/// it was on (asked from the driver: the model does not follow client arrays' enables).
pub struct ColorArrayOff {
    was_on: bool,
}

impl ColorArrayOff {
    /// Switches the colour array off, if it is on.
    pub fn set() -> ColorArrayOff {
        let mut on = 0u8;
        call!(glGetBooleanv(e::COLOR_ARRAY, &mut on));
        if on != 0 {
            call!(glDisableClientState(e::COLOR_ARRAY));
        }
        ColorArrayOff { was_on: on != 0 }
    }
}

impl Drop for ColorArrayOff {
    fn drop(&mut self) {
        if self.was_on {
            call!(glEnableClientState(e::COLOR_ARRAY));
        }
    }
}
